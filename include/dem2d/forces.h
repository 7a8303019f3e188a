/** @file forces.h
 * Pair forces over the Verlet lists and the edge walls of the domain:
 * fills fx, fy (conservative and shear forces), fxa, fya (their attractive
 * part), fdx, fdy (contact damping), torque, and on request pe (each
 * particle's half share of its pair energies, all of its wall energy) and
 * the stiffness sums of the time-step estimate, and returns the energy
 * totals and the pair virial. Newton's third law holds pair by pair: what
 * i gains, j loses, to rounding.
 */
#ifndef DEM2D_FORCES_H
#define DEM2D_FORCES_H

#include <stdint.h>

#include "dem2d/contacts.h"
#include "dem2d/kernels.h"
#include "dem2d/materials.h"
#include "dem2d/neighbours.h"
#include "dem2d/params.h"
#include "dem2d/particles.h"

struct force_totals {
    double mie;      /**< Mie energy [J] (with FORCES_ENERGY) */
    double spring;   /**< overlap, contact and edge-wall spring energy [J] (with FORCES_ENERGY) */
    double shear;    /**< shear spring energy of frictional contacts [J] */
    double slip;     /**< energy dissipated by friction slip in this evaluation [J] */
    long n_pairs;    /**< pairs within the cutoff */
    long n_contacts;       /**< contacts under a contact law and with walls */
    double contact_force;  /**< the sum of their force magnitudes [N] */
    /* The pair virial W_ab = sum over pairs of r_ij,a F_ij,b [J] (with
     * FORCES_ENERGY): r_ij = x_i - x_j on the image the pair interacts
     * through, F_ij the whole force on i from j (Mie, overlap spring,
     * contact normal, damping and shear). Walls and domain edges add
     * nothing. Summed in a fixed order: the same thread count gives the
     * same bits. */
    double virial_xx, virial_yy;
    double virial_xy;  /**< r_x F_y; with shear forces it differs from r_y F_x */
    /* the first pair with a free disk found overlapping beyond materials.max_overlap: */
    int64_t bad_i, bad_j;  /**< its particles' ids (which outlive a list build), -1 if none */
    double bad_overlap;  /**< its overlap / the smaller radius */
};

/** What to compute besides forces: the request bits. The force loop's
 * kernels are instantiated for every combination of FORCES_KNOWN; a new
 * request takes the next free bit, joins FORCES_KNOWN and the kernels'
 * cases (forces.c), and a request the loop does not know is an error, never
 * silently dropped. The pair virial has no bit of its own: the steps that
 * want it (logged ones) are those that compute energies, where it costs
 * three multiply-adds a pair beside the energy's work, and a bit would
 * double the kernels instantiated for no step that asks for one alone. */
#define FORCES_ENERGY 1u     /**< energies: pe, the Mie and spring totals, and the pair virial */
#define FORCES_STIFFNESS 2u  /**< stiffness sums for the time step */
#define FORCES_ATTRACTIVE 4u /**< the attractive parts fxa, fya (for probes) */
#define FORCES_KNOWN (FORCES_ENERGY | FORCES_STIFFNESS | FORCES_ATTRACTIVE)

struct contact_ws;

/** Per-thread force buffers for the parallel pair loop over a list in
 * size classes (coloured bands need none, struct neighbours). With T
 * threads, thread 0 adds into the particles' arrays and thread t > 0 into
 * its own buffers, summed in thread order afterwards: the same T gives the
 * same bits run after run. */
struct forces_ws {
    int n_threads;
    size_t cap;        /**< particles per buffer */
    double *buf[6];    /**< per field (fx, fy, fxa, fya, pe, stiff): (n_threads - 1) x cap, each
                            allocated when a step first needs that field */
    struct contact_ws *contact;  /**< the contact pairs' loop's own (contact_loop.c), allocated when a
                                      step first needs it */
};

/** threads: 0 for all cores. */
int forces_ws_init(struct forces_ws *ws, int threads);
void forces_ws_free(struct forces_ws *ws);

/** Zero the per-particle force arrays: fx, fy, fdx, fdy and torque always,
 * fxa, fya, pe and the stiffness sums when `what` asks for them (otherwise
 * they hold nothing meaningful after forces_compute). */
void forces_clear(struct particles *p, unsigned what);

/** Pair and edge-wall forces, added to the (cleared) arrays; contact
 * history read from and written to ct; dt scales the shear increments.
 * Pairs of two fixed disks are not in the lists, and fixed disks feel no
 * edge wall: neither side moves, so nothing would change but a constant
 * energy. DEM2D_ERUN also for a request outside FORCES_KNOWN. */
int forces_compute(struct particles *p, const struct neighbours *nb, const struct materials *mt,
                   const struct domain_params *dom, struct contacts *ct, double dt, unsigned what,
                   struct forces_ws *ws, struct force_totals *tot);

/** A blow-up after the evaluation that gave ft: a non-finite position,
 * velocity or force, or the overlap (of a pair with a free disk) beyond
 * [run] max_overlap that the evaluation noted. Returns 1 with what, where
 * and the likely cause in msg (for a time step dt), 0 if none. */
int forces_check(const struct particles *p, const struct force_totals *ft, const struct materials *mt, double dt,
                 int threads, char *msg, size_t size);

/** The overlaps of a disk at (x, y) of radius r with the domain's four
 * edges (left, right, bottom, top; 0 along a periodic axis or where it
 * does not reach the edge, positive where it presses in). */
static inline void forces_edge_overlaps(const struct domain_params *dom, double x, double y, double r, double d[4])
{
    d[0] = d[1] = d[2] = d[3] = 0;
    if (!dom->periodic_x) {
        d[0] = dom->xmin - (x - r);
        d[1] = x + r - dom->xmax;
    }
    if (!dom->periodic_y) {
        d[2] = dom->ymin - (y - r);
        d[3] = y + r - dom->ymax;
    }
}

#endif

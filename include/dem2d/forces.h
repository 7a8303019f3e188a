/** @file forces.h
 * Pair forces over the cell list, the edge walls of the domain: fills fx,
 * fy (conservative and shear forces), fxa, fya (their attractive part),
 * fdx, fdy (contact damping), torque, pe (each particle's half share of its
 * pair energies, all of its wall energy) and the stiffness sums of the time
 * step estimate, and returns the energy totals. Newton's third law holds
 * pair by pair: what i gains, j loses, to rounding.
 */
#ifndef DEM2D_FORCES_H
#define DEM2D_FORCES_H

#include "dem2d/cells.h"
#include "dem2d/contacts.h"
#include "dem2d/materials.h"
#include "dem2d/params.h"
#include "dem2d/particles.h"

struct force_totals {
    double mie;      /**< Mie energy [J] */
    double spring;   /**< overlap, contact and edge-wall spring energy [J] */
    double shear;    /**< shear spring energy of frictional contacts [J] */
    double slip;     /**< energy dissipated by friction slip in this evaluation [J] */
    long n_pairs;    /**< pairs within the cutoff */
};

/** The largest interaction distance in the system [m]: the cell side. */
double forces_range(const struct particles *p, const struct materials *mt);

/** Zero the per-particle force arrays. */
void forces_clear(struct particles *p);

/** Pair and edge-wall forces, added to the (cleared) arrays; contact
 * history read from and written to ct; dt scales the shear increments. */
int forces_compute(struct particles *p, const struct cells *c, const struct materials *mt,
                   const struct domain_params *dom, struct contacts *ct, double dt, struct force_totals *tot);

#endif

/** @file pack.h
 * Dense random packings of disks by radius expansion, PFC's procedure for
 * a sample of a stated porosity: the disks are placed at random, without
 * overlap, at radii scaled down by one factor, then grown by a common
 * factor in small steps to their given radii, each step followed by a
 * relaxation of the overlaps, until the mean overlap of the final radii is
 * below a tolerance.
 *
 * The relaxation is a set-up step, not the run's physics: every disk has
 * unit mass, every overlap delta (with another disk or a wall of the
 * region) pushes with a linear spring of unit stiffness, F = delta, and
 * FIRE (Bitzek et al. 2006, as revised by Guenole et al. 2020: semi-implicit
 * Euler, velocities mixed towards the force, halted and stepped back on
 * uphill motion) minimises the overlap energy sum delta^2 / 2. It is
 * repulsive only, so its minimum is zero overlap wherever the disks can
 * pack without it. Pairs come from a Verlet list (cut r_i + r_j + skin)
 * built from a cell grid, O(N) per iteration, rebuilt when the disks have
 * moved or grown by half the skin. The radii the caller gives are kept to
 * the bit: only positions are computed. Deterministic: the positions are
 * the only random numbers (from the caller's generator), and the loops run
 * in one order.
 */
#ifndef DEM2D_PACK_H
#define DEM2D_PACK_H

#include <stddef.h>
#include <gsl/gsl_rng.h>

/** The region the disks fill: along an axis that wraps it is periodic (a
 * whole periodic domain), otherwise its edges are walls the disks stay
 * inside. */
struct pack_region {
    double xmin, xmax, ymin, ymax;
    int wrap_x, wrap_y;
};

struct pack_options {
    double tolerance;         /**< mean overlap to reach, as a fraction of the mean radius */
    long long max_iterations; /**< relaxation iterations (FIRE steps) in all, growth included */
    double max_seconds;       /**< wall-clock seconds before it gives up (PACK_TIMEOUT); 0: no bound */
    double start_fraction;    /**< area fraction of the random placement (below RSA's jamming, 0.547) */
    double growth;            /**< relative radius growth per expansion step */
    double step_tolerance;    /**< mean overlap (of the mean radius) a step relaxes to before the next */
    double anneal_overlap;    /**< thermal overlap of the annealing, of the mean radius */
    long long anneal_iterations; /**< Langevin iterations of one annealing */
    int max_anneals;          /**< annealings in all before the disks count as jammed */
};

/** The options' defaults: tolerance 1e-4, 1e6 iterations, placement at
 * 0.35, growth steps of 2 % of the radius relaxed to 1e-2, up to 10
 * annealings of 2000 iterations at thermal overlaps of 0.03. */
void pack_options_default(struct pack_options *o);

enum pack_status {
    PACK_DONE,      /**< the mean overlap is below the tolerance */
    PACK_NOFIT,     /**< a disk is wider than the region, or a periodic side shorter than two pair cuts */
    PACK_UNPLACED,  /**< the random placement found no free place for a disk */
    PACK_JAMMED,    /**< the disks came to rest with overlaps above the tolerance: the fraction is above
                         what they pack to */
    PACK_EXHAUSTED, /**< max_iterations were spent before the overlaps relaxed */
    PACK_TIMEOUT    /**< max_seconds passed before the overlaps relaxed */
};

struct pack_result {
    enum pack_status status;
    double fraction;       /**< the disks' area over the region's at the radii reached */
    double scale;          /**< the radii reached over the given ones (1 when done) */
    double mean_radius;    /**< of the given radii [m] */
    double mean_overlap;   /**< over the overlapping pairs (and, unless done, wall contacts) [m] */
    double max_overlap;    /**< [m] */
    size_t n_contacts;     /**< overlapping pairs (and wall contacts) it was taken over */
    long long iterations;  /**< relaxation iterations spent */
    size_t rebuilds;       /**< Verlet-list builds */
    int anneals;           /**< annealings it took */
};

/** Place n disks of radii r (all > 0) in the region: x, y receive their
 * centres (inside [min, max) along an axis that wraps, the disk wholly
 * inside the region along the others). DEM2D_OK when done, DEM2D_EINPUT
 * with res->status saying why it was not (res then holds the state
 * reached), DEM2D_ERUN on memory failure. */
int pack_expand(size_t n, const double *r, double *x, double *y, const struct pack_region *reg,
                const struct pack_options *opt, gsl_rng *rng, struct pack_result *res);

#endif

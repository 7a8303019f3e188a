/** @file forces.h
 * Pair forces over the cell list and the edge walls: fills fx, fy and pe
 * (each particle's half share of its pair energies, all of its wall
 * energy) and returns the Mie and spring energy totals. Newton's third
 * law holds pair by pair: what i gains, j loses, to rounding.
 */
#ifndef DEM2D_FORCES_H
#define DEM2D_FORCES_H

#include "dem2d/cells.h"
#include "dem2d/materials.h"
#include "dem2d/params.h"
#include "dem2d/particles.h"

struct force_totals {
    double mie;      /**< Mie energy [J] */
    double spring;   /**< overlap and wall spring energy [J] */
    long n_pairs;    /**< pairs within the cutoff */
};

/** The largest interaction distance in the system [m]: the cell side. */
double forces_range(const struct particles *p, const struct materials *mt);

void forces_compute(struct particles *p, const struct cells *c, const struct materials *mt,
                    const struct domain_params *dom, struct force_totals *tot);

#endif

/** @file integrate.h
 * Velocity Verlet (MODEL.md 6): kick v += F/m dt/2, drift x += v dt, new
 * forces, kick again. Free particles follow their forces; fixed ones never
 * move; prescribed ones keep their given velocity and only drift.
 */
#ifndef DEM2D_INTEGRATE_H
#define DEM2D_INTEGRATE_H

#include "dem2d/params.h"
#include "dem2d/particles.h"

void integrate_kick(struct particles *p, double half_dt);
/** Drift and wrap positions on periodic axes into [min, max). */
void integrate_drift(struct particles *p, const struct domain_params *dom, double dt);

struct kinetic_totals {
    double kinetic;  /**< translation + rotation of non-fixed particles [J] */
    double px, py;   /**< momentum of non-fixed particles [kg m/s] */
};
void integrate_kinetic(const struct particles *p, struct kinetic_totals *k);

#endif

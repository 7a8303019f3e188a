/** @file integrate.h
 * Velocity Verlet (docs/model.md §7): kick v += F/m dt/2, drift x += v dt, new
 * forces, kick again; the same for the spin with torque and I. Free
 * particles follow their forces, gravity and damping; fixed ones never
 * move; prescribed ones keep their given velocity and only drift.
 *
 * Damping acts in the kicks: PFC's local damping -alpha |F| sign(v) per
 * component (and -alpha |M| sign(omega) on the spin), viscous -c m v, and
 * the contact damping forces fdx, fdy from the force loop. A kick changes
 * the kinetic energy by exactly h F . (v + v')/2; the damping part of that
 * is what each kick adds to the dissipated energies.
 */
#ifndef DEM2D_INTEGRATE_H
#define DEM2D_INTEGRATE_H

#include "dem2d/ledger.h"
#include "dem2d/materials.h"
#include "dem2d/params.h"
#include "dem2d/particles.h"

/** plain: nothing but pair forces act (no contact forces, torques, damping
 * or gravity), so the kick is v += F/m h alone. The energy each damping
 * removes is added to its account of the ledger. */
void integrate_kick(struct particles *p, const struct materials *mt, const struct domain_params *dom,
                    double half_dt, struct ledger *l, int threads, int plain);
/** Drift. Positions are not wrapped here: the neighbour lists do it when
 * they are rebuilt. */
void integrate_drift(struct particles *p, double dt, int threads);

struct kinetic_totals {
    double kinetic;  /**< translation + rotation of free particles [J] */
    double px, py;   /**< momentum of free particles [kg m/s] */
    double gravity;  /**< potential energy in gravity, -m g . x, of free particles [J] */
    double kxx, kyy, kxy;  /**< the kinetic tensor sum m v_a v_b of free particles (translation) [J] */
};
void integrate_kinetic(const struct particles *p, const struct domain_params *dom, struct kinetic_totals *k);

/** The mean magnitude of the force on a free particle now: pair and wall
 * forces, contact damping and gravity (the local and viscous damping of the
 * kicks left out); 0 without free particles. */
double integrate_unbalanced(const struct particles *p, const struct domain_params *dom, int threads);

/** The critical time step estimate (docs/model.md §9): safety * min over free
 * particles of sqrt(m / K) and sqrt(I / K_rot), K the sum of its contact
 * stiffnesses from the last force evaluation or, without contacts, its
 * own, and never less than the largest kn (ks r^2) a [pair.A.B] gives its
 * material; 0 if no particle bounds it. */
double integrate_critical_dt(const struct particles *p, const struct materials *mt, double safety);

#endif

/** @file walls.h
 * Straight rigid walls (segments) acting on disks by the linear contact law,
 * without attraction (MODEL.md 5). A wall is fixed, moves with a given
 * velocity, or is servo-controlled: it moves along its normal with speed
 * gain * (target stress - measured stress), capped at max_speed (PFC's
 * servo). The measured stress is the normal force the disks exert on it
 * divided by its length (unit thickness).
 */
#ifndef DEM2D_WALLS_H
#define DEM2D_WALLS_H

#include <stddef.h>
#include "dem2d/contacts.h"
#include "dem2d/materials.h"
#include "dem2d/params.h"
#include "dem2d/particles.h"

struct wall {
    char *name;
    double x1, y1, x2, y2;   /**< the ends now [m] */
    double ux, uy, length;   /**< unit vector from end 1 to end 2 */
    double nx, ny;           /**< unit normal, to the left of (ux, uy) */
    double kn, ks, friction;
    int motion;              /**< enum wall_motion */
    double vx, vy;           /**< velocity in this step [m/s] */
    double target_stress, gain, max_speed;
    double fx, fy;           /**< force the disks exert on the wall this step [N] */
    double dx, dy;           /**< displacement since the start [m] */
    double work;             /**< work done on the disks so far [J] */
};

struct walls {
    size_t n;
    struct wall *w;
};

int walls_init(struct walls *ws, const struct params *prm);
void walls_free(struct walls *ws);

/** Contact forces between every wall and every disk, added to the disks'
 * fx, fy (elastic and shear), fdx, fdy (damping), torque, pe and stiffness
 * sums; energies and slip added to the totals, the history to ct. */
int walls_forces(struct walls *ws, struct particles *p, const struct materials *mt, struct contacts *ct, double dt,
                 double *w_spring, double *w_shear, double *slip);

/** Normal stress on a wall now [Pa]: positive when the disks push on it. */
double walls_stress(const struct wall *w);
/** Set this step's velocities (servo from the present stress). */
void walls_set_velocity(struct walls *ws);
/** Move the walls by v dt. */
void walls_drift(struct walls *ws, double dt);

#endif

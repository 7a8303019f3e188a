/** @file walls.h
 * Straight rigid walls (segments) acting on disks by the linear contact law,
 * without attraction (docs/model.md §6). A wall is fixed, moves with a given
 * velocity, or is servo-controlled: it moves along its normal to hold a
 * target normal stress, the normal force the disks exert on it divided by
 * its length (unit thickness).
 *
 * The servo (PFC's): speed v = G (target - stress) along the normal. With
 * the automatic gain (the default) G = relaxation * length / (K dt), K the
 * sum of the normal stiffnesses of the wall's contacts now: if the disks
 * stood still, one step would remove `relaxation` of the stress error, and
 * the error used is capped at the target, so that the wall moves at most
 * relaxation times the overlap its contacts need at the target in a step,
 * whatever their stiffness. Without a contact, K is that of one contact with
 * the stiffest disk, or the wall moves at max_speed when one is given. A
 * given gain replaces G; max_speed caps the speed either way. A warning says
 * when the measured stress oscillates about the target.
 */
#ifndef DEM2D_WALLS_H
#define DEM2D_WALLS_H

#include <stddef.h>
#include "dem2d/contacts.h"
#include "dem2d/forces.h"
#include "dem2d/materials.h"
#include "dem2d/params.h"
#include "dem2d/particles.h"
#include "dem2d/state.h"

struct wall {
    char *name;
    double x1, y1, x2, y2;   /**< the ends now [m] */
    double ux, uy, length;   /**< unit vector from end 1 to end 2 */
    double nx, ny;           /**< unit normal, to the left of (ux, uy) */
    double kn, ks, friction;
    int motion;              /**< enum wall_motion */
    double vx, vy;           /**< velocity in this step [m/s] */
    double target_stress, gain, max_speed, relaxation;  /**< servo; gain 0: automatic; max_speed 0: none */
    double fx, fy;           /**< force the disks exert on the wall this step [N] */
    double fx0, fy0;         /**< the same at the start of the step (for the trapezoid of the work) */
    double stress;           /**< normal stress on it this step [Pa]: positive when the disks push on it */
    double k_contacts;       /**< sum of the normal stiffnesses of its contacts this step [N/m] */
    double k_one;            /**< that of one contact with the stiffest disk [N/m] */
    double dx, dy;           /**< displacement since the start [m] */
    double work;             /**< work done on the disks so far [J] */
    /* the oscillation warning (a diagnostic, not state) */
    long osc_steps, osc_flips;
    int osc_sign, osc_warned;
    double osc_lo, osc_hi;
};

struct walls {
    size_t n;
    struct wall *w;
};

int walls_init(struct walls *ws, const struct params *prm);
void walls_free(struct walls *ws);

/** The vector (*qx, *qy) from the nearest point of wall w to (x, y), and
 * its squared length: the disk there touches the wall when it is below r^2. */
static inline double walls_gap(const struct wall *w, double x, double y, double *qx, double *qy)
{
    double ex = x - w->x1, ey = y - w->y1, along = ex * w->ux + ey * w->uy;
    along = along < 0 ? 0 : along > w->length ? w->length : along;
    *qx = ex - along * w->ux;
    *qy = ey - along * w->uy;
    return *qx * *qx + *qy * *qy;
}

/** Contact forces between every wall and every disk, added to the disks'
 * fx, fy (elastic and shear), fdx, fdy (damping), torque, pe and stiffness
 * sums; energies, slip and the contact count and force sum added to tot,
 * the history to ct. A fixed wall and a fixed disk do not act on each
 * other: neither moves. */
int walls_forces(struct walls *ws, struct particles *p, const struct materials *mt, struct contacts *ct, double dt,
                 struct force_totals *tot);

/** Start of a step: keep the forces for the trapezoid of the work. */
void walls_begin_step(struct walls *ws);
/** Move the walls by v dt. */
void walls_drift(struct walls *ws, double dt);
/** End of a step of length dt: add to each wall's work; returns the work
 * done on the disks by all walls in the step [J]. */
double walls_add_work(struct walls *ws, double dt);
/** Set the next step's velocities (servo: from the stress now) for a step
 * of length dt; warns once when a servo's stress oscillates. */
void walls_set_velocity(struct walls *ws, double dt, long long step);

/** The names of the walls, in order (for the log columns); a new array to
 * free, NULL on memory failure. */
const char **walls_names(const struct walls *ws);
/** The LEDGER_WALL_COLUMNS values of each wall into v; returns how many. */
size_t walls_log(const struct walls *ws, double *v);
/** Describe the walls' moving state as walls/NAME/... (checkpoints). */
int walls_state(struct walls *ws, struct state *st);

#endif

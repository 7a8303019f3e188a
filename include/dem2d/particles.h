/** @file particles.h
 * Particles as a structure of arrays, one array per field, grown together
 * by doubling, with stable int64 ids from a counter (never reused).
 * Mass m = density pi r^2 and inertia I = m r^2 / 2 (MODEL.md 1) are kept
 * beside the radius and refreshed by particles_update_mass.
 */
#ifndef DEM2D_PARTICLES_H
#define DEM2D_PARTICLES_H

#include <stddef.h>
#include <stdint.h>
#include "dem2d/materials.h"

struct particles {
    size_t n, cap;
    int64_t next_id;
    int64_t *id;
    double *x, *y, *vx, *vy, *omega, *radius;
    double *mass, *inertia;
    double *fx, *fy, *torque, *pe;   /**< conservative and shear forces, torque, energy share */
    double *fxa, *fya;               /**< the attractive (Mie branch) part of fx, fy */
    double *fdx, *fdy;               /**< contact damping forces (non-conservative) */
    double *stiff, *stiff_rot;       /**< sums of contact stiffnesses for the time step [N/m], [N m] */
    int32_t *material;
    int32_t *motion;   /**< enum motion_kind */
    int32_t *group;    /**< index of its [group.NAME], -1 for none */
    int32_t *layer;    /**< its layer in a layered probe group, -1 for none */
};

int particles_init(struct particles *p, size_t cap);
void particles_free(struct particles *p);
/** Append one particle; its id is the next counter value. Forces zero. */
int particles_add(struct particles *p, double x, double y, double radius, int32_t material, int32_t motion,
                  double vx, double vy, double omega);
/** Recompute mass and inertia of particles [from, n) from radius and density. */
void particles_update_mass(struct particles *p, const struct materials *mt, size_t from);
/** Reorder every field: new position k holds old particle perm[k]. */
int particles_permute(struct particles *p, const size_t *perm, int threads);

#endif

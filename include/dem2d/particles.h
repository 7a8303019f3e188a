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
    double *fx, *fy, *pe;            /**< conservative and shear forces, energy share */
    double *stiff;                   /**< sum of contact stiffnesses for the time step [N/m] */
    /* optional fields, NULL unless enabled: */
    double *fxa, *fya;               /**< the attractive (Mie branch) part of fx, fy (PARTICLES_ATTRACTIVE) */
    double *fdx, *fdy, *torque;      /**< contact damping forces, torque (PARTICLES_CONTACT) */
    double *stiff_rot;               /**< sum of ks r^2 of the contacts [N m] (PARTICLES_CONTACT) */
    unsigned optional;               /**< the optional fields enabled */
    int32_t *material;
    int32_t *motion;   /**< enum motion_kind */
    int32_t *group;    /**< index of its [group.NAME], -1 for none */
    int32_t *layer;    /**< its layer in a layered probe group, -1 for none */
};

/* The fields, for code that treats them all alike (X is applied to each
 * name): every particle has the core ones; the optional ones exist only when
 * enabled (a fluid without probes or contacts needs neither). */
#define PARTICLES_FIELDS_D(X) X(x) X(y) X(vx) X(vy) X(omega) X(radius) X(mass) X(inertia) X(fx) X(fy) X(pe) X(stiff)
#define PARTICLES_FIELDS_ATTRACTIVE(X) X(fxa) X(fya)
#define PARTICLES_FIELDS_CONTACT(X) X(fdx) X(fdy) X(torque) X(stiff_rot)
#define PARTICLES_FIELDS_I32(X) X(material) X(motion) X(group) X(layer)

int particles_init(struct particles *p, size_t cap);
/** Make room for cap particles (n unchanged). */
int particles_reserve(struct particles *p, size_t cap);
void particles_free(struct particles *p);
/** Append one particle; its id is the next counter value. Forces zero. */
int particles_add(struct particles *p, double x, double y, double radius, int32_t material, int32_t motion,
                  double vx, double vy, double omega);
/** Recompute mass and inertia of particles [from, n) from radius and density. */
void particles_update_mass(struct particles *p, const struct materials *mt, size_t from);
#define PARTICLES_ATTRACTIVE 1u  /**< fxa, fya: a run with probes */
#define PARTICLES_CONTACT 2u     /**< fdx, fdy, torque, stiff_rot: contacts or walls */

/** Allocate optional fields (zeroed). */
int particles_enable(struct particles *p, unsigned fields);

/** Reorder every field: new position k holds old particle perm[k]. */
int particles_permute(struct particles *p, const size_t *perm, int threads);

#endif

/** @file particles.h
 * The particle store (a structure of arrays, one array per field, grown
 * together by doubling) and the one lifecycle of a particle.
 *
 * Creation: every particle, whatever makes it (the CSV reader, the
 * generators, an earlier run's state, later splits), comes from
 * particles_append with a struct particle_spec. Mass m = density pi r^2
 * and inertia I = m r^2 / 2 (docs/model.md §1) are derived there and nowhere
 * else; forces and the optional fields start at zero; the id is the run
 * counter's next value or a given one. Ids are unique for the whole run and
 * a removed particle's id is never used again (next_id stays above every
 * id the run has had).
 *
 * Removal: particles_kill marks a particle dead now (motion MOTION_DEAD);
 * particles_compact removes the dead, keeping the order of the rest, before
 * the next list build (SWIFT's "inhibit now, remove at the rebuild").
 *
 * Every change of the set of particles (append, kill, compaction) bumps
 * `version`: the neighbour lists are stale whenever theirs differs, even
 * when the count is the same.
 *
 * Indices: a list build sorts the arrays in memory (particles_permute) and
 * compaction moves them; `order` counts both. Nothing outside this store
 * keeps a particle's index across a list build or a compaction: keep its id
 * instead. The neighbour lists, which hold indices until their next build,
 * record `order`, and a debug build checks it wherever they are used.
 */
#ifndef DEM2D_PARTICLES_H
#define DEM2D_PARTICLES_H

#include <stddef.h>
#include <stdint.h>
#include "dem2d/materials.h"
#include "dem2d/state.h"

struct particles {
    size_t n, cap;
    int64_t next_id;                 /**< the counter: above every id the run has used */
    uint64_t version;                /**< bumped by every append, kill and compaction */
    uint64_t order;                  /**< bumped whenever indices change (permutation, compaction) */
    size_t n_dead;                   /**< killed and not yet compacted */
    size_t n_unnumbered;             /**< appended with PARTICLES_ID_LATER, not yet numbered */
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

#define PARTICLES_ATTRACTIVE 1u  /**< fxa, fya: a run with probes */
#define PARTICLES_CONTACT 2u     /**< fdx, fdy, torque, stiff_rot: contacts or walls */

/** The id of a new particle: the counter's next value. */
#define PARTICLES_ID_NEXT (-1)
/** The id of a new particle: given later by particles_number (the set-up
 * numbers the disks without ids after every disk with one). */
#define PARTICLES_ID_LATER (-2)

/** Everything a creator chooses of a new particle; the rest is derived. */
struct particle_spec {
    double x, y, vx, vy, omega, radius;
    int32_t material;
    int32_t motion;    /**< MOTION_FREE, MOTION_FIXED or MOTION_PRESCRIBED */
    int32_t group;     /**< -1: none */
    int64_t id;        /**< >= 0: this id; PARTICLES_ID_NEXT or PARTICLES_ID_LATER */
};

int particles_init(struct particles *p, size_t cap);
/** Make room for cap particles (n unchanged). */
int particles_reserve(struct particles *p, size_t cap);
void particles_free(struct particles *p);

/** Append one particle; its index is the old n. An id given must be >= 0
 * (uniqueness among given ids is the creator's to check). */
int particles_append(struct particles *p, const struct materials *mt, const struct particle_spec *s);
/** Give particle i the radius r, with the mass and inertia that follow
 * from it (velocity and spin kept: growth and decay); returns the change of
 * mass [kg]. The lists see the change of radius (neighbours_stale). */
double particles_set_radius(struct particles *p, const struct materials *mt, size_t i, double r);
/** Give the particles appended with PARTICLES_ID_LATER the counter's next
 * values, in index order. */
void particles_number(struct particles *p);
/** The ids below next_id are taken (an earlier run used them): the counter
 * moves past them. */
void particles_ids_taken(struct particles *p, int64_t next_id);
/** Mark particle i dead: it is removed by the next particles_compact.
 * Returns the kinetic energy it takes out of the run's kinetic energy
 * (that of a free particle; 0 for the others), to be booked as removed. */
double particles_kill(struct particles *p, size_t i);
/** Remove the dead particles, keeping the order of the others. The ids
 * removed go to *removed (n_removed of them, to free), NULL if none. */
int particles_compact(struct particles *p, int64_t **removed, size_t *n_removed);

/** Allocate optional fields (zeroed). */
int particles_enable(struct particles *p, unsigned fields);
/** Reorder every field: new position k holds old particle perm[k]. */
int particles_permute(struct particles *p, const size_t *perm, int threads);
/** order[k] = the index of the particle with the k-th smallest id (ids unique). */
int particles_order_by_id(const struct particles *p, size_t *order);
/** order[k] = the index of the k-th smallest of ids id[0 .. n), equal ids
 * by index: for lists of ids outside a store, and for finding repeats. */
int particles_sort_ids(const int64_t *id, size_t n, size_t *order);

/** The largest id a particle may have (a CSV's limit too): 2^62. */
#define PARTICLES_ID_MAX ((int64_t)1 << 62)

/** Check a store filled from a file, which is not trusted: ids unique, in
 * 0 .. PARTICLES_ID_MAX and below next_id; materials in [0, n_materials);
 * motions free, fixed or prescribed; groups in [-1, n_groups); layers -1 or
 * below their group's count (group_layers[g], NULL: none); radii positive;
 * positions, velocities and spins finite. Returns DEM2D_OK, or DEM2D_EINPUT
 * with what is wrong in why. */
int particles_validate(const struct particles *p, size_t n_materials, size_t n_groups, const long long *group_layers,
                       char *why, size_t size);

/** Describe the store for a checkpoint: particles/<field> for every
 * field, core and enabled optional, in memory order, and particles/next_id. */
int particles_state(struct particles *p, struct state *st);
/** Fill an empty store (optional fields already enabled) with the saved
 * particles: their count from the length of particles/id. */
int particles_restore(struct particles *p, const struct state_source *src);

#endif

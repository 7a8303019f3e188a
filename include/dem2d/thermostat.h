/** @file thermostat.h
 * Thermostats (docs/model.md §11): [thermostat.NAME] holds the mean translational
 * kinetic energy of a set of free disks at a target, by the paper's random
 * kicks or by Langevin friction and noise. Each acts at the end of a step,
 * after the second half kick, and returns the energy it added for the
 * ledger's work_thermostat.
 *
 * Random numbers are keyed, not drawn from a stream: every number is a
 * hash of ([run] seed, the disk's id, the step, what it is for), as in
 * SWIFT and CoMD. The same seed then repeats a run bit for bit whatever the
 * disks' order in memory or the thread count, and a resume continues the
 * same numbers with nothing to save in a checkpoint.
 */
#ifndef DEM2D_THERMOSTAT_H
#define DEM2D_THERMOSTAT_H

#include <stddef.h>
#include <stdint.h>

#include "dem2d/materials.h"
#include "dem2d/params.h"
#include "dem2d/particles.h"

struct thermostat {
    int method;                 /**< enum thermostat_method */
    int32_t material, group;    /**< the disks it acts on; -1: any */
    int32_t left_out;           /**< a material it does not act on (thermostats_leave_out); -1: none */
    double target;              /**< mean kinetic energy per disk [J] (with reduced: of the last step it acted) */
    double reduced;             /**< kT / (g sigma) with sigma the set's mean diameter; 0: target is fixed */
    double g;                   /**< with reduced: the like pair's g of its material [J/m^2] */
    double damping;             /**< langevin friction [1/s] */
    long long start, stop;      /**< acts in the steps from start to stop (stop -1: never stops) */
    int remove_drift;
};

struct thermostats {
    size_t n;
    struct thermostat *t;
    uint64_t seed;
    /* scratch of the kick's selection, grown as needed */
    size_t cap;
    size_t *idx;    /* the disks a thermostat acts on */
    size_t *cand;   /* the kick's candidates, in key order as selected */
    double *key;    /* their keys */
};

int thermostats_init(struct thermostats *th, const struct params *prm, const struct materials *mt);
/** Once the particles are set up: every thermostat acts on at least one
 * free disk, and no disk is under two at the same steps (a kick and a
 * Langevin thermostat on one disk hold neither target). Problems go to
 * prm's errors (DEM2D_EINPUT). */
int thermostats_check(const struct thermostats *th, struct params *prm, const struct particles *p);
void thermostats_free(struct thermostats *th);

/** Act on no disk of material m from now on, whatever a thermostat's
 * material or group: a no-growth control's seeds ([growth] control). */
void thermostats_leave_out(struct thermostats *th, int32_t m);

/** Act on the step from `step` to step + 1 (each thermostat whose range
 * holds it), with the step's dt; *work: the kinetic energy added [J]. */
int thermostats_apply(struct thermostats *th, struct particles *p, long long step, double dt, double *work);

/** A uniform number in (0, 1) keyed by (seed, id, step, purpose). */
double thermostat_uniform(uint64_t seed, int64_t id, long long step, uint64_t purpose);

#endif

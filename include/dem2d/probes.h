/** @file probes.h
 * The groups of [group.NAME] and the measurements of the prescribed ones,
 * the probes (docs/model.md §8).
 *
 * A prescribed group moves as one rigid body with its velocity between
 * start_step and stop_step and is held still outside them. Each step its
 * probe measures the force of the rest of the system on it (pair and wall
 * forces, contact damping included; gravity is not counted), its
 * attractive (Mie branch) part, and the work done against them, eq. (18):
 * -sum over steps of F . dr, with the trapezoid of F at the two ends of
 * each step. With layers = N the group is cut into N horizontal bands
 * between its lowest and highest centre at the start, and the force on each
 * band at every step is kept as rows until they are flushed to probes.h5.
 * The probes keep no particle index: membership is the particles' group
 * and layer fields.
 */
#ifndef DEM2D_PROBES_H
#define DEM2D_PROBES_H

#include <stddef.h>
#include "dem2d/output.h"
#include "dem2d/params.h"
#include "dem2d/particles.h"
#include "dem2d/state.h"

struct group {
    char *name;
    int motion;               /**< enum group_motion */
    double vx, vy;            /**< prescribed velocity [m/s] */
    long long start_step, stop_step;  /**< stop_step < 0: never stops */
    double fx, fy, fxa, fya;  /**< force of the rest of the system on it now: total, attractive [N] */
    double fx0, fy0, fxa0, fya0;  /**< the same at the start of the step (for the trapezoid) */
    double work_total, work_attractive;  /**< work done against those forces so far [J] */
    double vx_step, vy_step;  /**< the velocity of the present step */
    size_t n_layers;
    double *y_edges;          /**< n_layers + 1 */
    double *lfx, *lfy, *lfxa, *lfya;  /**< per-layer forces now (one allocation of 4 n_layers) */
    /* rows of layer forces not yet written */
    size_t n_rows, cap_rows;
    long long *row_step;
    double *row_time, *row_fx, *row_fy, *row_fxa, *row_fya;  /**< n_rows (x n_layers) */
};

struct probes {
    size_t n;              /**< groups */
    size_t n_prescribed;   /**< of them prescribed */
    struct group *g;
};

/** The groups of the configuration over the particles (whose group field
 * is set). Layers are assigned from the positions now, unless the state is
 * being restored (restored: the layers and edges come from it). */
int probes_init(struct probes *pr, const struct params *prm, struct particles *p, int restored);
void probes_free(struct probes *pr);

/** Start of a step: keep the forces for the trapezoid, and set the
 * velocity of every prescribed disk for this step. */
void probes_begin_step(struct probes *pr, struct particles *p, long long step);
/** The forces on each prescribed group (and its layers) now. */
void probes_measure(struct probes *pr, const struct particles *p);
/** End of a step of length dt: add to each probe's work; returns the work
 * done on the system by all of them in the step [J]. */
double probes_add_work(struct probes *pr, double dt);
/** Keep this step's layer forces as a row. */
int probes_record(struct probes *pr, long long step, double time);
/** Hand the rows kept to write (e.g. output_layers), then forget them. */
int probes_flush(struct probes *pr, int (*write)(void *ctx, const struct output_layers *rows), void *ctx);

/** The names of the prescribed groups, in order (for the log columns); a
 * new array to free, NULL on memory failure. */
const char **probes_names(const struct probes *pr);
/** The LEDGER_PROBE_COLUMNS values of each prescribed group into v;
 * returns how many. */
size_t probes_log(const struct probes *pr, double *v);

/** Describe the groups' measurements as groups/NAME/... (checkpoints); the
 * rows must have been flushed. */
int probes_state(struct probes *pr, struct state *st);

#endif

/** @file sim.h
 * The orchestrator: owns the system and the step loop, and calls the
 * modules in the order of a velocity-Verlet step:
 *   probe velocities -> kick(dt/2) -> drift(dt), walls drift -> cells ->
 *   pair, wall forces -> kick(dt/2) -> work of walls and probes -> servo ->
 *   time step -> log/snapshot
 */
#ifndef DEM2D_SIM_H
#define DEM2D_SIM_H

#include <signal.h>
#include <gsl/gsl_rng.h>
#include "dem2d/cells.h"
#include "dem2d/contacts.h"
#include "dem2d/forces.h"
#include "dem2d/integrate.h"
#include "dem2d/materials.h"
#include "dem2d/neighbours.h"
#include "dem2d/output.h"
#include "dem2d/params.h"
#include "dem2d/particles.h"
#include "dem2d/walls.h"

/** A [group.NAME] and, for a prescribed group, its measurements (MODEL.md 10). */
struct group {
    char *name;
    int motion;               /**< enum group_motion */
    double vx, vy;            /**< prescribed velocity [m/s] */
    long long start_step, stop_step;  /**< stop_step < 0: never stops */
    double fx, fy, fxa, fya;  /**< force of the rest of the system on it now: total, attractive [N] */
    double work_total, work_attractive;  /**< work done against those forces so far [J] */
    double vx_step, vy_step;  /**< the velocity of the present step */
    size_t n_layers;
    double *y_edges;          /**< n_layers + 1 */
    double *lfx, *lfy, *lfxa, *lfya;  /**< per-layer forces now */
    /* rows of layer forces not yet written */
    size_t n_rows, cap_rows;
    long long *row_step;
    double *row_time, *row_fx, *row_fy, *row_fxa, *row_fya;  /**< n_rows (x n_layers) */
};

struct sim {
    struct params *prm;
    struct materials mt;
    struct particles p;
    struct cells cells;
    struct neighbours nb;
    struct forces_ws ws;
    struct contacts contacts;
    struct walls walls;
    size_t n_groups, n_probes;   /**< groups, and how many of them are prescribed */
    struct group *groups;
    gsl_rng *rng;
    long long step;
    double time;
    double dt;                /**< the present time step [s] */
    int dt_auto;
    double dt_critical;       /**< the latest critical-step estimate (safety included) [s] */
    unsigned what;            /**< FORCES_* flags of the next force evaluation */
    struct force_totals ft;
    struct kinetic_totals kt;
    struct dissipation diss;
    double work_walls, work_probes;
    size_t n_columns;
    char **columns;
    double *values;
    int resumed;              /**< restored from a checkpoint: step 0 is not written again */
};

struct checkpoint;

/** How sim_run writes and when it stops. */
struct sim_run_options {
    int quiet;
    const char *config_text;            /**< the resolved configuration, for checkpoints */
    const volatile sig_atomic_t *stop;  /**< set (to the signal number) by SIGINT/SIGTERM; NULL: none */
};

/** sim_run stopped on a signal, after writing a checkpoint. */
#define SIM_STOPPED 3

/** Build the system from a loaded configuration, its particles from the
 * particle file and blocks or, with ck, from a checkpoint (then
 * checkpoint_restore sets the rest). Problems with particle input are added
 * to prm->errors (DEM2D_EINPUT). */
int sim_init(struct sim *s, struct params *prm, const struct checkpoint *ck);
/** Compute forces (and, as s->what asks, energies and stiffnesses) at the
 * present state, rebuilding the neighbour lists when they are stale or
 * force_rebuild is set; shear increments use dt_shear (0 initially). */
int sim_compute_forces(struct sim *s, double dt_shear, int force_rebuild);
/** Compute the initial forces and choose or check the time step. */
int sim_prepare(struct sim *s, int quiet);
/** One velocity-Verlet step. */
int sim_step(struct sim *s);
/** Run to the configured step, writing through o: DEM2D_OK, DEM2D_ERUN
 * (a write error or a blow-up, reported) or SIM_STOPPED. */
int sim_run(struct sim *s, struct output *o, const struct sim_run_options *ro);
/** The energy log row of the present state, in s->values. */
void sim_log_values(struct sim *s);
void sim_free(struct sim *s);

#endif

/** @file sim.h
 * The orchestrator: owns the system and the step loop, and calls the
 * modules in the order of a velocity-Verlet step:
 *   walls and probes begin the step -> kick(dt/2) -> drift(dt), walls drift
 *   -> (dead particles compacted) -> lists -> pair and wall forces ->
 *   kick(dt/2) -> work of walls and probes -> thermostats -> growth and decay
 *   -> time step -> servo velocities
 *   -> probe rows; then the blow-up check, the stop criterion and the
 *   log, snapshot and checkpoint the configuration asks for.
 * It knows no file format: checkpoints are written through a callback
 * (struct sim_run_options), the run's state is described as named arrays
 * (sim_state) and restored from any state source.
 */
#ifndef DEM2D_SIM_H
#define DEM2D_SIM_H

#include <signal.h>
#include "dem2d/cells.h"
#include "dem2d/contacts.h"
#include "dem2d/forces.h"
#include "dem2d/growth.h"
#include "dem2d/integrate.h"
#include "dem2d/ledger.h"
#include "dem2d/materials.h"
#include "dem2d/neighbours.h"
#include "dem2d/output.h"
#include "dem2d/params.h"
#include "dem2d/particles.h"
#include "dem2d/probes.h"
#include "dem2d/state.h"
#include "dem2d/thermostat.h"
#include "dem2d/walls.h"

/** Where a run's time went in this process (CLOCK_MONOTONIC seconds) and
 * what it wrote: the run summary (summary.h). */
struct sim_timings {
    double lists;         /**< neighbour-list builds (with the compaction of the dead before them) */
    double forces;        /**< pair, contact and wall forces */
    double integrate;     /**< the kicks and drifts */
    double output;        /**< log rows, snapshots and checkpoints, the final ones included */
    double loop;          /**< the step loop, from its first step to its last (the headline's time) */
    double end_writes;    /**< the final log row, snapshot and checkpoint after it */
    double total;         /**< sim_run from start to end */
    double particle_steps;
    long long first_step, steps, builds;
    long long log_rows, snapshots, checkpoints;
    size_t first_particles;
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
    struct probes probes;
    struct thermostats thermo;
    struct growth growth;
    struct ledger ledger;         /**< the accounts */
    struct ledger_columns columns;
    struct ledger_state now;      /**< the state quantities of the last log row */
    double *values;               /**< the last log row */
    struct textbuf legend;        /**< the names of materials, groups and walls, NUL-separated (for states) */
    size_t legend_len[3];         /**< their lengths in legend, in that order */
    long long step;
    double time;
    double dt;                    /**< the present time step [s] */
    int dt_auto;
    double dt_critical;           /**< the latest critical-step estimate (safety included) [s] */
    struct force_totals ft;       /**< of the last force evaluation */
    struct kinetic_totals kt;
    int resumed;                  /**< restored from a saved state: step 0 is not written again */
    struct textbuf notes;         /**< what the set-up reported besides errors (setup_particles), a line each */
    const char *kernels_why;      /**< why the run has the pair kernels it has (s->nb.kernels) */
    struct sim_timings timing;    /**< of sim_run (zeroed by it) */
};

/** How sim_run writes and when it stops. */
struct sim_run_options {
    int quiet;
    const volatile sig_atomic_t *stop;  /**< set (to the signal number) by SIGINT/SIGTERM; NULL: none */
    long long stop_after;       /**< as if a stop arrived during this step (tests: DEM2D_STOP_AFTER_STEP); -1: none */
    int (*save)(struct sim *s, void *ctx);  /**< write a checkpoint of the state now */
    void *save_ctx;
};

/** sim_run stopped on a signal, after writing a checkpoint. */
#define SIM_STOPPED 3

/** Build the system from a loaded configuration: its particles from the
 * configuration's sources (setup.h) or, with `restored`, from a saved state
 * (then sim_restore sets the rest). Problems with the input are added to
 * prm->errors (DEM2D_EINPUT). */
int sim_init(struct sim *s, struct params *prm, const struct state_source *restored);
/** The particles of a saved state into the empty store (sim_init), checked
 * with particles_validate: a file is not trusted (sim_state.c). */
int sim_restore_particles(struct sim *s, const struct state_source *src);
/** Everything but the particles from the saved state (after sim_init with
 * it); then the neighbour lists are rebuilt as they were. */
int sim_restore(struct sim *s, const struct state_source *saved);
/** The initial forces, the time step, and the checks of the initial state
 * (non-finite forces, overlaps beyond max_overlap): input errors. */
int sim_prepare(struct sim *s, int quiet);
/** Forces at the present state (with what FORCES_* asks besides), first
 * compacting dead particles and rebuilding the lists when stale or asked;
 * shear increments use dt_shear (0 initially). */
int sim_compute_forces(struct sim *s, double dt_shear, int force_rebuild, unsigned what);
/** One velocity-Verlet step. */
int sim_step(struct sim *s, unsigned what);
/** Run to the configured step (or to stop_ratio), writing through o:
 * DEM2D_OK, DEM2D_ERUN (a write error or a blow-up, reported) or SIM_STOPPED;
 * s->timing says where the time went (the run summary prints it). */
int sim_run(struct sim *s, struct output *o, const struct sim_run_options *ro);
/** Zero s->timing and mark where a run starts (its step and particle
 * count): sim_run begins with it, and a summary written before the first
 * step reads it. */
void sim_timing_start(struct sim *s);
/** The energy log row of the present state, into s->now and s->values. */
void sim_log(struct sim *s);
/** Describe the whole run state (sim_state.c): what a step reads, and the
 * legend of names a later run maps materials, groups and walls by
 * (legend/materials, legend/groups, legend/walls: NUL-terminated names in
 * index order). */
int sim_state(struct sim *s, struct state *st);
/** Build s->legend from the materials, groups and walls (sim_init). */
int sim_legend(struct sim *s);
void sim_free(struct sim *s);

#endif

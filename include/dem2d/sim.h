/** @file sim.h
 * The orchestrator: owns the system and the step loop, and calls the
 * modules in the order of a velocity-Verlet step:
 *   kick(dt/2) -> drift(dt) -> cells -> forces -> kick(dt/2) -> log/snapshot
 */
#ifndef DEM2D_SIM_H
#define DEM2D_SIM_H

#include <gsl/gsl_rng.h>
#include "dem2d/cells.h"
#include "dem2d/forces.h"
#include "dem2d/integrate.h"
#include "dem2d/materials.h"
#include "dem2d/output.h"
#include "dem2d/params.h"
#include "dem2d/particles.h"

struct sim {
    struct params *prm;
    struct materials mt;
    struct particles p;
    struct cells cells;
    gsl_rng *rng;
    long long step;
    double time;
    struct force_totals ft;
    struct kinetic_totals kt;
};

/** Build the system from a loaded configuration. Problems with particle
 * input are added to prm->errors (DEM2D_EINPUT). */
int sim_init(struct sim *s, struct params *prm);
/** Bin the particles and compute forces and energies at the present state. */
int sim_compute_forces(struct sim *s);
/** Run the configured steps, writing through o. */
int sim_run(struct sim *s, struct output *o, int quiet);
void sim_free(struct sim *s);

#endif

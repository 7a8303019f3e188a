/** @file summary.h
 * The run summary (summary.c): printed at the end of a run and written as
 * DIR/summary.json, from the sim's timings (struct sim_timings). */
#ifndef DEM2D_SUMMARY_H
#define DEM2D_SUMMARY_H

#include <stdio.h>

#include "dem2d/output.h"
#include "dem2d/sim.h"

/** What the summary says besides the sim: the run as the writers know it
 * (its directory, config.ini text, whose SHA-256 is the config's hash,
 * version, kernels, seed, resume step and snapshot formats), how it ended
 * and its thread count. */
struct summary_info {
    const struct output_run *run;
    const char *status;       /**< "running" (written before the first step), "complete", "stopped" (a
                                   signal; resumable) or "failed" */
    int threads;
};

/** Does DIR/summary.json say "status": "complete"? */
int summary_says_complete(const char *dir);
/** Write DIR/summary.json atomically: DEM2D_ERUN, with an error, when it cannot. */
int summary_write(const struct sim *s, const struct summary_info *in);
/** The summary's lines on f, the headline ("N steps of M particles in T s ...") last. */
void summary_print(const struct sim *s, const struct summary_info *in, FILE *f);

#endif

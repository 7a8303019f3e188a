/** @file summary.h
 * The run summary (summary.c): printed at the end of a run and written as
 * DIR/summary.json, from the sim's timings (struct sim_timings). */
#ifndef DEM2D_SUMMARY_H
#define DEM2D_SUMMARY_H

#include <stdio.h>

#include "dem2d/sim.h"

/** What the summary says besides the sim. */
struct summary_info {
    const char *dir;          /**< the run directory */
    const char *config_text;  /**< the text of DIR/config.ini (its SHA-256 is the config's hash) */
    const char *version, *kernels;
    const char *status;       /**< "complete", "stopped" (a signal; resumable) or "failed" */
    long long seed;
    long long resume_step;    /**< -1: a new run */
    int threads;
    int formats;              /**< the snapshot formats, OUTPUT_* bits */
};

/** Write DIR/summary.json atomically: DEM2D_ERUN, with an error, when it cannot. */
int summary_write(const struct sim *s, const struct summary_info *in);
/** The summary's lines on f, the headline ("N steps of M particles in T s ...") last. */
void summary_print(const struct sim *s, const struct summary_info *in, FILE *f);

#endif

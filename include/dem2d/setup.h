/** @file setup.h
 * Building the initial system: the particle CSV reader and the generators
 * (hex lattice, random non-overlapping fill, random velocities). Problems
 * are reported through params_error as "FILE:LINE: column: problem".
 */
#ifndef DEM2D_SETUP_H
#define DEM2D_SETUP_H

#include <gsl/gsl_rng.h>
#include "dem2d/params.h"
#include "dem2d/particles.h"

/** Read a particle CSV with header x,y,radius,material[,vx,vy,omega,motion,group,id].
 * Every bad row is reported; DEM2D_EINPUT if any. */
int setup_read_csv(struct particles *pt, const struct materials *mt, const struct params *prm, const char *path,
                   struct params *errs);

/** Index of the [group.NAME] section of that name, -1 if none. */
int setup_group_index(const struct params *prm, const char *name);

/** Add the particles of one [particles.NAME] block. */
int setup_generate(struct particles *pt, const struct materials *mt, const struct params *prm,
                   const struct param_section *block, gsl_rng *rng, struct params *errs);

/** Check a particle against the domain: a disk must lie wholly inside along
 * a wall; along a periodic axis its centre is wrapped into [min, max). */
int setup_place(const struct domain_params *dom, double *x, double *y, double r);

#endif

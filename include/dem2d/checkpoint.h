/** @file checkpoint.h
 * Checkpoints: the complete state of a run in one HDF5 file,
 * DIR/checkpoints/ckpt_<step>.h5, from which `dem2d --resume DIR` goes on
 * bit for bit as if the run had never stopped.
 *
 * The state is everything a step reads: the particles in their memory order
 * (with the forces of the last evaluation, which the next half kick uses),
 * the positions of the last neighbour-list build (the lists are rebuilt from
 * them exactly as they were), both tables of contact history, the walls and
 * their servo state, the groups and their measurements, the random
 * generator, the step, time and time step, and the cumulative energy
 * accounts. Each file is written under a temporary name, fsynced and
 * renamed; every dataset carries a Fletcher-32 checksum and the file a
 * `complete` attribute written last, so a damaged or truncated checkpoint
 * is recognised and the one before it used. The two newest are kept.
 */
#ifndef DEM2D_CHECKPOINT_H
#define DEM2D_CHECKPOINT_H

#include "dem2d/sim.h"

/** An open, verified checkpoint. */
struct checkpoint {
    char *path;
    long long step;
    char *config;   /**< the resolved configuration it was written under */
    long long h;    /**< the HDF5 file (hid_t) */
};

/** Write the state of s as DIR/checkpoints/ckpt_<step>.h5 and remove all
 * but the two newest checkpoints. DEM2D_ERUN on a write error (the earlier
 * checkpoints are then untouched). */
int checkpoint_write(const struct sim *s, const char *dir, const char *config_text);

/** Open the newest checkpoint in DIR/checkpoints that reads back whole,
 * saying which damaged ones it skipped. DEM2D_EINPUT when there is none. */
int checkpoint_open(struct checkpoint *ck, const char *dir);
void checkpoint_close(struct checkpoint *ck);

/** The particles, in the order they had in memory (used by sim_init in
 * place of the particle file and the generators). */
int checkpoint_read_particles(const struct checkpoint *ck, struct particles *p);

/** Everything else, into a system that sim_init built from the same
 * configuration and checkpoint_read_particles; then the neighbour lists
 * are rebuilt as they were at their last build. */
int checkpoint_restore(const struct checkpoint *ck, struct sim *s);

#endif

/** @file checkpoint.h
 * Checkpoints: the complete state of a run in one HDF5 file,
 * DIR/checkpoints/ckpt_<step>.h5, from which `dem2d --resume DIR` goes on
 * bit for bit as if the run had never stopped, and from which a new run can
 * start ([particles] from).
 *
 * What the state is, the run says (sim_state: a list of named arrays,
 * state.h); the checkpoint writes every array of the list as a dataset of
 * that path and reads them back by name, knowing nothing of the modules
 * that own them.
 *
 * A checkpoint is verified whole, or not used (format "dem2d checkpoint
 * 3"). Each file is written under a temporary name of its own
 * (.ckpt_<step>.h5.<pid>.tmp), closed, given its sum block (the file's
 * length and the CRC-32C of all its bytes after the block, in the HDF5 user
 * block: h5util.h), fsynced and renamed. Reading checks, before HDF5 reads a
 * byte, the length and the checksum; then the format, the `complete`
 * attribute written last, every dataset's extent and chunks against the
 * file's length (before anything is allocated), every dataset read back
 * (each chunk also carries a Fletcher-32 sum) and the step against the file
 * name. A file that fails any of these, or has no sum block (damaged, or
 * written by a dem2d older than format 3), is passed over with a warning
 * naming it and what is wrong, and the one before it is used. The two
 * newest are kept; a checkpoint of a later step than the one just written
 * (one a resume passed over) is removed.
 */
#ifndef DEM2D_CHECKPOINT_H
#define DEM2D_CHECKPOINT_H

#include "dem2d/state.h"

/** An open, verified checkpoint. */
struct checkpoint {
    char *path;
    long long step;
    char *config;   /**< the resolved configuration it was written under */
    long long h;    /**< the HDF5 file (hid_t) */
    int quiet;      /**< the state source does not print what is wrong, only keeps it in why */
    char why[512];  /**< what the state source found wrong last */
    char kernels[16];      /**< the pair kernels' set that wrote it ("" when it says none) */
    long long threads;     /**< the thread count that wrote it (-1 when it says none) */
    int other_format;      /**< checkpoint_open_below: how many it passed over were of another format */
    char format_seen[64];  /**< the last such format */
};

/** The format this dem2d writes and reads ("dem2d checkpoint N"). */
const char *checkpoint_format(void);

/** Write the arrays of st as DIR/checkpoints/ckpt_<step>.h5 and remove all
 * but the two newest checkpoints. DEM2D_ERUN on a write error (the earlier
 * checkpoints are then untouched). */
int checkpoint_write(const struct state *st, const char *dir, long long step, const char *config_text,
                     const char *kernels, int threads);

/** Open the newest checkpoint in DIR/checkpoints that is verified whole,
 * warning of each damaged one it skipped and what is wrong with it.
 * DEM2D_EINPUT when there is none (the caller says so). */
int checkpoint_open(struct checkpoint *ck, const char *dir);
/** The same among the checkpoints before step below. */
int checkpoint_open_below(struct checkpoint *ck, const char *dir, long long below);
/** Open one checkpoint file, verified whole; DEM2D_EINPUT, silently, when
 * it is not one (damaged, incomplete or another kind of file), with what is
 * wrong in ck->why. */
int checkpoint_open_file(struct checkpoint *ck, const char *path);
void checkpoint_close(struct checkpoint *ck);

/** The checkpoint as a source of saved state (state.h). */
struct state_source checkpoint_source(struct checkpoint *ck);

#endif

/** @file output.h
 * The writer interface: every backend implements open, write snapshot,
 * write log row and close (a NULL member means "not written by this
 * backend"); the engine talks only to output_*, which calls each backend
 * in turn. Layout of the files: docs/output.md.
 */
#ifndef DEM2D_OUTPUT_H
#define DEM2D_OUTPUT_H

#include <stddef.h>
#include "dem2d/materials.h"
#include "dem2d/particles.h"

/** What a backend knows of the run. */
struct output_run {
    const char *dir;          /**< the output directory, already created */
    const char *config_text;  /**< the resolved configuration (INI) */
    long long seed;
    const char *version;
    const struct materials *mt;
    const char *const *columns;  /**< names of the energy log columns */
    size_t n_columns;
    long long resume_step;    /**< -1: a new run; else a resumed one, whose files keep what is up to this step */
};

struct output_frame {
    long long step;
    double time;
    const struct particles *p;
    const size_t *order;      /**< write particle order[k] k-th (by id), NULL: as stored */
    double xmin, xmax, ymin, ymax;  /**< the box: positions go out wrapped into it ... */
    int wrap_x, wrap_y;             /**< ... along its periodic axes */
};

/** One row of the energy log: a value per column of output_run. */
struct output_log_row {
    const double *values;
};

/** Rows of a layered probe: at each step, the force on each layer. */
struct output_layers {
    const char *group;        /**< the group's NAME */
    size_t n_layers, n_rows;
    const double *y_edges;    /**< n_layers + 1 layer bounds at the start [m] */
    const long long *step;    /**< n_rows */
    const double *time;       /**< n_rows */
    const double *fx, *fy, *fxa, *fya;  /**< n_rows x n_layers, row-major [N] */
};

struct output_backend {
    const char *name;
    size_t state_size;
    int (*open)(void *state, const struct output_run *run);
    int (*write_snapshot)(void *state, const struct output_run *run, const struct output_frame *f);
    int (*write_log)(void *state, const struct output_run *run, const struct output_log_row *row);
    int (*write_layers)(void *state, const struct output_run *run, const struct output_layers *rows);
    int (*close)(void *state);
};

extern const struct output_backend output_hdf5_backend;
extern const struct output_backend output_csv_backend;

struct output {
    struct output_run run;
    char *dir;
    size_t n;
    const struct output_backend *backend[4];
    void *state[4];
};

/** Check, and with force clear, the output directory. An existing one that
 * holds results (energy.csv, config.ini, snapshots/) is refused without
 * force: DEM2D_EINPUT. Creates nothing. */
int output_check_dir(const char *dir, int force);
/** Create the directory, write config.ini atomically and open the backends.
 * With resume_step >= 0 the directory holds a run resumed at that step:
 * what its files hold after that step is removed and writing appends. */
int output_open(struct output *o, const char *dir, const char *config_text, long long seed,
                const struct materials *mt, const char *const *columns, size_t n_columns, long long resume_step);
int output_snapshot(struct output *o, const struct output_frame *f);
int output_log(struct output *o, const struct output_log_row *row);
int output_layers(struct output *o, const struct output_layers *rows);
/** Close every backend; safe on a zeroed or half-opened struct. */
int output_close(struct output *o);

/** Write a file atomically: a temporary name beside it, fsync, rename,
 * fsync of the directory. Used by backends for small files. */
int output_write_file_atomic(const char *dir, const char *name, const char *text);
/** fsync a path (a file or a directory). */
int output_fsync_path(const char *path);

/** A string / scalar attribute on an HDF5 object (ids as long long, so
 * that this header needs no hdf5.h); 0 or -1. */
int output_h5_attr_string(long long loc, const char *name, const char *value);
int output_h5_attr_scalar(long long loc, const char *name, long long type, const void *value);

/** Call before anything else of HDF5 (see output.c). */
void output_h5_init(void);

/** An HDF5 file created at tmp_path (an id, negative on failure), to be
 * finished by output_h5_finish_file: close, fsync, rename to final_path,
 * fsync dir. On failure the temporary file is removed and nothing bears the
 * final name, so a kill or a full disk never leaves a damaged file under it.
 * `what` names the file in messages ("snapshot", "checkpoint"). */
long long output_h5_create_file(const char *tmp_path);
int output_h5_finish_file(long long file, const char *tmp_path, const char *final_path, const char *dir,
                          const char *what);

/** An HDF5 file kept in memory (the core driver, no backing store), named
 * after the file it stands for (names must differ while open; nothing is
 * written there): an id, negative on failure. Used for probes.h5, which is
 * appended to during the run and written out whole each time. */
long long output_h5_create(const char *name);
/** Open an HDF5 file on disk into memory (the core driver): changes stay in
 * memory until output_h5_write_image. */
long long output_h5_open_memory(const char *path);
/** Write an in-memory file's bytes to tmp_path with write(2), fsync,
 * rename to final_path and fsync dir, leaving it open. */
int output_h5_write_image(long long file, const char *tmp_path, const char *final_path, const char *dir,
                          const char *what);

#endif

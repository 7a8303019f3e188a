/** @file output.h
 * The writer interface: every backend implements open, write snapshot,
 * write log row and close (a NULL member means "not written by this
 * backend"); the engine talks only to output_*, which calls each backend
 * in turn. Layout of the files: docs/output.md.
 */
#ifndef DEM2D_OUTPUT_H
#define DEM2D_OUTPUT_H

#include <stddef.h>
#include <stdio.h>
#include "dem2d/materials.h"
#include "dem2d/particles.h"

/** What a backend knows of the run. */
struct output_run {
    const char *dir;          /**< the output directory (created by output_open) */
    const char *config_text;  /**< the resolved configuration (INI) */
    long long seed;
    const char *version;
    const char *kernels;      /**< the pair kernels' instruction set (kernels.h), e.g. "avx2" */
    int formats;              /**< the snapshot formats (OUTPUT_* bits of params.h; 0: hdf5) */
    const struct materials *mt;
    const char *const *group_names;  /**< the [group.NAME]s, by group index */
    size_t n_groups;
    /* the energy log columns: name, unit, role (state, out, in, wall, probe), meaning */
    const char *const *columns, *const *units, *const *roles, *const *meanings;
    size_t n_columns;
    long long resume_step;    /**< -1: a new run; else a resumed one, whose files keep what is up to this step */
    long long resume_log_step; /**< a resumed run: the step of the last log row before its checkpoint (-1: none) */
};

struct output_frame {
    long long step;
    double time;
    const struct particles *p;
    const size_t *order;      /**< write particle order[k] k-th (by id), NULL: as stored */
    double xmin, xmax, ymin, ymax;  /**< the box: positions go out wrapped into it ... */
    int wrap_x, wrap_y;             /**< ... along its periodic axes */
    double gravity_x, gravity_y;    /**< [m/s^2]: the written force includes m g */
};

/** The real-valued fields of a frame's particles, as every snapshot format
 * writes them. */
enum output_field {
    OUTPUT_X, OUTPUT_Y, OUTPUT_VX, OUTPUT_VY, OUTPUT_OMEGA, OUTPUT_RADIUS, OUTPUT_PE, OUTPUT_FX, OUTPUT_FY
};
/** One field of the frame's n particles, in the frame's order, into out:
 * positions wrapped into the box along its periodic axes (between list
 * builds a disk moves on across a periodic edge), the force that of pairs,
 * walls and edges (elastic, shear and contact damping) and gravity (the
 * local and viscous damping that the kicks apply from the velocity are not
 * in it). */
void output_frame_field(const struct output_frame *f, enum output_field which, double *out);
/** The particle of the frame's k-th place. */
#define OUTPUT_AT(f, k) ((f)->order ? (f)->order[k] : (k))

/** One row of the energy log: a value per column of output_run. */
struct output_log_row {
    long long step;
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
    /** A resumed run: check that its files can be resumed, changing nothing
     * (called for every backend before any backend opens). */
    int (*check)(void *state, const struct output_run *run);
    int (*open)(void *state, const struct output_run *run);
    int (*write_snapshot)(void *state, const struct output_run *run, const struct output_frame *f);
    int (*write_log)(void *state, const struct output_run *run, const struct output_log_row *row);
    int (*write_layers)(void *state, const struct output_run *run, const struct output_layers *rows);
    /** Make everything written so far durable (fsync). */
    int (*sync)(void *state);
    int (*close)(void *state);
};

extern const struct output_backend output_hdf5_backend;
extern const struct output_backend output_csv_backend;
extern const struct output_backend output_vtk_backend;
extern const struct output_backend output_xyz_backend;

struct output {
    struct output_run run;
    char *dir;
    size_t n;
    const struct output_backend *backend[5];
    void *state[5];
    long long last_log_step;  /**< the step of the last log row written (-1: none) */
};

/** Check the output directory. An existing one that holds results (any
 * file or folder a run writes) is refused without force: DEM2D_EINPUT.
 * With force and clear, everything an earlier run left there is removed
 * (its log, config, probe rows, snapshots, checkpoints and temporary
 * files), so that nothing of it can be taken for the new run's; other files
 * are left alone. Creates nothing. *holds (when not NULL): 1 where it held
 * results, else 0. */
int output_check_dir(const char *dir, int force, int clear, int *holds);
/** One writer per run directory: an exclusive lock on DIR/.dem2d.lock
 * (flock; a POSIX lock where the file system has no flock), taken before
 * anything in DIR is read for a resume or removed by --force, and held
 * until the run ends (the process's exit releases it, a kill included).
 * The file holds the holder's pid and host, for the message of a run
 * refused. On a file system that locks nothing (no flock, no POSIX
 * locks) a warning says that nothing keeps a second writer out, and the
 * run goes on. */
struct output_lock {
    int fd;
};
/** Create dir (and its parents) and lock it: DEM2D_EINPUT, with a message
 * naming the holder, when another process holds it. */
int output_lock(struct output_lock *l, const char *dir);
void output_unlock(struct output_lock *l);
/** Whether another process holds dir's lock (with a message if so),
 * before a run or --check looks at what dir holds. It takes a shared lock
 * for a moment; output_lock waits such a moment out. */
int output_in_use(const char *dir);

/** Create run->dir, write config.ini atomically and open the backends.
 * With run->resume_step >= 0 the directory holds a run resumed at that
 * step: every backend first checks that its files can be resumed
 * (DEM2D_EINPUT, with nothing changed, when not), then what the files hold
 * after that step is removed and writing appends. The strings of run must
 * outlive o. */
int output_open(struct output *o, const struct output_run *run);
int output_snapshot(struct output *o, const struct output_frame *f);
int output_log(struct output *o, const struct output_log_row *row);
int output_layers(struct output *o, const struct output_layers *rows);
/** Make every file written so far durable, before a checkpoint is
 * published; *log_step: the step of the last log row (-1: none). */
int output_sync(struct output *o, long long *log_step);
/** Close every backend; safe on a zeroed or half-opened struct. */
int output_close(struct output *o);

/** What DIR/energy.csv holds: its header and complete rows, in rising
 * steps up to a step, and what follows them (a row cut short, NUL bytes,
 * later steps) not counted. */
struct output_log_scan {
    long long rows, last_step;  /**< last_step -1: no row */
    long long bytes;            /**< of the header and those rows */
};
/** Scan DIR/energy.csv up to step upto; its header must be want_header
 * (with the newline) unless NULL. DEM2D_EINPUT, with a message, when the
 * file is missing or has no such header. */
int output_log_scan(const char *dir, const char *want_header, long long upto, struct output_log_scan *sc);

/** Write a file atomically: a temporary name beside it, fsync, rename,
 * fsync of the directory. Used by backends for small files. */
int output_write_file_atomic(const char *dir, const char *name, const char *text);
/** A resumed run: remove from folder the snapshots snap_<S><ext> of a step
 * S after step, and the temporary files (.snap_*.tmp) a killed writer left
 * there; DEM2D_ERUN, naming the file, when one cannot go. */
int output_remove_after(const char *folder, const char *ext, long long step);
/** A resumed run's check: DIR/folder, if there, is a folder (DEM2D_EINPUT,
 * with an error, when not). */
int output_check_folder(const struct output_run *run, const char *folder);
/** A snapshot folder DIR/folder, created (or there) and, for a resumed
 * run, emptied of what output_remove_after removes; its path (to free) in
 * *path. */
int output_open_folder(const struct output_run *run, const char *folder, const char *ext, char **path);
/** The same, streamed: begin opens DIR/.NAME.<pid>.tmp (NULL, with an
 * error, when it cannot), the caller writes to the FILE, commit makes it
 * DIR/NAME (DEM2D_ERUN, with an error naming the file, when any write
 * failed: a full disk leaves the earlier file), abort removes it. */
struct output_atomic {
    FILE *f;
    const char *dir;
    struct textbuf tmp, fin;
};
FILE *output_atomic_begin(struct output_atomic *a, const char *dir, const char *name);
int output_atomic_commit(struct output_atomic *a);
void output_atomic_abort(struct output_atomic *a);
#endif

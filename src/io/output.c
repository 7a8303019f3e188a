/** @file output.c
 * The output directory and the dispatch to the writer backends. */
#include "dem2d/output.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <time.h>
#include <sys/stat.h>
#include <unistd.h>

#include "dem2d/params.h"
#include "dem2d_version.h"

static int remove_in(const char *dir, const char *name)
{
    struct textbuf b = {0};
    int rc = DEM2D_OK;
    textbuf_printf(&b, "%s/%s", dir, name);
    if (!b.s)
        return DEM2D_ERUN;
    if (unlink(b.s) != 0 && errno != ENOENT) {
        DEM2D_ERROR("%s: cannot remove: %s", b.s, strerror(errno));
        rc = DEM2D_ERUN;
    }
    textbuf_free(&b);
    return rc;
}

/* What a run writes at the top of its directory, and in its folders (by
 * the names' prefixes). The temporary files beside them are named
 * ".NAME.<pid>.tmp" (unique per process); older versions' too. */
static const char *const run_files[] = {
    "config.ini", "energy.csv", "energy_columns.csv", "probes.h5", "energy.csv.resume.tmp", "snapshots.pvd",
    "summary.json",
    "report.html", /* dem2d-analysis report's page of the run: stale once the run is replaced */
};
static const struct {
    const char *folder, *prefix[2];
} run_folders[] = {{"snapshots", {"snap_", ".snap_"}},
                   {"checkpoints", {"ckpt_", ".ckpt_"}},
                   {"vtk", {"snap_", ".snap_"}},
                   {"xyz", {"snap_", ".snap_"}}};
#define N_OF(a) (sizeof(a) / sizeof((a)[0]))

/* What a sweep does. */
enum sweep { SWEEP_LOOK, SWEEP_CLEAR, SWEEP_TEMPORARIES };

static int ends_tmp(const char *name)
{
    size_t n = strlen(name);
    return n > 4 && strcmp(name + n - 4, ".tmp") == 0;
}

/* Remove (clear: SWEEP_CLEAR; SWEEP_TEMPORARIES: only the temporary files)
 * or look for (SWEEP_LOOK: *found) the run's files in one folder of dir. */
static int sweep_folder(const char *dir, size_t k, int clear, int *found)
{
    struct textbuf b = {0};
    DIR *d;
    struct dirent *e;
    int rc = DEM2D_OK;
    textbuf_printf(&b, "%s/%s", dir, run_folders[k].folder);
    if (!b.s)
        return DEM2D_ERUN;
    if (!(d = opendir(b.s))) {
        int gone = errno == ENOENT || errno == ENOTDIR;
        if (!gone)
            DEM2D_ERROR("%s: cannot open: %s", b.s, strerror(errno));
        textbuf_free(&b);
        return gone ? DEM2D_OK : DEM2D_ERUN;
    }
    *found = 1; /* the folder itself is a run's */
    while ((e = readdir(d)) != NULL && rc == DEM2D_OK) {
        int tmp = strncmp(e->d_name, run_folders[k].prefix[1], strlen(run_folders[k].prefix[1])) == 0;
        if ((clear == SWEEP_CLEAR && (tmp || strncmp(e->d_name, run_folders[k].prefix[0],
                                                     strlen(run_folders[k].prefix[0])) == 0)) ||
            (clear == SWEEP_TEMPORARIES && tmp && ends_tmp(e->d_name)))
            rc = remove_in(b.s, e->d_name);
    }
    closedir(d);
    textbuf_free(&b);
    return rc;
}

static int make_dirs(const char *dir);

/* A temporary file of a run at the top of its directory: ".NAME.*.tmp"
 * for a NAME of run_files. */
static int is_run_temporary(const char *name)
{
    size_t k, len = strlen(name);
    if (name[0] != '.' || len < 5 || strcmp(name + len - 4, ".tmp") != 0)
        return 0;
    for (k = 0; k < N_OF(run_files); k++) {
        size_t n = strlen(run_files[k]);
        if (strncmp(name + 1, run_files[k], n) == 0 && name[1 + n] == '.')
            return 1;
    }
    return 0;
}

/* The run's files at the top of dir: look for them (*found) or remove them. */
static int sweep_top(const char *dir, int clear, int *found)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    size_t k;
    int rc = DEM2D_OK;
    if (!d) {
        DEM2D_ERROR("%s: cannot open: %s", dir, strerror(errno));
        return DEM2D_ERUN;
    }
    while ((e = readdir(d)) != NULL && rc == DEM2D_OK) {
        int ours = is_run_temporary(e->d_name);
        for (k = 0; k < N_OF(run_files) && !ours; k++)
            ours = strcmp(e->d_name, run_files[k]) == 0;
        if ((ours && clear == SWEEP_CLEAR) || (clear == SWEEP_TEMPORARIES && is_run_temporary(e->d_name)))
            rc = remove_in(dir, e->d_name);
        *found |= ours;
    }
    closedir(d);
    return rc;
}

int output_check_dir(const char *dir, int force, int clear, int *holds)
{
    struct stat st;
    size_t k;
    int found = 0;
    if (holds)
        *holds = 0;
    if (stat(dir, &st) != 0)
        return DEM2D_OK;
    if (!S_ISDIR(st.st_mode)) {
        DEM2D_ERROR("%s: exists and is not a directory", dir);
        return DEM2D_EINPUT;
    }
    if (sweep_top(dir, SWEEP_LOOK, &found) != DEM2D_OK)
        return DEM2D_ERUN;
    for (k = 0; k < N_OF(run_folders); k++)
        if (sweep_folder(dir, k, SWEEP_LOOK, &found) != DEM2D_OK)
            return DEM2D_ERUN;
    if (holds)
        *holds = found;
    if (!found)
        return DEM2D_OK;
    if (!force) {
        DEM2D_ERROR("%s: holds the results of an earlier run; use --force to replace them, "
                    "or -o to choose another directory", dir);
        return DEM2D_EINPUT;
    }
    if (!clear)
        return DEM2D_OK;
    /* nothing of the old run may stay for a later --resume to take as the new one's */
    for (k = 0; k < N_OF(run_folders); k++)
        if (sweep_folder(dir, k, SWEEP_CLEAR, &found) != DEM2D_OK)
            return DEM2D_ERUN;
    return sweep_top(dir, SWEEP_CLEAR, &found);
}

/* ------------------------------------------------------------ the lock */

#define LOCK_NAME ".dem2d.lock"

/* The holder's line of the lock file ("pid PID on HOST since ..."), or "". */
static void lock_holder(int fd, char *out, size_t size)
{
    ssize_t n = pread(fd, out, size - 1, 0);
    char *nl;
    out[n > 0 ? n : 0] = '\0';
    if ((nl = strchr(out, '\n')) != NULL)
        *nl = '\0';
}

static void refuse_busy(const char *dir, int fd)
{
    char who[256];
    lock_holder(fd, who, sizeof who);
    DEM2D_ERROR("%s: another dem2d is writing there (%s); one run at a time writes a directory: wait for it "
                "to end, stop it (kill -TERM, then --resume), or choose another directory with -o",
                dir, who[0] ? who : "its pid is not written yet");
}

/* flock, or on file systems without it (ENOLCK, ENOSYS, EOPNOTSUPP:
 * Lustre without -o flock, some FUSE and SMB mounts) a POSIX lock; 0
 * locked, 1 held by another process, -1 no lock possible (errno). */
static int try_lock(int fd, int exclusive)
{
    struct flock fl;
    if (flock(fd, (exclusive ? LOCK_EX : LOCK_SH) | LOCK_NB) == 0)
        return 0;
    if (errno == EWOULDBLOCK)
        return 1;
    if (errno != ENOLCK && errno != ENOSYS && errno != EOPNOTSUPP && errno != EINVAL)
        return -1;
    memset(&fl, 0, sizeof fl);
    fl.l_type = exclusive ? F_WRLCK : F_RDLCK;
    fl.l_whence = SEEK_SET;
    if (fcntl(fd, F_SETLK, &fl) == 0)
        return 0;
    return errno == EACCES || errno == EAGAIN ? 1 : -1;
}

int output_in_use(const char *dir)
{
    struct textbuf b = {0};
    int fd, r;
    textbuf_printf(&b, "%s/" LOCK_NAME, dir);
    fd = b.s ? open(b.s, O_RDONLY | O_CLOEXEC) : -1;
    textbuf_free(&b);
    if (fd < 0)
        return 0;
    r = try_lock(fd, 0);
    if (r == 1)
        refuse_busy(dir, fd);
    close(fd);
    return r == 1;
}

int output_lock(struct output_lock *l, const char *dir)
{
    struct textbuf b = {0};
    char host[128] = "";
    int r, tries;
    l->fd = -1;
    if (make_dirs(dir) != DEM2D_OK)
        return DEM2D_ERUN;
    textbuf_printf(&b, "%s/" LOCK_NAME, dir);
    if (!b.s)
        return DEM2D_ERUN;
    l->fd = open(b.s, O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (l->fd < 0) {
        DEM2D_ERROR("%s: cannot create the lock file: %s", b.s, strerror(errno));
        textbuf_free(&b);
        return DEM2D_ERUN;
    }
    /* a --check's probe holds the lock for a moment: wait that out (0.2 s) */
    for (tries = 0; (r = try_lock(l->fd, 1)) == 1 && tries < 20; tries++) {
        struct timespec ms10 = {0, 10 * 1000 * 1000};
        nanosleep(&ms10, NULL);
    }
    if (r == 1)
        refuse_busy(dir, l->fd);
    else if (r < 0)
        DEM2D_WARN("%s: the file system locks no files (%s): nothing keeps a second dem2d from writing into %s "
                   "at the same time",
                   b.s, strerror(errno), dir);
    textbuf_free(&b);
    if (r == 1) {
        output_unlock(l);
        return DEM2D_EINPUT;
    }
    gethostname(host, sizeof host - 1);
    {
        char line[256];
        int n = snprintf(line, sizeof line, "pid %ld on %s\n", (long)getpid(), host);
        /* who holds it, for the message of a run refused; the lock is what counts */
        if (ftruncate(l->fd, 0) != 0 || pwrite(l->fd, line, (size_t)n, 0) != n)
            DEM2D_WARN("%s/" LOCK_NAME ": cannot write the pid into the lock file: %s", dir, strerror(errno));
    }
    return DEM2D_OK;
}

void output_unlock(struct output_lock *l)
{
    /* the file stays: removing it would let a third process lock a new
     * file while a second still waits on the old one */
    if (l->fd >= 0)
        close(l->fd);
    l->fd = -1;
}

static int make_dirs(const char *dir)
{
    char *s, *c;
    int rc = DEM2D_OK;
    if (!dir[0]) {
        DEM2D_ERROR("the output directory is an empty name");
        return DEM2D_EINPUT;
    }
    if (!(s = util_strdup(dir)))
        return DEM2D_ERUN;
    for (c = s + 1;; c++) {
        if (*c == '/' || *c == '\0') {
            char keep = *c;
            *c = '\0';
            if (mkdir(s, 0777) != 0 && errno != EEXIST) {
                DEM2D_ERROR("%s: cannot create directory: %s", s, strerror(errno));
                rc = DEM2D_ERUN;
                break;
            }
            *c = keep;
            if (!keep)
                break;
        }
    }
    free(s);
    return rc;
}

FILE *output_atomic_begin(struct output_atomic *a, const char *dir, const char *name)
{
    memset(a, 0, sizeof *a);
    a->dir = dir;
    textbuf_printf(&a->tmp, "%s/.%s.%ld.tmp", dir, name, (long)getpid());
    textbuf_printf(&a->fin, "%s/%s", dir, name);
    if (!a->tmp.s || !a->fin.s) {
        output_atomic_abort(a);
        return NULL;
    }
    if (!(a->f = fopen(a->tmp.s, "wb"))) {
        DEM2D_ERROR("%s: cannot write: %s", a->tmp.s, strerror(errno));
        output_atomic_abort(a);
    }
    return a->f;
}

int output_atomic_commit(struct output_atomic *a)
{
    int rc = DEM2D_ERUN;
    if (!a->f)
        goto done;
    if (ferror(a->f) || fflush(a->f) != 0 || fsync(fileno(a->f)) != 0) {
        DEM2D_ERROR("%s: write failed: %s", a->tmp.s, errno ? strerror(errno) : "an I/O error");
        goto done;
    }
    if (fclose(a->f) != 0) {
        a->f = NULL;
        DEM2D_ERROR("%s: write failed: %s", a->tmp.s, strerror(errno));
        goto done;
    }
    a->f = NULL;
    if (rename(a->tmp.s, a->fin.s) != 0) {
        DEM2D_ERROR("%s: cannot rename into place: %s", a->fin.s, strerror(errno));
        goto done;
    }
    util_fsync_path(a->dir);
    rc = DEM2D_OK;
done:
    output_atomic_abort(a);
    return rc;
}

void output_atomic_abort(struct output_atomic *a)
{
    if (a->f) {
        fclose(a->f);
        a->f = NULL;
    }
    if (a->tmp.s)
        unlink(a->tmp.s); /* after a commit the name is gone: ENOENT */
    textbuf_free(&a->tmp);
    textbuf_free(&a->fin);
}

int output_remove_after(const char *folder, const char *ext, long long step)
{
    DIR *d = opendir(folder);
    struct dirent *e;
    struct textbuf path = {0};
    int rc = DEM2D_OK;
    if (!d) {
        DEM2D_ERROR("%s: cannot read: %s", folder, strerror(errno));
        return DEM2D_ERUN;
    }
    while ((e = readdir(d)) && rc == DEM2D_OK) {
        long long at;
        char tail[16];
        int tmp = strncmp(e->d_name, ".snap_", 6) == 0 && ends_tmp(e->d_name);
        if (!tmp && (sscanf(e->d_name, "snap_%lld%15s", &at, tail) != 2 || strcmp(tail, ext) != 0 || at <= step))
            continue;
        path.len = 0;
        textbuf_printf(&path, "%s/%s", folder, e->d_name);
        if (!path.s || unlink(path.s) != 0) {
            DEM2D_ERROR("%s: cannot remove a snapshot written after the checkpoint: %s", path.s ? path.s : "",
                        strerror(errno));
            rc = DEM2D_ERUN;
        }
    }
    closedir(d);
    textbuf_free(&path);
    return rc;
}

int output_check_folder(const struct output_run *run, const char *folder)
{
    struct textbuf b = {0};
    struct stat st;
    int rc = DEM2D_OK;
    textbuf_printf(&b, "%s/%s", run->dir, folder);
    if (!b.s)
        return DEM2D_ERUN;
    if (stat(b.s, &st) == 0 && !S_ISDIR(st.st_mode)) {
        DEM2D_ERROR("%s: is not a directory; not resuming", b.s);
        rc = DEM2D_EINPUT;
    }
    textbuf_free(&b);
    return rc;
}

int output_open_folder(const struct output_run *run, const char *folder, const char *ext, char **path)
{
    struct textbuf b = {0};
    int rc = DEM2D_OK;
    textbuf_printf(&b, "%s/%s", run->dir, folder);
    if (!b.s)
        return DEM2D_ERUN;
    if (mkdir(b.s, 0777) == 0)
        util_fsync_path(run->dir);
    else if (errno != EEXIST) {
        DEM2D_ERROR("%s: cannot create directory: %s", b.s, strerror(errno));
        rc = DEM2D_ERUN;
    }
    if (rc == DEM2D_OK && run->resume_step >= 0)
        rc = output_remove_after(b.s, ext, run->resume_step);
    if (rc != DEM2D_OK) {
        textbuf_free(&b);
        return rc;
    }
    *path = b.s;
    return DEM2D_OK;
}

int output_write_file_atomic(const char *dir, const char *name, const char *text)
{
    struct output_atomic a;
    FILE *f = output_atomic_begin(&a, dir, name);
    if (!f)
        return DEM2D_ERUN;
    errno = 0;
    fputs(text, f);
    return output_atomic_commit(&a);
}

int output_open(struct output *o, const struct output_run *run)
{
    size_t i;
    memset(o, 0, sizeof *o);
    o->run = *run;
    o->last_log_step = run->resume_step >= 0 ? run->resume_log_step : -1;
    o->dir = util_strdup(run->dir);
    if (!o->dir || make_dirs(run->dir) != DEM2D_OK)
        return DEM2D_ERUN;
    o->run.dir = o->dir;
    o->run.version = DEM2D_VERSION;
    o->backend[o->n++] = &output_hdf5_backend;
    o->backend[o->n++] = &output_csv_backend;
    if (run->formats & OUTPUT_VTK)
        o->backend[o->n++] = &output_vtk_backend;
    if (run->formats & OUTPUT_XYZ)
        o->backend[o->n++] = &output_xyz_backend;
    for (i = 0; i < o->n; i++)
        if (!(o->state[i] = util_calloc(1, o->backend[i]->state_size)))
            return DEM2D_ERUN;
    /* a resume changes nothing before everything it needs is there */
    for (i = 0; i < o->n && run->resume_step >= 0; i++)
        if (o->backend[i]->check) {
            int rc = o->backend[i]->check(o->state[i], &o->run);
            if (rc != DEM2D_OK)
                return rc;
        }
    /* the temporary files a killed writer left: under the lock, no other process writes them */
    if (run->resume_step >= 0) {
        int found = 0;
        if (sweep_top(run->dir, SWEEP_TEMPORARIES, &found) != DEM2D_OK ||
            sweep_folder(run->dir, 1, SWEEP_TEMPORARIES, &found) != DEM2D_OK)
            return DEM2D_ERUN;
    }
    if (output_write_file_atomic(run->dir, "config.ini", run->config_text) != DEM2D_OK)
        return DEM2D_ERUN;
    for (i = 0; i < o->n; i++)
        if (o->backend[i]->open && o->backend[i]->open(o->state[i], &o->run) != DEM2D_OK) {
            /* what it opened so far is closed; the later ones never opened */
            if (o->backend[i]->close)
                o->backend[i]->close(o->state[i]);
            for (; i < o->n; i++) {
                free(o->state[i]);
                o->state[i] = NULL;
            }
            return DEM2D_ERUN;
        }
    return DEM2D_OK;
}

void output_frame_field(const struct output_frame *f, enum output_field which, double *out)
{
    const struct particles *p = f->p;
    size_t k, n = p->n;
    switch (which) {
    case OUTPUT_FX:
    case OUTPUT_FY: {
        int c = which == OUTPUT_FY;
        const double *fc = c ? p->fy : p->fx, *fd = c ? p->fdy : p->fdx, g = c ? f->gravity_y : f->gravity_x;
        for (k = 0; k < n; k++) {
            size_t i = OUTPUT_AT(f, k);
            out[k] = fc[i] + (fd ? fd[i] : 0.0) + p->mass[i] * g;
        }
        return;
    }
    default: {
        const double *const src[] = {p->x, p->y, p->vx, p->vy, p->omega, p->radius, p->pe};
        const double *v = src[which];
        int wrap = (which == OUTPUT_X && f->wrap_x) || (which == OUTPUT_Y && f->wrap_y);
        double lo = which == OUTPUT_X ? f->xmin : f->ymin, hi = which == OUTPUT_X ? f->xmax : f->ymax;
        for (k = 0; k < n; k++)
            out[k] = v[OUTPUT_AT(f, k)];
        for (k = 0; k < n && wrap; k++)
            out[k] = isfinite(out[k]) ? util_wrap(out[k], lo, hi) : out[k];
        return;
    }
    }
}

int output_snapshot(struct output *o, const struct output_frame *f)
{
    size_t i;
    for (i = 0; i < o->n; i++)
        if (o->backend[i]->write_snapshot && o->backend[i]->write_snapshot(o->state[i], &o->run, f) != DEM2D_OK)
            return DEM2D_ERUN;
    return DEM2D_OK;
}

int output_log(struct output *o, const struct output_log_row *row)
{
    size_t i;
    for (i = 0; i < o->n; i++)
        if (o->backend[i]->write_log && o->backend[i]->write_log(o->state[i], &o->run, row) != DEM2D_OK)
            return DEM2D_ERUN;
    o->last_log_step = row->step;
    return DEM2D_OK;
}

int output_sync(struct output *o, long long *log_step)
{
    size_t i;
    for (i = 0; i < o->n; i++)
        if (o->state[i] && o->backend[i]->sync && o->backend[i]->sync(o->state[i]) != DEM2D_OK)
            return DEM2D_ERUN;
    *log_step = o->last_log_step;
    return DEM2D_OK;
}

int output_layers(struct output *o, const struct output_layers *rows)
{
    size_t i;
    for (i = 0; i < o->n; i++)
        if (o->backend[i]->write_layers && o->backend[i]->write_layers(o->state[i], &o->run, rows) != DEM2D_OK)
            return DEM2D_ERUN;
    return DEM2D_OK;
}

int output_close(struct output *o)
{
    size_t i;
    int rc = DEM2D_OK;
    for (i = 0; i < o->n; i++) {
        if (o->state[i] && o->backend[i]->close && o->backend[i]->close(o->state[i]) != DEM2D_OK)
            rc = DEM2D_ERUN;
        free(o->state[i]);
        o->state[i] = NULL;
    }
    free(o->dir);
    memset(o, 0, sizeof *o);
    return rc;
}

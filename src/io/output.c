/** @file output.c
 * The output directory and the dispatch to the writer backends. */
#include "dem2d/output.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <hdf5.h>

#include "dem2d_version.h"

static int exists(const char *dir, const char *name)
{
    struct textbuf b = {0};
    struct stat st;
    int r;
    textbuf_printf(&b, "%s/%s", dir, name);
    r = b.s && stat(b.s, &st) == 0;
    textbuf_free(&b);
    return r;
}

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

int output_check_dir(const char *dir, int force)
{
    struct stat st;
    if (stat(dir, &st) != 0)
        return DEM2D_OK;
    if (!S_ISDIR(st.st_mode)) {
        DEM2D_ERROR("%s: exists and is not a directory", dir);
        return DEM2D_EINPUT;
    }
    if (!exists(dir, "energy.csv") && !exists(dir, "config.ini") && !exists(dir, "snapshots") &&
        !exists(dir, "probes.h5"))
        return DEM2D_OK;
    if (!force) {
        DEM2D_ERROR("%s: holds the results of an earlier run; use --force to replace them, "
                    "or -o to choose another directory", dir);
        return DEM2D_EINPUT;
    }
    if (remove_in(dir, "energy.csv") || remove_in(dir, "config.ini"))
        return DEM2D_ERUN;
    if (exists(dir, "snapshots")) {
        struct textbuf b = {0};
        DIR *d;
        struct dirent *e;
        int rc = DEM2D_OK;
        textbuf_printf(&b, "%s/snapshots", dir);
        if (!b.s)
            return DEM2D_ERUN;
        d = opendir(b.s);
        if (!d) {
            DEM2D_ERROR("%s: cannot open: %s", b.s, strerror(errno));
            textbuf_free(&b);
            return DEM2D_ERUN;
        }
        if (remove_in(dir, "probes.h5"))
            rc = DEM2D_ERUN;
        while ((e = readdir(d)) != NULL && rc == DEM2D_OK)
            if (strncmp(e->d_name, "snap_", 5) == 0 || strncmp(e->d_name, ".snap_", 6) == 0)
                rc = remove_in(b.s, e->d_name);
        closedir(d);
        textbuf_free(&b);
        return rc;
    }
    return DEM2D_OK;
}

static int make_dirs(const char *dir)
{
    char *s = util_strdup(dir), *c;
    int rc = DEM2D_OK;
    if (!s)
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

int output_fsync_path(const char *path)
{
    int fd = open(path, O_RDONLY), rc = 0;
    if (fd < 0)
        return -1;
    if (fsync(fd) != 0 && errno != EINVAL)
        rc = -1;
    close(fd);
    return rc;
}

int output_write_file_atomic(const char *dir, const char *name, const char *text)
{
    struct textbuf tmp = {0}, fin = {0};
    FILE *f;
    int rc = DEM2D_ERUN;
    textbuf_printf(&tmp, "%s/.%s.tmp", dir, name);
    textbuf_printf(&fin, "%s/%s", dir, name);
    if (!tmp.s || !fin.s)
        goto done;
    f = fopen(tmp.s, "w");
    if (!f) {
        DEM2D_ERROR("%s: cannot write: %s", tmp.s, strerror(errno));
        goto done;
    }
    if (fputs(text, f) < 0 || fflush(f) != 0 || fsync(fileno(f)) != 0) {
        DEM2D_ERROR("%s: write failed: %s", tmp.s, strerror(errno));
        fclose(f);
        unlink(tmp.s);
        goto done;
    }
    if (fclose(f) != 0 || rename(tmp.s, fin.s) != 0) {
        DEM2D_ERROR("%s: write failed: %s", fin.s, strerror(errno));
        unlink(tmp.s);
        goto done;
    }
    output_fsync_path(dir);
    rc = DEM2D_OK;
done:
    textbuf_free(&tmp);
    textbuf_free(&fin);
    return rc;
}

int output_h5_attr_string(long long loc, const char *name, const char *value)
{
    hid_t t = H5Tcopy(H5T_C_S1), sp = H5Screate(H5S_SCALAR), a;
    herr_t st = -1;
    H5Tset_size(t, H5T_VARIABLE);
    H5Tset_cset(t, H5T_CSET_UTF8);
    a = H5Acreate2((hid_t)loc, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
    if (a >= 0) {
        st = H5Awrite(a, t, &value);
        H5Aclose(a);
    }
    H5Sclose(sp);
    H5Tclose(t);
    return st < 0 ? -1 : 0;
}

int output_h5_attr_scalar(long long loc, const char *name, long long type, const void *value)
{
    hid_t sp = H5Screate(H5S_SCALAR), a = H5Acreate2((hid_t)loc, name, (hid_t)type, sp, H5P_DEFAULT, H5P_DEFAULT);
    herr_t st = -1;
    if (a >= 0) {
        st = H5Awrite(a, (hid_t)type, value);
        H5Aclose(a);
    }
    H5Sclose(sp);
    return st < 0 ? -1 : 0;
}

void output_h5_init(void)
{
    /* A file whose close failed (a full disk) stays in the library's table,
     * and its clean-up at exit would touch it again and crash: dem2d closes
     * what it opened itself and leaves the rest to the end of the process. */
    H5dont_atexit();
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
}

/* A finished temporary file takes its final name: rename, then fsync of
 * the directory; on failure the temporary file goes. */
static int publish(const char *tmp_path, const char *final_path, const char *dir, const char *what)
{
    if (rename(tmp_path, final_path) != 0) {
        DEM2D_ERROR("%s: cannot rename the finished %s: %s", final_path, what, strerror(errno));
        unlink(tmp_path);
        return DEM2D_ERUN;
    }
    output_fsync_path(dir);
    return DEM2D_OK;
}

long long output_h5_create_file(const char *tmp_path)
{
    return (long long)H5Fcreate(tmp_path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
}

int output_h5_finish_file(long long file, const char *tmp_path, const char *final_path, const char *dir,
                          const char *what)
{
    errno = 0;
    if (H5Fclose((hid_t)file) < 0 || output_fsync_path(tmp_path) != 0) {
        DEM2D_ERROR("%s: writing the %s failed (disk full?): %s", final_path, what,
                    errno ? strerror(errno) : "HDF5 write error");
        unlink(tmp_path);
        return DEM2D_ERUN;
    }
    return publish(tmp_path, final_path, dir, what);
}

/* An in-memory file, new (path NULL: named name) or read whole from path:
 * the core driver, growing by 1 MiB, with no backing store, so the library
 * writes nothing to disk. */
static long long core_file(const char *name, const char *path)
{
    hid_t fapl = H5Pcreate(H5P_FILE_ACCESS), f = -1;
    if (fapl < 0)
        return -1;
    if (H5Pset_fapl_core(fapl, (size_t)1 << 20, 0) >= 0)
        f = path ? H5Fopen(path, H5F_ACC_RDWR, fapl) : H5Fcreate(name, H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
    H5Pclose(fapl);
    return (long long)f;
}

long long output_h5_create(const char *name)
{
    return core_file(name, NULL);
}

long long output_h5_open_memory(const char *path)
{
    return core_file(NULL, path);
}

int output_h5_write_image(long long file, const char *tmp_path, const char *final_path, const char *dir,
                          const char *what)
{
    hid_t f = (hid_t)file;
    ssize_t size;
    char *buf = NULL;
    size_t done = 0;
    int fd = -1, err = 0;
    if (H5Fflush(f, H5F_SCOPE_GLOBAL) < 0 || (size = H5Fget_file_image(f, NULL, 0)) <= 0 ||
        !(buf = malloc((size_t)size)) || H5Fget_file_image(f, buf, (size_t)size) != size) {
        DEM2D_ERROR("%s: building the %s in memory failed", final_path, what);
        free(buf);
        return DEM2D_ERUN;
    }
    if ((fd = open(tmp_path, O_WRONLY | O_CREAT | O_TRUNC, 0666)) < 0)
        err = 1;
    while (!err && done < (size_t)size) {
        ssize_t w = write(fd, buf + done, (size_t)size - done);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0) {
            if (w == 0)
                errno = ENOSPC;
            err = 1;
            break;
        }
        done += (size_t)w;
    }
    if (!err && fsync(fd) != 0)
        err = 1;
    if (fd >= 0 && close(fd) != 0 && !err)
        err = 1;
    free(buf);
    if (err) {
        DEM2D_ERROR("%s: writing the %s failed (disk full?): %s", final_path, what, strerror(errno));
        unlink(tmp_path);
        return DEM2D_ERUN;
    }
    return publish(tmp_path, final_path, dir, what);
}

int output_open(struct output *o, const char *dir, const char *config_text, long long seed,
                const struct materials *mt, const char *const *columns, size_t n_columns, long long resume_step)
{
    size_t i;
    memset(o, 0, sizeof *o);
    o->dir = util_strdup(dir);
    if (!o->dir || make_dirs(dir) != DEM2D_OK)
        return DEM2D_ERUN;
    o->run.dir = o->dir;
    o->run.config_text = config_text;
    o->run.seed = seed;
    o->run.version = DEM2D_VERSION;
    o->run.mt = mt;
    o->run.columns = columns;
    o->run.n_columns = n_columns;
    o->run.resume_step = resume_step;
    if (output_write_file_atomic(dir, "config.ini", config_text) != DEM2D_OK)
        return DEM2D_ERUN;
    o->backend[o->n++] = &output_hdf5_backend;
    o->backend[o->n++] = &output_csv_backend;
    for (i = 0; i < o->n; i++) {
        o->state[i] = util_calloc(1, o->backend[i]->state_size);
        if (!o->state[i])
            return DEM2D_ERUN;
        if (o->backend[i]->open && o->backend[i]->open(o->state[i], &o->run) != DEM2D_OK) {
            free(o->state[i]);
            o->state[i] = NULL;
            return DEM2D_ERUN;
        }
    }
    return DEM2D_OK;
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

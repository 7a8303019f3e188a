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

/* What a run writes at the top of its directory (temporary names
 * included), and in its folders (by the names' prefixes). */
static const char *const run_files[] = {
    "config.ini", ".config.ini.tmp", "energy.csv", "energy.csv.resume.tmp", "energy_columns.csv",
    ".energy_columns.csv.tmp", "probes.h5", ".probes.h5.tmp",
};
static const struct {
    const char *folder, *prefix[2];
} run_folders[] = {{"snapshots", {"snap_", ".snap_"}}, {"checkpoints", {"ckpt_", ".ckpt_"}}};
#define N_OF(a) (sizeof(a) / sizeof((a)[0]))

/* Remove (clear) or look for (!clear: *found) the run's files in one
 * folder of dir. */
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
    while ((e = readdir(d)) != NULL && rc == DEM2D_OK)
        if (clear && (strncmp(e->d_name, run_folders[k].prefix[0], strlen(run_folders[k].prefix[0])) == 0 ||
                      strncmp(e->d_name, run_folders[k].prefix[1], strlen(run_folders[k].prefix[1])) == 0))
            rc = remove_in(b.s, e->d_name);
    closedir(d);
    textbuf_free(&b);
    return rc;
}

int output_check_dir(const char *dir, int force, int clear)
{
    struct stat st;
    size_t k;
    int found = 0;
    if (stat(dir, &st) != 0)
        return DEM2D_OK;
    if (!S_ISDIR(st.st_mode)) {
        DEM2D_ERROR("%s: exists and is not a directory", dir);
        return DEM2D_EINPUT;
    }
    for (k = 0; k < N_OF(run_files); k++)
        found |= exists(dir, run_files[k]);
    for (k = 0; k < N_OF(run_folders); k++)
        if (sweep_folder(dir, k, 0, &found) != DEM2D_OK)
            return DEM2D_ERUN;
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
        if (sweep_folder(dir, k, 1, &found) != DEM2D_OK)
            return DEM2D_ERUN;
    for (k = 0; k < N_OF(run_files); k++)
        if (remove_in(dir, run_files[k]) != DEM2D_OK)
            return DEM2D_ERUN;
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
    util_fsync_path(dir);
    rc = DEM2D_OK;
done:
    textbuf_free(&tmp);
    textbuf_free(&fin);
    return rc;
}

int output_open(struct output *o, const struct output_run *run)
{
    size_t i;
    memset(o, 0, sizeof *o);
    o->run = *run;
    o->dir = util_strdup(run->dir);
    if (!o->dir || make_dirs(run->dir) != DEM2D_OK)
        return DEM2D_ERUN;
    o->run.dir = o->dir;
    o->run.version = DEM2D_VERSION;
    if (output_write_file_atomic(run->dir, "config.ini", run->config_text) != DEM2D_OK)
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

/** @file checkpoint.c
 * The state of a run in HDF5 (see checkpoint.h for what it holds and why).
 *
 * Layout of ckpt_<step>.h5: the sum block (h5util.h: the file's length and
 * the CRC-32C of its bytes, in the HDF5 user block); root attributes
 * format and version (fixed-length strings), step and, written last,
 * complete; the dataset config (the bytes of the resolved configuration);
 * then one 1-D dataset per array of the run's state description, at the
 * array's path ("particles/x", "walls/top/vx", ...). Every dataset is
 * chunked with a Fletcher-32 checksum; nothing is of variable length. Reading goes: the sum, then the format and completeness, the
 * sizes of every dataset against the file's length, every dataset read
 * back, the step against the file name; lengths and types of each array
 * are checked again as it is restored.
 */
#include "dem2d/checkpoint.h"

#include <dirent.h>
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "dem2d/h5util.h"
#include "dem2d/util.h"
#include "dem2d_version.h"

#define FORMAT "dem2d checkpoint 5"
#define KEEP 2

static hid_t mem_type(enum state_type t)
{
    switch (t) {
    case STATE_F64:
        return H5T_NATIVE_DOUBLE;
    case STATE_I64:
        return H5T_NATIVE_INT64;
    case STATE_I32:
        return H5T_NATIVE_INT32;
    case STATE_U8:
        break;
    }
    return H5T_NATIVE_UCHAR;
}

/* ------------------------------------------------------------ writing */

/* One array as a dataset at its path (groups made on the way), chunked
 * with a checksum. */
static int put(hid_t f, const struct state_item *it)
{
    hsize_t dims[1] = {(hsize_t)it->n}, chunk[1] = {(hsize_t)(it->n < 65536 ? it->n : 65536)};
    hid_t sp = H5Screate_simple(1, dims, NULL), dcpl = H5Pcreate(H5P_DATASET_CREATE);
    hid_t lcpl = H5Pcreate(H5P_LINK_CREATE), d;
    herr_t st = -1;
    H5Pset_create_intermediate_group(lcpl, 1);
    if (it->n > 0) {
        H5Pset_chunk(dcpl, 1, chunk);
        H5Pset_fletcher32(dcpl);
    }
    d = H5Dcreate2(f, it->name, mem_type(it->type), sp, lcpl, dcpl, H5P_DEFAULT);
    if (d >= 0) {
        st = it->n > 0 ? H5Dwrite(d, mem_type(it->type), H5S_ALL, H5S_ALL, H5P_DEFAULT, it->data) : 0;
        H5Dclose(d);
    }
    H5Pclose(lcpl);
    H5Pclose(dcpl);
    H5Sclose(sp);
    return st < 0;
}

struct ckpt_file {
    long long step;
    char *name;
};

static int cmp_step_desc(const void *a, const void *b)
{
    const struct ckpt_file *x = a, *y = b;
    return (x->step < y->step) - (x->step > y->step);
}

/* The checkpoint files of a directory, newest first; *n = 0 if none. */
static int list_checkpoints(const char *cdir, struct ckpt_file **out, size_t *n)
{
    DIR *d = opendir(cdir);
    struct dirent *e;
    size_t cap = 0;
    *out = NULL;
    *n = 0;
    if (!d)
        return errno == ENOENT ? DEM2D_OK : DEM2D_ERUN;
    while ((e = readdir(d))) {
        long long step;
        char tail[8];
        if (sscanf(e->d_name, "ckpt_%lld.%7s", &step, tail) != 2 || strcmp(tail, "h5") != 0)
            continue;
        if (*n == cap) {
            struct ckpt_file *q = util_realloc(*out, cap ? 2 * cap : 8, sizeof *q);
            if (!q)
                goto fail;
            *out = q;
            cap = cap ? 2 * cap : 8;
        }
        (*out)[*n].step = step;
        if (!((*out)[*n].name = util_strdup(e->d_name)))
            goto fail;
        (*n)++;
    }
    closedir(d);
    qsort(*out, *n, sizeof **out, cmp_step_desc);
    return DEM2D_OK;
fail:
    closedir(d);
    return DEM2D_ERUN;
}

static void free_list(struct ckpt_file *l, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++)
        free(l[i].name);
    free(l);
}

int checkpoint_write(const struct state *st, const char *dir, long long step, const char *config_text,
                     const char *kernels, int threads)
{
    long long n_threads = threads;
    struct textbuf cdir = {0}, tmp = {0}, fin = {0};
    struct state_item cfg;
    hid_t f;
    size_t k;
    int err = 0, rc = DEM2D_ERUN;
    long long complete = 1;
    textbuf_printf(&cdir, "%s/checkpoints", dir);
    /* the process id in the temporary name: two processes never share one */
    textbuf_printf(&tmp, "%s/checkpoints/.ckpt_%010lld.h5.%ld.tmp", dir, step, (long)getpid());
    textbuf_printf(&fin, "%s/checkpoints/ckpt_%010lld.h5", dir, step);
    if (!cdir.s || !tmp.s || !fin.s)
        goto done;
    if (mkdir(cdir.s, 0777) == 0)
        util_fsync_path(dir); /* the folder's entry is durable before any checkpoint in it */
    else if (errno != EEXIST) {
        DEM2D_ERROR("%s: cannot create directory: %s", cdir.s, strerror(errno));
        goto done;
    }
    {
        size_t bytes = strlen(config_text);
        for (k = 0; k < st->n; k++)
            bytes += st->item[k].n * 8;
        if (h5util_reserve(bytes, fin.s, "checkpoint") != DEM2D_OK) {
            DEM2D_ERROR("the earlier checkpoints in %s are kept", cdir.s);
            goto done;
        }
    }
    errno = 0;
    f = h5util_create_file(tmp.s);
    if (f < 0) {
        DEM2D_ERROR("%s: cannot create: %s", tmp.s, strerror(errno));
        goto done;
    }
    /* no variable-length strings (h5util_read_attr_string): the configuration,
     * which can outgrow an attribute, as a dataset of its bytes */
    err |= h5util_attr_fixed_string(f, "format", FORMAT) | h5util_attr_fixed_string(f, "version", DEM2D_VERSION);
    err |= h5util_attr_scalar(f, "step", H5T_NATIVE_LLONG, &step);
    /* what a resume elsewhere needs to know to say whether it can repeat the bits */
    err |= h5util_attr_fixed_string(f, "kernels", kernels) | h5util_attr_scalar(f, "threads", H5T_NATIVE_LLONG,
                                                                                 &n_threads);
    cfg.name = (char *)"config";
    cfg.type = STATE_U8;
    cfg.data = (void *)config_text;
    cfg.n = strlen(config_text);
    err |= put(f, &cfg);
    for (k = 0; k < st->n && !err; k++)
        err |= put(f, &st->item[k]);
    if (!err)
        err |= h5util_attr_scalar(f, "complete", H5T_NATIVE_LLONG, &complete);
    if (err) {
        DEM2D_ERROR("%s: writing the checkpoint failed (%s): %s", fin.s, h5util_cause(errno),
                    errno ? strerror(errno) : "HDF5 write error");
        H5Fclose(f);
        unlink(tmp.s);
        DEM2D_ERROR("the earlier checkpoints in %s are kept", cdir.s);
        goto done;
    }
    if (h5util_finish_file(f, tmp.s, fin.s, cdir.s, "checkpoint") != DEM2D_OK) {
        DEM2D_ERROR("the earlier checkpoints in %s are kept", cdir.s);
        goto done;
    }
    {
        /* keep the newest KEEP: the one just written and the one before it.
         * Any of a later step is one a resume passed over as damaged (it
         * resumes from the newest that verifies): it goes, not the intact
         * one before this. */
        struct ckpt_file *l;
        size_t n, i, kept = 0;
        if (list_checkpoints(cdir.s, &l, &n) == DEM2D_OK) {
            for (i = 0; i < n; i++) {
                struct textbuf old = {0};
                if (l[i].step <= step && kept++ < KEEP)
                    continue;
                textbuf_printf(&old, "%s/%s", cdir.s, l[i].name);
                if (old.s)
                    unlink(old.s);
                textbuf_free(&old);
            }
            free_list(l, n);
        }
    }
    rc = DEM2D_OK;
done:
    textbuf_free(&cdir);
    textbuf_free(&tmp);
    textbuf_free(&fin);
    return rc;
}

/* ------------------------------------------------------------ reading */

const char *checkpoint_format(void)
{
    return FORMAT;
}

/* A verified file (h5util_open_verified) as a checkpoint of this format:
 * 0, or 1 with what is wrong in why; 2 when it is a dem2d checkpoint of
 * another format (its format into other, of size other_size). */
static int verify(hid_t f, char *why, size_t size, char *other, size_t other_size)
{
    long long complete = 0;
    int bad = 1;
    char *format = h5util_read_attr_string(f, "format");
    if (!format)
        snprintf(why, size, "it has no format attribute of a fixed-length string: not a dem2d checkpoint of %s",
                 FORMAT);
    else if (strcmp(format, FORMAT) != 0) {
        snprintf(why, size, "it is a \"%.64s\", this dem2d reads \"%s\"", format, FORMAT);
        if (strncmp(format, "dem2d checkpoint ", 17) == 0) {
            snprintf(other, other_size, "%.48s", format);
            bad = 2;
        }
    }
    else if (h5util_read_attr_ll(f, "complete", &complete) != 0 || complete != 1)
        snprintf(why, size, "it is incomplete (no attribute complete = 1)");
    else if (h5util_check_sizes(f, 1, why, size) == 0) /* every dataset sized, then read back */
        bad = 0;
    free(format);
    return bad;
}

/* The configuration it was written under (the bytes of dataset config, of
 * a length already checked against the file), a new string; NULL when it
 * is missing or holds a NUL byte. */
static char *read_config(hid_t f)
{
    long long n = h5util_length(f, "config");
    char *text = n >= 0 ? util_calloc((size_t)n + 1, 1) : NULL;
    if (text && (h5util_read(f, "config", H5T_NATIVE_UCHAR, (size_t)n, text) != 0 || strlen(text) != (size_t)n)) {
        free(text);
        text = NULL;
    }
    return text;
}

/* Open and verify one file into ck: 0, or 1 with what is wrong in ck->why
 * when it is damaged or not a checkpoint. named_step: the step its file
 * name says (-1: any). */
static int open_one(struct checkpoint *ck, const char *path, long long named_step)
{
    char why[sizeof ck->why] = "";
    hid_t f = h5util_open_verified(path, why, sizeof why);
    int bad = f < 0 ? 1 : verify(f, why, sizeof why, ck->format_seen, sizeof ck->format_seen);
    if (bad) {
        if (f >= 0)
            H5Fclose(f);
        memcpy(ck->why, why, sizeof why);
        return bad;
    }
    ck->h = f;
    ck->path = util_strdup(path);
    ck->config = read_config(f);
    {
        char *k = h5util_read_attr_string(f, "kernels");
        snprintf(ck->kernels, sizeof ck->kernels, "%s", k ? k : "");
        free(k);
        if (h5util_read_attr_ll(f, "threads", &ck->threads) != 0)
            ck->threads = -1;
    }
    if (!ck->path || !ck->config)
        snprintf(why, sizeof why, "its dataset config is not the text of a configuration");
    else if (h5util_read_attr_ll(f, "step", &ck->step) != 0)
        snprintf(why, sizeof why, "its attribute step is not one integer");
    else if (named_step >= 0 && ck->step != named_step)
        snprintf(why, sizeof why, "its attribute step is %lld, its name says %lld", ck->step, named_step);
    if (why[0]) {
        checkpoint_close(ck);
        memcpy(ck->why, why, sizeof why);
        return 1;
    }
    return 0;
}

int checkpoint_open_file(struct checkpoint *ck, const char *path)
{
    memset(ck, 0, sizeof *ck);
    ck->h = -1;
    return open_one(ck, path, -1) ? DEM2D_EINPUT : DEM2D_OK;
}

int checkpoint_open(struct checkpoint *ck, const char *dir)
{
    return checkpoint_open_below(ck, dir, LLONG_MAX);
}

int checkpoint_open_below(struct checkpoint *ck, const char *dir, long long below)
{
    struct textbuf cdir = {0};
    struct ckpt_file *l = NULL;
    size_t n = 0, i;
    int rc = DEM2D_EINPUT, other = 0;
    memset(ck, 0, sizeof *ck);
    ck->h = -1;
    textbuf_printf(&cdir, "%s/checkpoints", dir);
    if (!cdir.s || list_checkpoints(cdir.s, &l, &n) != DEM2D_OK) {
        DEM2D_ERROR("%s: cannot read the directory", cdir.s ? cdir.s : dir);
        textbuf_free(&cdir);
        return DEM2D_ERUN;
    }
    for (i = 0; i < n && rc != DEM2D_OK; i++) {
        struct textbuf path = {0};
        if (l[i].step >= below)
            continue;
        textbuf_printf(&path, "%s/%s", cdir.s, l[i].name);
        if (!path.s)
            break;
        switch (open_one(ck, path.s, l[i].step)) {
        case 0:
            rc = DEM2D_OK;
            break;
        case 2: /* intact, of another dem2d: not damage */
            other++;
            DEM2D_WARN("%s is a checkpoint of another dem2d: %s; %s", path.s, ck->why,
                       i + 1 < n ? "trying the checkpoint before it" : "there is none before it");
            break;
        default:
            DEM2D_WARN("%s is damaged or incomplete: %s; %s", path.s, ck->why,
                       i + 1 < n ? "trying the checkpoint before it" : "there is none before it");
        }
        textbuf_free(&path);
    }
    free_list(l, n);
    textbuf_free(&cdir);
    ck->other_format = other;
    return rc;
}

void checkpoint_close(struct checkpoint *ck)
{
    if (ck->h >= 0)
        H5Fclose((hid_t)ck->h);
    free(ck->path);
    free(ck->config);
    memset(ck, 0, sizeof *ck);
    ck->h = -1;
}

static long long source_length(void *ctx, const char *name)
{
    const struct checkpoint *ck = ctx;
    return h5util_length((hid_t)ck->h, name);
}

/* Each item of live against the saved array of its name, read into it
 * (read) or only checked. */
static int source_items(struct checkpoint *ck, const struct state *live, int read)
{
    size_t k;
    for (k = 0; k < live->n; k++) {
        const struct state_item *it = &live->item[k];
        if (h5util_read((hid_t)ck->h, it->name, mem_type(it->type), it->n, read ? it->data : NULL) != 0) {
            long long have = h5util_length((hid_t)ck->h, it->name);
            if (have < 0)
                snprintf(ck->why, sizeof ck->why, "%s is missing or not a one-dimensional array", it->name);
            else
                snprintf(ck->why, sizeof ck->why,
                         "%s does not match this run (%lld values saved, %zu here, or another type)", it->name, have,
                         it->n);
            if (!ck->quiet)
                DEM2D_ERROR("%s: %s", ck->path, ck->why);
            return DEM2D_EINPUT;
        }
    }
    return DEM2D_OK;
}

static int source_read(void *ctx, const struct state *live)
{
    return source_items(ctx, live, 1);
}

static int source_check(void *ctx, const struct state *live)
{
    return source_items(ctx, live, 0);
}

struct state_source checkpoint_source(struct checkpoint *ck)
{
    struct state_source src;
    src.ctx = ck;
    src.length = source_length;
    src.read = source_read;
    src.check = source_check;
    return src;
}

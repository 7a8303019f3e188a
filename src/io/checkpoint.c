/** @file checkpoint.c
 * The state of a run in HDF5 (see checkpoint.h for what it holds and why).
 *
 * Layout of ckpt_<step>.h5 (every dataset chunked with a Fletcher-32
 * checksum, lengths checked on reading):
 *   /            attributes format, version, step, config; complete (last)
 *   /state       step, clock (time, dt, dt_critical), accounts (dissipation,
 *                work, the last force totals), n_pairs
 *   /particles   n, next_id, optional, one dataset per field (memory order)
 *   /neighbours  n, n_builds, x0, y0, r0 (positions of the last build)
 *   /contacts/old, /contacts/cur   cap, n, a, b, fs, ks, seen (raw tables)
 *   /walls/NAME  the moving state of each wall
 *   /groups/NAME the measurements of each group, y_edges, layer forces
 *   /rng         name, the generator's state bytes
 */
#include "dem2d/checkpoint.h"

#include <dirent.h>
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <hdf5.h>

#include "dem2d/output.h"
#include "dem2d_version.h"

#define FORMAT "dem2d checkpoint 1"
#define KEEP 2

/* ------------------------------------------------------------ writing */

static int put(hid_t g, const char *name, hid_t type, size_t n, const void *data)
{
    hsize_t dims[1] = {(hsize_t)n}, chunk[1] = {(hsize_t)(n < 65536 ? n : 65536)};
    hid_t sp = H5Screate_simple(1, dims, NULL), pl = H5Pcreate(H5P_DATASET_CREATE), d;
    herr_t st = -1;
    if (n > 0) {
        H5Pset_chunk(pl, 1, chunk);
        H5Pset_fletcher32(pl);
    }
    d = H5Dcreate2(g, name, type, sp, H5P_DEFAULT, pl, H5P_DEFAULT);
    if (d >= 0) {
        st = n > 0 ? H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) : 0;
        H5Dclose(d);
    }
    H5Pclose(pl);
    H5Sclose(sp);
    return st < 0 ? 1 : 0;
}

static int put_d(hid_t g, const char *name, size_t n, const double *v)
{
    return put(g, name, H5T_NATIVE_DOUBLE, n, v);
}

static int put_ll(hid_t g, const char *name, long long v)
{
    return put(g, name, H5T_NATIVE_LLONG, 1, &v);
}

static int attr_string(hid_t loc, const char *name, const char *value)
{
    return output_h5_attr_string((long long)loc, name, value) != 0;
}

static int attr_ll(hid_t loc, const char *name, long long v)
{
    return output_h5_attr_scalar((long long)loc, name, (long long)H5T_NATIVE_LLONG, &v) != 0;
}

static hid_t group(hid_t loc, const char *name)
{
    return H5Gcreate2(loc, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
}

/* The scalars of the run, in this order in /state/clock and /state/accounts. */
#define CLOCK(s, X) X((s)->time) X((s)->dt) X((s)->dt_critical)
#define ACCOUNTS(s, X)                                                                                      \
    X((s)->diss.local) X((s)->diss.viscous) X((s)->diss.contact) X((s)->diss.slip) X((s)->work_walls)        \
        X((s)->work_probes) X((s)->ft.mie) X((s)->ft.spring) X((s)->ft.shear) X((s)->ft.slip)
#define WALL_STATE(w, X)                                                                                    \
    X((w)->x1) X((w)->y1) X((w)->x2) X((w)->y2) X((w)->ux) X((w)->uy) X((w)->length) X((w)->nx) X((w)->ny)   \
        X((w)->vx) X((w)->vy) X((w)->fx) X((w)->fy) X((w)->dx) X((w)->dy) X((w)->work)
#define GROUP_STATE(g, X)                                                                                   \
    X((g)->fx) X((g)->fy) X((g)->fxa) X((g)->fya) X((g)->work_total) X((g)->work_attractive) X((g)->vx_step) \
        X((g)->vy_step)
#define COUNT(v) +1
#define PACK(v) buf[k++] = (v);
#define UNPACK(v) (v) = buf[k++];

static int write_table(hid_t loc, const char *name, const struct contact_table *t)
{
    hid_t g = group(loc, name);
    size_t i, cap = t->cap;
    int64_t *a = util_calloc(cap ? cap : 1, sizeof *a), *b = util_calloc(cap ? cap : 1, sizeof *b);
    double *fs = util_calloc(cap ? cap : 1, sizeof *fs), *ks = util_calloc(cap ? cap : 1, sizeof *ks);
    int32_t *seen = util_calloc(cap ? cap : 1, sizeof *seen);
    int err = g < 0 || !a || !b || !fs || !ks || !seen;
    if (!err) {
        for (i = 0; i < cap; i++) {
            a[i] = t->e[i].a;
            b[i] = t->e[i].b;
            fs[i] = t->e[i].fs;
            ks[i] = t->e[i].ks;
            seen[i] = t->e[i].seen;
        }
        err |= put_ll(g, "cap", (long long)cap) | put_ll(g, "n", (long long)t->n);
        err |= put(g, "a", H5T_NATIVE_INT64, cap, a) | put(g, "b", H5T_NATIVE_INT64, cap, b);
        err |= put_d(g, "fs", cap, fs) | put_d(g, "ks", cap, ks) | put(g, "seen", H5T_NATIVE_INT32, cap, seen);
    }
    free(a);
    free(b);
    free(fs);
    free(ks);
    free(seen);
    if (g >= 0)
        H5Gclose(g);
    return err;
}

static int write_state(hid_t f, const struct sim *s)
{
    const struct particles *p = &s->p;
    hid_t g;
    int err = 0;
    size_t k, w;

    if ((g = group(f, "state")) < 0)
        return 1;
    {
        double buf[0 CLOCK(s, COUNT)];
        k = 0;
        CLOCK(s, PACK)
        err |= put_d(g, "clock", k, buf);
    }
    {
        double buf[0 ACCOUNTS(s, COUNT)];
        k = 0;
        ACCOUNTS(s, PACK)
        err |= put_d(g, "accounts", k, buf);
    }
    err |= put_ll(g, "step", s->step) | put_ll(g, "n_pairs", (long long)s->ft.n_pairs);
    H5Gclose(g);

    if ((g = group(f, "particles")) < 0)
        return 1;
    err |= put_ll(g, "n", (long long)p->n) | put_ll(g, "next_id", (long long)p->next_id);
    err |= put_ll(g, "optional", (long long)p->optional);
    err |= put(g, "id", H5T_NATIVE_INT64, p->n, p->id);
#define PUT_D(field) err |= put_d(g, #field, p->n, p->field);
#define PUT_I(field) err |= put(g, #field, H5T_NATIVE_INT32, p->n, p->field);
    PARTICLES_FIELDS_D(PUT_D)
    if (p->optional & PARTICLES_ATTRACTIVE) {
        PARTICLES_FIELDS_ATTRACTIVE(PUT_D)
    }
    if (p->optional & PARTICLES_CONTACT) {
        PARTICLES_FIELDS_CONTACT(PUT_D)
    }
    PARTICLES_FIELDS_I32(PUT_I)
#undef PUT_D
#undef PUT_I
    H5Gclose(g);

    if ((g = group(f, "neighbours")) < 0)
        return 1;
    err |= put_ll(g, "n", (long long)s->nb.n) | put_ll(g, "n_builds", (long long)s->nb.n_builds);
    err |= put_d(g, "x0", s->nb.n, s->nb.x0) | put_d(g, "y0", s->nb.n, s->nb.y0) | put_d(g, "r0", s->nb.n, s->nb.r0);
    H5Gclose(g);

    if ((g = group(f, "contacts")) < 0)
        return 1;
    err |= write_table(g, "old", &s->contacts.old) | write_table(g, "cur", &s->contacts.cur);
    H5Gclose(g);

    if ((g = group(f, "walls")) < 0)
        return 1;
    for (w = 0; w < s->walls.n; w++) {
        const struct wall *wl = &s->walls.w[w];
        double buf[0 WALL_STATE(wl, COUNT)];
        k = 0;
        WALL_STATE(wl, PACK)
        err |= put_d(g, wl->name, k, buf);
    }
    H5Gclose(g);

    if ((g = group(f, "groups")) < 0)
        return 1;
    for (w = 0; w < s->n_groups; w++) {
        const struct group *gr = &s->groups[w];
        double buf[0 GROUP_STATE(gr, COUNT)];
        hid_t h = group(g, gr->name);
        if (h < 0)
            return 1;
        k = 0;
        GROUP_STATE(gr, PACK)
        err |= put_d(h, "state", k, buf);
        if (gr->n_layers) {
            err |= put_d(h, "y_edges", gr->n_layers + 1, gr->y_edges);
            err |= put_d(h, "layer_forces", 4 * gr->n_layers, gr->lfx);
        }
        /* rows not yet written would be lost: the caller flushes them first */
        err |= gr->n_rows != 0;
        H5Gclose(h);
    }
    H5Gclose(g);

    if ((g = group(f, "rng")) < 0)
        return 1;
    err |= attr_string(g, "name", gsl_rng_name(s->rng));
    err |= put(g, "state", H5T_NATIVE_UCHAR, gsl_rng_size(s->rng), gsl_rng_state(s->rng));
    H5Gclose(g);
    return err;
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

int checkpoint_write(const struct sim *s, const char *dir, const char *config_text)
{
    struct textbuf cdir = {0}, tmp = {0}, fin = {0};
    hid_t f;
    int err = 0, rc = DEM2D_ERUN;
    textbuf_printf(&cdir, "%s/checkpoints", dir);
    textbuf_printf(&tmp, "%s/checkpoints/.ckpt_%010lld.h5.tmp", dir, s->step);
    textbuf_printf(&fin, "%s/checkpoints/ckpt_%010lld.h5", dir, s->step);
    if (!cdir.s || !tmp.s || !fin.s)
        goto done;
    if (mkdir(cdir.s, 0777) != 0 && errno != EEXIST) {
        DEM2D_ERROR("%s: cannot create directory: %s", cdir.s, strerror(errno));
        goto done;
    }
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    errno = 0;
    f = (hid_t)output_h5_create_file(tmp.s);
    if (f < 0) {
        DEM2D_ERROR("%s: cannot create: %s", tmp.s, strerror(errno));
        goto done;
    }
    err |= attr_string(f, "format", FORMAT) | attr_string(f, "version", DEM2D_VERSION);
    err |= attr_ll(f, "step", s->step) | attr_string(f, "config", config_text);
    err |= write_state(f, s);
    if (!err)
        err |= attr_ll(f, "complete", 1);
    if (err) {
        DEM2D_ERROR("%s: writing the checkpoint failed (disk full?): %s", fin.s,
                    errno ? strerror(errno) : "HDF5 write error");
        H5Fclose(f);
        unlink(tmp.s);
        DEM2D_ERROR("the earlier checkpoints in %s are kept", cdir.s);
        goto done;
    }
    if (output_h5_finish_file(f, tmp.s, fin.s, cdir.s, "checkpoint") != DEM2D_OK) {
        DEM2D_ERROR("the earlier checkpoints in %s are kept", cdir.s);
        goto done;
    }
    {
        /* keep the newest KEEP: the one just written and the one before it */
        struct ckpt_file *l;
        size_t n, i;
        if (list_checkpoints(cdir.s, &l, &n) == DEM2D_OK) {
            for (i = KEEP; i < n; i++) {
                struct textbuf old = {0};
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

static int read_attr_ll(hid_t loc, const char *name, long long *v)
{
    hid_t a;
    herr_t st;
    if (H5Aexists(loc, name) <= 0 || (a = H5Aopen(loc, name, H5P_DEFAULT)) < 0)
        return 1;
    st = H5Aread(a, H5T_NATIVE_LLONG, v);
    H5Aclose(a);
    return st < 0;
}

static char *read_attr_string(hid_t loc, const char *name)
{
    hid_t a, t;
    char *v = NULL, *copy = NULL;
    if (H5Aexists(loc, name) <= 0 || (a = H5Aopen(loc, name, H5P_DEFAULT)) < 0)
        return NULL;
    t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, H5T_VARIABLE);
    H5Tset_cset(t, H5T_CSET_UTF8); /* as output_h5_attr_string writes them */
    if (H5Aread(a, t, &v) >= 0 && v) {
        copy = util_strdup(v);
        H5free_memory(v);
    }
    H5Tclose(t);
    H5Aclose(a);
    return copy;
}

/* Read dataset name of exactly n elements into data; 1 on any mismatch. */
static int get(hid_t g, const char *name, hid_t type, size_t n, void *data)
{
    hid_t d, sp;
    hsize_t dims[1];
    int err = 0;
    if (H5Lexists(g, name, H5P_DEFAULT) <= 0 || (d = H5Dopen2(g, name, H5P_DEFAULT)) < 0)
        return 1;
    sp = H5Dget_space(d);
    err |= H5Sget_simple_extent_ndims(sp) != 1 || H5Sget_simple_extent_dims(sp, dims, NULL) < 0;
    err |= !err && dims[0] != (hsize_t)n;
    if (!err && n > 0)
        err |= H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0;
    H5Sclose(sp);
    H5Dclose(d);
    return err;
}

static int get_d(hid_t g, const char *name, size_t n, double *v)
{
    return get(g, name, H5T_NATIVE_DOUBLE, n, v);
}

static int get_ll(hid_t g, const char *name, long long *v)
{
    return get(g, name, H5T_NATIVE_LLONG, 1, v);
}

/* Every dataset reads back (this checks each chunk's checksum). */
static herr_t verify_one(hid_t obj, const char *name, const H5O_info_t *info, void *op_data)
{
    int *bad = op_data;
    hid_t d, sp, t;
    hssize_t n;
    size_t size;
    void *buf;
    if (info->type != H5O_TYPE_DATASET)
        return 0;
    if ((d = H5Dopen2(obj, name, H5P_DEFAULT)) < 0) {
        *bad = 1;
        return 1;
    }
    sp = H5Dget_space(d);
    t = H5Dget_type(d);
    n = H5Sget_simple_extent_npoints(sp);
    size = H5Tget_size(t);
    buf = n > 0 ? malloc((size_t)n * size) : NULL;
    if (n < 0 || (n > 0 && (!buf || H5Dread(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0)))
        *bad = 1;
    free(buf);
    H5Tclose(t);
    H5Sclose(sp);
    H5Dclose(d);
    return *bad ? 1 : 0;
}

static int verify(hid_t f)
{
    long long complete = 0;
    int bad = 0;
    char *format = read_attr_string(f, "format");
    if (!format || strcmp(format, FORMAT) != 0 || read_attr_ll(f, "complete", &complete) || complete != 1)
        bad = 1;
    free(format);
    if (!bad && H5Ovisit(f, H5_INDEX_NAME, H5_ITER_NATIVE, verify_one, &bad) < 0)
        bad = 1;
    return bad;
}

int checkpoint_open(struct checkpoint *ck, const char *dir)
{
    struct textbuf cdir = {0};
    struct ckpt_file *l = NULL;
    size_t n = 0, i;
    int rc = DEM2D_EINPUT;
    memset(ck, 0, sizeof *ck);
    ck->h = -1;
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    textbuf_printf(&cdir, "%s/checkpoints", dir);
    if (!cdir.s || list_checkpoints(cdir.s, &l, &n) != DEM2D_OK) {
        DEM2D_ERROR("%s: cannot read the directory", cdir.s ? cdir.s : dir);
        textbuf_free(&cdir);
        return DEM2D_ERUN;
    }
    for (i = 0; i < n && rc != DEM2D_OK; i++) {
        struct textbuf path = {0};
        hid_t f;
        textbuf_printf(&path, "%s/%s", cdir.s, l[i].name);
        if (!path.s)
            break;
        f = H5Fopen(path.s, H5F_ACC_RDONLY, H5P_DEFAULT);
        if (f < 0 || verify(f)) {
            DEM2D_WARN("%s is damaged or incomplete; trying the checkpoint before it", path.s);
            if (f >= 0)
                H5Fclose(f);
            textbuf_free(&path);
            continue;
        }
        ck->h = f;
        ck->path = path.s;
        ck->config = read_attr_string(f, "config");
        if (read_attr_ll(f, "step", &ck->step) || !ck->config) {
            checkpoint_close(ck);
            continue;
        }
        rc = DEM2D_OK;
    }
    if (rc != DEM2D_OK)
        DEM2D_ERROR("%s: no complete checkpoint to resume from (the run writes them every [output] "
                    "checkpoint_every steps and at its end)",
                    cdir.s);
    free_list(l, n);
    textbuf_free(&cdir);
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

static int corrupt(const struct checkpoint *ck, const char *what)
{
    DEM2D_ERROR("%s: %s does not match the configuration or is unreadable", ck->path, what);
    return DEM2D_EINPUT;
}

int checkpoint_read_particles(const struct checkpoint *ck, struct particles *p)
{
    hid_t g = H5Gopen2((hid_t)ck->h, "particles", H5P_DEFAULT);
    long long n = 0, next_id = 0, optional = 0;
    int err = 0;
    if (g < 0)
        return corrupt(ck, "/particles");
    err |= get_ll(g, "n", &n) | get_ll(g, "next_id", &next_id) | get_ll(g, "optional", &optional);
    if (err || n < 0 || particles_reserve(p, (size_t)n > 16 ? (size_t)n : 16) != DEM2D_OK) {
        H5Gclose(g);
        return err ? corrupt(ck, "/particles") : DEM2D_ERUN;
    }
    p->n = (size_t)n;
    p->next_id = next_id;
    err |= get(g, "id", H5T_NATIVE_INT64, p->n, p->id);
#define GET_D(field) err |= get_d(g, #field, p->n, p->field);
#define GET_I(field) err |= get(g, #field, H5T_NATIVE_INT32, p->n, p->field);
    PARTICLES_FIELDS_D(GET_D)
    PARTICLES_FIELDS_I32(GET_I)
    H5Gclose(g);
    return err ? corrupt(ck, "/particles") : DEM2D_OK;
}

static int read_table(const struct checkpoint *ck, hid_t loc, const char *name, struct contact_table *t)
{
    hid_t g = H5Gopen2(loc, name, H5P_DEFAULT);
    long long cap = 0, n = 0;
    int64_t *a = NULL, *b = NULL;
    double *fs = NULL, *ks = NULL;
    int32_t *seen = NULL;
    int err = g < 0;
    size_t i;
    if (!err)
        err |= get_ll(g, "cap", &cap) | get_ll(g, "n", &n);
    /* the table's capacity is a power of two */
    err |= cap < 1 || (cap & (cap - 1)) != 0 || n < 0 || n > cap;
    if (!err) {
        struct contact_entry *e = util_calloc((size_t)cap, sizeof *e);
        a = util_calloc((size_t)cap, sizeof *a);
        b = util_calloc((size_t)cap, sizeof *b);
        fs = util_calloc((size_t)cap, sizeof *fs);
        ks = util_calloc((size_t)cap, sizeof *ks);
        seen = util_calloc((size_t)cap, sizeof *seen);
        err |= !e || !a || !b || !fs || !ks || !seen;
        if (!err)
            err |= get(g, "a", H5T_NATIVE_INT64, (size_t)cap, a) | get(g, "b", H5T_NATIVE_INT64, (size_t)cap, b) |
                   get_d(g, "fs", (size_t)cap, fs) | get_d(g, "ks", (size_t)cap, ks) |
                   get(g, "seen", H5T_NATIVE_INT32, (size_t)cap, seen);
        if (!err) {
            for (i = 0; i < (size_t)cap; i++) {
                e[i].a = a[i];
                e[i].b = b[i];
                e[i].fs = fs[i];
                e[i].ks = ks[i];
                e[i].seen = seen[i];
            }
            free(t->e);
            t->e = e;
            t->cap = (size_t)cap;
            t->n = (size_t)n;
        } else
            free(e);
    }
    free(a);
    free(b);
    free(fs);
    free(ks);
    free(seen);
    if (g >= 0)
        H5Gclose(g);
    return err ? corrupt(ck, name) : DEM2D_OK;
}

/* Rebuild the neighbour lists exactly as they were: the particles are in
 * the order of the last build, so a build from the positions of that build
 * sorts nothing and makes the same lists. */
static int rebuild_lists(struct sim *s, const double *x0, const double *y0, const double *r0, long n_builds)
{
    struct particles *p = &s->p;
    size_t n = p->n, i;
    double *keep = util_calloc(3 * (n ? n : 1), sizeof *keep);
    int64_t *ids = util_calloc(n ? n : 1, sizeof *ids);
    int rc = DEM2D_OK;
    if (!keep || !ids) {
        free(keep);
        free(ids);
        return DEM2D_ERUN;
    }
    memcpy(keep, p->x, n * sizeof *keep);
    memcpy(keep + n, p->y, n * sizeof *keep);
    memcpy(keep + 2 * n, p->radius, n * sizeof *keep);
    memcpy(ids, p->id, n * sizeof *ids);
    memcpy(p->x, x0, n * sizeof *keep);
    memcpy(p->y, y0, n * sizeof *keep);
    memcpy(p->radius, r0, n * sizeof *keep);
    if (neighbours_build(&s->nb, p, &s->cells, &s->mt, params_domain(s->prm)) != DEM2D_OK)
        rc = DEM2D_ERUN;
    for (i = 0; i < n && rc == DEM2D_OK; i++)
        if (p->id[i] != ids[i]) {
            DEM2D_ERROR("resume: the neighbour lists could not be rebuilt in the order of the checkpoint");
            rc = DEM2D_ERUN;
        }
    memcpy(p->x, keep, n * sizeof *keep);
    memcpy(p->y, keep + n, n * sizeof *keep);
    memcpy(p->radius, keep + 2 * n, n * sizeof *keep);
    s->nb.n_builds = n_builds;
    free(keep);
    free(ids);
    return rc;
}

int checkpoint_restore(const struct checkpoint *ck, struct sim *s)
{
    hid_t f = (hid_t)ck->h, g;
    struct particles *p = &s->p;
    long long v = 0, n_nb = 0, n_builds = 0;
    size_t k, w;
    int err = 0, rc;

    if ((g = H5Gopen2(f, "state", H5P_DEFAULT)) < 0)
        return corrupt(ck, "/state");
    {
        double buf[0 CLOCK(s, COUNT)];
        err |= get_d(g, "clock", sizeof buf / sizeof *buf, buf);
        k = 0;
        if (!err) {
            CLOCK(s, UNPACK)
        }
    }
    {
        double buf[0 ACCOUNTS(s, COUNT)];
        err |= get_d(g, "accounts", sizeof buf / sizeof *buf, buf);
        k = 0;
        if (!err) {
            ACCOUNTS(s, UNPACK)
        }
    }
    err |= get_ll(g, "step", &s->step) | get_ll(g, "n_pairs", &v);
    s->ft.n_pairs = (long)v;
    H5Gclose(g);
    if (err)
        return corrupt(ck, "/state");

    if ((g = H5Gopen2(f, "particles", H5P_DEFAULT)) < 0)
        return corrupt(ck, "/particles");
    err |= get_ll(g, "optional", &v);
    err |= (unsigned)v != p->optional;
#define GET_D(field) err |= get_d(g, #field, p->n, p->field);
    if (p->optional & PARTICLES_ATTRACTIVE) {
        PARTICLES_FIELDS_ATTRACTIVE(GET_D)
    }
    if (p->optional & PARTICLES_CONTACT) {
        PARTICLES_FIELDS_CONTACT(GET_D)
    }
#undef GET_D
    /* sim_init assigned the groups' layers from the positions now; the
     * checkpoint has those of the start */
    err |= get(g, "layer", H5T_NATIVE_INT32, p->n, p->layer);
    H5Gclose(g);
    if (err)
        return corrupt(ck, "/particles (its optional fields)");

    if ((rc = read_table(ck, f, "contacts/old", &s->contacts.old)) != DEM2D_OK ||
        (rc = read_table(ck, f, "contacts/cur", &s->contacts.cur)) != DEM2D_OK)
        return rc;

    for (w = 0; w < s->walls.n; w++) {
        struct wall *wl = &s->walls.w[w];
        double buf[0 WALL_STATE(wl, COUNT)];
        struct textbuf name = {0};
        textbuf_printf(&name, "walls/%s", wl->name);
        err |= !name.s || get_d(f, name.s, sizeof buf / sizeof *buf, buf);
        textbuf_free(&name);
        if (err)
            return corrupt(ck, "the walls");
        k = 0;
        WALL_STATE(wl, UNPACK)
    }
    for (w = 0; w < s->n_groups; w++) {
        struct group *gr = &s->groups[w];
        double buf[0 GROUP_STATE(gr, COUNT)];
        struct textbuf name = {0};
        hid_t h;
        textbuf_printf(&name, "groups/%s", gr->name);
        h = name.s ? H5Gopen2(f, name.s, H5P_DEFAULT) : -1;
        textbuf_free(&name);
        if (h < 0)
            return corrupt(ck, "the groups");
        err |= get_d(h, "state", sizeof buf / sizeof *buf, buf);
        if (gr->n_layers)
            err |= get_d(h, "y_edges", gr->n_layers + 1, gr->y_edges) |
                   get_d(h, "layer_forces", 4 * gr->n_layers, gr->lfx);
        H5Gclose(h);
        if (err)
            return corrupt(ck, "the groups");
        k = 0;
        GROUP_STATE(gr, UNPACK)
    }

    if ((g = H5Gopen2(f, "rng", H5P_DEFAULT)) < 0)
        return corrupt(ck, "/rng");
    {
        char *name = read_attr_string(g, "name");
        err |= !name || strcmp(name, gsl_rng_name(s->rng)) != 0;
        free(name);
        if (!err)
            err |= get(g, "state", H5T_NATIVE_UCHAR, gsl_rng_size(s->rng), gsl_rng_state(s->rng));
    }
    H5Gclose(g);
    if (err)
        return corrupt(ck, "/rng");

    if ((g = H5Gopen2(f, "neighbours", H5P_DEFAULT)) < 0)
        return corrupt(ck, "/neighbours");
    err |= get_ll(g, "n", &n_nb) | get_ll(g, "n_builds", &n_builds);
    err |= n_nb != (long long)p->n || n_builds < 1;
    {
        size_t n = p->n;
        double *x0 = util_calloc(3 * (n ? n : 1), sizeof *x0);
        if (!x0) {
            H5Gclose(g);
            return DEM2D_ERUN;
        }
        if (!err)
            err |= get_d(g, "x0", n, x0) | get_d(g, "y0", n, x0 + n) | get_d(g, "r0", n, x0 + 2 * n);
        H5Gclose(g);
        rc = err ? corrupt(ck, "/neighbours") : rebuild_lists(s, x0, x0 + n, x0 + 2 * n, (long)n_builds);
        free(x0);
    }
    return rc;
}

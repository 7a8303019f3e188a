/** @file setup_from.c
 * [particles] from: the particles of an earlier run as the start of this
 * one. From a checkpoint (a run directory's newest complete one, or a given
 * file): positions, velocities, spins, radii, ids, materials, groups,
 * motions, the id counter and the contact histories; from a snapshot the
 * same without contact histories (and without the counter, when the
 * snapshot is older than the next_id attribute). Materials, groups and walls
 * are matched by name: a material this configuration lacks is an error, a
 * group it lacks leaves its disks in no group (with a warning), and a wall
 * contact is kept only where this run has a wall of the same name. Every
 * disk is made by particles_append with its id.
 *
 * A file is verified whole (its sum block, h5util.h) before HDF5 reads it,
 * and its sizes checked against its length and against each other before
 * anything is allocated: a damaged snapshot or checkpoint named here is
 * refused; from a run directory, a damaged newest checkpoint is passed over
 * for the one before it (checkpoint_open). */
#include "setup_internal.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "dem2d/checkpoint.h"
#include "dem2d/h5util.h"

/* What an earlier run hands over: its particles (a checkpoint's are read
 * into a particle store of their own, a snapshot's into arrays), the names
 * its indices mean, and its contact histories. */
struct earlier {
    const char *path;         /**< what was read, for messages */
    struct particles store;   /**< a checkpoint's particles */
    size_t n;                 /**< the particles, as arrays (into store, or owned for a snapshot) */
    int64_t *id;
    double *x, *y, *vx, *vy, *omega, *radius;
    int32_t *material, *motion, *group;
    int owned;                /**< the arrays are this struct's own */
    int64_t next_id;          /**< -1: unknown */
    char **names[3];          /**< materials, groups, walls by index */
    size_t n_names[3];
    size_t n_contacts;
    int64_t *a, *b;
    double *fs, *ks;
};

static void earlier_free(struct earlier *e)
{
    int k;
    size_t i;
    particles_free(&e->store);
    if (e->owned) {
        free(e->id);
        free(e->x);
        free(e->y);
        free(e->vx);
        free(e->vy);
        free(e->omega);
        free(e->radius);
        free(e->material);
        free(e->motion);
        free(e->group);
    }
    for (k = 0; k < 3; k++) {
        for (i = 0; i < e->n_names[k]; i++)
            free(e->names[k][i]);
        free(e->names[k]);
    }
    free(e->a);
    free(e->b);
    free(e->fs);
    free(e->ks);
}

/* The error at the [particles] from key. */
static void from_error(struct setup *su, const char *fmt, ...)
{
    const struct param_section *ps = params_nth(su->prm, SECTION_PARTICLES, 0);
    const struct param_origin *o = params_origin(ps, "from");
    char msg[2048];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    params_error(su->prm, o->file, o->line, ps->name, "from", "%s", msg);
}

/* Split NUL-terminated names into a new array. */
static int split_names(const char *buf, size_t len, char ***out, size_t *n)
{
    size_t k, count = 0, at = 0;
    for (k = 0; k < len; k++)
        count += buf[k] == '\0';
    *n = 0;
    if (!(*out = util_calloc(count ? count : 1, sizeof **out)))
        return DEM2D_ERUN;
    for (k = 0; k < len; k++)
        if (buf[k] == '\0') {
            if (!((*out)[(*n)++] = util_strdup(buf + at)))
                return DEM2D_ERUN;
            at = k + 1;
        }
    return DEM2D_OK;
}

/* ---------------------------------------------------------- checkpoint */

static int read_checkpoint(struct setup *su, struct checkpoint *ck, struct earlier *e)
{
    struct state_source src = checkpoint_source(ck);
    static const char *const legend[3] = {"legend/materials", "legend/groups", "legend/walls"};
    struct state st = {0};
    char *buf[3] = {NULL, NULL, NULL};
    long long cap = src.length(src.ctx, "contacts/a");
    int k, rc = particles_init(&e->store, 16);
    ck->quiet = 1; /* what the source finds wrong is reported once, at the from key */
    if (rc == DEM2D_OK)
        rc = particles_restore(&e->store, &src);
    e->next_id = e->store.next_id;
    e->n = e->store.n;
    e->id = e->store.id;
    e->x = e->store.x;
    e->y = e->store.y;
    e->vx = e->store.vx;
    e->vy = e->store.vy;
    e->omega = e->store.omega;
    e->radius = e->store.radius;
    e->material = e->store.material;
    e->motion = e->store.motion;
    e->group = e->store.group;
    for (k = 0; k < 3 && rc == DEM2D_OK; k++) {
        long long len = src.length(src.ctx, legend[k]);
        if (len < 0) {
            snprintf(ck->why, sizeof ck->why, "%s is missing (a checkpoint of an older dem2d?)", legend[k]);
            rc = DEM2D_EINPUT;
        } else if (!(buf[k] = util_calloc((size_t)len + 1, 1)))
            rc = DEM2D_ERUN;
        else
            rc = state_add(&st, NULL, legend[k], STATE_U8, buf[k], (size_t)len);
    }
    if (rc == DEM2D_OK && cap > 0 &&
        (src.length(src.ctx, "contacts/b") != cap || src.length(src.ctx, "contacts/fs") != cap ||
         src.length(src.ctx, "contacts/ks") != cap)) {
        snprintf(ck->why, sizeof ck->why, "contacts/a, b, fs and ks are not all of one length");
        rc = DEM2D_EINPUT;
    }
    if (rc == DEM2D_OK && cap > 0) {
        e->a = util_calloc((size_t)cap, sizeof *e->a);
        e->b = util_calloc((size_t)cap, sizeof *e->b);
        e->fs = util_calloc((size_t)cap, sizeof *e->fs);
        e->ks = util_calloc((size_t)cap, sizeof *e->ks);
        e->n_contacts = (size_t)cap;
        if (!e->a || !e->b || !e->fs || !e->ks)
            rc = DEM2D_ERUN;
        else
            rc = state_add(&st, "contacts", "a", STATE_I64, e->a, (size_t)cap) |
                 state_add(&st, "contacts", "b", STATE_I64, e->b, (size_t)cap) |
                 state_add(&st, "contacts", "fs", STATE_F64, e->fs, (size_t)cap) |
                 state_add(&st, "contacts", "ks", STATE_F64, e->ks, (size_t)cap);
    }
    if (rc == DEM2D_OK)
        rc = src.read(src.ctx, &st);
    if (rc == DEM2D_EINPUT && ck->why[0])
        from_error(su, "%s: %s", ck->path, ck->why); /* the source's own finding, not one reported above */
    for (k = 0; k < 3 && rc == DEM2D_OK; k++) {
        const struct state_item *it = state_find(&st, legend[k]);
        rc = split_names(buf[k], it->n, &e->names[k], &e->n_names[k]);
    }
    for (k = 0; k < 3; k++)
        free(buf[k]);
    state_free(&st);
    return rc;
}

/* ------------------------------------------------------------ snapshot */

/* A dataset of fixed-length strings (as /materials/name is written). */
static int read_strings(hid_t f, const char *path, char ***out, size_t *n)
{
    hid_t d, t, mt;
    long long len = h5util_length(f, path);
    size_t width, k;
    char *buf;
    int rc = DEM2D_OK;
    *out = NULL;
    *n = 0;
    if (len < 0)
        return DEM2D_EINPUT;
    if ((d = H5Dopen2(f, path, H5P_DEFAULT)) < 0)
        return DEM2D_EINPUT;
    t = H5Dget_type(d);
    width = H5Tget_size(t);
    if (H5Tget_class(t) != H5T_STRING || H5Tis_variable_str(t) || width == 0 || !h5util_fits(f, len, width)) {
        H5Tclose(t);
        H5Dclose(d);
        return DEM2D_EINPUT;
    }
    mt = H5Tcopy(H5T_C_S1);
    H5Tset_size(mt, width);
    H5Tset_strpad(mt, H5T_STR_NULLPAD);
    buf = util_calloc((size_t)len * width + 1, 1);
    *out = util_calloc(len ? (size_t)len : 1, sizeof **out);
    if (!buf || !*out)
        rc = DEM2D_ERUN;
    else if (len > 0 && H5Dread(d, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0)
        rc = DEM2D_EINPUT;
    for (k = 0; rc == DEM2D_OK && k < (size_t)len; k++) {
        char *name = util_calloc(width + 1, 1);
        if (!name) {
            rc = DEM2D_ERUN;
            break;
        }
        memcpy(name, buf + k * width, width);
        (*out)[(*n)++] = name;
    }
    free(buf);
    H5Tclose(mt);
    H5Tclose(t);
    H5Dclose(d);
    return rc;
}

static int read_snapshot(struct setup *su, hid_t f, struct earlier *e)
{
    long long n = h5util_length(f, "particles/id"), next_id = -1;
    size_t i, m;
    int err = 0, rc;
    if (n < 0 || H5Lexists(f, "materials", H5P_DEFAULT) <= 0) {
        from_error(su, "%s is neither a dem2d checkpoint nor a snapshot (no /particles/id or /materials)", e->path);
        return DEM2D_EINPUT;
    }
    if (!h5util_fits(f, n, sizeof(int64_t))) {
        from_error(su, "%s: its /particles/id holds more values than the file can (a damaged file)", e->path);
        return DEM2D_EINPUT;
    }
    {
        /* one length for all, before anything is allocated for them */
        static const char *const fields[] = {"x", "y", "vx", "vy", "omega", "radius", "material", "motion", "group"};
        for (i = 0; i < sizeof fields / sizeof fields[0]; i++) {
            char name[32];
            long long len;
            snprintf(name, sizeof name, "particles/%s", fields[i]);
            len = h5util_length(f, name);
            if (len != n && !(len < 0 && strcmp(fields[i], "group") == 0)) {
                from_error(su, "%s: its /%s holds %lld values where /particles/id holds %lld (a damaged file)",
                           e->path, name, len, n);
                return DEM2D_EINPUT;
            }
        }
    }
    e->owned = 1;
    e->n = (size_t)n;
    m = e->n ? e->n : 1;
    e->id = util_calloc(m, sizeof *e->id);
#define ALLOC(f) e->f = util_calloc(m, sizeof *e->f);
    ALLOC(x) ALLOC(y) ALLOC(vx) ALLOC(vy) ALLOC(omega) ALLOC(radius) ALLOC(material) ALLOC(motion) ALLOC(group)
#undef ALLOC
    if (!e->id || !e->x || !e->y || !e->vx || !e->vy || !e->omega || !e->radius || !e->material || !e->motion ||
        !e->group)
        return DEM2D_ERUN;
    err |= h5util_read(f, "particles/id", H5T_NATIVE_INT64, e->n, e->id);
#define GET_D(field) err |= h5util_read(f, "particles/" #field, H5T_NATIVE_DOUBLE, e->n, e->field);
    GET_D(x) GET_D(y) GET_D(vx) GET_D(vy) GET_D(omega) GET_D(radius)
#undef GET_D
    err |= h5util_read(f, "particles/material", H5T_NATIVE_INT32, e->n, e->material);
    err |= h5util_read(f, "particles/motion", H5T_NATIVE_INT32, e->n, e->motion);
    if (h5util_length(f, "particles/group") >= 0)
        err |= h5util_read(f, "particles/group", H5T_NATIVE_INT32, e->n, e->group);
    else
        for (i = 0; i < e->n; i++)
            e->group[i] = -1;
    if (err) {
        from_error(su, "%s: its /particles cannot be read whole (damaged, or not a dem2d snapshot)", e->path);
        return DEM2D_EINPUT;
    }
    if (H5Aexists(f, "next_id") > 0 && h5util_read_attr_ll(f, "next_id", &next_id) != 0) {
        from_error(su, "%s: its attribute next_id is not one integer (a damaged file)", e->path);
        return DEM2D_EINPUT;
    }
    e->next_id = (int64_t)next_id; /* -1 when it has none (older snapshots): unknown */
    if ((rc = read_strings(f, "materials/name", &e->names[0], &e->n_names[0])) != DEM2D_OK ||
        (H5Lexists(f, "groups", H5P_DEFAULT) > 0 &&
         (rc = read_strings(f, "groups/name", &e->names[1], &e->n_names[1])) != DEM2D_OK)) {
        if (rc == DEM2D_EINPUT)
            from_error(su, "%s: its names of materials or groups cannot be read", e->path);
        return rc;
    }
    return DEM2D_OK;
}

/* ---------------------------------------------------------- hand-over */

/* The index in this run of the earlier run's index k of kind (0 materials,
 * 1 groups, 2 walls); -1 if this run has none of that name, -2 if the index
 * is not in the earlier run's legend. */
static int map(const struct setup *su, const struct earlier *e, int kind, long k)
{
    const char *name;
    size_t i;
    if (k < 0 || (size_t)k >= e->n_names[kind])
        return -2;
    name = e->names[kind][k];
    if (kind == 0)
        return materials_find(su->mt, name);
    if (kind == 1)
        return setup_group_index(su->prm, name);
    for (i = 0; i < su->ws->n; i++)
        if (strcmp(su->ws->w[i].name, name) == 0)
            return (int)i;
    return -1;
}

/* Append the earlier run's particles in the order of their ids (as a
 * snapshot lists them), then its contact histories. */
static int hand_over(struct setup *su, struct earlier *e, int source)
{
    const struct earlier *q = e;
    size_t k, n_out = 0, *order = util_calloc(q->n ? q->n : 1, sizeof *order);
    unsigned char *warned = util_calloc(e->n_names[1] + 1, 1);
    int rc = DEM2D_OK;
    if (!order || !warned || particles_sort_ids(q->id, q->n, order) != DEM2D_OK) {
        free(order);
        free(warned);
        return DEM2D_ERUN;
    }
    for (k = 0; k < q->n && rc == DEM2D_OK; k++) {
        size_t i = order[k];
        struct particle_spec ps;
        int material = map(su, e, 0, q->material[i]), group = q->group[i] < 0 ? -1 : map(su, e, 1, q->group[i]);
        double excess;
        memset(&ps, 0, sizeof ps);
        if (material < 0) {
            if (material == -2)
                from_error(su, "%s: particle %lld has material index %d, beyond its materials", e->path,
                           (long long)q->id[i], (int)q->material[i]);
            else
                from_error(su, "%s: this configuration has no [material.%s] for the earlier run's disks", e->path,
                           e->names[0][q->material[i]]);
            rc = DEM2D_EINPUT;
            break;
        }
        if (q->motion[i] < MOTION_FREE || q->motion[i] > MOTION_PRESCRIBED || q->id[i] < 0 ||
            q->id[i] > PARTICLES_ID_MAX || group == -2 || !(q->radius[i] > 0) || !isfinite(q->radius[i]) ||
            !isfinite(q->x[i] + q->y[i] + q->vx[i] + q->vy[i] + q->omega[i])) {
            char what[128];
            snprintf(what, sizeof what, "%lld", (long long)q->id[i]);
            from_error(su, "%s: particle %s has a motion, id (0 .. 2^62), group, radius (> 0) or a position, velocity "
                           "or spin (finite) that is not one dem2d writes",
                       e->path, what);
            rc = DEM2D_EINPUT;
            break;
        }
        if (q->group[i] >= 0 && group < 0 && q->motion[i] == MOTION_PRESCRIBED) {
            from_error(su, "%s: the earlier run's disks of group %s are prescribed, and this configuration has no "
                           "[group.%s] to say how they move now",
                       e->path, e->names[1][q->group[i]], e->names[1][q->group[i]]);
            rc = DEM2D_EINPUT;
            break;
        }
        if (q->group[i] >= 0 && group < 0 && !warned[q->group[i]]) {
            DEM2D_WARN("%s: this configuration has no [group.%s]: the earlier run's disks of that group belong to "
                       "none and keep their motion",
                       e->path, e->names[1][q->group[i]]);
            warned[q->group[i]] = 1;
        }
        ps.x = q->x[i];
        ps.y = q->y[i];
        ps.vx = q->vx[i];
        ps.vy = q->vy[i];
        ps.omega = q->omega[i];
        ps.radius = q->radius[i];
        ps.material = material;
        ps.motion = q->motion[i];
        ps.group = group;
        ps.id = q->id[i];
        if (!setup_place(su->dom, su->tol, &ps.x, &ps.y, ps.radius, &excess)) {
            if (n_out++ < 20) {
                char what[512];
                snprintf(what, sizeof what,
                         "%lld at (%.17g, %.17g) with radius %.17g reaches %.3g m past a wall edge of this domain; "
                         "[particles] edge_tolerance = %g allows %.3g m",
                         (long long)ps.id, q->x[i], q->y[i], ps.radius, excess, su->tol, su->tol * ps.radius);
                from_error(su, "%s: disk %s", e->path, what);
            }
            continue;
        }
        rc = setup_add(su, &ps, source, 0, 0);
    }
    if (n_out > 20)
        params_hidden(su->prm, su->prm->path, n_out - 20, "disks past a wall edge");
    if (rc == DEM2D_OK && n_out)
        rc = DEM2D_EINPUT;
    if (rc == DEM2D_OK && e->next_id > PARTICLES_ID_MAX + 1) {
        char what[32];
        snprintf(what, sizeof what, "%lld", (long long)e->next_id);
        from_error(su, "%s: its id counter %s is beyond 2^62 + 1", e->path, what);
        rc = DEM2D_EINPUT;
    }
    if (rc == DEM2D_OK)
        particles_ids_taken(su->p, e->next_id); /* ids the earlier run removed are never used again */
    for (k = 0; k < e->n_contacts && rc == DEM2D_OK; k++) {
        int64_t a = e->a[k], b = e->b[k];
        if (a == b)
            continue;
        if (a < 0) {
            int w = map(su, e, 2, (long)(-1 - a));
            if (w < 0)
                continue; /* no wall of that name here: the contact is new */
            a = -1 - (int64_t)w;
        }
        rc = contacts_seed(su->ct, a, b, e->fs[k], e->ks[k]);
    }
    free(order);
    free(warned);
    return rc;
}

int setup_from(struct setup *su, const char *path)
{
    struct earlier e;
    struct checkpoint ck;
    struct stat st;
    int source, rc;
    memset(&e, 0, sizeof e);
    memset(&ck, 0, sizeof ck);
    ck.h = -1;
    e.path = path;
    if (stat(path, &st) != 0) {
        from_error(su, "%s: %s", path, strerror(errno));
        return DEM2D_EINPUT;
    }
    if (!S_ISDIR(st.st_mode) && !S_ISREG(st.st_mode)) {
        from_error(su, "%s: neither a run directory nor a regular file (a FIFO, socket or device is never read: "
                       "it could wait forever)",
                   path);
        return DEM2D_EINPUT;
    }
    if ((source = setup_source(su, path, NULL, 0)) < 0)
        return DEM2D_ERUN;
    if (S_ISDIR(st.st_mode)) {
        if (checkpoint_open(&ck, path) == DEM2D_OK) {
            e.path = ck.path;
            rc = read_checkpoint(su, &ck, &e);
        } else if (ck.other_format > 0) {
            from_error(su, "%s: its checkpoints are \"%s\", this dem2d reads \"%s\" (name one of its snapshots, "
                           "snapshots/snap_<step>.h5, to start from that, without contact histories)",
                       path, ck.format_seen, checkpoint_format());
            rc = DEM2D_EINPUT;
        } else {
            from_error(su, "%s: no complete checkpoint in its checkpoints/ folder (name one of its snapshots to start "
                           "from that, without contact histories)",
                       path);
            rc = DEM2D_EINPUT;
        }
    } else {
        /* the sum block first: HDF5 reads nothing of a file that is not whole */
        char why[512];
        hid_t f = h5util_open_verified(path, why, sizeof why);
        char *format = f >= 0 ? h5util_read_attr_string(f, "format") : NULL;
        if (f < 0) {
            from_error(su, "%s: not a dem2d checkpoint or snapshot that can be used: %s", path, why);
            rc = DEM2D_EINPUT;
        } else if (format && strncmp(format, "dem2d checkpoint", 16) == 0) {
            H5Fclose(f);
            f = -1;
            if (checkpoint_open_file(&ck, path) == DEM2D_OK) {
                e.path = ck.path;
                rc = read_checkpoint(su, &ck, &e);
            } else {
                from_error(su, "%s: a dem2d checkpoint that is damaged, incomplete or of another version: %s", path,
                           ck.why);
                rc = DEM2D_EINPUT;
            }
        } else if (h5util_check_sizes(f, 0, why, sizeof why) != 0) {
            from_error(su, "%s: a damaged file: %s", path, why);
            rc = DEM2D_EINPUT;
        } else
            rc = read_snapshot(su, f, &e);
        free(format);
        if (f >= 0)
            H5Fclose(f);
    }
    if (rc == DEM2D_OK)
        rc = hand_over(su, &e, source);
    checkpoint_close(&ck);
    earlier_free(&e);
    return rc;
}

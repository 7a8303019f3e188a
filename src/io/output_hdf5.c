/** @file output_hdf5.c
 * Snapshots as one HDF5 file per step, DIR/snapshots/snap_<step>.h5 with
 * the step zero-padded to ten digits. Each is written under a temporary
 * name (.snap_<step>.h5.<pid>.tmp), given its sum block (h5util.h),
 * fsynced and renamed, so a killed run or a full disk never leaves a
 * damaged file under a snapshot name, earlier snapshots stay valid, and a
 * reader can tell a damaged one. */
#include "dem2d/output.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "dem2d/h5util.h"

struct hdf5_state {
    char *snap_dir;
    hid_t probes;   /**< DIR/probes.h5, open once there are layered probes; 0 before */
};

/* Shorten a probe group's rows to those up to the resume step. */
static herr_t truncate_group(hid_t loc, const char *name, const H5L_info_t *info, void *op_data)
{
    static const char *const sets[] = {"step", "time", "fx", "fy", "fx_attractive", "fy_attractive"};
    long long resume = *(const long long *)op_data, *steps = NULL;
    hid_t g = H5Gopen2(loc, name, H5P_DEFAULT), d, sp;
    hsize_t dims[2] = {0, 0}, keep = 0;
    size_t k;
    int err = 0;
    (void)info;
    if (g < 0)
        return -1;
    if ((d = H5Dopen2(g, "step", H5P_DEFAULT)) < 0) {
        H5Gclose(g);
        return -1;
    }
    sp = H5Dget_space(d);
    H5Sget_simple_extent_dims(sp, dims, NULL);
    H5Sclose(sp);
    steps = util_calloc(dims[0] ? dims[0] : 1, sizeof *steps);
    err |= !steps || (dims[0] && H5Dread(d, H5T_NATIVE_LLONG, H5S_ALL, H5S_ALL, H5P_DEFAULT, steps) < 0);
    H5Dclose(d);
    while (!err && keep < dims[0] && steps[keep] <= resume)
        keep++;
    free(steps);
    for (k = 0; k < sizeof sets / sizeof sets[0] && !err; k++) {
        hsize_t ext[2];
        if ((d = H5Dopen2(g, sets[k], H5P_DEFAULT)) < 0) {
            err = 1;
            break;
        }
        sp = H5Dget_space(d);
        H5Sget_simple_extent_dims(sp, ext, NULL);
        H5Sclose(sp);
        ext[0] = keep;
        err |= H5Dset_extent(d, ext) < 0;
        H5Dclose(d);
    }
    H5Gclose(g);
    return err ? -1 : 0;
}

/* A resumed run: its layered-probe rows read back (into memory, where
 * those after the resume step go), before anything changes on disk. */
static int hdf5_check(void *state, const struct output_run *run)
{
    struct hdf5_state *s = state;
    struct textbuf path = {0};
    int rc = output_check_folder(run, "snapshots");
    if (rc != DEM2D_OK)
        return rc;
    textbuf_printf(&path, "%s/probes.h5", run->dir);
    if (!path.s)
        return DEM2D_ERUN;
    if (access(path.s, F_OK) == 0) {
        long long resume = run->resume_step;
        char why[512];
        s->probes = h5util_open_memory(path.s, why, sizeof why);
        if (s->probes < 0) {
            DEM2D_ERROR("%s: cannot read the layered probe forces back: %s; not resuming", path.s, why);
            s->probes = 0;
            rc = DEM2D_EINPUT;
        } else if (H5Literate(s->probes, H5_INDEX_NAME, H5_ITER_NATIVE, NULL, truncate_group, &resume) < 0) {
            DEM2D_ERROR("%s: cannot read the layered probe forces back to step %lld; not resuming", path.s,
                        resume);
            rc = DEM2D_EINPUT;
        }
    }
    textbuf_free(&path);
    return rc;
}

/* DIR/snapshots; for a resumed run the snapshots after the resume step go
 * (the run writes them again). */
static int hdf5_open(void *state, const struct output_run *run)
{
    struct hdf5_state *s = state;
    return output_open_folder(run, "snapshots", ".h5", &s->snap_dir);
}

static int dataset(hid_t loc, const char *name, hid_t file_type, hid_t mem_type, size_t n, const void *data,
                   const char *units)
{
    hsize_t dims[1];
    hid_t sp, d;
    herr_t st = -1;
    dims[0] = (hsize_t)n;
    sp = H5Screate_simple(1, dims, NULL);
    d = H5Dcreate2(loc, name, file_type, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    if (d >= 0) {
        st = H5Dwrite(d, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
        if (st >= 0 && units)
            st = h5util_attr_string(d, "units", units);
        H5Dclose(d);
    }
    H5Sclose(sp);
    return st < 0 ? -1 : 0;
}

/* Names as a dataset of fixed-length strings (NUL-padded). */
static int write_names(hid_t g, const char *const *name, size_t n)
{
    size_t i, width = 1;
    char *buf;
    hid_t t;
    int err;
    for (i = 0; i < n; i++)
        if (strlen(name[i]) + 1 > width)
            width = strlen(name[i]) + 1;
    if (!(buf = util_calloc(n ? n : 1, width)))
        return -1;
    for (i = 0; i < n; i++)
        memcpy(buf + i * width, name[i], strlen(name[i]));
    t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, width);
    H5Tset_strpad(t, H5T_STR_NULLPAD);
    err = dataset(g, "name", t, t, n, buf, NULL);
    H5Tclose(t);
    free(buf);
    return err;
}

static int write_materials(hid_t file, const struct materials *mt)
{
    hid_t g = H5Gcreate2(file, "materials", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const char **names = util_calloc(mt->n, sizeof *names);
    size_t i;
    double *v = util_calloc(mt->n, sizeof *v);
    int err = 0;
    if (g < 0 || !names || !v) {
        free(names);
        free(v);
        if (g >= 0)
            H5Gclose(g);
        return -1;
    }
    for (i = 0; i < mt->n; i++)
        names[i] = mt->m[i].name;
    err |= write_names(g, names, mt->n);
#define MAT_FIELD(field, label, units)                                        \
    for (i = 0; i < mt->n; i++)                                               \
        v[i] = mt->m[i].field;                                                \
    err |= dataset(g, label, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, mt->n, v, units);
    MAT_FIELD(density, "density", "kg/m^3")
    MAT_FIELD(law.gamma, "gamma", "J/m^2")
    MAT_FIELD(law.correction, "correction", "1")
    MAT_FIELD(law.cutoff_factor, "cutoff_factor", "1")
    MAT_FIELD(law.stiffness_factor, "stiffness_factor", "1")
#undef MAT_FIELD
    free(names);
    free(v);
    H5Gclose(g);
    return err;
}

/* /groups/name: what the particles' group indices mean. */
static int write_groups(hid_t file, const struct output_run *run)
{
    hid_t g = H5Gcreate2(file, "groups", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    int err;
    if (g < 0)
        return -1;
    err = write_names(g, run->group_names, run->n_groups);
    H5Gclose(g);
    return err;
}

/* The particles in the frame's order (by id), one field at a time through a buffer. */
static int write_particles(hid_t file, const struct output_frame *f)
{
    hid_t g = H5Gcreate2(file, "particles", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const struct particles *p = f->p;
    int err = 0;
    size_t n = p->n, k;
    double *buf = util_calloc(n, sizeof(double) > sizeof(int64_t) ? sizeof(double) : sizeof(int64_t));
    static const struct {
        const char *name, *units;
        enum output_field field;
    } fields[] = {
        {"x", "m", OUTPUT_X},          {"y", "m", OUTPUT_Y},   {"vx", "m/s", OUTPUT_VX},
        {"vy", "m/s", OUTPUT_VY},      {"omega", "rad/s", OUTPUT_OMEGA}, {"radius", "m", OUTPUT_RADIUS},
        {"pe", "J", OUTPUT_PE},        {"fx", "N", OUTPUT_FX}, {"fy", "N", OUTPUT_FY},
    };
    if (g < 0 || !buf) {
        free(buf);
        if (g >= 0)
            H5Gclose(g);
        return -1;
    }
    {
        int64_t *ids = (int64_t *)(void *)buf;
        for (k = 0; k < n; k++)
            ids[k] = p->id[OUTPUT_AT(f, k)];
        err |= dataset(g, "id", H5T_STD_I64LE, H5T_NATIVE_INT64, n, ids, NULL);
    }
    for (k = 0; k < sizeof fields / sizeof fields[0]; k++) {
        output_frame_field(f, fields[k].field, buf);
        err |= dataset(g, fields[k].name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, n, buf, fields[k].units);
    }
    {
        int32_t *b32 = (int32_t *)(void *)buf;
        for (k = 0; k < n; k++)
            b32[k] = p->material[OUTPUT_AT(f, k)];
        err |= dataset(g, "material", H5T_STD_I32LE, H5T_NATIVE_INT32, n, b32, NULL);
        for (k = 0; k < n; k++)
            b32[k] = p->motion[OUTPUT_AT(f, k)];
        err |= dataset(g, "motion", H5T_STD_I32LE, H5T_NATIVE_INT32, n, b32, NULL);
        for (k = 0; k < n; k++)
            b32[k] = p->group[OUTPUT_AT(f, k)];
        err |= dataset(g, "group", H5T_STD_I32LE, H5T_NATIVE_INT32, n, b32, NULL);
    }
    free(buf);
    H5Gclose(g);
    return err;
}

static int hdf5_snapshot(void *state, const struct output_run *run, const struct output_frame *f)
{
    struct hdf5_state *s = state;
    struct textbuf tmp = {0}, fin = {0};
    hid_t file;
    int err = 0, rc = DEM2D_ERUN;
    long long step = f->step, seed = run->seed, next_id = (long long)f->p->next_id;
    /* the process id in the temporary name: two processes never share one */
    textbuf_printf(&tmp, "%s/.snap_%010lld.h5.%ld.tmp", s->snap_dir, f->step, (long)getpid());
    textbuf_printf(&fin, "%s/snap_%010lld.h5", s->snap_dir, f->step);
    if (!tmp.s || !fin.s)
        goto done;
    /* 13 fields of 8 bytes a disk and the configuration */
    if (h5util_reserve(f->p->n * 13 * 8 + strlen(run->config_text), fin.s, "snapshot") != DEM2D_OK)
        goto done;
    errno = 0;
    file = h5util_create_file(tmp.s);
    if (file < 0) {
        DEM2D_ERROR("%s: cannot create: %s", tmp.s, strerror(errno));
        goto done;
    }
    err |= h5util_attr_scalar(file, "step", H5T_NATIVE_LLONG, &step);
    err |= h5util_attr_scalar(file, "time", H5T_NATIVE_DOUBLE, &f->time);
    err |= h5util_attr_scalar(file, "seed", H5T_NATIVE_LLONG, &seed);
    err |= h5util_attr_string(file, "config", run->config_text);
    err |= h5util_attr_string(file, "version", run->version);
    err |= h5util_attr_string(file, "kernels", run->kernels ? run->kernels : "");
    err |= h5util_attr_scalar(file, "next_id", H5T_NATIVE_LLONG, &next_id);
    err |= write_particles(file, f);
    err |= write_materials(file, run->mt);
    err |= write_groups(file, run);
    if (err) {
        DEM2D_ERROR("%s: writing the snapshot failed (%s): %s", fin.s, h5util_cause(errno),
                    errno ? strerror(errno) : "HDF5 write error");
        H5Fclose(file);
        unlink(tmp.s);
        goto done;
    }
    if (h5util_finish_file(file, tmp.s, fin.s, s->snap_dir, "snapshot") != DEM2D_OK)
        goto done;
    rc = DEM2D_OK;
done:
    textbuf_free(&tmp);
    textbuf_free(&fin);
    return rc;
}

/* An extendible dataset of rows of `width` values (width 0: 1-D); -1 on failure. */
static int extendible(hid_t g, const char *name, hid_t type, size_t width, const char *units)
{
    hsize_t dims[2] = {0, width}, maxdims[2] = {H5S_UNLIMITED, width}, chunk[2] = {256, width ? width : 1};
    int rank = width ? 2 : 1;
    hid_t sp = H5Screate_simple(rank, dims, maxdims), pl = H5Pcreate(H5P_DATASET_CREATE), d;
    H5Pset_chunk(pl, rank, chunk);
    d = H5Dcreate2(g, name, type, sp, H5P_DEFAULT, pl, H5P_DEFAULT);
    H5Pclose(pl);
    H5Sclose(sp);
    if (d < 0)
        return -1;
    if (units && h5util_attr_string(d, "units", units) < 0) {
        H5Dclose(d);
        return -1;
    }
    H5Dclose(d);
    return 0;
}

static int append(hid_t g, const char *name, hid_t mem_type, size_t width, size_t n_rows, const void *data)
{
    hid_t d = H5Dopen2(g, name, H5P_DEFAULT), fs, ms;
    hsize_t cur[2], start[2] = {0, 0}, count[2] = {n_rows, width};
    int rank = width ? 2 : 1, err = 0;
    if (d < 0)
        return -1;
    fs = H5Dget_space(d);
    H5Sget_simple_extent_dims(fs, cur, NULL);
    H5Sclose(fs);
    start[0] = cur[0];
    cur[0] += n_rows;
    err |= H5Dset_extent(d, cur) < 0;
    fs = H5Dget_space(d);
    err |= H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, NULL, count, NULL) < 0;
    ms = H5Screate_simple(rank, count, NULL);
    err |= H5Dwrite(d, mem_type, ms, fs, H5P_DEFAULT, data) < 0;
    H5Sclose(ms);
    H5Sclose(fs);
    H5Dclose(d);
    return err ? -1 : 0;
}

/* Layered probe forces go to DIR/probes.h5, one group per probe, rows
 * appended at every snapshot and checkpoint. The file lives in memory and
 * is written out whole each time (atomically), so it is never half written. */
static int hdf5_layers(void *state, const struct output_run *run, const struct output_layers *l)
{
    struct hdf5_state *s = state;
    hid_t g;
    int err = 0;
    if (s->probes <= 0) {
        struct textbuf path = {0};
        textbuf_printf(&path, "%s/probes.h5", run->dir);
        if (!path.s)
            return DEM2D_ERUN;
        s->probes = h5util_create_memory(path.s);
        if (s->probes < 0) {
            DEM2D_ERROR("%s: cannot create in memory", path.s);
            textbuf_free(&path);
            return DEM2D_ERUN;
        }
        textbuf_free(&path);
    }
    if (H5Lexists(s->probes, l->group, H5P_DEFAULT) <= 0) {
        long long n = (long long)l->n_layers;
        g = H5Gcreate2(s->probes, l->group, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
        if (g < 0)
            return DEM2D_ERUN;
        err |= h5util_attr_scalar(g, "layers", H5T_NATIVE_LLONG, &n);
        err |= dataset(g, "y_edges", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, l->n_layers + 1, l->y_edges, "m");
        err |= extendible(g, "step", H5T_STD_I64LE, 0, NULL) < 0;
        err |= extendible(g, "time", H5T_IEEE_F64LE, 0, "s") < 0;
        err |= extendible(g, "fx", H5T_IEEE_F64LE, l->n_layers, "N") < 0;
        err |= extendible(g, "fy", H5T_IEEE_F64LE, l->n_layers, "N") < 0;
        err |= extendible(g, "fx_attractive", H5T_IEEE_F64LE, l->n_layers, "N") < 0;
        err |= extendible(g, "fy_attractive", H5T_IEEE_F64LE, l->n_layers, "N") < 0;
        H5Gclose(g);
    }
    g = H5Gopen2(s->probes, l->group, H5P_DEFAULT);
    if (g < 0)
        return DEM2D_ERUN;
    if (l->n_rows > 0) {
        err |= append(g, "step", H5T_NATIVE_LLONG, 0, l->n_rows, l->step);
        err |= append(g, "time", H5T_NATIVE_DOUBLE, 0, l->n_rows, l->time);
        err |= append(g, "fx", H5T_NATIVE_DOUBLE, l->n_layers, l->n_rows, l->fx);
        err |= append(g, "fy", H5T_NATIVE_DOUBLE, l->n_layers, l->n_rows, l->fy);
        err |= append(g, "fx_attractive", H5T_NATIVE_DOUBLE, l->n_layers, l->n_rows, l->fxa);
        err |= append(g, "fy_attractive", H5T_NATIVE_DOUBLE, l->n_layers, l->n_rows, l->fya);
    }
    H5Gclose(g);
    if (err) {
        DEM2D_ERROR("%s/probes.h5: adding the layered probe forces failed (out of memory?)", run->dir);
        return DEM2D_ERUN;
    }
    {
        /* the whole file, rewritten under a temporary name and renamed: a
         * kill or a full disk leaves the previous complete one */
        struct textbuf tmp = {0}, fin = {0};
        int rc;
        textbuf_printf(&tmp, "%s/.probes.h5.%ld.tmp", run->dir, (long)getpid());
        textbuf_printf(&fin, "%s/probes.h5", run->dir);
        rc = tmp.s && fin.s ? h5util_write_image(s->probes, tmp.s, fin.s, run->dir, "layered probe forces")
                            : DEM2D_ERUN;
        textbuf_free(&tmp);
        textbuf_free(&fin);
        if (rc != DEM2D_OK)
            return rc;
    }
    return DEM2D_OK;
}

static int hdf5_close(void *state)
{
    struct hdf5_state *s = state;
    int rc = DEM2D_OK;
    if (s->probes > 0 && H5Fclose(s->probes) < 0)
        rc = DEM2D_ERUN;
    s->probes = 0;
    free(s->snap_dir);
    s->snap_dir = NULL;
    return rc;
}

const struct output_backend output_hdf5_backend = {
    "hdf5", sizeof(struct hdf5_state), hdf5_check, hdf5_open, hdf5_snapshot, NULL, hdf5_layers, NULL, hdf5_close,
};

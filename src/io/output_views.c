/** @file output_views.c
 * The snapshots once more for the viewers (`[output] format`), written
 * straight from the frame without their libraries:
 *
 * - vtk: VTK XML PolyData for ParaView, DIR/vtk/snap_<step>.vtp, the
 *   points with their arrays in one raw appended block (exact doubles),
 *   and the time index DIR/snapshots.pvd, rewritten whole after each;
 * - xyz: extended XYZ for OVITO, DIR/xyz/snap_<step>.xyz (%.17g).
 *
 * Each file is written like the HDF5 snapshots: under a temporary name,
 * fsynced and renamed (output_atomic_*), so a kill or a full disk never
 * leaves a damaged file under a snapshot's name. A resumed run removes
 * the files after its checkpoint's step and, for the index, reads the
 * times of those it keeps back from their .vtp files. */
#include "dem2d/output.h"

#include <dirent.h>
#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------- shared helpers */

/* A writer's scratch of `per` doubles a particle for n particles, grown
 * (never shrunk) as the count grows; NULL, with an error, without memory. */
static double *scratch(double **buf, size_t *cap, size_t n, size_t per)
{
    if (!*buf || *cap < n) {
        free(*buf);
        *cap = n > 16 ? n : 16;
        *buf = util_calloc(per * *cap, sizeof **buf);
    }
    return *buf;
}

/* A snapshot's file DIR/folder/snap_<step><ext>, begun (output_atomic_begin). */
static FILE *begin_snapshot(struct output_atomic *at, const char *folder, long long step, const char *ext)
{
    struct textbuf name = {0};
    FILE *f;
    textbuf_printf(&name, "snap_%010lld%s", step, ext);
    if (!name.s)
        return NULL;
    f = output_atomic_begin(at, folder, name.s);
    textbuf_free(&name);
    return f;
}

/* ------------------------------------------------------------------ vtk */

/* One entry of the time index. */
struct pvd_entry {
    long long step;
    double time;
};

struct vtk_state {
    char *dir;                 /* DIR/vtk */
    const char *run_dir;
    struct pvd_entry *entry;   /* in rising steps */
    size_t n, cap;
    double *buf;               /* 5 doubles per particle: a 3-vector and two fields */
    size_t buf_n;
};

static int vtk_check(void *state, const struct output_run *run)
{
    (void)state;
    return output_check_folder(run, "vtk");
}

/* Put (step, time) in the index, in its place by step (a step written
 * again replaces its entry). */
static int pvd_put(struct vtk_state *s, long long step, double time)
{
    size_t i = s->n;
    while (i > 0 && s->entry[i - 1].step > step)
        i--;
    if (i > 0 && s->entry[i - 1].step == step) {
        s->entry[i - 1].time = time;
        return DEM2D_OK;
    }
    if (s->n == s->cap) {
        size_t cap = s->cap ? 2 * s->cap : 64;
        struct pvd_entry *e = util_realloc(s->entry, cap, sizeof *e);
        if (!e)
            return DEM2D_ERUN;
        s->entry = e;
        s->cap = cap;
    }
    memmove(s->entry + i + 1, s->entry + i, (s->n - i) * sizeof *s->entry);
    s->entry[i].step = step;
    s->entry[i].time = time;
    s->n++;
    return DEM2D_OK;
}

/* The time a .vtp of ours holds (its TimeValue field): 0, or -1 when it
 * has none. */
static int vtp_time(const char *path, double *time)
{
    char head[4096], *at;
    size_t n;
    FILE *f = util_fopen_regular(path, "rb");
    if (!f)
        return -1;
    n = fread(head, 1, sizeof head - 1, f);
    fclose(f);
    head[n] = '\0';
    if (!(at = strstr(head, "Name=\"TimeValue\"")) || !(at = strchr(at, '>')))
        return -1;
    return sscanf(at + 1, "%lf", time) == 1 && isfinite(*time) ? 0 : -1;
}

/* A resumed run: the index of the .vtp files it keeps. */
static int pvd_read_back(struct vtk_state *s)
{
    DIR *d = opendir(s->dir);
    struct dirent *e;
    struct textbuf b = {0};
    int rc = DEM2D_OK;
    if (!d) {
        DEM2D_ERROR("%s: cannot read: %s", s->dir, strerror(errno));
        return DEM2D_ERUN;
    }
    while ((e = readdir(d)) && rc == DEM2D_OK) {
        long long step;
        char tail[8];
        double time;
        if (sscanf(e->d_name, "snap_%lld%7s", &step, tail) != 2 || strcmp(tail, ".vtp") != 0)
            continue;
        b.len = 0;
        textbuf_printf(&b, "%s/%s", s->dir, e->d_name);
        if (!b.s)
            rc = DEM2D_ERUN;
        else if (vtp_time(b.s, &time) != 0)
            DEM2D_WARN("%s: holds no time that dem2d wrote; left out of snapshots.pvd", b.s);
        else
            rc = pvd_put(s, step, time);
    }
    closedir(d);
    textbuf_free(&b);
    return rc;
}

static int vtk_open(void *state, const struct output_run *run)
{
    struct vtk_state *s = state;
    int rc = output_open_folder(run, "vtk", ".vtp", &s->dir);
    s->run_dir = run->dir;
    if (rc == DEM2D_OK && run->resume_step >= 0)
        rc = pvd_read_back(s);
    return rc;
}

static const char *byte_order(void)
{
    const uint16_t one = 1;
    return *(const unsigned char *)&one ? "LittleEndian" : "BigEndian";
}

/* The appended block: a UInt64 byte count, then the bytes. */
static void block(FILE *f, const void *data, uint64_t bytes)
{
    fwrite(&bytes, sizeof bytes, 1, f);
    if (bytes)
        fwrite(data, 1, (size_t)bytes, f);
}

/* The arrays of a .vtp, in the order of their blocks. */
enum vtp_array { A_ID, A_RADIUS, A_VELOCITY, A_FORCE, A_OMEGA, A_PE, A_MATERIAL, A_GROUP, A_POINTS, A_CONN,
                 A_OFFSETS, A_N };

/* Whether a .vtp has array a: group only where the run has groups. */
static int has_array(int a, const struct output_run *run)
{
    return a != A_GROUP || run->n_groups > 0;
}

static int vtk_snapshot(void *state, const struct output_run *run, const struct output_frame *fr)
{
    static const struct {
        const char *name, *type;
        int comps, size;
    } arr[A_N] = {
        {"id", "Int64", 1, 8},       {"radius", "Float64", 1, 8},   {"velocity", "Float64", 3, 8},
        {"force", "Float64", 3, 8},  {"omega", "Float64", 1, 8},    {"pe", "Float64", 1, 8},
        {"material", "Int32", 1, 4}, {"group", "Int32", 1, 4},      {"Points", "Float64", 3, 8},
        {"connectivity", "Int64", 1, 8}, {"offsets", "Int64", 1, 8},
    };
    struct vtk_state *s = state;
    const struct particles *p = fr->p;
    size_t n = p->n, k, i;
    struct output_atomic at;
    uint64_t offset = 0;
    int a, rc;
    FILE *f;
    double *v, *w;
    if (!(v = scratch(&s->buf, &s->buf_n, n, 5)))
        return DEM2D_ERUN;
    w = s->buf + 3 * n; /* the x and y fields of a 3-vector, beside it */
    if (!(f = begin_snapshot(&at, s->dir, fr->step, ".vtp")))
        return DEM2D_ERUN;
    fprintf(f,
            "<?xml version=\"1.0\"?>\n"
            "<!-- dem2d %s snapshot: SI units; step %lld -->\n"
            "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"%s\" header_type=\"UInt64\">\n"
            "  <PolyData>\n"
            "    <FieldData>\n"
            "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">%.17g"
            "</DataArray>\n"
            "      <DataArray type=\"Int64\" Name=\"step\" NumberOfTuples=\"1\" format=\"ascii\">%lld</DataArray>\n"
            "      <DataArray type=\"Float64\" Name=\"box\" NumberOfComponents=\"4\" NumberOfTuples=\"1\" "
            "format=\"ascii\">%.17g %.17g %.17g %.17g</DataArray>\n"
            "    </FieldData>\n"
            "    <Piece NumberOfPoints=\"%zu\" NumberOfVerts=\"%zu\" NumberOfLines=\"0\" NumberOfStrips=\"0\" "
            "NumberOfPolys=\"0\">\n"
            "      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n",
            run->version ? run->version : "", fr->step, byte_order(), fr->time, fr->step, fr->xmin, fr->xmax,
            fr->ymin, fr->ymax, n, n);
    for (a = 0; a < A_N; a++) {
        if (!has_array(a, run))
            continue;
        if (a == A_POINTS)
            fprintf(f, "      </PointData>\n      <Points>\n");
        if (a == A_CONN)
            fprintf(f, "      </Points>\n      <Verts>\n");
        fprintf(f, "        <DataArray type=\"%s\" Name=\"%s\"%s format=\"appended\" offset=\"%" PRIu64 "\"/>\n",
                arr[a].type, arr[a].name, arr[a].comps == 3 ? " NumberOfComponents=\"3\"" : "", offset);
        offset += 8 + (uint64_t)n * (uint64_t)(arr[a].comps * arr[a].size);
    }
    fprintf(f, "      </Verts>\n    </Piece>\n  </PolyData>\n  <AppendedData encoding=\"raw\">\n   _");
    for (a = 0; a < A_N; a++) {
        uint64_t bytes = (uint64_t)n * (uint64_t)(arr[a].comps * arr[a].size);
        if (!has_array(a, run))
            continue;
        switch (a) {
        case A_ID:
        case A_CONN:
        case A_OFFSETS: {
            int64_t *q = (int64_t *)(void *)v;
            for (k = 0; k < n; k++)
                q[k] = a == A_ID ? p->id[OUTPUT_AT(fr, k)] : (int64_t)k + (a == A_OFFSETS);
            block(f, q, bytes);
            break;
        }
        case A_MATERIAL:
        case A_GROUP: {
            int32_t *q = (int32_t *)(void *)v;
            for (k = 0; k < n; k++)
                q[k] = (a == A_GROUP ? p->group : p->material)[OUTPUT_AT(fr, k)];
            block(f, q, bytes);
            break;
        }
        case A_RADIUS:
        case A_OMEGA:
        case A_PE:
            output_frame_field(fr, a == A_RADIUS ? OUTPUT_RADIUS : a == A_OMEGA ? OUTPUT_OMEGA : OUTPUT_PE, v);
            block(f, v, bytes);
            break;
        default: { /* 3-vectors (x, y, 0) */
            enum output_field cx = a == A_POINTS ? OUTPUT_X : a == A_VELOCITY ? OUTPUT_VX : OUTPUT_FX;
            output_frame_field(fr, cx, w);
            output_frame_field(fr, cx + 1, w + n);
            for (i = 0; i < n; i++) {
                v[3 * i] = w[i];
                v[3 * i + 1] = w[n + i];
                v[3 * i + 2] = 0.0;
            }
            block(f, v, bytes);
            break;
        }
        }
    }
    fprintf(f, "\n  </AppendedData>\n</VTKFile>\n");
    rc = output_atomic_commit(&at);
    if (rc != DEM2D_OK || (rc = pvd_put(s, fr->step, fr->time)) != DEM2D_OK)
        return rc;
    /* the index after the file: a kill between the two leaves an index
     * without the newest file, which a resume mends */
    if (!(f = output_atomic_begin(&at, s->run_dir, "snapshots.pvd")))
        return DEM2D_ERUN;
    fprintf(f, "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"%s\">\n"
               "  <Collection>\n", byte_order());
    for (k = 0; k < s->n; k++)
        fprintf(f, "    <DataSet timestep=\"%.17g\" part=\"0\" file=\"vtk/snap_%010lld.vtp\"/>\n", s->entry[k].time,
                s->entry[k].step);
    fprintf(f, "  </Collection>\n</VTKFile>\n");
    return output_atomic_commit(&at);
}

static int vtk_close(void *state)
{
    struct vtk_state *s = state;
    free(s->dir);
    free(s->entry);
    free(s->buf);
    memset(s, 0, sizeof *s);
    return DEM2D_OK;
}

const struct output_backend output_vtk_backend = {
    "vtk", sizeof(struct vtk_state), vtk_check, vtk_open, vtk_snapshot, NULL, NULL, NULL, vtk_close,
};

/* ------------------------------------------------------------------ xyz */

struct xyz_state {
    char *dir;        /* DIR/xyz */
    double *buf;      /* the real fields, one after another */
    size_t buf_n;
};

static int xyz_check(void *state, const struct output_run *run)
{
    (void)state;
    return output_check_folder(run, "xyz");
}

static int xyz_open(void *state, const struct output_run *run)
{
    struct xyz_state *s = state;
    return output_open_folder(run, "xyz", ".xyz", &s->dir);
}

static int xyz_snapshot(void *state, const struct output_run *run, const struct output_frame *fr)
{
    enum { NF = 9 };
    static const enum output_field order[NF] = {OUTPUT_X,     OUTPUT_Y,  OUTPUT_VX, OUTPUT_VY, OUTPUT_RADIUS,
                                                OUTPUT_OMEGA, OUTPUT_FX, OUTPUT_FY, OUTPUT_PE};
    struct xyz_state *s = state;
    const struct particles *p = fr->p;
    size_t n = p->n, k, c;
    struct output_atomic at;
    double *v[NF], depth = 0.0;
    FILE *f;
    if (!scratch(&s->buf, &s->buf_n, n, NF))
        return DEM2D_ERUN;
    for (c = 0; c < NF; c++) {
        v[c] = s->buf + c * n;
        output_frame_field(fr, order[c], v[c]);
    }
    /* the cell's third edge, which a 2D run has not: the largest diameter
     * (OVITO wants a cell of three independent edges) */
    for (k = 0; k < n; k++)
        if (isfinite(v[4][k]) && 2.0 * v[4][k] > depth)
            depth = 2.0 * v[4][k];
    if (!(depth > 0.0))
        depth = fmax(fr->xmax - fr->xmin, fr->ymax - fr->ymin);
    if (!(f = begin_snapshot(&at, s->dir, fr->step, ".xyz")))
        return DEM2D_ERUN;
    fprintf(f,
            "%zu\nLattice=\"%.17g 0 0 0 %.17g 0 0 0 %.17g\" Origin=\"%.17g %.17g %.17g\" "
            "Properties=id:I:1:species:S:1:pos:R:3:velo:R:3:radius:R:1:omega:R:3:force:R:3:pe:R:1:material:I:1%s "
            "Timestep=%lld Time=%.17g pbc=\"%c %c F\" dem2d=\"%s\"\n",
            n, fr->xmax - fr->xmin, fr->ymax - fr->ymin, depth, fr->xmin, fr->ymin, -0.5 * depth,
            run->n_groups ? ":group:I:1" : "", fr->step, fr->time, fr->wrap_x ? 'T' : 'F', fr->wrap_y ? 'T' : 'F',
            run->version ? run->version : "");
    for (k = 0; k < n; k++) {
        size_t i = OUTPUT_AT(fr, k);
        /* species: the material's name ([A-Za-z0-9_-]+: params.c), OVITO's particle type */
        fprintf(f, "%" PRId64 " %s %.17g %.17g 0 %.17g %.17g 0 %.17g 0 0 %.17g %.17g %.17g 0 %.17g %" PRId32,
                p->id[i], run->mt->m[p->material[i]].name, v[0][k], v[1][k], v[2][k], v[3][k], v[4][k], v[5][k],
                v[6][k], v[7][k], v[8][k], p->material[i]);
        if (run->n_groups)
            fprintf(f, " %" PRId32, p->group[i]);
        fputc('\n', f);
    }
    return output_atomic_commit(&at);
}

static int xyz_close(void *state)
{
    struct xyz_state *s = state;
    free(s->dir);
    free(s->buf);
    memset(s, 0, sizeof *s);
    return DEM2D_OK;
}

const struct output_backend output_xyz_backend = {
    "xyz", sizeof(struct xyz_state), xyz_check, xyz_open, xyz_snapshot, NULL, NULL, NULL, xyz_close,
};

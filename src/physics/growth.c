/** @file growth.c
 * Growth, splitting and decay (growth.h, docs/model.md §13). */
#include "dem2d/growth.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dem2d/neighbours.h"
#include "dem2d/pair.h"
#include "dem2d/thermostat.h"
#include "dem2d/util.h"

/* The purpose of the keyed number that orients a split (thermostats use
 * k * 8 + 0..3 for thermostat k). */
#define PURPOSE_SPLIT UINT64_C(0x9e3779b97f4a7c15)
/* ... and of the number that sets a disk's growth rate under rule = capillary */
#define PURPOSE_RATE UINT64_C(0x6a09e667f3bcc909)

double growth_child_radius(double R)
{
    return R / (1.0 + 2.0 / sqrt(3.0));
}

/* Is disk i one that the material's rule acts on? */
static int of_material(const struct particles *p, size_t i, int32_t m)
{
    return p->material[i] == m && p->motion[i] == MOTION_FREE;
}

/* A non-growing disk: one of the grains that set the split radius. */
static int is_grain(const struct growth *g, const struct particles *p, size_t i)
{
    return p->material[i] != g->material && p->motion[i] != MOTION_DEAD;
}

/* Every disk of a growing or decaying material must move freely: a fixed
 * or prescribed one would be a seed or a sink nothing could move. */
static int check_free(struct params *prm, const struct particles *p, int32_t m, enum section_kind kind)
{
    size_t i;
    for (i = 0; i < p->n; i++)
        if (p->material[i] == m && p->motion[i] != MOTION_FREE) {
            const struct param_section *s = params_nth(prm, kind, 0);
            const struct param_origin *o = params_origin(s, "material");
            params_error(prm, o->file, o->line, s->name, "material",
                         "disk id %lld of this material does not move freely: it acts on free disks only",
                         (long long)p->id[i]);
            return DEM2D_EINPUT;
        }
    return DEM2D_OK;
}

static int check_seeds(struct growth *g, struct params *prm, const struct particles *p);
static int face_init(struct growth_face *f, const struct growth *g, const struct particles *p);
static void face_free(struct growth_face *f);

int growth_init(struct growth *g, struct params *prm, const struct materials *mt, const struct particles *p,
                int restored)
{
    size_t i;
    int rc;
    memset(g, 0, sizeof *g);
    g->seed = (uint64_t)params_run(prm)->seed;
    g->stop = -1;
    if (params_count(prm, SECTION_GROWTH)) {
        const struct param_section *s = params_nth(prm, SECTION_GROWTH, 0);
        const struct growth_params *gp = s->data;
        const struct pair_law *law;
        double rmax = 0, expansion;
        int any = 0;
        g->on = 1;
        g->material = (int32_t)materials_find(mt, gp->material);
        law = materials_law(mt, g->material, g->material);
        if (law->kind != PAIR_MIE) {
            params_error(prm, params_origin(s, "material")->file, params_origin(s, "material")->line, "growth",
                         "material", "'%s' does not attract itself under the Mie law: growth needs its g and "
                         "overlap spring (docs/model.md §13)", gp->material);
            return DEM2D_EINPUT;
        }
        g->g = law->g;
        g->k_factor = law->k_factor;
        g->fract = gp->fract;
        /* dr_E / r = 2 sqrt(fract / (2 k_factor)), whatever r: at 2 / sqrt 3 a child would pass its parent's
         * radius in its first step, and every generation would split again at once */
        if ((expansion = 2 * sqrt(g->fract / (2 * g->k_factor))) >= 2 / sqrt(3.0)) {
            params_key_error(prm, s, "fract",
                         "with the overlap spring of '%s' (stiffness_factor %g) one expansion would be %.3g of the "
                         "radius: a split's children would outgrow their parent in one step and split again at once "
                         "(it must stay below 2/sqrt(3) = 1.155)",
                         gp->material, law->k_factor / 42, expansion);
            return DEM2D_EINPUT;
        }
        g->fraction = gp->max_radius_fraction;
        g->max_radius = params_is_set(s, "max_radius") ? gp->max_radius : 0;
        g->target_area = params_is_set(s, "target_area") ? gp->target_area : 0;
        g->max_pressure = params_is_set(s, "max_pressure") ? gp->max_pressure : 0;
        g->rule = gp->rule;
        g->control = gp->control;
        g->area_rate = gp->rule == GROWTH_CAPILLARY ? gp->area_rate : 0;
        g->p_cap = gp->rule == GROWTH_CAPILLARY && params_is_set(s, "crystallisation_pressure")
                       ? gp->crystallisation_pressure : 0;
        g->window = (double)gp->face_window;
        g->nucleus = (size_t)gp->nucleus;
        g->start = gp->start_step;
        g->stop = params_is_set(s, "stop_step") ? gp->stop_step : -1;
        for (i = 0; i < p->n; i++)
            if (is_grain(g, p, i)) {
                any = 1;
                rmax = p->radius[i] > rmax ? p->radius[i] : rmax;
            }
        g->grain_search = gp->grain_search > 0 ? gp->grain_search : rmax;
        if (!any && g->max_radius == 0 && !restored) {
            params_error(prm, prm->path, s->line, "growth", "max_radius",
                         "required: no disk is of another material, so no grain sets the split radius");
            return DEM2D_EINPUT;
        }
        if (check_free(prm, p, g->material, SECTION_GROWTH) != DEM2D_OK)
            return DEM2D_EINPUT;
        if (!restored && (rc = check_seeds(g, prm, p)) != DEM2D_OK)
            return rc;
        if (g->p_cap > 0 && face_init(&g->face, g, p) != DEM2D_OK)
            return DEM2D_ERUN;
    }
    if (params_count(prm, SECTION_DECAY)) {
        const struct decay_params *dp = params_nth(prm, SECTION_DECAY, 0)->data;
        g->decay_on = 1;
        g->decay_material = (int32_t)materials_find(mt, dp->material);
        g->rate = dp->rate;
        g->min_radius = dp->min_radius;
        g->decay_start = dp->start_step;
        if (check_free(prm, p, g->decay_material, SECTION_DECAY) != DEM2D_OK)
            return DEM2D_EINPUT;
    }
    return DEM2D_OK;
}

void growth_free(struct growth *g)
{
    disk_grid_free(&g->grid.d);
    disk_grid_free(&g->mine);
    free(g->condensed);
    free(g->cluster);
    free(g->cluster_size);
    growth_book_free(&g->book);
    face_free(&g->face);
    free(g->split);
    memset(g, 0, sizeof *g);
}

void growth_set_skin(struct growth *g, double skin)
{
    g->skin = skin;
}

void growth_set_threads(struct growth *g, int n_threads)
{
    g->n_threads = n_threads;
}

double growth_auto_radius(const struct growth *g, const struct particles *p)
{
    double r = g->max_radius > 0 ? g->max_radius : INFINITY;
    size_t i;
    if (!g->on)
        return 0;
    for (i = 0; i < p->n; i++)
        if (p->material[i] != g->material && g->fraction * p->radius[i] < r)
            r = g->fraction * p->radius[i];
    return growth_child_radius(r);
}

double growth_area(const struct growth *g, const struct particles *p)
{
    double a = 0;
    size_t i;
    if (!g->on)
        return 0;
    for (i = 0; i < p->n; i++)
        if (of_material(p, i, g->material))
            a += DEM2D_PI * p->radius[i] * p->radius[i];
    return a;
}

/* ------------------------------------------------------- the grain grid */

/* The grain grid's disks. */
static int keep_grain(const void *ctx, const struct particles *p, size_t i)
{
    return is_grain(ctx, p, i);
}

/* Bin the non-growing disks in cells no smaller than grain_search plus the
 * largest of their radii plus the skin, at most about two per disk. */
static int grid_build(struct growth *g, const struct particles *p, const struct domain_params *d)
{
    if (disk_grid_build(&g->grid.d, p, d, g->grain_search, g->skin, 2, 16, keep_grain, g) != DEM2D_OK)
        return DEM2D_ERUN;
    g->grid.built = 1;
    return DEM2D_OK;
}

/* What a visit of the grains near a disk does with grain j, at the minimum
 * image separation (dx, dy) from the disk. */
typedef void (*grain_visit)(void *ctx, const struct particles *p, size_t j, double dx, double dy);

struct grain_visit_ctx { size_t i; grain_visit visit; void *ctx; };

/* A grain of the grid other than the disk itself that has not died since the build. */
static void visit_live(void *ctx, const struct particles *p, size_t j, double dx, double dy)
{
    const struct grain_visit_ctx *v = ctx;
    if (j != v->i && p->motion[j] != MOTION_DEAD)
        v->visit(v->ctx, p, j, dx, dy);
}

/* Visit every live grain of the grid in the cells within `reach` of disk i. */
static void near_grains(const struct growth *g, const struct particles *p, const struct domain_params *d,
                        size_t i, double reach, grain_visit visit, void *ctx)
{
    struct grain_visit_ctx v;
    v.i = i;
    v.visit = visit;
    v.ctx = ctx;
    disk_grid_visit(&g->grid.d, p, d, p->x[i], p->y[i], reach, visit_live, &v);
}

struct nearest { double r, search, best; };

static void visit_nearest(void *ctx, const struct particles *p, size_t j, double dx, double dy)
{
    struct nearest *q = ctx;
    if (p->radius[j] < q->best && sqrt(dx * dx + dy * dy) - q->r - p->radius[j] <= q->search)
        q->best = p->radius[j];
}

/* The smallest radius of the non-growing disks within grain_search of disk
 * i (the gap between the surfaces, minimum image), INFINITY if none. */
static double nearest_grains(const struct growth *g, const struct particles *p, const struct domain_params *d,
                             size_t i)
{
    struct nearest q;
    q.r = p->radius[i];
    q.search = g->grain_search;
    q.best = INFINITY;
    near_grains(g, p, d, i, g->grain_search + q.r + g->grid.d.rmax + g->skin, visit_nearest, &q);
    return q.best;
}

/* The repulsive normal force of an overlap of a disk (material mi, radius
 * ri) with one of material mj and radius rj [N]: a contact or repulsive
 * law's kn times the overlap, or a Mie pair's spring; 0 for no law. */
static double overlap_force(const struct materials *mt, int32_t mi, double ri, int32_t mj, double rj, double overlap)
{
    const struct pair_law *law = materials_law(mt, mi, mj);
    if (law->kind == PAIR_MIE)
        return law->k_factor * law->g / (ri + rj) * overlap;
    if (law->kind == PAIR_CONTACT || law->kind == PAIR_REPULSIVE)
        return materials_contact_kn(law, &mt->m[mi], ri, &mt->m[mj], rj) * overlap;
    return 0;
}

/* The normal force of a disk (material mi, radius ri) on one of material
 * mj and radius rj at the gap between their surfaces [N], repulsive
 * positive: the overlap's force (gap < 0), and an adhesive law's pull
 * across its tail (docs/model.md §5), so that a wetting face presses
 * with what the grain feels. */
static double face_force(const struct materials *mt, int32_t mi, double ri, int32_t mj, double rj, double gap)
{
    const struct pair_law *law = materials_law(mt, mi, mj);
    double ell, e, f, w, k;
    if (gap < 0)
        return overlap_force(mt, mi, ri, mj, rj, -gap);
    if (!(law->adhesion > 0) || law->kind != PAIR_REPULSIVE)
        return 0;
    e = materials_adhesion_energy(law, ri, rj, ri + rj, &ell);
    if (gap >= ell)
        return 0;
    pair_adhesion(gap, ell, e, &f, &w, &k);
    return f;
}

struct pressing { const struct materials *mt; int32_t material; double r, sum; };

static void visit_pressing(void *ctx, const struct particles *p, size_t j, double dx, double dy)
{
    struct pressing *q = ctx;
    double overlap = q->r + p->radius[j] - sqrt(dx * dx + dy * dy);
    if (overlap > 0)
        q->sum += overlap_force(q->mt, q->material, q->r, p->material[j], p->radius[j], overlap);
}

/* The repulsive normal forces of disk i's overlaps with the grains, summed
 * [N]: a contact or repulsive law's kn times the overlap, or a Mie pair's
 * spring. The grid may be as old as the last list build: its reach takes
 * the skin in. */
static double pressing(const struct growth *g, const struct particles *p, const struct materials *mt,
                       const struct domain_params *d, size_t i)
{
    struct pressing q;
    q.mt = mt;
    q.material = p->material[i];
    q.r = p->radius[i];
    q.sum = 0;
    near_grains(g, p, d, i, q.r + g->grid.d.rmax + g->skin, visit_pressing, &q);
    return q.sum;
}

/* Does the growing material press the grains harder than max_pressure?
 * Its pressure on them: the repulsive normal forces of its disks' overlaps
 * with grains, summed, over the summed width 2 r of the disks that touch
 * one, at the step's positions, before any disk grows in it. */
static int pressed(const struct growth *g, const struct particles *p, const struct materials *mt,
                   const struct domain_params *d)
{
    size_t i;
    double force = 0, width = 0;
    for (i = 0; i < p->n; i++) {
        double f;
        if (!of_material(p, i, g->material))
            continue;
        f = pressing(g, p, mt, d, i);
        if (f > 0) {
            force += f;
            width += 2 * p->radius[i];
        }
    }
    return width > 0 && force > g->max_pressure * width;
}

/* ------------------------------------------- the crystal face (capillary) */

static int by_value(const void *a, const void *b)
{
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

/* The table of the live grains, by id, its averages zero. */
static int face_init(struct growth_face *f, const struct growth *g, const struct particles *p)
{
    size_t i, n = 0;
    for (i = 0; i < p->n; i++)
        n += is_grain(g, p, i) != 0;
    f->cap = n ? n : 1;
    if (!(f->id = util_calloc(f->cap, sizeof *f->id)) || !(f->force = util_calloc(f->cap, sizeof *f->force)) ||
        !(f->arc = util_calloc(f->cap, sizeof *f->arc)) ||
        !(f->now_force = util_calloc(f->cap, sizeof *f->now_force)) ||
        !(f->now_arc = util_calloc(f->cap, sizeof *f->now_arc)))
        return DEM2D_ERUN;
    for (i = 0, f->n = 0; i < p->n; i++)
        if (is_grain(g, p, i))
            f->id[f->n++] = p->id[i];
    qsort(f->id, f->n, sizeof *f->id, by_value);
    return DEM2D_OK;
}

static void face_free(struct growth_face *f)
{
    free(f->id);
    free(f->force);
    free(f->arc);
    free(f->now_force);
    free(f->now_arc);
    free(f->slot_of);
    free(f->factor);
    free(f->rec);
    free(f->piece);
    memset(f, 0, sizeof *f);
}

static size_t face_slot(const struct growth_face *f, int64_t id)
{
    size_t lo = 0, hi = f->n;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (f->id[mid] < id)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo < f->n && f->id[lo] == id ? lo : (size_t)-1;
}

/* Drop the grains that are no longer alive from the table (their
 * averages with them), keeping the order of the rest; now_arc is the
 * scratch that marks the slots seen. */
static void face_compact(struct growth_face *f, const struct growth *g, const struct particles *p)
{
    size_t i, s, k, live = 0;
    for (i = 0; i < p->n; i++)
        live += is_grain(g, p, i) != 0;
    if (live == f->n)
        return;
    for (s = 0; s < f->n; s++)
        f->now_arc[s] = -1;
    for (i = 0; i < p->n; i++)
        if (is_grain(g, p, i) && (s = face_slot(f, p->id[i])) != (size_t)-1)
            f->now_arc[s] = 0;
    for (s = 0, k = 0; s < f->n; s++)
        if (f->now_arc[s] == 0) {
            f->id[k] = f->id[s];
            f->force[k] = f->force[s];
            f->arc[k++] = f->arc[s];
        }
    f->n = k;
}

/* Each particle's slot in the table of the live grains (or -1). */
static void face_slots(struct growth_face *f, const struct growth *g, const struct particles *p)
{
    size_t i;
    face_compact(f, g, p);
    for (i = 0; i < p->n; i++)
        f->slot_of[i] = is_grain(g, p, i) ? face_slot(f, p->id[i]) : (size_t)-1;
}

struct face_ctx {
    struct growth_face *f;
    const struct materials *mt;
    size_t i;
    int64_t id;
    int32_t material;
    double r;
    int failed;
};

/* A growing disk within GROWTH_WET of its radii of grain j's surface wets
 * the angles it subtends at the grain's centre, and presses it with its
 * normal force (face_force: an adhesion's pull beyond GROWTH_WET radii is
 * not counted). */
static void visit_face(void *ctx, const struct particles *p, size_t j, double dx, double dy)
{
    struct face_ctx *q = ctx;
    struct growth_face *f = q->f;
    double dist = sqrt(dx * dx + dy * dy), gap = dist - q->r - p->radius[j], th, w;
    struct growth_face_rec *r;
    if (gap > GROWTH_WET * q->r || f->slot_of[j] == (size_t)-1 || !(dist > 0))
        return;
    if (f->n_rec == f->cap_rec) {
        size_t cap = f->cap_rec ? 2 * f->cap_rec : 64;
        struct growth_face_rec *nr = util_realloc(f->rec, cap, sizeof *nr);
        if (!nr) {
            q->failed = 1;
            return;
        }
        f->rec = nr;
        f->cap_rec = cap;
    }
    th = atan2(-dy, -dx); /* the disk as the grain's centre sees it */
    w = q->r < dist ? asin(q->r / dist) : DEM2D_PI / 2;
    r = &f->rec[f->n_rec++];
    r->slot = f->slot_of[j];
    r->disk = q->i;
    r->id = q->id;
    r->lo = th - w;
    r->hi = th + w;
    r->force = face_force(q->mt, q->material, q->r, p->material[j], p->radius[j], gap);
    r->R = p->radius[j];
}

static int by_slot_angle(const void *a, const void *b)
{
    const struct growth_face_rec *x = a, *y = b;
    if (x->slot != y->slot)
        return x->slot < y->slot ? -1 : 1;
    if (x->lo != y->lo)
        return x->lo < y->lo ? -1 : 1;
    return (x->id > y->id) - (x->id < y->id);
}

static int by_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The length of the union of angular intervals [lo, hi) (each shorter than
 * 2 pi) on the circle: each is brought to start in [0, 2 pi), one that
 * passes 2 pi is cut in two, and the pieces are merged in order. piece
 * holds room for 4 numbers per interval. */
static double union_angle(const struct growth_face_rec *r, size_t n, double *piece)
{
    const double two_pi = 2 * DEM2D_PI;
    size_t k, m = 0;
    double total = 0, lo, hi;
    for (k = 0; k < n; k++) {
        double a = r[k].lo - two_pi * floor(r[k].lo / two_pi), b = a + (r[k].hi - r[k].lo);
        if (b > two_pi) {
            piece[2 * m] = a;
            piece[2 * m++ + 1] = two_pi;
            piece[2 * m] = 0;
            piece[2 * m++ + 1] = b - two_pi;
        } else {
            piece[2 * m] = a;
            piece[2 * m++ + 1] = b;
        }
    }
    qsort(piece, m, 2 * sizeof *piece, by_double);
    lo = piece[0];
    hi = piece[1];
    for (k = 1; k < m; k++) {
        if (piece[2 * k] > hi) {
            total += hi - lo;
            lo = piece[2 * k];
        }
        if (piece[2 * k + 1] > hi)
            hi = piece[2 * k + 1];
    }
    return total + hi - lo;
}

/* The crystal face this step, at its positions and before any disk grows:
 * per grain, the growing material's normal force on it and the arc of its
 * perimeter the disks within GROWTH_WET radii of it wet, averaged
 * exponentially over the window; per growing disk near a grain, the
 * smallest growth factor max(-1, 1 - p / p_cap) of the grains it is near
 * (factor[i]; INFINITY for the others, which take that of all the grains
 * together, all). A factor below 0 dissolves the disk: the face is two-way. */
static int face_pass(struct growth *g, const struct particles *p, const struct materials *mt,
                     const struct domain_params *d)
{
    struct growth_face *f = &g->face;
    struct face_ctx q;
    size_t i, s, k, n_max = 0;
    double sum_f = 0, sum_a = 0, a = 1 / g->window, *piece;
    if (f->cap_slot < p->n) {
        size_t *so = util_realloc(f->slot_of, p->n, sizeof *so);
        double *fa;
        if (!so)
            return DEM2D_ERUN;
        f->slot_of = so;
        if (!(fa = util_realloc(f->factor, p->n, sizeof *fa)))
            return DEM2D_ERUN;
        f->factor = fa;
        f->cap_slot = p->n;
    }
    face_slots(f, g, p);
    memset(&q, 0, sizeof q);
    q.f = f;
    q.mt = mt;
    f->n_rec = 0;
    for (i = 0; i < p->n; i++) {
        f->factor[i] = INFINITY;
        if (!of_material(p, i, g->material) || g->condensed[i] != 2)
            continue;  /* only a nucleus has a face: not the vapour, nor a seed still wandering alone */
        q.i = i;
        q.id = p->id[i];
        q.material = p->material[i];
        q.r = p->radius[i];
        near_grains(g, p, d, i, (1 + GROWTH_WET) * q.r + g->grid.d.rmax + g->skin, visit_face, &q);
        if (q.failed)
            return DEM2D_ERUN;
    }
    if (f->n_rec > 1)
        qsort(f->rec, f->n_rec, sizeof *f->rec, by_slot_angle);
    for (s = 0; s < f->n; s++)
        f->now_force[s] = f->now_arc[s] = 0;
    for (k = 0; k < f->n_rec;) {
        size_t e = k;
        while (e < f->n_rec && f->rec[e].slot == f->rec[k].slot)
            e++;
        n_max = e - k > n_max ? e - k : n_max;
        k = e;
    }
    if (4 * n_max > f->cap_piece) {
        double *np = util_realloc(f->piece, 4 * n_max, sizeof *np);
        if (!np)
            return DEM2D_ERUN;
        f->piece = np;
        f->cap_piece = 4 * n_max;
    }
    piece = f->piece;
    for (k = 0; k < f->n_rec;) {
        size_t e = k, slot = f->rec[k].slot;
        double force = 0;
        while (e < f->n_rec && f->rec[e].slot == slot)
            force += f->rec[e++].force;
        f->now_force[slot] = force;
        f->now_arc[slot] = f->rec[k].R * union_angle(f->rec + k, e - k, piece);
        k = e;
    }
    for (s = 0; s < f->n; s++) {
        f->force[s] += a * (f->now_force[s] - f->force[s]);
        f->arc[s] += a * (f->now_arc[s] - f->arc[s]);
        /* the grains the crystal wets now: a grain it has left keeps its averages' ratio while both decay,
         * which would hold the crystal to a face it no longer has */
        if (f->now_arc[s] > 0) {
            sum_f += f->force[s];
            sum_a += f->arc[s];
        }
    }
    f->pressure = sum_a > 0 ? sum_f / sum_a : 0;
    f->sum_force = sum_f;
    f->sum_arc = sum_a;
    f->all = fmin(1, fmax(-1, 1 - f->pressure / g->p_cap));
    for (k = 0; k < f->n_rec; k++) {
        const struct growth_face_rec *r = &f->rec[k];
        double fs = f->arc[r->slot] > 0 ? fmin(1, fmax(-1, 1 - f->force[r->slot] / f->arc[r->slot] / g->p_cap)) : 1;
        if (fs < f->factor[r->disk])
            f->factor[r->disk] = fs;
    }
    return DEM2D_OK;
}

/* ------------------------------------------- the condensed phase (capillary) */

static int keep_growing(const void *ctx, const struct particles *p, size_t i)
{
    return of_material(p, i, ((const struct growth *)ctx)->material);
}

struct shell_ctx { struct growth *g; size_t i; double r; };

static size_t uf_root(size_t *up, size_t i)
{
    while (up[i] != i) {
        up[i] = up[up[i]];
        i = up[i];
    }
    return i;
}

/* Join disk i's cluster with that of j, a disk of the material within
 * GROWTH_SHELL times their contact distance (each pair once: j > i). */
static void visit_shell(void *ctx, const struct particles *p, size_t j, double dx, double dy)
{
    struct shell_ctx *q = ctx;
    size_t *up = q->g->cluster, a, b;
    double s = GROWTH_SHELL * (q->r + p->radius[j]);
    if (j <= q->i || p->motion[j] == MOTION_DEAD || dx * dx + dy * dy >= s * s)
        return;
    a = uf_root(up, q->i);
    b = uf_root(up, j);
    if (a != b) {
        /* the smaller index is the root: the clusters do not depend on the order of the joins */
        if (a < b)
            up[b] = a;
        else
            up[a] = b;
    }
}

/* Which growing disks belong to the condensed phase this step: those of a
 * cluster of at least `nucleus` disks (disks of the material within
 * GROWTH_SHELL times their contact distance of each other, the liquid's
 * first shell, joined), or every disk while no cluster is that large (a
 * seed and its first children). A thermalised liquid of attracting disks
 * has a vapour; its disks are not the crystal's face and do not grow.
 * condensed[i] for every index: 2 in a nucleus (it grows, and only such
 * disks make the face of §13.2), 1 growing before any nucleus, 0 not. */
static int condensed_pass(struct growth *g, const struct particles *p, const struct domain_params *d)
{
    size_t i, largest = 0;
    if (g->cap_condensed < p->n) {
        unsigned char *c = util_realloc(g->condensed, p->n, sizeof *c);
        size_t *u, *z;
        if (!c)
            return DEM2D_ERUN;
        g->condensed = c;
        if (!(u = util_realloc(g->cluster, p->n, sizeof *u)))
            return DEM2D_ERUN;
        g->cluster = u;
        if (!(z = util_realloc(g->cluster_size, p->n, sizeof *z)))
            return DEM2D_ERUN;
        g->cluster_size = z;
        g->cap_condensed = p->n;
    }
    g->rmax_growing = 0;
    for (i = 0; i < p->n; i++)
        if (of_material(p, i, g->material) && p->radius[i] > g->rmax_growing)
            g->rmax_growing = p->radius[i];
    if (disk_grid_build(&g->mine, p, d, 0, (2 * GROWTH_SHELL - 1) * g->rmax_growing, 64, 16, keep_growing, g) !=
        DEM2D_OK)
        return DEM2D_ERUN;
    for (i = 0; i < p->n; i++) {
        g->cluster[i] = i;
        g->cluster_size[i] = 0;
    }
    for (i = 0; i < p->n; i++) {
        struct shell_ctx q;
        if (!of_material(p, i, g->material))
            continue;
        q.g = g;
        q.i = i;
        q.r = p->radius[i];
        disk_grid_visit(&g->mine, p, d, p->x[i], p->y[i], GROWTH_SHELL * (q.r + g->mine.rmax), visit_shell, &q);
    }
    for (i = 0; i < p->n; i++)
        if (of_material(p, i, g->material)) {
            size_t r = uf_root(g->cluster, i);
            if (++g->cluster_size[r] > largest)
                largest = g->cluster_size[r];
        }
    /* 2: grows and makes the face (a nucleus), 1: grows (before any nucleus), 0: vapour */
    for (i = 0; i < p->n; i++) {
        size_t z = of_material(p, i, g->material) ? g->cluster_size[uf_root(g->cluster, i)] : 0;
        g->condensed[i] = z == 0 ? 0 : z >= g->nucleus ? 2 : largest < g->nucleus ? 1 : 0;
    }
    return DEM2D_OK;
}

/* Does disk i, of radius r, split? The smaller of max_radius and fraction
 * times the smallest grain near it; no rule, no split. *near: that grain's
 * radius when it was searched (INFINITY: none near), else 0. */
static int passes(const struct growth *g, const struct particles *p, const struct domain_params *d, size_t i,
                  double r, double *near)
{
    *near = 0;
    if (g->max_radius > 0 && r > g->max_radius)
        return 1;
    if (g->grid.d.n == 0)
        return 0;
    if (!(g->decay_on && g->decay_material != g->material) && r <= g->fraction * g->grid.d.rmin)
        return 0; /* below every grain's rule (unless decay shrinks grains since the build) */
    *near = nearest_grains(g, p, d, i);
    return *near < INFINITY && r > g->fraction * *near;
}

/* A seed must start below its split radius: one above it would split at
 * once, and its children again while they are above it, three times as
 * many disks each step. */
static int check_seeds(struct growth *g, struct params *prm, const struct particles *p)
{
    const struct domain_params *d = params_domain(prm);
    const struct param_section *s = params_nth(prm, SECTION_GROWTH, 0);
    size_t i;
    double near;
    int rc = DEM2D_OK;
    if (grid_build(g, p, d) != DEM2D_OK)
        return DEM2D_ERUN;
    for (i = 0; i < p->n && rc == DEM2D_OK; i++)
        if (of_material(p, i, g->material) && passes(g, p, d, i, p->radius[i], &near)) {
            params_error(prm, prm->path, s->line, "growth", g->max_radius > 0 ? "max_radius" : NULL,
                         "seed id %lld has radius %g m, above its split radius (max_radius, or max_radius_fraction "
                         "times the smallest grain within grain_search): seeds start below it",
                         (long long)p->id[i], p->radius[i]);
            rc = DEM2D_EINPUT;
        }
    g->grid.built = 0;
    return rc;
}

/* Splits in the order of the parents' ids (unique): their children's ids
 * do not depend on the order in memory. */
static int by_id(const void *a, const void *b)
{
    int64_t x = ((const struct growth_split *)a)->id, y = ((const struct growth_split *)b)->id;
    return (x > y) - (x < y);
}

/* Replace disk i by three children of radius R / (1 + 2 / sqrt 3) at 120
 * degrees, at R - r_child from its centre: they touch each other and lie
 * inside it, with its velocity and spin. Returns the kinetic energy the
 * split brought (negative: the children have less mass). */
static int split(struct growth *g, struct particles *p, const struct materials *mt, size_t i, long long step,
                 double *kinetic)
{
    struct particle_spec s;
    double R = p->radius[i], rc = growth_child_radius(R), d = R - rc, M = p->mass[i], I = p->inertia[i];
    double a0 = 2 * DEM2D_PI * thermostat_uniform(g->seed, p->id[i], step, PURPOSE_SPLIT), m;
    double v2 = p->vx[i] * p->vx[i] + p->vy[i] * p->vy[i], w2 = p->omega[i] * p->omega[i];
    int k;
    memset(&s, 0, sizeof s);
    s.vx = p->vx[i];
    s.vy = p->vy[i];
    s.omega = p->omega[i];
    s.radius = rc;
    s.material = p->material[i];
    s.motion = MOTION_FREE;
    s.group = p->group[i];
    s.id = PARTICLES_ID_NEXT;
    for (k = 0; k < 3; k++) {
        double a = a0 + (double)k * (2 * DEM2D_PI / 3);
        s.x = p->x[i] + d * cos(a);
        s.y = p->y[i] + d * sin(a);
        if (particles_append(p, mt, &s) != DEM2D_OK)
            return DEM2D_ERUN;
    }
    m = p->mass[p->n - 1];
    /* the children move on as the parent would have: its acceleration, and
     * its contacts' stiffness for the next time-step estimate */
    for (k = 1; k <= 3; k++) {
        p->fx[p->n - k] = p->fx[i] * (m / M);
        p->fy[p->n - k] = p->fy[i] * (m / M);
        p->stiff[p->n - k] = p->stiff[i];
    }
    /* the parent leaves through the store's one way out; its energy is
     * booked here with the children's, not as removed */
    (void)particles_kill(p, i);
    g->n_splits++;
    g->mass_split += M - 3 * m;
    *kinetic += 0.5 * (3 * m - M) * v2 + 0.5 * (3 * p->inertia[p->n - 1] - I) * w2;
    return DEM2D_OK;
}

/* Disk i to radius r at its velocity and spin: the kinetic energy the
 * change of mass brings, 1/2 dm v^2 + 1/2 dI w^2, goes to *kinetic; returns dm. */
static double resize(struct particles *p, const struct materials *mt, size_t i, double r, double *kinetic)
{
    double I0 = p->inertia[i], dm = particles_set_radius(p, mt, i, r);
    *kinetic += 0.5 * dm * (p->vx[i] * p->vx[i] + p->vy[i] * p->vy[i]) +
                0.5 * (p->inertia[i] - I0) * p->omega[i] * p->omega[i];
    return dm;
}

/* The grain grid, rebuilt at its first use after every list build. */
static int grid_current(struct growth *g, const struct particles *p, const struct domain_params *d, int64_t builds)
{
    if (!g->grid.built || g->grid.builds != builds) {
        if (grid_build(g, p, d) != DEM2D_OK)
            return DEM2D_ERUN;
        g->grid.builds = builds;
    }
    return DEM2D_OK;
}

static int grow(struct growth *g, struct particles *p, const struct materials *mt, const struct domain_params *d,
                int64_t builds, long long step, double dt, double *kinetic)
{
    size_t i, n = p->n, n_split = 0;
    double near, r_floor = g->p_cap > 0 ? growth_auto_radius(g, p) : 0;
    int held;
    if (g->target_area > 0 && growth_area(g, p) >= g->target_area) {
        g->done = 1;
        return DEM2D_OK;
    }
    if (grid_current(g, p, d, builds) != DEM2D_OK)
        return DEM2D_ERUN;
    held = g->rule == GROWTH_PAPER && g->max_pressure > 0 && pressed(g, p, mt, d);
    for (i = 0; i < n; i++) {
        double r, sigma, D, drE, drt;
        if (!of_material(p, i, g->material))
            continue;
        r = p->radius[i];
        sigma = 2 * r;
        D = g->k_factor * g->g / sigma;
        drE = sqrt(g->fract * g->g * sigma / (2 * D));
        if (g->rule == GROWTH_CAPILLARY) {
            /* the area at area_rate times the disk's spread (0.5 - 1.5) times its face's factor (in -1 - 1), at
             * most drE a step either way; a disk dissolves no smaller than a split's child (r_floor) */
            double f = g->p_cap > 0 ? (g->face.factor[i] < INFINITY ? g->face.factor[i] : g->face.all) : 1;
            double w = 0.5 + thermostat_uniform(g->seed, p->id[i], 0, PURPOSE_RATE);
            double x = g->area_rate * w * f * dt, dr = r * x / (1 + sqrt(1 + x)); /* r (sqrt(1 + x) - 1) */
            if (f > 0 && g->condensed[i])
                g->mass_grown += resize(p, mt, i, r + (dr < drE ? dr : drE), kinetic);
            else if (f < 0 && g->condensed[i] && r > r_floor)
                g->mass_grown += resize(p, mt, i, fmax(r_floor, r + (dr > -drE ? dr : -drE)), kinetic);
        } else if (!held) {
            drt = D * drE * dt * dt / (2 * p->mass[i]);
            g->mass_grown += resize(p, mt, i, r + (drE < drt ? drE : drt), kinetic);
        }
        if (passes(g, p, d, i, p->radius[i], &near)) {
            if (n_split == g->cap_split) {
                size_t cap = g->cap_split ? 2 * g->cap_split : 16;
                struct growth_split *q = util_realloc(g->split, cap, sizeof *q);
                if (!q)
                    return DEM2D_ERUN;
                g->split = q;
                g->cap_split = cap;
            }
            g->split[n_split].id = p->id[i];
            g->split[n_split++].i = i;
        } else if (!g->warned && g->max_radius == 0 && near == INFINITY) {
            g->warned = 1;
            DEM2D_WARN("step %lld: growing disk id %lld has no non-growing disk within grain_search = %g m and "
                       "[growth] max_radius is not set: it grows without splitting", step, (long long)p->id[i],
                       g->grain_search);
        }
    }
    if (n_split > 1)
        qsort(g->split, n_split, sizeof *g->split, by_id);
    for (i = 0; i < n_split; i++)
        if (split(g, p, mt, g->split[i].i, step, kinetic) != DEM2D_OK)
            return DEM2D_ERUN;
    return DEM2D_OK;
}

static void decay(struct growth *g, struct particles *p, const struct materials *mt, double dt, double *kinetic,
                  double *removed)
{
    size_t i;
    for (i = 0; i < p->n; i++) {
        double r;
        if (!of_material(p, i, g->decay_material))
            continue;
        r = p->radius[i] - g->rate * dt;
        if (r < g->min_radius) {
            *removed += particles_kill(p, i);
            g->n_deleted++;
            continue;
        }
        (void)resize(p, mt, i, r, kinetic);
    }
}

int growth_apply(struct growth *g, struct particles *p, const struct materials *mt, const struct domain_params *d,
                 const struct walls *ws, const struct neighbours *nb, long long step, double dt,
                 struct growth_energy *e)
{
    int grows = g->on && !g->control && !g->done && step >= g->start && (g->stop < 0 || step < g->stop);
    int decays = g->decay_on && step >= g->decay_start;
    double pairs;
    memset(e, 0, sizeof *e);
    /* the condensed phase, for growth and the face; the face is measured at every step from the start,
     * growing or not (its log columns), and only the condensed phase makes it: a disk of the liquid's
     * vapour that hits a grain is no crystal face */
    if (g->on && g->rule == GROWTH_CAPILLARY && (grows || (g->p_cap > 0 && step >= g->start)) &&
        condensed_pass(g, p, d) != DEM2D_OK)
        return DEM2D_ERUN;
    if (g->on && g->p_cap > 0 && step >= g->start &&
        (grid_current(g, p, d, nb->n_builds) != DEM2D_OK || face_pass(g, p, mt, d) != DEM2D_OK))
        return DEM2D_ERUN;
    if (!grows && !decays)
        return DEM2D_OK;
    if (growth_book_begin(&g->book, p) != DEM2D_OK)
        return DEM2D_ERUN;
    if (grows && grow(g, p, mt, d, nb->n_builds, step, dt, &e->kinetic) != DEM2D_OK)
        return DEM2D_ERUN;
    if (decays) {
        decay(g, p, mt, dt, &e->kinetic, &e->removed);
        /* a grain decay deleted leaves the face's table now, not at the next face pass: a checkpoint of this
         * step holds only the live ones */
        if (g->on && g->p_cap > 0)
            face_compact(&g->face, g, p);
    }
    if (growth_book_end(&g->book, p, mt, d, ws, nb, g->n_threads > 0 ? g->n_threads : 1, &pairs, &e->work) !=
        DEM2D_OK)
        return DEM2D_ERUN;
    g->pending_work += pairs;
    return DEM2D_OK;
}

double growth_take_pending(struct growth *g)
{
    double w = g->pending_work;
    g->pending_work = 0;
    return w;
}

int growth_state(struct growth *g, struct state *st)
{
    int err = 0;
    if (!g->on && !g->decay_on)
        return DEM2D_OK;
    err |= state_add(st, "growth", "n_splits", STATE_I64, &g->n_splits, 1);
    err |= state_add(st, "growth", "n_deleted", STATE_I64, &g->n_deleted, 1);
    err |= state_add(st, "growth", "done", STATE_I64, &g->done, 1);
    err |= state_add(st, "growth", "mass_grown", STATE_F64, &g->mass_grown, 1);
    err |= state_add(st, "growth", "mass_split", STATE_F64, &g->mass_split, 1);
    err |= state_add(st, "growth", "grain_search", STATE_F64, &g->grain_search, 1);
    err |= state_add(st, "growth", "pending_work", STATE_F64, &g->pending_work, 1);
    if (g->on && g->p_cap > 0) {
        err |= state_add(st, "growth", "face_id", STATE_I64, g->face.id, g->face.n);
        err |= state_add(st, "growth", "face_force", STATE_F64, g->face.force, g->face.n);
        err |= state_add(st, "growth", "face_arc", STATE_F64, g->face.arc, g->face.n);
    }
    return err ? DEM2D_ERUN : DEM2D_OK;
}

int growth_restored(const struct growth *g, const struct particles *p, char *why, size_t size)
{
    const char *bad = NULL;
    if (!g->on && !g->decay_on)
        return DEM2D_OK;
    if (g->n_splits < 0)
        bad = "growth/n_splits is negative";
    else if (g->n_deleted < 0)
        bad = "growth/n_deleted is negative";
    else if (g->done != 0 && g->done != 1)
        bad = "growth/done is neither 0 nor 1";
    else if (!isfinite(g->mass_grown))
        bad = "growth/mass_grown is not a finite mass";
    else if (!(g->mass_split >= 0 && g->mass_split < INFINITY))
        bad = "growth/mass_split is not a finite mass >= 0";
    else if (!isfinite(g->pending_work))
        bad = "growth/pending_work is not a finite energy";
    else if (g->on && !(g->grain_search >= 0 && g->grain_search <= 1e300))
        bad = "growth/grain_search is not a length >= 0 that a configuration could give";
    else if (g->on && g->p_cap > 0) {
        size_t k;
        for (k = 0; k < g->face.n && !bad; k++)
            if (!(g->face.force[k] >= 0 && g->face.force[k] < INFINITY && g->face.arc[k] >= 0 &&
                  g->face.arc[k] < INFINITY))
                bad = "growth/face_force or face_arc holds a value that is not a finite number >= 0";
            else if (k > 0 && g->face.id[k] <= g->face.id[k - 1])
                bad = "growth/face_id is not in ascending order";
        if (!bad) {
            /* exactly the live non-growing disks: a table of other ids would switch the bound off unseen */
            size_t i, live = 0;
            for (i = 0; i < p->n && !bad; i++)
                if (is_grain(g, p, i)) {
                    live++;
                    if (face_slot(&g->face, p->id[i]) == (size_t)-1)
                        bad = "growth/face_id does not list every live grain";
                }
            if (!bad && live != g->face.n)
                bad = "growth/face_id lists disks that are not live grains";
        }
    }
    if (bad) {
        snprintf(why, size, "%s", bad);
        return DEM2D_EINPUT;
    }
    return DEM2D_OK;
}

size_t growth_face_log(const struct growth *g, double *v)
{
    if (!(g->on && g->p_cap > 0))
        return 0;
    v[0] = g->face.sum_force;
    v[1] = g->face.sum_arc;
    v[2] = g->face.pressure;
    return 3;
}

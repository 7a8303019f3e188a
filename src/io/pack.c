/** @file pack.c
 * Dense random packings by radius expansion (pack.h): random placement at
 * reduced radii, growth in small steps, FIRE relaxation of the overlaps
 * with a Verlet list over a cell grid. */
#include "dem2d/pack.h"

#include <math.h>
#include <time.h>
#include <stdlib.h>
#include <string.h>
#include <gsl/gsl_randist.h>

#include "dem2d/util.h"

/* FIRE 2.0 (Guenole et al., Comput. Mater. Sci. 175, 109584, 2020), time in
 * units of sqrt(m / k) = 1. A disk with six contacts of unit stiffness has
 * omega^2 <= 2 * 6, so semi-implicit Euler is stable to dt ~ 2 / sqrt(12)
 * = 0.58; DT_MAX stays below it. */
#define FIRE_DT0 0.1
#define FIRE_DT_MAX 0.4
#define FIRE_DT_MIN 0.002
#define FIRE_N_DELAY 5
#define FIRE_F_INC 1.1
#define FIRE_F_DEC 0.5
#define FIRE_ALPHA0 0.1
#define FIRE_F_ALPHA 0.99
/* At rest: the mean net force on a disk below this fraction of the mean
 * contact force (PFC's solve ratio). Overlaps above the tolerance at rest
 * do not relax further: the disks are jammed. */
#define PACK_REST 1e-6
/* Random tries for a free place, per disk, in the placement. */
#define PACK_ATTEMPTS 100000
/* The Verlet list's skin, of the mean radius. */
#define PACK_SKIN 0.3
/* The annealing's Langevin friction [1 / time]: a velocity forgets itself
 * in ten time units, about three periods of a contact. */
#define PACK_FRICTION 0.1

void pack_options_default(struct pack_options *o)
{
    o->tolerance = 1e-4;
    o->max_iterations = 1000000;
    o->max_seconds = 0;
    o->start_fraction = 0.35;
    o->growth = 0.02;
    o->step_tolerance = 1e-2;
    o->anneal_overlap = 0.03;
    o->anneal_iterations = 2000;
    o->max_anneals = 10;
}

/* A uniform grid over the region: cells at least one pair cut wide, linked
 * lists of their disks. */
struct grid {
    int nx, ny;
    double hx, hy;
    long *head, *next;
};

struct fire {
    double dt, alpha;
    long n_pos;
};

struct packer {
    double t_start;            /* when the packing began (monotonic seconds) */
    size_t n;
    const double *r;
    double *x, *y, *vx, *vy, *fx, *fy, *xb, *yb;
    struct pack_region reg;
    double lx, ly, rmax, rmean, skin;
    double f, fb;           /* the radii now and at the last list build, over the given ones */
    struct grid g;
    size_t *pi, *pj, n_pairs, cap_pairs;
    size_t rebuilds;
    /* of the last force evaluation */
    double sum_overlap, max_overlap, sum_net, sum_wall;
    size_t n_contacts, n_wall;      /* pairs that overlap; disks that press into a wall */
};

static int grid_init(struct grid *g, const struct pack_region *reg, double side, size_t n)
{
    double lx = reg->xmax - reg->xmin, ly = reg->ymax - reg->ymin;
    double nx = fmax(1.0, floor(lx / side)), ny = fmax(1.0, floor(ly / side)), cap = 4.0 * (double)n + 64.0;
    size_t k;
    /* no more cells than about four per disk: bigger cells hold more disks
     * but every pair within a cut still lies in neighbouring cells */
    while (nx * ny > cap) {
        nx = nx > 1 ? floor(nx / 2) : nx;
        ny = ny > 1 ? floor(ny / 2) : ny;
    }
    g->nx = (int)nx;
    g->ny = (int)ny;
    g->hx = lx / nx;
    g->hy = ly / ny;
    g->head = util_calloc((size_t)g->nx * (size_t)g->ny, sizeof *g->head);
    g->next = util_calloc(n, sizeof *g->next);
    if (!g->head || !g->next)
        return DEM2D_ERUN;
    for (k = 0; k < (size_t)g->nx * (size_t)g->ny; k++)
        g->head[k] = -1;
    return DEM2D_OK;
}

static void grid_coords(const struct grid *g, const struct pack_region *reg, double x, double y, int *cx, int *cy)
{
    double qx = floor((x - reg->xmin) / g->hx), qy = floor((y - reg->ymin) / g->hy);
    *cx = qx < 0 ? 0 : qx >= g->nx ? g->nx - 1 : (int)qx;
    *cy = qy < 0 ? 0 : qy >= g->ny ? g->ny - 1 : (int)qy;
}

static void grid_insert(struct grid *g, const struct pack_region *reg, size_t i, double x, double y)
{
    int cx, cy;
    long c;
    grid_coords(g, reg, x, y, &cx, &cy);
    c = (long)cy * g->nx + cx;
    g->next[i] = g->head[c];
    g->head[c] = (long)i;
}

/* The k-th of the (up to) 3 columns around column c along an axis of n
 * cells: -1 when beyond a wall. Fewer than 3 cells: each one once. */
static int grid_near(int c, int k, int n, int wrap)
{
    int o = n < 3 ? k : c + k - 1;
    if (o < 0 || o >= n)
        return wrap ? (o + n) % n : -1;
    return o;
}

static inline void separation(const struct packer *k, double x, double y, size_t j, double *dx, double *dy)
{
    *dx = x - k->x[j];
    *dy = y - k->y[j];
    if (k->reg.wrap_x)
        *dx -= k->lx * nearbyint(*dx / k->lx);
    if (k->reg.wrap_y)
        *dy -= k->ly * nearbyint(*dy / k->ly);
}

/* ------------------------------------------------------------ the list */

static int add_pair(struct packer *k, size_t i, size_t j)
{
    if (k->n_pairs == k->cap_pairs) {
        size_t cap = k->cap_pairs ? 2 * k->cap_pairs : 4 * k->n + 16;
        size_t *a = util_realloc(k->pi, cap, sizeof *a), *b;
        if (!a)
            return DEM2D_ERUN;
        k->pi = a;
        if (!(b = util_realloc(k->pj, cap, sizeof *b)))
            return DEM2D_ERUN;
        k->pj = b;
        k->cap_pairs = cap;
    }
    k->pi[k->n_pairs] = i;
    k->pj[k->n_pairs] = j;
    k->n_pairs++;
    return DEM2D_OK;
}

/* Every pair closer than f (r_i + r_j) + skin, each once; positions wrapped
 * into the region along an axis that wraps. */
static int list_build(struct packer *k)
{
    struct grid *g = &k->g;
    size_t i, c;
    int rx = g->nx < 3 ? g->nx : 3, ry = g->ny < 3 ? g->ny : 3;
    for (c = 0; c < (size_t)g->nx * (size_t)g->ny; c++)
        g->head[c] = -1;
    for (i = 0; i < k->n; i++) {
        if (k->reg.wrap_x)
            k->x[i] = util_wrap(k->x[i], k->reg.xmin, k->reg.xmax);
        if (k->reg.wrap_y)
            k->y[i] = util_wrap(k->y[i], k->reg.ymin, k->reg.ymax);
        grid_insert(g, &k->reg, i, k->x[i], k->y[i]);
        k->xb[i] = k->x[i];
        k->yb[i] = k->y[i];
    }
    k->n_pairs = 0;
    for (i = 0; i < k->n; i++) {
        int cx, cy, a, b;
        grid_coords(g, &k->reg, k->x[i], k->y[i], &cx, &cy);
        for (b = 0; b < ry; b++)
            for (a = 0; a < rx; a++) {
                int ox = grid_near(cx, a, g->nx, k->reg.wrap_x), oy = grid_near(cy, b, g->ny, k->reg.wrap_y);
                long j;
                if (ox < 0 || oy < 0)
                    continue;
                for (j = g->head[(long)oy * g->nx + ox]; j >= 0; j = g->next[j]) {
                    double dx, dy, cut;
                    if ((size_t)j <= i)
                        continue;
                    separation(k, k->x[i], k->y[i], (size_t)j, &dx, &dy);
                    cut = k->f * (k->r[i] + k->r[j]) + k->skin;
                    if (dx * dx + dy * dy < cut * cut && add_pair(k, i, (size_t)j) != DEM2D_OK)
                        return DEM2D_ERUN;
                }
            }
    }
    k->fb = k->f;
    k->rebuilds++;
    return DEM2D_OK;
}

/* Has a pair come within contact that the list does not hold? Not while
 * every disk moved less than (skin - 2 (f - fb) rmax) / 2 since the build. */
static int list_stale(const struct packer *k)
{
    double d2 = 0, reach = 0.5 * (k->skin - 2.0 * (k->f - k->fb) * k->rmax);
    size_t i;
    if (reach <= 0)
        return 1;
    for (i = 0; i < k->n; i++) {
        double dx = k->x[i] - k->xb[i], dy = k->y[i] - k->yb[i];
        if (dx * dx + dy * dy > d2)
            d2 = dx * dx + dy * dy;
    }
    return d2 >= reach * reach;
}

/* ---------------------------------------------------------- the forces */

/* F = delta (unit stiffness) for every overlap of two disks and of a disk
 * and a wall edge of the region; the pairs' overlaps (sum, largest, count),
 * the walls' apart, and the sum of the net forces' magnitudes. */
static void forces(struct packer *k)
{
    size_t p, i, n = k->n;
    double f = k->f;
    memset(k->fx, 0, n * sizeof *k->fx);
    memset(k->fy, 0, n * sizeof *k->fy);
    k->sum_overlap = k->max_overlap = k->sum_net = k->sum_wall = 0;
    k->n_contacts = k->n_wall = 0;
    for (p = 0; p < k->n_pairs; p++) {
        size_t a = k->pi[p], b = k->pj[p];
        double dx, dy, s = f * (k->r[a] + k->r[b]), d2, d, delta, ux = 1, uy = 0;
        separation(k, k->x[a], k->y[a], b, &dx, &dy);
        d2 = dx * dx + dy * dy;
        if (d2 >= s * s)
            continue;
        d = sqrt(d2);
        if (d > 0) {
            double inv = 1.0 / d;
            ux = dx * inv;
            uy = dy * inv;
        }
        delta = s - d;
        k->fx[a] += delta * ux;
        k->fy[a] += delta * uy;
        k->fx[b] -= delta * ux;
        k->fy[b] -= delta * uy;
        k->sum_overlap += delta;
        if (delta > k->max_overlap)
            k->max_overlap = delta;
        k->n_contacts++;
    }
    for (i = 0; i < n; i++) {
        double ri = f * k->r[i], e[4] = {0, 0, 0, 0};
        int w;
        if (!k->reg.wrap_x) {
            e[0] = k->reg.xmin + ri - k->x[i];
            e[1] = k->x[i] + ri - k->reg.xmax;
        }
        if (!k->reg.wrap_y) {
            e[2] = k->reg.ymin + ri - k->y[i];
            e[3] = k->y[i] + ri - k->reg.ymax;
        }
        for (w = 0; w < 4; w++)
            if (e[w] > 0) {
                if (w < 2)
                    k->fx[i] += w == 0 ? e[w] : -e[w];
                else
                    k->fy[i] += w == 2 ? e[w] : -e[w];
                k->sum_wall += e[w];
                k->n_wall++;
            }
    }
    for (i = 0; i < n; i++)
        k->sum_net += sqrt(k->fx[i] * k->fx[i] + k->fy[i] * k->fy[i]);
}

static double mean_overlap(const struct packer *k)
{
    return k->n_contacts ? k->sum_overlap / (double)k->n_contacts : 0.0;
}

/* ------------------------------------------------------------- FIRE */

static void fire_reset(struct packer *k, struct fire *fs)
{
    memset(k->vx, 0, k->n * sizeof *k->vx);
    memset(k->vy, 0, k->n * sizeof *k->vy);
    fs->dt = FIRE_DT0;
    fs->alpha = FIRE_ALPHA0;
    fs->n_pos = 0;
}

/* One FIRE 2.0 step (Guenole et al. 2020, algorithm 2): speed up while the
 * motion is downhill, halt and step half back when it turns uphill, mix
 * the velocity towards the force. */
static void fire_step(struct packer *k, struct fire *fs)
{
    size_t i, n = k->n;
    double power = 0, vv = 0, ff = 0, dt;
    for (i = 0; i < n; i++)
        power += k->fx[i] * k->vx[i] + k->fy[i] * k->vy[i];
    if (power > 0) {
        if (++fs->n_pos > FIRE_N_DELAY) {
            fs->dt = fmin(fs->dt * FIRE_F_INC, FIRE_DT_MAX);
            fs->alpha *= FIRE_F_ALPHA;
        }
    } else {
        fs->n_pos = 0;
        fs->dt = fmax(fs->dt * FIRE_F_DEC, FIRE_DT_MIN);
        fs->alpha = FIRE_ALPHA0;
        for (i = 0; i < n; i++) {
            k->x[i] -= 0.5 * fs->dt * k->vx[i];
            k->y[i] -= 0.5 * fs->dt * k->vy[i];
            k->vx[i] = k->vy[i] = 0;
        }
    }
    dt = fs->dt;
    for (i = 0; i < n; i++) {
        k->vx[i] += dt * k->fx[i];
        k->vy[i] += dt * k->fy[i];
        vv += k->vx[i] * k->vx[i] + k->vy[i] * k->vy[i];
        ff += k->fx[i] * k->fx[i] + k->fy[i] * k->fy[i];
    }
    if (ff > 0) {
        double a = 1.0 - fs->alpha, c = fs->alpha * sqrt(vv / ff);
        for (i = 0; i < n; i++) {
            k->vx[i] = a * k->vx[i] + c * k->fx[i];
            k->vy[i] = a * k->vy[i] + c * k->fy[i];
        }
    }
    for (i = 0; i < n; i++) {
        k->x[i] += dt * k->vx[i];
        k->y[i] += dt * k->vy[i];
    }
}

/* One Langevin step at kinetic energy t per disk (friction gamma). */
static void thermal_step(struct packer *k, double dt, double t, double gamma, gsl_rng *rng)
{
    size_t i;
    double c1 = exp(-gamma * dt), c2 = sqrt((1 - c1 * c1) * t);
    for (i = 0; i < k->n; i++) {
        k->vx[i] = c1 * (k->vx[i] + dt * k->fx[i]) + c2 * gsl_ran_gaussian_ziggurat(rng, 1.0);
        k->vy[i] = c1 * (k->vy[i] + dt * k->fy[i]) + c2 * gsl_ran_gaussian_ziggurat(rng, 1.0);
        k->x[i] += dt * k->vx[i];
        k->y[i] += dt * k->vy[i];
    }
}

/* ---------------------------------------------------------- placement */

/* Random sequential addition at the radii f r: uniform positions (the disk
 * inside the walls), each tried until it overlaps none placed before. */
static int place(struct packer *k, gsl_rng *rng)
{
    const struct pack_region *reg = &k->reg;
    struct grid *g = &k->g;
    int rx = g->nx < 3 ? g->nx : 3, ry = g->ny < 3 ? g->ny : 3;
    size_t i;
    for (i = 0; i < (size_t)g->nx * (size_t)g->ny; i++)
        g->head[i] = -1;
    for (i = 0; i < k->n; i++) {
        double ri = k->f * k->r[i];
        double x0 = reg->wrap_x ? reg->xmin : reg->xmin + ri, x1 = reg->wrap_x ? reg->xmax : reg->xmax - ri;
        double y0 = reg->wrap_y ? reg->ymin : reg->ymin + ri, y1 = reg->wrap_y ? reg->ymax : reg->ymax - ri;
        long attempt;
        int free_place = 0;
        for (attempt = 0; attempt < PACK_ATTEMPTS && !free_place; attempt++) {
            double x = x0 + (x1 - x0) * gsl_rng_uniform(rng), y = y0 + (y1 - y0) * gsl_rng_uniform(rng);
            int cx, cy, a, b;
            free_place = 1;
            grid_coords(g, reg, x, y, &cx, &cy);
            for (b = 0; b < ry && free_place; b++)
                for (a = 0; a < rx && free_place; a++) {
                    int ox = grid_near(cx, a, g->nx, reg->wrap_x), oy = grid_near(cy, b, g->ny, reg->wrap_y);
                    long j;
                    if (ox < 0 || oy < 0)
                        continue;
                    for (j = g->head[(long)oy * g->nx + ox]; j >= 0 && free_place; j = g->next[j]) {
                        double dx, dy, s = ri + k->f * k->r[j];
                        separation(k, x, y, (size_t)j, &dx, &dy);
                        free_place = dx * dx + dy * dy >= s * s;
                    }
                }
            if (free_place) {
                k->x[i] = x;
                k->y[i] = y;
                grid_insert(g, reg, i, x, y);
            }
        }
        if (!free_place)
            return 0;
    }
    return 1;
}

/* ------------------------------------------------------------ the end */

/* A disk centre that keeps the disk wholly inside [lo, hi], to the last bit. */
static double inside(double x, double r, double lo, double hi)
{
    if (x - r < lo)
        x = lo + r;
    while (x - r < lo)
        x = nextafter(x, INFINITY);
    if (x + r > hi)
        x = hi - r;
    while (x + r > hi)
        x = nextafter(x, -INFINITY);
    return x;
}

static void packer_free(struct packer *k)
{
    free(k->vx);
    free(k->vy);
    free(k->fx);
    free(k->fy);
    free(k->xb);
    free(k->yb);
    free(k->pi);
    free(k->pj);
    free(k->g.head);
    free(k->g.next);
}

static void result_now(const struct packer *k, double area, struct pack_result *res, long long iterations)
{
    size_t i;
    double sum = 0;
    for (i = 0; i < k->n; i++)
        sum += DEM2D_PI * (k->f * k->r[i]) * (k->f * k->r[i]);
    res->fraction = sum / area;
    res->scale = k->f;
    res->mean_overlap = mean_overlap(k);
    res->max_overlap = k->max_overlap;
    res->n_contacts = k->n_contacts;
    res->iterations = iterations;
    res->rebuilds = k->rebuilds;
}

static double now_seconds(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* Relax at the radii now: FIRE until the mean overlap is at most `tol`
 * (1), or at rest above it (0), or the iterations are spent (-1). A rest
 * above the tolerance is first shaken: up to max_anneals times, opt's
 * anneal_iterations of Langevin dynamics at a kinetic energy that gives
 * overlaps of anneal_overlap of the mean radius let the disks rearrange
 * into a denser packing (a quench alone stops at the first jammed state,
 * at about 0.84 for these disks in a periodic box), then FIRE again. */
static int relax(struct packer *k, struct fire *fs, double tol, const struct pack_options *opt, gsl_rng *rng,
                 long long *it, int *n_anneals)
{
    double t = opt->anneal_overlap * k->rmean * opt->anneal_overlap * k->rmean;
    fire_reset(k, fs);
    for (;;) {
        double mean = mean_overlap(k);
        if (mean <= tol)
            return 1;
        if (*it >= opt->max_iterations)
            return -1;
        if (opt->max_seconds > 0 && (*it & 255) == 0 && now_seconds() - k->t_start > opt->max_seconds)
            return -3;
        if (k->sum_net * (double)(k->n_contacts + k->n_wall) <
            PACK_REST * (k->sum_overlap + k->sum_wall) * (double)k->n) {
            long long j;
            if (*n_anneals >= opt->max_anneals)
                return 0;
            ++*n_anneals;
            for (j = 0; j < opt->anneal_iterations && *it < opt->max_iterations; j++) {
                thermal_step(k, FIRE_DT0, t, PACK_FRICTION, rng);
                ++*it;
                if (list_stale(k) && list_build(k) != DEM2D_OK)
                    return -2;
                forces(k);
            }
            fire_reset(k, fs);
            continue;
        }
        fire_step(k, fs);
        ++*it;
        if (list_stale(k) && list_build(k) != DEM2D_OK)
            return -2;
        forces(k);
    }
}

int pack_expand(size_t n, const double *r, double *x, double *y, const struct pack_region *reg,
                const struct pack_options *opt, gsl_rng *rng, struct pack_result *res)
{
    struct packer k;
    struct fire fs;
    double area, sum = 0, tol, step_tol;
    long long it = 0;
    int n_anneals = 0, done = 0;
    size_t i;

    memset(&k, 0, sizeof k);
    k.t_start = now_seconds();
    memset(res, 0, sizeof *res);
    k.n = n;
    k.r = r;
    k.x = x;
    k.y = y;
    k.reg = *reg;
    k.lx = reg->xmax - reg->xmin;
    k.ly = reg->ymax - reg->ymin;
    area = k.lx * k.ly;
    for (i = 0; i < n; i++) {
        k.rmax = fmax(k.rmax, r[i]);
        k.rmean += r[i];
        sum += DEM2D_PI * r[i] * r[i];
    }
    k.rmean /= (double)(n ? n : 1);
    res->mean_radius = k.rmean;
    res->fraction = sum / area;
    res->scale = 1;
    res->status = PACK_DONE;
    k.skin = PACK_SKIN * k.rmean;
    tol = opt->tolerance * k.rmean;
    step_tol = fmax(opt->step_tolerance, opt->tolerance) * k.rmean;
    if (n == 0)
        return DEM2D_OK;
    /* a disk inside the walls; along a periodic side the minimum image is
     * the one image within a pair's cut */
    if ((reg->wrap_x ? k.lx < 2.0 * (2.0 * k.rmax + k.skin) : 2.0 * k.rmax > k.lx) ||
        (reg->wrap_y ? k.ly < 2.0 * (2.0 * k.rmax + k.skin) : 2.0 * k.rmax > k.ly)) {
        res->status = PACK_NOFIT;
        return DEM2D_EINPUT;
    }
    k.vx = util_calloc(n, sizeof *k.vx);
    k.vy = util_calloc(n, sizeof *k.vy);
    k.fx = util_calloc(n, sizeof *k.fx);
    k.fy = util_calloc(n, sizeof *k.fy);
    k.xb = util_calloc(n, sizeof *k.xb);
    k.yb = util_calloc(n, sizeof *k.yb);
    if (!k.vx || !k.vy || !k.fx || !k.fy || !k.xb || !k.yb ||
        grid_init(&k.g, reg, 2.0 * k.rmax + k.skin, n) != DEM2D_OK) {
        packer_free(&k);
        return DEM2D_ERUN;
    }
    /* placed at the start fraction (or at the target, if that is lower) */
    k.f = res->fraction > opt->start_fraction ? sqrt(opt->start_fraction / res->fraction) : 1.0;
    if (!place(&k, rng)) {
        result_now(&k, area, res, 0);
        res->status = PACK_UNPLACED;
        packer_free(&k);
        return DEM2D_EINPUT;
    }
    if (list_build(&k) != DEM2D_OK) {
        packer_free(&k);
        return DEM2D_ERUN;
    }
    forces(&k);
    while (!done) {
        /* grown in steps, each relaxed to the step tolerance; the last to
         * the tolerance (between walls to half of it), then the disks that
         * press into a wall (by about as much) are put inside it, which
         * the pairs near the wall take up, and the tolerance holds */
        int last = k.f >= 1.0, walls = !reg->wrap_x || !reg->wrap_y;
        int got = relax(&k, &fs, !last ? step_tol : walls ? 0.5 * tol : tol, opt, rng, &it, &n_anneals);
        if (got == -2) {
            packer_free(&k);
            return DEM2D_ERUN;
        }
        if (got <= 0) {
            result_now(&k, area, res, it);
            res->status = got == 0 ? PACK_JAMMED : got == -3 ? PACK_TIMEOUT : PACK_EXHAUSTED;
            break;
        }
        if (!last) {
            k.f = fmin(1.0, k.f * (1.0 + opt->growth));
        } else {
            for (i = 0; i < n; i++) {
                if (!reg->wrap_x)
                    x[i] = inside(x[i], r[i], reg->xmin, reg->xmax);
                if (!reg->wrap_y)
                    y[i] = inside(y[i], r[i], reg->ymin, reg->ymax);
            }
            if (list_build(&k) != DEM2D_OK) {
                packer_free(&k);
                return DEM2D_ERUN;
            }
            forces(&k);
            if ((done = mean_overlap(&k) <= tol) != 0) {
                result_now(&k, area, res, it);
                break;
            }
        }
        if (list_stale(&k) && list_build(&k) != DEM2D_OK) {
            packer_free(&k);
            return DEM2D_ERUN;
        }
        forces(&k);
    }
    res->anneals = n_anneals;
    packer_free(&k);
    return res->status == PACK_DONE ? DEM2D_OK : DEM2D_EINPUT;
}

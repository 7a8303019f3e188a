/** @file setup_generators.c
 * The [particles.NAME] generators: hex lattice, random non-overlapping fill,
 * particle CSV, dense random packing by radius expansion (pack.h), and
 * random initial velocities of a chosen mean kinetic energy with zero block
 * momentum, drawn from the set-up's seeded generator. Their disks are made
 * through the set-up (setup_add). */
#include "setup_internal.h"

#include <gsl/gsl_randist.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dem2d/pack.h"

/* Along an axis the lattice or fill is half-open and wraps when the axis is
 * periodic and the region spans the whole domain; otherwise disks lie
 * wholly inside the region. */
static int wraps(int periodic, double lo, double hi, double dlo, double dhi)
{
    return periodic && lo == dlo && hi == dhi;
}

/* A disk of block b at (x, y) with radius r, numbered after every given id. */
static struct particle_spec block_disk(const struct block_params *b, int material, int group, double x, double y,
                                       double r)
{
    struct particle_spec ps;
    memset(&ps, 0, sizeof ps);
    ps.x = x;
    ps.y = y;
    ps.radius = r;
    ps.material = material;
    ps.motion = b->motion;
    ps.group = group;
    ps.id = PARTICLES_ID_LATER;
    return ps;
}

static int generate_hex(struct setup *su, const struct block_params *b, int material, int group, int source)
{
    const struct domain_params *dom = su->dom;
    double a = b->spacing, h = a * sqrt(3.0) / 2.0, r = b->radius, eps = 1e-12 * a;
    int wx = wraps(dom->periodic_x, b->xmin, b->xmax, dom->xmin, dom->xmax);
    int wy = wraps(dom->periodic_y, b->ymin, b->ymax, dom->ymin, dom->ymax);
    double x0 = wx ? b->xmin + 0.25 * a : b->xmin + r, y0 = wy ? b->ymin + 0.25 * h : b->ymin + r;
    long j, i;
    for (j = 0;; j++) {
        double y = y0 + (double)j * h;
        if (wy ? y >= b->ymax - eps : y + r > b->ymax + eps)
            break;
        for (i = 0;; i++) {
            double x = x0 + (double)i * a + ((j % 2) ? 0.5 * a : 0.0), px = x, py = y, excess;
            struct particle_spec ps;
            if (wx ? x >= b->xmax - eps : x + r > b->xmax + eps)
                break;
            if (!setup_place(dom, 0.0, &px, &py, r, &excess))
                continue;
            ps = block_disk(b, material, group, px, py, r);
            if (setup_add(su, &ps, source, 0, 0) != DEM2D_OK)
                return DEM2D_ERUN;
        }
    }
    return DEM2D_OK;
}

/* The paper's 3.1 (figure 6): the sites of a close packing with columns
 * along y, at axial coordinates (q, r) around the probe's site P,
 * P + q (h, a/2) + r (0, a) with h = a sqrt(3)/2, that lie on the -x side
 * (q <= -1) within K neighbour steps of P (hex distance (|q| + |r| + |q +
 * r|) / 2 <= K). The face q = -1 is flat; shell 1 is the two disks at
 * (-h, -a/2) and (-h, a/2) that a probe at P touches when a = 2 r. With
 * probe_group, a probe disk at P. Every site must lie inside the domain:
 * a lattice cut by an edge would not have K shells. */
static int generate_shells(struct setup *su, const struct param_section *s, const struct block_params *b,
                           int material, int group, int source)
{
    const struct domain_params *dom = su->dom;
    double a = b->spacing, h = a * sqrt(3.0) / 2.0, r = b->radius;
    long K = (long)b->shells, q, t;
    for (q = -K; q <= 0; q++)
        for (t = -K; t <= K; t++) {
            long d = (labs(q) + labs(t) + labs(q + t)) / 2;
            double x = b->probe_x + (double)q * h, y = b->probe_y + (double)q * 0.5 * a + (double)t * a, excess;
            struct particle_spec ps;
            int probe = q == 0 && t == 0;
            if (d > K || (q == 0 && !probe) || (probe && !b->probe_group))
                continue;
            if (!setup_place(dom, 0.0, &x, &y, r, &excess)) {
                params_error(su->prm, su->prm->path, s->line, s->name, "shells",
                             "%ld shells reach past the domain's edge by %g m: move probe_x, probe_y or enlarge "
                             "the domain", K, excess);
                return DEM2D_EINPUT;
            }
            ps = block_disk(b, material, group, x, y, r);
            if (probe) {
                int g = setup_group_index(su->prm, b->probe_group);
                /* enum motion_kind and enum group_motion agree on free, fixed, prescribed */
                ps.group = g;
                ps.motion = ((const struct group_params *)params_nth(su->prm, SECTION_GROUP, (size_t)g)->data)->motion;
            }
            if (setup_add(su, &ps, source, 0, 0) != DEM2D_OK)
                return DEM2D_ERUN;
        }
    return DEM2D_OK;
}

/* A uniform grid over the domain for the overlap test of the random fill. */
struct fill_grid {
    int nx, ny;
    double hx, hy;
    long *head, *next;
};

static long grid_cell(const struct fill_grid *g, const struct domain_params *dom, double x, double y)
{
    int cx = (int)((x - dom->xmin) / g->hx), cy = (int)((y - dom->ymin) / g->hy);
    cx = cx < 0 ? 0 : cx >= g->nx ? g->nx - 1 : cx;
    cy = cy < 0 ? 0 : cy >= g->ny ? g->ny - 1 : cy;
    return (long)cy * g->nx + cx;
}

static int overlaps(const struct fill_grid *g, const struct particles *pt, const struct domain_params *dom,
                    double x, double y, double r)
{
    double lx = dom->xmax - dom->xmin, ly = dom->ymax - dom->ymin;
    long c = grid_cell(g, dom, x, y);
    int cx = (int)(c % g->nx), cy = (int)(c / g->nx), dx, dy;
    int rx = g->nx < 3 ? g->nx : 3, ry = g->ny < 3 ? g->ny : 3;
    for (dy = 0; dy < ry; dy++)
        for (dx = 0; dx < rx; dx++) {
            int ox = g->nx < 3 ? dx : cx + dx - 1, oy = g->ny < 3 ? dy : cy + dy - 1;
            long j;
            if (ox < 0 || ox >= g->nx) {
                if (!dom->periodic_x)
                    continue;
                ox = (ox + g->nx) % g->nx;
            }
            if (oy < 0 || oy >= g->ny) {
                if (!dom->periodic_y)
                    continue;
                oy = (oy + g->ny) % g->ny;
            }
            for (j = g->head[(long)oy * g->nx + ox]; j >= 0; j = g->next[j]) {
                double ddx = x - pt->x[j], ddy = y - pt->y[j], s = r + pt->radius[j];
                if (dom->periodic_x)
                    ddx -= lx * nearbyint(ddx / lx);
                if (dom->periodic_y)
                    ddy -= ly * nearbyint(ddy / ly);
                if (ddx * ddx + ddy * ddy < s * s)
                    return 1;
            }
        }
    return 0;
}

static int generate_random(struct setup *su, const struct block_params *b, int material, int group, int source,
                           const struct param_section *s)
{
    const struct domain_params *dom = su->dom;
    const struct particles *pt = su->p;
    struct params *errs = su->prm;
    gsl_rng *rng = su->rng;
    struct fill_grid g;
    double rmax = b->radius_max, lx = dom->xmax - dom->xmin, ly = dom->ymax - dom->ymin;
    size_t i, total = pt->n + (size_t)b->count;
    long placed = 0;
    int wx = wraps(dom->periodic_x, b->xmin, b->xmax, dom->xmin, dom->xmax);
    int wy = wraps(dom->periodic_y, b->ymin, b->ymax, dom->ymin, dom->ymax);
    int rc = DEM2D_OK;

    for (i = 0; i < pt->n; i++)
        if (pt->radius[i] > rmax)
            rmax = pt->radius[i];
    g.nx = (int)fmin(lx / (2 * rmax), 4096.0);
    g.ny = (int)fmin(ly / (2 * rmax), 4096.0);
    g.nx = g.nx < 1 ? 1 : g.nx;
    g.ny = g.ny < 1 ? 1 : g.ny;
    g.hx = lx / g.nx;
    g.hy = ly / g.ny;
    g.head = util_calloc((size_t)g.nx * (size_t)g.ny, sizeof *g.head);
    g.next = util_calloc(total, sizeof *g.next);
    if (!g.head || !g.next) {
        free(g.head);
        free(g.next);
        return DEM2D_ERUN;
    }
    for (i = 0; i < (size_t)g.nx * (size_t)g.ny; i++)
        g.head[i] = -1;
    for (i = 0; i < pt->n; i++) {
        long c = grid_cell(&g, dom, pt->x[i], pt->y[i]);
        g.next[i] = g.head[c];
        g.head[c] = (long)i;
    }
    while (placed < b->count) {
        double r = b->radius_min + (b->radius_max - b->radius_min) * gsl_rng_uniform(rng);
        double x0 = wx ? b->xmin : b->xmin + r, x1 = wx ? b->xmax : b->xmax - r;
        double y0 = wy ? b->ymin : b->ymin + r, y1 = wy ? b->ymax : b->ymax - r;
        long attempt;
        int done = 0;
        if (x1 <= x0 || y1 <= y0) {
            params_error(errs, errs->path, s->line, s->name, "radius_max", "a disk of radius %g does not fit the region", r);
            rc = DEM2D_EINPUT;
            break;
        }
        for (attempt = 0; attempt < b->max_attempts && !done; attempt++) {
            double x = x0 + (x1 - x0) * gsl_rng_uniform(rng), y = y0 + (y1 - y0) * gsl_rng_uniform(rng), excess;
            struct particle_spec ps;
            if (!setup_place(dom, 0.0, &x, &y, r, &excess) || overlaps(&g, pt, dom, x, y, r))
                continue;
            ps = block_disk(b, material, group, x, y, r);
            if (setup_add(su, &ps, source, 0, 0) != DEM2D_OK) {
                rc = DEM2D_ERUN;
                break;
            }
            {
                long c = grid_cell(&g, dom, x, y);
                g.next[pt->n - 1] = g.head[c];
                g.head[c] = (long)(pt->n - 1);
            }
            done = 1;
        }
        if (rc != DEM2D_OK)
            break;
        if (!done) {
            params_error(errs, errs->path, s->line, s->name, "count",
                         "placed only %ld of %lld disks without overlap after %lld attempts for the next one "
                         "(lower count or the radii, or enlarge the region)",
                         placed, b->count, b->max_attempts);
            rc = DEM2D_EINPUT;
            break;
        }
        placed++;
    }
    free(g.head);
    free(g.next);
    return rc;
}

/* ------------------------------------------------------------- expand */

/* The mean of r^2 for r uniform in [a, b]. */
static double mean_square(double a, double b)
{
    return (a * a + a * b + b * b) / 3.0;
}

void setup_expand_estimate(const struct param_section *s, double *n, double *rmax)
{
    const struct block_params *b = s->data;
    double target = b->area_fraction * (b->xmax - b->xmin) * (b->ymax - b->ymin);
    double disk = DEM2D_PI * mean_square(b->radius_min, b->radius_max);
    if (params_is_set(s, "count")) {
        *n = (double)b->count;
        *rmax = b->radius_max * sqrt(target / (*n * disk));
    } else {
        *n = target / disk;
        *rmax = b->radius_max;
    }
}

/* The radii of an expand block: drawn uniform in [radius_min, radius_max],
 * count of them, or without count one after another until their area
 * passes area_fraction of the region's, the last one kept if that brings
 * the area nearer; then all times one factor that makes the area exactly
 * area_fraction of the region's (without count it is within half a disk's
 * area of 1). NULL on memory failure; *n 0 when no disk is nearer. */
static double *expand_radii(struct setup *su, const struct param_section *s, size_t *n, double *scale)
{
    const struct block_params *b = s->data;
    double target = b->area_fraction * (b->xmax - b->xmin) * (b->ymax - b->ymin), sum = 0, *r = NULL;
    size_t cap = 0, i;
    int counted = params_is_set(s, "count");
    *n = 0;
    for (;;) {
        double ri, a;
        if (counted && *n == (size_t)b->count)
            break;
        if (*n == cap) {
            size_t want = counted ? (size_t)b->count : cap ? 2 * cap : 1024;
            double *q = util_realloc(r, want, sizeof *q);
            if (!q) {
                free(r);
                return NULL;
            }
            r = q;
            cap = want;
        }
        ri = b->radius_min + (b->radius_max - b->radius_min) * gsl_rng_uniform(su->rng);
        a = DEM2D_PI * ri * ri;
        if (!counted && sum + a >= target) {
            if (sum + a - target <= target - sum) {
                r[(*n)++] = ri;
                sum += a;
            }
            break;
        }
        r[(*n)++] = ri;
        sum += a;
    }
    *scale = *n ? sqrt(target / sum) : 0.0;
    for (i = 0; i < *n; i++)
        r[i] *= *scale;
    if (!r)
        r = util_calloc(1, sizeof *r);
    return r;
}

/* The distance of x from [lo, hi] along an axis, through the nearest
 * periodic image when the axis (of length l) is periodic. */
static double gap(double x, double lo, double hi, int periodic, double l)
{
    double g = fmax(0.0, fmax(lo - x, x - hi));
    if (periodic) {
        g = fmin(g, fmax(0.0, fmax(lo - (x + l), x + l - hi)));
        g = fmin(g, fmax(0.0, fmax(lo - (x - l), x - l - hi)));
    }
    return g;
}

/* Does a disk of an earlier source reach into the block's region? */
static int reaches_region(const struct block_params *b, const struct domain_params *dom, double x, double y,
                          double r)
{
    double dx = gap(x, b->xmin, b->xmax, dom->periodic_x, dom->xmax - dom->xmin);
    double dy = gap(y, b->ymin, b->ymax, dom->periodic_y, dom->ymax - dom->ymin);
    return dx * dx + dy * dy < r * r;
}

static int generate_expand(struct setup *su, const struct block_params *b, int material, int group, int source,
                           const struct param_section *s)
{
    const struct domain_params *dom = su->dom;
    struct particles *pt = su->p;
    struct params *errs = su->prm;
    struct pack_region reg;
    struct pack_options opt;
    struct pack_result res;
    const struct param_origin *o;
    double *r, *x = NULL, *y = NULL, scale, rmin = INFINITY, rmax = 0;
    size_t n, i;
    int rc;

    reg.xmin = b->xmin;
    reg.xmax = b->xmax;
    reg.ymin = b->ymin;
    reg.ymax = b->ymax;
    reg.wrap_x = wraps(dom->periodic_x, b->xmin, b->xmax, dom->xmin, dom->xmax);
    reg.wrap_y = wraps(dom->periodic_y, b->ymin, b->ymax, dom->ymin, dom->ymax);
    for (i = 0; i < pt->n; i++)
        if (reaches_region(b, dom, pt->x[i], pt->y[i], pt->radius[i])) {
            char where[64];
            snprintf(where, sizeof where, "%g, %g", pt->x[i], pt->y[i]);
            params_error(errs, errs->path, s->line, s->name, NULL,
                         "a disk of an earlier source (at %s) lies in the region, which expand packs alone: give "
                         "the block a region of its own, or add the other disks after it (a later block)",
                         where);
            return DEM2D_EINPUT;
        }
    /* no packing of disks whose radii lie within a ratio of 0.742 is denser than the hexagonal one,
     * pi / sqrt 12 (Heppes 2003, Kennedy 2004, for two sizes; one size: Fejes Toth): no search can
     * reach more, and one that tries does not end for a long time at 10^5 disks */
    if (b->radius_min / b->radius_max >= 0.742 && b->area_fraction > DEM2D_PI / sqrt(12.0)) {
        params_key_error(errs, s, "area_fraction",
                         "%g cannot be packed: no packing of disks with radius_min / radius_max = %.4g (at least "
                         "0.742) is denser than the hexagonal packing, pi / sqrt(12) = 0.9069 (Heppes 2003, Kennedy "
                         "2004); random packings jam near 0.84",
                         b->area_fraction, b->radius_min / b->radius_max);
        return DEM2D_EINPUT;
    }
    if (!(r = expand_radii(su, s, &n, &scale)))
        return DEM2D_ERUN;
    o = params_origin(s, "area_fraction");
    if (n == 0) {
        params_error(errs, o->file, o->line, s->name, "area_fraction",
                     "%g of the region (%g m^2) is less than half the area of a disk drawn in [radius_min, "
                     "radius_max]: no disk to place (give count, or enlarge the region)",
                     b->area_fraction, (b->xmax - b->xmin) * (b->ymax - b->ymin));
        free(r);
        return DEM2D_EINPUT;
    }
    for (i = 0; i < n; i++) {
        rmin = fmin(rmin, r[i]);
        rmax = fmax(rmax, r[i]);
    }
    x = util_calloc(n, sizeof *x);
    y = util_calloc(n, sizeof *y);
    if (!x || !y) {
        free(r);
        free(x);
        free(y);
        return DEM2D_ERUN;
    }
    pack_options_default(&opt);
    opt.tolerance = b->overlap_tolerance;
    opt.max_iterations = b->max_iterations;
    opt.max_seconds = b->max_seconds;
    rc = pack_expand(n, r, x, y, &reg, &opt, su->rng, &res);
    if (rc == DEM2D_EINPUT) {
        const double lx = b->xmax - b->xmin, ly = b->ymax - b->ymin;
        switch (res.status) {
        case PACK_NOFIT: {
            /* with count the radii follow from it, without they are given */
            const char *key = params_is_set(s, "count") ? "count" : "radius_max";
            const struct param_origin *ok = params_origin(s, key);
            params_error(errs, ok->file, ok->line, s->name, key,
                         "%zu disks at an area fraction of %g have radii up to %g m, which do not fit the region "
                         "(%g x %g m%s)",
                         n, b->area_fraction, rmax, lx, ly,
                         reg.wrap_x || reg.wrap_y
                             ? "; a periodic side must be at least 4 largest radii and 0.6 mean radii long"
                             : "");
            break;
        }
        case PACK_UNPLACED:
            params_error(errs, o->file, o->line, s->name, "area_fraction",
                         "no free place found for %zu disks at an area fraction of %.3g (the random placement "
                         "before the expansion): enlarge the region",
                         n, res.fraction);
            break;
        case PACK_JAMMED: {
            /* what failed is the overlap; the radii may well have reached the fraction */
            char where[128];
            if (res.fraction >= b->area_fraction * (1.0 - 1e-6))
                snprintf(where, sizeof where, "is reached only with overlapping disks: they jammed, and");
            else
                snprintf(where, sizeof where, "is not reached: the disks jam at an area fraction of %.4g, where",
                         res.fraction);
            params_error(errs, o->file, o->line, s->name, "area_fraction",
                         "%g %s their mean overlap stays at %.3g of the mean radius, above overlap_tolerance %g, "
                         "after %lld iterations and %d annealings; lower area_fraction (random packings of such "
                         "disks jam near 0.84 in a periodic box, less between walls) or raise overlap_tolerance",
                         b->area_fraction, where, res.mean_overlap / res.mean_radius, b->overlap_tolerance,
                         res.iterations, res.anneals);
            break;
        }
        case PACK_TIMEOUT:
            params_key_error(errs, s, "max_seconds",
                             "%g s passed (%lld iterations) at an area fraction of %.4g with a mean overlap of %.3g of "
                             "the mean radius, above overlap_tolerance %g: lower area_fraction (random packings of "
                             "such disks jam near 0.84), or raise max_seconds",
                             b->max_seconds, res.iterations, res.fraction, res.mean_overlap / res.mean_radius,
                             b->overlap_tolerance);
            break;
        default: {
            params_key_error(errs, s, "max_iterations",
                         "%lld iterations reached an area fraction of %.4g with a mean overlap of %.3g of the mean "
                         "radius, above overlap_tolerance %g: raise max_iterations or lower area_fraction",
                         res.iterations, res.fraction, res.mean_overlap / res.mean_radius, b->overlap_tolerance);
            break;
        }
        }
    }
    for (i = 0; i < n && rc == DEM2D_OK; i++) {
        double px = x[i], py = y[i], excess;
        struct particle_spec ps;
        if (!setup_place(dom, 0.0, &px, &py, r[i], &excess)) {
            /* pack_expand keeps every disk inside the region, which lies in the domain */
            DEM2D_ERROR("[%s]: a packed disk reaches %g m past the domain (a bug)", s->name, excess);
            rc = DEM2D_ERUN;
            break;
        }
        ps = block_disk(b, material, group, px, py, r[i]);
        rc = setup_add(su, &ps, source, 0, 0) == DEM2D_OK ? DEM2D_OK : DEM2D_ERUN;
    }
    if (rc == DEM2D_OK && su->notes)
        textbuf_printf(su->notes,
                       "dem2d: [%s] expand: %zu disks of radius %.6g to %.6g m (the radii drawn times %.6g), area "
                       "fraction %.6g; mean overlap %.3g of the mean radius (largest %.3g) over %zu overlapping "
                       "pairs, after %lld iterations and %d annealings\n",
                       s->name, n, rmin, rmax, scale, res.fraction, res.mean_overlap / res.mean_radius,
                       res.max_overlap / res.mean_radius, res.n_contacts, res.iterations, res.anneals);
    free(r);
    free(x);
    free(y);
    return rc;
}

/* Gaussian velocities, the block's momentum removed, scaled so that the mean
 * translational kinetic energy per disk is exactly the target. */
static int give_velocities(struct particles *pt, size_t from, const struct block_params *b, gsl_rng *rng,
                           struct params *errs, const struct param_section *s)
{
    size_t i, n = pt->n - from;
    double px = 0, py = 0, m = 0, ke = 0, scale;
    if (b->motion == MOTION_FIXED)
        return DEM2D_OK;
    if (b->kinetic_energy > 0) {
        if (n < 2) {
            params_error(errs, errs->path, s->line, s->name, "kinetic_energy",
                         "needs at least two disks to give zero momentum");
            return DEM2D_EINPUT;
        }
        for (i = from; i < pt->n; i++) {
            pt->vx[i] = gsl_ran_gaussian_ziggurat(rng, 1.0);
            pt->vy[i] = gsl_ran_gaussian_ziggurat(rng, 1.0);
            px += pt->mass[i] * pt->vx[i];
            py += pt->mass[i] * pt->vy[i];
            m += pt->mass[i];
        }
        for (i = from; i < pt->n; i++) {
            pt->vx[i] -= px / m;
            pt->vy[i] -= py / m;
            ke += 0.5 * pt->mass[i] * (pt->vx[i] * pt->vx[i] + pt->vy[i] * pt->vy[i]);
        }
        scale = sqrt(b->kinetic_energy * (double)n / ke);
        for (i = from; i < pt->n; i++) {
            pt->vx[i] *= scale;
            pt->vy[i] *= scale;
        }
    }
    for (i = from; i < pt->n; i++) {
        pt->vx[i] += b->vx;
        pt->vy[i] += b->vy;
    }
    return DEM2D_OK;
}

int setup_generate(struct setup *su, const struct param_section *s)
{
    const struct block_params *b = s->data;
    struct particles *pt = su->p;
    size_t from = pt->n;
    int material = b->material ? materials_find(su->mt, b->material) : -1, rc;
    int group = b->group ? setup_group_index(su->prm, b->group) : -1;
    int source = setup_source(su, su->prm->path, s->name, s->line);
    if (source < 0)
        return DEM2D_ERUN;
    switch (b->generator) {
    case GENERATOR_FILE: {
        const char *path = setup_path(su, b->file);
        return path ? setup_read_csv(su, path) : DEM2D_ERUN;
    }
    case GENERATOR_HEX:
        rc = generate_hex(su, b, material, group, source);
        break;
    case GENERATOR_EXPAND:
        rc = generate_expand(su, b, material, group, source, s);
        break;
    case GENERATOR_SHELLS:
        rc = generate_shells(su, s, b, material, group, source);
        break;
    default:
        rc = generate_random(su, b, material, group, source, s);
        break;
    }
    if (rc != DEM2D_OK)
        return rc;
    if (pt->n == from) {
        params_error(su->prm, su->prm->path, s->line, s->name, NULL, "the block holds no disk (region too small?)");
        return DEM2D_EINPUT;
    }
    return give_velocities(pt, from, b, su->rng, su->prm, s);
}

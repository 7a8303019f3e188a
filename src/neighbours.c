/** @file neighbours.c
 * Verlet lists with a skin, built from the cell list's half-shell stencil. */
#include "dem2d/neighbours.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

int neighbours_init(struct neighbours *nb, double skin, int threads)
{
    memset(nb, 0, sizeof *nb);
    nb->skin = skin;
    nb->n_threads = threads;
    return DEM2D_OK;
}

static void list_free(struct pair_list *l)
{
    free(l->start);
    free(l->j);
    free(l->shift);
    memset(l, 0, sizeof *l);
}

void neighbours_free(struct neighbours *nb)
{
    int t;
    if (nb->parts)
        for (t = 0; t < 2 * nb->n_parts; t++)
            list_free(&nb->parts[t]);
    free(nb->parts);
    list_free(&nb->mie);
    list_free(&nb->contact);
    free(nb->x0);
    free(nb->y0);
    free(nb->r0);
    memset(nb, 0, sizeof *nb);
}

double neighbours_range(const struct particles *p, const struct materials *mt)
{
    size_t i, a, b, n = mt->n;
    double range = 0, *rmax = util_calloc(n, sizeof *rmax);
    if (!rmax)
        return -1;
    for (i = 0; i < p->n; i++)
        if (p->radius[i] > rmax[p->material[i]])
            rmax[p->material[i]] = p->radius[i];
    for (a = 0; a < n; a++)
        for (b = 0; b < n; b++) {
            double r = materials_law(mt, (int)a, (int)b)->cutoff_factor * (rmax[a] + rmax[b]);
            if (rmax[a] > 0 && rmax[b] > 0 && r > range)
                range = r;
        }
    free(rmax);
    return range;
}

int neighbours_stale(const struct neighbours *nb, const struct particles *p)
{
    size_t i;
    double d2max = 0, grow = 0;
    if (nb->n_builds == 0 || nb->n != p->n)
        return 1;
#pragma omp parallel for num_threads(nb->n_threads) schedule(static) reduction(max : d2max, grow) if (p->n > 10000)
    for (i = 0; i < p->n; i++) {
        double dx = p->x[i] - nb->x0[i], dy = p->y[i] - nb->y0[i], d2 = dx * dx + dy * dy, g = p->radius[i] - nb->r0[i];
        d2max = d2 > d2max ? d2 : d2max;
        grow = g > grow ? g : grow;
    }
    return 2.0 * sqrt(d2max) + 2.0 * nb->max_cutoff_factor * grow > nb->skin;
}

static int reserve(struct pair_list *l, size_t n_rows, size_t n_pairs)
{
    if (n_rows + 1 > l->cap_rows) {
        size_t *q = util_realloc(l->start, n_rows + 1, sizeof *q);
        if (!q)
            return DEM2D_ERUN;
        l->start = q;
        l->cap_rows = n_rows + 1;
    }
    if (n_pairs > l->cap_pairs) {
        size_t cap = l->cap_pairs ? l->cap_pairs : 1024;
        uint32_t *j;
        uint8_t *s;
        while (cap < n_pairs)
            cap *= 2;
        j = util_realloc(l->j, cap, sizeof *j);
        if (!j)
            return DEM2D_ERUN;
        l->j = j;
        s = util_realloc(l->shift, cap, sizeof *s);
        if (!s)
            return DEM2D_ERUN;
        l->shift = s;
        l->cap_pairs = cap;
    }
    return DEM2D_OK;
}

static inline int push(struct pair_list *l, size_t j, int code)
{
    if (l->n_pairs == l->cap_pairs && reserve(l, 0, l->n_pairs + 1) != DEM2D_OK)
        return DEM2D_ERUN;
    l->j[l->n_pairs] = (uint32_t)j;
    l->shift[l->n_pairs] = (uint8_t)code;
    l->n_pairs++;
    return DEM2D_OK;
}

/* The rows of the particles of cells [c0, c1) (consecutive particles i0 ..),
 * into lists whose row k is particle i0 + k. */
static int build_rows(const struct neighbours *nb, const struct particles *p, const struct cells *c,
                      const struct materials *mt, const struct domain_params *dom, size_t c0, size_t c1,
                      struct pair_list *mie, struct pair_list *con)
{
    size_t ci, a, i0 = c->start[c0];
    double lx = dom->xmax - dom->xmin, ly = dom->ymax - dom->ymin, skin = nb->skin;
    const double *x = p->x, *y = p->y, *rad = p->radius;
    mie->n_pairs = con->n_pairs = 0;
    if (reserve(mie, c->start[c1] - i0, mie->cap_pairs) != DEM2D_OK ||
        reserve(con, c->start[c1] - i0, con->cap_pairs) != DEM2D_OK)
        return DEM2D_ERUN;
    for (ci = c0; ci < c1; ci++)
        for (a = c->start[ci]; a < c->start[ci + 1]; a++) {
            size_t i = c->order[a];
            int k, rigid = p->motion[i] == MOTION_PRESCRIBED && p->group[i] >= 0;
            const struct pair_law *row = &mt->law[(size_t)p->material[i] * mt->n];
            double ri = rad[i];
            mie->start[i - i0] = mie->n_pairs;
            con->start[i - i0] = con->n_pairs;
            for (k = 0; k < CELLS_STENCIL; k++) {
                size_t cj, b;
                double sx, sy, xi, yi;
                int code;
                if (!cells_neighbour(c, ci, k, &cj, &sx, &sy))
                    continue;
                /* the image of j is at x_j + shift: x_i - (x_j + shift) = (x_i - s) - x_j */
                xi = x[i] - sx;
                yi = y[i] - sy;
                code = ((sx > 0 ? 1 : sx < 0 ? -1 : 0) + 1) + 3 * ((sy > 0 ? 1 : 0) + 1);
                for (b = k == 0 ? a + 1 : c->start[cj]; b < c->start[cj + 1]; b++) {
                    size_t j = c->order[b];
                    double dx = xi - x[j], dy = yi - y[j], reach;
                    const struct pair_law *law = &row[p->material[j]];
                    int cd = code;
                    if (c->brute) {
                        double mx = dom->periodic_x ? nearbyint(dx / lx) : 0, my = dom->periodic_y ? nearbyint(dy / ly) : 0;
                        dx -= mx * lx;
                        dy -= my * ly;
                        cd = ((int)mx + 1) + 3 * ((int)my + 1);
                    }
                    reach = law->cutoff_factor * (ri + rad[j]) + skin;
                    if (dx * dx + dy * dy >= reach * reach || law->kind == PAIR_NONE)
                        continue;
                    if (rigid && p->group[j] == p->group[i])
                        continue;
                    if (push(law->kind == PAIR_MIE ? mie : con, j, cd) != DEM2D_OK)
                        return DEM2D_ERUN;
                }
            }
        }
    mie->start[c->start[c1] - i0] = mie->n_pairs;
    con->start[c->start[c1] - i0] = con->n_pairs;
    return DEM2D_OK;
}

/* Append part (rows of particles i0 ..) to the list. */
static int merge(struct pair_list *l, const struct pair_list *part, size_t i0, size_t rows)
{
    size_t k, off = l->n_pairs;
    if (reserve(l, i0 + rows, off + part->n_pairs) != DEM2D_OK)
        return DEM2D_ERUN;
    memcpy(l->j + off, part->j, part->n_pairs * sizeof *part->j);
    memcpy(l->shift + off, part->shift, part->n_pairs * sizeof *part->shift);
    for (k = 0; k <= rows; k++)
        l->start[i0 + k] = off + part->start[k];
    l->n_pairs = off + part->n_pairs;
    return DEM2D_OK;
}

static double wrap(double x, double lo, double hi)
{
    double l = hi - lo;
    if (x >= lo && x < hi)
        return x;
    x = lo + fmod(x - lo, l);
    if (x < lo)
        x += l;
    /* fmod can round up to exactly hi */
    return x >= hi ? lo : x;
}

int neighbours_wrapped(const struct particles *p, const struct domain_params *dom)
{
    size_t i;
    for (i = 0; i < p->n; i++)
        if ((dom->periodic_x && (p->x[i] < dom->xmin || p->x[i] >= dom->xmax)) ||
            (dom->periodic_y && (p->y[i] < dom->ymin || p->y[i] >= dom->ymax)))
            return 0;
    return 1;
}

static int sort_by_cell(struct particles *p, struct cells *c, const struct domain_params *dom, double range, int T)
{
    if (particles_permute(p, c->order, T) != DEM2D_OK)
        return DEM2D_ERUN;
    /* the same cells, now with consecutive particles */
    return cells_build(c, p, dom, range);
}

int neighbours_build(struct neighbours *nb, struct particles *p, struct cells *c, const struct materials *mt,
                     const struct domain_params *dom)
{
    size_t i, n = p->n, bounds[65];
    double range = neighbours_range(p, mt), lx = dom->xmax - dom->xmin, ly = dom->ymax - dom->ymin;
    int ix, iy, t, T = nb->n_threads > 64 ? 64 : nb->n_threads < 1 ? 1 : nb->n_threads, failed = 0;

    if (range < 0)
        return DEM2D_ERUN;
    if (n > UINT32_MAX) {
        DEM2D_ERROR("%zu particles: the neighbour lists index at most %lu", n, (unsigned long)UINT32_MAX);
        return DEM2D_ERUN;
    }
    /* positions are wrapped into the box here only: between builds a particle
     * moves on continuously across a periodic edge and its pairs' image codes
     * stay right */
    for (i = 0; i < n; i++) {
        if (dom->periodic_x)
            p->x[i] = wrap(p->x[i], dom->xmin, dom->xmax);
        if (dom->periodic_y)
            p->y[i] = wrap(p->y[i], dom->ymin, dom->ymax);
    }
    if (cells_build(c, p, dom, range + nb->skin) != DEM2D_OK ||
        sort_by_cell(p, c, dom, range + nb->skin, T) != DEM2D_OK)
        return DEM2D_ERUN;
    for (iy = -1; iy <= 1; iy++)
        for (ix = -1; ix <= 1; ix++) {
            nb->shift_x[(ix + 1) + 3 * (iy + 1)] = ix * lx;
            nb->shift_y[(ix + 1) + 3 * (iy + 1)] = iy * ly;
        }
    nb->max_cutoff_factor = mt->max_cutoff_factor;
    if (T > 1 && n < 1000)
        T = 1;
    /* cell ranges with about n / T particles each */
    bounds[0] = 0;
    for (t = 1; t < T; t++) {
        size_t cc = bounds[t - 1];
        while (cc < c->n_cells && c->start[cc] < n / (size_t)T * (size_t)t)
            cc++;
        bounds[t] = cc;
    }
    bounds[T] = c->n_cells;
    if (T == 1) {
        if (build_rows(nb, p, c, mt, dom, 0, c->n_cells, &nb->mie, &nb->contact) != DEM2D_OK)
            return DEM2D_ERUN;
    } else {
        if (!nb->parts) {
            nb->parts = util_calloc(2 * (size_t)T, sizeof *nb->parts);
            if (!nb->parts)
                return DEM2D_ERUN;
            nb->n_parts = T;
        }
#pragma omp parallel for num_threads(T) schedule(static, 1) reduction(| : failed)
        for (t = 0; t < T; t++)
            failed |= build_rows(nb, p, c, mt, dom, bounds[t], bounds[t + 1], &nb->parts[2 * t],
                                 &nb->parts[2 * t + 1]) != DEM2D_OK;
        if (failed)
            return DEM2D_ERUN;
        nb->mie.n_pairs = nb->contact.n_pairs = 0;
        for (t = 0; t < T; t++) {
            size_t i0 = c->start[bounds[t]], rows = c->start[bounds[t + 1]] - i0;
            if (merge(&nb->mie, &nb->parts[2 * t], i0, rows) != DEM2D_OK ||
                merge(&nb->contact, &nb->parts[2 * t + 1], i0, rows) != DEM2D_OK)
                return DEM2D_ERUN;
        }
    }
    if (n > nb->cap) {
        double *x0 = util_realloc(nb->x0, n, sizeof *x0), *y0, *r0;
        if (!x0)
            return DEM2D_ERUN;
        nb->x0 = x0;
        if (!(y0 = util_realloc(nb->y0, n, sizeof *y0)))
            return DEM2D_ERUN;
        nb->y0 = y0;
        if (!(r0 = util_realloc(nb->r0, n, sizeof *r0)))
            return DEM2D_ERUN;
        nb->r0 = r0;
        nb->cap = n;
    }
    memcpy(nb->x0, p->x, n * sizeof *p->x);
    memcpy(nb->y0, p->y, n * sizeof *p->y);
    memcpy(nb->r0, p->radius, n * sizeof *p->radius);
    nb->n = n;
    nb->n_builds++;
    return DEM2D_OK;
}

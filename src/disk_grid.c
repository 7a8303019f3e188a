/** @file disk_grid.c
 * A grid of some of the disks and the visit of those near a point
 * (disk_grid.h). */
#include "dem2d/disk_grid.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dem2d/util.h"

/* Cell of a coordinate along one axis: wrapped when periodic, clamped
 * otherwise. */
static long cell_of(double x, double lo, double len, double h, int n, int periodic)
{
    long c;
    double u = x - lo;
    if (periodic)
        u -= len * floor(u / len);
    c = (long)floor(u / h);
    return c < 0 ? 0 : c >= n ? n - 1 : c;
}

static size_t grid_cell(const struct disk_grid *G, const struct domain_params *d, double x, double y)
{
    return (size_t)cell_of(y, d->ymin, d->ymax - d->ymin, G->hy, G->ny, d->periodic_y) * (size_t)G->nx +
           (size_t)cell_of(x, d->xmin, d->xmax - d->xmin, G->hx, G->nx, d->periodic_x);
}

int disk_grid_build(struct disk_grid *G, const struct particles *p, const struct domain_params *d, double base,
                    double extra, size_t per_disk, size_t spare, disk_grid_keep keep, const void *ctx)
{
    double lx = d->xmax - d->xmin, ly = d->ymax - d->ymin, h;
    size_t i, n = 0, c, n_cells;
    long nx, ny;
    G->rmax = 0;
    G->rmin = INFINITY;
    for (i = 0; i < p->n; i++)
        if (keep(ctx, p, i)) {
            n++;
            G->rmax = p->radius[i] > G->rmax ? p->radius[i] : G->rmax;
            G->rmin = p->radius[i] < G->rmin ? p->radius[i] : G->rmin;
        }
    h = base + G->rmax + extra;
    nx = (long)fmax(1.0, fmin(4096.0, floor(lx / h)));
    ny = (long)fmax(1.0, fmin(4096.0, floor(ly / h)));
    while ((size_t)nx * (size_t)ny > per_disk * n + spare) {
        nx = nx > 1 ? (nx + 1) / 2 : 1;
        ny = ny > 1 ? (ny + 1) / 2 : 1;
    }
    n_cells = (size_t)nx * (size_t)ny;
    if (n_cells + 1 > G->cap_cells) {
        size_t *q = util_realloc(G->start, n_cells + 1, sizeof *q);
        if (!q)
            return DEM2D_ERUN;
        G->start = q;
        G->cap_cells = n_cells + 1;
    }
    if (n > G->cap) {
        size_t *q = util_realloc(G->list, n, sizeof *q);
        if (!q)
            return DEM2D_ERUN;
        G->list = q;
        G->cap = n;
    }
    G->nx = (int)nx;
    G->ny = (int)ny;
    G->hx = lx / (double)nx;
    G->hy = ly / (double)ny;
    G->n = n;
    memset(G->start, 0, (n_cells + 1) * sizeof *G->start);
    /* counting sort: counts, prefix sums, then placement in index order */
    for (i = 0; i < p->n; i++)
        if (keep(ctx, p, i))
            G->start[grid_cell(G, d, p->x[i], p->y[i]) + 1]++;
    for (c = 0; c < n_cells; c++)
        G->start[c + 1] += G->start[c];
    for (i = 0; i < p->n; i++)
        if (keep(ctx, p, i))
            G->list[G->start[grid_cell(G, d, p->x[i], p->y[i])]++] = i;
    for (c = n_cells; c > 0; c--)
        G->start[c] = G->start[c - 1];
    G->start[0] = 0;
    return DEM2D_OK;
}

void disk_grid_free(struct disk_grid *G)
{
    free(G->start);
    free(G->list);
    memset(G, 0, sizeof *G);
}

/* The cells [lo, hi] along an axis of n cells, as at most n distinct
 * cells: *first and *count, to be taken modulo n when periodic. */
static void span(long lo, long hi, int n, int periodic, long *first, long *count)
{
    if (!periodic) {
        lo = lo < 0 ? 0 : lo;
        hi = hi >= n ? n - 1 : hi;
        *first = lo;
        *count = hi >= lo ? hi - lo + 1 : 0;
    } else if (hi - lo + 1 >= n) {
        *first = 0;
        *count = n;
    } else {
        *first = lo;
        *count = hi - lo + 1;
    }
}

void disk_grid_visit(const struct disk_grid *G, const struct particles *p, const struct domain_params *d, double x,
                     double y, double reach, disk_grid_visit_fn visit, void *ctx)
{
    double lx = d->xmax - d->xmin, ly = d->ymax - d->ymin;
    long cx, cy, sx, sy, fx, nx, fy, ny, a, b;
    if (G->n == 0)
        return;
    cx = cell_of(x, d->xmin, lx, G->hx, G->nx, d->periodic_x);
    cy = cell_of(y, d->ymin, ly, G->hy, G->ny, d->periodic_y);
    /* in cells, at most the grid's: reach may be any size (a huge grain_search) */
    sx = reach >= G->nx * G->hx ? G->nx : (long)ceil(reach / G->hx);
    sy = reach >= G->ny * G->hy ? G->ny : (long)ceil(reach / G->hy);
    span(cx - sx, cx + sx, G->nx, d->periodic_x, &fx, &nx);
    span(cy - sy, cy + sy, G->ny, d->periodic_y, &fy, &ny);
    for (b = 0; b < ny; b++) {
        long row = ((fy + b) % G->ny + G->ny) % G->ny;
        for (a = 0; a < nx; a++) {
            size_t c = (size_t)row * (size_t)G->nx + (size_t)(((fx + a) % G->nx + G->nx) % G->nx), k;
            for (k = G->start[c]; k < G->start[c + 1]; k++) {
                size_t j = G->list[k];
                double dx = p->x[j] - x, dy = p->y[j] - y;
                if (d->periodic_x)
                    dx -= lx * nearbyint(dx / lx);
                if (d->periodic_y)
                    dy -= ly * nearbyint(dy / ly);
                visit(ctx, p, j, dx, dy);
            }
        }
    }
}

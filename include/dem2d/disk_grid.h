/** @file disk_grid.h
 * A grid of some of the disks, for "which disks lie near this point" at
 * the positions they have when it is built: a counting sort into cells of
 * a chosen side (at most 4096 along an axis and a chosen number per disk),
 * positions wrapped into the box along periodic axes, and a visit of every
 * binned disk in the cells within a reach of a point, each with its
 * minimum-image separation. Growth finds the grains that set a split
 * radius and the grains its disks press through one, and books the pair
 * energy of the disks whose radius it changed through another (growth.h).
 *
 * The visit takes every binned disk of the cells it covers, the point's
 * own disk and disks killed since the build included: the caller decides
 * what counts. A reach at least the grid's extent along an axis visits
 * every cell of it once.
 */
#ifndef DEM2D_DISK_GRID_H
#define DEM2D_DISK_GRID_H

#include <math.h>
#include <stddef.h>
#include "dem2d/params.h"
#include "dem2d/particles.h"

struct disk_grid {
    int nx, ny;
    double hx, hy;            /**< cell sides [m] */
    double rmax, rmin;        /**< largest and smallest radius binned [m] */
    size_t n, cap, cap_cells;
    size_t *start;            /**< nx ny + 1 */
    size_t *list;             /**< the binned disks' indices, by cell, in index order within a cell */
};

/** Which disks a grid bins. */
typedef int (*disk_grid_keep)(const void *ctx, const struct particles *p, size_t i);

/** Bin the disks that keep(ctx, p, i) takes in cells of side at least
 * base + the largest radius binned + extra, added in that order, at most
 * per_disk cells for each disk binned plus `spare` (fewer, larger cells in
 * a sparse system). */
int disk_grid_build(struct disk_grid *G, const struct particles *p, const struct domain_params *d, double base,
                    double extra, size_t per_disk, size_t spare, disk_grid_keep keep, const void *ctx);
void disk_grid_free(struct disk_grid *G);

/** What a visit does with binned disk j at the minimum-image separation
 * (dx, dy) = x_j - x of the point. */
typedef void (*disk_grid_visit_fn)(void *ctx, const struct particles *p, size_t j, double dx, double dy);

/* inline, so that a caller's visit is inlined into the loop: it runs for every pair a search finds */

/* Cell of a coordinate along one axis: wrapped when periodic, clamped
 * otherwise. */
static inline long disk_grid_cell_of(double x, double lo, double len, double h, int n, int periodic)
{
    long c;
    double u = x - lo;
    if (periodic)
        u -= len * floor(u / len);
    c = (long)floor(u / h);
    return c < 0 ? 0 : c >= n ? n - 1 : c;
}

/* The cells [lo, hi] along an axis of n cells, as at most n distinct
 * cells: *first and *count, to be taken modulo n when periodic. */
static inline void disk_grid_span(long lo, long hi, int n, int periodic, long *first, long *count)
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

/** Visit every binned disk in the cells within `reach` of (x, y). */
static inline void disk_grid_visit(const struct disk_grid *G, const struct particles *p,
                                   const struct domain_params *d, double x, double y, double reach,
                                   disk_grid_visit_fn visit, void *ctx)
{
    double lx = d->xmax - d->xmin, ly = d->ymax - d->ymin;
    long cx, cy, sx, sy, fx, nx, fy, ny, a, b;
    if (G->n == 0)
        return;
    cx = disk_grid_cell_of(x, d->xmin, lx, G->hx, G->nx, d->periodic_x);
    cy = disk_grid_cell_of(y, d->ymin, ly, G->hy, G->ny, d->periodic_y);
    /* in cells, at most the grid's: reach may be any size (a huge grain_search) */
    sx = reach >= G->nx * G->hx ? G->nx : (long)ceil(reach / G->hx);
    sy = reach >= G->ny * G->hy ? G->ny : (long)ceil(reach / G->hy);
    disk_grid_span(cx - sx, cx + sx, G->nx, d->periodic_x, &fx, &nx);
    disk_grid_span(cy - sy, cy + sy, G->ny, d->periodic_y, &fy, &ny);
    for (b = 0; b < ny; b++) {
        long row = ((fy + b) % G->ny + G->ny) % G->ny;
        for (a = 0; a < nx; a++) {
            size_t c = (size_t)row * (size_t)G->nx + (size_t)(((fx + a) % G->nx + G->nx) % G->nx), k;
            for (k = G->start[c]; k < G->start[c + 1]; k++) {
                size_t j = G->list[k];
                double dx = p->x[j] - x, dy = p->y[j] - y;
                /* within half a side nearbyint gives 0: the division only where it may not */
                if (d->periodic_x && fabs(dx) > 0.5 * lx)
                    dx -= lx * nearbyint(dx / lx);
                if (d->periodic_y && fabs(dy) > 0.5 * ly)
                    dy -= ly * nearbyint(dy / ly);
                visit(ctx, p, j, dx, dy);
            }
        }
    }
}

#endif

/** @file disk_grid.c
 * A grid of some of the disks and the visit of those near a point
 * (disk_grid.h). */
#include "dem2d/disk_grid.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dem2d/util.h"

static size_t grid_cell(const struct disk_grid *G, const struct domain_params *d, double x, double y)
{
    return (size_t)disk_grid_cell_of(y, d->ymin, d->ymax - d->ymin, G->hy, G->ny, d->periodic_y) * (size_t)G->nx +
           (size_t)disk_grid_cell_of(x, d->xmin, d->xmax - d->xmin, G->hx, G->nx, d->periodic_x);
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

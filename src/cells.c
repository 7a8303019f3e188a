/** @file cells.c
 * Cell list by counting sort and the half-shell stencil. */
#include "dem2d/cells.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static int ensure(size_t **a, size_t *cap, size_t n)
{
    size_t *q;
    if (n <= *cap)
        return DEM2D_OK;
    q = util_realloc(*a, n, sizeof *q);
    if (!q)
        return DEM2D_ERUN;
    *a = q;
    *cap = n;
    return DEM2D_OK;
}

int cells_build(struct cells *c, const struct particles *p, const struct domain_params *dom, double range, int sub)
{
    size_t i, n = p->n, max_cells = 4 * n + 64;
    double nxd, nyd;
    int dx, dy;
    sub = sub == 2 ? 2 : 1;
    c->sub = sub;
    c->range = range;
    c->xmin = dom->xmin;
    c->ymin = dom->ymin;
    c->lx = dom->xmax - dom->xmin;
    c->ly = dom->ymax - dom->ymin;
    c->periodic_x = dom->periodic_x;
    c->periodic_y = dom->periodic_y;
    /* the same comparison as neighbours_images: a small box takes the images */
    c->images = (c->periodic_x && 2 * range > c->lx) || (c->periodic_y && 2 * range > c->ly);
    range /= sub;
    nxd = floor(c->lx / range);
    nyd = floor(c->ly / range);
    nxd = nxd < 1 ? 1 : nxd;
    nyd = nyd < 1 ? 1 : nyd;
    /* a box too wide for its range (the set-up refuses it) must not halve forever */
    nxd = isfinite(nxd) ? nxd : (double)max_cells;
    nyd = isfinite(nyd) ? nyd : (double)max_cells;
    /* a sparse system needs no more cells than a few per particle */
    while (nxd * nyd > (double)max_cells) {
        nxd = nxd > 1 ? floor(nxd / 2) : 1;
        nyd = nyd > 1 ? floor(nyd / 2) : 1;
    }
    c->nx = (int)nxd;
    c->ny = (int)nyd;
    c->image_x = c->images && c->periodic_x && c->nx < 2 * sub + 1;
    c->image_y = c->images && c->periodic_y && c->ny < 2 * sub + 1;
    c->brute = !c->images && ((c->periodic_x && c->nx < 2 * sub + 1) || (c->periodic_y && c->ny < 2 * sub + 1));
    if (c->brute)
        c->nx = c->ny = 1;
    if (c->image_x)
        c->nx = 1;
    if (c->image_y)
        c->ny = 1;
    /* the half stencil: the cell, then every (dx, dy) with dy > 0, or dy = 0
     * and dx > 0; none along an axis whose images the builder takes */
    c->n_stencil = 0;
    for (dy = 0; dy <= (c->image_y ? 0 : sub); dy++)
        for (dx = c->image_x ? 0 : -sub; dx <= (c->image_x ? 0 : sub); dx++)
            if (dy > 0 || dx >= 0) {
                c->stencil[2 * c->n_stencil] = dx;
                c->stencil[2 * c->n_stencil + 1] = dy;
                c->n_stencil++;
            }
    c->hx = c->lx / c->nx;
    c->hy = c->ly / c->ny;
    c->n_cells = (size_t)c->nx * (size_t)c->ny;
    if (ensure(&c->start, &c->cap_cells, c->n_cells + 1) != DEM2D_OK)
        return DEM2D_ERUN;
    {
        size_t cap = c->cap_particles;
        if (ensure(&c->order, &cap, n) != DEM2D_OK)
            return DEM2D_ERUN;
        cap = c->cap_particles;
        if (ensure(&c->cell_of, &cap, n) != DEM2D_OK)
            return DEM2D_ERUN;
        if (n > c->cap_particles)
            c->cap_particles = n;
    }
    memset(c->start, 0, (c->n_cells + 1) * sizeof *c->start);
    for (i = 0; i < n; i++) {
        /* clamped as doubles: a disk far outside (or not finite) must not overflow the cast */
        double fx = floor((p->x[i] - dom->xmin) / c->hx), fy = floor((p->y[i] - dom->ymin) / c->hy);
        long cx = fx >= 0 ? (fx < (double)c->nx ? (long)fx : c->nx - 1) : 0;
        long cy = fy >= 0 ? (fy < (double)c->ny ? (long)fy : c->ny - 1) : 0;
        c->cell_of[i] = (size_t)cy * (size_t)c->nx + (size_t)cx;
        c->start[c->cell_of[i] + 1]++;
    }
    for (i = 0; i < c->n_cells; i++)
        c->start[i + 1] += c->start[i];
    /* stable fill: the start of each cell advances, then is restored */
    for (i = 0; i < n; i++)
        c->order[c->start[c->cell_of[i]]++] = i;
    for (i = c->n_cells; i > 0; i--)
        c->start[i] = c->start[i - 1];
    c->start[0] = 0;
    return DEM2D_OK;
}

void cells_free(struct cells *c)
{
    free(c->start);
    free(c->order);
    free(c->cell_of);
    memset(c, 0, sizeof *c);
}

int cells_neighbour(const struct cells *c, size_t ci, int k, size_t *cj, double *sx, double *sy)
{
    return cells_neighbour_xy(c, (long)(ci % (size_t)c->nx), (long)(ci / (size_t)c->nx), k, cj, sx, sy);
}

static int add_pair(size_t **pairs, size_t *cap, size_t *n, size_t i, size_t j)
{
    if (2 * *n + 2 > *cap) {
        size_t *q = util_realloc(*pairs, *cap ? 2 * *cap : 64, sizeof *q);
        if (!q)
            return DEM2D_ERUN;
        *pairs = q;
        *cap = *cap ? 2 * *cap : 64;
    }
    (*pairs)[2 * *n] = i;
    (*pairs)[2 * *n + 1] = j;
    (*n)++;
    return DEM2D_OK;
}

long cells_collect_pairs(const struct cells *c, const struct particles *p,
                         double (*range2)(const struct particles *, size_t, size_t, void *), void *ctx,
                         size_t **pairs)
{
    size_t ci, cap = 0, n = 0;
    /* a small box: every image along the axes the grid does not step along */
    long nmx = c->image_x ? (long)ceil(c->range / c->lx) : 0, nmy = c->image_y ? (long)ceil(c->range / c->ly) : 0;
    *pairs = NULL;
    for (ci = 0; ci < c->n_cells; ci++) {
        int k;
        for (k = 0; k < c->n_stencil; k++) {
            size_t cj, a, b;
            double sx, sy;
            if (!cells_neighbour(c, ci, k, &cj, &sx, &sy))
                continue;
            for (a = c->start[ci]; a < c->start[ci + 1]; a++) {
                size_t i = c->order[a];
                long mx0 = 0, mx1 = 0, my0 = 0, my1 = 0, mx, my;
                if (c->image_x)
                    cells_image_span(p->x[i] - c->xmin, c->lx, c->range, nmx, &mx0, &mx1);
                if (c->image_y)
                    cells_image_span(p->y[i] - c->ymin, c->ly, c->range, nmy, &my0, &my1);
                /* i with its own images, one of each {+n, -n}: my > 0, or my = 0 and mx > 0 */
                for (my = my0 > 0 ? my0 : 0; k == 0 && my <= my1; my++)
                    for (mx = mx0; mx <= mx1; mx++) {
                        double dx = (double)mx * c->lx, dy = (double)my * c->ly;
                        if ((my > 0 || mx > 0) && dx * dx + dy * dy < range2(p, i, i, ctx) &&
                            add_pair(pairs, &cap, &n, i, i) != DEM2D_OK)
                            goto fail;
                    }
                for (b = k == 0 ? a + 1 : c->start[cj]; b < c->start[cj + 1]; b++) {
                    size_t j = c->order[b];
                    for (my = my0; my <= my1; my++)
                        for (mx = mx0; mx <= mx1; mx++) {
                            double dx = p->x[i] - p->x[j] - sx - (double)mx * c->lx;
                            double dy = p->y[i] - p->y[j] - sy - (double)my * c->ly;
                            if (c->brute) {
                                if (c->periodic_x)
                                    dx -= c->lx * nearbyint(dx / c->lx);
                                if (c->periodic_y)
                                    dy -= c->ly * nearbyint(dy / c->ly);
                            }
                            if (dx * dx + dy * dy < range2(p, i, j, ctx) &&
                                add_pair(pairs, &cap, &n, i, j) != DEM2D_OK)
                                goto fail;
                        }
                }
            }
        }
    }
    return (long)n;
fail:
    free(*pairs);
    *pairs = NULL;
    return -1;
}

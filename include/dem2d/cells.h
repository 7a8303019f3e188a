/** @file cells.h
 * The cell list: particles binned by a counting sort into square-ish cells
 * no smaller than the largest interaction range, visited through a
 * half-shell stencil (self, E, NW, N, NE for cells of the full range) with one periodic shift per cell
 * pair, so that every pair within range is seen exactly once. O(N) per
 * build. When a periodic axis has fewer than 2 sub + 1 cells the list
 * falls back to all pairs with the minimum image (tiny boxes), as long as
 * every periodic side is at least twice the range (a pair then meets one
 * image at most). A periodic side shorter than that (a small box: a pair
 * within range through several images) makes the grid one cell wide along
 * each periodic axis with fewer than 2 sub + 1 cells, the stencil does not
 * step along it, and the builder takes each candidate through every image
 * along it within range (image_x, image_y; cells_image_span).
 */
#ifndef DEM2D_CELLS_H
#define DEM2D_CELLS_H

#include <math.h>
#include <stddef.h>
#include "dem2d/params.h"
#include "dem2d/particles.h"

struct cells {
    int nx, ny;
    double hx, hy;            /**< cell sides [m] */
    double lx, ly;            /**< box lengths [m] */
    double xmin, ymin;        /**< the box's start [m] */
    int periodic_x, periodic_y;
    int brute;                /**< 1: all pairs with the minimum image */
    int images;               /**< 1: a periodic side shorter than twice the range (never with brute) */
    int image_x, image_y;     /**< along x (y) one cell, and every image within range (images only) */
    double range;             /**< the range it was built for [m] */
    int sub;                  /**< cells per interaction range: 1 or 2 */
    int n_stencil;            /**< cells of the half stencil, the cell itself first */
    int stencil[2 * (2 * 2 + 1) * (2 * 2 + 1)];  /**< its offsets (dx, dy) */
    size_t n_cells;
    size_t *start;            /**< n_cells + 1: particles of cell c are order[start[c] .. start[c+1]) */
    size_t *order;            /**< particle indices sorted by cell */
    size_t *cell_of;          /**< cell of each particle */
    size_t cap_cells, cap_particles;
};

#define CELLS_STENCIL_MAX 13

/** Bin the particles for an interaction range `range` [m], in cells of
 * side at least range / sub (sub 1 or 2): with sub = 2 the stencil has 13
 * cells of a quarter of the area, and a third fewer candidate pairs. */
int cells_build(struct cells *c, const struct particles *p, const struct domain_params *dom, double range, int sub);
void cells_free(struct cells *c);

/** The k-th (0 .. n_stencil - 1) half-stencil neighbour of cell ci: its
 * index and the shift to add to its particles' positions. Returns 0 if
 * there is none (beyond a wall). k = 0 is the cell itself. */
int cells_neighbour(const struct cells *c, size_t ci, int k, size_t *cj, double *sx, double *sy);

/** The same for the cell at column cx, row cy (ci = cy nx + cx), without
 * the division that splits ci: for loops that visit a stencil per particle. */
static inline int cells_neighbour_xy(const struct cells *c, long cx, long cy, int k, size_t *cj, double *sx,
                                     double *sy)
{
    cx += c->stencil[2 * k];
    cy += c->stencil[2 * k + 1];
    *sx = *sy = 0;
    if (k > 0 && c->brute)
        return 0;
    if (cx < 0 || cx >= c->nx) {
        if (!c->periodic_x || c->brute)
            return 0;
        *sx = cx < 0 ? -c->lx : c->lx;
        cx = cx < 0 ? cx + c->nx : cx - c->nx;
    }
    if (cy >= c->ny) {
        if (!c->periodic_y || c->brute)
            return 0;
        *sy = c->ly;
        cy -= c->ny;
    }
    *cj = (size_t)cy * (size_t)c->nx + (size_t)cx;
    return 1;
}

/** Along an axis of side L where the grid takes every image (image_x or
 * image_y): the images n, lo <= n <= hi, of particles in [0, L) that can
 * lie within `reach` of a point at offset u (in [0, L)) from the axis'
 * start, x - (x_j + n L) in (-reach, reach); at most nmax away. Rounding is
 * taken on the safe side (a candidate too many is tested and dropped). */
static inline void cells_image_span(double u, double L, double reach, long nmax, long *lo, long *hi)
{
    double a = floor((u - reach) / L - 1e-9), b = ceil((u + reach) / L + 1e-9) - 1.0;
    *lo = a < (double)-nmax ? -nmax : (long)a;
    *hi = b > (double)nmax ? nmax : (long)b;
}

/** Every pair (i < j by visit order) closer than the given per-pair range,
 * for tests: range2(i, j) returns the squared range. Appends pairs to
 * *pairs (2 entries each) and returns the count, or -1 on memory failure.
 * In a small box (images) a pair comes once per image within its range,
 * and i with itself once per pair of images {+n, -n}. */
long cells_collect_pairs(const struct cells *c, const struct particles *p,
                         double (*range2)(const struct particles *, size_t, size_t, void *), void *ctx,
                         size_t **pairs);

#endif

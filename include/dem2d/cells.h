/** @file cells.h
 * The cell list: particles binned by a counting sort into square-ish cells
 * no smaller than the largest interaction range, visited through a
 * half-shell stencil (self, E, NW, N, NE) with one periodic shift per cell
 * pair, so that every pair within range is seen exactly once. O(N) per
 * build. When a periodic axis has fewer than three cells the list falls
 * back to all pairs with the minimum image (tiny boxes).
 */
#ifndef DEM2D_CELLS_H
#define DEM2D_CELLS_H

#include <stddef.h>
#include "dem2d/params.h"
#include "dem2d/particles.h"

struct cells {
    int nx, ny;
    double hx, hy;            /**< cell sides [m] */
    double lx, ly;            /**< box lengths [m] */
    int periodic_x, periodic_y;
    int brute;                /**< 1: all pairs with the minimum image */
    size_t n_cells;
    size_t *start;            /**< n_cells + 1: particles of cell c are order[start[c] .. start[c+1]) */
    size_t *order;            /**< particle indices sorted by cell */
    size_t *cell_of;          /**< cell of each particle */
    size_t cap_cells, cap_particles;
};

#define CELLS_STENCIL 5

/** Bin the particles for an interaction range `range` [m]. */
int cells_build(struct cells *c, const struct particles *p, const struct domain_params *dom, double range);
void cells_free(struct cells *c);

/** The k-th (0..4) half-stencil neighbour of cell ci: its index and the
 * shift to add to its particles' positions. Returns 0 if there is none
 * (beyond a wall). k = 0 is the cell itself. */
int cells_neighbour(const struct cells *c, size_t ci, int k, size_t *cj, double *sx, double *sy);

/** Every pair (i < j by visit order) closer than the given per-pair range,
 * for tests: range2(i, j) returns the squared range. Appends pairs to
 * *pairs (2 entries each) and returns the count, or -1 on memory failure. */
long cells_collect_pairs(const struct cells *c, const struct particles *p,
                         double (*range2)(const struct particles *, size_t, size_t, void *), void *ctx,
                         size_t **pairs);

#endif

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

/** Visit every binned disk in the cells within `reach` of (x, y). */
void disk_grid_visit(const struct disk_grid *G, const struct particles *p, const struct domain_params *d, double x,
                     double y, double reach, disk_grid_visit_fn visit, void *ctx);

#endif

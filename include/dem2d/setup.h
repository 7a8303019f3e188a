/** @file setup.h
 * Building the initial system from a configuration, and every check of it
 * that a run would otherwise meet only at its first step.
 *
 * The sources, in this order: [particles] from (the particles of an earlier
 * run, with their contact histories when it is a checkpoint), [particles]
 * file (a particle CSV), then each [particles.NAME] block (hex lattice,
 * random fill, particle CSV, dense packing by radius expansion). Every disk is made by particles_append.
 * Disks with an id (a CSV id column, an earlier run) keep it; the others
 * are numbered after every given id, in the order of the configuration.
 * Then the whole set is checked: the ids are unique, each group's disks
 * move as the group says (a CSV motion that contradicts its group is an
 * error), every group has a disk, what the run derives from each disk (its
 * mass, moment of inertia, contact stiffnesses, critical time step, the
 * cells of the box) is finite and non-zero, and no two disks that act on
 * each other are near-coincident: centres closer than 1e-6 of the smaller
 * radius (SETUP_NEAR), where the direction of their force is rounding,
 * checked in O(N), the first pair reported. Problems go to the
 * configuration's error list as "FILE:LINE: ...", each with the source it
 * concerns.
 */
#ifndef DEM2D_SETUP_H
#define DEM2D_SETUP_H

#include "dem2d/contacts.h"
#include "dem2d/materials.h"
#include "dem2d/params.h"
#include "dem2d/particles.h"
#include "dem2d/walls.h"

/** Build the particles of prm into the empty store p (its optional fields
 * enabled); contact histories of an earlier run go to ct, those with a
 * wall only when this run has a wall of the same name. DEM2D_EINPUT with
 * the problems in prm->errors. What the set-up reports besides (the area
 * fraction and overlap an expand block reached) goes to notes, a line
 * each, when it is not NULL. */
int setup_particles(struct particles *p, struct contacts *ct, const struct materials *mt, const struct walls *ws,
                    struct params *prm, struct textbuf *notes);

/** Index of the [group.NAME] section of that name, -1 if none. */
int setup_group_index(const struct params *prm, const char *name);

/** A disk against the domain: along a periodic axis its centre is wrapped
 * into [min, max); along a wall edge it must lie inside but for `tol`
 * times its radius. Returns 0 when it reaches further, with *excess the
 * distance past the edge [m]. */
int setup_place(const struct domain_params *dom, double tol, double *x, double *y, double r, double *excess);

/** The rules a periodic box sets on the neighbour lists
 * (neighbours_check_box) for the particles p under the laws mt and a skin
 * [m]: the image shifts within the largest interaction range plus skin,
 * the particles their index bits leave room for, and every periodic side
 * at least twice the largest contact distance plus skin. 0 when they hold,
 * 1 with a sentence in why when one is broken, -1 on memory failure. A
 * periodic side shorter than twice the interaction range is allowed: a
 * pair then interacts through several images (neighbours.h). */
int setup_box_problem(const struct domain_params *dom, const struct particles *p, const struct materials *mt,
                      double skin, char *why, size_t size);
/** The rules at set-up: an error in prm (DEM2D_EINPUT) at [domain] and the
 * periodic_x or periodic_y key of the shorter periodic side when one is
 * broken. */
int setup_check_range(struct params *prm, const struct particles *p, const struct materials *mt, double skin);

#endif

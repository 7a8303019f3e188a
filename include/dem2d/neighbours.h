/** @file neighbours.h
 * Verlet lists built from the cell list: every pair closer than its
 * interaction range plus a skin, kept until some particle has moved (or
 * grown) enough that a pair from outside could have come within range:
 * 2 * largest displacement + 2 * largest_cutoff_factor * largest radius
 * growth > skin. Half lists (each pair once), in two parts: the pairs
 * under the Mie law, and the pairs under a contact law (few, with history).
 * A pair across a periodic edge carries the code of the image shift to
 * apply to its second particle.
 *
 * The lists are stale when the set of particles changed (its version),
 * whatever the count, and when the skin no longer covers the motion.
 * Pairs of two fixed disks are left out (neither moves), and so are pairs
 * inside one prescribed group (a rigid probe does not act on itself).
 *
 * At every build the particles are sorted by cell in memory (for cache
 * locality); particle indices change then, ids never do. The lists hold
 * indices: they record the store's `order` and `version`, which the users
 * of the lists check in a debug build (particles.h).
 */
#ifndef DEM2D_NEIGHBOURS_H
#define DEM2D_NEIGHBOURS_H

#include <stddef.h>
#include <stdint.h>
#include "dem2d/cells.h"
#include "dem2d/kernels.h"
#include "dem2d/materials.h"
#include "dem2d/params.h"
#include "dem2d/particles.h"
#include "dem2d/state.h"

/** One half list in compressed rows: the neighbours of particle i are
 * the entries [start[i], start[i+1]), each the index of j in the low
 * index_bits bits (struct neighbours, 28 as a rule) and its image shift
 * code in the high ones: 4 bytes a pair.
 *
 * The Mie list holds windows instead: entry q stands for the pairs of i
 * with j0 + k through its image code for every bit k of mask[q], j0 its
 * index, k below the kernel set's width W (kernels.h), so that the
 * kernel loads and updates W consecutive particles as they lie in memory
 * rather than gathering them (5 bytes a window, about 3 pairs). The
 * builder takes a row's pairs in their order, each window starting at the
 * first j not yet covered, and moves a window back where it would reach
 * past the particles its rows may update: every particle of a window is
 * within the part of memory that the row's thread writes to (struct
 * neighbours: coloured bands), and a window reaches past the last particle
 * only in a system of fewer than W (the kernel then goes lane by lane). */
struct pair_list {
    size_t *start;     /**< n + 1 (n + blocks: see struct neighbours) */
    uint32_t *j;
    uint8_t *mask;     /**< the Mie list's windows' (the contact list's are unused) */
    size_t n_pairs, cap_pairs, cap_rows;  /**< n_pairs: entries (the Mie list's windows) */
};

/** The index bits of an entry while at most 16 image codes are needed (9
 * in every box whose periodic sides are at least the range plus skin, 15
 * with images two boxes away along one axis); more codes take bits from
 * the index. */
#define NEIGHBOURS_INDEX_BITS 28
#define NEIGHBOURS_INDEX_MASK ((1u << NEIGHBOURS_INDEX_BITS) - 1u)
/** The largest particle count the lists can index (2^28 - 1 = 268 435 455),
 * fewer in a box that needs more than 16 image codes (neighbours_images). */
#define NEIGHBOURS_MAX_PARTICLES ((size_t)NEIGHBOURS_INDEX_MASK)
/** The most image shifts a list encodes: (2 nx + 1) (2 ny + 1) for images
 * up to nx boxes away along x and ny along y. 4096 leaves 20 index bits
 * (1 048 575 particles) and covers a reach of up to 31 box sides along
 * both axes, 682 along one (the other at least twice the reach) or 2047
 * along a periodic axis between walls. */
#define NEIGHBOURS_MAX_CODES 4096
/** The most blocks a list is kept in. */
#define NEIGHBOURS_MAX_BLOCKS 64

/** What a periodic box asks of the lists for an interaction reach [m]
 * (range plus skin): images up to nx boxes away along x and ny along y,
 * the codes they take and what is left to index particles. */
struct neighbours_images {
    int wide;               /**< every periodic side at least twice the reach: at most one image of a
                                 pair within it, and the nearest-image lists with the 9 codes
                                 (ix + 1) + 3 (iy + 1), nx = ny = 1 (also along walls) */
    long nx, ny;            /**< the largest |image index| along x, y: ceil(reach / side) on a
                                 periodic axis (at least 1), 0 along walls (when not wide) */
    size_t n_codes;         /**< (2 nx + 1) (2 ny + 1) */
    int index_bits;         /**< 28 up to 16 codes, 32 - ceil(log2 n_codes) beyond */
    size_t max_particles;   /**< 2^index_bits - 1 */
};

/** The images a build for reach `reach` [m] needs in domain dom. A reach
 * that is not a number counts as wide; an infinite one needs more codes
 * than any list takes. */
void neighbours_images(const struct domain_params *dom, double reach, struct neighbours_images *im);

/** The rules a periodic box sets, 0 when they hold, else 1 with a sentence
 * in why (naming the sides, the distances and the counts):
 *  - at most NEIGHBOURS_MAX_CODES image shifts within `reach` (the largest
 *    interaction range plus the skin);
 *  - at most the images' max_particles particles (n);
 *  - every periodic side at least twice `contact_reach`, the largest
 *    r_i + r_j of a pair under a contact law plus the skin (0 without
 *    contact laws): a contact pair then meets one image of the other disk
 *    at a time, none of its own, and its shear history, keyed by the two
 *    ids (contacts.h), belongs to one contact. */
int neighbours_check_box(const struct domain_params *dom, double reach, double contact_reach, size_t n, char *why,
                         size_t size);

/** The disks of one size class (radii within a factor of two) and their
 * own cell grid, sized by that class's own reach (LAMMPS's
 * neigh_modify collection/multi): small disks are not binned in cells made
 * for the large ones. */
struct size_class {
    size_t begin, end;       /**< its particles, consecutive after a build */
    double rmax;
    uint64_t materials;      /**< bit m: material m occurs (all bits past 63) */
    int pinned;              /**< it holds a fixed particle or one of a prescribed group: some of its
                                  pairs are left out (consider), so it takes no one-law filter */
    struct cells grid;
};

struct neighbours {
    double skin;                 /**< [m] */
    struct pair_list mie, contact;
    double *shift_x, *shift_y;   /**< image shift of code (ix + images_x) + (2 images_x + 1) (iy + images_y),
                                      n_codes of them (at least 16 allocated, the rest 0) */
    size_t n_codes;
    long images_x, images_y;     /**< the largest |image index| along x and y (neighbours_images) */
    int wide;                    /**< the periodic sides are at least twice the reach (neighbours_images) */
    const struct kernel_set *kernels;  /**< whose filter builds the lists and whose width their windows
                                            have (kernels.h), the only set that may compute their forces:
                                            the best the processor runs unless the run forces another */
    int index_bits;              /**< an entry's low index_bits bits hold j, the rest its image code */
    int repeats_j;               /**< some row holds a j more than once (a pair that interacts through
                                      several periodic images): a kernel may not then update the j of
                                      a row at once (a vector scatter would lose all but one). 1 after
                                      every build that is not wide, 0 otherwise */
    size_t cap_codes;
    double *x0, *y0, *r0;        /**< state at the build */
    size_t n, cap;
    double max_cutoff_factor;
    int64_t n_builds;
    int n_threads;               /**< threads that build the lists */
    int any_rigid;               /**< some particle belongs to a prescribed group */
    int any_fixed;               /**< some particle is fixed */
    uint64_t version, order;     /**< the particle store's at the build */
    /* The lists are kept in blocks of consecutive rows, built on any of
     * the threads and never copied: block b holds the rows of particles
     * block_row[b] .. block_row[b + 1], its pairs in parts[2 b] (Mie) and
     * parts[2 b + 1] (contact), its row starts in mie.start and
     * contact.start from index block_row[b] + b on (each block has its own
     * end entry). With one block (block_row 0, n), mie.j and contact.j hold
     * the pairs. mie.n_pairs and contact.n_pairs are the totals either way.
     * Coloured blocks (one cell grid): each is a band of whole cell rows at
     * least `sub` rows high, and there is an even number of them. A band's
     * pairs reach its own rows and the sub rows above it (across the
     * periodic edge: the first rows), so the even bands can run at once
     * and then the odd ones, all adding straight into the particles'
     * arrays; each particle's sum has the same order on any number of
     * threads. A band's Mie windows lie within its own and the next band's
     * particles (the first band's, for the last across a periodic y); where
     * two neighbouring bands hold fewer particles than a window (a gas), the
     * list is not coloured. Otherwise (size classes) block t is thread t's. */
    int n_blocks;
    int coloured;
    size_t block_row[NEIGHBOURS_MAX_BLOCKS + 1];
    struct pair_list *parts;     /**< per block: Mie, contact */
    int n_parts;
    struct size_class *classes;  /**< with radii spread over more than a factor of 4 */
    int n_classes;
    double *reach;               /**< n_classes^2: interaction range between two classes [m] */
};

/** The entry of particle j through image code `code`. */
static inline uint32_t neighbours_entry(const struct neighbours *nb, size_t j, size_t code)
{
    return (uint32_t)j | ((uint32_t)code << nb->index_bits);
}

/** The particle index and the image code of list entry e. */
static inline size_t neighbours_j(const struct neighbours *nb, uint32_t e)
{
    return e & ((1u << nb->index_bits) - 1u);
}

static inline size_t neighbours_code(const struct neighbours *nb, uint32_t e)
{
    return e >> nb->index_bits;
}

/** Block b of list l (&nb->mie or &nb->contact) as a list of its own: the
 * neighbours of particle i of the block are v->j[v->start[i] .. v->start[i + 1]). */
static inline void neighbours_block(const struct neighbours *nb, const struct pair_list *l, int b,
                                    struct pair_list *v)
{
    v->start = l->start + b;
    v->j = nb->n_blocks > 1 ? nb->parts[2 * b + (l == &nb->contact)].j : l->j;
    v->mask = nb->n_blocks > 1 ? nb->parts[2 * b + (l == &nb->contact)].mask : l->mask;
    v->n_pairs = nb->n_blocks > 1 ? nb->parts[2 * b + (l == &nb->contact)].n_pairs : l->n_pairs;
    v->cap_pairs = v->cap_rows = 0;
}

int neighbours_init(struct neighbours *nb, double skin, int threads);
void neighbours_free(struct neighbours *nb);

/** The interaction range of the system [m]: the largest over the material
 * pairs present of cutoff_factor * (largest radius of one + of the other). */
double neighbours_range(const struct particles *p, const struct materials *mt);
/** The contact range [m]: the same over the material pairs present under a
 * contact law (largest radius of one + of the other), 0 if none. */
double neighbours_contact_range(const struct particles *p, const struct materials *mt);

/** Does the list need a rebuild (none built, the set of particles
 * changed, or a pair from outside could have come within reach)? */
int neighbours_stale(const struct neighbours *nb, const struct particles *p);

/** Wrap positions into the box, sort the particles by cell and build both
 * lists. DEM2D_ERUN, reported, when the box breaks a rule of
 * neighbours_check_box. */
int neighbours_build(struct neighbours *nb, struct particles *p, struct cells *c, const struct materials *mt,
                     const struct domain_params *dom);

/** Describe the state of the last build for a checkpoint: the positions
 * and radii it was made from (neighbours/x0, y0, r0), neighbours/n_builds and
 * neighbours/skin. */
int neighbours_state(struct neighbours *nb, const struct particles *p, struct state *st);
/** Make room for the saved state of the last build (before neighbours_state). */
int neighbours_reserve(struct neighbours *nb, size_t n);
/** After a restore of that state: build the lists exactly as they were.
 * The particles are in the order of the last build, so a build from its
 * positions sorts nothing and makes the same lists; the positions now are
 * kept. DEM2D_ERUN if the order changed all the same. */
int neighbours_restore(struct neighbours *nb, struct particles *p, struct cells *c, const struct materials *mt,
                       const struct domain_params *dom);

#endif

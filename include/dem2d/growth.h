/** @file growth.h
 * Gas-hydrate growth, splitting and decay (docs/model.md §13): [growth] expands
 * every free disk of one material each step by dr = min(dr_E, dr_t) and
 * replaces a disk that passes its split radius by three tangent children
 * inside it; [decay] shrinks the free disks of one material at a bounded
 * rate and deletes those that fall below a minimum radius. Both act at the
 * end of a step, after the thermostats, and go through the particle store
 * (particles_set_radius, particles_append, particles_kill) and nothing
 * else: the lists see the new radii and the new set of particles.
 *
 * The split radius of a disk is the smaller of [growth] max_radius and
 * max_radius_fraction times the smallest radius of the non-growing disks
 * within grain_search of it (gap between surfaces), found through a grid of
 * the non-growing disks that is rebuilt at its first use after every list
 * build (`builds`, the lists' count): between builds no disk moves more than
 * the skin, which the search adds to its reach, so the grid finds every
 * grain that counts, measured at the positions of the step, whenever it
 * was built.
 *
 * With [growth] max_pressure no disk of the growing material expands in a
 * step in which, at its positions and before any disk grows, the material
 * presses the grains harder than that:
 * the repulsive normal forces of its disks' overlaps with the non-growing
 * disks (a contact's kn times the overlap, or a Mie pair's spring), found
 * through the grain grid, over the summed width 2 r of the disks that touch
 * one. It is one rule for all the growing disks: the paper's growth expands
 * every disk, inside the crystal as well as at its face, so a rule per disk
 * lets the inner ones push the outer ones on into the grains (tried: it
 * changed nothing).
 *
 * The children's orientation is a keyed random number (thermostat.h), of
 * ([run] seed, the parent's id, the step): a resume continues it with
 * nothing saved, and disks that split in the same step take their new ids
 * in the order of their own ids, whatever their order in memory.
 */
#ifndef DEM2D_GROWTH_H
#define DEM2D_GROWTH_H

#include <stddef.h>
#include <stdint.h>

#include "dem2d/disk_grid.h"
#include "dem2d/materials.h"
#include "dem2d/params.h"
#include "dem2d/particles.h"
#include "dem2d/state.h"
#include "dem2d/walls.h"

struct neighbours;

/** The grid of the non-growing disks for the split radius (growth.c). */
struct grain_grid {
    int built;
    int64_t builds;           /**< the lists' build count it was made after */
    struct disk_grid d;
};

/** The most size classes the book sorts disks into (the last takes the rest). */
#define GROWTH_BOOK_CLASSES 12

/** What a step's growth, splits and decay changed, for the energy they
 * put in at fixed positions (growth_book.c): the disks before the changes. */
struct growth_book {
    size_t n, cap;            /**< the particles before the changes */
    uint64_t version, order;  /**< the store's then (particles.h) */
    double *r0, *m0;          /**< their radii and masses */
    unsigned char *motion0;   /**< how they moved (enum motion_kind; MOTION_DEAD: not alive) */
    /* every disk by size class (radii within a factor of 4), each class in a grid of its own */
    unsigned char *class_of;
    size_t cap_class;
    unsigned char *chg;       /**< 1: the step changed the disk (growth_book_end's pass) */
    size_t cap_chg;
    double *rn, *rb;          /**< radii now and before, NaN when not alive then (the booking kernel's) */
    double *e;                /**< each row's energy change through the lists */
    size_t cap_rad;
    int64_t by_lists, by_grid;  /**< steps of this process booked through the lists (a split's children
                                     through the grid), and through the grid alone (summary.json) */
    double *piece;            /**< the sum's pieces: pairs, gravity of each BOOK_PIECE disks */
    size_t cap_pieces;
    int n_classes;
    double rmax[GROWTH_BOOK_CLASSES];
    uint64_t materials[GROWTH_BOOK_CLASSES];  /**< bit m: material m is in the class (all past 63) */
    struct disk_grid grid[GROWTH_BOOK_CLASSES];
};

/** What a step of growth and decay gave the ledger. */
struct growth_energy {
    double kinetic;           /**< kinetic energy the changes of mass brought [J] */
    double removed;           /**< kinetic energy of the deleted disks [J] */
    double work;              /**< potential energy the changes put in now: gravity's -dm g.x [J] */
};

/** A growing disk near a grain in a step (rule = capillary with a face bound). */
struct growth_face_rec {
    size_t slot, disk;        /**< the grain's slot in the face tables, the disk's index */
    int64_t id;               /**< the disk's id (the order of ties) */
    double lo, hi;            /**< the angles it subtends at the grain's centre */
    double force;             /**< its repulsive normal force on the grain [N] */
    double R;                 /**< the grain's radius [m] */
};

/** The crystal face against each grain (rule = capillary with a face bound):
 * the live non-growing disks by id, each with the growing material's force
 * on it and the arc of its perimeter it wets, exponentially averaged. */
struct growth_face {
    size_t n, cap;
    int64_t *id;              /**< the grains' ids, ascending */
    double *force, *arc;      /**< averaged [N], [m]; saved in checkpoints */
    double *now_force, *now_arc;
    size_t *slot_of;          /**< per particle index: its slot, or (size_t)-1 */
    size_t cap_slot;
    double *factor;           /**< per particle index: its zone's growth factor in [-1, 1], INFINITY: none */
    struct growth_face_rec *rec;
    size_t n_rec, cap_rec;
    double *piece;            /**< the arcs' union's scratch: 4 numbers per record of one grain */
    size_t cap_piece;
    double sum_force, sum_arc;  /**< the averages summed over the grains [N], [m] */
    double pressure;          /**< their ratio: the pressure on all the grains together [Pa] */
    double all;               /**< the growth factor of the disks near no grain, max(-1, 1 - pressure / p_cap) */
};

/** Under rule = capillary a disk grows where it is condensed: in a cluster
 * of at least [growth] nucleus disks of its material, each within
 * GROWTH_SHELL times the contact distance of another (a liquid's first
 * shell ends near 1.3 sigma), or while no cluster is that large. */
#define GROWTH_SHELL 1.25
/** A disk of the crystal within this many of its radii of a grain's
 * surface is its face there (it wets the angles it subtends): the liquid
 * keeps a film of two to four radii from a grain that does not attract it
 * (docs/model.md §14), and its phase lies against the grain beyond it. */
#define GROWTH_WET 6.0

struct growth {
    int on;                   /**< [growth] given */
    int32_t material;
    int rule;                 /**< enum growth_rule */
    int control;              /**< [growth] control: nothing grows */
    double area_rate;         /**< capillary: relative area growth rate [1/s] */
    double p_cap;             /**< capillary: crystallisation pressure [Pa]; 0: none */
    double window;            /**< capillary: the face averages' window [steps] */
    size_t nucleus;           /**< capillary: the disks of the smallest cluster that grows and has a face */
    struct growth_face face;
    struct disk_grid mine;    /**< capillary: the growing disks, for their neighbours */
    unsigned char *condensed; /**< capillary: per index, 1 where the disk may grow this step */
    size_t *cluster, *cluster_size;  /**< capillary: per index, the union-find of the clusters, their sizes */
    size_t cap_condensed;
    double rmax_growing;      /**< capillary: the largest growing radius this step [m] */
    double fract, fraction, grain_search, max_radius, target_area;  /**< max_radius, target_area 0: none */
    double max_pressure;      /**< crystallisation pressure [Pa]; 0: none */
    long long start, stop;    /**< grows in the steps from start to stop (-1: never stops) */
    int64_t done;             /**< 1 once target_area was reached: growth is over */
    double g, k_factor;       /**< the like pair's g and 42 stiffness_factor: D = k_factor g / (2 r) */
    int decay_on;
    int32_t decay_material;
    double rate, min_radius;
    long long decay_start;
    uint64_t seed;
    double skin;              /**< the lists' skin: what a disk may have moved since a build [m] */
    int warned;               /**< a disk with no split radius was reported */
    /* cumulative, saved in checkpoints */
    int64_t n_splits, n_deleted;
    double mass_grown, mass_split;
    struct grain_grid grid;
    struct growth_split { int64_t id; size_t i; } *split;  /**< the disks that split in a step */
    size_t cap_split;
    /** The pair, wall and edge energy the last step's changes put in at
     * its positions [J]: the next force evaluation is the first at the
     * new radii, so it goes to the ledger then (growth_take_pending);
     * saved in checkpoints. */
    double pending_work;
    struct growth_book book;
    int n_threads;            /**< for the booking (growth_set_threads; 1 unless set) */
};

/** From [growth] and [decay]; the particles give grain_search = auto its
 * value and are checked (free disks only in the growing or decaying
 * material; max_radius when no disk is non-growing; unless `restored`,
 * every seed below its split radius). Input problems go to prm's errors
 * (DEM2D_EINPUT). */
int growth_init(struct growth *g, struct params *prm, const struct materials *mt, const struct particles *p,
                int restored);
void growth_free(struct growth *g);

/** The lists' skin, for the search's reach (after sim_init chose it). */
void growth_set_skin(struct growth *g, double skin);
/** The threads the energy booking may take (the run's). */
void growth_set_threads(struct growth *g, int n_threads);

/** The skin = auto radius: the radius of a disk just split at its
 * smallest split radius (the children are the smallest growing disks that
 * last), or 0 without growth. */
double growth_auto_radius(const struct growth *g, const struct particles *p);

/** Act on the step from `step` to step + 1 with its dt, after the step's
 * force evaluation with lists nb: growth (with its splits), then decay, and the energy they
 * put in at the step's positions: U(new radii) - U(old radii) of the pairs
 * of every disk they changed, its walls and edges (pending_work, booked
 * after the next force evaluation), and gravity's change (e->work, now). */
int growth_apply(struct growth *g, struct particles *p, const struct materials *mt, const struct domain_params *d,
                 const struct walls *ws, const struct neighbours *nb, long long step, double dt,
                 struct growth_energy *e);

/** The pending work of the last step's changes, now taken (0 after). */
double growth_take_pending(struct growth *g);

/** The book's two halves (growth_book.c): the disks before the changes,
 * then the energy the changes put in, pairs (with walls and edges) and
 * gravity apart. */
int growth_book_begin(struct growth_book *b, const struct particles *p);
/** The energy the step's changes put in, on n_threads: the sum is taken in
 * pieces of a fixed number of disks, added in order, so that it is the
 * same on any thread count. */
int growth_book_end(struct growth_book *b, const struct particles *p, const struct materials *mt,
                    const struct domain_params *d, const struct walls *ws, const struct neighbours *nb, int n_threads,
                    double *pairs, double *gravity);
void growth_book_free(struct growth_book *b);

/** The total area of the growing material's disks [m^2] (0 without growth). */
double growth_area(const struct growth *g, const struct particles *p);

/** growth/<counter> for checkpoints (nothing without growth or decay). */
int growth_state(struct growth *g, struct state *st);

/** Check the counters a saved state gave (a file is not trusted):
 * DEM2D_EINPUT with what is wrong in why. */
int growth_restored(const struct growth *g, const struct particles *p, char *why, size_t size);

/** With a face bound, the LEDGER_FACE_COLUMNS values (the averaged force
 * on every grain, the arc wetted, their ratio) into v; returns how many (3,
 * or 0 without the bound). */
size_t growth_face_log(const struct growth *g, double *v);

/** The radius of the children of a disk of radius R: R / (1 + 2 / sqrt(3)). */
double growth_child_radius(double R);

#endif

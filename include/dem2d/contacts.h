/** @file contacts.h
 * Contact history: the shear force of each open frictional contact, keyed
 * by the ids of its two bodies (never by array index), so it survives
 * neighbour rebuilds and particle reordering (docs/model.md §4). A wall w takes
 * the id -1 - w. The force loop reads last step's table and writes this
 * step's; a contact not seen this step is gone: it has opened.
 *
 * The stored value is the shear force on the first body along the tangent
 * t = (-n_y, n_x) of the normal n from the second body to the first. It is
 * the same whichever body is taken first (n and t both flip), so a pair is
 * stored once, under (smaller id, larger id).
 */
#ifndef DEM2D_CONTACTS_H
#define DEM2D_CONTACTS_H

#include <stddef.h>
#include <stdint.h>
#include "dem2d/state.h"

/** An open-addressing table (linear probing), as a structure of arrays of
 * cap slots; a slot with a == b is empty (never a real pair). */
struct contact_table {
    size_t cap, n;    /**< cap is a power of two */
    int64_t *a, *b;   /**< the pair, a < b */
    double *fs;       /**< shear force [N] */
    double *ks;       /**< shear stiffness of the contact [N/m] */
    unsigned char *seen;  /**< looked up in the following step */
};

struct contacts {
    struct contact_table old, cur;
    int64_t cur_cap;  /**< cur.cap as the state describes it (set by contacts_state) */
};

int contacts_init(struct contacts *c);
void contacts_free(struct contacts *c);
/** Start a step: this step's table is emptied, last step's kept for lookups. */
int contacts_begin(struct contacts *c);
/** Last step's shear force of the pair, 0 if it was not in contact; the
 * pair is marked as looked up (contacts_end does not book it as opened). */
double contacts_get(struct contacts *c, int64_t a, int64_t b);
/** The slot contacts_lookup gives a pair that was not in contact. */
#define CONTACTS_NO_SLOT ((size_t)-1)
/** contacts_get in two halves, for a loop on threads: the look-up only
 * reads the table (any number of threads at once, while nothing writes
 * it) and gives the pair's slot (CONTACTS_NO_SLOT if none); contacts_mark
 * of that slot, on one thread, then marks it as contacts_get does. */
double contacts_lookup(const struct contacts *c, int64_t a, int64_t b, size_t *slot);
void contacts_mark(struct contacts *c, size_t slot);
/** Record this step's shear force of the pair and the contact's shear
 * stiffness; DEM2D_ERUN on memory failure. */
int contacts_put(struct contacts *c, int64_t a, int64_t b, double fs, double ks);
/** A hint that the pair is put soon: its slot's memory is fetched ahead. */
void contacts_prefetch_put(const struct contacts *c, int64_t a, int64_t b);
/** End a step: this step's table becomes the one to look up next step.
 * Returns the shear spring energy fs^2 / (2 ks) of the contacts that opened
 * (were not looked up in this step): it is lost with them. */
double contacts_end(struct contacts *c);
/** Number of contacts recorded in the last completed step. */
size_t contacts_count(const struct contacts *c);

/** Forget the contacts of removed bodies (ids[0 .. n)): they are not lost
 * to friction when the next step misses them. Returns their shear spring
 * energy fs^2 / (2 ks), which leaves with the bodies. */
double contacts_forget(struct contacts *c, const int64_t *ids, size_t n);
/** Put a contact of an earlier run into the table looked up next (a new
 * run that starts from its state). */
int contacts_seed(struct contacts *c, int64_t a, int64_t b, double fs, double ks);

/** Describe the history for a checkpoint: the table looked up next
 * (contacts/a, b, fs, ks: its slots, empty ones included, so that a
 * restored table is the same slot for slot) and contacts/cur_cap, the size
 * of the other table (which decides its slots when it next fills). */
int contacts_state(struct contacts *c, struct state *st);
/** Size the tables for a restore of the saved state (before contacts_state). */
int contacts_restore_size(struct contacts *c, const struct state_source *src);
/** After the restored arrays are read: recount the table and check it (a
 * file is not trusted): pairs ordered, and at most half of the slots used,
 * as the table keeps itself (a full table would make a lookup probe
 * forever). DEM2D_EINPUT, reported, otherwise. */
int contacts_restored(struct contacts *c);

#endif

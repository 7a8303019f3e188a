/** @file contacts.h
 * Contact history: the shear force of each open frictional contact, keyed
 * by the ids of its two bodies (never by array index), so it survives
 * neighbour rebuilds and particle reordering (MODEL.md 4). A wall w takes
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

struct contact_entry {
    int64_t a, b;   /**< a < b; a == b marks an empty slot (never a real pair) */
    double fs;      /**< shear force [N] */
    double ks;      /**< shear stiffness of the contact [N/m] */
    int seen;       /**< looked up in the following step */
};

struct contact_table {
    size_t cap, n;  /**< cap is a power of two */
    struct contact_entry *e;
};

struct contacts {
    struct contact_table old, cur;
};

int contacts_init(struct contacts *c);
void contacts_free(struct contacts *c);
/** Start a step: this step's table is emptied, last step's kept for lookups. */
int contacts_begin(struct contacts *c);
/** Last step's shear force of the pair, 0 if it was not in contact. */
double contacts_get(struct contacts *c, int64_t a, int64_t b);
/** Record this step's shear force of the pair and the contact's shear
 * stiffness; DEM2D_ERUN on memory failure. */
int contacts_put(struct contacts *c, int64_t a, int64_t b, double fs, double ks);
/** End a step: this step's table becomes the one to look up next step.
 * Returns the shear spring energy fs^2 / (2 ks) of the contacts that opened
 * (were not looked up in this step): it is lost with them. */
double contacts_end(struct contacts *c);
/** Number of contacts recorded in the last completed step. */
size_t contacts_count(const struct contacts *c);

#endif

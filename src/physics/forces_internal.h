/** @file forces_internal.h
 * What the files of the force loop share: the note of an overlap past the
 * blow-up limit (both loops take it), the per-part totals of a loop on
 * threads, and the loop over the contact pairs
 * (contact_loop.c), which forces_compute calls after the Mie pairs. Not
 * part of the library's interface.
 */
#ifndef DEM2D_FORCES_INTERNAL_H
#define DEM2D_FORCES_INTERNAL_H

#include <string.h>

#include "dem2d/forces.h"

/* Note the first pair that overlaps beyond the blow-up limit. A pair of
 * which neither disk is free (a probe pushed through fixed disks) is not the
 * time step's doing: it is left out. */
static inline void note_overlap(struct force_totals *tot, const struct particles *p, size_t i, size_t j,
                                double overlap, double rmin)
{
    if (p->motion[i] != MOTION_FREE && p->motion[j] != MOTION_FREE)
        return;
    if (tot->bad_i < 0) {
        tot->bad_i = p->id[i];
        tot->bad_j = p->id[j];
        tot->bad_overlap = overlap / rmin;
    }
}

/* Clear the totals of parts [0, k) of a loop on threads (bands or threads). */
static inline void forces_parts_clear(struct force_totals *part, int k)
{
    int t;
    for (t = 0; t < k; t++) {
        memset(&part[t], 0, sizeof part[t]);
        part[t].bad_i = part[t].bad_j = -1;
    }
}

/* Add the totals of parts [0, k) to tot, in their order (the first overlap
 * past the blow-up limit: tot's own, else the first part's that has one).
 * A loop leaves the sums it does not make at zero, which add nothing. */
static inline void forces_parts_add(struct force_totals *tot, const struct force_totals *part, int k)
{
    int t;
    for (t = 0; t < k; t++) {
        if (tot->bad_i < 0 && part[t].bad_i >= 0) {
            tot->bad_i = part[t].bad_i;
            tot->bad_j = part[t].bad_j;
            tot->bad_overlap = part[t].bad_overlap;
        }
        tot->mie += part[t].mie;
        tot->spring += part[t].spring;
        tot->shear += part[t].shear;
        tot->slip += part[t].slip;
        tot->n_pairs += part[t].n_pairs;
        tot->n_contacts += part[t].n_contacts;
        tot->contact_force += part[t].contact_force;
        tot->virial_xx += part[t].virial_xx;
        tot->virial_yy += part[t].virial_yy;
        tot->virial_xy += part[t].virial_xy;
    }
}

/** The pairs of nb->contact under their contact law (docs/model.md §4), added
 * to the particles' arrays and to tot (which holds the Mie pairs'
 * totals), the contact history read from and written to ct; on threads
 * (ws->n_threads; ws NULL: one):
 * - coloured bands (nb->coloured): the even bands at once, then the odd
 *   ones, straight into the particles' arrays, each band's totals summed
 *   apart and then in band order: the same bits on any thread count;
 * - size classes (a list in blocks, not coloured): rows of about the same
 *   number of contact pairs on each thread, thread t > 0 into buffers of
 *   its own, added in thread order: the same bits for the same count;
 * - one thread on a list that is not coloured, or few pairs there: the
 *   serial loop in list order.
 * The history is only read on the threads; the table is written after the
 * pairs, on one thread, with the calls the serial loop makes and in its
 * order, so its slots are the serial loop's on any thread count.
 * DEM2D_ERUN on memory failure. */
int contact_loop_compute(struct particles *p, const struct neighbours *nb, const struct materials *mt,
                         struct contacts *ct, double dt, unsigned what, struct forces_ws *ws, struct force_totals *tot);

/** Free the loop's part of ws (ws->contact; safe when it has none). */
void contact_loop_free(struct forces_ws *ws);

#endif

/** @file forces_internal.h
 * What the files of the force loop share: the note of an overlap past the
 * blow-up limit (both loops take it) and the loop over the contact pairs
 * (contact_loop.c), which forces_compute calls after the Mie pairs. Not
 * part of the library's interface.
 */
#ifndef DEM2D_FORCES_INTERNAL_H
#define DEM2D_FORCES_INTERNAL_H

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

/** The pairs of nb->contact under their contact law (MODEL.md 4), added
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

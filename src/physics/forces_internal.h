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
 * totals), the contact history read from and written to ct, in list order.
 * DEM2D_ERUN on memory failure. */
int contact_loop_compute(struct particles *p, const struct neighbours *nb, const struct materials *mt,
                         struct contacts *ct, double dt, unsigned what, struct forces_ws *ws, struct force_totals *tot);

#endif

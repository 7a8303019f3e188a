/** @file materials.h
 * Materials and the material-pair table of pair laws (MODEL.md 1-3).
 *
 * Each ordered pair of material ids (a, b) has one resolved law; the table
 * is symmetric. A [pair.A.B] section overrides keys of the law between A
 * and B; the rest follow the mixing rule: gamma, correction and
 * stiffness_factor by geometric mean, cutoff_factor the larger,
 * energy_shift if either material asks for it.
 */
#ifndef DEM2D_MATERIALS_H
#define DEM2D_MATERIALS_H

#include <stddef.h>
#include "dem2d/params.h"

struct material {
    char *name;
    double density;          /**< kg/m^3 */
    struct law_params law;   /**< its own law with itself */
};

/** A resolved pair law, with the constants the kernel needs precomputed. */
struct pair_law {
    double g;              /**< gamma * correction [J/m^2] */
    double cutoff_factor;  /**< r_cut = cutoff_factor * sigma */
    double cutoff2;        /**< cutoff_factor^2 */
    double k_factor;       /**< 42 * stiffness_factor: k_rep = k_factor g / sigma */
    double shift;          /**< w(r_cut) / (g sigma), or 0 without energy shift */
    struct law_params src; /**< the resolved keys, for the record */
};

struct materials {
    size_t n;
    struct material *m;
    struct pair_law *law;  /**< n * n, law[a * n + b] */
    double max_cutoff_factor;
};

int materials_init(struct materials *mt, const struct params *p);
void materials_free(struct materials *mt);
/** Index of a material by name, -1 if unknown. */
int materials_find(const struct materials *mt, const char *name);

static inline const struct pair_law *materials_law(const struct materials *mt, int a, int b)
{
    return &mt->law[(size_t)a * mt->n + (size_t)b];
}

/** Precompute the kernel constants of a law from its keys. */
void materials_resolve_law(struct pair_law *law, const struct law_params *src);

#endif

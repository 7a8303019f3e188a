/** @file materials.h
 * Materials and the material-pair table of pair laws (docs/model.md §1 to §3).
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
    int attraction;          /**< carries the Mie attraction */
    struct law_params law;   /**< its own Mie law with itself */
    double kn;               /**< disk normal stiffness [N/m], 0: derived from the Mie spring */
    double ks;               /**< disk shear stiffness [N/m] */
    double friction;
    double normal_damping;   /**< fraction of critical */
    double local_damping;    /**< alpha */
    double viscous_damping;  /**< c [1/s] */
    int rotation;
    double kn_pair_max;      /**< the largest kn a [pair.A.B] gives this material's contacts [N/m], 0: none */
    double ks_pair_max;      /**< the same for ks */
};

/** A resolved pair law, with the constants the kernel needs precomputed.
 * PAIR_MIE uses the Mie constants; PAIR_CONTACT and PAIR_REPULSIVE the
 * linear contact of the two disks' stiffnesses in series (docs/model.md §4), or
 * the pair's own kn and ks where [pair.A.B] gives them (a hydrate-grain
 * pair: docs/model.md, "Hydrate against grains"). */
struct pair_law {
    int kind;              /**< enum pair_kind */
    double friction;       /**< Coulomb coefficient (contact laws) */
    double damping;        /**< normal damping, fraction of critical (contact laws) */
    double g;              /**< gamma * correction [J/m^2] */
    double cutoff_factor;  /**< r_cut = cutoff_factor * sigma */
    double cutoff2;        /**< cutoff_factor^2 */
    double k_factor;       /**< 42 * stiffness_factor: k_rep = k_factor g / sigma */
    double shift;          /**< w(r_cut) / (g sigma), or 0 without energy shift */
    double kn;             /**< contact laws: the pair's normal stiffness [N/m], 0: the disks' in series */
    double ks;             /**< contact laws: the pair's shear stiffness [N/m] when own_ks */
    int own_ks;            /**< ks is the pair's own, not the disks' in series */
    double adhesion;       /**< repulsive law: work of adhesion W [J/m^2], 0: none (docs/model.md §5) */
    double adhesion_range; /**< its reach beyond contact, l = adhesion_range * sigma */
    int adhesive_first;    /**< 1: the first material of law[a * n + b] (a) attracts, and its disk's
                                radius sets the binding; 0: b's */
    struct law_params src; /**< the resolved keys, for the record */
};

struct materials {
    size_t n;
    struct material *m;
    struct pair_law *law;  /**< n * n, law[a * n + b] */
    double max_cutoff_factor;
    int one_mie;           /**< the index in law of the only Mie law (a, b and b, a being one),
                                -1 when there are several or none: then every pair of the Mie
                                list follows it */
    int adhesive;          /**< some law has an adhesion (docs/model.md §5): the contact loop looks
                                beyond contact */
    double max_overlap;    /**< [run] max_overlap: an overlap beyond this fraction of the smaller
                                radius is reported as a blow-up (0: not checked) */
};

/** Problems of the pair table are added to p's errors (DEM2D_EINPUT). */
int materials_init(struct materials *mt, struct params *p);
/** Set what follows from the law table: max_cutoff_factor, one_mie, adhesive. */
void materials_derive(struct materials *mt);
void materials_free(struct materials *mt);
/** Index of a material by name, -1 if unknown. */
int materials_find(const struct materials *mt, const char *name);

static inline const struct pair_law *materials_law(const struct materials *mt, int a, int b)
{
    return &mt->law[(size_t)a * mt->n + (size_t)b];
}

/** Precompute the kernel constants of a Mie law from its keys. */
void materials_resolve_law(struct pair_law *law, const struct law_params *src);

/** Normal stiffness of one disk of material m and radius r: its kn, or for
 * an attracting material without kn the Mie spring of a like pair of its
 * size, stiffness_factor * 42 g / (2 r) (docs/model.md §2 and §4). */
static inline double materials_disk_kn(const struct material *m, double r)
{
    return m->kn > 0 ? m->kn : m->law.stiffness_factor * 42.0 * m->law.gamma * m->law.correction / (2.0 * r);
}

/** Two stiffnesses in series, 0 when either is 0. */
static inline double materials_series(double a, double b)
{
    return a > 0 && b > 0 ? a * b / (a + b) : 0.0;
}

/** Normal stiffness of a contact law's contact between disks of materials
 * mi, mj and radii ri, rj: the pair's own kn, or the disks' in series. */
static inline double materials_contact_kn(const struct pair_law *law, const struct material *mi, double ri,
                                          const struct material *mj, double rj)
{
    return law->kn > 0 ? law->kn : materials_series(materials_disk_kn(mi, ri), materials_disk_kn(mj, rj));
}

/** Shear stiffness of that contact: the pair's own ks, or the disks' in series. */
static inline double materials_contact_ks(const struct pair_law *law, const struct material *mi,
                                          const struct material *mj)
{
    return law->own_ks ? law->ks : materials_series(mi->ks, mj->ks);
}

/** The adhesion of a repulsive law between disks of radii ri and rj
 * (materials of law[a * n + b] in that order) at contact distance sigma:
 * the binding 2 pi W a^2 / l of the attracting disk (radius a) at contact
 * [J], and its reach l = adhesion_range * sigma beyond contact in *ell
 * [m] (docs/model.md §5). 0 without adhesion. */
static inline double materials_adhesion_energy(const struct pair_law *law, double ri, double rj, double sigma,
                                               double *ell)
{
    double a = law->adhesive_first ? ri : rj;
    *ell = law->adhesion_range * sigma;
    return law->adhesion > 0 ? 2.0 * 3.14159265358979323846 * law->adhesion * a * a / *ell : 0.0;
}

#endif

/** @file materials.c
 * Materials from [material.NAME] sections and the pair table with its
 * [pair.A.B] overrides and mixing rules (docs/model.md §1 to §3). */
#include "dem2d/materials.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void materials_resolve_law(struct pair_law *law, const struct law_params *src)
{
    double c = src->cutoff_factor;
    law->kind = PAIR_MIE;
    law->friction = 0;
    law->damping = 0;
    law->src = *src;
    law->g = src->gamma * src->correction;
    law->cutoff_factor = c;
    law->cutoff2 = c * c;
    law->k_factor = 42.0 * src->stiffness_factor;
    /* w(r_cut) = g sigma (-7 c^-6 + 6 c^-7), docs/model.md §2 with s = 1/c */
    law->shift = src->energy_shift ? -7.0 * pow(c, -6.0) + 6.0 * pow(c, -7.0) : 0.0;
}

/* The law's kind and its contact constants; contact laws act only under
 * overlap (cutoff 1). */
static void set_kind(struct pair_law *law, const struct material *a, const struct material *b, int kind)
{
    law->kind = kind;
    law->friction = a->friction < b->friction ? a->friction : b->friction;
    law->damping = 0.5 * (a->normal_damping + b->normal_damping);
    if (kind == PAIR_CONTACT || kind == PAIR_REPULSIVE) {
        law->cutoff_factor = 1.0;
        law->cutoff2 = 1.0;
        law->shift = 0.0;
    } else if (kind == PAIR_NONE) {
        law->cutoff_factor = 0.0;
        law->cutoff2 = 0.0;
    }
}

/* *m = max(*m, v) */
static void raise_to(double *m, double v)
{
    if (v > *m)
        *m = v;
}

int materials_find(const struct materials *mt, const char *name)
{
    size_t i;
    for (i = 0; i < mt->n; i++)
        if (strcmp(mt->m[i].name, name) == 0)
            return (int)i;
    return -1;
}

static void mix(struct law_params *out, const struct law_params *a, const struct law_params *b)
{
    out->gamma = sqrt(a->gamma * b->gamma);
    out->correction = sqrt(a->correction * b->correction);
    out->cutoff_factor = a->cutoff_factor > b->cutoff_factor ? a->cutoff_factor : b->cutoff_factor;
    out->stiffness_factor = sqrt(a->stiffness_factor * b->stiffness_factor);
    out->energy_shift = a->energy_shift || b->energy_shift;
}

void materials_derive(struct materials *mt)
{
    size_t a, b, n = mt->n, n_mie = 0;
    mt->max_cutoff_factor = 1.0;
    mt->one_mie = -1;
    mt->adhesive = 0;
    /* the upper half of the table ([pair.A.B] sets both halves) */
    for (a = 0; a < n; a++)
        for (b = a; b < n; b++) {
            const struct pair_law *l = &mt->law[a * n + b];
            /* every law's reach: a contact law's 1, or its adhesion's 1 + range */
            if (l->kind != PAIR_NONE && l->cutoff_factor > mt->max_cutoff_factor)
                mt->max_cutoff_factor = l->cutoff_factor;
            mt->adhesive |= l->adhesion > 0;
            if (l->kind != PAIR_MIE)
                continue;
            n_mie++;
            mt->one_mie = (int)(a * n + b);
        }
    if (n_mie != 1)
        mt->one_mie = -1;
}

int materials_init(struct materials *mt, struct params *p)
{
    size_t i, a, b, n = params_count(p, SECTION_MATERIAL);
    memset(mt, 0, sizeof *mt);
    mt->m = util_calloc(n, sizeof *mt->m);
    mt->law = util_calloc(n * n, sizeof *mt->law);
    if (!mt->m || !mt->law)
        return DEM2D_ERUN;
    mt->n = n;
    mt->max_overlap = params_run(p)->max_overlap;
    for (i = 0; i < n; i++) {
        const struct param_section *s = params_nth(p, SECTION_MATERIAL, i);
        const struct material_params *mp = s->data;
        mt->m[i].name = util_strdup(s->sub[0]);
        if (!mt->m[i].name)
            return DEM2D_ERUN;
        mt->m[i].density = mp->density;
        mt->m[i].attraction = mp->attraction;
        mt->m[i].law = mp->law;
        mt->m[i].kn = params_is_set(s, "kn") ? mp->kn : 0.0;
        mt->m[i].ks = mp->ks;
        mt->m[i].friction = mp->friction;
        mt->m[i].normal_damping = mp->normal_damping;
        mt->m[i].local_damping = mp->local_damping;
        mt->m[i].viscous_damping = mp->viscous_damping;
        mt->m[i].rotation = mp->rotation;
    }
    for (a = 0; a < n; a++)
        for (b = 0; b < n; b++) {
            struct law_params l;
            if (a == b)
                l = mt->m[a].law;
            else
                mix(&l, &mt->m[a].law, &mt->m[b].law);
            materials_resolve_law(&mt->law[a * n + b], &l);
            set_kind(&mt->law[a * n + b], &mt->m[a], &mt->m[b],
                     mt->m[a].attraction && mt->m[b].attraction ? PAIR_MIE
                     : mt->m[a].attraction || mt->m[b].attraction ? PAIR_REPULSIVE
                                                                    : PAIR_CONTACT);
        }
    for (i = 0; i < params_count(p, SECTION_PAIR); i++) {
        const struct param_section *s = params_nth(p, SECTION_PAIR, i);
        const struct pair_params *pp = s->data;
        int ia = materials_find(mt, s->sub[0]), ib = materials_find(mt, s->sub[1]), kind;
        double friction;
        struct law_params l;
        if (ia < 0 || ib < 0)
            return DEM2D_EINPUT; /* params_validate has reported it */
        l = materials_law(mt, ia, ib)->src;
        if (params_is_set(s, "gamma"))
            l.gamma = pp->law.gamma;
        if (params_is_set(s, "correction"))
            l.correction = pp->law.correction;
        if (params_is_set(s, "cutoff_factor"))
            l.cutoff_factor = pp->law.cutoff_factor;
        if (params_is_set(s, "stiffness_factor"))
            l.stiffness_factor = pp->law.stiffness_factor;
        if (params_is_set(s, "energy_shift"))
            l.energy_shift = pp->law.energy_shift;
        kind = params_is_set(s, "law") ? pp->kind : materials_law(mt, ia, ib)->kind;
        friction = params_is_set(s, "friction") ? pp->friction : materials_law(mt, ia, ib)->friction;
        materials_resolve_law(&mt->law[(size_t)ia * n + (size_t)ib], &l);
        materials_resolve_law(&mt->law[(size_t)ib * n + (size_t)ia], &l);
        set_kind(&mt->law[(size_t)ia * n + (size_t)ib], &mt->m[ia], &mt->m[ib], kind);
        set_kind(&mt->law[(size_t)ib * n + (size_t)ia], &mt->m[ib], &mt->m[ia], kind);
        mt->law[(size_t)ia * n + (size_t)ib].friction = mt->law[(size_t)ib * n + (size_t)ia].friction = friction;
        /* the pair's own contact stiffnesses (params_validate allows them on contact laws only) */
        if (params_is_set(s, "kn")) {
            mt->law[(size_t)ia * n + (size_t)ib].kn = mt->law[(size_t)ib * n + (size_t)ia].kn = pp->kn;
            raise_to(&mt->m[ia].kn_pair_max, pp->kn);
            raise_to(&mt->m[ib].kn_pair_max, pp->kn);
        }
        if (params_is_set(s, "ks")) {
            mt->law[(size_t)ia * n + (size_t)ib].ks = mt->law[(size_t)ib * n + (size_t)ia].ks = pp->ks;
            mt->law[(size_t)ia * n + (size_t)ib].own_ks = mt->law[(size_t)ib * n + (size_t)ia].own_ks = 1;
            raise_to(&mt->m[ia].ks_pair_max, pp->ks);
            raise_to(&mt->m[ib].ks_pair_max, pp->ks);
        }
        /* adhesion (params_validate allows it on a repulsive law between an
         * attracting material and one that does not): the contact list
         * reaches (1 + range) sigma */
        if (params_is_set(s, "adhesion") && pp->adhesion > 0) {
            struct pair_law *ab = &mt->law[(size_t)ia * n + (size_t)ib], *ba = &mt->law[(size_t)ib * n + (size_t)ia];
            ab->adhesion = ba->adhesion = pp->adhesion;
            ab->adhesion_range = ba->adhesion_range = pp->adhesion_range;
            ab->adhesive_first = mt->m[ia].attraction;
            ba->adhesive_first = mt->m[ib].attraction;
            ab->cutoff_factor = ba->cutoff_factor = 1.0 + pp->adhesion_range;
            ab->cutoff2 = ba->cutoff2 = ab->cutoff_factor * ab->cutoff_factor;
        }
        if (kind == PAIR_MIE && !(l.gamma * l.correction > 0)) {
            const struct param_origin *o = params_origin(s, params_is_set(s, "law") ? "law" : "gamma");
            params_error(p, o->line ? o->file : s->file, o->line ? o->line : s->line, s->name, "law",
                         "mie needs a gamma for the pair: set gamma here or in both materials");
            return DEM2D_EINPUT;
        }
    }
    materials_derive(mt);
    return DEM2D_OK;
}

void materials_free(struct materials *mt)
{
    size_t i;
    if (mt->m)
        for (i = 0; i < mt->n; i++)
            free(mt->m[i].name);
    free(mt->m);
    free(mt->law);
    memset(mt, 0, sizeof *mt);
}

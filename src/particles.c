/** @file particles.c
 * Structure-of-arrays particle storage. */
#include "dem2d/particles.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define FIELDS_D PARTICLES_FIELDS_D
#define FIELDS_ATTRACTIVE PARTICLES_FIELDS_ATTRACTIVE
#define FIELDS_CONTACT PARTICLES_FIELDS_CONTACT
#define FIELDS_I32 PARTICLES_FIELDS_I32

static int grow(struct particles *p, size_t cap)
{
#define GROW(f)                                                   \
    {                                                             \
        double *q = util_realloc(p->f, cap, sizeof *p->f);        \
        if (!q)                                                   \
            return DEM2D_ERUN;                                    \
        p->f = q;                                                 \
    }
    FIELDS_D(GROW)
    if (p->optional & PARTICLES_ATTRACTIVE) {
        FIELDS_ATTRACTIVE(GROW)
    }
    if (p->optional & PARTICLES_CONTACT) {
        FIELDS_CONTACT(GROW)
    }
#undef GROW
    {
        int64_t *q = util_realloc(p->id, cap, sizeof *q);
        if (!q)
            return DEM2D_ERUN;
        p->id = q;
    }
#define GROW32(f)                                                 \
    {                                                             \
        int32_t *q = util_realloc(p->f, cap, sizeof *p->f);       \
        if (!q)                                                   \
            return DEM2D_ERUN;                                    \
        p->f = q;                                                 \
    }
    FIELDS_I32(GROW32)
#undef GROW32
    p->cap = cap;
    return DEM2D_OK;
}

int particles_reserve(struct particles *p, size_t cap)
{
    return cap <= p->cap ? DEM2D_OK : grow(p, cap);
}

int particles_init(struct particles *p, size_t cap)
{
    memset(p, 0, sizeof *p);
    return grow(p, cap ? cap : 16);
}

void particles_free(struct particles *p)
{
#define FREE(f) free(p->f);
    FIELDS_D(FREE)
    FIELDS_ATTRACTIVE(FREE)
    FIELDS_CONTACT(FREE)
    FIELDS_I32(FREE)
#undef FREE
    free(p->id);
    memset(p, 0, sizeof *p);
}

int particles_add(struct particles *p, double x, double y, double radius, int32_t material, int32_t motion,
                  double vx, double vy, double omega)
{
    size_t i = p->n;
    if (p->n == p->cap && grow(p, 2 * p->cap) != DEM2D_OK)
        return DEM2D_ERUN;
    p->id[i] = p->next_id++;
    p->x[i] = x;
    p->y[i] = y;
    p->radius[i] = radius;
    p->material[i] = material;
    p->motion[i] = motion;
    p->vx[i] = vx;
    p->vy[i] = vy;
    p->omega[i] = omega;
    p->group[i] = p->layer[i] = -1;
    p->mass[i] = p->inertia[i] = 0;
    p->fx[i] = p->fy[i] = p->pe[i] = p->stiff[i] = 0;
    if (p->optional & PARTICLES_ATTRACTIVE)
        p->fxa[i] = p->fya[i] = 0;
    if (p->optional & PARTICLES_CONTACT)
        p->fdx[i] = p->fdy[i] = p->torque[i] = p->stiff_rot[i] = 0;
    p->n++;
    return DEM2D_OK;
}

void particles_update_mass(struct particles *p, const struct materials *mt, size_t from)
{
    size_t i;
    for (i = from; i < p->n; i++) {
        double r = p->radius[i];
        p->mass[i] = mt->m[p->material[i]].density * DEM2D_PI * r * r;
        p->inertia[i] = 0.5 * p->mass[i] * r * r;
    }
}

int particles_permute(struct particles *p, const size_t *perm, int threads)
{
    size_t k, n = p->n;
    int T = threads > 0 ? threads : 1;
    /* each field is gathered into a spare array, which then takes the field's
     * place; the field's old array is the next spare (no copy back). The
     * spare starts with 8-byte slots for the doubles and the ids; the 32-bit
     * fields come last, since after the first of them it has 4-byte slots. */
    void *spare;
    if (n == 0)
        return DEM2D_OK;
    if (!(spare = util_calloc(p->cap, 8)))
        return DEM2D_ERUN;
#define PERMUTE(f, type)                                                           \
    {                                                                              \
        type *b = spare;                                                           \
        _Pragma("omp parallel for num_threads(T) schedule(static) if (n > 10000)") \
        for (k = 0; k < n; k++)                                                    \
            b[k] = p->f[perm[k]];                                                  \
        spare = p->f;                                                              \
        p->f = b;                                                                  \
    }
#define PERMUTE_D(f) PERMUTE(f, double)
#define PERMUTE_I32(f) PERMUTE(f, int32_t)
    FIELDS_D(PERMUTE_D)
    if (p->optional & PARTICLES_ATTRACTIVE) {
        FIELDS_ATTRACTIVE(PERMUTE_D)
    }
    if (p->optional & PARTICLES_CONTACT) {
        FIELDS_CONTACT(PERMUTE_D)
    }
    PERMUTE(id, int64_t)
    FIELDS_I32(PERMUTE_I32)
#undef PERMUTE_D
#undef PERMUTE_I32
#undef PERMUTE
    free(spare);
    return DEM2D_OK;
}

int particles_enable(struct particles *p, unsigned fields)
{
    unsigned add = fields & ~p->optional;
#define ALLOC(f)                                                  \
    {                                                             \
        p->f = util_calloc(p->cap, sizeof *p->f);                 \
        if (!p->f)                                                \
            return DEM2D_ERUN;                                    \
    }
    if (add & PARTICLES_ATTRACTIVE) {
        FIELDS_ATTRACTIVE(ALLOC)
    }
    if (add & PARTICLES_CONTACT) {
        FIELDS_CONTACT(ALLOC)
    }
#undef ALLOC
    p->optional |= add;
    return DEM2D_OK;
}

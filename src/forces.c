/** @file forces.c
 * The loop over cell pairs that applies the pair kernels (pair.h): the Mie
 * law with its overlap spring (MODEL.md 2-3) and the linear frictional
 * contact (MODEL.md 4), chosen per material pair; and the rigid,
 * non-attracting edges of the domain: F = wall_stiffness * overlap along
 * the edge normal, energy wall_stiffness * overlap^2 / 2 (spring energy). */
#include "dem2d/forces.h"

#include <math.h>
#include <string.h>

#include "dem2d/pair.h"

void forces_clear(struct particles *p)
{
    size_t n = p->n;
    memset(p->fx, 0, n * sizeof *p->fx);
    memset(p->fy, 0, n * sizeof *p->fy);
    memset(p->fxa, 0, n * sizeof *p->fxa);
    memset(p->fya, 0, n * sizeof *p->fya);
    memset(p->fdx, 0, n * sizeof *p->fdx);
    memset(p->fdy, 0, n * sizeof *p->fdy);
    memset(p->pe, 0, n * sizeof *p->pe);
    memset(p->torque, 0, n * sizeof *p->torque);
    memset(p->stiff, 0, n * sizeof *p->stiff);
    memset(p->stiff_rot, 0, n * sizeof *p->stiff_rot);
}

static void edge_walls(struct particles *p, const struct domain_params *dom, struct force_totals *tot)
{
    size_t i;
    double k = dom->wall_stiffness;
    for (i = 0; i < p->n; i++) {
        double r = p->radius[i], d[4] = {0, 0, 0, 0};
        int e;
        if (!dom->periodic_x) {
            d[0] = dom->xmin - (p->x[i] - r);
            d[1] = p->x[i] + r - dom->xmax;
        }
        if (!dom->periodic_y) {
            d[2] = dom->ymin - (p->y[i] - r);
            d[3] = p->y[i] + r - dom->ymax;
        }
        for (e = 0; e < 4; e++) {
            double f, w;
            if (d[e] <= 0)
                continue;
            f = k * d[e];
            w = 0.5 * k * d[e] * d[e];
            if (e < 2)
                p->fx[i] += e == 0 ? f : -f;
            else
                p->fy[i] += e == 2 ? f : -f;
            p->pe[i] += w;
            p->stiff[i] += k;
            tot->spring += w;
        }
    }
}

/* A frictional (or spring-only) contact between disks i and j, the latter
 * shifted by the periodic image (dx, dy = x_i - x_j). */
static int contact_pair(struct particles *p, const struct materials *mt, const struct pair_law *law,
                        struct contacts *ct, double dt, size_t i, size_t j, double dx, double dy, double r,
                        struct force_totals *tot)
{
    const struct material *mi = &mt->m[p->material[i]], *mj = &mt->m[p->material[j]];
    double ri = p->radius[i], rj = p->radius[j], overlap = ri + rj - r;
    /* lever arms to the contact point, the middle of the overlap (PFC) */
    double ai = ri - 0.5 * overlap, aj = rj - 0.5 * overlap;
    double nx = dx / r, ny = dy / r, tx = -ny, ty = nx;
    double dvx = p->vx[i] - p->vx[j], dvy = p->vy[i] - p->vy[j];
    double vn = dvx * nx + dvy * ny, vt = dvx * tx + dvy * ty - (p->omega[i] * ai + p->omega[j] * aj);
    double kn = materials_series(materials_disk_kn(mi, ri), materials_disk_kn(mj, rj));
    double ks = law->kind == PAIR_CONTACT || law->friction > 0 ? materials_series(mi->ks, mj->ks) : 0.0;
    double c = 0, fsx, fsy;
    struct contact_result res;
    if (law->damping > 0) {
        double mti = p->motion[i] == MOTION_FREE ? p->mass[i] : 0, mtj = p->motion[j] == MOTION_FREE ? p->mass[j] : 0;
        double meff = mti > 0 && mtj > 0 ? mti * mtj / (mti + mtj) : mti + mtj;
        c = 2.0 * law->damping * sqrt(meff * kn);
    }
    pair_contact(overlap, vn, vt, kn, ks, law->friction, c, dt, ks > 0 ? contacts_get(ct, p->id[i], p->id[j]) : 0,
                 &res);
    if (ks > 0 && res.fs != 0 && contacts_put(ct, p->id[i], p->id[j], res.fs, ks) != DEM2D_OK)
        return DEM2D_ERUN;
    fsx = res.fn * nx + res.fs * tx;
    fsy = res.fn * ny + res.fs * ty;
    p->fx[i] += fsx;
    p->fy[i] += fsy;
    p->fx[j] -= fsx;
    p->fy[j] -= fsy;
    p->fdx[i] += res.fd * nx;
    p->fdy[i] += res.fd * ny;
    p->fdx[j] -= res.fd * nx;
    p->fdy[j] -= res.fd * ny;
    p->torque[i] -= ai * res.fs;
    p->torque[j] -= aj * res.fs;
    p->pe[i] += 0.5 * (res.w_spring + res.w_shear);
    p->pe[j] += 0.5 * (res.w_spring + res.w_shear);
    p->stiff[i] += kn;
    p->stiff[j] += kn;
    p->stiff_rot[i] += ks * ri * ri;
    p->stiff_rot[j] += ks * rj * rj;
    tot->spring += res.w_spring;
    tot->shear += res.w_shear;
    tot->slip += res.slip;
    return DEM2D_OK;
}

/* The Mie pairs of the list: the hot loop. */
static void mie_pairs(struct particles *p, const struct neighbours *nb, const struct materials *mt, unsigned what,
                      struct force_totals *tot)
{
    const struct pair_list *l = &nb->mie;
    double *restrict fx = p->fx, *restrict fy = p->fy, *restrict pe = p->pe;
    double *restrict fxa = p->fxa, *restrict fya = p->fya, *restrict stiff = p->stiff;
    const double *restrict x = p->x, *restrict y = p->y, *restrict rad = p->radius;
    const int32_t *restrict mat = p->material;
    const uint32_t *restrict jl = l->j;
    const uint8_t *restrict sh = l->shift;
    double e_mie = 0, e_spring = 0;
    long n_pairs = 0;
    size_t i, n = p->n;

    for (i = 0; i < n; i++) {
        double xi = x[i], yi = y[i], ri = rad[i];
        double fxi = 0, fyi = 0, fxai = 0, fyai = 0, pei = 0, ki = 0;
        const struct pair_law *row = &mt->law[(size_t)mat[i] * mt->n];
        size_t q;
        for (q = l->start[i]; q < l->start[i + 1]; q++) {
            size_t j = jl[q];
            double dx = xi - x[j] - nb->shift_x[sh[q]], dy = yi - y[j] - nb->shift_y[sh[q]];
            double r2 = dx * dx + dy * dy, sigma = ri + rad[j];
            const struct pair_law *law = &row[mat[j]];
            struct pair_result res;
            if (!pair_mie_spring(law, sigma, r2, &res))
                continue;
            n_pairs++;
            fxi += res.f_over_r * dx;
            fyi += res.f_over_r * dy;
            fx[j] -= res.f_over_r * dx;
            fy[j] -= res.f_over_r * dy;
            if (res.attractive) {
                fxai += res.f_over_r * dx;
                fyai += res.f_over_r * dy;
                fxa[j] -= res.f_over_r * dx;
                fya[j] -= res.f_over_r * dy;
            }
            /* time-step stiffness: k_rep where the law is stiff, r < 8/7 sigma (MODEL.md 7) */
            if ((what & FORCES_STIFFNESS) && r2 * 49.0 < 64.0 * sigma * sigma) {
                double kr = law->k_factor * law->g / sigma;
                ki += kr;
                stiff[j] += kr;
            }
            if (what & FORCES_ENERGY) {
                pei += 0.5 * (res.w_mie + res.w_spring);
                pe[j] += 0.5 * (res.w_mie + res.w_spring);
                e_mie += res.w_mie;
                e_spring += res.w_spring;
            }
        }
        fx[i] += fxi;
        fy[i] += fyi;
        fxa[i] += fxai;
        fya[i] += fyai;
        pe[i] += pei;
        stiff[i] += ki;
    }
    tot->mie = e_mie;
    tot->spring += e_spring;
    tot->n_pairs += n_pairs;
}

int forces_compute(struct particles *p, const struct neighbours *nb, const struct materials *mt,
                   const struct domain_params *dom, struct contacts *ct, double dt, unsigned what,
                   struct force_totals *tot)
{
    const struct pair_list *l = &nb->contact;
    size_t i;
    tot->mie = tot->spring = tot->shear = tot->slip = 0;
    tot->n_pairs = 0;
    mie_pairs(p, nb, mt, what, tot);
    for (i = 0; i < p->n; i++) {
        size_t q;
        for (q = l->start[i]; q < l->start[i + 1]; q++) {
            size_t j = l->j[q];
            double dx = p->x[i] - p->x[j] - nb->shift_x[l->shift[q]], dy = p->y[i] - p->y[j] - nb->shift_y[l->shift[q]];
            double r2 = dx * dx + dy * dy, sigma = p->radius[i] + p->radius[j];
            if (r2 >= sigma * sigma || r2 == 0)
                continue;
            tot->n_pairs++;
            if (contact_pair(p, mt, materials_law(mt, p->material[i], p->material[j]), ct, dt, i, j, dx, dy, sqrt(r2),
                             tot) != DEM2D_OK)
                return DEM2D_ERUN;
        }
    }
    if (!dom->periodic_x || !dom->periodic_y)
        edge_walls(p, dom, tot);
    return DEM2D_OK;
}

/** @file contact_loop.c
 * The loop over the pairs under a contact law (nb->contact): the linear
 * frictional contact of MODEL.md 4 (pair_contact, pair.h) between two
 * disks, its normal force kn * overlap and damping -c vn along the normal n
 * from j to i, its shear force fs along t = (-n_y, n_x) from last step's
 * (contact history, contacts.h), torque -a fs about each centre with the
 * lever arm a to the middle of the overlap (PFC); units N, N m, J.
 */
#include "forces_internal.h"

#include <math.h>

#include "dem2d/pair.h"

/* A frictional (or spring-only) contact between disks i and j, the latter
 * shifted by the periodic image (dx, dy = x_i - x_j). */
static int contact_pair(struct particles *p, const struct materials *mt, const struct pair_law *law,
                        struct contacts *ct, double dt, unsigned what, size_t i, size_t j, double dx, double dy,
                        double r, struct force_totals *tot)
{
    const struct material *mi = &mt->m[p->material[i]], *mj = &mt->m[p->material[j]];
    double ri = p->radius[i], rj = p->radius[j], overlap = ri + rj - r;
    /* lever arms to the contact point, the middle of the overlap (PFC) */
    double ai = ri - 0.5 * overlap, aj = rj - 0.5 * overlap;
    double nx = dx / r, ny = dy / r, tx = -ny, ty = nx;
    double dvx = p->vx[i] - p->vx[j], dvy = p->vy[i] - p->vy[j];
    double vn = dvx * nx + dvy * ny, vt = dvx * tx + dvy * ty - (p->omega[i] * ai + p->omega[j] * aj);
    /* the pair's own kn, ks where [pair.A.B] gives them, else the disks' in series */
    double kn = materials_contact_kn(law, mi, ri, mj, rj);
    double ks = law->kind == PAIR_CONTACT || law->friction > 0 ? materials_contact_ks(law, mi, mj) : 0.0;
    double c = 0, fsx, fsy;
    struct contact_result res;
    if (law->damping > 0) {
        double mti = p->motion[i] == MOTION_FREE ? p->mass[i] : 0, mtj = p->motion[j] == MOTION_FREE ? p->mass[j] : 0;
        double meff = mti > 0 && mtj > 0 ? mti * mtj / (mti + mtj) : mti + mtj;
        c = 2.0 * law->damping * sqrt(meff * kn);
    }
    if (mt->max_overlap > 0 && overlap > mt->max_overlap * fmin(ri, rj))
        note_overlap(tot, p, i, j, overlap, fmin(ri, rj));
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
    if (what & FORCES_ENERGY) {
        /* the pair virial r_ij,a F_ij,b with the whole force on i: normal, damping and shear */
        double fx_ij = fsx + res.fd * nx, fy_ij = fsy + res.fd * ny;
        tot->virial_xx += dx * fx_ij;
        tot->virial_yy += dy * fy_ij;
        tot->virial_xy += dx * fy_ij;
    }
    tot->n_contacts++;
    tot->contact_force += sqrt((res.fn + res.fd) * (res.fn + res.fd) + res.fs * res.fs);
    return DEM2D_OK;
}

int contact_loop_compute(struct particles *p, const struct neighbours *nb, const struct materials *mt,
                         struct contacts *ct, double dt, unsigned what, struct forces_ws *ws, struct force_totals *tot)
{
    size_t i;
    int b;
    (void)ws;
    for (b = 0; b < nb->n_blocks && nb->contact.n_pairs > 0; b++) {
        struct pair_list v;
        neighbours_block(nb, &nb->contact, b, &v);
        for (i = nb->block_row[b]; i < nb->block_row[b + 1]; i++) {
            size_t q;
            for (q = v.start[i]; q < v.start[i + 1]; q++) {
                size_t j = neighbours_j(nb, v.j[q]), code = neighbours_code(nb, v.j[q]);
                double dx = p->x[i] - p->x[j] - nb->shift_x[code], dy = p->y[i] - p->y[j] - nb->shift_y[code];
                double r2 = dx * dx + dy * dy, sigma = p->radius[i] + p->radius[j];
                if (r2 >= sigma * sigma || r2 == 0)
                    continue;
                tot->n_pairs++;
                if (contact_pair(p, mt, materials_law(mt, p->material[i], p->material[j]), ct, dt, what, i, j, dx,
                                 dy, sqrt(r2), tot) != DEM2D_OK)
                    return DEM2D_ERUN;
            }
        }
    }
    return DEM2D_OK;
}

/** @file forces.c
 * The loop over cell pairs that applies the pair kernel (pair.h) and the
 * rigid, non-attracting edge walls: F = wall_stiffness * overlap along the
 * wall normal, energy wall_stiffness * overlap^2 / 2 (spring energy). */
#include "dem2d/forces.h"

#include <math.h>
#include <string.h>

#include "dem2d/pair.h"

double forces_range(const struct particles *p, const struct materials *mt)
{
    size_t i;
    double rmax = 0;
    for (i = 0; i < p->n; i++)
        if (p->radius[i] > rmax)
            rmax = p->radius[i];
    return mt->max_cutoff_factor * 2.0 * rmax;
}

static void walls(struct particles *p, const struct domain_params *dom, struct force_totals *tot)
{
    size_t i;
    double k = dom->wall_stiffness;
    for (i = 0; i < p->n; i++) {
        double r = p->radius[i], d;
        if (!dom->periodic_x) {
            if ((d = dom->xmin - (p->x[i] - r)) > 0) {
                p->fx[i] += k * d;
                p->pe[i] += 0.5 * k * d * d;
                tot->spring += 0.5 * k * d * d;
            }
            if ((d = p->x[i] + r - dom->xmax) > 0) {
                p->fx[i] -= k * d;
                p->pe[i] += 0.5 * k * d * d;
                tot->spring += 0.5 * k * d * d;
            }
        }
        if (!dom->periodic_y) {
            if ((d = dom->ymin - (p->y[i] - r)) > 0) {
                p->fy[i] += k * d;
                p->pe[i] += 0.5 * k * d * d;
                tot->spring += 0.5 * k * d * d;
            }
            if ((d = p->y[i] + r - dom->ymax) > 0) {
                p->fy[i] -= k * d;
                p->pe[i] += 0.5 * k * d * d;
                tot->spring += 0.5 * k * d * d;
            }
        }
    }
}

void forces_compute(struct particles *p, const struct cells *c, const struct materials *mt,
                    const struct domain_params *dom, struct force_totals *tot)
{
    size_t ci, n = p->n;
    double *restrict fx = p->fx, *restrict fy = p->fy, *restrict pe = p->pe;
    const double *restrict x = p->x, *restrict y = p->y, *restrict rad = p->radius;
    const int32_t *restrict mat = p->material;
    double e_mie = 0, e_spring = 0;
    long n_pairs = 0;

    memset(fx, 0, n * sizeof *fx);
    memset(fy, 0, n * sizeof *fy);
    memset(pe, 0, n * sizeof *pe);
    memset(p->torque, 0, n * sizeof *p->torque);
    for (ci = 0; ci < c->n_cells; ci++) {
        int k;
        for (k = 0; k < CELLS_STENCIL; k++) {
            size_t cj, a, b;
            double sx, sy;
            if (!cells_neighbour(c, ci, k, &cj, &sx, &sy))
                continue;
            for (a = c->start[ci]; a < c->start[ci + 1]; a++) {
                size_t i = c->order[a];
                double xi = x[i] - sx, yi = y[i] - sy, ri = rad[i];
                double fxi = 0, fyi = 0, pei = 0;
                const struct pair_law *row = &mt->law[(size_t)mat[i] * mt->n];
                for (b = k == 0 ? a + 1 : c->start[cj]; b < c->start[cj + 1]; b++) {
                    size_t j = c->order[b];
                    double dx = xi - x[j], dy = yi - y[j], r2;
                    struct pair_result res;
                    if (c->brute) {
                        if (c->periodic_x)
                            dx -= c->lx * nearbyint(dx / c->lx);
                        if (c->periodic_y)
                            dy -= c->ly * nearbyint(dy / c->ly);
                    }
                    r2 = dx * dx + dy * dy;
                    if (!pair_mie_spring(&row[mat[j]], ri + rad[j], r2, &res))
                        continue;
                    n_pairs++;
                    fxi += res.f_over_r * dx;
                    fyi += res.f_over_r * dy;
                    fx[j] -= res.f_over_r * dx;
                    fy[j] -= res.f_over_r * dy;
                    pei += 0.5 * (res.w_mie + res.w_spring);
                    pe[j] += 0.5 * (res.w_mie + res.w_spring);
                    e_mie += res.w_mie;
                    e_spring += res.w_spring;
                }
                fx[i] += fxi;
                fy[i] += fyi;
                pe[i] += pei;
            }
        }
    }
    tot->mie = e_mie;
    tot->spring = e_spring;
    tot->n_pairs = n_pairs;
    if (!dom->periodic_x || !dom->periodic_y)
        walls(p, dom, tot);
}

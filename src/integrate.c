/** @file integrate.c
 * Velocity Verlet steps and the kinetic energy and momentum sums. */
#include "dem2d/integrate.h"

#include <math.h>

void integrate_kick(struct particles *p, double half_dt)
{
    size_t i;
    for (i = 0; i < p->n; i++) {
        double h;
        if (p->motion[i] != MOTION_FREE)
            continue;
        h = half_dt / p->mass[i];
        p->vx[i] += h * p->fx[i];
        p->vy[i] += h * p->fy[i];
        p->omega[i] += half_dt * p->torque[i] / p->inertia[i];
    }
}

static double wrap(double x, double lo, double hi)
{
    double l = hi - lo;
    if (x >= hi) {
        x -= l;
        if (x >= hi)
            x = lo + fmod(x - lo, l);
    } else if (x < lo) {
        x += l;
        if (x < lo)
            x = lo + fmod(x - lo, l) + l;
    }
    /* fmod can round up to exactly hi */
    return x >= hi ? lo : x;
}

void integrate_drift(struct particles *p, const struct domain_params *dom, double dt)
{
    size_t i;
    for (i = 0; i < p->n; i++) {
        if (p->motion[i] == MOTION_FIXED)
            continue;
        p->x[i] += dt * p->vx[i];
        p->y[i] += dt * p->vy[i];
        if (dom->periodic_x)
            p->x[i] = wrap(p->x[i], dom->xmin, dom->xmax);
        if (dom->periodic_y)
            p->y[i] = wrap(p->y[i], dom->ymin, dom->ymax);
    }
}

void integrate_kinetic(const struct particles *p, struct kinetic_totals *k)
{
    size_t i;
    k->kinetic = k->px = k->py = 0;
    for (i = 0; i < p->n; i++) {
        if (p->motion[i] == MOTION_FIXED)
            continue;
        k->kinetic += 0.5 * p->mass[i] * (p->vx[i] * p->vx[i] + p->vy[i] * p->vy[i]) +
                      0.5 * p->inertia[i] * p->omega[i] * p->omega[i];
        k->px += p->mass[i] * p->vx[i];
        k->py += p->mass[i] * p->vy[i];
    }
}

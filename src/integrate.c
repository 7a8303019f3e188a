/** @file integrate.c
 * Velocity Verlet steps with damping, the kinetic energy and momentum sums
 * and the critical time step. */
#include "dem2d/integrate.h"

#include <math.h>

static double sign(double v)
{
    return v > 0 ? 1.0 : v < 0 ? -1.0 : 0.0;
}

/* Kick particles [i0, i1); the dissipated energies go to e[0..2]. */
static void kick_range(struct particles *p, const struct materials *mt, const struct domain_params *dom,
                       double half_dt, size_t i0, size_t i1, double *e)
{
    size_t i;
    double gx = dom->gravity_x, gy = dom->gravity_y;
    double e_local = 0, e_visc = 0, e_contact = 0;
    for (i = i0; i < i1; i++) {
        const struct material *m;
        double mass, fx, fy, fdx, fdy, lx, ly, cx, cy, vx0, vy0;
        if (p->motion[i] != MOTION_FREE)
            continue;
        m = &mt->m[p->material[i]];
        mass = p->mass[i];
        fdx = p->fdx ? p->fdx[i] : 0.0;
        fdy = p->fdy ? p->fdy[i] : 0.0;
        fx = p->fx[i] + fdx + mass * gx;
        fy = p->fy[i] + fdy + mass * gy;
        vx0 = p->vx[i];
        vy0 = p->vy[i];
        lx = -m->local_damping * fabs(fx) * sign(vx0);
        ly = -m->local_damping * fabs(fy) * sign(vy0);
        cx = -m->viscous_damping * mass * vx0;
        cy = -m->viscous_damping * mass * vy0;
        p->vx[i] += half_dt / mass * (fx + lx + cx);
        p->vy[i] += half_dt / mass * (fy + ly + cy);
        {
            double ax = 0.5 * half_dt * (vx0 + p->vx[i]), ay = 0.5 * half_dt * (vy0 + p->vy[i]);
            e_local -= lx * ax + ly * ay;
            e_visc -= cx * ax + cy * ay;
            e_contact -= fdx * ax + fdy * ay;
        }
        if (m->rotation && p->torque) {
            double t = p->torque[i], w0 = p->omega[i], tl = -m->local_damping * fabs(t) * sign(w0);
            p->omega[i] += half_dt / p->inertia[i] * (t + tl);
            e_local -= tl * 0.5 * half_dt * (w0 + p->omega[i]);
        }
    }
    e[0] = e_local;
    e[1] = e_visc;
    e[2] = e_contact;
}

/* The kick of a step without contacts, damping or gravity: v += F/m h. */
static void kick_plain(struct particles *p, double half_dt, size_t i0, size_t i1)
{
    size_t i;
    for (i = i0; i < i1; i++) {
        double h;
        if (p->motion[i] != MOTION_FREE)
            continue;
        h = half_dt / p->mass[i];
        p->vx[i] += h * p->fx[i];
        p->vy[i] += h * p->fy[i];
    }
}

void integrate_kick(struct particles *p, const struct materials *mt, const struct domain_params *dom,
                    double half_dt, struct dissipation *d, int threads, int plain)
{
    int T = threads < 1 ? 1 : threads > 64 ? 64 : threads, t;
    double e[64][3];
    if (p->n < 10000)
        T = 1;
    if (plain) {
#pragma omp parallel for num_threads(T) schedule(static, 1)
        for (t = 0; t < T; t++)
            kick_plain(p, half_dt, p->n / (size_t)T * (size_t)t,
                       t == T - 1 ? p->n : p->n / (size_t)T * (size_t)(t + 1));
        return;
    }
    /* the same split for the same T: partial sums added in thread order */
#pragma omp parallel for num_threads(T) schedule(static, 1)
    for (t = 0; t < T; t++)
        kick_range(p, mt, dom, half_dt, p->n / (size_t)T * (size_t)t,
                   t == T - 1 ? p->n : p->n / (size_t)T * (size_t)(t + 1), e[t]);
    for (t = 0; t < T; t++) {
        d->local += e[t][0];
        d->viscous += e[t][1];
        d->contact += e[t][2];
    }
}

void integrate_drift(struct particles *p, double dt, int threads)
{
    size_t i;
#pragma omp parallel for num_threads(threads < 1 ? 1 : threads) schedule(static) if (p->n > 10000)
    for (i = 0; i < p->n; i++) {
        if (p->motion[i] == MOTION_FIXED)
            continue;
        p->x[i] += dt * p->vx[i];
        p->y[i] += dt * p->vy[i];
    }
}

void integrate_kinetic(const struct particles *p, const struct domain_params *dom, struct kinetic_totals *k)
{
    size_t i;
    k->kinetic = k->px = k->py = k->gravity = 0;
    for (i = 0; i < p->n; i++) {
        if (p->motion[i] != MOTION_FREE)
            continue;
        k->kinetic += 0.5 * p->mass[i] * (p->vx[i] * p->vx[i] + p->vy[i] * p->vy[i]) +
                      0.5 * p->inertia[i] * p->omega[i] * p->omega[i];
        k->px += p->mass[i] * p->vx[i];
        k->py += p->mass[i] * p->vy[i];
        k->gravity -= p->mass[i] * (dom->gravity_x * p->x[i] + dom->gravity_y * p->y[i]);
    }
}

double integrate_critical_dt(const struct particles *p, const struct materials *mt, double safety)
{
    size_t i;
    double best = INFINITY;
    for (i = 0; i < p->n; i++) {
        const struct material *m;
        double k, kr;
        if (p->motion[i] != MOTION_FREE)
            continue;
        m = &mt->m[p->material[i]];
        k = p->stiff[i] > 0 ? p->stiff[i] : materials_disk_kn(m, p->radius[i]);
        kr = p->stiff_rot && p->stiff_rot[i] > 0 ? p->stiff_rot[i] : m->ks * p->radius[i] * p->radius[i];
        if (k > 0 && p->mass[i] < best * best * k)
            best = sqrt(p->mass[i] / k);
        if (m->rotation && kr > 0 && p->inertia[i] < best * best * kr)
            best = sqrt(p->inertia[i] / kr);
    }
    return isfinite(best) ? safety * best : 0.0;
}

/** @file integrate.c
 * Velocity Verlet steps with damping, the kinetic energy and momentum sums
 * and the critical time step. */
#include "dem2d/integrate.h"

#include <math.h>

/* The sign of v (0 for 0) as a difference of selects: no branch, so a loop
 * using it still vectorises. */
static inline double sign_of(double v)
{
    return (v > 0 ? 1.0 : 0.0) - (v < 0 ? 1.0 : 0.0);
}

/* The translational kick of particles [i0, i1), with or without the
 * contacts' damping forces fdx, fdy (a constant where it is inlined, so
 * that the loop has no condition left in it). Written without branches (a
 * particle that is not free keeps its velocity by a select) so that the
 * compiler vectorises it; the energy sums are then partial sums per vector
 * lane, in a fixed order. */
static inline void kick_linear(struct particles *p, const struct materials *mt, const struct domain_params *dom,
                               double half_dt, size_t i0, size_t i1, double *e, const int contact)
{
    size_t i;
    const double gx = dom->gravity_x, gy = dom->gravity_y;
    const struct material *restrict mat = mt->m;
    const int32_t *restrict material = p->material, *restrict motion = p->motion;
    const double *restrict fx = p->fx, *restrict fy = p->fy, *restrict mass = p->mass;
    const double *restrict fdx = p->fdx, *restrict fdy = p->fdy;
    double *restrict vx = p->vx, *restrict vy = p->vy;
    double e_local = 0, e_visc = 0, e_contact = 0;
#pragma omp simd reduction(+ : e_local, e_visc, e_contact)
    for (i = i0; i < i1; i++) {
        const struct material *m = &mat[material[i]];
        double mi = mass[i], fdxi = contact ? fdx[i] : 0.0, fdyi = contact ? fdy[i] : 0.0;
        double f_x = fx[i] + fdxi + mi * gx, f_y = fy[i] + fdyi + mi * gy, vx0 = vx[i], vy0 = vy[i];
        double lx = -m->local_damping * fabs(f_x) * sign_of(vx0);
        double ly = -m->local_damping * fabs(f_y) * sign_of(vy0);
        double cx = -m->viscous_damping * mi * vx0, cy = -m->viscous_damping * mi * vy0;
        double h = half_dt / mi, vx1 = vx0 + h * (f_x + lx + cx), vy1 = vy0 + h * (f_y + ly + cy);
        int free_i = motion[i] == MOTION_FREE;
        /* the displacement over the half step, 0 for a particle that is not free (a select on
         * these rather than on the sums: the compiler does not vectorise a conditional sum) */
        double ax = free_i ? 0.5 * half_dt * (vx0 + vx1) : 0.0, ay = free_i ? 0.5 * half_dt * (vy0 + vy1) : 0.0;
        vx[i] = free_i ? vx1 : vx0;
        vy[i] = free_i ? vy1 : vy0;
        e_local -= lx * ax + ly * ay;
        e_visc -= cx * ax + cy * ay;
        e_contact -= fdxi * ax + fdyi * ay;
    }
    e[0] = e_local;
    e[1] = e_visc;
    e[2] = e_contact;
}

/* Kick particles [i0, i1); the dissipated energies go to e[0..2]. */
static void kick_range(struct particles *p, const struct materials *mt, const struct domain_params *dom,
                       double half_dt, size_t i0, size_t i1, double *e)
{
    size_t i;
    const struct material *restrict mat = mt->m;
    const int32_t *restrict material = p->material, *restrict motion = p->motion;
    double e_local = 0;
    if (p->fdx)
        kick_linear(p, mt, dom, half_dt, i0, i1, e, 1);
    else
        kick_linear(p, mt, dom, half_dt, i0, i1, e, 0);
    if (p->torque) {
        const double *restrict torque = p->torque, *restrict inertia = p->inertia;
        double *restrict omega = p->omega;
#pragma omp simd reduction(+ : e_local)
        for (i = i0; i < i1; i++) {
            const struct material *m = &mat[material[i]];
            double t = torque[i], w0 = omega[i];
            double tl = -m->local_damping * fabs(t) * sign_of(w0);
            double w1 = w0 + half_dt / inertia[i] * (t + tl);
            int turn = (motion[i] == MOTION_FREE) & (m->rotation != 0);
            double a = turn ? 0.5 * half_dt * (w0 + w1) : 0.0;
            omega[i] = turn ? w1 : w0;
            e_local -= tl * a;
        }
    }
    e[0] += e_local;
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
                    double half_dt, struct ledger *l, int threads, int plain)
{
    int T = threads < 1 ? 1 : threads > 64 ? 64 : threads, t, K;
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
    /* the dissipated energies: partial sums over K fixed chunks (64, or one
     * below 10 000 particles) added in chunk order, the same bits on any T */
    K = p->n < 10000 ? 1 : 64;
#pragma omp parallel for num_threads(T) schedule(static)
    for (t = 0; t < K; t++)
        kick_range(p, mt, dom, half_dt, p->n / (size_t)K * (size_t)t,
                   t == K - 1 ? p->n : p->n / (size_t)K * (size_t)(t + 1), e[t]);
    for (t = 0; t < K; t++) {
        l->dissipated_local += e[t][0];
        l->dissipated_viscous += e[t][1];
        l->dissipated_contact += e[t][2];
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
    k->kinetic = k->px = k->py = k->gravity = k->kxx = k->kyy = k->kxy = 0;
    for (i = 0; i < p->n; i++) {
        if (p->motion[i] != MOTION_FREE)
            continue;
        k->kinetic += 0.5 * p->mass[i] * (p->vx[i] * p->vx[i] + p->vy[i] * p->vy[i]) +
                      0.5 * p->inertia[i] * p->omega[i] * p->omega[i];
        k->px += p->mass[i] * p->vx[i];
        k->py += p->mass[i] * p->vy[i];
        k->kxx += p->mass[i] * p->vx[i] * p->vx[i];
        k->kyy += p->mass[i] * p->vy[i] * p->vy[i];
        k->kxy += p->mass[i] * p->vx[i] * p->vy[i];
        k->gravity -= p->mass[i] * (dom->gravity_x * p->x[i] + dom->gravity_y * p->y[i]);
    }
}

double integrate_unbalanced(const struct particles *p, const struct domain_params *dom, int threads)
{
    /* partial sums over K fixed chunks added in chunk order, as the kick's:
     * the same bits on any number of threads */
    size_t n = p->n;
    int K = n < 10000 ? 1 : 64, T = threads < 1 ? 1 : threads > 64 ? 64 : threads, t;
    double part[64][2], sum = 0, count = 0;
#pragma omp parallel for num_threads(T) schedule(static) if (K > 1)
    for (t = 0; t < K; t++) {
        size_t i, i0 = n / (size_t)K * (size_t)t, i1 = t == K - 1 ? n : n / (size_t)K * (size_t)(t + 1);
        double s = 0, c = 0;
        for (i = i0; i < i1; i++) {
            double fx, fy;
            if (p->motion[i] != MOTION_FREE)
                continue;
            fx = p->fx[i] + (p->fdx ? p->fdx[i] : 0.0) + p->mass[i] * dom->gravity_x;
            fy = p->fy[i] + (p->fdy ? p->fdy[i] : 0.0) + p->mass[i] * dom->gravity_y;
            s += sqrt(fx * fx + fy * fy);
            c += 1;
        }
        part[t][0] = s;
        part[t][1] = c;
    }
    for (t = 0; t < K; t++) {
        sum += part[t][0];
        count += part[t][1];
    }
    return count > 0 ? sum / count : 0.0;
}

/* The stiffest an adhesive law's tail (docs/model.md §5) can be for disk i
 * against a disk of material b: 6 e / l^2 = 12 pi W a^2 / (q^3 sigma^3),
 * sigma = r_i + r_b, with the radii of b that make it largest (rmin_b in
 * sigma; a = r_i when i attracts, else rmax_b): the step must hold the
 * tail before the disk is in it, as it holds a pair's kn before contact. */
static double tail_stiffness(const struct pair_law *law, int i_attracts, double ri, double rmin_b, double rmax_b)
{
    double a = i_attracts ? ri : rmax_b, q = law->adhesion_range, sigma = ri + rmin_b;
    return 12.0 * 3.14159265358979323846 * law->adhesion * a * a / (q * q * q * sigma * sigma * sigma);
}

/* The shortest step the tails of the adhesive laws allow the free disks
 * (INFINITY without adhesion): per law (a, b), one scan for the two
 * materials' radii, then each free disk of either against the stiffest
 * tail the other can give it; sqrt(m / max(k, k_tail)) is the smaller of
 * sqrt(m / k) and sqrt(m / k_tail), so the bound joins the disks' own
 * steps as a minimum. */
static double tail_step(const struct particles *p, const struct materials *mt)
{
    size_t a, b, j, n = mt->n;
    double best = INFINITY;
    if (!mt->adhesive)
        return best;
    for (a = 0; a < n; a++)
        for (b = a; b < n; b++) {
            const struct pair_law *law = &mt->law[a * n + b];
            double rmin[2] = {INFINITY, INFINITY}, rmax[2] = {0, 0};
            if (!(law->adhesion > 0))
                continue;
            for (j = 0; j < p->n; j++) {
                int side = p->material[j] == (int)a ? 0 : p->material[j] == (int)b ? 1 : -1;
                if (side < 0)
                    continue;
                rmin[side] = p->radius[j] < rmin[side] ? p->radius[j] : rmin[side];
                rmax[side] = p->radius[j] > rmax[side] ? p->radius[j] : rmax[side];
            }
            if (!(rmax[0] > 0 && rmax[1] > 0))
                continue;
            for (j = 0; j < p->n; j++) {
                int side = p->material[j] == (int)a ? 0 : p->material[j] == (int)b ? 1 : -1;
                /* law (a, b) says whether a attracts; for a disk of b, the law (b, a) */
                int attracts = side == 0 ? law->adhesive_first : !law->adhesive_first;
                double k;
                if (side < 0 || p->motion[j] != MOTION_FREE)
                    continue;
                k = tail_stiffness(law, attracts, p->radius[j], rmin[1 - side], rmax[1 - side]);
                if (k > 0 && p->mass[j] < best * best * k)
                    best = sqrt(p->mass[j] / k);
            }
        }
    return best;
}

double integrate_critical_dt(const struct particles *p, const struct materials *mt, double safety)
{
    size_t i;
    double best = tail_step(p, mt);
    for (i = 0; i < p->n; i++) {
        const struct material *m;
        double k, kr;
        if (p->motion[i] != MOTION_FREE)
            continue;
        m = &mt->m[p->material[i]];
        k = p->stiff[i] > 0 ? p->stiff[i] : materials_disk_kn(m, p->radius[i]);
        kr = p->stiff_rot && p->stiff_rot[i] > 0 ? p->stiff_rot[i] : m->ks * p->radius[i] * p->radius[i];
        /* at least one contact of the stiffest pair law the disk can meet: a hydrate disk's
         * soft springs would give a step far too long for the first step of its contact with a
         * grain under a stiff [pair] kn, and that step would throw it off (docs/model.md) */
        if (m->kn_pair_max > k)
            k = m->kn_pair_max;
        if (m->ks_pair_max * p->radius[i] * p->radius[i] > kr)
            kr = m->ks_pair_max * p->radius[i] * p->radius[i];
        if (k > 0 && p->mass[i] < best * best * k)
            best = sqrt(p->mass[i] / k);
        if (m->rotation && kr > 0 && p->inertia[i] < best * best * kr)
            best = sqrt(p->inertia[i] / kr);
    }
    return isfinite(best) ? safety * best : 0.0;
}

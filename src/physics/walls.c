/** @file walls.c
 * Segment walls: geometry, contacts with disks, motion and servo. */
#include "dem2d/walls.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dem2d/ledger.h"
#include "dem2d/pair.h"

static void geometry(struct wall *w)
{
    double ex = w->x2 - w->x1, ey = w->y2 - w->y1;
    w->length = hypot(ex, ey);
    w->ux = ex / w->length;
    w->uy = ey / w->length;
    w->nx = -w->uy;
    w->ny = w->ux;
}

int walls_init(struct walls *ws, const struct params *prm)
{
    size_t i, n = params_count(prm, SECTION_WALL);
    memset(ws, 0, sizeof *ws);
    ws->w = util_calloc(n, sizeof *ws->w);
    if (!ws->w)
        return DEM2D_ERUN;
    ws->n = n;
    for (i = 0; i < n; i++) {
        const struct param_section *s = params_nth(prm, SECTION_WALL, i);
        const struct wall_params *wp = s->data;
        struct wall *w = &ws->w[i];
        w->name = util_strdup(s->sub[0]);
        if (!w->name)
            return DEM2D_ERUN;
        w->x1 = wp->x1;
        w->y1 = wp->y1;
        w->x2 = wp->x2;
        w->y2 = wp->y2;
        w->kn = wp->kn;
        w->ks = wp->ks;
        w->friction = wp->friction;
        w->motion = wp->motion;
        w->vx = wp->motion == WALL_VELOCITY ? wp->vx : 0;
        w->vy = wp->motion == WALL_VELOCITY ? wp->vy : 0;
        w->target_stress = wp->target_stress;
        w->gain = wp->gain;
        w->max_speed = params_is_set(s, "max_speed") ? wp->max_speed : 0.0;
        w->relaxation = wp->relaxation;
        geometry(w);
    }
    return DEM2D_OK;
}

void walls_free(struct walls *ws)
{
    size_t i;
    if (ws->w)
        for (i = 0; i < ws->n; i++)
            free(ws->w[i].name);
    free(ws->w);
    memset(ws, 0, sizeof *ws);
}

int walls_forces(struct walls *ws, struct particles *p, const struct materials *mt, struct contacts *ct, double dt,
                 struct force_totals *tot)
{
    size_t k, i;
    for (k = 0; k < ws->n; k++) {
        struct wall *w = &ws->w[k];
        double fwx = 0, fwy = 0, k_sum = 0, k_one = 0;
        int still = w->motion == WALL_FIXED, automatic = w->motion == WALL_SERVO && w->gain == 0;
        for (i = 0; i < p->n; i++) {
            double r = p->radius[i], qx, qy, dist2, dist, nx, ny, tx, ty, vn, vt, kn, ks, mu, c;
            const struct material *m = &mt->m[p->material[i]];
            struct contact_result res;
            if (automatic) { /* the automatic gain without a contact: one contact with the stiffest disk */
                kn = materials_series(w->kn, materials_disk_kn(m, r));
                k_one = kn > k_one ? kn : k_one;
            }
            if (still && p->motion[i] == MOTION_FIXED)
                continue;
            dist2 = walls_gap(w, p->x[i], p->y[i], &qx, &qy);
            if (dist2 >= r * r || dist2 == 0)
                continue;
            dist = sqrt(dist2);
            kn = materials_series(w->kn, materials_disk_kn(m, r));
            nx = qx / dist;
            ny = qy / dist;
            tx = -ny;
            ty = nx;
            vn = (p->vx[i] - w->vx) * nx + (p->vy[i] - w->vy) * ny;
            /* the contact point is on the wall: lever arm dist (PFC) */
            vt = (p->vx[i] - w->vx) * tx + (p->vy[i] - w->vy) * ty - p->omega[i] * dist;
            ks = materials_series(w->ks, m->ks);
            mu = w->friction < m->friction ? w->friction : m->friction;
            c = 2.0 * m->normal_damping * sqrt(p->mass[i] * kn);
            pair_contact(r - dist, vn, vt, kn, ks, mu, c, dt, ks > 0 ? contacts_get(ct, -1 - (int64_t)k, p->id[i]) : 0,
                         &res);
            if (ks > 0 && res.fs != 0 && contacts_put(ct, -1 - (int64_t)k, p->id[i], res.fs, ks) != DEM2D_OK)
                return DEM2D_ERUN;
            p->fx[i] += res.fn * nx + res.fs * tx;
            p->fy[i] += res.fn * ny + res.fs * ty;
            p->fdx[i] += res.fd * nx;
            p->fdy[i] += res.fd * ny;
            p->torque[i] -= dist * res.fs;
            p->pe[i] += res.w_spring + res.w_shear;
            p->stiff[i] += kn;
            p->stiff_rot[i] += ks * r * r;
            fwx -= (res.fn + res.fd) * nx + res.fs * tx;
            fwy -= (res.fn + res.fd) * ny + res.fs * ty;
            k_sum += kn;
            tot->spring += res.w_spring;
            tot->shear += res.w_shear;
            tot->slip += res.slip;
            tot->n_contacts++;
            tot->contact_force += sqrt((res.fn + res.fd) * (res.fn + res.fd) + res.fs * res.fs);
        }
        w->fx = fwx;
        w->fy = fwy;
        /* the disks on the side the normal points to push the wall along -n */
        w->stress = -(fwx * w->nx + fwy * w->ny) / w->length;
        w->k_contacts = k_sum;
        w->k_one = k_one;
    }
    return DEM2D_OK;
}

void walls_begin_step(struct walls *ws)
{
    size_t k;
    for (k = 0; k < ws->n; k++) {
        ws->w[k].fx0 = ws->w[k].fx;
        ws->w[k].fy0 = ws->w[k].fy;
    }
}

/* The trapezoid of the forces on the wall at the two ends of the step,
 * dotted with its displacement (docs/model.md §8, eq. 18): the work it did on
 * the disks. */
double walls_add_work(struct walls *ws, double dt)
{
    size_t k;
    double work = 0;
    for (k = 0; k < ws->n; k++) {
        struct wall *w = &ws->w[k];
        double dw = -0.5 * dt * ((w->fx0 + w->fx) * w->vx + (w->fy0 + w->fy) * w->vy);
        w->work += dw;
        work += dw;
    }
    return work;
}

/* Warn once when the stress of a servo wall keeps swinging across its
 * target: within 100 steps, 4 reversals of the error with more than a tenth
 * of the target on either side, and a swing wider than the target itself
 * (a servo that settles crosses its target once or twice, by less). */
static void watch_oscillation(struct wall *w, double err, long long step)
{
    int sign = err > 0 ? 1 : err < 0 ? -1 : 0;
    if (w->osc_warned)
        return;
    if (w->osc_steps == 0)
        w->osc_lo = w->osc_hi = w->stress;
    w->osc_lo = w->stress < w->osc_lo ? w->stress : w->osc_lo;
    w->osc_hi = w->stress > w->osc_hi ? w->stress : w->osc_hi;
    if (sign && w->osc_sign && sign != w->osc_sign && fabs(err) > 0.1 * w->target_stress)
        w->osc_flips++;
    if (sign)
        w->osc_sign = sign;
    if (++w->osc_steps < 100)
        return;
    if (w->osc_flips >= 4 && w->osc_hi - w->osc_lo > w->target_stress) {
        DEM2D_WARN("[wall.%s] the servo's stress oscillates between %.4g and %.4g Pa about its target %.4g Pa "
                   "(%ld reversals in the 100 steps to step %lld): the gain is too high for the contacts' stiffness; "
                   "leave gain unset (automatic) or lower it or relaxation",
                   w->name, w->osc_lo, w->osc_hi, w->target_stress, w->osc_flips, step);
        w->osc_warned = 1;
    }
    w->osc_steps = w->osc_flips = 0;
}

void walls_set_velocity(struct walls *ws, double dt, long long step)
{
    size_t k;
    for (k = 0; k < ws->n; k++) {
        struct wall *w = &ws->w[k];
        double err, v;
        if (w->motion != WALL_SERVO)
            continue;
        err = w->target_stress - w->stress;
        watch_oscillation(w, err, step);
        if (w->gain > 0)
            v = w->gain * err;
        else if (w->k_contacts == 0 && w->max_speed > 0)
            v = err > 0 ? w->max_speed : err < 0 ? -w->max_speed : 0.0;
        else {
            double K = w->k_contacts > 0 ? w->k_contacts : w->k_one, e = err;
            if (w->target_stress > 0)
                e = e > w->target_stress ? w->target_stress : e < -w->target_stress ? -w->target_stress : e;
            v = K > 0 && dt > 0 ? w->relaxation * w->length * e / (K * dt) : 0.0;
        }
        if (w->max_speed > 0)
            v = v > w->max_speed ? w->max_speed : v < -w->max_speed ? -w->max_speed : v;
        w->vx = v * w->nx;
        w->vy = v * w->ny;
    }
}

void walls_drift(struct walls *ws, double dt)
{
    size_t k;
    for (k = 0; k < ws->n; k++) {
        struct wall *w = &ws->w[k];
        w->x1 += w->vx * dt;
        w->y1 += w->vy * dt;
        w->x2 += w->vx * dt;
        w->y2 += w->vy * dt;
        w->dx += w->vx * dt;
        w->dy += w->vy * dt;
    }
}

const char **walls_names(const struct walls *ws)
{
    const char **names = util_calloc(ws->n, sizeof *names);
    size_t k;
    if (!names)
        return NULL;
    for (k = 0; k < ws->n; k++)
        names[k] = ws->w[k].name;
    return names;
}

size_t walls_log(const struct walls *ws, double *v)
{
    size_t k, m = 0;
    for (k = 0; k < ws->n; k++) {
        const struct wall *w = &ws->w[k];
#define DEM2D_VALUE(name, member, unit, meaning) v[m++] = w->member;
        LEDGER_WALL_COLUMNS(DEM2D_VALUE)
#undef DEM2D_VALUE
    }
    return m;
}

#define W(f) {#f, STATE_F64, offsetof(struct wall, f)}
static const struct state_field wall_fields[] = {
    W(x1), W(y1), W(x2), W(y2), W(ux), W(uy), W(length), W(nx), W(ny), W(vx), W(vy),
    W(fx), W(fy), W(stress), W(k_contacts), W(k_one), W(dx), W(dy), W(work),
};
#undef W

int walls_state(struct walls *ws, struct state *st)
{
    size_t k;
    for (k = 0; k < ws->n; k++) {
        struct textbuf prefix = {0};
        int err;
        textbuf_printf(&prefix, "walls/%s", ws->w[k].name);
        err = prefix.failed ||
              state_add_fields(st, prefix.s, &ws->w[k], wall_fields, sizeof wall_fields / sizeof wall_fields[0]);
        textbuf_free(&prefix);
        if (err)
            return DEM2D_ERUN;
    }
    return DEM2D_OK;
}

/** @file walls.c
 * Segment walls: geometry, contacts with disks, motion and servo. */
#include "dem2d/walls.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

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
        w->max_speed = wp->max_speed;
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
                 double *w_spring, double *w_shear, double *slip)
{
    size_t k, i;
    for (k = 0; k < ws->n; k++) {
        struct wall *w = &ws->w[k];
        double fwx = 0, fwy = 0;
        for (i = 0; i < p->n; i++) {
            double r = p->radius[i], ex = p->x[i] - w->x1, ey = p->y[i] - w->y1;
            double along = ex * w->ux + ey * w->uy, qx, qy, dist2, dist, nx, ny, tx, ty, vn, vt, kn, ks, mu, c;
            const struct material *m = &mt->m[p->material[i]];
            struct contact_result res;
            along = along < 0 ? 0 : along > w->length ? w->length : along;
            qx = ex - along * w->ux;
            qy = ey - along * w->uy;
            dist2 = qx * qx + qy * qy;
            if (dist2 >= r * r || dist2 == 0)
                continue;
            dist = sqrt(dist2);
            nx = qx / dist;
            ny = qy / dist;
            tx = -ny;
            ty = nx;
            vn = (p->vx[i] - w->vx) * nx + (p->vy[i] - w->vy) * ny;
            /* the contact point is on the wall: lever arm dist (PFC) */
            vt = (p->vx[i] - w->vx) * tx + (p->vy[i] - w->vy) * ty - p->omega[i] * dist;
            kn = materials_series(w->kn, materials_disk_kn(m, r));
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
            *w_spring += res.w_spring;
            *w_shear += res.w_shear;
            *slip += res.slip;
        }
        w->fx = fwx;
        w->fy = fwy;
    }
    return DEM2D_OK;
}

double walls_stress(const struct wall *w)
{
    /* the disks on the side the normal points to push the wall along -n */
    return -(w->fx * w->nx + w->fy * w->ny) / w->length;
}

void walls_set_velocity(struct walls *ws)
{
    size_t k;
    for (k = 0; k < ws->n; k++) {
        struct wall *w = &ws->w[k];
        double v;
        if (w->motion != WALL_SERVO)
            continue;
        v = w->gain * (w->target_stress - walls_stress(w));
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

/** @file probes.c
 * Groups and the measurements of prescribed groups (probes.h, docs/model.md §8). */
#include "dem2d/probes.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dem2d/ledger.h"

/* Layers between the group's lowest and highest centre now. */
static int make_layers(struct group *g, struct particles *p, int32_t k, size_t n_layers, int restored)
{
    size_t l, i;
    double ymin = INFINITY, ymax = -INFINITY;
    g->n_layers = n_layers;
    if (n_layers == 0)
        return DEM2D_OK;
    g->y_edges = util_calloc(n_layers + 1, sizeof *g->y_edges);
    g->lfx = util_calloc(4 * n_layers, sizeof *g->lfx);
    if (!g->y_edges || !g->lfx)
        return DEM2D_ERUN;
    g->lfy = g->lfx + n_layers;
    g->lfxa = g->lfy + n_layers;
    g->lfya = g->lfxa + n_layers;
    if (restored)
        return DEM2D_OK;
    for (i = 0; i < p->n; i++)
        if (p->group[i] == k) {
            ymin = p->y[i] < ymin ? p->y[i] : ymin;
            ymax = p->y[i] > ymax ? p->y[i] : ymax;
        }
    for (l = 0; l <= n_layers; l++)
        g->y_edges[l] = ymin + (ymax - ymin) * (double)l / (double)n_layers;
    for (i = 0; i < p->n; i++) {
        long layer;
        if (p->group[i] != k)
            continue;
        layer = ymax > ymin ? (long)floor((p->y[i] - ymin) / (ymax - ymin) * (double)n_layers) : 0;
        p->layer[i] = (int32_t)(layer >= (long)n_layers ? (long)n_layers - 1 : layer);
    }
    return DEM2D_OK;
}

int probes_init(struct probes *pr, const struct params *prm, struct particles *p, int restored)
{
    size_t k, n = params_count(prm, SECTION_GROUP);
    memset(pr, 0, sizeof *pr);
    pr->g = util_calloc(n, sizeof *pr->g);
    if (!pr->g)
        return DEM2D_ERUN;
    pr->n = n;
    for (k = 0; k < n; k++) {
        const struct param_section *ps = params_nth(prm, SECTION_GROUP, k);
        const struct group_params *gp = ps->data;
        struct group *g = &pr->g[k];
        if (!(g->name = util_strdup(ps->sub[0])))
            return DEM2D_ERUN;
        g->motion = gp->motion;
        g->vx = gp->vx;
        g->vy = gp->vy;
        g->start_step = gp->start_step;
        g->stop_step = params_is_set(ps, "stop_step") ? gp->stop_step : -1;
        pr->n_prescribed += g->motion == GROUP_PRESCRIBED;
        if (make_layers(g, p, (int32_t)k, (size_t)gp->layers, restored) != DEM2D_OK)
            return DEM2D_ERUN;
    }
    return DEM2D_OK;
}

void probes_free(struct probes *pr)
{
    size_t k;
    for (k = 0; k < pr->n && pr->g; k++) {
        struct group *g = &pr->g[k];
        free(g->name);
        free(g->y_edges);
        free(g->lfx);
        free(g->row_step);
        free(g->row_time);
        free(g->row_fx);
        free(g->row_fy);
        free(g->row_fxa);
        free(g->row_fya);
    }
    free(pr->g);
    memset(pr, 0, sizeof *pr);
}

void probes_begin_step(struct probes *pr, struct particles *p, long long step)
{
    size_t k, i;
    for (k = 0; k < pr->n; k++) {
        struct group *g = &pr->g[k];
        int active = step >= g->start_step && (g->stop_step < 0 || step < g->stop_step);
        g->fx0 = g->fx;
        g->fy0 = g->fy;
        g->fxa0 = g->fxa;
        g->fya0 = g->fya;
        g->vx_step = active ? g->vx : 0.0;
        g->vy_step = active ? g->vy : 0.0;
    }
    if (pr->n_prescribed == 0)
        return;
    for (i = 0; i < p->n; i++) {
        const struct group *g;
        if (p->group[i] < 0)
            continue;
        g = &pr->g[p->group[i]];
        if (g->motion != GROUP_PRESCRIBED)
            continue;
        p->vx[i] = g->vx_step;
        p->vy[i] = g->vy_step;
        p->omega[i] = 0;
    }
}

/* Internal pair forces of a group cancel in its sum (and are not even
 * computed: the lists leave them out). */
void probes_measure(struct probes *pr, const struct particles *p)
{
    size_t k, i;
    if (pr->n_prescribed == 0)
        return;
    for (k = 0; k < pr->n; k++) {
        struct group *g = &pr->g[k];
        g->fx = g->fy = g->fxa = g->fya = 0;
        if (g->n_layers)
            memset(g->lfx, 0, 4 * g->n_layers * sizeof *g->lfx);
    }
    for (i = 0; i < p->n; i++) {
        struct group *g;
        double fx, fy;
        if (p->group[i] < 0)
            continue;
        g = &pr->g[p->group[i]];
        if (g->motion != GROUP_PRESCRIBED)
            continue;
        fx = p->fx[i] + (p->fdx ? p->fdx[i] : 0.0);
        fy = p->fy[i] + (p->fdy ? p->fdy[i] : 0.0);
        g->fx += fx;
        g->fy += fy;
        g->fxa += p->fxa[i];
        g->fya += p->fya[i];
        if (p->layer[i] >= 0) {
            g->lfx[p->layer[i]] += fx;
            g->lfy[p->layer[i]] += fy;
            g->lfxa[p->layer[i]] += p->fxa[i];
            g->lfya[p->layer[i]] += p->fya[i];
        }
    }
}

double probes_add_work(struct probes *pr, double dt)
{
    size_t k;
    double work = 0;
    for (k = 0; k < pr->n; k++) {
        struct group *g = &pr->g[k];
        double dx = g->vx_step * dt, dy = g->vy_step * dt, w;
        if (g->motion != GROUP_PRESCRIBED)
            continue;
        w = -0.5 * ((g->fx0 + g->fx) * dx + (g->fy0 + g->fy) * dy);
        g->work_total += w;
        g->work_attractive -= 0.5 * ((g->fxa0 + g->fxa) * dx + (g->fya0 + g->fya) * dy);
        work += w;
    }
    return work;
}

static int grow(double **a, size_t n)
{
    double *q = util_realloc(*a, n, sizeof *q);
    if (!q)
        return DEM2D_ERUN;
    *a = q;
    return DEM2D_OK;
}

static int grow_rows(struct group *g)
{
    size_t cap = g->cap_rows ? 2 * g->cap_rows : 256, L = g->n_layers;
    long long *st = util_realloc(g->row_step, cap, sizeof *st);
    if (!st)
        return DEM2D_ERUN;
    g->row_step = st;
    if (grow(&g->row_time, cap) || grow(&g->row_fx, cap * L) || grow(&g->row_fy, cap * L) ||
        grow(&g->row_fxa, cap * L) || grow(&g->row_fya, cap * L))
        return DEM2D_ERUN;
    g->cap_rows = cap;
    return DEM2D_OK;
}

int probes_record(struct probes *pr, long long step, double time)
{
    size_t k;
    for (k = 0; k < pr->n; k++) {
        struct group *g = &pr->g[k];
        size_t L = g->n_layers, r;
        if (!L)
            continue;
        if (g->n_rows == g->cap_rows && grow_rows(g) != DEM2D_OK)
            return DEM2D_ERUN;
        r = g->n_rows++;
        g->row_step[r] = step;
        g->row_time[r] = time;
        memcpy(g->row_fx + r * L, g->lfx, L * sizeof *g->lfx);
        memcpy(g->row_fy + r * L, g->lfy, L * sizeof *g->lfy);
        memcpy(g->row_fxa + r * L, g->lfxa, L * sizeof *g->lfxa);
        memcpy(g->row_fya + r * L, g->lfya, L * sizeof *g->lfya);
    }
    return DEM2D_OK;
}

int probes_flush(struct probes *pr, int (*write)(void *ctx, const struct output_layers *rows), void *ctx)
{
    size_t k;
    for (k = 0; k < pr->n; k++) {
        struct group *g = &pr->g[k];
        struct output_layers l;
        if (!g->n_layers)
            continue;
        l.group = g->name;
        l.n_layers = g->n_layers;
        l.n_rows = g->n_rows;
        l.y_edges = g->y_edges;
        l.step = g->row_step;
        l.time = g->row_time;
        l.fx = g->row_fx;
        l.fy = g->row_fy;
        l.fxa = g->row_fxa;
        l.fya = g->row_fya;
        if (write(ctx, &l) != DEM2D_OK)
            return DEM2D_ERUN;
        g->n_rows = 0;
    }
    return DEM2D_OK;
}

const char **probes_names(const struct probes *pr)
{
    const char **names = util_calloc(pr->n, sizeof *names);
    size_t k, m = 0;
    if (!names)
        return NULL;
    for (k = 0; k < pr->n; k++)
        if (pr->g[k].motion == GROUP_PRESCRIBED)
            names[m++] = pr->g[k].name;
    return names;
}

size_t probes_log(const struct probes *pr, double *v)
{
    size_t k, m = 0;
    for (k = 0; k < pr->n; k++) {
        const struct group *g = &pr->g[k];
        if (g->motion != GROUP_PRESCRIBED)
            continue;
#define DEM2D_VALUE(name, member, unit, meaning) v[m++] = g->member;
        LEDGER_PROBE_COLUMNS(DEM2D_VALUE)
#undef DEM2D_VALUE
    }
    return m;
}

static const struct state_field group_fields[] = {
    {"fx", STATE_F64, offsetof(struct group, fx)},
    {"fy", STATE_F64, offsetof(struct group, fy)},
    {"fx_attractive", STATE_F64, offsetof(struct group, fxa)},
    {"fy_attractive", STATE_F64, offsetof(struct group, fya)},
    {"work_total", STATE_F64, offsetof(struct group, work_total)},
    {"work_attractive", STATE_F64, offsetof(struct group, work_attractive)},
};

int probes_state(struct probes *pr, struct state *st)
{
    size_t k;
    for (k = 0; k < pr->n; k++) {
        struct group *g = &pr->g[k];
        struct textbuf prefix = {0};
        int err;
        textbuf_printf(&prefix, "groups/%s", g->name);
        err = prefix.failed || g->n_rows != 0;
        if (!err)
            err |= state_add_fields(st, prefix.s, g, group_fields, sizeof group_fields / sizeof group_fields[0]);
        if (!err && g->n_layers)
            err |= state_add(st, prefix.s, "y_edges", STATE_F64, g->y_edges, g->n_layers + 1) |
                   state_add(st, prefix.s, "layer_forces", STATE_F64, g->lfx, 4 * g->n_layers);
        textbuf_free(&prefix);
        if (err)
            return DEM2D_ERUN;
    }
    return DEM2D_OK;
}

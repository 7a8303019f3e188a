/** @file sim.c
 * Building the system, the step loop and the measurements of MODEL.md 10. */
#include "dem2d/sim.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "dem2d/checkpoint.h"
#include "dem2d/setup.h"

static int check_periodic_range(struct sim *s, double range)
{
    const struct domain_params *d = params_domain(s->prm);
    double lx = d->xmax - d->xmin, ly = d->ymax - d->ymin;
    if ((d->periodic_x && 2 * range > lx) || (d->periodic_y && 2 * range > ly)) {
        params_error(s->prm, s->prm->path, 0, "domain", NULL,
                     "a periodic side (%g x %g m) is shorter than twice the largest interaction range %g m "
                     "(cutoff_factor * 2 * largest radius + skin): enlarge the box or lower cutoff_factor",
                     lx, ly, range);
        return DEM2D_EINPUT;
    }
    return DEM2D_OK;
}

/* ------------------------------------------------------------- groups */

static int groups_init(struct sim *s)
{
    size_t k, i, n = params_count(s->prm, SECTION_GROUP);
    struct particles *p = &s->p;
    s->groups = util_calloc(n, sizeof *s->groups);
    if (!s->groups)
        return DEM2D_ERUN;
    s->n_groups = n;
    for (k = 0; k < n; k++) {
        const struct param_section *ps = params_nth(s->prm, SECTION_GROUP, k);
        const struct group_params *gp = ps->data;
        struct group *g = &s->groups[k];
        size_t members = 0;
        double ymin = INFINITY, ymax = -INFINITY;
        g->name = util_strdup(ps->sub[0]);
        if (!g->name)
            return DEM2D_ERUN;
        g->motion = gp->motion;
        g->vx = gp->vx;
        g->vy = gp->vy;
        g->start_step = gp->start_step;
        g->stop_step = params_is_set(ps, "stop_step") ? gp->stop_step : -1;
        for (i = 0; i < p->n; i++) {
            if (p->group[i] != (int32_t)k)
                continue;
            members++;
            if (g->motion == GROUP_FIXED)
                p->motion[i] = MOTION_FIXED;
            else if (g->motion == GROUP_PRESCRIBED)
                p->motion[i] = MOTION_PRESCRIBED;
            ymin = p->y[i] < ymin ? p->y[i] : ymin;
            ymax = p->y[i] > ymax ? p->y[i] : ymax;
        }
        if (members == 0) {
            params_error(s->prm, s->prm->path, ps->line, ps->name, NULL,
                         "no particle belongs to the group (use a block's group key or the CSV column group)");
            return DEM2D_EINPUT;
        }
        g->n_layers = (size_t)gp->layers;
        if (g->n_layers > 0) {
            size_t l;
            g->y_edges = util_calloc(g->n_layers + 1, sizeof *g->y_edges);
            g->lfx = util_calloc(4 * g->n_layers, sizeof *g->lfx);
            if (!g->y_edges || !g->lfx)
                return DEM2D_ERUN;
            g->lfy = g->lfx + g->n_layers;
            g->lfxa = g->lfy + g->n_layers;
            g->lfya = g->lfxa + g->n_layers;
            for (l = 0; l <= g->n_layers; l++)
                g->y_edges[l] = ymin + (ymax - ymin) * (double)l / (double)g->n_layers;
            for (i = 0; i < p->n; i++) {
                long layer;
                if (p->group[i] != (int32_t)k)
                    continue;
                layer = ymax > ymin ? (long)floor((p->y[i] - ymin) / (ymax - ymin) * (double)g->n_layers) : 0;
                p->layer[i] = (int32_t)(layer >= (long)g->n_layers ? (long)g->n_layers - 1 : layer);
            }
        }
    }
    return DEM2D_OK;
}

static void groups_free(struct sim *s)
{
    size_t k;
    for (k = 0; k < s->n_groups; k++) {
        struct group *g = &s->groups[k];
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
    free(s->groups);
    s->groups = NULL;
    s->n_groups = 0;
}

/* The force of the rest of the system on each prescribed group: internal
 * pair forces cancel in the sum; gravity is not counted. */
static void groups_measure(struct sim *s)
{
    size_t k, i;
    const struct particles *p = &s->p;
    if (s->n_probes == 0)
        return;
    for (k = 0; k < s->n_groups; k++) {
        struct group *g = &s->groups[k];
        g->fx = g->fy = g->fxa = g->fya = 0;
        if (g->n_layers)
            memset(g->lfx, 0, 4 * g->n_layers * sizeof *g->lfx);
    }
    for (i = 0; i < p->n; i++) {
        struct group *g;
        double fx, fy;
        if (p->group[i] < 0)
            continue;
        g = &s->groups[p->group[i]];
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

/* Prescribed groups move with their velocity between start and stop step,
 * and are held still outside. */
static void groups_set_velocity(struct sim *s)
{
    size_t k, i;
    struct particles *p = &s->p;
    for (k = 0; k < s->n_groups; k++) {
        struct group *g = &s->groups[k];
        int active = s->step >= g->start_step && (g->stop_step < 0 || s->step < g->stop_step);
        g->vx_step = active ? g->vx : 0.0;
        g->vy_step = active ? g->vy : 0.0;
    }
    for (i = 0; i < p->n; i++) {
        const struct group *g;
        if (p->group[i] < 0)
            continue;
        g = &s->groups[p->group[i]];
        if (g->motion != GROUP_PRESCRIBED)
            continue;
        p->vx[i] = g->vx_step;
        p->vy[i] = g->vy_step;
        p->omega[i] = 0;
    }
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

static int groups_record_layers(struct sim *s)
{
    size_t k;
    for (k = 0; k < s->n_groups; k++) {
        struct group *g = &s->groups[k];
        size_t L = g->n_layers, r;
        if (!L)
            continue;
        if (g->n_rows == g->cap_rows && grow_rows(g) != DEM2D_OK)
            return DEM2D_ERUN;
        r = g->n_rows++;
        g->row_step[r] = s->step;
        g->row_time[r] = s->time;
        memcpy(g->row_fx + r * L, g->lfx, L * sizeof *g->lfx);
        memcpy(g->row_fy + r * L, g->lfy, L * sizeof *g->lfy);
        memcpy(g->row_fxa + r * L, g->lfxa, L * sizeof *g->lfxa);
        memcpy(g->row_fya + r * L, g->lfya, L * sizeof *g->lfya);
    }
    return DEM2D_OK;
}

static int groups_flush_layers(struct sim *s, struct output *o)
{
    size_t k;
    for (k = 0; k < s->n_groups; k++) {
        struct group *g = &s->groups[k];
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
        if (output_layers(o, &l) != DEM2D_OK)
            return DEM2D_ERUN;
        g->n_rows = 0;
    }
    return DEM2D_OK;
}

/* ------------------------------------------------------------ the log */

static const char *const base_columns[] = {
    "step", "time", "kinetic", "potential", "total", "n_particles", "mie", "spring", "px", "py",
    "shear", "gravity", "dissipated_local", "dissipated_viscous", "dissipated_contact", "dissipated_slip",
    "work_walls", "work_probes", "balance", "dt", "neighbour_builds",
};
#define N_BASE (sizeof base_columns / sizeof base_columns[0])
static const char *const wall_columns[] = {"fx", "fy", "dx", "dy", "stress"};
static const char *const probe_columns[] = {"probe_fx", "probe_fy", "probe_fx_attractive", "probe_fy_attractive",
                                            "probe_work_attractive", "probe_work_total"};

static int add_column(struct sim *s, const char *a, const char *b, const char *c)
{
    struct textbuf t = {0};
    textbuf_printf(&t, "%s%s%s", a, b, c);
    if (!t.s)
        return DEM2D_ERUN;
    s->columns[s->n_columns++] = t.s;
    return DEM2D_OK;
}

static int columns_init(struct sim *s)
{
    size_t k, n_probes = 0, total;
    for (k = 0; k < s->n_groups; k++)
        n_probes += s->groups[k].motion == GROUP_PRESCRIBED;
    total = N_BASE + 5 * s->walls.n + 6 * n_probes;
    s->n_probes = n_probes;
    s->columns = util_calloc(total, sizeof *s->columns);
    s->values = util_calloc(total, sizeof *s->values);
    if (!s->columns || !s->values)
        return DEM2D_ERUN;
    for (k = 0; k < N_BASE; k++)
        if (add_column(s, base_columns[k], "", "") != DEM2D_OK)
            return DEM2D_ERUN;
    for (k = 0; k < s->walls.n; k++) {
        size_t c;
        for (c = 0; c < 5; c++) {
            struct textbuf t = {0};
            textbuf_printf(&t, "wall_%s_", s->walls.w[k].name);
            if (!t.s || add_column(s, t.s, wall_columns[c], "") != DEM2D_OK) {
                textbuf_free(&t);
                return DEM2D_ERUN;
            }
            textbuf_free(&t);
        }
    }
    for (k = 0; k < s->n_groups; k++) {
        size_t c;
        if (s->groups[k].motion != GROUP_PRESCRIBED)
            continue;
        for (c = 0; c < 6; c++)
            if (add_column(s, probe_columns[c], n_probes > 1 ? "_" : "", n_probes > 1 ? s->groups[k].name : "") !=
                DEM2D_OK)
                return DEM2D_ERUN;
    }
    return DEM2D_OK;
}

void sim_log_values(struct sim *s)
{
    double *v = s->values, pot, diss;
    size_t n = 0, k;
    integrate_kinetic(&s->p, params_domain(s->prm), &s->kt);
    pot = s->ft.mie + s->ft.spring + s->ft.shear + s->kt.gravity;
    diss = s->diss.local + s->diss.viscous + s->diss.contact + s->diss.slip;
    v[n++] = (double)s->step;
    v[n++] = s->time;
    v[n++] = s->kt.kinetic;
    v[n++] = pot;
    v[n++] = s->kt.kinetic + pot;
    v[n++] = (double)s->p.n;
    v[n++] = s->ft.mie;
    v[n++] = s->ft.spring;
    v[n++] = s->kt.px;
    v[n++] = s->kt.py;
    v[n++] = s->ft.shear;
    v[n++] = s->kt.gravity;
    v[n++] = s->diss.local;
    v[n++] = s->diss.viscous;
    v[n++] = s->diss.contact;
    v[n++] = s->diss.slip;
    v[n++] = s->work_walls;
    v[n++] = s->work_probes;
    /* constant up to the integrator's error: MODEL.md 6 and 10 */
    v[n++] = s->kt.kinetic + pot + diss - s->work_walls - s->work_probes;
    v[n++] = s->dt;
    v[n++] = (double)s->nb.n_builds;
    for (k = 0; k < s->walls.n; k++) {
        const struct wall *w = &s->walls.w[k];
        v[n++] = w->fx;
        v[n++] = w->fy;
        v[n++] = w->dx;
        v[n++] = w->dy;
        v[n++] = walls_stress(w);
    }
    for (k = 0; k < s->n_groups; k++) {
        const struct group *g = &s->groups[k];
        if (g->motion != GROUP_PRESCRIBED)
            continue;
        v[n++] = g->fx;
        v[n++] = g->fy;
        v[n++] = g->fxa;
        v[n++] = g->fya;
        v[n++] = g->work_attractive;
        v[n++] = g->work_total;
    }
}

/* ---------------------------------------------------------------- init */

/* How many disks a block will hold, about (from its region, spacing or
 * count; a file block by its size, at least 16 bytes a row). */
static double block_estimate(const struct params *prm, const struct param_section *ps)
{
    const struct block_params *b = ps->data;
    struct stat st;
    if (b->generator == GENERATOR_HEX) {
        double h = b->spacing * sqrt(3.0) / 2.0;
        return (floor((b->xmax - b->xmin) / b->spacing) + 1.0) * (floor((b->ymax - b->ymin) / h) + 1.0);
    }
    if (b->generator == GENERATOR_RANDOM)
        return (double)b->count;
    if (b->file) {
        struct textbuf path = {0};
        double n = 0;
        textbuf_printf(&path, "%s%s", b->file[0] == '/' ? "" : prm->base_dir, b->file);
        if (path.s && stat(path.s, &st) == 0)
            n = (double)st.st_size / 16.0;
        textbuf_free(&path);
        return n;
    }
    return 0;
}

/* Memory this machine can give the run [bytes]: what the kernel reports
 * available, or the address-space limit if lower. */
static double memory_available(void)
{
    double avail = INFINITY;
    struct rlimit rl;
    FILE *f = fopen("/proc/meminfo", "r");
    if (f) {
        char line[256];
        double kb;
        while (fgets(line, sizeof line, f))
            if (sscanf(line, "MemAvailable: %lf kB", &kb) == 1)
                avail = kb * 1024.0;
        fclose(f);
    }
    if (!isfinite(avail))
        avail = (double)sysconf(_SC_PHYS_PAGES) * (double)sysconf(_SC_PAGESIZE);
    if (getrlimit(RLIMIT_AS, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY && (double)rl.rlim_cur < avail)
        avail = (double)rl.rlim_cur;
    return avail;
}

/* Refuse, before anything is allocated for them, blocks that would need more
 * particles than the lists can index or more memory than there is. The
 * estimate per disk: its fields (about 200 bytes) and its half of the
 * neighbour-list entries within the largest cutoff plus the skin at the
 * blocks' mean density (4 bytes each), twice over for list building. */
static int check_resources(struct sim *s, const struct params *prm)
{
    const struct domain_params *d = params_domain(prm);
    size_t k, nb = params_count(prm, SECTION_BLOCK);
    double n = (double)s->p.n, rmax = 0, area = (d->xmax - d->xmin) * (d->ymax - d->ymin), bytes, avail, reach;
    for (k = 0; k < nb; k++) {
        const struct param_section *ps = params_nth(prm, SECTION_BLOCK, k);
        const struct block_params *b = ps->data;
        double r = b->generator == GENERATOR_HEX ? b->radius : b->radius_max;
        n += block_estimate(prm, ps);
        rmax = r > rmax ? r : rmax;
    }
    for (k = 0; k < s->p.n; k++)
        rmax = s->p.radius[k] > rmax ? s->p.radius[k] : rmax;
    reach = 2.0 * rmax * s->mt.max_cutoff_factor * 1.3;
    bytes = n * (200.0 + 2.0 * 4.0 * 0.5 * DEM2D_PI * reach * reach * (area > 0 ? n / area : 0.0));
    avail = memory_available();
    if (n > (double)NEIGHBOURS_MAX_PARTICLES || bytes > avail) {
        const struct param_section *ps = nb ? params_nth(prm, SECTION_BLOCK, 0) : params_nth(prm, SECTION_RUN, 0);
        params_error(s->prm, prm->path, ps->line, ps->name, NULL,
                     "the configuration asks for about %.3g particles and %.3g GiB of memory; %s", n,
                     bytes / 1073741824.0,
                     n > (double)NEIGHBOURS_MAX_PARTICLES ? "dem2d indexes at most 268435455 particles"
                                                          : "more than the machine has available");
        if (bytes > avail)
            textbuf_printf(&s->prm->errors, "  (available: %.3g GiB)\n", avail / 1073741824.0);
        return DEM2D_EINPUT;
    }
    return DEM2D_OK;
}

int sim_init(struct sim *s, struct params *prm, const struct checkpoint *ck)
{
    size_t i;
    int rc;
    const struct param_section *ps = params_nth(prm, SECTION_PARTICLES, 0);
    const struct particles_params *pp = ps->data;

    memset(s, 0, sizeof *s);
    s->prm = prm;
    if ((rc = materials_init(&s->mt, prm)) != DEM2D_OK)
        return rc;
    if ((rc = particles_init(&s->p, 1024)) != DEM2D_OK || (rc = contacts_init(&s->contacts)) != DEM2D_OK ||
        (rc = walls_init(&s->walls, prm)) != DEM2D_OK)
        return rc;
    s->rng = gsl_rng_alloc(gsl_rng_mt19937);
    if (!s->rng)
        return DEM2D_ERUN;
    gsl_rng_set(s->rng, (unsigned long)params_run(prm)->seed);
    if (ck) {
        if ((rc = checkpoint_read_particles(ck, &s->p)) != DEM2D_OK)
            return rc;
        s->resumed = 1;
    } else if (pp->file) {
        struct textbuf path = {0};
        textbuf_printf(&path, "%s%s", pp->file[0] == '/' ? "" : prm->base_dir, pp->file);
        if (path.failed)
            return DEM2D_ERUN;
        rc = setup_read_csv(&s->p, &s->mt, prm, path.s, prm);
        textbuf_free(&path);
        if (rc != DEM2D_OK)
            return rc;
        particles_update_mass(&s->p, &s->mt, 0);
    }
    if (!ck && (rc = check_resources(s, prm)) != DEM2D_OK)
        return rc;
    for (i = 0; i < params_count(prm, SECTION_BLOCK) && !ck; i++)
        if ((rc = setup_generate(&s->p, &s->mt, prm, params_nth(prm, SECTION_BLOCK, i), s->rng, prm)) != DEM2D_OK)
            return rc;
    if ((rc = groups_init(s)) != DEM2D_OK || (rc = columns_init(s)) != DEM2D_OK)
        return rc;
    {
        /* the optional particle fields this run needs */
        unsigned need = s->n_probes ? PARTICLES_ATTRACTIVE : 0u;
        size_t a;
        if (s->walls.n > 0)
            need |= PARTICLES_CONTACT;
        for (a = 0; a < s->mt.n * s->mt.n; a++)
            if (s->mt.law[a].kind == PAIR_CONTACT || s->mt.law[a].kind == PAIR_REPULSIVE)
                need |= PARTICLES_CONTACT;
        if ((rc = particles_enable(&s->p, need)) != DEM2D_OK)
            return rc;
    }
    s->dt = params_run(prm)->dt;
    s->dt_auto = s->dt == 0.0;
    {
        double skin = params_run(prm)->skin, rmin = INFINITY;
        if (skin == 0) {
            for (i = 0; i < s->p.n; i++)
                rmin = s->p.radius[i] < rmin ? s->p.radius[i] : rmin;
            skin = 0.3 * 2.0 * rmin;
        }
        if ((rc = forces_ws_init(&s->ws, (int)params_run(prm)->threads)) != DEM2D_OK ||
            (rc = neighbours_init(&s->nb, skin, s->ws.n_threads)) != DEM2D_OK)
            return rc;
    }
    return check_periodic_range(s, neighbours_range(&s->p, &s->mt) + s->nb.skin);
}

int sim_compute_forces(struct sim *s, double dt_shear, int force_rebuild)
{
    const struct domain_params *d = params_domain(s->prm);
    double w_spring = 0, w_shear = 0, slip = 0;
    if ((force_rebuild || neighbours_stale(&s->nb, &s->p)) &&
        neighbours_build(&s->nb, &s->p, &s->cells, &s->mt, d) != DEM2D_OK)
        return DEM2D_ERUN;
    if (contacts_begin(&s->contacts) != DEM2D_OK)
        return DEM2D_ERUN;
    forces_clear(&s->p, s->what);
    if (forces_compute(&s->p, &s->nb, &s->mt, d, &s->contacts, dt_shear, s->what, &s->ws, &s->ft) != DEM2D_OK ||
        walls_forces(&s->walls, &s->p, &s->mt, &s->contacts, dt_shear, &w_spring, &w_shear, &slip) != DEM2D_OK)
        return DEM2D_ERUN;
    /* a contact that opened with shear force left loses its spring energy */
    slip += contacts_end(&s->contacts);
    s->ft.spring += w_spring;
    s->ft.shear += w_shear;
    s->ft.slip += slip;
    s->diss.slip += s->ft.slip;
    groups_measure(s);
    return DEM2D_OK;
}

int sim_prepare(struct sim *s, int quiet)
{
    const struct run_params *run = params_run(s->prm);
    s->what = FORCES_ENERGY | FORCES_STIFFNESS | FORCES_ATTRACTIVE;
    if (sim_compute_forces(s, 0.0, 1) != DEM2D_OK)
        return DEM2D_ERUN;
    s->dt_critical = integrate_critical_dt(&s->p, &s->mt, run->dt_safety);
    if (s->dt_auto) {
        if (s->dt_critical <= 0) {
            params_error(s->prm, s->prm->path, params_nth(s->prm, SECTION_RUN, 0)->line, "run", "dt",
                         "auto: no free particle has a stiffness that bounds the time step; give dt in seconds");
            return DEM2D_EINPUT;
        }
        s->dt = s->dt_critical;
        if (!quiet)
            fprintf(stderr, "dem2d: dt = auto: %.6g s (%g x the critical mass-spring step)\n", s->dt,
                    run->dt_safety);
    } else if (s->dt_critical > 0 && s->dt > s->dt_critical)
        DEM2D_WARN("dt = %g s is %.3g times the critical estimate %.6g s (dt_safety %g x sqrt(m/k)); "
                   "the run may be unstable",
                   s->dt, s->dt / s->dt_critical, s->dt_critical, run->dt_safety);
    return groups_record_layers(s);
}

/* Work done by moving walls and prescribed groups on the rest of the system
 * over the step just taken: the trapezoid of the forces on them at its two
 * ends, dotted with their displacement (MODEL.md 10, eq. 18). */
static void add_work(struct sim *s, const double *wall_f0, const double *group_f0, double dt)
{
    size_t k;
    for (k = 0; k < s->walls.n; k++) {
        struct wall *w = &s->walls.w[k];
        double dw = -0.5 * dt * ((wall_f0[2 * k] + w->fx) * w->vx + (wall_f0[2 * k + 1] + w->fy) * w->vy);
        w->work += dw;
        s->work_walls += dw;
    }
    for (k = 0; k < s->n_groups; k++) {
        struct group *g = &s->groups[k];
        const double *f0 = group_f0 + 4 * k;
        double dx = g->vx_step * dt, dy = g->vy_step * dt;
        if (g->motion != GROUP_PRESCRIBED)
            continue;
        g->work_total -= 0.5 * ((f0[0] + g->fx) * dx + (f0[1] + g->fy) * dy);
        g->work_attractive -= 0.5 * ((f0[2] + g->fxa) * dx + (f0[3] + g->fya) * dy);
        s->work_probes -= 0.5 * ((f0[0] + g->fx) * dx + (f0[1] + g->fy) * dy);
    }
}

/* Only pair forces act now: no contact pairs or walls (so no contact
 * damping or torque), no damping, no gravity. */
static int plain_kick(const struct sim *s)
{
    const struct domain_params *d = params_domain(s->prm);
    size_t m;
    if (s->nb.contact.n_pairs > 0 || s->walls.n > 0 || d->gravity_x != 0 || d->gravity_y != 0)
        return 0;
    for (m = 0; m < s->mt.n; m++)
        if (s->mt.m[m].local_damping > 0 || s->mt.m[m].viscous_damping > 0)
            return 0;
    return 1;
}

int sim_step(struct sim *s)
{
    const struct domain_params *d = params_domain(s->prm);
    const struct run_params *run = params_run(s->prm);
    double dt = s->dt, stack_f[64], *wall_f0 = stack_f, *group_f0;
    size_t k, need = 2 * s->walls.n + 4 * s->n_groups;
    int rc = DEM2D_OK;

    if (need > 64 && !(wall_f0 = util_calloc(need, sizeof *wall_f0)))
        return DEM2D_ERUN;
    group_f0 = wall_f0 + 2 * s->walls.n;
    for (k = 0; k < s->walls.n; k++) {
        wall_f0[2 * k] = s->walls.w[k].fx;
        wall_f0[2 * k + 1] = s->walls.w[k].fy;
    }
    for (k = 0; k < s->n_groups; k++) {
        group_f0[4 * k] = s->groups[k].fx;
        group_f0[4 * k + 1] = s->groups[k].fy;
        group_f0[4 * k + 2] = s->groups[k].fxa;
        group_f0[4 * k + 3] = s->groups[k].fya;
    }
    groups_set_velocity(s);
    integrate_kick(&s->p, &s->mt, d, 0.5 * dt, &s->diss, s->ws.n_threads, plain_kick(s));
    integrate_drift(&s->p, dt, s->ws.n_threads);
    walls_drift(&s->walls, dt);
    if (sim_compute_forces(s, dt, run->rebuild_every > 0 && (s->step + 1) % run->rebuild_every == 0) != DEM2D_OK) {
        rc = DEM2D_ERUN;
        goto done;
    }
    integrate_kick(&s->p, &s->mt, d, 0.5 * dt, &s->diss, s->ws.n_threads, plain_kick(s));
    add_work(s, wall_f0, group_f0, dt);
    walls_set_velocity(&s->walls);
    s->step++;
    s->time += dt;
    if (s->what & FORCES_STIFFNESS)
        s->dt_critical = integrate_critical_dt(&s->p, &s->mt, run->dt_safety);
    if (s->dt_auto && s->dt_critical > 0) {
        /* shrink at once; grow by at most 5 % a step (as YADE) */
        if (s->dt_critical < s->dt)
            s->dt = s->dt_critical;
        else if (s->dt_critical > 1.05 * s->dt)
            s->dt *= 1.05;
    }
    rc = groups_record_layers(s);
done:
    if (wall_f0 != stack_f)
        free(wall_f0);
    return rc;
}

static int log_row(struct sim *s, struct output *o)
{
    struct output_log_row r;
    sim_log_values(s);
    r.values = s->values;
    return output_log(o, &r);
}

struct id_index {
    int64_t id;
    size_t index;
};

static int cmp_id(const void *a, const void *b)
{
    const struct id_index *x = a, *y = b;
    return (x->id > y->id) - (x->id < y->id);
}

static int snapshot(struct sim *s, struct output *o)
{
    struct output_frame f;
    const struct domain_params *d = params_domain(s->prm);
    /* positions go out wrapped into the box; writing changes nothing in the
     * state, so a run does not depend on when it writes */
    f.xmin = d->xmin;
    f.xmax = d->xmax;
    f.ymin = d->ymin;
    f.ymax = d->ymax;
    f.wrap_x = d->periodic_x;
    f.wrap_y = d->periodic_y;
    f.step = s->step;
    f.time = s->time;
    f.p = &s->p;
    f.order = NULL;
    if (groups_flush_layers(s, o) != DEM2D_OK)
        return DEM2D_ERUN;
    {
        /* snapshots list the particles by id, whatever the order in memory;
         * while no particle has been deleted the ids are 0 .. n-1 */
        size_t i, n = s->p.n;
        size_t *order = util_calloc(n, sizeof *order);
        int64_t id_min = n ? s->p.id[0] : 0, id_max = id_min;
        int rc;
        if (!order)
            return DEM2D_ERUN;
        for (i = 0; i < n; i++) {
            id_min = s->p.id[i] < id_min ? s->p.id[i] : id_min;
            id_max = s->p.id[i] > id_max ? s->p.id[i] : id_max;
        }
        if ((size_t)(id_max - id_min) + 1 == n) {
            for (i = 0; i < n; i++)
                order[s->p.id[i] - id_min] = i;
        } else {
            struct id_index *by_id = util_calloc(n, sizeof *by_id);
            if (!by_id) {
                free(order);
                return DEM2D_ERUN;
            }
            for (i = 0; i < n; i++) {
                by_id[i].id = s->p.id[i];
                by_id[i].index = i;
            }
            qsort(by_id, n, sizeof *by_id, cmp_id);
            for (i = 0; i < n; i++)
                order[i] = by_id[i].index;
            free(by_id);
        }
        f.order = order;
        rc = output_snapshot(o, &f);
        free(order);
        return rc;
    }
}

static double seconds(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* A non-finite position, velocity or force, or an overlap beyond
 * [run] max_overlap: say which particle, when, and the likely cause. */
static int check_blowup(const struct sim *s)
{
    const struct particles *p = &s->p;
    size_t i, n = p->n;
    double sum = 0;
    /* x * 0 is 0 for a finite x and NaN otherwise: one cheap pass, and the
     * search for the particle only when something is not finite */
#pragma omp parallel for num_threads(s->ws.n_threads) schedule(static) reduction(+ : sum) if (n > 10000)
    for (i = 0; i < n; i++)
        sum += (p->x[i] + p->y[i] + p->vx[i] + p->vy[i] + p->omega[i] + p->fx[i] + p->fy[i]) * 0.0;
    for (i = 0; sum != 0 && i < n; i++) {
        const char *what = !isfinite(p->x[i]) || !isfinite(p->y[i])    ? "position"
                           : !isfinite(p->vx[i]) || !isfinite(p->vy[i]) ? "velocity"
                           : !isfinite(p->omega[i])                     ? "angular velocity"
                           : !isfinite(p->fx[i]) || !isfinite(p->fy[i]) ? "force"
                                                                        : NULL;
        if (!what)
            continue;
        DEM2D_ERROR("blow-up at step %lld: particle %lld (radius %g m) has a non-finite %s; the time step "
                    "(%g s) is likely too large for the stiffness, or two disks started on top of each other",
                    s->step, (long long)p->id[i], p->radius[i], what, s->dt);
        return DEM2D_ERUN;
    }
    if (s->ft.bad_i >= 0) {
        DEM2D_ERROR("blow-up at step %lld: particles %lld and %lld overlap by %.3g of the smaller radius "
                    "([run] max_overlap = %g); the time step (%g s) is likely too large or the stiffness too low "
                    "for the speeds and forces",
                    s->step, (long long)p->id[s->ft.bad_i], (long long)p->id[s->ft.bad_j], s->ft.bad_overlap,
                    s->mt.max_overlap, s->dt);
        return DEM2D_ERUN;
    }
    return DEM2D_OK;
}

/* A checkpoint of the present state; the layered-probe rows recorded so
 * far are written first, so that the checkpoint owes nothing to memory. */
static int checkpoint(struct sim *s, struct output *o, const struct sim_run_options *ro)
{
    if (groups_flush_layers(s, o) != DEM2D_OK)
        return DEM2D_ERUN;
    return checkpoint_write(s, params_output(s->prm)->dir, ro->config_text);
}

int sim_run(struct sim *s, struct output *o, const struct sim_run_options *ro)
{
    const struct run_params *run = params_run(s->prm);
    const struct output_params *out = params_output(s->prm);
    long long last = run->steps, report = last >= 10 ? last / 10 : 1, first = s->step;
    int quiet = ro->quiet;
    double t0, t_steps = 0, e_logged = 0; /* t_steps: the step loop's time (none without a step) */
    long long step_logged = s->step;

    if (!s->resumed && (log_row(s, o) != DEM2D_OK || snapshot(s, o) != DEM2D_OK))
        return DEM2D_ERUN;
    if (!s->resumed)
        e_logged = s->values[4];
    if (!quiet)
        fprintf(stderr, "dem2d: %zu particles, %s step %lld to %lld, dt %g s, output in %s\n", s->p.n,
                s->resumed ? "resuming at" : "from", s->step, last, s->dt, out->dir);
    t0 = seconds();
    while (s->step < last) {
        long long next = s->step + 1;
        /* which steps compute energies depends on the configuration only
         * (not on progress reports), so that a resumed run repeats the bits */
        int logged = next % out->log_every == 0 || next == last ||
                     (out->snapshot_every > 0 && next % out->snapshot_every == 0);
        if (ro->stop && *ro->stop)
            break;
        s->what = (logged ? FORCES_ENERGY : 0u) | (s->dt_auto ? FORCES_STIFFNESS : 0u) |
                  (s->n_probes ? FORCES_ATTRACTIVE : 0u);
        if (sim_step(s) != DEM2D_OK)
            return DEM2D_ERUN;
        if (check_blowup(s) != DEM2D_OK) {
            if (snapshot(s, o) == DEM2D_OK)
                DEM2D_ERROR("the state at step %lld is in snapshot snap_%010lld.h5 for inspection", s->step,
                            s->step);
            return DEM2D_ERUN;
        }
        /* the step loop's time ends here, before the end-of-run log row,
         * snapshot and checkpoint (as LAMMPS's loop time ends before what
         * follows `run`); those are timed apart */
        if (s->step == last)
            t_steps = seconds() - t0;
        if (s->step % out->log_every == 0 || s->step == last) {
            if (log_row(s, o) != DEM2D_OK)
                return DEM2D_ERUN;
            e_logged = s->values[4];
            step_logged = s->step;
        }
        if (((out->snapshot_every > 0 && s->step % out->snapshot_every == 0) || s->step == last) &&
            snapshot(s, o) != DEM2D_OK)
            return DEM2D_ERUN;
        if (((out->checkpoint_every > 0 && s->step % out->checkpoint_every == 0) || s->step == last) &&
            checkpoint(s, o, ro) != DEM2D_OK)
            return DEM2D_ERUN;
        if (!quiet && s->step % report == 0) {
            double wall = seconds() - t0;
            fprintf(stderr, "dem2d: step %lld/%lld  %.4g particle-steps/s  total energy %.10g J (step %lld)\n",
                    s->step, last, wall > 0 ? (double)(s->step - first) * (double)s->p.n / wall : 0.0, e_logged,
                    step_logged);
        }
    }
    if (s->step < last) {
        /* stopped by a signal: the checkpoint holds the exact state; the
         * snapshot after it gets this step's energies, which the run itself
         * never needs */
        if (checkpoint(s, o, ro) != DEM2D_OK)
            return DEM2D_ERUN;
        s->what = FORCES_ENERGY | FORCES_ATTRACTIVE;
        if (sim_compute_forces(s, 0.0, 0) != DEM2D_OK || snapshot(s, o) != DEM2D_OK)
            return DEM2D_ERUN;
        return SIM_STOPPED;
    }
    if (first == last && checkpoint(s, o, ro) != DEM2D_OK)
        return DEM2D_ERUN;
    if (!quiet) {
        double wall = seconds() - t0;
        fprintf(stderr,
                "dem2d: %lld steps of %zu particles in %.3f s (%.4g particle-steps/s); "
                "the final log row, snapshot and checkpoint took %.3f s\n",
                last - first, s->p.n, t_steps,
                t_steps > 0 ? (double)(last - first) * (double)s->p.n / t_steps : 0.0, wall - t_steps);
    }
    return DEM2D_OK;
}

void sim_free(struct sim *s)
{
    size_t k;
    materials_free(&s->mt);
    particles_free(&s->p);
    cells_free(&s->cells);
    contacts_free(&s->contacts);
    neighbours_free(&s->nb);
    forces_ws_free(&s->ws);
    walls_free(&s->walls);
    groups_free(s);
    if (s->columns)
        for (k = 0; k < s->n_columns; k++)
            free(s->columns[k]);
    free(s->columns);
    free(s->values);
    if (s->rng)
        gsl_rng_free(s->rng);
    memset(s, 0, sizeof *s);
}

/** @file sim_state.c
 * The run's state described: as named arrays for checkpoints and restores
 * (sim_state, sim_restore), with the legend of names a later run maps
 * materials, groups and walls by, and as the row of the energy log (sim_log). */
#include "dem2d/sim.h"
#include "dem2d/setup.h"

#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

/* the step is saved as a 64-bit integer */
typedef char dem2d_step_is_64_bits[sizeof(long long) == 8 ? 1 : -1];

static const struct state_field clock_fields[] = {
    {"step", STATE_I64, offsetof(struct sim, step)},
    {"time", STATE_F64, offsetof(struct sim, time)},
    {"dt", STATE_F64, offsetof(struct sim, dt)},
    {"dt_critical", STATE_F64, offsetof(struct sim, dt_critical)},
};

/* Everything a step reads; with_particles: also the particles (a restore
 * reads them first, in sim_init) and the legend (names, not state). */
static int describe(struct sim *s, struct state *st, int with_particles)
{
    int err = 0;
    if (with_particles) {
        size_t a = s->legend_len[0], b = s->legend_len[1], c = s->legend_len[2];
        err |= particles_state(&s->p, st);
        err |= state_add(st, "legend", "materials", STATE_U8, s->legend.s, a);
        err |= state_add(st, "legend", "groups", STATE_U8, s->legend.s + a, b);
        err |= state_add(st, "legend", "walls", STATE_U8, s->legend.s + a + b, c);
    }
    err |= state_add_fields(st, "clock", s, clock_fields, sizeof clock_fields / sizeof clock_fields[0]);
    err |= ledger_state(&s->ledger, st);
    err |= neighbours_state(&s->nb, &s->p, st);
    err |= contacts_state(&s->contacts, st);
    err |= walls_state(&s->walls, st);
    err |= probes_state(&s->probes, st);
    err |= growth_state(&s->growth, st);
    return err ? DEM2D_ERUN : DEM2D_OK;
}

int sim_state(struct sim *s, struct state *st)
{
    return describe(s, st, 1);
}

/* The particles of a saved state, checked: a file is not trusted. */
int sim_restore_particles(struct sim *s, const struct state_source *src)
{
    size_t k, n_groups = params_count(s->prm, SECTION_GROUP);
    long long *layers = util_calloc(n_groups ? n_groups : 1, sizeof *layers);
    char why[256];
    int rc = layers ? particles_restore(&s->p, src) : DEM2D_ERUN;
    for (k = 0; k < n_groups && rc == DEM2D_OK; k++)
        layers[k] = ((const struct group_params *)params_nth(s->prm, SECTION_GROUP, k)->data)->layers;
    if (rc == DEM2D_OK && (rc = particles_validate(&s->p, s->mt.n, n_groups, layers, why, sizeof why)) == DEM2D_EINPUT)
        DEM2D_ERROR("the saved particles: %s", why);
    free(layers);
    return rc;
}

int sim_restore(struct sim *s, const struct state_source *saved)
{
    struct state st = {0};
    int rc;
    if ((rc = contacts_restore_size(&s->contacts, saved)) != DEM2D_OK ||
        (rc = neighbours_reserve(&s->nb, s->p.n)) != DEM2D_OK)
        return rc;
    if ((rc = describe(s, &st, 0)) == DEM2D_OK)
        rc = saved->read(saved->ctx, &st);
    state_free(&st);
    if (rc != DEM2D_OK)
        return rc;
    if ((rc = contacts_restored(&s->contacts)) != DEM2D_OK)
        return rc;
    if (!(s->nb.skin > 0 && s->nb.skin < INFINITY)) {
        DEM2D_ERROR("the saved state: neighbours/skin is %g, not a positive length", s->nb.skin);
        return DEM2D_EINPUT;
    }
    growth_set_skin(&s->growth, s->nb.skin);
    {
        /* the rules of the set-up, with the saved skin */
        char why[512];
        int bad = setup_box_problem(params_domain(s->prm), &s->p, &s->mt, s->nb.skin, why, sizeof why);
        if (bad < 0)
            return DEM2D_ERUN;
        if (bad) {
            DEM2D_ERROR("the saved state (neighbours/skin %g m): %s", s->nb.skin, why);
            return DEM2D_EINPUT;
        }
    }
    {
        char why[256];
        if (growth_restored(&s->growth, &s->p, why, sizeof why) != DEM2D_OK) {
            DEM2D_ERROR("the saved state: %s", why);
            return DEM2D_EINPUT;
        }
    }
    return neighbours_restore(&s->nb, &s->p, &s->cells, &s->mt, params_domain(s->prm));
}

/* The names later runs map materials, groups and walls by. */
int sim_legend(struct sim *s)
{
    size_t k, start;
    start = s->legend.len;
    for (k = 0; k < s->mt.n; k++)
        textbuf_printf(&s->legend, "%s%c", s->mt.m[k].name, '\0');
    s->legend_len[0] = s->legend.len - start;
    start = s->legend.len;
    for (k = 0; k < s->probes.n; k++)
        textbuf_printf(&s->legend, "%s%c", s->probes.g[k].name, '\0');
    s->legend_len[1] = s->legend.len - start;
    start = s->legend.len;
    for (k = 0; k < s->walls.n; k++)
        textbuf_printf(&s->legend, "%s%c", s->walls.w[k].name, '\0');
    s->legend_len[2] = s->legend.len - start;
    return s->legend.failed ? DEM2D_ERUN : DEM2D_OK;
}


void sim_log(struct sim *s)
{
    struct ledger_state *now = &s->now;
    size_t n = ledger_n_base();
    integrate_kinetic(&s->p, params_domain(s->prm), &s->kt);
    now->step = (double)s->step;
    now->time = s->time;
    now->kinetic = s->kt.kinetic;
    now->potential = s->ft.mie + s->ft.spring + s->ft.shear + s->kt.gravity;
    now->total = now->kinetic + now->potential;
    now->n_particles = (double)s->p.n;
    now->mie = s->ft.mie;
    now->spring = s->ft.spring;
    now->px = s->kt.px;
    now->py = s->kt.py;
    now->shear = s->ft.shear;
    now->gravity = s->kt.gravity;
    /* constant up to the integrator's error: docs/model.md §7 and §8 */
    now->balance = ledger_balance(&s->ledger, now->total);
    now->dt = s->dt;
    now->neighbour_builds = (double)s->nb.n_builds;
    now->unbalanced_force = integrate_unbalanced(&s->p, params_domain(s->prm), s->ws.n_threads);
    now->contact_force = s->ft.n_contacts ? s->ft.contact_force / (double)s->ft.n_contacts : 0.0;
    {
        /* the pressure tensor over the box, unit thickness (docs/model.md, "Pressure tensor") */
        const struct domain_params *d = params_domain(s->prm);
        double area = (d->xmax - d->xmin) * (d->ymax - d->ymin);
        now->p_xx = (s->kt.kxx + s->ft.virial_xx) / area;
        now->p_yy = (s->kt.kyy + s->ft.virial_yy) / area;
        now->p_xy = (s->kt.kxy + s->ft.virial_xy) / area;
    }
    now->growth_area = growth_area(&s->growth, &s->p);
    now->n_splits = (double)s->growth.n_splits;
    now->n_deleted = (double)s->growth.n_deleted;
    now->mass_grown = s->growth.mass_grown;
    now->mass_split = s->growth.mass_split;
    ledger_values(now, &s->ledger, s->values);
    n += walls_log(&s->walls, s->values + n);
    n += probes_log(&s->probes, s->values + n);
    growth_face_log(&s->growth, s->values + n);
}


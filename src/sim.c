/** @file sim.c
 * Building the system and the step loop. */
#include "dem2d/sim.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "dem2d/setup.h"

static int check_periodic_range(struct sim *s, double range)
{
    const struct domain_params *d = params_domain(s->prm);
    double lx = d->xmax - d->xmin, ly = d->ymax - d->ymin;
    if ((d->periodic_x && 2 * range > lx) || (d->periodic_y && 2 * range > ly)) {
        params_error(s->prm, s->prm->path, 0, "domain", NULL,
                     "a periodic side (%g x %g m) is shorter than twice the largest interaction range %g m "
                     "(cutoff_factor * 2 * largest radius): enlarge the box or lower cutoff_factor",
                     lx, ly, range);
        return DEM2D_EINPUT;
    }
    return DEM2D_OK;
}

int sim_init(struct sim *s, struct params *prm)
{
    size_t i;
    int rc;
    const struct param_section *ps = params_nth(prm, SECTION_PARTICLES, 0);
    const struct particles_params *pp = ps->data;

    memset(s, 0, sizeof *s);
    s->prm = prm;
    if ((rc = materials_init(&s->mt, prm)) != DEM2D_OK)
        return rc;
    if ((rc = particles_init(&s->p, 1024)) != DEM2D_OK)
        return rc;
    s->rng = gsl_rng_alloc(gsl_rng_mt19937);
    if (!s->rng)
        return DEM2D_ERUN;
    gsl_rng_set(s->rng, (unsigned long)params_run(prm)->seed);
    if (pp->file) {
        struct textbuf path = {0};
        textbuf_printf(&path, "%s%s", pp->file[0] == '/' ? "" : prm->base_dir, pp->file);
        if (path.failed)
            return DEM2D_ERUN;
        rc = setup_read_csv(&s->p, &s->mt, params_domain(prm), path.s, prm);
        textbuf_free(&path);
        if (rc != DEM2D_OK)
            return rc;
        particles_update_mass(&s->p, &s->mt, 0);
    }
    for (i = 0; i < params_count(prm, SECTION_BLOCK); i++)
        if ((rc = setup_generate(&s->p, &s->mt, prm, params_nth(prm, SECTION_BLOCK, i), s->rng, prm)) != DEM2D_OK)
            return rc;
    return check_periodic_range(s, forces_range(&s->p, &s->mt));
}

int sim_compute_forces(struct sim *s)
{
    const struct domain_params *d = params_domain(s->prm);
    if (cells_build(&s->cells, &s->p, d, forces_range(&s->p, &s->mt)) != DEM2D_OK)
        return DEM2D_ERUN;
    forces_compute(&s->p, &s->cells, &s->mt, d, &s->ft);
    return DEM2D_OK;
}

static int log_row(struct sim *s, struct output *o)
{
    struct output_log_row r;
    integrate_kinetic(&s->p, &s->kt);
    r.step = s->step;
    r.time = s->time;
    r.kinetic = s->kt.kinetic;
    r.mie = s->ft.mie;
    r.spring = s->ft.spring;
    r.px = s->kt.px;
    r.py = s->kt.py;
    r.n_particles = s->p.n;
    return output_log(o, &r);
}

static int snapshot(struct sim *s, struct output *o)
{
    struct output_frame f;
    f.step = s->step;
    f.time = s->time;
    f.p = &s->p;
    return output_snapshot(o, &f);
}

static double seconds(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int sim_run(struct sim *s, struct output *o, int quiet)
{
    const struct run_params *run = params_run(s->prm);
    const struct output_params *out = params_output(s->prm);
    const struct domain_params *d = params_domain(s->prm);
    long long last = run->steps, report = last >= 10 ? last / 10 : 1;
    double dt = run->dt, t0;

    if (sim_compute_forces(s) != DEM2D_OK || log_row(s, o) != DEM2D_OK || snapshot(s, o) != DEM2D_OK)
        return DEM2D_ERUN;
    if (!quiet)
        fprintf(stderr, "dem2d: %zu particles, %lld steps of %g s, output in %s\n", s->p.n, last, dt, out->dir);
    t0 = seconds();
    while (s->step < last) {
        integrate_kick(&s->p, 0.5 * dt);
        integrate_drift(&s->p, d, dt);
        if (sim_compute_forces(s) != DEM2D_OK)
            return DEM2D_ERUN;
        integrate_kick(&s->p, 0.5 * dt);
        s->step++;
        s->time = (double)s->step * dt;
        if ((s->step % out->log_every == 0 || s->step == last) && log_row(s, o) != DEM2D_OK)
            return DEM2D_ERUN;
        if (((out->snapshot_every > 0 && s->step % out->snapshot_every == 0) || s->step == last) &&
            snapshot(s, o) != DEM2D_OK)
            return DEM2D_ERUN;
        if (!quiet && s->step % report == 0) {
            integrate_kinetic(&s->p, &s->kt);
            fprintf(stderr, "dem2d: step %lld/%lld  kinetic %.6g J  potential %.6g J  total %.10g J\n", s->step,
                    last, s->kt.kinetic, s->ft.mie + s->ft.spring, s->kt.kinetic + s->ft.mie + s->ft.spring);
        }
    }
    if (!quiet) {
        double wall = seconds() - t0;
        fprintf(stderr, "dem2d: %lld steps of %zu particles in %.3f s (%.4g particle-steps/s)\n", last, s->p.n,
                wall, wall > 0 ? (double)last * (double)s->p.n / wall : 0.0);
    }
    return DEM2D_OK;
}

void sim_free(struct sim *s)
{
    materials_free(&s->mt);
    particles_free(&s->p);
    cells_free(&s->cells);
    if (s->rng)
        gsl_rng_free(s->rng);
    memset(s, 0, sizeof *s);
}

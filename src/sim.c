/** @file sim.c
 * The system's prologue (init, restore, prepare), the step, and the run
 * loop with its epilogue (sim.h). */
#include "dem2d/sim.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "dem2d/setup.h"

static double seconds(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* ------------------------------------------------------------ prologue */

/* The optional particle fields this run needs: attractive parts for
 * probes, contact damping and torques for contact laws and walls. */
static unsigned needed_fields(const struct sim *s)
{
    unsigned need = 0;
    size_t a;
    for (a = 0; a < params_count(s->prm, SECTION_GROUP); a++)
        if (((const struct group_params *)params_nth(s->prm, SECTION_GROUP, a)->data)->motion == GROUP_PRESCRIBED)
            need |= PARTICLES_ATTRACTIVE;
    if (s->walls.n > 0)
        need |= PARTICLES_CONTACT;
    for (a = 0; a < s->mt.n * s->mt.n; a++)
        if (s->mt.law[a].kind == PAIR_CONTACT || s->mt.law[a].kind == PAIR_REPULSIVE)
            need |= PARTICLES_CONTACT;
    return need;
}

/* The pair kernels' instruction set: DEM2D_SIMD when set, else [run] simd
 * (auto: the best this processor runs). One that this build lacks or this
 * processor cannot run is an error of the input, never a quiet fallback. */
static int choose_kernels(struct sim *s, struct params *prm)
{
    const struct run_params *run = params_run(prm);
    const char *env = getenv("DEM2D_SIMD");
    const struct kernel_set *k;
    char msg[256];
    if (env && *env) {
        char shown[64]; /* a name with odd bytes is unknown all the same */
        if (!(k = kernels_choose(params_quote(shown, sizeof shown, env), msg, sizeof msg))) {
            params_error(prm, "environment", 0, NULL, NULL, "DEM2D_SIMD: %s", msg);
            return DEM2D_EINPUT;
        }
        s->kernels_why = strcmp(env, "auto") == 0 ? "the best this processor runs (DEM2D_SIMD=auto)"
                                                  : "forced by DEM2D_SIMD";
    } else {
        /* [run] simd's choices: auto, then the sets in the order of enum kernel_isa */
        const char *name = run->simd == RUN_SIMD_AUTO ? "auto" : kernels_isa_name((enum kernel_isa)(run->simd - 1));
        if (!(k = kernels_choose(name, msg, sizeof msg))) {
            params_key_error(prm, params_nth(prm, SECTION_RUN, 0), "simd", "%s", msg);
            return DEM2D_EINPUT;
        }
        s->kernels_why = run->simd == RUN_SIMD_AUTO ? "the best this processor runs" : "forced by [run] simd";
    }
    s->nb.kernels = k;
    return DEM2D_OK;
}

int sim_init(struct sim *s, struct params *prm, const struct state_source *restored)
{
    const struct run_params *run = params_run(prm);
    const char **walls, **probes;
    size_t i;
    double skin;
    int rc;

    memset(s, 0, sizeof *s);
    s->prm = prm;
    if ((rc = materials_init(&s->mt, prm)) != DEM2D_OK || (rc = particles_init(&s->p, 1024)) != DEM2D_OK ||
        (rc = contacts_init(&s->contacts)) != DEM2D_OK || (rc = walls_init(&s->walls, prm)) != DEM2D_OK ||
        (rc = thermostats_init(&s->thermo, prm, &s->mt)) != DEM2D_OK)
        return rc;
    if ((rc = particles_enable(&s->p, needed_fields(s))) != DEM2D_OK)
        return rc;
    rc = restored ? sim_restore_particles(s, restored)
                  : setup_particles(&s->p, &s->contacts, &s->mt, &s->walls, prm, &s->notes);
    if (rc != DEM2D_OK || (rc = probes_init(&s->probes, prm, &s->p, restored != NULL)) != DEM2D_OK ||
        (rc = sim_legend(s)) != DEM2D_OK || (rc = growth_init(&s->growth, prm, &s->mt, &s->p, restored != NULL)) != DEM2D_OK ||
        (!restored && (rc = thermostats_check(&s->thermo, prm, &s->p)) != DEM2D_OK))
        return rc;
    /* a no-growth control's seeds are not heated either: the hydrate's heat is its effect (docs/model.md §15) */
    if (s->growth.on && s->growth.control)
        thermostats_leave_out(&s->thermo, s->growth.material);
    s->resumed = restored != NULL;
    walls = walls_names(&s->walls);
    probes = probes_names(&s->probes);
    rc = walls && probes ? ledger_columns_init(&s->columns, walls, s->walls.n, probes, s->probes.n_prescribed,
                                                             s->growth.on && s->growth.p_cap > 0)
                         : DEM2D_ERUN;
    free((void *)walls);
    free((void *)probes);
    if (rc != DEM2D_OK || !(s->values = util_calloc(s->columns.n, sizeof *s->values)))
        return DEM2D_ERUN;
    s->dt = run->dt;
    s->dt_auto = s->dt == 0.0;
    skin = run->skin;
    if (skin == 0) {
        /* growing disks: the radius of a just-split child, not of a seed
         * however small, and three times the skin, since growth wears the
         * skin away too (docs/model.md §13); a resume restores the skin of
         * the run it goes on */
        double rmin = s->growth.on ? growth_auto_radius(&s->growth, &s->p) : INFINITY;
        for (i = 0; i < s->p.n; i++)
            if (!s->growth.on || s->p.material[i] != s->growth.material)
                rmin = s->p.radius[i] < rmin ? s->p.radius[i] : rmin;
        skin = (s->growth.on ? 0.9 : 0.3) * 2.0 * rmin;
    }
    if ((rc = forces_ws_init(&s->ws, (int)run->threads)) != DEM2D_OK ||
        (rc = neighbours_init(&s->nb, skin, s->ws.n_threads)) != DEM2D_OK || (rc = choose_kernels(s, prm)) != DEM2D_OK)
        return rc;
    growth_set_skin(&s->growth, skin);
    growth_set_threads(&s->growth, s->ws.n_threads);
    /* a restore checks the range with the skin it restores (sim_restore) */
    return restored ? DEM2D_OK : setup_check_range(prm, &s->p, &s->mt, s->nb.skin);
}

/* ------------------------------------------------------------ the step */

/* Compact the particles killed since the last evaluation; their contacts'
 * shear energy leaves with them (their kinetic energy was booked when they
 * were killed). */
static int remove_dead(struct sim *s)
{
    int64_t *ids;
    size_t n;
    if (particles_compact(&s->p, &ids, &n) != DEM2D_OK)
        return DEM2D_ERUN;
    s->ledger.removed += contacts_forget(&s->contacts, ids, n);
    free(ids);
    return DEM2D_OK;
}

/* Growth raises the interaction range and the particle count as it goes:
 * the periodic-box rules of the set-up (setup_check_range) are checked
 * again at every list build. */
static int check_range(const struct sim *s)
{
    char why[512];
    int rc = setup_box_problem(params_domain(s->prm), &s->p, &s->mt, s->nb.skin, why, sizeof why);
    if (rc < 0)
        return DEM2D_ERUN;
    if (rc > 0) {
        DEM2D_ERROR("step %lld: growth: %s (or lower max_radius or target_area)", s->step, why);
        return DEM2D_ERUN;
    }
    return DEM2D_OK;
}

/* A list build: the dead compacted away first, and the range rule checked
 * when growth may have raised the range. Also right after a step that
 * added or removed particles (splits, decay), so that the snapshot, the
 * log row and the checkpoint of the step hold only live particles and
 * lists that match them, as a resume rebuilds them. */
static int refresh_lists(struct sim *s)
{
    if (s->p.n_dead && remove_dead(s) != DEM2D_OK)
        return DEM2D_ERUN;
    if (s->growth.on && check_range(s) != DEM2D_OK)
        return DEM2D_ERUN;
    return neighbours_build(&s->nb, &s->p, &s->cells, &s->mt, params_domain(s->prm));
}

int sim_compute_forces(struct sim *s, double dt_shear, int force_rebuild, unsigned what)
{
    const struct domain_params *d = params_domain(s->prm);
    double t0 = seconds(), t1;
    /* killed particles changed the store's version: the lists are stale then */
    if ((force_rebuild || neighbours_stale(&s->nb, &s->p)) && refresh_lists(s) != DEM2D_OK)
        return DEM2D_ERUN;
    t1 = seconds();
    s->timing.lists += t1 - t0;
    if (contacts_begin(&s->contacts) != DEM2D_OK)
        return DEM2D_ERUN;
    forces_clear(&s->p, what);
    if (forces_compute(&s->p, &s->nb, &s->mt, d, &s->contacts, dt_shear, what, &s->ws, &s->ft) != DEM2D_OK ||
        walls_forces(&s->walls, &s->p, &s->mt, &s->contacts, dt_shear, &s->ft) != DEM2D_OK)
        return DEM2D_ERUN;
    s->timing.forces += seconds() - t1;
    /* a contact that opened with shear force left loses its spring energy */
    s->ft.slip += contacts_end(&s->contacts);
    s->ledger.dissipated_slip += s->ft.slip;
    probes_measure(&s->probes, &s->p);
    return DEM2D_OK;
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

int sim_step(struct sim *s, unsigned what)
{
    const struct domain_params *d = params_domain(s->prm);
    const struct run_params *run = params_run(s->prm);
    double dt = s->dt, work;
    struct growth_energy ge;
    int rebuild = run->rebuild_every > 0 && (s->step + 1) % run->rebuild_every == 0;
    double t0;

    walls_begin_step(&s->walls);
    probes_begin_step(&s->probes, &s->p, s->step);
    t0 = seconds();
    integrate_kick(&s->p, &s->mt, d, 0.5 * dt, &s->ledger, s->ws.n_threads, plain_kick(s));
    integrate_drift(&s->p, dt, s->ws.n_threads);
    walls_drift(&s->walls, dt);
    s->timing.integrate += seconds() - t0;
    if (sim_compute_forces(s, dt, rebuild, what) != DEM2D_OK)
        return DEM2D_ERUN;
    /* the first forces at the radii of the last step's growth: its pair energy joins the ledger now */
    s->ledger.work_growth += growth_take_pending(&s->growth);
    t0 = seconds();
    integrate_kick(&s->p, &s->mt, d, 0.5 * dt, &s->ledger, s->ws.n_threads, plain_kick(s));
    s->timing.integrate += seconds() - t0;
    s->ledger.work_walls += walls_add_work(&s->walls, dt);
    s->ledger.work_probes += probes_add_work(&s->probes, dt);
    if (thermostats_apply(&s->thermo, &s->p, s->step, dt, &work) != DEM2D_OK)
        return DEM2D_ERUN;
    s->ledger.work_thermostat += work;
    if (growth_apply(&s->growth, &s->p, &s->mt, d, &s->walls, &s->nb, s->step, dt, &ge) != DEM2D_OK)
        return DEM2D_ERUN;
    s->ledger.kinetic_growth += ge.kinetic;
    s->ledger.removed += ge.removed;
    s->ledger.work_growth += ge.work;
    s->step++;
    s->time += dt;
    if (what & FORCES_STIFFNESS)
        s->dt_critical = integrate_critical_dt(&s->p, &s->mt, run->dt_safety);
    if (s->dt_auto && s->dt_critical > 0) {
        /* shrink at once; grow by at most 5 % a step (as YADE) */
        if (s->dt_critical < s->dt)
            s->dt = s->dt_critical;
        else if (s->dt_critical > 1.05 * s->dt)
            s->dt *= 1.05;
    }
    walls_set_velocity(&s->walls, s->dt, s->step);
    return probes_record(&s->probes, s->step, s->time);
}

/* A blow-up (forces_check) stops the run; at step 0 (errs) it is a problem
 * of the input. */
static int check_blowup(const struct sim *s, struct params *errs)
{
    char msg[1024];
    if (!forces_check(&s->p, &s->ft, &s->mt, s->dt, s->ws.n_threads, msg, sizeof msg))
        return DEM2D_OK;
    if (errs) {
        params_error(errs, errs->path, 0, NULL, NULL, "the initial state: %s", msg);
        return DEM2D_EINPUT;
    }
    DEM2D_ERROR("blow-up at step %lld: %s", s->step, msg);
    return DEM2D_ERUN;
}

int sim_prepare(struct sim *s, int quiet)
{
    const struct run_params *run = params_run(s->prm);
    int rc;
    if (sim_compute_forces(s, 0.0, 1, FORCES_ENERGY | FORCES_STIFFNESS | FORCES_ATTRACTIVE) != DEM2D_OK)
        return DEM2D_ERUN;
    if ((rc = check_blowup(s, s->prm)) != DEM2D_OK)
        return rc;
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
    walls_set_velocity(&s->walls, s->dt, s->step);
    return probes_record(&s->probes, s->step, s->time);
}

/* ---------------------------------------------------------- the output */

static int log_row(struct sim *s, struct output *o)
{
    struct output_log_row r;
    double t0 = seconds();
    int rc;
    sim_log(s);
    r.step = s->step;
    r.values = s->values;
    rc = output_log(o, &r);
    s->timing.output += seconds() - t0;
    s->timing.log_rows += rc == DEM2D_OK;
    return rc;
}

static int write_layers(void *o, const struct output_layers *rows)
{
    return output_layers(o, rows);
}

/* Snapshots list the particles by id, whatever their order in memory, with
 * positions wrapped into the box: writing changes nothing in the state, so
 * a run does not depend on when it writes. */
static int snapshot(struct sim *s, struct output *o)
{
    const struct domain_params *d = params_domain(s->prm);
    struct output_frame f;
    size_t *order;
    double t0 = seconds();
    int rc;
    if (probes_flush(&s->probes, write_layers, o) != DEM2D_OK || !(order = util_calloc(s->p.n, sizeof *order)))
        return DEM2D_ERUN;
    f.xmin = d->xmin;
    f.xmax = d->xmax;
    f.ymin = d->ymin;
    f.ymax = d->ymax;
    f.wrap_x = d->periodic_x;
    f.wrap_y = d->periodic_y;
    f.gravity_x = d->gravity_x;
    f.gravity_y = d->gravity_y;
    f.step = s->step;
    f.time = s->time;
    f.p = &s->p;
    f.order = order;
    rc = particles_order_by_id(&s->p, order) == DEM2D_OK ? output_snapshot(o, &f) : DEM2D_ERUN;
    free(order);
    s->timing.output += seconds() - t0;
    s->timing.snapshots += rc == DEM2D_OK;
    return rc;
}

/* A checkpoint of the present state; the layered-probe rows recorded so
 * far are written first, so that the checkpoint owes nothing to memory. */
static int checkpoint(struct sim *s, struct output *o, const struct sim_run_options *ro)
{
    double t0 = seconds();
    int rc;
    if (probes_flush(&s->probes, write_layers, o) != DEM2D_OK)
        return DEM2D_ERUN;
    rc = ro->save ? ro->save(s, ro->save_ctx) : DEM2D_OK;
    s->timing.output += seconds() - t0;
    s->timing.checkpoints += rc == DEM2D_OK && ro->save;
    return rc;
}

/* [run] stop_ratio: the mean unbalanced force against the mean contact force now. */
static int settled(struct sim *s, double ratio)
{
    double unbalanced, contact = s->ft.n_contacts ? s->ft.contact_force / (double)s->ft.n_contacts : 0.0;
    if (!(ratio > 0) || !(contact > 0))
        return 0;
    unbalanced = integrate_unbalanced(&s->p, params_domain(s->prm), s->ws.n_threads);
    return unbalanced < ratio * contact;
}

/* h:mm:ss of a duration in seconds, into buf. */
static const char *clock_text(double t, char *buf, size_t size)
{
    long long u = t > 0 && t < 1e12 ? (long long)(t + 0.5) : 0;
    snprintf(buf, size, "%lld:%02lld:%02lld", u / 3600, u / 60 % 60, u % 60);
    return buf;
}

/* One progress record: percent, step rates, particles, elapsed and left
 * (the steps to go at the mean rate so far), the last logged energy. On a
 * terminal it rewrites one line (\r); elsewhere it is a line of its own. */
static void progress(FILE *f, int tty, long long step, long long first, long long last, double wall, double work,
                     size_t n, double energy, long long step_logged)
{
    char el[32], left[32];
    double done = (double)(step - first), rate = wall > 0 ? done / wall : 0.0;
    double frac = last > first ? done / (double)(last - first) : 1.0;
    fprintf(f, "%sdem2d: step %lld/%lld %5.1f %%  %.4g steps/s  %.4g particle-steps/s  %zu particles  "
            "elapsed %s  left %s  total energy %.10g J (step %lld)%s",
            tty ? "\r" : "", step, last, 100.0 * frac, rate, wall > 0 ? work / wall : 0.0, n,
            clock_text(wall, el, sizeof el),
            rate > 0 ? clock_text((double)(last - step) / rate, left, sizeof left) : "?",
            energy, step_logged, tty ? "\033[K" : "\n");
    fflush(f);
}

static int run_loop(struct sim *s, struct output *o, const struct sim_run_options *ro)
{
    const struct run_params *run = params_run(s->prm);
    const struct output_params *out = params_output(s->prm);
    long long last = run->steps, first = s->step, step_logged = s->step;
    /* s->timing (zeroed by sim_run): loop, the step loop's time (none without a step);
     * particle_steps, the count of each step summed (growth and decay change it) */
    struct sim_timings *tm = &s->timing;
    double t0, e_logged = 0;
    /* progress: on a terminal a line rewritten at most 5 times a second; elsewhere (a batch log, a
     * pipe) a record per log row of energy.csv, so [output] log_every sets how often */
    int tty = !ro->quiet && isatty(fileno(stderr));
    int stopping = 0;           /* a stop arrived: this step is the last */
    double t_report = 0;

    if (!s->resumed && (log_row(s, o) != DEM2D_OK || snapshot(s, o) != DEM2D_OK))
        return DEM2D_ERUN;
    e_logged = s->now.total;
    if (!ro->quiet)
        fprintf(stderr, "dem2d: kernels %s (%s): %s\n", s->nb.kernels->name, s->nb.kernels->detail, s->kernels_why);
    if (!ro->quiet)
        fprintf(stderr, "dem2d: %zu particles, %s step %lld to %lld, dt %g s, output in %s\n", s->p.n,
                s->resumed ? "resuming at" : "from", s->step, last, s->dt, out->dir);
    t0 = seconds();
    while (s->step < last) {
        long long next = s->step + 1;
        /* which steps compute energies depends on the configuration only
         * (not on progress reports); computing them changes no bit of the
         * trajectory, so the step after a stop computes them too */
        int logged = next % out->log_every == 0 || next == last ||
                     (out->snapshot_every > 0 && next % out->snapshot_every == 0);
        int snap_due, ckpt_due, stop_here;
        /* a signal: one more step, with its energies, then its snapshot and checkpoint, which are then those an
         * uninterrupted run would write at that step (forces, contact damping and growth as they were in it) */
        if (!stopping && ((ro->stop && *ro->stop) || (ro->stop_after >= 0 && s->step >= ro->stop_after)))
            stopping = 1;
        tm->particle_steps += (double)s->p.n;
        if (sim_step(s, (logged || stopping ? FORCES_ENERGY : 0u) | (s->dt_auto ? FORCES_STIFFNESS : 0u) |
                            (s->probes.n_prescribed ? FORCES_ATTRACTIVE : 0u)) != DEM2D_OK)
            return DEM2D_ERUN;
        /* the dead go first, so that no snapshot holds them (the blow-up check names disks by id); the lists
         * are built after the check, which catches positions no list could bin */
        if (s->p.n_dead && remove_dead(s) != DEM2D_OK)
            return DEM2D_ERUN;
        if (check_blowup(s, NULL) != DEM2D_OK) {
            if (snapshot(s, o) == DEM2D_OK)
                DEM2D_ERROR("the state at step %lld is in snapshot snap_%010lld.h5 for inspection", s->step,
                            s->step);
            return DEM2D_ERUN;
        }
        if (s->p.version != s->nb.version && refresh_lists(s) != DEM2D_OK)
            return DEM2D_ERUN;
        if (s->step < last && settled(s, run->stop_ratio)) {
            /* the run ends here, or at the next step when this one computed
             * no energies: the last step's row, snapshot and checkpoint are
             * then of a step like any other (recomputing the forces would
             * change the contact damping, which used the half step's velocity) */
            last = logged ? s->step : s->step + 1;
            if (!ro->quiet)
                fprintf(stderr, "dem2d: step %lld: the mean unbalanced force is below [run] stop_ratio = %g of the "
                        "mean contact force; the run ends %s\n", s->step, run->stop_ratio,
                        logged ? "here" : "at the next step, with its energies");
        }
        /* the step loop's time ends here, before the end-of-run log row,
         * snapshot and checkpoint (as LAMMPS's loop time ends before what
         * follows `run`); those are timed apart */
        if (s->step == last)
            tm->loop = seconds() - t0;
        if (s->step % out->log_every == 0 || s->step == last) {
            if (log_row(s, o) != DEM2D_OK)
                return DEM2D_ERUN;
            e_logged = s->now.total;
            step_logged = s->step;
        }
        stop_here = stopping && s->step < last;
        snap_due = (out->snapshot_every > 0 && s->step % out->snapshot_every == 0) || s->step == last;
        ckpt_due = (out->checkpoint_every > 0 && s->step % out->checkpoint_every == 0) || s->step == last;
        if ((snap_due || stop_here) && snapshot(s, o) != DEM2D_OK)
            return DEM2D_ERUN;
        if ((ckpt_due || stop_here) && checkpoint(s, o, ro) != DEM2D_OK)
            return DEM2D_ERUN;
        if (stop_here) {
            tm->loop = seconds() - t0;
            if (tty)
                fputc('\n', stderr);
            return SIM_STOPPED;
        }
        if (!ro->quiet) {
            double wall = seconds() - t0;
            int due = tty ? wall - t_report >= 0.2 || s->step == last : step_logged == s->step;
            if (due) {
                progress(stderr, tty, s->step, first, last, wall, tm->particle_steps, s->p.n, e_logged, step_logged);
                t_report = wall;
            }
        }
    }
    if (first == last && checkpoint(s, o, ro) != DEM2D_OK)
        return DEM2D_ERUN;
    if (tty)
        fputc('\n', stderr);
    tm->end_writes = seconds() - t0 - tm->loop;
    return DEM2D_OK;
}

void sim_timing_start(struct sim *s)
{
    memset(&s->timing, 0, sizeof s->timing);
    s->timing.first_step = s->step;
    s->timing.first_particles = s->p.n;
}

int sim_run(struct sim *s, struct output *o, const struct sim_run_options *ro)
{
    double t0 = seconds();
    int64_t builds = s->nb.n_builds;
    int rc;
    sim_timing_start(s);
    rc = run_loop(s, o, ro);
    s->timing.total = seconds() - t0;
    s->timing.steps = s->step - s->timing.first_step;
    s->timing.builds = s->nb.n_builds - builds;
    if (s->timing.loop == 0 && s->timing.steps > 0) /* stopped before its last step */
        s->timing.loop = s->timing.total;
    return rc;
}

void sim_free(struct sim *s)
{
    materials_free(&s->mt);
    particles_free(&s->p);
    cells_free(&s->cells);
    contacts_free(&s->contacts);
    neighbours_free(&s->nb);
    forces_ws_free(&s->ws);
    walls_free(&s->walls);
    probes_free(&s->probes);
    thermostats_free(&s->thermo);
    growth_free(&s->growth);
    ledger_columns_free(&s->columns);
    free(s->values);
    textbuf_free(&s->legend);
    textbuf_free(&s->notes);
    memset(s, 0, sizeof *s);
}

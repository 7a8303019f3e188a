/** @file main.c
 * dem2d CONFIG.ini [-o DIR] [--set SECTION.KEY=VALUE ...] [--check] [--force] [--quiet]
 * dem2d --resume DIR [CONFIG.ini] [--set ...] [--quiet]
 * Prologue (arguments, configuration, system), loop (sim_run), epilogue.
 * Exit status: 0 success, 1 failure while running, 2 bad usage or input,
 * 128 + the signal after a clean stop on SIGINT (130) or SIGTERM (143). */
#include <errno.h>
#include <limits.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#ifdef __GLIBC__
#include <malloc.h>
#endif

#include "dem2d/checkpoint.h"
#include "dem2d/h5util.h"
#include "dem2d/output.h"
#include "dem2d/params.h"
#include "dem2d/sim.h"
#include "dem2d/summary.h"
#include "dem2d_version.h"

static const char usage[] =
    "usage: dem2d CONFIG.ini [-o DIR] [--set SECTION.KEY=VALUE ...] [--check] [--force] [--quiet]\n"
    "       dem2d --resume DIR [CONFIG.ini] [--set SECTION.KEY=VALUE ...] [--quiet]\n"
    "       dem2d --help | --version | --reference | --doc-config | --doc-columns\n"
    "\n"
    "  -o DIR         write results to DIR (overrides [output] dir)\n"
    "  --set S.K=V    override key K of section S, e.g. --set run.steps=1000,\n"
    "                 --set material.fluid.gamma=0.039 (repeatable, checked like the file)\n"
    "  --check        validate, print the resolved configuration with units, and exit\n"
    "  --force        replace the results in an existing output directory\n"
    "  --quiet        print nothing but errors\n"
    "  --resume DIR   go on from the newest checkpoint in DIR to [run] steps, appending to its\n"
    "                 results; the configuration is DIR/config.ini (or CONFIG.ini) and may differ\n"
    "                 only in run.steps, run.threads, the output intervals and input file paths\n"
    "  --reference    print every section and key with its default (configs/reference.ini)\n"
    "  --doc-config   print the same as Markdown (docs/config.md)\n"
    "  --doc-columns  print the columns of energy.csv as Markdown (docs/output.md)\n"
    "\n"
    "Exit status: 0 success, 1 failure while running, 2 bad usage or bad input,\n"
    "130 / 143 stopped by SIGINT / SIGTERM after writing a checkpoint.\n";

struct options {
    const char *config, *dir, *resume;
    char **sets;
    size_t n_sets;
    int check, force, quiet;
};

static int parse_args(int argc, char **argv, struct options *opt)
{
    int i;
    memset(opt, 0, sizeof *opt);
    opt->sets = calloc((size_t)argc, sizeof *opt->sets);
    if (!opt->sets)
        return DEM2D_ERUN;
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            fputs(usage, stdout);
            exit(0);
        } else if (strcmp(a, "--version") == 0) {
            printf("dem2d %s\n", DEM2D_VERSION);
            exit(0);
        } else if (strcmp(a, "--reference") == 0) {
            params_write_reference(stdout);
            exit(0);
        } else if (strcmp(a, "--doc-config") == 0) {
            params_write_markdown(stdout);
            exit(0);
        } else if (strcmp(a, "--doc-columns") == 0) {
            ledger_write_markdown(stdout);
            exit(0);
        } else if (strcmp(a, "-o") == 0 || strcmp(a, "--set") == 0 || strcmp(a, "--resume") == 0) {
            if (i + 1 >= argc) {
                fprintf(stderr, "dem2d: error: %s needs a value\n%s", a, usage);
                return DEM2D_EINPUT;
            }
            if (a[1] == 'o')
                opt->dir = argv[++i];
            else if (a[2] == 'r')
                opt->resume = argv[++i];
            else
                opt->sets[opt->n_sets++] = argv[++i];
        } else if (strncmp(a, "--set=", 6) == 0)
            opt->sets[opt->n_sets++] = argv[i] + 6;
        else if (strcmp(a, "--check") == 0)
            opt->check = 1;
        else if (strcmp(a, "--force") == 0)
            opt->force = 1;
        else if (strcmp(a, "--quiet") == 0)
            opt->quiet = 1;
        else if (a[0] == '-' && a[1] != '\0') {
            fprintf(stderr, "dem2d: error: unknown option %s\n%s", a, usage);
            return DEM2D_EINPUT;
        } else if (opt->config) {
            fprintf(stderr, "dem2d: error: more than one configuration file (%s, %s)\n%s", opt->config, a, usage);
            return DEM2D_EINPUT;
        } else
            opt->config = a;
    }
    if (opt->resume && (opt->dir || opt->force || opt->check)) {
        fprintf(stderr, "dem2d: error: --resume DIR writes into DIR; it takes neither -o, --force nor --check\n%s",
                usage);
        return DEM2D_EINPUT;
    }
    if (!opt->config && !opt->resume) {
        fprintf(stderr, "dem2d: error: no configuration file given\n%s", usage);
        return DEM2D_EINPUT;
    }
    return DEM2D_OK;
}

/* The one piece of global state: a signal handler can only set a flag. */
static volatile sig_atomic_t stop_signal = 0;

static void on_signal(int sig)
{
    stop_signal = sig;
}

static int install_signals(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART;
    if (sigaction(SIGINT, &sa, NULL) != 0 || sigaction(SIGTERM, &sa, NULL) != 0)
        return DEM2D_ERUN;
    /* past a file-size limit, writes fail (EFBIG) and are reported like a full disk */
    signal(SIGXFSZ, SIG_IGN);
    return DEM2D_OK;
}

/* --resume: the configuration must match the checkpoint's but for the keys
 * marked safe (run length, threads, output intervals, input file paths). */
static int check_resume_config(const struct checkpoint *ck, const struct params *prm, const char *ini, int quiet)
{
    struct textbuf safe = {0}, unsafe = {0};
    int rc = params_resume_diff(ck->config, ini, &safe, &unsafe);
    if (rc == DEM2D_OK && unsafe.len) {
        DEM2D_ERROR("%s: cannot resume: the configuration differs from the checkpoint's in\n%s"
                    "(only run.steps, run.threads, output.dir, the output intervals and the input files' paths may change)",
                    ck->path, unsafe.s);
        rc = DEM2D_EINPUT;
    } else if (rc == DEM2D_OK && safe.len && !quiet)
        fprintf(stderr, "dem2d: resuming with changed settings:\n%s", safe.s);
    if (rc == DEM2D_OK && params_run(prm)->steps < ck->step) {
        DEM2D_ERROR("%s: [run] steps = %lld is before the checkpoint's step %lld", ck->path,
                    params_run(prm)->steps, ck->step);
        rc = DEM2D_EINPUT;
    }
    textbuf_free(&safe);
    textbuf_free(&unsafe);
    return rc;
}

static int finish(int rc, struct options *opt, struct params *p, struct sim *s, struct output *o,
                  struct textbuf *ini, struct output_lock *lock)
{
    if (p->errors.len)
        fputs(p->errors.s, stderr);
    if (rc == DEM2D_EINPUT && p->n_errors + p->n_hidden) {
        size_t n = p->n_errors + p->n_hidden;
        char hidden[64] = "";
        if (p->n_hidden)
            snprintf(hidden, sizeof hidden, " (%zu not shown)", p->n_hidden);
        fprintf(stderr, "dem2d: %zu error%s in the input%s; nothing was run\n", n, n == 1 ? "" : "s", hidden);
    }
    if (output_close(o) != DEM2D_OK && rc == DEM2D_OK)
        rc = DEM2D_ERUN;
    sim_free(s);
    params_free(p);
    textbuf_free(ini);
    free(opt->sets);
    output_unlock(lock);
    return rc;
}

/* Large arrays in pages of their own, returned to the system when freed.
 * glibc otherwise raises its mmap threshold after the first such free, and
 * the neighbour lists (two arrays per band, growing at the first builds)
 * then take recycled heap memory whose unused capacity is resident
 * (bench/README.md, 2026-12-16 evening). */
static void memory_setup(void)
{
#ifdef __GLIBC__
    mallopt(M_MMAP_THRESHOLD, 128 * 1024);
#endif
}

/* Where and under which configuration sim_run's checkpoints go, and the
 * output whose log they must not get ahead of. */
struct saver {
    const char *dir, *config;
    struct output *out;
};

/* The step of the last log row before a checkpoint, saved with it: a
 * resume checks that energy.csv reaches it. */
#define LOG_STEP_ITEM "output/log_step"

static int save_checkpoint(struct sim *s, void *ctx)
{
    const struct saver *sv = ctx;
    struct state st = {0};
    long long log_step = -1;
    /* the log on disk first, so that no checkpoint is ahead of it */
    int rc = output_sync(sv->out, &log_step);
    if (rc == DEM2D_OK)
        rc = sim_state(s, &st);
    if (rc == DEM2D_OK)
        rc = state_add(&st, NULL, LOG_STEP_ITEM, STATE_I64, &log_step, 1);
    if (rc == DEM2D_OK)
        rc = checkpoint_write(&st, sv->dir, s->step, sv->config);
    state_free(&st);
    return rc;
}

/* --resume: the newest intact checkpoint that the log on disk reaches
 * (after a power loss the log may end before the newest one's rows; the
 * one before it then resumes without a gap in the log). */
static int open_resumable(struct checkpoint *ck, const char *dir, long long *log_step)
{
    long long below = LLONG_MAX;
    for (;;) {
        struct state_source src;
        struct output_log_scan sc;
        int64_t v = -1;
        int rc = checkpoint_open_below(ck, dir, below);
        if (rc != DEM2D_OK) {
            if (rc == DEM2D_EINPUT && below == LLONG_MAX)
                DEM2D_ERROR("%s/checkpoints: no complete checkpoint to resume from (the run writes them every "
                            "[output] checkpoint_every steps and at its end)",
                            dir);
            else if (rc == DEM2D_EINPUT)
                DEM2D_ERROR("%s: no checkpoint left that energy.csv reaches; not resuming", dir);
            return rc;
        }
        src = checkpoint_source(ck);
        ck->quiet = 1;
        if (state_read_i64(&src, LOG_STEP_ITEM, &v) != DEM2D_OK) {
            DEM2D_ERROR("%s: %s", ck->path, ck->why);
            return DEM2D_EINPUT;
        }
        ck->quiet = 0;
        if ((rc = output_log_scan(dir, NULL, ck->step, &sc)) != DEM2D_OK)
            return rc;
        if (sc.last_step >= v) {
            *log_step = v;
            return DEM2D_OK;
        }
        DEM2D_WARN("%s: energy.csv ends at step %lld, before step %lld that the run had logged when it wrote "
                   "this checkpoint (the log cut back by a power loss?); trying the checkpoint before it",
                   ck->path, sc.last_step, (long long)v);
        below = ck->step;
        checkpoint_close(ck);
    }
}

/* Before the resume reads anything: DIR is a run's directory, and no
 * other process writes it. */
static int lock_resume(struct output_lock *lock, const char *dir)
{
    struct stat st;
    if (stat(dir, &st) != 0 || !S_ISDIR(st.st_mode)) {
        DEM2D_ERROR("%s: %s; --resume takes the directory of a run", dir,
                    errno == ENOENT ? "no such directory" : "not a directory");
        return DEM2D_EINPUT;
    }
    return output_lock(lock, dir);
}

int main(int argc, char **argv)
{
    struct options opt;
    struct params prm;
    struct sim sim;
    struct output out;
    struct output_run run;
    struct textbuf ini = {0}, stored = {0};
    struct checkpoint ck;
    struct state_source src;
    struct sim_run_options ro;
    struct saver saver;
    struct output_lock lock = {-1};
    const char **groups = NULL;
    long long log_step = -1;
    size_t k;
    int rc;

    memory_setup();
    h5util_init();
    /* a reader of stderr that goes away (| head) must not kill the run:
     * writes to the pipe fail instead, and progress lines are not checked */
    signal(SIGPIPE, SIG_IGN);
    memset(&prm, 0, sizeof prm);
    memset(&sim, 0, sizeof sim);
    memset(&out, 0, sizeof out);
    memset(&ck, 0, sizeof ck);
    ck.h = -1;
    if ((rc = parse_args(argc, argv, &opt)) != DEM2D_OK) {
        free(opt.sets);
        return rc;
    }
    if (opt.resume) {
        if ((rc = lock_resume(&lock, opt.resume)) != DEM2D_OK ||
            (rc = open_resumable(&ck, opt.resume, &log_step)) != DEM2D_OK) {
            checkpoint_close(&ck);
            output_unlock(&lock);
            free(opt.sets);
            return rc;
        }
        if (!opt.config)
            textbuf_printf(&stored, "%s/config.ini", opt.resume);
        opt.dir = opt.resume;
    }
    rc = params_load(&prm, opt.config ? opt.config : stored.s, opt.sets, opt.n_sets);
    if (rc == DEM2D_OK && opt.dir)
        rc = params_set_output_dir(&prm, opt.dir);
    if (rc == DEM2D_OK)
        rc = params_write_ini(&prm, &ini);
    if (rc == DEM2D_OK && opt.resume)
        rc = check_resume_config(&ck, &prm, ini.s, opt.quiet);
    textbuf_free(&stored);
    /* Everything is checked, particles and the initial forces included,
     * before anything is written; --check goes exactly this far. */
    if (rc == DEM2D_OK && opt.resume) {
        src = checkpoint_source(&ck);
        if ((rc = sim_init(&sim, &prm, &src)) == DEM2D_OK)
            rc = sim_restore(&sim, &src);
    } else if (rc == DEM2D_OK && (rc = sim_init(&sim, &prm, NULL)) == DEM2D_OK) {
        /* what the set-up reached (an expand block's packing), --check included */
        if (!opt.quiet && sim.notes.len)
            fputs(sim.notes.s, stderr);
        rc = sim_prepare(&sim, opt.quiet || opt.check);
    }
    /* a new run's directory: refused if it holds results (without
     * --force) or another run writes there, then locked and cleared */
    if (rc == DEM2D_OK && !opt.resume && output_in_use(params_output(&prm)->dir))
        rc = DEM2D_EINPUT;
    if (rc == DEM2D_OK && !opt.resume)
        rc = output_check_dir(params_output(&prm)->dir, opt.force, 0);
    if (rc == DEM2D_OK && !opt.resume && !opt.check && (rc = output_lock(&lock, params_output(&prm)->dir)) == DEM2D_OK)
        rc = output_check_dir(params_output(&prm)->dir, opt.force, 1);
    if (rc == DEM2D_OK && opt.check)
        fputs(ini.s, stdout);
    if (rc == DEM2D_OK && !opt.check && install_signals() != DEM2D_OK)
        rc = DEM2D_ERUN;
    if (rc != DEM2D_OK || opt.check) {
        checkpoint_close(&ck);
        return finish(rc, &opt, &prm, &sim, &out, &ini, &lock);
    }
    if (!(groups = util_calloc(sim.probes.n, sizeof *groups))) {
        checkpoint_close(&ck);
        return finish(DEM2D_ERUN, &opt, &prm, &sim, &out, &ini, &lock);
    }
    for (k = 0; k < sim.probes.n; k++)
        groups[k] = sim.probes.g[k].name;
    memset(&run, 0, sizeof run);
    run.dir = params_output(&prm)->dir;
    run.config_text = ini.s;
    run.seed = params_run(&prm)->seed;
    run.kernels = sim.nb.kernels->name;
    run.formats = params_output(&prm)->format;
    run.mt = &sim.mt;
    run.group_names = groups;
    run.n_groups = sim.probes.n;
    run.columns = (const char *const *)sim.columns.name;
    run.units = sim.columns.unit;
    run.roles = sim.columns.role;
    run.meanings = sim.columns.meaning;
    run.n_columns = sim.columns.n;
    run.resume_step = opt.resume ? ck.step : -1;
    run.resume_log_step = log_step;
    rc = output_open(&out, &run);
    checkpoint_close(&ck);
    if (rc == DEM2D_EINPUT) { /* the resume's files are not resumable (found by the checks, before any change) */
        free((void *)groups);
        return finish(rc, &opt, &prm, &sim, &out, &ini, &lock);
    }
    saver.dir = params_output(&prm)->dir;
    saver.config = ini.s;
    saver.out = &out;
    ro.quiet = opt.quiet;
    ro.stop = &stop_signal;
    ro.save = save_checkpoint;
    ro.save_ctx = &saver;
    if (rc == DEM2D_OK) {
        struct summary_info si;
        rc = sim_run(&sim, &out, &ro);
        memset(&si, 0, sizeof si);
        si.dir = params_output(&prm)->dir;
        si.config_text = ini.s;
        si.version = DEM2D_VERSION;
        si.kernels = sim.nb.kernels->name;
        si.status = rc == DEM2D_OK ? "complete" : rc == SIM_STOPPED ? "stopped" : "failed";
        si.seed = params_run(&prm)->seed;
        si.resume_step = run.resume_step;
        si.threads = sim.ws.n_threads;
        si.formats = params_output(&prm)->format;
        /* last of all: a summary says the run's files are all there */
        if (summary_write(&sim, &si) != DEM2D_OK && rc == DEM2D_OK)
            rc = DEM2D_ERUN;
        if (rc == DEM2D_OK && !opt.quiet)
            summary_print(&sim, &si, stderr);
    }
    if (rc == SIM_STOPPED) {
        int sig = stop_signal;
        fprintf(stderr,
                "dem2d: stopped by %s at step %lld after writing a checkpoint and a snapshot; go on with\n"
                "  dem2d --resume %s\n",
                sig == SIGINT ? "SIGINT" : "SIGTERM", sim.step, params_output(&prm)->dir);
        finish(DEM2D_OK, &opt, &prm, &sim, &out, &ini, &lock);
        free((void *)groups);
        return 128 + sig;
    }
    if (rc != DEM2D_OK)
        DEM2D_ERROR("the run stopped at step %lld; snapshots and log rows written before it are complete",
                    sim.step);
    rc = finish(rc, &opt, &prm, &sim, &out, &ini, &lock);
    free((void *)groups);
    return rc;
}

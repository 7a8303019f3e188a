/** @file main.c
 * dem2d CONFIG.ini [-o DIR] [--set SECTION.KEY=VALUE ...] [--check] [--force] [--quiet]
 * Prologue (arguments, configuration, system), loop (sim_run), epilogue.
 * Exit status: 0 success, 1 failure while running, 2 bad usage or input. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dem2d/output.h"
#include "dem2d/params.h"
#include "dem2d/sim.h"
#include "dem2d_version.h"

static const char usage[] =
    "usage: dem2d CONFIG.ini [-o DIR] [--set SECTION.KEY=VALUE ...] [--check] [--force] [--quiet]\n"
    "       dem2d --help | --version | --reference | --doc-config\n"
    "\n"
    "  -o DIR         write results to DIR (overrides [output] dir)\n"
    "  --set S.K=V    override key K of section S, e.g. --set run.steps=1000,\n"
    "                 --set material.fluid.gamma=0.039 (repeatable, checked like the file)\n"
    "  --check        validate, print the resolved configuration with units, and exit\n"
    "  --force        replace the results in an existing output directory\n"
    "  --quiet        print nothing but errors\n"
    "  --reference    print every section and key with its default (configs/reference.ini)\n"
    "  --doc-config   print the same as Markdown (docs/config.md)\n"
    "\n"
    "Exit status: 0 success, 1 failure while running, 2 bad usage or bad input.\n";

struct options {
    const char *config, *dir;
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
        } else if (strcmp(a, "-o") == 0 || strcmp(a, "--set") == 0) {
            if (i + 1 >= argc) {
                fprintf(stderr, "dem2d: error: %s needs a value\n%s", a, usage);
                return DEM2D_EINPUT;
            }
            if (a[1] == 'o')
                opt->dir = argv[++i];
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
    if (!opt->config) {
        fprintf(stderr, "dem2d: error: no configuration file given\n%s", usage);
        return DEM2D_EINPUT;
    }
    return DEM2D_OK;
}

static int finish(int rc, struct options *opt, struct params *p, struct sim *s, struct output *o,
                  struct textbuf *ini)
{
    if (p->errors.len)
        fputs(p->errors.s, stderr);
    if (rc == DEM2D_EINPUT && p->n_errors)
        fprintf(stderr, "dem2d: %zu error%s in the input; nothing was run\n", p->n_errors,
                p->n_errors == 1 ? "" : "s");
    if (output_close(o) != DEM2D_OK && rc == DEM2D_OK)
        rc = DEM2D_ERUN;
    sim_free(s);
    params_free(p);
    textbuf_free(ini);
    free(opt->sets);
    return rc;
}

int main(int argc, char **argv)
{
    struct options opt;
    struct params prm;
    struct sim sim;
    struct output out;
    struct textbuf ini = {0};
    int rc;

    memset(&prm, 0, sizeof prm);
    memset(&sim, 0, sizeof sim);
    memset(&out, 0, sizeof out);
    if ((rc = parse_args(argc, argv, &opt)) != DEM2D_OK) {
        free(opt.sets);
        return rc;
    }
    rc = params_load(&prm, opt.config, opt.sets, opt.n_sets);
    if (rc == DEM2D_OK && opt.dir)
        rc = params_set_output_dir(&prm, opt.dir);
    if (rc == DEM2D_OK)
        rc = params_write_ini(&prm, &ini);
    if (rc != DEM2D_OK)
        return finish(rc, &opt, &prm, &sim, &out, &ini);
    if (opt.check) {
        fputs(ini.s, stdout);
        return finish(DEM2D_OK, &opt, &prm, &sim, &out, &ini);
    }
    /* Everything is checked, particles included, before anything is written. */
    if ((rc = sim_init(&sim, &prm)) != DEM2D_OK || (rc = sim_prepare(&sim, opt.quiet)) != DEM2D_OK)
        return finish(rc, &opt, &prm, &sim, &out, &ini);
    if ((rc = output_check_dir(params_output(&prm)->dir, opt.force)) != DEM2D_OK)
        return finish(rc, &opt, &prm, &sim, &out, &ini);
    rc = output_open(&out, params_output(&prm)->dir, ini.s, params_run(&prm)->seed, &sim.mt,
                     (const char *const *)sim.columns, sim.n_columns);
    if (rc == DEM2D_OK)
        rc = sim_run(&sim, &out, opt.quiet);
    if (rc != DEM2D_OK)
        DEM2D_ERROR("the run stopped at step %lld; snapshots and log rows written before it are complete",
                    sim.step);
    return finish(rc, &opt, &prm, &sim, &out, &ini);
}

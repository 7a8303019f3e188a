/** @file test_params.c
 * The configuration table: defaults, --set overrides, and the resolved echo
 * reading back to itself (what config.ini and every snapshot carry). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "dem2d/params.h"

static const char *const config =
    "[run]\nsteps = 10\ndt = 1e-3\n\n[domain]\nxmin = 0\nxmax = 10\nymin = 0\nymax = 5\n"
    "periodic_x = true\nwall_stiffness = 100\n\n[material.a]\ndensity = 1000\ngamma = 0.078\n\n"
    "[material.b]\ndensity = 2650\ngamma = 0.039\ncutoff_factor = 3\n\n[pair.a.b]\ngamma = 0.05\n\n"
    "[particles.box]\ngenerator = random\nmaterial = a\nradius_min = 0.1\nradius_max = 0.2\ncount = 10\n";

static void write_file(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    fputs(text, f);
    fclose(f);
}

int main(void)
{
    struct params p, q;
    struct textbuf a = {0}, b = {0};
    const struct param_override sets[] = {{"run.steps=2e3", 0}, {"material.b.gamma = 0.1", 0}};
    const char *path = "test_params_tmp.ini", *path2 = "test_params_tmp2.ini";
    int rc;

    write_file(path, config);
    rc = params_load(&p, path, sets, 2);
    CHECK(rc == DEM2D_OK, "load: %s", p.errors.s ? p.errors.s : "");
    CHECK(params_run(&p)->steps == 2000, "--set run.steps: %lld", params_run(&p)->steps);
    CHECK(params_run(&p)->seed == 1, "default seed");
    CHECK(params_output(&p)->log_every == 100, "default log_every");
    CHECK(params_domain(&p)->periodic_x == 1 && params_domain(&p)->periodic_y == 0, "booleans");
    {
        const struct material_params *mb = params_nth(&p, SECTION_MATERIAL, 1)->data;
        const struct material_params *ma = params_nth(&p, SECTION_MATERIAL, 0)->data;
        const struct block_params *blk = params_nth(&p, SECTION_BLOCK, 0)->data;
        CHECK(mb->law.gamma == 0.1, "--set with a dotted section: %g", mb->law.gamma);
        CHECK(mb->law.cutoff_factor == 3 && ma->law.cutoff_factor == 6, "cutoff defaults");
        CHECK(ma->law.stiffness_factor == 4 && ma->law.correction == 1 && !ma->law.energy_shift, "law defaults");
        CHECK(blk->xmax == 10 && blk->ymin == 0, "block region defaults to the domain");
        CHECK(params_is_set(params_nth(&p, SECTION_PAIR, 0), "gamma") &&
                  !params_is_set(params_nth(&p, SECTION_PAIR, 0), "cutoff_factor"),
              "pair override flags");
    }
    CHECK(params_write_ini(&p, &a) == DEM2D_OK, "echo");
    write_file(path2, a.s);
    rc = params_load(&q, path2, NULL, 0);
    CHECK(rc == DEM2D_OK, "reload of the echo: %s", q.errors.s ? q.errors.s : "");
    CHECK(params_write_ini(&q, &b) == DEM2D_OK, "echo 2");
    CHECK(a.s && b.s && strcmp(a.s, b.s) == 0, "the echo reads back to itself:\n%s\n---\n%s", a.s, b.s);
    params_free(&p);
    params_free(&q);
    textbuf_free(&a);
    textbuf_free(&b);
    remove(path);
    remove(path2);
    return check_result("test_params");
}

/** @file fuzz_csv.c
 * Fuzz target: the particle CSV reader. A fixed configuration (two
 * materials, one group, a 10 m box) is loaded once; each input is written to
 * a file and read as its particle file. Bad rows must come back as errors,
 * never as a crash, a hang or a sanitizer report. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "dem2d/materials.h"
#include "dem2d/params.h"
#include "dem2d/particles.h"
#include "dem2d/setup.h"
#include "fuzz_common.h"

static const char config[] = "[run]\nsteps = 1\ndt = 1e-3\n"
                             "[domain]\nxmin = 0\nxmax = 10\nymin = 0\nymax = 10\nperiodic_x = true\n"
                             "wall_stiffness = 1e5\n"
                             "[material.fluid]\ndensity = 1000\ngamma = 0.039\n"
                             "[material.grain]\ndensity = 2650\nattraction = false\nkn = 1e5\nks = 5e4\n"
                             "friction = 0.3\n"
                             "[group.probe]\nmotion = prescribed\nvx = 0.1\n"
                             "[particles]\nfile = particles.csv\n";

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char ini_path[64], csv_path[64];
    struct params prm;
    struct materials mt;
    struct particles pt;
    memset(&prm, 0, sizeof prm);
    memset(&mt, 0, sizeof mt);
    memset(&pt, 0, sizeof pt);
    if (fuzz_write_temp(ini_path, sizeof ini_path, "ini", (const uint8_t *)config, sizeof config - 1) != 0)
        return 0;
    if (fuzz_write_temp(csv_path, sizeof csv_path, "csv", data, size) != 0) {
        unlink(ini_path);
        return 0;
    }
    if (params_load(&prm, ini_path, NULL, 0) != DEM2D_OK || materials_init(&mt, &prm) != DEM2D_OK ||
        particles_init(&pt, 16) != DEM2D_OK) {
        fprintf(stderr, "fuzz_csv: the fixed configuration does not load:\n%s", prm.errors.s ? prm.errors.s : "");
        abort();
    }
    (void)setup_read_csv(&pt, &mt, &prm, csv_path, &prm);
    particles_free(&pt);
    materials_free(&mt);
    params_free(&prm);
    unlink(ini_path);
    unlink(csv_path);
    return 0;
}

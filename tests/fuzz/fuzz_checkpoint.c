/** @file fuzz_checkpoint.c
 * Fuzz target: the readers of saved state. Each input is written to a file
 * and used twice, as --resume and as [particles] from use a file: opened as
 * a checkpoint (checkpoint_open_file) and, when that succeeds, restored
 * into a system of a fixed configuration (sim_init and sim_restore, the
 * configuration the seed checkpoint was written under); then named by
 * [particles] from (sim_init reading it through setup_from: a checkpoint
 * or a snapshot).
 *
 * An input whose sum block does not match is refused before HDF5 reads it,
 * so almost every mutation would end there: it is tried as given (the sum
 * check must refuse it) and then once more with its sum block recomputed,
 * as a crafted file would have it, so that HDF5 and the checks behind the
 * sum see it. Any outcome but a crash, a hang, a sanitizer report or an
 * HDF5 id left open is a pass. libhdf5 trusts the sizes in its own
 * metadata (an object header's, say) and asks malloc for them: run.sh and
 * meson test let such a malloc fail as it does outside the sanitizer
 * (allocator_may_return_null), and suppress the leaks libhdf5 1.10 has
 * when it then gives up (lsan.supp). dem2d's own size checks are shown by
 * tests/test_checkpoint_integrity.py under an address-space limit.
 *
 * With DEM2D_FUZZ_AS_GIVEN set, only the first use runs: the path every
 * damaged file takes. The second reaches libhdf5's own parser with crafted
 * metadata, where libhdf5 1.10 has memory-safety bugs of its own (one
 * found: tests/fuzz/libhdf5/); those inputs are kept out of the replay.
 *
 * Seeds (tests/fuzz/corpus_checkpoint): a checkpoint and a snapshot of the
 * run of `config` below, 100 steps of 12 grains on a floor. Built two ways:
 * with clang -fsanitize=fuzzer (tests/fuzz/run.sh) and, for the regression
 * test in `meson test`, with replay.c's main(). */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "dem2d/checkpoint.h"
#include "dem2d/crc32c.h"
#include "dem2d/h5util.h"
#include "dem2d/params.h"
#include "dem2d/sim.h"
#include "fuzz_common.h"

static const char config[] = "[run]\nsteps = 100\ndt = auto\nseed = 3\n"
                             "[domain]\nxmin = 0\nxmax = 1\nymin = 0\nymax = 1\nwall_stiffness = 1e6\n"
                             "gravity_y = -9.81\n"
                             "[material.quartz]\ndensity = 2650\nattraction = false\nkn = 1e6\nks = 5e5\n"
                             "friction = 0.5\nlocal_damping = 0.7\nnormal_damping = 0.3\n"
                             "[wall.floor]\nx1 = 0\ny1 = 0.05\nx2 = 1\ny2 = 0.05\nkn = 1e6\nks = 5e5\nfriction = 0.5\n"
                             "%s"
                             "[output]\nlog_every = 100\nsnapshot_every = 100\ncheckpoint_every = 100\n";
static const char seed_particles[] = "[particles.g]\ngenerator = random\nmaterial = quartz\nradius_min = 0.05\n"
                                     "radius_max = 0.08\ncount = 12\nymin = 0.06\nymax = 0.5\n";

/* Load `config` with the particles section given; 0 on success. */
static int load(struct params *prm, const char *particles, char *ini_path, size_t len)
{
    char text[2048];
    int n = snprintf(text, sizeof text, config, particles);
    memset(prm, 0, sizeof *prm);
    if (n < 0 || (size_t)n >= sizeof text ||
        fuzz_write_temp(ini_path, len, "ini", (const uint8_t *)text, (size_t)n) != 0)
        return -1;
    if (params_load(prm, ini_path, NULL, 0) != DEM2D_OK) {
        fprintf(stderr, "fuzz_checkpoint: the fixed configuration does not load:\n%s",
                prm->errors.s ? prm->errors.s : "");
        abort();
    }
    return 0;
}

/* The input at path, through both readers. */
static void use(const char *path)
{
    struct checkpoint ck;
    struct params prm;
    struct sim sim;
    char ini[64], from[512];
    if (checkpoint_open_file(&ck, path) == DEM2D_OK) {
        struct state_source src = checkpoint_source(&ck);
        if (load(&prm, seed_particles, ini, sizeof ini) == 0) {
            if (sim_init(&sim, &prm, &src) == DEM2D_OK)
                (void)sim_restore(&sim, &src);
            sim_free(&sim);
            params_free(&prm);
            unlink(ini);
        }
    }
    checkpoint_close(&ck);
    snprintf(from, sizeof from, "[particles]\nfrom = %s\n", path);
    if (load(&prm, from, ini, sizeof ini) == 0) {
        (void)sim_init(&sim, &prm, NULL);
        sim_free(&sim);
        params_free(&prm);
        unlink(ini);
    }
    /* every HDF5 object the readers opened is closed again */
    if (H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL) != 0) {
        fprintf(stderr, "fuzz_checkpoint: %ld HDF5 ids left open\n", (long)H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL));
        abort();
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char path[64], why[512];
    h5util_init();
    if (fuzz_write_temp(path, sizeof path, "h5", data, size) != 0)
        return 0;
    use(path);
    if (!getenv("DEM2D_FUZZ_AS_GIVEN") && size > H5UTIL_SUM_BYTES && h5util_verify(path, why, sizeof why) != 0) {
        /* the same bytes behind a sum block that matches them */
        uint8_t *copy = malloc(size);
        struct crc32c *c = malloc(sizeof *c);
        if (copy && c) {
            memcpy(copy, data, size);
            crc32c_init(c);
            crc32c_update(c, copy + H5UTIL_SUM_BYTES, size - H5UTIL_SUM_BYTES);
            memset(copy, 0, H5UTIL_SUM_BYTES);
            snprintf((char *)copy, H5UTIL_SUM_BYTES, "%s\nlength %zu\ncrc32c %08lx\n", H5UTIL_SUM_MAGIC, size,
                     (unsigned long)crc32c_value(c));
            if (fuzz_write_temp(path, sizeof path, "h5", copy, size) == 0)
                use(path);
        }
        free(copy);
        free(c);
    }
    unlink(path);
    return 0;
}

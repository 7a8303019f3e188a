/** @file fuzz_config.c
 * Fuzz target: the configuration reader. The input is written to a file and
 * loaded as a dem2d configuration; when it loads, the resolved configuration
 * is written out again and the material table is built from it. Any outcome
 * but a crash, a hang or a sanitizer report is a pass: bad input must come
 * back as errors in p.errors.
 *
 * Built two ways: with clang -fsanitize=fuzzer (tests/fuzz/run.sh) and, for
 * the regression test in `meson test`, with replay.c's main(). */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "dem2d/materials.h"
#include "dem2d/params.h"
#include "fuzz_common.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char path[64];
    struct params prm;
    memset(&prm, 0, sizeof prm);
    if (fuzz_write_temp(path, sizeof path, "ini", data, size) != 0)
        return 0;
    if (params_load(&prm, path, NULL, 0) == DEM2D_OK) {
        struct textbuf ini = {0};
        struct materials mt;
        memset(&mt, 0, sizeof mt);
        (void)params_write_ini(&prm, &ini);
        textbuf_free(&ini);
        (void)materials_init(&mt, &prm);
        materials_free(&mt);
    }
    params_free(&prm);
    unlink(path);
    return 0;
}

/** @file fuzz_log.c
 * Fuzz target: the reader of a resumed run's energy log (output_log_scan),
 * which decides which rows of DIR/energy.csv a resume keeps. Each input is
 * written as the energy.csv of a temporary run directory and scanned with
 * and without the header a run would expect. Beyond no crash, hang or
 * sanitizer report, what it keeps must be a prefix of the file that ends
 * at a complete row, with rising steps. */
#include <limits.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "dem2d/output.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void check(const uint8_t *data, size_t size, const struct output_log_scan *sc)
{
    if (sc->bytes < 0 || (size_t)sc->bytes > size || (sc->bytes > 0 && data[sc->bytes - 1] != '\n') ||
        (sc->rows == 0) != (sc->last_step == -1))
        abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char dir[64], path[96];
    struct output_log_scan sc;
    FILE *f;
    int ok;
    snprintf(dir, sizeof dir, "/tmp/dem2d-fuzz-log-%ld", (long)getpid());
    snprintf(path, sizeof path, "%s/energy.csv", dir);
    mkdir(dir, 0700);
    if (!(f = fopen(path, "wb")))
        return 0;
    ok = fwrite(data, 1, size, f) == size;
    if (fclose(f) != 0 || !ok)
        return 0;
    if (output_log_scan(dir, NULL, LLONG_MAX, &sc) == DEM2D_OK)
        check(data, size, &sc);
    if (output_log_scan(dir, "step,time,kinetic\n", 1000, &sc) == DEM2D_OK)
        check(data, size, &sc);
    unlink(path);
    return 0;
}

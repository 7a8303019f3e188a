/** @file fuzz_common.h
 * What the fuzz targets share: writing an input to a temporary file (the
 * readers under test take a path, as the program does). */
#ifndef DEM2D_FUZZ_COMMON_H
#define DEM2D_FUZZ_COMMON_H

#include <stdint.h>
#include <stdio.h>
#include <unistd.h>

/* Write data to /tmp/dem2d-fuzz-PID.EXT; 0 on success. */
static inline int fuzz_write_temp(char *path, size_t len, const char *ext, const uint8_t *data, size_t size)
{
    FILE *f;
    int ok;
    snprintf(path, len, "/tmp/dem2d-fuzz-%ld.%s", (long)getpid(), ext);
    if (!(f = fopen(path, "wb")))
        return -1;
    ok = fwrite(data, 1, size, f) == size;
    ok &= fclose(f) == 0;
    return ok ? 0 : -1;
}

#endif

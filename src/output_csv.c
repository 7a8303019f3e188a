/** @file output_csv.c
 * The energy log DIR/energy.csv: a header row, then one row per logged
 * step with full precision (%.17g), flushed row by row. */
#include "dem2d/output.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

struct csv_state {
    FILE *f;
    char *path;
};

static int csv_open(void *state, const struct output_run *run)
{
    struct csv_state *s = state;
    struct textbuf b = {0};
    textbuf_printf(&b, "%s/energy.csv", run->dir);
    if (!b.s)
        return DEM2D_ERUN;
    s->path = b.s;
    s->f = fopen(s->path, "w");
    if (!s->f) {
        DEM2D_ERROR("%s: cannot create: %s", s->path, strerror(errno));
        return DEM2D_ERUN;
    }
    {
        size_t k;
        int bad = 0;
        for (k = 0; k < run->n_columns; k++)
            bad |= fprintf(s->f, "%s%s", k ? "," : "", run->columns[k]) < 0;
        if (bad || fputc('\n', s->f) == EOF || fflush(s->f) != 0) {
            DEM2D_ERROR("%s: write failed: %s", s->path, strerror(errno));
            return DEM2D_ERUN;
        }
    }
    return DEM2D_OK;
}

static int csv_log(void *state, const struct output_run *run, const struct output_log_row *r)
{
    struct csv_state *s = state;
    size_t k;
    int bad = 0;
    /* integers (step, n_particles) print as integers: %.17g of an integral double below 2^53 */
    for (k = 0; k < run->n_columns; k++)
        bad |= fprintf(s->f, "%s%.17g", k ? "," : "", r->values[k]) < 0;
    if (bad || fputc('\n', s->f) == EOF || fflush(s->f) != 0) {
        DEM2D_ERROR("%s: write failed (disk full?): %s", s->path, strerror(errno));
        return DEM2D_ERUN;
    }
    return DEM2D_OK;
}

static int csv_close(void *state)
{
    struct csv_state *s = state;
    int rc = DEM2D_OK;
    if (s->f) {
        int bad = fflush(s->f) != 0 || fsync(fileno(s->f)) != 0;
        bad |= fclose(s->f) != 0;
        if (bad) {
            DEM2D_ERROR("%s: closing failed: %s", s->path, strerror(errno));
            rc = DEM2D_ERUN;
        }
        s->f = NULL;
    }
    free(s->path);
    s->path = NULL;
    return rc;
}

const struct output_backend output_csv_backend = {
    "csv", sizeof(struct csv_state), csv_open, NULL, csv_log, NULL, csv_close,
};

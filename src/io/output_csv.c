/** @file output_csv.c
 * The energy log DIR/energy.csv: a header row, then one row per logged
 * step with full precision (%.17g), flushed row by row; and beside it
 * DIR/energy_columns.csv, the unit and meaning of each column. */
#include "dem2d/output.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

struct csv_state {
    FILE *f;
    char *path;
};

/* The header a run writes, with its newline. */
static void header(struct textbuf *b, const struct output_run *run)
{
    size_t k;
    for (k = 0; k < run->n_columns; k++)
        textbuf_printf(b, "%s%s", k ? "," : "", run->columns[k]);
    textbuf_printf(b, "\n");
}

/* A resumed run: keep the header and the complete rows up to the resume
 * step (a row the stopped run wrote after its checkpoint, or left half
 * written, goes: the resumed run writes it again), atomically, then append. */
static int csv_reopen(struct csv_state *s, const struct output_run *run)
{
    FILE *in = fopen(s->path, "r"), *out;
    struct textbuf tmp = {0}, want = {0};
    char *line = NULL;
    size_t cap = 0;
    ssize_t len;
    int rc = DEM2D_ERUN, first = 1;
    if (!in) {
        DEM2D_ERROR("%s: cannot open the energy log of the run to resume: %s", s->path, strerror(errno));
        return DEM2D_ERUN;
    }
    textbuf_printf(&tmp, "%s.resume.tmp", s->path);
    header(&want, run);
    if (!tmp.s || !want.s || !(out = fopen(tmp.s, "w"))) {
        fclose(in);
        goto done;
    }
    while ((len = getline(&line, &cap, in)) > 0) {
        long long step;
        char *end;
        if (line[len - 1] != '\n')
            break; /* a row cut short */
        if (first) {
            first = 0;
            if (strcmp(line, want.s) != 0) {
                DEM2D_ERROR("%s: its header is not that of this configuration's log; not resuming", s->path);
                fclose(out);
                fclose(in);
                unlink(tmp.s);
                rc = DEM2D_EINPUT;
                goto done;
            }
        } else {
            step = strtoll(line, &end, 10);
            if (end == line || *end != ',' || step > run->resume_step)
                break;
        }
        if (fputs(line, out) == EOF)
            break;
    }
    fclose(in);
    if (fflush(out) != 0 || fsync(fileno(out)) != 0 || fclose(out) != 0 || rename(tmp.s, s->path) != 0) {
        DEM2D_ERROR("%s: cannot rewrite the energy log: %s", s->path, strerror(errno));
        unlink(tmp.s);
        goto done;
    }
    if (!(s->f = fopen(s->path, "a"))) {
        DEM2D_ERROR("%s: cannot append: %s", s->path, strerror(errno));
        goto done;
    }
    rc = DEM2D_OK;
done:
    free(line);
    textbuf_free(&tmp);
    textbuf_free(&want);
    return rc;
}

/* DIR/energy_columns.csv: name, unit, role and meaning of each column of
 * the log, for readers that should not hard-code them (the layout check,
 * the summary's balance). */
static int write_columns(const struct output_run *run)
{
    struct textbuf t = {0};
    size_t k;
    int rc;
    textbuf_printf(&t, "name,unit,role,meaning\n");
    for (k = 0; k < run->n_columns; k++) {
        const char *m;
        textbuf_printf(&t, "%s,%s,%s,\"", run->columns[k], run->units[k], run->roles[k]);
        for (m = run->meanings[k]; *m; m++)
            textbuf_printf(&t, *m == '"' ? "\"\"" : "%c", *m);
        textbuf_printf(&t, "\"\n");
    }
    rc = t.failed ? DEM2D_ERUN : output_write_file_atomic(run->dir, "energy_columns.csv", t.s);
    textbuf_free(&t);
    return rc;
}

static int csv_open(void *state, const struct output_run *run)
{
    struct csv_state *s = state;
    struct textbuf b = {0};
    if (write_columns(run) != DEM2D_OK)
        return DEM2D_ERUN;
    textbuf_printf(&b, "%s/energy.csv", run->dir);
    if (!b.s)
        return DEM2D_ERUN;
    s->path = b.s;
    if (run->resume_step >= 0)
        return csv_reopen(s, run);
    s->f = fopen(s->path, "w");
    if (!s->f) {
        DEM2D_ERROR("%s: cannot create: %s", s->path, strerror(errno));
        return DEM2D_ERUN;
    }
    {
        struct textbuf h = {0};
        int bad;
        header(&h, run);
        bad = !h.s || fputs(h.s, s->f) == EOF || fflush(s->f) != 0;
        textbuf_free(&h);
        if (bad) {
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

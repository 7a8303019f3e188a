/** @file output_csv.c
 * The energy log DIR/energy.csv: a header row, then one row per logged
 * step with full precision (%.17g); and beside it DIR/energy_columns.csv,
 * the unit and meaning of each column.
 *
 * The log ends at a complete row whatever happens: each row goes out in
 * one write(2), and a write that fails (a full disk, a file-size limit)
 * is cut back to the rows before it. It is fsynced before every
 * checkpoint (output_sync), so that a checkpoint never holds a step the
 * log on disk has not reached; a resume checks that (output_log_reaches)
 * before it changes anything. */
#include "dem2d/output.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* A log line longer than this is not one of ours (a header of 10^4
 * columns is 300 kB). */
#define MAX_LINE (4u << 20)

struct csv_state {
    int fd;
    char *path;
    off_t size;          /* the bytes of complete rows written (a resume: kept) */
    long long kept_step; /* a resume: the step of the last row kept */
    struct textbuf row;  /* one row, formatted before it is written */
};

/* The header a run writes, with its newline. */
static void header(struct textbuf *b, const struct output_run *run)
{
    size_t k;
    for (k = 0; k < run->n_columns; k++)
        textbuf_printf(b, "%s%s", k ? "," : "", run->columns[k]);
    textbuf_printf(b, "\n");
}

/* A line read by next_line. */
struct line {
    char *s;
    size_t len, cap;
};

/* The next line of f, with its newline and a terminating NUL; 1 a
 * complete line, 0 the end of the file, -1 a line cut short, too long or
 * holding a NUL byte (what a power loss or a full disk leaves at the
 * end), or no memory. */
static int next_line(FILE *f, struct line *b)
{
    int c;
    b->len = 0;
    while ((c = getc(f)) != EOF) {
        if (c == '\0' || b->len + 2 > MAX_LINE)
            return -1;
        if (b->len + 2 > b->cap) {
            size_t cap = b->cap ? 2 * b->cap : 4096;
            char *q = realloc(b->s, cap);
            if (!q)
                return -1;
            b->s = q;
            b->cap = cap;
        }
        b->s[b->len++] = (char)c;
        b->s[b->len] = '\0';
        if (c == '\n')
            return 1;
    }
    return b->len ? -1 : 0;
}

/* A row: the step, then exactly n_commas more fields. */
static int parse_row(const char *line, size_t n_commas, long long *step)
{
    char *end;
    size_t commas = 0;
    const char *c;
    *step = strtoll(line, &end, 10);
    if (end == line || *end != ',')
        return 0;
    for (c = line; *c; c++)
        commas += *c == ',';
    return commas == n_commas;
}

int output_log_scan(const char *dir, const char *want_header, long long upto, struct output_log_scan *sc)
{
    struct textbuf path = {0};
    struct line line = {NULL, 0, 0};
    FILE *f;
    size_t n_commas = 0;
    int got, rc = DEM2D_OK;
    const char *c;
    memset(sc, 0, sizeof *sc);
    sc->last_step = -1;
    textbuf_printf(&path, "%s/energy.csv", dir);
    if (!path.s)
        return DEM2D_ERUN;
    if (!(f = util_fopen_regular(path.s, "r"))) {
        DEM2D_ERROR("%s: cannot open the energy log of the run to resume: %s", path.s, util_open_error(errno));
        textbuf_free(&path);
        return DEM2D_EINPUT;
    }
    got = next_line(f, &line);
    if (got != 1 || (want_header && strcmp(line.s, want_header) != 0)) {
        DEM2D_ERROR("%s: %s; not resuming", path.s,
                    got != 1 ? "has no complete header row" : "its header is not that of this configuration's log");
        rc = DEM2D_EINPUT;
    }
    for (c = line.s; rc == DEM2D_OK && *c; c++)
        n_commas += *c == ',';
    sc->bytes = (long long)line.len;
    while (rc == DEM2D_OK && (got = next_line(f, &line)) == 1) {
        long long step;
        if (!parse_row(line.s, n_commas, &step) || step <= sc->last_step || step > upto)
            break;
        sc->bytes += (long long)line.len;
        sc->last_step = step;
        sc->rows++;
    }
    if (ferror(f)) {
        DEM2D_ERROR("%s: read error: %s", path.s, strerror(errno));
        rc = DEM2D_ERUN;
    }
    fclose(f);
    free(line.s);
    textbuf_free(&path);
    return rc;
}

/* A resumed run: keep the header and the complete rows up to the resume
 * step that csv_check found (a row the stopped run wrote after its
 * checkpoint, or left half written, goes: the resumed run writes it
 * again), then append. Under the run's lock the file is as csv_check saw
 * it. */
static int csv_reopen(struct csv_state *s)
{
    if ((s->fd = open(s->path, O_WRONLY | O_CLOEXEC)) < 0 || ftruncate(s->fd, s->size) != 0 ||
        lseek(s->fd, 0, SEEK_END) < 0 || fsync(s->fd) != 0) {
        DEM2D_ERROR("%s: cannot cut the energy log back to step %lld: %s", s->path, s->kept_step, strerror(errno));
        return DEM2D_ERUN;
    }
    return DEM2D_OK;
}

/* The resume will work: the log is there, of this configuration, and
 * reaches the step of the checkpoint's last row. Changes nothing; keeps
 * where the rows to keep end, for csv_reopen. */
static int csv_check(void *state, const struct output_run *run)
{
    struct csv_state *s = state;
    struct textbuf want = {0};
    struct output_log_scan sc;
    int rc;
    header(&want, run);
    if (!want.s)
        return DEM2D_ERUN;
    rc = output_log_scan(run->dir, want.s, run->resume_step, &sc);
    textbuf_free(&want);
    if (rc == DEM2D_OK && sc.last_step < run->resume_log_step) {
        DEM2D_ERROR("%s/energy.csv: its rows end at step %lld, before step %lld that the checkpoint's run had "
                    "logged; not resuming",
                    run->dir, sc.last_step, run->resume_log_step);
        rc = DEM2D_EINPUT;
    }
    s->size = (off_t)sc.bytes;
    s->kept_step = sc.last_step;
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

/* The row in s->row out in one piece, or nothing: a failed write is cut
 * back to the end of the row before. */
static int write_row(struct csv_state *s)
{
    size_t done = 0;
    while (done < s->row.len) {
        ssize_t w = write(s->fd, s->row.s + done, s->row.len - done);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0) {
            int err = w < 0 ? errno : ENOSPC;
            if (done > 0 && ftruncate(s->fd, s->size) != 0)
                DEM2D_ERROR("%s: cannot cut a half-written row back: %s", s->path, strerror(errno));
            lseek(s->fd, s->size, SEEK_SET);
            DEM2D_ERROR("%s: write failed (disk full?): %s; the log ends at the row before", s->path,
                        strerror(err));
            return DEM2D_ERUN;
        }
        done += (size_t)w;
    }
    s->size += (off_t)s->row.len;
    return DEM2D_OK;
}

static int csv_open(void *state, const struct output_run *run)
{
    struct csv_state *s = state;
    struct textbuf b = {0};
    s->fd = -1;
    if (write_columns(run) != DEM2D_OK)
        return DEM2D_ERUN;
    textbuf_printf(&b, "%s/energy.csv", run->dir);
    if (!b.s)
        return DEM2D_ERUN;
    s->path = b.s;
    if (run->resume_step >= 0)
        return csv_reopen(s);
    s->fd = open(s->path, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
    if (s->fd < 0) {
        DEM2D_ERROR("%s: cannot create: %s", s->path, strerror(errno));
        return DEM2D_ERUN;
    }
    /* the log's entry in the directory is durable before the first checkpoint */
    util_fsync_path(run->dir);
    header(&s->row, run);
    return s->row.failed ? DEM2D_ERUN : write_row(s);
}

static int csv_log(void *state, const struct output_run *run, const struct output_log_row *r)
{
    struct csv_state *s = state;
    size_t k;
    s->row.len = 0;
    /* integers (step, n_particles) print as integers: %.17g of an integral double below 2^53 */
    for (k = 0; k < run->n_columns; k++)
        textbuf_printf(&s->row, "%s%.17g", k ? "," : "", r->values[k]);
    textbuf_printf(&s->row, "\n");
    return s->row.failed ? DEM2D_ERUN : write_row(s);
}

static int csv_sync(void *state)
{
    struct csv_state *s = state;
    if (s->path && s->fd >= 0 && fsync(s->fd) != 0) {
        DEM2D_ERROR("%s: fsync failed: %s", s->path, strerror(errno));
        return DEM2D_ERUN;
    }
    return DEM2D_OK;
}

static int csv_close(void *state)
{
    struct csv_state *s = state;
    int rc = DEM2D_OK;
    if (s->path && s->fd >= 0) { /* path: open was called (a zeroed state has fd 0) */
        if (fsync(s->fd) != 0 || close(s->fd) != 0) {
            DEM2D_ERROR("%s: closing failed: %s", s->path, strerror(errno));
            rc = DEM2D_ERUN;
        }
        s->fd = -1;
    }
    free(s->path);
    s->path = NULL;
    textbuf_free(&s->row);
    return rc;
}

const struct output_backend output_csv_backend = {
    "csv", sizeof(struct csv_state), csv_check, csv_open, NULL, csv_log, NULL, csv_sync, csv_close,
};

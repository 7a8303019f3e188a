/** @file setup_csv.c
 * The particle CSV reader: strict, every bad row reported with its line.
 * Its disks are made through the set-up (setup_add), which checks their ids
 * and motions with the whole system. */
#include "setup_internal.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "dem2d/neighbours.h"

enum column { COL_X, COL_Y, COL_RADIUS, COL_MATERIAL, COL_VX, COL_VY, COL_OMEGA, COL_MOTION, COL_GROUP, COL_ID, COL_N };
static const char *const column_names[COL_N] = {"x", "y", "radius", "material", "vx", "vy", "omega", "motion",
                                                "group", "id"};
#define COLUMN_LIST "x, y, radius, material, vx, vy, omega, motion, group, id"

#define MAX_REPORTED 20
/* a field as a message shows it (quoted, cut short): at most one per message */
#define Q(s) params_quote(shown, sizeof shown, s)
/* The longest row: a row of ten numbers and two names is under 300 bytes. */
#define MAX_LINE (1 << 20)
/* Bad rows counted before the reading stops: enough to say "most of it",
 * and a stream of bad rows that never ends stops. */
#define MAX_BAD 100000

static char *trim(char *s)
{
    char *e;
    while (*s == ' ' || *s == '\t')
        s++;
    e = s + strlen(s);
    while (e > s && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\n' || e[-1] == '\r'))
        *--e = '\0';
    return s;
}

/* Split a line in place at commas; returns the field count (fields beyond
 * max are counted, not stored). */
static size_t split(char *line, char **field, size_t max)
{
    size_t n = 0;
    char *s = line;
    for (;;) {
        char *c = strchr(s, ',');
        if (c)
            *c = '\0';
        if (n < max)
            field[n] = trim(s);
        n++;
        if (!c)
            return n;
        s = c + 1;
    }
}

/* An id: a whole number from 0 to 2^62, digits only. */
static int parse_id(const char *s, int64_t *id)
{
    char *end;
    long long v;
    if (*s < '0' || *s > '9')
        return 0;
    errno = 0;
    v = strtoll(s, &end, 10);
    if (*end != '\0' || errno == ERANGE || v > (1LL << 62))
        return 0;
    *id = (int64_t)v;
    return 1;
}

/* A finite number. A subnormal (or one that underflows to 0) is taken as
 * it reads: a velocity that decayed in an earlier run may be one; a radius
 * that small fails the checks of mass and stiffness of the set-up. */
static int parse_number(const char *s, double *x)
{
    enum util_number got = util_parse_double(s, x);
    return got == UTIL_NUMBER_OK || got == UTIL_NUMBER_SUBNORMAL;
}

/* A line of the file in *line (without its '\n'), read in bounded memory;
 * 1 if there is one, 0 at the end, -1 on memory failure, -2 (with *why)
 * where reading must stop: a NUL byte (a binary file) or a line longer
 * than MAX_LINE (no row is; and /dev/zero has no end of line). */
static int read_row(FILE *f, char **line, size_t *cap, const char **why)
{
    size_t len = 0;
    int c, any = 0;
    while ((c = getc(f)) != EOF) {
        any = 1;
        if (c == '\n')
            break;
        if (c == '\0') {
            *why = "a NUL byte: this is not a text file (reading stopped)";
            return -2;
        }
        if (len == MAX_LINE) {
            *why = "line longer than 1 MiB, which no row is (reading stopped)";
            return -2;
        }
        if (len + 1 >= *cap) {
            size_t n = *cap ? 2 * *cap : 256;
            char *q = util_realloc(*line, n, 1);
            if (!q)
                return -1;
            *line = q;
            *cap = n;
        }
        (*line)[len++] = (char)c;
    }
    if (!any)
        return 0;
    if (!*line && !(*line = util_calloc(1, 1)))
        return -1;
    (*line)[len] = '\0';
    return 1;
}

int setup_read_csv(struct setup *su, const char *path)
{
    struct params *errs = su->prm;
    FILE *f = fopen(path, "r");
    char *line = NULL, *field[COL_N + 1], shown[96];
    size_t cap = 0, n_fields = 0, k, n_bad = 0, n_rows = 0;
    int col_of[COL_N], line_no = 0, rc = DEM2D_OK, have_header = 0, source, got;
    const char *why = NULL;
    struct stat st;

    for (k = 0; k < COL_N; k++)
        col_of[k] = -1;
    if (!f) {
        params_error(errs, path, 0, NULL, NULL, "cannot open particle file: %s", strerror(errno));
        return DEM2D_EINPUT;
    }
    if (fstat(fileno(f), &st) == 0 && S_ISDIR(st.st_mode)) {
        params_error(errs, path, 0, NULL, NULL, "is a directory, not a particle file");
        fclose(f);
        return DEM2D_EINPUT;
    }
    if ((source = setup_source(su, path, NULL, 0)) < 0) {
        fclose(f);
        return DEM2D_ERUN;
    }
    while ((got = read_row(f, &line, &cap, &why)) == 1) {
        char *t;
        if (line_no % 65536 == 0 && line_no > 0) {
            /* a stream that never ends stops where its rows, as particles,
             * could no longer be indexed or held (the store grows by doubling) */
            double avail = setup_memory_available();
            if (2.0 * (double)line_no * SETUP_BYTES_PER_DISK > avail || (size_t)line_no > NEIGHBOURS_MAX_PARTICLES) {
                if ((size_t)line_no > NEIGHBOURS_MAX_PARTICLES)
                    params_error(errs, path, line_no, NULL, NULL,
                                 "more rows than dem2d indexes particles (268435455; reading stopped)");
                else
                    params_error(errs, path, line_no, NULL, NULL,
                                 "more rows than the memory available (%.3g GiB) holds as particles (reading stopped)",
                                 avail / 1073741824.0);
                rc = DEM2D_EINPUT;
                break;
            }
        }
        if (n_bad == MAX_BAD) {
            params_error(errs, path, line_no + 1, NULL, NULL, "%d bad rows (reading stopped)", MAX_BAD);
            rc = DEM2D_EINPUT;
            break;
        }
        line_no++;
        t = line;
        /* a UTF-8 byte order mark, as spreadsheets write it */
        if (line_no == 1 && (unsigned char)t[0] == 0xEF && (unsigned char)t[1] == 0xBB && (unsigned char)t[2] == 0xBF)
            t += 3;
        t = trim(t);
        if (*t == '\0' || *t == '#')
            continue;
        if (!have_header) {
            size_t i, j;
            have_header = 1;
            n_fields = split(t, field, COL_N + 1);
            if (n_fields > COL_N) {
                params_error(errs, path, line_no, NULL, NULL, "header has %zu columns, at most %d are known (%s)",
                             n_fields, COL_N, COLUMN_LIST);
                rc = DEM2D_EINPUT;
                break;
            }
            for (i = 0; i < n_fields; i++) {
                for (j = 0; j < COL_N && strcmp(field[i], column_names[j]) != 0; j++)
                    ;
                if (j == COL_N) {
                    params_error(errs, path, line_no, NULL, NULL,
                                 "unknown column '%s' (allowed: " COLUMN_LIST ")",
                                 Q(field[i]));
                    rc = DEM2D_EINPUT;
                } else if (col_of[j] >= 0) {
                    params_error(errs, path, line_no, NULL, NULL, "column '%s' appears twice", Q(field[i]));
                    rc = DEM2D_EINPUT;
                } else
                    col_of[j] = (int)i;
            }
            for (j = 0; j < COL_MATERIAL + 1; j++)
                if (col_of[j] < 0) {
                    params_error(errs, path, line_no, NULL, NULL,
                                 "header lacks the column '%s' (needed: x, y, radius, material)", column_names[j]);
                    rc = DEM2D_EINPUT;
                }
            if (rc != DEM2D_OK)
                break;
            continue;
        }
        {
            size_t nf = split(t, field, COL_N + 1);
            double v[COL_N] = {0}, excess;
            struct particle_spec ps;
            int ok = 1;
            memset(&ps, 0, sizeof ps);
            ps.material = -1;
            ps.motion = MOTION_FREE;
            ps.group = -1;
            ps.id = PARTICLES_ID_LATER;
            if (nf != n_fields) {
                if (n_bad++ < MAX_REPORTED)
                    params_error(errs, path, line_no, NULL, NULL, "%zu fields, the header has %zu", nf, n_fields);
                continue;
            }
            for (k = 0; k < COL_N && ok; k++) {
                const char *s;
                if (col_of[k] < 0)
                    continue;
                s = field[col_of[k]];
                if (k == COL_MATERIAL) {
                    ps.material = materials_find(su->mt, s);
                    if (ps.material < 0) {
                        if (n_bad++ < MAX_REPORTED)
                            params_error(errs, path, line_no, NULL, "material", "unknown material '%s'", Q(s));
                        ok = 0;
                    }
                } else if (k == COL_MOTION) {
                    if (strcmp(s, "free") == 0)
                        ps.motion = MOTION_FREE;
                    else if (strcmp(s, "fixed") == 0)
                        ps.motion = MOTION_FIXED;
                    else if (strcmp(s, "prescribed") == 0)
                        ps.motion = MOTION_PRESCRIBED;
                    else {
                        if (n_bad++ < MAX_REPORTED)
                            params_error(errs, path, line_no, NULL, "motion",
                                         "'%s' is not a motion (allowed: free, fixed, prescribed)", Q(s));
                        ok = 0;
                    }
                } else if (k == COL_GROUP) {
                    ps.group = *s ? setup_group_index(su->prm, s) : -1;
                    if (*s && ps.group < 0) {
                        if (n_bad++ < MAX_REPORTED)
                            params_error(errs, path, line_no, NULL, "group",
                                         "unknown group '%s' (no [group.%s] section)", Q(s), shown);
                        ok = 0;
                    }
                } else if (k == COL_ID) {
                    if (!parse_id(s, &ps.id)) {
                        if (n_bad++ < MAX_REPORTED)
                            params_error(errs, path, line_no, NULL, "id", "'%s' is not a whole number >= 0", Q(s));
                        ok = 0;
                    }
                } else if (!parse_number(s, &v[k])) {
                    if (n_bad++ < MAX_REPORTED)
                        params_error(errs, path, line_no, NULL, column_names[k], "'%s' is not a finite number", Q(s));
                    ok = 0;
                }
            }
            if (!ok)
                continue;
            if (!(v[COL_RADIUS] > 0)) {
                if (n_bad++ < MAX_REPORTED)
                    params_error(errs, path, line_no, NULL, "radius", "%s is not positive", Q(field[col_of[COL_RADIUS]]));
                continue;
            }
            if (!setup_place(su->dom, su->tol, &v[COL_X], &v[COL_Y], v[COL_RADIUS], &excess)) {
                char sx[96], sy[96];
                if (n_bad++ < MAX_REPORTED)
                    params_error(errs, path, line_no, NULL, NULL,
                                 "disk at (%s, %s) with radius %s reaches %.3g m past a wall edge of the domain; "
                                 "[particles] edge_tolerance = %g allows %.3g m",
                                 params_quote(sx, sizeof sx, field[col_of[COL_X]]),
                                 params_quote(sy, sizeof sy, field[col_of[COL_Y]]), Q(field[col_of[COL_RADIUS]]),
                                 excess, su->tol, su->tol * v[COL_RADIUS]);
                continue;
            }
            n_rows++;
            if (n_bad > 0)
                continue; /* the rows are still checked, none is added */

            ps.x = v[COL_X];
            ps.y = v[COL_Y];
            ps.radius = v[COL_RADIUS];
            ps.vx = v[COL_VX];
            ps.vy = v[COL_VY];
            ps.omega = v[COL_OMEGA];
            if (setup_add(su, &ps, source, line_no, col_of[COL_MOTION] >= 0) != DEM2D_OK) {
                rc = DEM2D_ERUN;
                break;
            }
        }
    }
    if (got == -1)
        rc = DEM2D_ERUN;
    else if (got == -2) {
        params_error(errs, path, line_no + 1, NULL, NULL, "%s", why);
        rc = DEM2D_EINPUT;
    }
    if (rc == DEM2D_OK && ferror(f)) {
        params_error(errs, path, 0, NULL, NULL, "read error: %s", strerror(errno));
        rc = DEM2D_EINPUT;
    }
    free(line);
    fclose(f);
    if (rc == DEM2D_EINPUT && n_bad > MAX_REPORTED)
        params_hidden(errs, path, n_bad - MAX_REPORTED, "bad rows");
    if (rc != DEM2D_OK)
        return rc;
    if (!have_header) {
        params_error(errs, path, 0, NULL, NULL, "empty particle file (no header x,y,radius,material)");
        return DEM2D_EINPUT;
    }
    if (n_bad > MAX_REPORTED)
        params_hidden(errs, path, n_bad - MAX_REPORTED, "bad rows");
    if (n_bad)
        return DEM2D_EINPUT;
    if (n_rows == 0) {
        params_error(errs, path, 0, NULL, NULL, "no particle rows after the header");
        return DEM2D_EINPUT;
    }
    return DEM2D_OK;
}

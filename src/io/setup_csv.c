/** @file setup_csv.c
 * The particle CSV reader: strict, every bad row reported with its line.
 * Its disks are made through the set-up (setup_add), which checks their ids
 * and motions with the whole system. */
#include "setup_internal.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

enum column { COL_X, COL_Y, COL_RADIUS, COL_MATERIAL, COL_VX, COL_VY, COL_OMEGA, COL_MOTION, COL_GROUP, COL_ID, COL_N };
static const char *const column_names[COL_N] = {"x", "y", "radius", "material", "vx", "vy", "omega", "motion",
                                                "group", "id"};
#define COLUMN_LIST "x, y, radius, material, vx, vy, omega, motion, group, id"

#define MAX_REPORTED 20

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

static int parse_number(const char *s, double *x)
{
    char *end;
    errno = 0;
    *x = strtod(s, &end);
    return end != s && *end == '\0' && isfinite(*x) && errno != ERANGE;
}

int setup_read_csv(struct setup *su, const char *path)
{
    struct params *errs = su->prm;
    FILE *f = fopen(path, "r");
    char *line = NULL, *field[COL_N + 1];
    size_t cap = 0, n_fields = 0, k, n_bad = 0, n_rows = 0;
    int col_of[COL_N], line_no = 0, rc = DEM2D_OK, have_header = 0, source;
    ssize_t got;

    for (k = 0; k < COL_N; k++)
        col_of[k] = -1;
    if (!f) {
        params_error(errs, path, 0, NULL, NULL, "cannot open particle file: %s", strerror(errno));
        return DEM2D_EINPUT;
    }
    if ((source = setup_source(su, path, NULL, 0)) < 0) {
        fclose(f);
        return DEM2D_ERUN;
    }
    while ((got = getline(&line, &cap, f)) != -1) {
        char *t;
        line_no++;
        if ((size_t)got != strlen(line)) {
            if (n_bad++ < MAX_REPORTED)
                params_error(errs, path, line_no, NULL, NULL, "NUL byte in line");
            continue;
        }
        t = trim(line);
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
                                 field[i]);
                    rc = DEM2D_EINPUT;
                } else if (col_of[j] >= 0) {
                    params_error(errs, path, line_no, NULL, NULL, "column '%s' appears twice", field[i]);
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
                            params_error(errs, path, line_no, NULL, "material", "unknown material '%s'", s);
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
                                         "'%s' is not a motion (allowed: free, fixed, prescribed)", s);
                        ok = 0;
                    }
                } else if (k == COL_GROUP) {
                    ps.group = *s ? setup_group_index(su->prm, s) : -1;
                    if (*s && ps.group < 0) {
                        if (n_bad++ < MAX_REPORTED)
                            params_error(errs, path, line_no, NULL, "group",
                                         "unknown group '%s' (no [group.%s] section)", s, s);
                        ok = 0;
                    }
                } else if (k == COL_ID) {
                    if (!parse_id(s, &ps.id)) {
                        if (n_bad++ < MAX_REPORTED)
                            params_error(errs, path, line_no, NULL, "id", "'%s' is not a whole number >= 0", s);
                        ok = 0;
                    }
                } else if (!parse_number(s, &v[k])) {
                    if (n_bad++ < MAX_REPORTED)
                        params_error(errs, path, line_no, NULL, column_names[k], "'%s' is not a finite number", s);
                    ok = 0;
                }
            }
            if (!ok)
                continue;
            if (!(v[COL_RADIUS] > 0)) {
                if (n_bad++ < MAX_REPORTED)
                    params_error(errs, path, line_no, NULL, "radius", "%s is not positive", field[col_of[COL_RADIUS]]);
                continue;
            }
            if (!setup_place(su->dom, su->tol, &v[COL_X], &v[COL_Y], v[COL_RADIUS], &excess)) {
                if (n_bad++ < MAX_REPORTED)
                    params_error(errs, path, line_no, NULL, NULL,
                                 "disk at (%s, %s) with radius %s reaches %.3g m past a wall edge of the domain; "
                                 "[particles] edge_tolerance = %g allows %.3g m",
                                 field[col_of[COL_X]], field[col_of[COL_Y]], field[col_of[COL_RADIUS]], excess,
                                 su->tol, su->tol * v[COL_RADIUS]);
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
    if (rc == DEM2D_OK && ferror(f)) {
        params_error(errs, path, 0, NULL, NULL, "read error: %s", strerror(errno));
        rc = DEM2D_EINPUT;
    }
    free(line);
    fclose(f);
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

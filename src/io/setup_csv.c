/** @file setup_csv.c
 * The particle CSV reader: strict, every bad row reported with its line. */
#include "dem2d/setup.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

enum column { COL_X, COL_Y, COL_RADIUS, COL_MATERIAL, COL_VX, COL_VY, COL_OMEGA, COL_MOTION, COL_GROUP, COL_ID, COL_N };
static const char *const column_names[COL_N] = {"x", "y", "radius", "material", "vx", "vy", "omega", "motion",
                                                "group", "id"};
#define COLUMN_LIST "x, y, radius, material, vx, vy, omega, motion, group, id"

int setup_group_index(const struct params *prm, const char *name)
{
    size_t k;
    for (k = 0; k < params_count(prm, SECTION_GROUP); k++)
        if (strcmp(params_nth(prm, SECTION_GROUP, k)->sub[0], name) == 0)
            return (int)k;
    return -1;
}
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

struct id_line {
    int64_t id;
    int line;
};

static int cmp_id_line(const void *a, const void *b)
{
    const struct id_line *x = a, *y = b;
    if (x->id != y->id)
        return (x->id > y->id) - (x->id < y->id);
    return (x->line > y->line) - (x->line < y->line);
}

/* The id column: every id once. The particles get them (in file order) and
 * later ones (blocks) start above the largest. */
static int apply_ids(struct particles *pt, size_t first, struct id_line *ids, size_t n, const char *path,
                     struct params *errs)
{
    struct id_line *sorted = util_calloc(n ? n : 1, sizeof *sorted);
    size_t k, n_dup = 0;
    if (!sorted)
        return DEM2D_ERUN;
    if (n)
        memcpy(sorted, ids, n * sizeof *ids);
    qsort(sorted, n, sizeof *sorted, cmp_id_line);
    for (k = 1; k < n; k++)
        if (sorted[k].id == sorted[k - 1].id && n_dup++ < MAX_REPORTED)
            params_error(errs, path, sorted[k].line, NULL, "id", "id %lld is also on line %d",
                         (long long)sorted[k].id, sorted[k - 1].line);
    if (!n_dup)
        for (k = 0; k < n; k++) {
            pt->id[first + k] = ids[k].id;
            if (ids[k].id >= pt->next_id)
                pt->next_id = ids[k].id + 1;
        }
    free(sorted);
    return n_dup ? DEM2D_EINPUT : DEM2D_OK;
}

static int parse_number(const char *s, double *x)
{
    char *end;
    errno = 0;
    *x = strtod(s, &end);
    return end != s && *end == '\0' && isfinite(*x) && errno != ERANGE;
}

int setup_place(const struct domain_params *dom, double *x, double *y, double r)
{
    if (dom->periodic_x)
        *x = util_wrap(*x, dom->xmin, dom->xmax);
    else if (*x - r < dom->xmin || *x + r > dom->xmax)
        return 0;
    if (dom->periodic_y)
        *y = util_wrap(*y, dom->ymin, dom->ymax);
    else if (*y - r < dom->ymin || *y + r > dom->ymax)
        return 0;
    return 1;
}

int setup_read_csv(struct particles *pt, const struct materials *mt, const struct params *prm, const char *path,
                   struct params *errs)
{
    const struct domain_params *dom = params_domain(prm);
    FILE *f = fopen(path, "r");
    char *line = NULL, *field[COL_N + 1];
    size_t cap = 0, n_fields = 0, k, n_bad = 0, n_rows = 0, first = pt->n, cap_ids = 0;
    int col_of[COL_N], line_no = 0, rc = DEM2D_OK, have_header = 0;
    struct id_line *ids = NULL;
    ssize_t got;

    for (k = 0; k < COL_N; k++)
        col_of[k] = -1;
    if (!f) {
        params_error(errs, path, 0, NULL, NULL, "cannot open particle file: %s", strerror(errno));
        return DEM2D_EINPUT;
    }
    while ((got = getline(&line, &cap, f)) != -1) {
        char *t;
        line_no++;
        if ((size_t)got != strlen(line)) {
            params_error(errs, path, line_no, NULL, NULL, "NUL byte in line");
            n_bad++;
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
            double v[COL_N] = {0};
            int material = -1, motion = MOTION_FREE, group = -1, ok = 1;
            int64_t id = 0;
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
                    material = materials_find(mt, s);
                    if (material < 0) {
                        if (n_bad++ < MAX_REPORTED)
                            params_error(errs, path, line_no, NULL, "material", "unknown material '%s'", s);
                        ok = 0;
                    }
                } else if (k == COL_MOTION) {
                    if (strcmp(s, "free") == 0)
                        motion = MOTION_FREE;
                    else if (strcmp(s, "fixed") == 0)
                        motion = MOTION_FIXED;
                    else if (strcmp(s, "prescribed") == 0)
                        motion = MOTION_PRESCRIBED;
                    else {
                        if (n_bad++ < MAX_REPORTED)
                            params_error(errs, path, line_no, NULL, "motion",
                                         "'%s' is not a motion (allowed: free, fixed, prescribed)", s);
                        ok = 0;
                    }
                } else if (k == COL_GROUP) {
                    group = *s ? setup_group_index(prm, s) : -1;
                    if (*s && group < 0) {
                        if (n_bad++ < MAX_REPORTED)
                            params_error(errs, path, line_no, NULL, "group",
                                         "unknown group '%s' (no [group.%s] section)", s, s);
                        ok = 0;
                    }
                } else if (k == COL_ID) {
                    if (!parse_id(s, &id)) {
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
            if (!setup_place(dom, &v[COL_X], &v[COL_Y], v[COL_RADIUS])) {
                if (n_bad++ < MAX_REPORTED)
                    params_error(errs, path, line_no, NULL, NULL,
                                 "disk at (%s, %s) with radius %s reaches outside the domain through a wall",
                                 field[col_of[COL_X]], field[col_of[COL_Y]], field[col_of[COL_RADIUS]]);
                continue;
            }
            if (n_bad == 0 && particles_add(pt, v[COL_X], v[COL_Y], v[COL_RADIUS], material, motion, v[COL_VX],
                                            v[COL_VY], v[COL_OMEGA]) != DEM2D_OK) {
                rc = DEM2D_ERUN;
                break;
            }
            if (n_bad == 0)
                pt->group[pt->n - 1] = group;
            if (col_of[COL_ID] >= 0) {
                if (n_rows == cap_ids) {
                    struct id_line *q = util_realloc(ids, cap_ids ? 2 * cap_ids : 256, sizeof *q);
                    if (!q) {
                        rc = DEM2D_ERUN;
                        break;
                    }
                    ids = q;
                    cap_ids = cap_ids ? 2 * cap_ids : 256;
                }
                ids[n_rows].id = id;
                ids[n_rows].line = line_no;
            }
            n_rows++;
        }
    }
    if (rc == DEM2D_OK && ferror(f)) {
        params_error(errs, path, 0, NULL, NULL, "read error: %s", strerror(errno));
        rc = DEM2D_EINPUT;
    }
    free(line);
    fclose(f);
    if (rc == DEM2D_OK && n_bad == 0 && n_rows > 0 && col_of[COL_ID] >= 0)
        rc = apply_ids(pt, first, ids, n_rows, path, errs);
    free(ids);
    if (rc != DEM2D_OK)
        return rc;
    if (!have_header) {
        params_error(errs, path, 0, NULL, NULL, "empty particle file (no header x,y,radius,material)");
        return DEM2D_EINPUT;
    }
    if (n_bad > MAX_REPORTED)
        params_error(errs, path, 0, NULL, NULL, "%zu more bad rows not shown", n_bad - MAX_REPORTED);
    if (n_bad)
        return DEM2D_EINPUT;
    if (n_rows == 0) {
        params_error(errs, path, 0, NULL, NULL, "no particle rows after the header");
        return DEM2D_EINPUT;
    }
    return DEM2D_OK;
}

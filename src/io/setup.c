/** @file setup.c
 * The set-up of the initial system (setup.h): its sources in order, the
 * numbering of disks without ids, and the checks of the whole set. */
#include "setup_internal.h"

#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include "dem2d/neighbours.h"

int setup_group_index(const struct params *prm, const char *name)
{
    size_t k;
    for (k = 0; k < params_count(prm, SECTION_GROUP); k++)
        if (strcmp(params_nth(prm, SECTION_GROUP, k)->sub[0], name) == 0)
            return (int)k;
    return -1;
}

int setup_place(const struct domain_params *dom, double tol, double *x, double *y, double r, double *excess)
{
    double out = 0;
    if (dom->periodic_x)
        *x = util_wrap(*x, dom->xmin, dom->xmax);
    else
        out = fmax(dom->xmin - (*x - r), *x + r - dom->xmax);
    if (dom->periodic_y)
        *y = util_wrap(*y, dom->ymin, dom->ymax);
    else
        out = fmax(out, fmax(dom->ymin - (*y - r), *y + r - dom->ymax));
    *excess = out;
    return !(out > tol * r);
}

int setup_check_range(struct params *prm, double range)
{
    const struct domain_params *d = params_domain(prm);
    double lx = d->xmax - d->xmin, ly = d->ymax - d->ymin;
    if ((d->periodic_x && 2 * range > lx) || (d->periodic_y && 2 * range > ly)) {
        params_error(prm, prm->path, 0, "domain", NULL,
                     "a periodic side (%g x %g m) is shorter than twice the largest interaction range %g m "
                     "(cutoff_factor * 2 * largest radius + skin): enlarge the box or lower cutoff_factor",
                     lx, ly, range);
        return DEM2D_EINPUT;
    }
    return DEM2D_OK;
}

/* ------------------------------------------------------------ sources */

int setup_source(struct setup *su, const char *file, const char *section, int line)
{
    if (su->n_sources == su->cap_sources) {
        size_t cap = su->cap_sources ? 2 * su->cap_sources : 8;
        struct setup_source *q = util_realloc(su->sources, cap, sizeof *q);
        if (!q)
            return -1;
        su->sources = q;
        su->cap_sources = cap;
    }
    su->sources[su->n_sources].file = file;
    su->sources[su->n_sources].section = section;
    su->sources[su->n_sources].line = line;
    return (int)su->n_sources++;
}

const char *setup_path(struct setup *su, const char *file)
{
    struct textbuf path = {0};
    char **q = util_realloc(su->paths, su->n_paths + 1, sizeof *q);
    if (!q)
        return NULL;
    su->paths = q;
    textbuf_printf(&path, "%s%s", file[0] == '/' ? "" : su->prm->base_dir, file);
    if (path.failed) {
        textbuf_free(&path);
        return NULL;
    }
    su->paths[su->n_paths++] = path.s;
    return path.s;
}

int setup_add(struct setup *su, const struct particle_spec *s, int source, int line, int motion_given)
{
    size_t i = su->p->n;
    if (i == su->cap) {
        size_t cap = su->cap ? 2 * su->cap : 1024;
        int32_t *a = util_realloc(su->source, cap, sizeof *a), *b;
        unsigned char *c;
        if (!a)
            return DEM2D_ERUN;
        su->source = a;
        if (!(b = util_realloc(su->line, cap, sizeof *b)))
            return DEM2D_ERUN;
        su->line = b;
        if (!(c = util_realloc(su->motion_given, cap, sizeof *c)))
            return DEM2D_ERUN;
        su->motion_given = c;
        su->cap = cap;
    }
    if (particles_append(su->p, su->mt, s) != DEM2D_OK)
        return DEM2D_ERUN;
    su->source[i] = source;
    su->line[i] = line;
    su->motion_given[i] = (unsigned char)motion_given;
    return DEM2D_OK;
}

void setup_report(struct setup *su, size_t i, const char *key, const char *fmt, ...)
{
    const struct setup_source *s = &su->sources[su->source[i]];
    char msg[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    params_error(su->prm, s->file, s->section ? s->line : su->line[i], s->section, key, "%s", msg);
}

/* "line 7", "line 7 of other.csv" or "a disk of [particles.lattice]": where
 * particle j came from, seen from particle i's source. */
static void origin_text(const struct setup *su, size_t i, size_t j, char *out, size_t size)
{
    const struct setup_source *s = &su->sources[su->source[j]];
    if (s->section)
        snprintf(out, size, "a disk of [%s]", s->section);
    else if (su->line[j] <= 0) /* an earlier run's file: no lines */
        snprintf(out, size, "a disk of %s", s->file);
    else if (su->source[i] == su->source[j])
        snprintf(out, size, "line %d", (int)su->line[j]);
    else
        snprintf(out, size, "line %d of %s", (int)su->line[j], s->file);
}

/* ----------------------------------------------------------- resources */

/* How many disks a block will hold, about (from its region, spacing or
 * count; a file block by its size, at least 16 bytes a row). */
static double block_estimate(struct setup *su, const struct param_section *ps)
{
    const struct block_params *b = ps->data;
    struct stat st;
    const char *path;
    if (b->generator == GENERATOR_HEX) {
        double h = b->spacing * sqrt(3.0) / 2.0;
        return (floor((b->xmax - b->xmin) / b->spacing) + 1.0) * (floor((b->ymax - b->ymin) / h) + 1.0);
    }
    if (b->generator == GENERATOR_RANDOM)
        return (double)b->count;
    path = b->file ? setup_path(su, b->file) : NULL;
    return path && stat(path, &st) == 0 ? (double)st.st_size / 16.0 : 0.0;
}

double setup_memory_available(void)
{
    double avail = INFINITY;
    struct rlimit rl;
    FILE *f = fopen("/proc/meminfo", "r");
    if (f) {
        char line[256];
        double kb;
        while (fgets(line, sizeof line, f))
            if (sscanf(line, "MemAvailable: %lf kB", &kb) == 1)
                avail = kb * 1024.0;
        fclose(f);
    }
    if (!isfinite(avail))
        avail = (double)sysconf(_SC_PHYS_PAGES) * (double)sysconf(_SC_PAGESIZE);
    if (getrlimit(RLIMIT_AS, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY && (double)rl.rlim_cur < avail)
        avail = (double)rl.rlim_cur;
    return avail;
}

/* Refuse, before anything is allocated for them, blocks that would need
 * more particles than the lists can index or more memory than there is.
 * The estimate per disk: its fields (about 200 bytes) and its half of the
 * neighbour-list entries within the largest cutoff plus the skin (taken as
 * 0.3 of the reach) at the blocks' mean density (4 bytes each), twice over
 * for list building. */
static int check_resources(struct setup *su)
{
    const struct params *prm = su->prm;
    const struct domain_params *d = su->dom;
    const struct particles *p = su->p;
    size_t k, nb = params_count(prm, SECTION_BLOCK);
    double n = (double)p->n, rmax = 0, area = (d->xmax - d->xmin) * (d->ymax - d->ymin), bytes, avail, reach;
    for (k = 0; k < nb; k++) {
        const struct param_section *ps = params_nth(prm, SECTION_BLOCK, k);
        const struct block_params *b = ps->data;
        double r = b->generator == GENERATOR_HEX ? b->radius : b->radius_max;
        n += block_estimate(su, ps);
        rmax = r > rmax ? r : rmax;
    }
    for (k = 0; k < p->n; k++)
        rmax = p->radius[k] > rmax ? p->radius[k] : rmax;
    reach = 2.0 * rmax * su->mt->max_cutoff_factor * 1.3;
    bytes = n * (SETUP_BYTES_PER_DISK + 2.0 * 4.0 * 0.5 * DEM2D_PI * reach * reach * (area > 0 ? n / area : 0.0));
    avail = setup_memory_available();
    if (n > (double)NEIGHBOURS_MAX_PARTICLES || bytes > avail) {
        const struct param_section *ps = nb ? params_nth(prm, SECTION_BLOCK, 0) : params_nth(prm, SECTION_RUN, 0);
        char extra[128] = "";
        if (bytes > avail)
            snprintf(extra, sizeof extra, " (available: %.3g GiB)", avail / 1073741824.0);
        params_error(su->prm, prm->path, ps->line, ps->name, NULL,
                     "the configuration asks for about %.3g particles and %.3g GiB of memory; %s%s", n,
                     bytes / 1073741824.0,
                     n > (double)NEIGHBOURS_MAX_PARTICLES ? "dem2d indexes at most 268435455 particles"
                                                          : "more than the machine has available",
                     extra);
        return DEM2D_EINPUT;
    }
    return DEM2D_OK;
}

/* ------------------------------------------------------ checks of the set */

/* Every id once. Only given ids can repeat (the counter's are new); each
 * repeat is reported at the later disk, naming the earlier one. */
#define MAX_REPORTED 20
static int check_ids(struct setup *su)
{
    const struct particles *p = su->p;
    size_t k, n = p->n, n_dup = 0, *by = util_calloc(n ? n : 1, sizeof *by);
    if (!by || particles_sort_ids(p->id, n, by) != DEM2D_OK) {
        free(by);
        return DEM2D_ERUN;
    }
    for (k = 1; k < n; k++)
        if (p->id[by[k]] == p->id[by[k - 1]] && n_dup++ < MAX_REPORTED) {
            char where[512];
            origin_text(su, by[k], by[k - 1], where, sizeof where);
            setup_report(su, by[k], "id", "id %lld is also on %s", (long long)p->id[by[k]], where);
        }
    if (n_dup > MAX_REPORTED)
        params_hidden(su->prm, su->prm->path, n_dup - MAX_REPORTED, "repeated ids");
    free(by);
    return n_dup ? DEM2D_EINPUT : DEM2D_OK;
}

static const char *const motion_names[] = {"free", "fixed", "prescribed"};

/* A group's disks move as the group says; a source that gave another
 * motion for one of them contradicts it. Every group has a disk. */
static int apply_groups(struct setup *su)
{
    struct particles *p = su->p;
    size_t k, i, n_groups = params_count(su->prm, SECTION_GROUP), n_bad = 0;
    size_t *members = util_calloc(n_groups, sizeof *members);
    int rc = DEM2D_OK;
    if (!members)
        return DEM2D_ERUN;
    for (i = 0; i < p->n; i++) {
        const struct param_section *gs;
        int want;
        if (p->group[i] < 0)
            continue;
        gs = params_nth(su->prm, SECTION_GROUP, (size_t)p->group[i]);
        /* enum group_motion and enum motion_kind agree on free, fixed, prescribed */
        want = ((const struct group_params *)gs->data)->motion;
        members[p->group[i]]++;
        if (su->motion_given[i] && p->motion[i] != want) {
            if (n_bad++ < MAX_REPORTED)
                setup_report(su, i, "motion", "'%s' contradicts [%s] motion = %s", motion_names[p->motion[i]],
                             gs->name, motion_names[want]);
            continue;
        }
        p->motion[i] = want;
    }
    if (n_bad > MAX_REPORTED)
        params_hidden(su->prm, su->prm->path, n_bad - MAX_REPORTED, "contradicting motions");
    for (k = 0; k < n_groups; k++)
        if (members[k] == 0) {
            const struct param_section *gs = params_nth(su->prm, SECTION_GROUP, k);
            params_error(su->prm, su->prm->path, gs->line, gs->name, NULL,
                         "no particle belongs to the group (use a block's group key or the CSV column group)");
            rc = DEM2D_EINPUT;
        }
    free(members);
    return n_bad ? DEM2D_EINPUT : rc;
}

/* Do disks i and j act on each other? (The lists leave out pairs of two
 * fixed disks and pairs inside one prescribed group, and a law may be none.) */
static int interact(const struct setup *su, size_t i, size_t j)
{
    const struct particles *p = su->p;
    if (p->motion[i] == MOTION_FIXED && p->motion[j] == MOTION_FIXED)
        return 0;
    if (p->motion[i] == MOTION_PRESCRIBED && p->group[i] >= 0 && p->group[i] == p->group[j])
        return 0;
    return materials_law(su->mt, p->material[i], p->material[j])->kind != PAIR_NONE;
}

/* ----------------------------------------------- scales the run can compute */

/* A positive double whose square (a product of two such, as a contact of
 * two stiffnesses in series takes) is finite and normal. */
static int squarable(double x)
{
    return x >= 1.4916681462400413e-154 && x <= 1.3407807929942596e+154;
}

static int normal_positive(double x)
{
    return isfinite(x) && x >= DBL_MIN;
}

/* What the run derives from each disk, every one finite and non-zero: its
 * mass and moment of inertia, its contact stiffness (kn, or the Mie
 * spring's) and shear stiffness as a contact of two such disks takes them,
 * and the critical time step sqrt(m / k) of each (MODEL.md 7); and the cell
 * list's box over the smallest diameter, a count of cells. An input off
 * this scale (a radius of 1e300 m or 1e-300 m, a density of 1e300 kg/m^3)
 * would give infinities or zeros, then NaN, at the first step. */
static int check_scales(struct setup *su)
{
    const struct particles *p = su->p;
    const struct domain_params *d = su->dom;
    size_t i, n_bad = 0, i_min = 0;
    for (i = 0; i < p->n; i++) {
        const struct material *m = &su->mt->m[p->material[i]];
        double r = p->radius[i], k = materials_disk_kn(m, r), kr = m->ks * r * r;
        char what[256] = "";
        if (r < p->radius[i_min])
            i_min = i;
        if (!normal_positive(p->mass[i]))
            snprintf(what, sizeof what, "a mass of %g kg (density %g kg/m^3 * pi r^2)", p->mass[i], m->density);
        else if (m->rotation && !normal_positive(p->inertia[i]))
            snprintf(what, sizeof what, "a moment of inertia of %g kg m^2 (m r^2 / 2)", p->inertia[i]);
        else if (k != 0 && !squarable(k))
            snprintf(what, sizeof what, "a normal stiffness of %g N/m (%s), beyond what a contact of two computes",
                     k, m->kn > 0 ? "kn" : "stiffness_factor * 42 gamma * correction / (2 r)");
        else if (m->ks != 0 && !squarable(m->ks))
            snprintf(what, sizeof what, "a shear stiffness of %g N/m (ks), beyond what a contact of two computes",
                     m->ks);
        else if (k != 0 && !normal_positive(p->mass[i] / k))
            snprintf(what, sizeof what, "a critical time step sqrt(m / k) of sqrt(%g kg / %g N/m)", p->mass[i], k);
        else if (m->rotation && kr != 0 && !normal_positive(p->inertia[i] / kr))
            snprintf(what, sizeof what, "a critical time step of its spin sqrt(I / (ks r^2)) of sqrt(%g / %g) s",
                     p->inertia[i], kr);
        else
            continue;
        if (n_bad++ < MAX_REPORTED)
            setup_report(su, i, NULL,
                         "the disk of radius %g m (material %s) has %s: the run cannot compute it (a radius, density "
                         "or stiffness far off any physical scale)",
                         r, m->name, what);
    }
    if (n_bad > MAX_REPORTED)
        params_hidden(su->prm, su->prm->path, n_bad - MAX_REPORTED, "disks off scale");
    if (n_bad)
        return DEM2D_EINPUT;
    /* the cells are at least a diameter wide (cells.h), so the smallest
     * disk bounds their count per side */
    if (p->n > 0 && (!isfinite((d->xmax - d->xmin) / (2 * p->radius[i_min])) ||
                     !isfinite((d->ymax - d->ymin) / (2 * p->radius[i_min])))) {
        setup_report(su, i_min, NULL,
                     "the domain (%g x %g m) over the diameter of this disk (%g m) is more cells than a double "
                     "counts: shrink the domain or enlarge the disks",
                     d->xmax - d->xmin, d->ymax - d->ymin, 2 * p->radius[i_min]);
        return DEM2D_EINPUT;
    }
    return DEM2D_OK;
}

struct centre {
    double x, y;
    size_t i;
};

static int cmp_centre(const void *a, const void *b)
{
    const struct centre *u = a, *v = b;
    if (u->x != v->x)
        return (u->x > v->x) - (u->x < v->x);
    if (u->y != v->y)
        return (u->y > v->y) - (u->y < v->y);
    return (u->i > v->i) - (u->i < v->i);
}

/* Two disks that act on each other on one centre have no direction between
 * them: the Mie force is not finite there and a contact has no normal. */
static int check_coincident(struct setup *su)
{
    const struct particles *p = su->p;
    size_t n = p->n, k, m, n_bad = 0;
    struct centre *c = util_calloc(n, sizeof *c);
    if (!c)
        return DEM2D_ERUN;
    for (k = 0; k < n; k++) {
        c[k].x = p->x[k];
        c[k].y = p->y[k];
        c[k].i = k;
    }
    qsort(c, n, sizeof *c, cmp_centre);
    for (k = 0; k < n; k = m) {
        size_t a, b;
        for (m = k + 1; m < n && c[m].x == c[k].x && c[m].y == c[k].y; m++)
            ;
        /* each disk is reported once, with the first earlier one it acts on;
         * past the reported ones it is compared with the first of its centre
         * alone, so that a million copies of one row cost no more than a sort */
        for (a = k + 1; a < m; a++)
            for (b = k; b < (n_bad < MAX_REPORTED ? a : k + 1); b++) {
                size_t i = c[a].i, j = c[b].i;
                char where[512];
                if (!interact(su, i, j))
                    continue;
                if (n_bad++ < MAX_REPORTED) {
                    origin_text(su, i, j, where, sizeof where);
                    setup_report(su, i, NULL, "the disk at (%.17g, %.17g) has the same centre as the disk of %s: "
                                 "two disks that act on each other need a distance between them",
                                 p->x[i], p->y[i], where);
                }
                break;
            }
    }
    if (n_bad > MAX_REPORTED)
        params_hidden(su->prm, su->prm->path, n_bad - MAX_REPORTED, "disks on a shared centre");
    free(c);
    return n_bad ? DEM2D_EINPUT : DEM2D_OK;
}

/* --------------------------------------------------------------- build */

static void setup_free(struct setup *su)
{
    size_t k;
    free(su->source);
    free(su->line);
    free(su->motion_given);
    free(su->sources);
    for (k = 0; k < su->n_paths; k++)
        free(su->paths[k]);
    free(su->paths);
    if (su->rng)
        gsl_rng_free(su->rng);
}

int setup_particles(struct particles *p, struct contacts *ct, const struct materials *mt, const struct walls *ws,
                    struct params *prm)
{
    const struct particles_params *pp = params_nth(prm, SECTION_PARTICLES, 0)->data;
    struct setup su;
    size_t k;
    int rc = DEM2D_OK;

    memset(&su, 0, sizeof su);
    su.p = p;
    su.ct = ct;
    su.mt = mt;
    su.ws = ws;
    su.prm = prm;
    su.dom = params_domain(prm);
    su.tol = pp->edge_tolerance;
    /* the generators' random numbers (random fills, velocities): seeded, so
     * that the same configuration gives the same system bit for bit */
    if (!(su.rng = gsl_rng_alloc(gsl_rng_mt19937)))
        return DEM2D_ERUN;
    gsl_rng_set(su.rng, (unsigned long)params_run(prm)->seed);
    if (pp->from) {
        const char *path = setup_path(&su, pp->from);
        rc = path ? setup_from(&su, path) : DEM2D_ERUN;
    }
    if (rc == DEM2D_OK && pp->file) {
        const char *path = setup_path(&su, pp->file);
        rc = path ? setup_read_csv(&su, path) : DEM2D_ERUN;
    }
    if (rc == DEM2D_OK)
        rc = check_resources(&su);
    for (k = 0; k < params_count(prm, SECTION_BLOCK) && rc == DEM2D_OK; k++)
        rc = setup_generate(&su, params_nth(prm, SECTION_BLOCK, k));
    if (rc == DEM2D_OK)
        rc = check_scales(&su);
    if (rc == DEM2D_OK) {
        particles_number(p);
        rc = check_ids(&su);
    }
    if (rc == DEM2D_OK)
        rc = apply_groups(&su);
    if (rc == DEM2D_OK)
        rc = check_coincident(&su);
    setup_free(&su);
    return rc;
}

/** @file setup.c
 * The set-up of the initial system (setup.h): its sources in order, the
 * numbering of disks without ids, and the checks of the whole set. */
#include "setup_internal.h"

#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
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

int setup_box_problem(const struct domain_params *dom, const struct particles *p, const struct materials *mt,
                      double skin, char *why, size_t size)
{
    double range = neighbours_range(p, mt), contact = neighbours_contact_range(p, mt);
    if (range < 0 || contact < 0)
        return -1;
    return neighbours_check_box(dom, range + skin, contact > 0 ? contact + skin : 0, p->n, why, size);
}

int setup_check_range(struct params *prm, const struct particles *p, const struct materials *mt, double skin)
{
    const struct domain_params *d = params_domain(prm);
    char why[512];
    int rc = setup_box_problem(d, p, mt, skin, why, sizeof why);
    if (rc < 0)
        return DEM2D_ERUN;
    if (rc > 0) {
        /* the key that made the shorter side periodic (one of them is, for a rule to break) */
        int x = d->periodic_x && (!d->periodic_y || d->xmax - d->xmin <= d->ymax - d->ymin);
        params_key_error(prm, params_nth(prm, SECTION_DOMAIN, 0), x ? "periodic_x" : "periodic_y", "%s", why);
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
    if (b->generator == GENERATOR_EXPAND) {
        double n, rmax;
        setup_expand_estimate(ps, &n, &rmax);
        return n;
    }
    if (b->generator == GENERATOR_SHELLS)
        return 1.5 * (double)b->shells * (double)(b->shells + 1) + 1.0;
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
        double r = b->generator == GENERATOR_HEX || b->generator == GENERATOR_SHELLS ? b->radius : b->radius_max,
               n_expand;
        if (b->generator == GENERATOR_EXPAND)
            setup_expand_estimate(ps, &n_expand, &r);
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
 * the critical time step sqrt(m / k) of each (docs/model.md §9) and its kinetic
 * energy; and the cell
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
        else if (!isfinite(0.5 * p->mass[i] * (p->vx[i] * p->vx[i] + p->vy[i] * p->vy[i]) +
                           0.5 * p->inertia[i] * p->omega[i] * p->omega[i]))
            snprintf(what, sizeof what, "a kinetic energy that is not finite (velocity (%g, %g) m/s, spin %g 1/s)",
                     p->vx[i], p->vy[i], p->omega[i]);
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

/* ------------------------------------------------------- near-coincident */

/* Two disks that act on each other must have a direction between them:
 * on one centre the Mie force is not finite and a contact has no normal,
 * and a little apart the contact spring is at its full compression, pushing
 * along a direction that rounding sets. Disks are near-coincident when
 * their centres are closer than SETUP_NEAR times the smaller radius. The
 * check is O(N) in time and memory: a hash grid per size level (radii
 * within a factor of two), cells of 2 SETUP_NEAR times the level's
 * smallest radius, which every near pair of the level shares or neighbours;
 * each disk looks in the 3 x 3 cells around it on every level present and
 * then joins its own level's cell. Disks in a cell that are not near each
 * other are at least half a cell apart, so a cell holds at most 9 of them
 * (more only with pairs that do not act on each other, and it keeps
 * CELL_CAP), and the first near pair found ends the check. */
#define LEVELS 32
#define CELL_CAP 16
#define NONE UINT32_MAX

struct grid_slot {
    int64_t cx, cy;
    uint32_t head;      /* the first disk of the cell, NONE: the slot is free */
    uint8_t level, count;
};

struct near_grid {
    struct grid_slot *slot;
    size_t mask;        /* slots - 1 */
    uint32_t *next;     /* per disk: the next disk of its cell */
    double sx[LEVELS], sy[LEVELS];   /* cell sides; along a periodic axis a whole fraction of it */
    double lx, ly;
    int64_t nx[LEVELS], ny[LEVELS];  /* cells along a periodic axis (0: do not wrap) */
};

static size_t slot_of(const struct near_grid *g, int level, int64_t cx, int64_t cy)
{
    uint64_t h = (uint64_t)cx * 0x9E3779B97F4A7C15u ^ (uint64_t)cy * 0xC2B2AE3D27D4EB4Fu ^ (uint64_t)level;
    size_t k = (size_t)(h ^ (h >> 29)) & g->mask;
    while (g->slot[k].head != NONE &&
           !(g->slot[k].level == level && g->slot[k].cx == cx && g->slot[k].cy == cy))
        k = (k + 1) & g->mask;
    return k;
}

/* The cell index of a coordinate, kept far from the limits of int64. */
static int64_t cell_index(double offset, double side)
{
    double q = floor(offset / side);
    return q < -4e18 ? (int64_t)-4e18 : q > 4e18 ? (int64_t)4e18 : (int64_t)q;
}

/* A cell index along an axis of n cells that wraps (0: it does not). */
static int64_t wrap_cell(int64_t c, int64_t n)
{
    return n == 0 ? c : c < 0 ? c + n : c >= n ? c - n : c;
}

static void cell_of(const struct near_grid *g, const struct domain_params *d, int m, double x, double y, int64_t *cx,
                    int64_t *cy)
{
    *cx = cell_index(x - d->xmin, g->sx[m]);
    *cy = cell_index(y - d->ymin, g->sy[m]);
    /* a position rounding to the box's end is in the last cell */
    if (g->nx[m] && *cx >= g->nx[m])
        *cx = g->nx[m] - 1;
    if (g->ny[m] && *cy >= g->ny[m])
        *cy = g->ny[m] - 1;
}

static int check_coincident(struct setup *su)
{
    const struct particles *p = su->p;
    const struct domain_params *d = su->dom;
    size_t n = p->n, i, slots = 64;
    struct near_grid g;
    unsigned char *level;
    uint32_t present = 0;
    double rmin = INFINITY;
    int m, rc = DEM2D_OK;

    if (n < 2)
        return DEM2D_OK;
    memset(&g, 0, sizeof g);
    while (slots < n + n / 2)
        slots *= 2;
    g.slot = util_calloc(slots, sizeof *g.slot);
    g.next = util_calloc(n, sizeof *g.next);
    level = util_calloc(n, 1);
    if (!g.slot || !g.next || !level) {
        free(g.slot);
        free(g.next);
        free(level);
        return DEM2D_ERUN;
    }
    g.mask = slots - 1;
    for (i = 0; i < slots; i++)
        g.slot[i].head = NONE;
    for (i = 0; i < n; i++)
        rmin = p->radius[i] < rmin ? p->radius[i] : rmin;
    for (i = 0; i < n; i++) {
        level[i] = (unsigned char)fmin(LEVELS - 1, floor(log2(p->radius[i] / rmin)));
        present |= (uint32_t)1 << level[i];
    }
    g.lx = d->xmax - d->xmin;
    g.ly = d->ymax - d->ymin;
    for (m = 0; m < LEVELS; m++) {
        double side = 2.0 * SETUP_NEAR * ldexp(rmin, m);
        /* along a periodic axis (positions wrapped into [min, max)) whole
         * cells span the box, so that the cell past the last is the first */
        g.nx[m] = d->periodic_x && g.lx / side < 1e15 ? (int64_t)fmax(1.0, floor(g.lx / side)) : 0;
        g.ny[m] = d->periodic_y && g.ly / side < 1e15 ? (int64_t)fmax(1.0, floor(g.ly / side)) : 0;
        g.sx[m] = g.nx[m] ? g.lx / (double)g.nx[m] : side;
        g.sy[m] = g.ny[m] ? g.ly / (double)g.ny[m] : side;
    }
    for (i = 0; i < n && rc == DEM2D_OK; i++) {
        size_t k;
        for (m = 0; m < LEVELS && rc == DEM2D_OK; m++) {
            int64_t cx, cy;
            int dx, dy;
            if (!((present >> m) & 1))
                continue;
            cell_of(&g, d, m, p->x[i], p->y[i], &cx, &cy);
            for (dy = -1; dy <= 1 && rc == DEM2D_OK; dy++)
                for (dx = -1; dx <= 1 && rc == DEM2D_OK; dx++) {
                    uint32_t j;
                    k = slot_of(&g, m, wrap_cell(cx + dx, g.nx[m]), wrap_cell(cy + dy, g.ny[m]));
                    for (j = g.slot[k].head; j != NONE; j = g.next[j]) {
                        double ex = p->x[i] - p->x[j], ey = p->y[i] - p->y[j], dist, rs;
                        char where[512];
                        if (d->periodic_x)
                            ex -= g.lx * nearbyint(ex / g.lx);
                        if (d->periodic_y)
                            ey -= g.ly * nearbyint(ey / g.ly);
                        dist = hypot(ex, ey);
                        rs = fmin(p->radius[i], p->radius[j]);
                        if (!(dist < SETUP_NEAR * rs) || !interact(su, i, j))
                            continue;
                        origin_text(su, i, j, where, sizeof where);
                        if (dist == 0)
                            setup_report(su, i, NULL,
                                         "the disk at (%.17g, %.17g) has the same centre as the disk of %s: two "
                                         "disks that act on each other need a distance between them",
                                         p->x[i], p->y[i], where);
                        else
                            setup_report(su, i, NULL,
                                         "the disk at (%.17g, %.17g) is %.3g m from the centre of the disk of %s, "
                                         "less than %g of the smaller radius (%g m): two disks that act on each "
                                         "other need a distance between them that sets the direction of their force",
                                         p->x[i], p->y[i], dist, where, SETUP_NEAR, rs);
                        rc = DEM2D_EINPUT;
                        break;
                    }
                }
        }
        if (rc != DEM2D_OK)
            break;
        {
            int64_t cx, cy;
            m = level[i];
            cell_of(&g, d, m, p->x[i], p->y[i], &cx, &cy);
            k = slot_of(&g, m, cx, cy);
            if (g.slot[k].head == NONE) {
                g.slot[k].cx = cx;
                g.slot[k].cy = cy;
                g.slot[k].level = (uint8_t)m;
                g.slot[k].count = 0;
            }
        }
        if (g.slot[k].count < CELL_CAP) {
            g.next[i] = g.slot[k].head;
            g.slot[k].head = (uint32_t)i;
            g.slot[k].count++;
        }
    }
    free(g.slot);
    free(g.next);
    free(level);
    return rc;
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
                    struct params *prm, struct textbuf *notes)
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
    su.notes = notes;
    /* the generators' random numbers (random fills, packings, velocities): seeded, so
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

/** @file growth_book.c
 * The energy that growth, splits and decay put in at fixed positions
 * (growth.h, docs/model.md "Growth's energy"): the state of the disks
 * before the step's changes, then, after them, the pair, wall, edge and
 * gravity energy of every disk they changed, before and after.
 *
 * The pairs of the disks that were there before come from the neighbour
 * lists of the step, through the kernel set's booking kernel (kernels.h),
 * when the lists still hold every pair within reach at both radii (the
 * lists' own rule, neighbours_stale, with each disk's larger radius); the
 * pairs of a split's children, and every pair when the lists do not
 * cover, through a grid of all the disks made for the booking. */
#include "dem2d/growth.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dem2d/kernels.h"
#include "dem2d/neighbours.h"
#include "dem2d/pair.h"
#include "dem2d/util.h"

void growth_book_free(struct growth_book *b)
{
    int k;
    free(b->r0);
    free(b->m0);
    free(b->motion0);
    free(b->class_of);
    free(b->chg);
    free(b->rn);
    free(b->rb);
    free(b->e);
    free(b->piece);
    for (k = 0; k < GROWTH_BOOK_CLASSES; k++)
        disk_grid_free(&b->grid[k]);
    memset(b, 0, sizeof *b);
}

/* *a to room for cap doubles (its contents kept). */
static int resize_doubles(double **a, size_t cap)
{
    double *c = util_realloc(*a, cap, sizeof *c);
    if (!c)
        return DEM2D_ERUN;
    *a = c;
    return DEM2D_OK;
}

int growth_book_begin(struct growth_book *b, const struct particles *p)
{
    size_t i;
    if (p->n > b->cap) {
        size_t cap = p->n + p->n / 2 + 16;
        unsigned char *l0;
        if (resize_doubles(&b->r0, cap) != DEM2D_OK || resize_doubles(&b->m0, cap) != DEM2D_OK)
            return DEM2D_ERUN;
        if (!(l0 = util_realloc(b->motion0, cap, sizeof *l0)))
            return DEM2D_ERUN;
        b->motion0 = l0;
        b->cap = cap;
    }
    b->n = p->n;
    b->version = p->version;
    b->order = p->order;
    memcpy(b->r0, p->radius, p->n * sizeof *b->r0);
    memcpy(b->m0, p->mass, p->n * sizeof *b->m0);
    for (i = 0; i < p->n; i++)
        b->motion0[i] = (unsigned char)p->motion[i];
    return DEM2D_OK;
}

/* A byte a disk for n disks in *a (capacity *cap), grown by half again. */
static int reserve_bytes(unsigned char **a, size_t *cap, size_t n)
{
    unsigned char *c;
    if (n <= *cap)
        return DEM2D_OK;
    if (!(c = util_realloc(*a, n + n / 2 + 16, sizeof *c)))
        return DEM2D_ERUN;
    *a = c;
    *cap = n + n / 2 + 16;
    return DEM2D_OK;
}

static int alive(const struct particles *p, size_t j)
{
    return p->motion[j] != MOTION_DEAD;
}

static int was_alive(const struct growth_book *b, size_t j)
{
    return j < b->n && b->motion0[j] != MOTION_DEAD;
}

/* How disk j moves, or moved before the step killed it. */
static int motion_of(const struct growth_book *b, const struct particles *p, size_t j)
{
    return p->motion[j] == MOTION_DEAD && j < b->n ? (int)b->motion0[j] : (int)p->motion[j];
}

/* A contact or repulsive law's energy between disks of radii ri, rj at
 * distance r > 0, as the contact loop counts it: the normal spring under
 * overlap, and an adhesive law's binding -e there and its tail beyond
 * (docs/model.md §5). */
static double contact_energy(const struct pair_law *law, const struct material *mi, double ri,
                             const struct material *mj, double rj, double r)
{
    double sigma = ri + rj, ell, e = materials_adhesion_energy(law, ri, rj, sigma, &ell), f, w, k;
    if (r < sigma)
        return 0.5 * materials_contact_kn(law, mi, ri, mj, rj) * (sigma - r) * (sigma - r) - e;
    if (e > 0 && r < sigma + ell) {
        pair_adhesion(r - sigma, ell, e, &f, &w, &k);
        return w;
    }
    return 0.0;
}

/* The Mie law's energy with its overlap spring at distance r (1 / r:
 * rinv) within the cutoff for contact distance sigma, as pair_mie_spring
 * (pair.h) gives it. */
static double mie_energy(const struct pair_law *law, double sigma, double r, double rinv)
{
    double g = law->g;
    if (r < sigma)
        return MIE_LAW_W_CORE(g * sigma, law->shift) + MIE_LAW_W_SPRING(law->k_factor * g / sigma, sigma - r);
    {
        double s = sigma * rinv, s2 = s * s, s6 = s2 * s2 * s2, s7 = s6 * s;
        return MIE_LAW_W_MIE(g * sigma, s6, s7, law->shift);
    }
}

/* The energy of disks i and j under their pair law at distance r: Mie
 * with its overlap spring, or a contact law's normal spring (its shear
 * spring is history that a radius does not change), after (radii now,
 * when both live now) minus before (radii r0, when both lived before). */
static double pair_change(const struct growth_book *b, const struct materials *mt, const struct particles *p,
                          size_t i, size_t j, double r2)
{
    const struct pair_law *law = materials_law(mt, p->material[i], p->material[j]);
    int now = alive(p, i) && alive(p, j), before = was_alive(b, i) && was_alive(b, j);
    double r, rinv, w = 0;
    int mi = motion_of(b, p, i), mj = motion_of(b, p, j);
    /* the pairs the lists leave out (neighbours.h), which no force or energy counts */
    if ((mi == MOTION_FIXED && mj == MOTION_FIXED) ||
        (mi == MOTION_PRESCRIBED && p->group[i] >= 0 && p->group[j] == p->group[i]) ||
        (mj == MOTION_PRESCRIBED && p->group[j] >= 0 && p->group[i] == p->group[j]))
        return 0.0;
    if (law->kind == PAIR_MIE) {
        /* the cutoff in r^2, as pair_mie_spring tests it */
        double s1 = p->radius[i] + p->radius[j], s0 = before ? b->r0[i] + b->r0[j] : 0;
        now = now && r2 < law->cutoff2 * s1 * s1;
        before = before && r2 < law->cutoff2 * s0 * s0;
        if (!now && !before)
            return 0.0;
        r = sqrt(r2);
        rinv = 1.0 / r;
        if (now)
            w += mie_energy(law, s1, r, rinv);
        if (before)
            w -= mie_energy(law, s0, r, rinv);
        return w;
    }
    if (law->kind == PAIR_CONTACT || law->kind == PAIR_REPULSIVE) {
        const struct material *mi = &mt->m[p->material[i]], *mj = &mt->m[p->material[j]];
        double s1 = p->radius[i] + p->radius[j], s0 = before ? b->r0[i] + b->r0[j] : 0;
        /* two disks on one centre have no normal: the contact loop skips
         * them; the law reaches cutoff2 sigma^2 (1, or the adhesion's) */
        now = now && r2 < law->cutoff2 * s1 * s1 && r2 > 0;
        before = before && r2 < law->cutoff2 * s0 * s0 && r2 > 0;
        if (!now && !before)
            return 0.0;
        r = sqrt(r2);
        if (now)
            w += contact_energy(law, mi, p->radius[i], mj, p->radius[j], r);
        if (before)
            w -= contact_energy(law, mi, b->r0[i], mj, b->r0[j], r);
    }
    return w;
}

/* Disk i's energy with the walls and the domain's edges at radius r, as
 * walls_forces and the force loop's edges count it (normal springs; a
 * wall's shear spring is history). */
static double wall_energy(const struct walls *ws, const struct materials *mt, const struct domain_params *d,
                          const struct particles *p, size_t i, double r)
{
    const struct material *m = &mt->m[p->material[i]];
    double e = 0, o[4];
    size_t k;
    int a;
    for (k = 0; k < ws->n; k++) {
        const struct wall *w = &ws->w[k];
        double qx, qy, dist2 = walls_gap(w, p->x[i], p->y[i], &qx, &qy), dist, kn;
        if (dist2 >= r * r || dist2 == 0)
            continue;
        dist = sqrt(dist2);
        kn = materials_series(w->kn, materials_disk_kn(m, r));
        e += 0.5 * kn * (r - dist) * (r - dist);
    }
    forces_edge_overlaps(d, p->x[i], p->y[i], r, o);
    for (a = 0; a < 4; a++)
        if (o[a] > 0)
            e += 0.5 * d->wall_stiffness * o[a] * o[a];
    return e;
}

/* The larger of disk i's radii before and after the step: the one its
 * pairs reach with, either way. */
static double reach_radius(const struct growth_book *b, const struct particles *p, size_t i)
{
    return i < b->n && b->r0[i] > p->radius[i] ? b->r0[i] : p->radius[i];
}

/* Did the step change disk i (index after the step)? New (a split's
 * child), killed, or of another radius or mass. */
static int changed(const struct growth_book *b, const struct particles *p, size_t i)
{
    if (i >= b->n)
        return 1;
    if (b->motion0[i] == MOTION_DEAD)
        return 0;
    return p->motion[i] == MOTION_DEAD || p->radius[i] != b->r0[i] || p->mass[i] != b->m0[i];
}

struct book_visit {
    const struct growth_book *b;
    const struct materials *mt;
    const struct domain_params *d;
    size_t i;
    size_t first;     /* the grid books the changed disks from this index on, the lists the rest */
    long kx, ky;      /* images to take beyond the nearest along x, y (a small periodic box), else 0 */
    double reach2;    /* the squared reach of i's pairs with the class visited */
    double sum;       /* energy after - before of the pairs of i */
};

/* Is pair (i, j) booked from j rather than from i? Each pair once: from the
 * smaller index when the grid books both. */
static inline int booked_from_j(const struct book_visit *v, size_t j)
{
    return j < v->i && j >= v->first && v->b->chg[j];
}

/* Pair (i, j) at separation (dx, dy): after - before, half for an image
 * of i itself. */
static void visit_pair(struct book_visit *v, const struct particles *p, size_t j, double dx0, double dy0,
                       double reach2)
{
    const struct growth_book *b = v->b;
    size_t i = v->i;
    double lx = v->d->xmax - v->d->xmin, ly = v->d->ymax - v->d->ymin;
    long a, c;
    if (booked_from_j(v, j))
        return;
    for (a = -v->kx; a <= v->kx; a++)
        for (c = -v->ky; c <= v->ky; c++) {
            double dx = dx0 + (double)a * lx, dy = dy0 + (double)c * ly, r2 = dx * dx + dy * dy, w;
            if ((j == i && a == 0 && c == 0) || r2 >= reach2)
                continue;
            w = pair_change(b, v->mt, p, i, j, r2);
            v->sum += j == i ? 0.5 * w : w;
        }
}

/* A disk of a class's grid near disk i (disk_grid_visit): its pairs with
 * i when it lies within the reach (or, in a small periodic box, always:
 * visit_pair takes every image). */
static inline void visit_near(void *ctx, const struct particles *p, size_t j, double dx, double dy)
{
    struct book_visit *v = ctx;
    double r2;
    if (v->kx || v->ky) {
        visit_pair(v, p, j, dx, dy, INFINITY);
        return;
    }
    /* the common case, visit_pair's with one image: most candidates leave at the first test */
    r2 = dx * dx + dy * dy;
    if (r2 >= v->reach2 || j == v->i || booked_from_j(v, j))
        return;
    v->sum += pair_change(v->b, v->mt, p, v->i, j, r2);
}

/* The disks of one size class, the killed ones at their place. */
struct class_keep { const struct growth_book *b; int k; };

static int keep_class(const void *ctx, const struct particles *p, size_t i)
{
    const struct class_keep *c = ctx;
    (void)p;
    return c->b->class_of[i] == c->k;
}

/* How far the law between material a and a disk of class k reaches, in
 * units of the sum of the radii: the Mie cutoff factor, 1 for a contact
 * law, 0 when no law acts. */
static double reach_factor(const struct growth_book *b, const struct materials *mt, int a, int k)
{
    size_t m;
    double f = 0;
    for (m = 0; m < mt->n; m++) {
        const struct pair_law *law = materials_law(mt, a, (int)m);
        double fm;
        if (!(b->materials[k] & (UINT64_C(1) << (m < 63 ? m : 63))))
            continue;
        fm = law->kind == PAIR_MIE || law->kind == PAIR_CONTACT || law->kind == PAIR_REPULSIVE
                 ? law->cutoff_factor /* a contact law's 1, or its adhesion's reach */
                 : 0.0;
        f = fm > f ? fm : f;
    }
    return f;
}

/* Sort every disk into a size class (radii within a factor of 4, the
 * larger of its radii before and after), each with a grid of its own
 * sized by its own reach: small disks are not searched for in cells made
 * for large grains. */
static int classes_build(struct growth_book *b, const struct particles *p, const struct materials *mt,
                         const struct domain_params *d)
{
    size_t i;
    double rmin = INFINITY;
    int k;
    if (reserve_bytes(&b->class_of, &b->cap_class, p->n) != DEM2D_OK)
        return DEM2D_ERUN;
    for (i = 0; i < p->n; i++) {
        double r = reach_radius(b, p, i);
        rmin = r > 0 && r < rmin ? r : rmin;
    }
    memset(b->rmax, 0, sizeof b->rmax);
    memset(b->materials, 0, sizeof b->materials);
    b->n_classes = 1;
    for (i = 0; i < p->n; i++) {
        double r = reach_radius(b, p, i), q = r > rmin ? log(r / rmin) / log(4.0) : 0;
        int m = p->material[i];
        k = q < GROWTH_BOOK_CLASSES - 1 ? (int)q : GROWTH_BOOK_CLASSES - 1;
        b->class_of[i] = (unsigned char)k;
        b->rmax[k] = r > b->rmax[k] ? r : b->rmax[k];
        b->materials[k] |= UINT64_C(1) << (m < 63 ? m : 63);
        b->n_classes = k + 1 > b->n_classes ? k + 1 : b->n_classes;
    }
    for (k = 0; k < b->n_classes; k++) {
        struct class_keep c;
        double f = 0;
        size_t m;
        c.b = b;
        c.k = k;
        for (m = 0; m < mt->n; m++) {
            double fm = reach_factor(b, mt, (int)m, k);
            f = fm > f ? fm : f;
        }
        /* cells of half the class's own reach with itself, at least its radius: a visit
         * takes the 5 x 5 cells around a disk, 6.25 reach^2 for the circle's 3.14 */
        if (disk_grid_build(&b->grid[k], p, d, fmax(f, 1.0) * b->rmax[k] - b->rmax[k], 0.0, 32, 4096, keep_class,
                            &c) != DEM2D_OK)
            return DEM2D_ERUN;
    }
    return DEM2D_OK;
}

/* The changed disks [i0, i1): the pairs through the grid of those from
 * `first` on, the walls, edges and gravity of all: one piece of
 * growth_book_end's sum. */
static void book_range(const struct growth_book *b, const struct particles *p, const struct materials *mt,
                       const struct domain_params *d, const struct walls *ws, size_t first, size_t i0, size_t i1,
                       double *pairs, double *gravity)
{
    double lx = d->xmax - d->xmin, ly = d->ymax - d->ymin, grav = 0;
    struct book_visit v;
    size_t i;
    int k;
    memset(&v, 0, sizeof v);
    v.b = b;
    v.mt = mt;
    v.d = d;
    v.first = first;
    for (i = i0; i < i1; i++) {
        double ri;
        if (!b->chg[i])
            continue;
        v.i = i;
        ri = reach_radius(b, p, i);
        for (k = 0; i >= first && k < b->n_classes; k++) {
            double reach = reach_factor(b, mt, p->material[i], k) * (ri + b->rmax[k]);
            if (!(reach > 0) || b->grid[k].n == 0)
                continue;
            /* a periodic side shorter than twice the reach: a pair meets several images */
            v.kx = d->periodic_x && 2 * reach > lx ? (long)ceil(reach / lx) + 1 : 0;
            v.ky = d->periodic_y && 2 * reach > ly ? (long)ceil(reach / ly) + 1 : 0;
            v.reach2 = reach * reach;
            disk_grid_visit(&b->grid[k], p, d, p->x[i], p->y[i], reach, visit_near, &v);
        }
        if (alive(p, i)) {
            v.sum += wall_energy(ws, mt, d, p, i, p->radius[i]);
            grav -= p->mass[i] * (d->gravity_x * p->x[i] + d->gravity_y * p->y[i]);
        }
        if (was_alive(b, i)) {
            v.sum -= wall_energy(ws, mt, d, p, i, b->r0[i]);
            grav += b->m0[i] * (d->gravity_x * p->x[i] + d->gravity_y * p->y[i]);
        }
    }
    *pairs = v.sum;
    *gravity = grav;
}

/* Disks a piece of the sum takes: fixed, so that the pieces, and the order
 * they are added in, do not depend on the thread count. */
#define BOOK_PIECE 512

/* Do the lists of the step hold every pair of the disks that were there
 * before within reach at both radii? They were made for those disks (the
 * store's version and order then), and neighbours_stale's rule holds with
 * each disk's larger radius of before and after. */
static int lists_cover(const struct growth_book *b, const struct particles *p, const struct neighbours *nb,
                       int n_threads)
{
    double d2max = 0, grow = 0;
    long i;
    if (!nb || nb->n_builds == 0 || nb->version != b->version || nb->order != b->order || p->order != b->order ||
        nb->n != b->n || !nb->kernels || !nb->kernels->book_rows)
        return 0;
    (void)n_threads;
#pragma omp parallel for num_threads(n_threads) schedule(static) reduction(max : d2max, grow) if (b->n > 10000)
    for (i = 0; i < (long)b->n; i++) {
        double dx = p->x[i] - nb->x0[i], dy = p->y[i] - nb->y0[i], d2 = dx * dx + dy * dy;
        double r = b->r0[i] > p->radius[i] ? b->r0[i] : p->radius[i], g = r - nb->r0[i];
        d2max = d2 > d2max ? d2 : d2max;
        grow = g > grow ? g : grow;
    }
    return 2.0 * sqrt(d2max) + 2.0 * nb->max_cutoff_factor * grow <= nb->skin;
}

/* The radii now and before for the booking kernel (NaN: not alive then),
 * each row's sum cleared, and room past the disks for a window. */
static int kernel_arrays(struct growth_book *b, const struct particles *p)
{
    size_t i, need = p->n + KERNELS_MAX_WIDTH;
    if (need > b->cap_rad) {
        size_t cap = need + need / 2;
        if (resize_doubles(&b->rn, cap) != DEM2D_OK || resize_doubles(&b->rb, cap) != DEM2D_OK ||
            resize_doubles(&b->e, cap) != DEM2D_OK)
            return DEM2D_ERUN;
        b->cap_rad = cap;
    }
    for (i = 0; i < p->n; i++) {
        b->rn[i] = alive(p, i) ? p->radius[i] : NAN;
        b->rb[i] = was_alive(b, i) ? b->r0[i] : NAN;
        b->e[i] = 0;
    }
    for (; i < need; i++)
        b->rn[i] = b->rb[i] = NAN;
    return DEM2D_OK;
}

/* Rows [i0, i1) of block k of the lists: the Mie pairs through the kernel,
 * the contact pairs one by one, each row's change into b->e. */
static void book_block_rows(struct growth_book *b, const struct particles *p, const struct materials *mt,
                            const struct neighbours *nb, int k, size_t i0, size_t i1)
{
    struct pair_list v;
    struct book_args a;
    size_t i, q;
    neighbours_block(nb, &nb->mie, k, &v);
    a.p = p;
    a.nb = nb;
    a.l = &v;
    a.mt = mt;
    a.rn = b->rn;
    a.rb = b->rb;
    a.chg = b->chg;
    a.e = b->e;
    nb->kernels->book_rows(&a, i0, i1);
    neighbours_block(nb, &nb->contact, k, &v);
    for (i = i0; i < i1; i++)
        for (q = v.start[i]; q < v.start[i + 1]; q++) {
            size_t j = neighbours_j(nb, v.j[q]), code = neighbours_code(nb, v.j[q]);
            double dx, dy;
            if (!b->chg[i] && !b->chg[j])
                continue;
            dx = p->x[i] - p->x[j] - nb->shift_x[code];
            dy = p->y[i] - p->y[j] - nb->shift_y[code];
            b->e[i] += pair_change(b, mt, p, i, j, dx * dx + dy * dy);
        }
}

/* The pairs of the disks that were there before, through the lists, in
 * pieces of BOOK_PIECE rows: each row's sum is its own, whichever thread
 * takes it. */
static void book_lists(struct growth_book *b, const struct particles *p, const struct materials *mt,
                       const struct neighbours *nb, int n_threads)
{
    size_t n_pieces = (b->n + BOOK_PIECE - 1) / BOOK_PIECE;
    long q;
    (void)n_threads;
#pragma omp parallel for num_threads(n_threads) schedule(dynamic, 1) if (n_pieces > 1 && n_threads > 1)
    for (q = 0; q < (long)n_pieces; q++) {
        size_t i0 = (size_t)q * BOOK_PIECE, i1 = i0 + BOOK_PIECE < b->n ? i0 + BOOK_PIECE : b->n;
        int k;
        for (k = 0; k < nb->n_blocks; k++) {
            size_t lo = i0 > nb->block_row[k] ? i0 : nb->block_row[k];
            size_t hi = i1 < nb->block_row[k + 1] ? i1 : nb->block_row[k + 1];
            if (lo < hi)
                book_block_rows(b, p, mt, nb, k, lo, hi);
        }
    }
}

int growth_book_end(struct growth_book *b, const struct particles *p, const struct materials *mt,
                    const struct domain_params *d, const struct walls *ws, const struct neighbours *nb, int n_threads,
                    double *pairs, double *gravity)
{
    size_t i, n_changed = 0, n_pieces, first = 0;
    long q;
    *pairs = *gravity = 0;
    if (reserve_bytes(&b->chg, &b->cap_chg, p->n + KERNELS_MAX_WIDTH) != DEM2D_OK)
        return DEM2D_ERUN;
    for (i = 0; i < p->n; i++)
        n_changed += (b->chg[i] = (unsigned char)(changed(b, p, i) != 0));
    memset(b->chg + p->n, 0, KERNELS_MAX_WIDTH);
    if (n_changed == 0)
        return DEM2D_OK;
    if (lists_cover(b, p, nb, n_threads)) {
        if (kernel_arrays(b, p) != DEM2D_OK)
            return DEM2D_ERUN;
        book_lists(b, p, mt, nb, n_threads);
        for (i = 0; i < b->n; i++)
            *pairs += b->e[i];
        first = b->n;
        b->by_lists++;
    } else
        b->by_grid++;
    /* the grid for the pairs of the disks from `first` on: every changed
     * disk, or only a split's children */
    if (first < p->n && classes_build(b, p, mt, d) != DEM2D_OK)
        return DEM2D_ERUN;
    n_pieces = (p->n + BOOK_PIECE - 1) / BOOK_PIECE;
    if (n_pieces > b->cap_pieces) {
        double *q2 = util_realloc(b->piece, 2 * n_pieces, sizeof *q2);
        if (!q2)
            return DEM2D_ERUN;
        b->piece = q2;
        b->cap_pieces = n_pieces;
    }
    (void)n_threads;
#pragma omp parallel for num_threads(n_threads) schedule(dynamic, 1) if (n_pieces > 1 && n_threads > 1)
    for (q = 0; q < (long)n_pieces; q++) {
        size_t i0 = (size_t)q * BOOK_PIECE, i1 = i0 + BOOK_PIECE < p->n ? i0 + BOOK_PIECE : p->n;
        book_range(b, p, mt, d, ws, first, i0, i1, &b->piece[2 * q], &b->piece[2 * q + 1]);
    }
    for (i = 0; i < n_pieces; i++) {
        *pairs += b->piece[2 * i];
        *gravity += b->piece[2 * i + 1];
    }
    return DEM2D_OK;
}

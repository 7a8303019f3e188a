/** @file neighbours.c
 * Verlet lists with a skin, built from the cell list's half-shell stencil. */
#include "dem2d/neighbours.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>


int neighbours_init(struct neighbours *nb, double skin, int threads)
{
    memset(nb, 0, sizeof *nb);
    nb->skin = skin;
    nb->n_threads = threads;
    nb->n_blocks = 1;
    nb->index_bits = NEIGHBOURS_INDEX_BITS;
    nb->kernels = kernels_best();
    return DEM2D_OK;
}

static void list_free(struct pair_list *l)
{
    free(l->start);
    free(l->j);
    free(l->mask);
    memset(l, 0, sizeof *l);
}

void neighbours_free(struct neighbours *nb)
{
    int t;
    if (nb->parts)
        for (t = 0; t < 2 * nb->n_parts; t++)
            list_free(&nb->parts[t]);
    free(nb->parts);
    if (nb->classes)
        for (t = 0; t < nb->n_classes; t++)
            cells_free(&nb->classes[t].grid);
    free(nb->classes);
    free(nb->reach);
    list_free(&nb->mie);
    list_free(&nb->contact);
    free(nb->shift_x);
    free(nb->shift_y);
    free(nb->x0);
    free(nb->y0);
    free(nb->r0);
    memset(nb, 0, sizeof *nb);
}

/* The largest cutoff_factor * (rmax_a + rmax_b) over the material pairs
 * present, of every law (*range) and of the contact laws (*contact), in
 * one pass over the radii; DEM2D_ERUN on memory failure. */
static int reaches(const struct particles *p, const struct materials *mt, double *range, double *contact)
{
    size_t i, a, b, n = mt->n;
    double *rmax = util_calloc(n, sizeof *rmax);
    *range = *contact = 0;
    if (!rmax)
        return DEM2D_ERUN;
    for (i = 0; i < p->n; i++)
        if (p->radius[i] > rmax[p->material[i]])
            rmax[p->material[i]] = p->radius[i];
    for (a = 0; a < n; a++)
        for (b = 0; b < n; b++) {
            const struct pair_law *law = materials_law(mt, (int)a, (int)b);
            double r = law->cutoff_factor * (rmax[a] + rmax[b]);
            if (!(rmax[a] > 0 && rmax[b] > 0))
                continue;
            if (r > *range)
                *range = r;
            if (law->kind != PAIR_MIE && law->kind != PAIR_NONE && r > *contact)
                *contact = r;
        }
    free(rmax);
    return DEM2D_OK;
}

double neighbours_range(const struct particles *p, const struct materials *mt)
{
    double range, contact;
    return reaches(p, mt, &range, &contact) == DEM2D_OK ? range : -1;
}

double neighbours_contact_range(const struct particles *p, const struct materials *mt)
{
    double range, contact;
    return reaches(p, mt, &range, &contact) == DEM2D_OK ? contact : -1;
}

/* Images along one axis of side L for reach R (not wide): ceil(R / L), at
 * least 1; 10^9, past any count the lists take, for a reach too long for
 * the box to count in a long (or not a number). */
static long axis_images(double L, double R)
{
    double q = ceil(R / L);
    return !(q < 1e9) ? 1000000000L : q < 1 ? 1 : (long)q;
}

void neighbours_images(const struct domain_params *dom, double reach, struct neighbours_images *im)
{
    double lx = dom->xmax - dom->xmin, ly = dom->ymax - dom->ymin;
    double codes;
    int bits;
    /* the comparison of cells_build: a pair within reach through two images needs a side < 2 reach */
    im->wide = !((dom->periodic_x && 2 * reach > lx) || (dom->periodic_y && 2 * reach > ly));
    if (im->wide) {
        im->nx = im->ny = 1;
    } else {
        /* |x_i - x_j| < L between wrapped positions: the image n is within reach only for |n| < reach / L + 1 */
        im->nx = !dom->periodic_x ? 0 : 2 * reach > lx ? axis_images(lx, reach) : 1;
        im->ny = !dom->periodic_y ? 0 : 2 * reach > ly ? axis_images(ly, reach) : 1;
    }
    codes = (2.0 * (double)im->nx + 1.0) * (2.0 * (double)im->ny + 1.0);
    im->n_codes = codes > (double)NEIGHBOURS_MAX_CODES ? (size_t)NEIGHBOURS_MAX_CODES + 1 : (size_t)codes;
    for (bits = 4; ((size_t)1 << bits) < im->n_codes && bits < 31; bits++)
        ;
    im->index_bits = 32 - bits;
    im->max_particles = ((size_t)1 << im->index_bits) - 1;
}

int neighbours_check_box(const struct domain_params *dom, double reach, double contact_reach, size_t n, char *why,
                         size_t size)
{
    double lx = dom->xmax - dom->xmin, ly = dom->ymax - dom->ymin;
    struct neighbours_images im;
    neighbours_images(dom, reach, &im);
    if (im.n_codes > NEIGHBOURS_MAX_CODES) {
        snprintf(why, size,
                 "the largest interaction range plus skin, %g m, reaches across %s%ld x %ld periodic images of the "
                 "box (%g x %g m), more than the %d image shifts the neighbour lists encode: enlarge the box or "
                 "lower cutoff_factor",
                 reach, im.nx >= 1000000000L || im.ny >= 1000000000L ? "at least " : "", 2 * im.nx + 1,
                 2 * im.ny + 1, lx, ly, NEIGHBOURS_MAX_CODES);
        return 1;
    }
    if (n > im.max_particles) {
        snprintf(why, size,
                 "%zu particles: with the %zu image shifts of a periodic side shorter than twice the largest "
                 "interaction range plus skin (%g x %g m, %g m) the neighbour lists keep %d bits for an index, "
                 "at most %zu particles: enlarge the box, lower cutoff_factor or use fewer particles",
                 n, im.n_codes, lx, ly, reach, im.index_bits, im.max_particles);
        return 1;
    }
    if (contact_reach > 0 &&
        ((dom->periodic_x && 2 * contact_reach > lx) || (dom->periodic_y && 2 * contact_reach > ly))) {
        snprintf(why, size,
                 "a periodic side (%g x %g m) is shorter than twice the largest contact distance plus skin, %g m "
                 "(r_i + r_j of the largest disks under a contact law + skin): such a pair could touch through two "
                 "images at once, or a disk its own image, and a contact's shear history is kept per pair of "
                 "disks: enlarge the box (or lower [run] skin)",
                 lx, ly, contact_reach);
        return 1;
    }
    return 0;
}

int neighbours_stale(const struct neighbours *nb, const struct particles *p)
{
    size_t i;
    double d2max = 0, grow = 0;
    if (nb->n_builds == 0 || nb->version != p->version || nb->n != p->n)
        return 1;
#pragma omp parallel for num_threads(nb->n_threads) schedule(static) reduction(max : d2max, grow) if (p->n > 10000)
    for (i = 0; i < p->n; i++) {
        double dx = p->x[i] - nb->x0[i], dy = p->y[i] - nb->y0[i], d2 = dx * dx + dy * dy, g = p->radius[i] - nb->r0[i];
        d2max = d2 > d2max ? d2 : d2max;
        grow = g > grow ? g : grow;
    }
    return 2.0 * sqrt(d2max) + 2.0 * nb->max_cutoff_factor * grow > nb->skin;
}

static int reserve(struct pair_list *l, size_t n_rows, size_t n_pairs)
{
    if (n_rows + 1 > l->cap_rows) {
        size_t *q = util_realloc(l->start, n_rows + 1, sizeof *q);
        if (!q)
            return DEM2D_ERUN;
        l->start = q;
        l->cap_rows = n_rows + 1;
    }
    if (n_pairs > l->cap_pairs) {
        size_t cap = l->cap_pairs ? l->cap_pairs : 1024;
        uint32_t *j;
        uint8_t *m;
        while (cap < n_pairs)
            cap *= 2;
        j = util_realloc(l->j, cap, sizeof *j);
        if (!j)
            return DEM2D_ERUN;
        l->j = j;
        m = util_realloc(l->mask, cap, sizeof *m);
        if (!m)
            return DEM2D_ERUN;
        l->mask = m;
        l->cap_pairs = cap;
    }
    return DEM2D_OK;
}

/* cw: the image code already in the entry's high bits (code_word) */
static inline int push(struct pair_list *l, size_t j, uint32_t cw)
{
    if (l->n_pairs == l->cap_pairs && reserve(l, 0, l->n_pairs + 1) != DEM2D_OK)
        return DEM2D_ERUN;
    l->j[l->n_pairs++] = (uint32_t)j | cw;
    return DEM2D_OK;
}

/* The image (ix, iy) of the second particle as an entry's high bits: code
 * (ix + images_x) + (2 images_x + 1) (iy + images_y), that is
 * (ix + 1) + 3 (iy + 1) in a wide box. */
static inline uint32_t code_word(const struct neighbours *nb, long ix, long iy)
{
    return neighbours_entry(nb, 0, (size_t)((ix + nb->images_x) + (2 * nb->images_x + 1) * (iy + nb->images_y)));
}

/* The image index of a stencil's shift s along one axis: -1, 0 or 1 boxes. */
static inline long shift_image(double s)
{
    return s > 0 ? 1 : s < 0 ? -1 : 0;
}

/* The code word of the image shift (sx, sy) of the second particle, by the shifts' signs. */
static inline uint32_t image_code(const struct neighbours *nb, double sx, double sy)
{
    return code_word(nb, shift_image(sx), shift_image(sy));
}

/* One law, no rigid groups, particles sorted (a cell's particles are the
 * consecutive indices b .. e): append to l every j of [b, e) within reach of
 * (xi, yi), by the kernel set's filter (kernels.h); cw: the image code
 * word of the entries. */
static int filter_one_law(const struct kernel_set *k, struct pair_list *l, const double *x, const double *y,
                          const double *rad, double xi, double yi, double ri, double cf, double skin, size_t b,
                          size_t e, uint32_t cw)
{
    if (e <= b)
        return DEM2D_OK;
    if (l->n_pairs + (e - b) + KERNELS_FILTER_SLACK > l->cap_pairs &&
        reserve(l, 0, l->n_pairs + (e - b) + KERNELS_FILTER_SLACK) != DEM2D_OK)
        return DEM2D_ERUN;
    l->n_pairs += k->filter(l->j + l->n_pairs, x, y, rad, xi, yi, ri, cf, skin, b, e, (uint32_t)b | cw);
    return DEM2D_OK;
}

/* Add j to row i if within reach: the pair's law decides the list. */
static inline int consider(const struct neighbours *nb, const struct particles *p, const struct materials *mt,
                           size_t i, size_t j, double dx, double dy, uint32_t cw, struct pair_list *mie,
                           struct pair_list *con)
{
    const struct pair_law *law = materials_law(mt, p->material[i], p->material[j]);
    double reach = law->cutoff_factor * (p->radius[i] + p->radius[j]) + nb->skin;
    if (dx * dx + dy * dy >= reach * reach || law->kind == PAIR_NONE)
        return DEM2D_OK;
    /* either way round, so that a pair's lists do not depend on which disk is the row */
    if (p->group[i] >= 0 && p->group[j] == p->group[i] &&
        (p->motion[i] == MOTION_PRESCRIBED || p->motion[j] == MOTION_PRESCRIBED))
        return DEM2D_OK;
    if (p->motion[i] == MOTION_FIXED && p->motion[j] == MOTION_FIXED)
        return DEM2D_OK;
    return push(law->kind == PAIR_MIE ? mie : con, j, cw);
}

/* A small box (the grid's images): the pairs of i with the particles
 * [j0, j1) of one cell of grid g, through every image along the axes the
 * grid does not step along (within the grid's range of i) and the
 * stencil's shift (sx, sy) along the others. own: the cell is i's own
 * (j0 = i + 1), and i meets its own images too, one of each {+n, -n}
 * (n_y > 0, or n_y = 0 and n_x > 0). one: the law of every pair (no rigid
 * or fixed disk), filtered by filter_one_law. The particles are sorted:
 * the cell's are the consecutive indices j0 .. j1. */
static int image_pairs(const struct neighbours *nb, const struct particles *p, const struct materials *mt,
                       const struct cells *g, const struct domain_params *dom, const struct pair_law *one, size_t i,
                       size_t j0, size_t j1, double sx, double sy, int own, struct pair_list *mie,
                       struct pair_list *con)
{
    long mx0 = 0, mx1 = 0, my0 = 0, my1 = 0, mx, my;
    long bx = shift_image(sx), by = shift_image(sy);
    struct pair_list *one_list = one && one->kind == PAIR_MIE ? mie : con;
    if (g->image_x)
        cells_image_span(p->x[i] - dom->xmin, g->lx, g->range, nb->images_x, &mx0, &mx1);
    if (g->image_y)
        cells_image_span(p->y[i] - dom->ymin, g->ly, g->range, nb->images_y, &my0, &my1);
    for (my = my0; my <= my1; my++)
        for (mx = mx0; mx <= mx1; mx++) {
            /* the image of j at x_j + o: x_i - (x_j + o) = (x_i - o) - x_j */
            double ox = sx + (double)mx * g->lx, oy = sy + (double)my * g->ly;
            double xi = p->x[i] - ox, yi = p->y[i] - oy;
            uint32_t cw = code_word(nb, g->image_x ? mx : bx, g->image_y ? my : by);
            size_t j;
            if (own && (my > 0 || (my == 0 && mx > 0)) &&
                consider(nb, p, mt, i, i, -ox, -oy, cw, mie, con) != DEM2D_OK)
                return DEM2D_ERUN;
            if (one) {
                if (one->kind != PAIR_NONE &&
                    filter_one_law(nb->kernels, one_list, p->x, p->y, p->radius, xi, yi, p->radius[i], one->cutoff_factor,
                                   nb->skin, j0, j1, cw) != DEM2D_OK)
                    return DEM2D_ERUN;
                continue;
            }
            for (j = j0; j < j1; j++)
                if (consider(nb, p, mt, i, j, xi - p->x[j], yi - p->y[j], cw, mie, con) != DEM2D_OK)
                    return DEM2D_ERUN;
        }
    return DEM2D_OK;
}

/* The rows of the particles of cells [c0, c1) (consecutive particles i0 ..),
 * into lists whose row k is particle i0 + k. */
static int build_rows(const struct neighbours *nb, const struct particles *p, const struct cells *c,
                      const struct materials *mt, const struct domain_params *dom, size_t c0, size_t c1,
                      struct pair_list *mie, struct pair_list *con)
{
    size_t ci, a, i0 = c->start[c0];
    double lx = dom->xmax - dom->xmin, ly = dom->ymax - dom->ymin, skin = nb->skin;
    const double *x = p->x, *y = p->y, *rad = p->radius;
    /* one material, no rigid probe and no fixed disk: the same law for every pair */
    const struct pair_law *one = mt->n == 1 && !c->brute && !nb->any_rigid && !nb->any_fixed ? &mt->law[0] : NULL;
    struct pair_list *one_list = one && one->kind == PAIR_MIE ? mie : con;
    mie->n_pairs = con->n_pairs = 0;
    if (reserve(mie, c->start[c1] - i0, mie->cap_pairs) != DEM2D_OK ||
        reserve(con, c->start[c1] - i0, con->cap_pairs) != DEM2D_OK)
        return DEM2D_ERUN;
    for (ci = c0; ci < c1; ci++)
        for (a = c->start[ci]; a < c->start[ci + 1]; a++) {
            size_t i = c->order[a];
            int k;
            double ri = rad[i];
            mie->start[i - i0] = mie->n_pairs;
            con->start[i - i0] = con->n_pairs;
            if (one && !c->images) {
                /* the cells of a stencil row that follow each other in memory
                 * through one image are one range of particles: one filter
                 * call for them, with the same candidates in the same order */
                for (k = 0; k < c->n_stencil;) {
                    size_t cj, cn, b;
                    double sx, sy, tx, ty;
                    int m;
                    if (!cells_neighbour(c, ci, k, &cj, &sx, &sy)) {
                        k++;
                        continue;
                    }
                    b = k == 0 ? a + 1 : c->start[cj];
                    for (m = k + 1; m < c->n_stencil && c->stencil[2 * m + 1] == c->stencil[2 * k + 1] &&
                                    cells_neighbour(c, ci, m, &cn, &tx, &ty) && cn == cj + 1 && tx == sx && ty == sy;
                         m++)
                        cj = cn;
                    if (one->kind != PAIR_NONE &&
                        filter_one_law(nb->kernels, one_list, x, y, rad, x[i] - sx, y[i] - sy, ri, one->cutoff_factor,
                                       skin, b, c->start[cj + 1], image_code(nb, sx, sy)) != DEM2D_OK)
                        return DEM2D_ERUN;
                    k = m;
                }
                continue;
            }
            for (k = 0; k < c->n_stencil; k++) {
                size_t cj, b;
                double sx, sy, xi, yi;
                uint32_t code;
                if (!cells_neighbour(c, ci, k, &cj, &sx, &sy))
                    continue;
                if (c->images) {
                    if (image_pairs(nb, p, mt, c, dom, one, i, k == 0 ? a + 1 : c->start[cj], c->start[cj + 1], sx,
                                    sy, k == 0, mie, con) != DEM2D_OK)
                        return DEM2D_ERUN;
                    continue;
                }
                /* the image of j is at x_j + shift: x_i - (x_j + shift) = (x_i - s) - x_j */
                xi = x[i] - sx;
                yi = y[i] - sy;
                code = image_code(nb, sx, sy);
                /* (one law and no images took the ranges above) */
                for (b = k == 0 ? a + 1 : c->start[cj]; b < c->start[cj + 1]; b++) {
                    size_t j = c->order[b];
                    double dx = xi - x[j], dy = yi - y[j];
                    uint32_t cd = code;
                    if (c->brute) {
                        double mx = dom->periodic_x ? nearbyint(dx / lx) : 0, my = dom->periodic_y ? nearbyint(dy / ly) : 0;
                        dx -= mx * lx;
                        dy -= my * ly;
                        cd = image_code(nb, mx, my);
                    }
                    if (consider(nb, p, mt, i, j, dx, dy, cd, mie, con) != DEM2D_OK)
                        return DEM2D_ERUN;
                }
            }
        }
    mie->start[c->start[c1] - i0] = mie->n_pairs;
    con->start[c->start[c1] - i0] = con->n_pairs;
    return DEM2D_OK;
}

/* The grid c of particles now permuted into its order: the same cells, with
 * consecutive particles (the starts stay, the order becomes the identity). */
static int cells_now_sorted(struct cells *c, size_t n, int T)
{
    size_t k, *cell = util_calloc(n, sizeof *cell);
    if (!cell)
        return DEM2D_ERUN;
#pragma omp parallel for num_threads(T) schedule(static) if (n > 10000)
    for (k = 0; k < n; k++)
        cell[k] = c->cell_of[c->order[k]];
#pragma omp parallel for num_threads(T) schedule(static) if (n > 10000)
    for (k = 0; k < n; k++) {
        c->cell_of[k] = cell[k];
        c->order[k] = k;
    }
    free(cell);
    return DEM2D_OK;
}

static int sort_by_cell(struct particles *p, struct cells *c, int T)
{
    if (particles_permute(p, c->order, T) != DEM2D_OK)
        return DEM2D_ERUN;
    return cells_now_sorted(c, p->n, T);
}

/* Cells per interaction range for n particles over the box: 2 (13 cells of
 * a quarter of the area in the half stencil, a third fewer candidates) where
 * such a cell holds at least 2 particles on average, else 1 (5 cells): below
 * that, visiting the cells costs more than the candidates they spare. The
 * hydrate disks of the radius-ratio-30 mix (about 0.6 per small cell) ran
 * 20-30 % faster with 1; the fluid at cutoff 3 sigma (2.9 per small cell)
 * 10 % faster with 2. */
static int grid_sub(size_t n, const struct domain_params *dom, double range)
{
    double area = (dom->xmax - dom->xmin) * (dom->ymax - dom->ymin);
    return area > 0 && (double)n * 0.25 * range * range / area >= 2.0 ? 2 : 1;
}

static int build_rows_multi(const struct neighbours *nb, const struct particles *p, const struct materials *mt,
                            const struct domain_params *dom, size_t i0, size_t i1, struct pair_list *mie,
                            struct pair_list *con);
static int ensure_parts(struct neighbours *nb, int B);

/* The rows [0, n_rows) of the Mie list l, their pairs in build order, made
 * windows of w consecutive j through one image code (struct pair_list), in
 * place: each window starts at the first pair not yet covered and takes
 * the pairs that follow it in the row and fall in it. reach: the particles
 * the rows may update, one or two ranges [reach[0], reach[1]) and
 * [reach[2], reach[3]); a window that would reach past the end of the
 * range of its first j moves back to end there (where the range holds w). */
static void make_windows(struct pair_list *l, size_t n_rows, unsigned w, int ib, const size_t reach[4])
{
    const uint32_t imask = (1u << ib) - 1u;
    size_t r, q = l->start[0], out = q;
    for (r = 0; r < n_rows; r++) {
        size_t qe = l->start[r + 1];
        l->start[r] = out;
        while (q < qe) {
            uint32_t cw = l->j[q] & ~imask;
            size_t j0 = l->j[q] & imask, lo = 0, hi = 0, at = j0;
            unsigned m = 1;
            int k = j0 >= reach[0] && j0 < reach[1] ? 0 : j0 >= reach[2] && j0 < reach[3] ? 2 : -1;
            if (k >= 0) {
                lo = reach[k];
                hi = reach[k + 1];
            }
            for (q++; q < qe && (l->j[q] & ~imask) == cw && (l->j[q] & imask) >= j0 && (l->j[q] & imask) - j0 < w &&
                      (k < 0 || (l->j[q] & imask) < hi);
                 q++)
                m |= 1u << ((l->j[q] & imask) - j0);
            if (k >= 0 && j0 + w > hi && hi - lo >= w)
                at = hi - w;
            l->j[out] = (uint32_t)at | cw;
            l->mask[out] = (uint8_t)(m << (j0 - at));
            out++;
        }
    }
    l->start[n_rows] = out;
    l->n_pairs = out;
}

/* The particles that the rows of coloured band b of B (cells
 * bounds[b] .. bounds[b + 1], struct neighbours) may update, as
 * make_windows's ranges: its own and the next band's, the last band's and
 * the first's across a periodic y. The next band has the other colour and
 * never runs at the same time, and a band is at least the sub rows high
 * that the pairs reach above it: the reaches of the bands of one colour
 * are disjoint, and each holds its band's pairs. */
static void band_reach(const struct cells *c, const size_t *bounds, int B, int b, int periodic_y, size_t reach[4])
{
    reach[0] = c->start[bounds[b]];
    reach[1] = c->start[bounds[b + 2 <= B ? b + 2 : B]];
    reach[2] = 0;
    reach[3] = b == B - 1 && periodic_y ? c->start[bounds[1]] : 0;
    if (reach[3] >= reach[0]) { /* the two meet (two bands): one range */
        reach[0] = 0;
        reach[3] = 0;
    }
}

/* Does every band's reach hold a whole window of w where it holds any
 * particle (make_windows: else a window could not be placed within it)? */
static int bands_hold_windows(const struct cells *c, const size_t *bounds, int B, int periodic_y, unsigned w)
{
    int b;
    for (b = 0; b < B; b++) {
        size_t r[4];
        band_reach(c, bounds, B, b, periodic_y, r);
        if ((r[1] > r[0] && r[1] - r[0] < w) || (r[3] > r[2] && r[3] - r[2] < w))
            return 0;
    }
    return 1;
}

/* The lists in B blocks, built on T threads (any thread may take any
 * block): block b holds the rows rows0[b] .. rows0[b + 1] in its part of
 * the pairs, and their starts straight in the shared start arrays (from
 * index rows0[b] + b on). The force loop then reads each block where it was
 * built: the pairs are stored once and never copied, and nothing is
 * counted twice.
 * multi: block b holds the rows of particles bounds[b] .. bounds[b + 1] by
 * size class; else those of cells bounds[b] .. bounds[b + 1]. */
static int build_blocks(struct neighbours *nb, const struct particles *p, const struct cells *c,
                        const struct materials *mt, const struct domain_params *dom, const size_t *bounds, int B,
                        int T, int multi)
{
    size_t rows0[NEIGHBOURS_MAX_BLOCKS + 1];
    int b, failed = 0;
    for (b = 0; b <= B; b++)
        rows0[b] = multi ? bounds[b] : c->start[bounds[b]];
    if (ensure_parts(nb, B) != DEM2D_OK || reserve(&nb->mie, rows0[B] + (size_t)B - 1, 0) != DEM2D_OK ||
        reserve(&nb->contact, rows0[B] + (size_t)B - 1, 0) != DEM2D_OK)
        return DEM2D_ERUN;
#pragma omp parallel for num_threads(T) schedule(dynamic, 1) reduction(| : failed) if (T > 1)
    for (b = 0; b < B; b++) {
        struct pair_list *pm = &nb->parts[2 * b], *pc = &nb->parts[2 * b + 1];
        size_t rows = rows0[b + 1] - rows0[b];
        /* the block's starts are a window of the shared arrays, sized so that
         * reserve() never reallocates them */
        free(pm->start);
        free(pc->start);
        pm->start = nb->mie.start + rows0[b] + (size_t)b;
        pc->start = nb->contact.start + rows0[b] + (size_t)b;
        pm->cap_rows = pc->cap_rows = rows + 1;
        failed |= (multi ? build_rows_multi(nb, p, mt, dom, bounds[b], bounds[b + 1], pm, pc)
                         : build_rows(nb, p, c, mt, dom, bounds[b], bounds[b + 1], pm, pc)) != DEM2D_OK;
        if (!failed) {
            /* a thread's own buffers (size classes), or its band's reach */
            size_t reach[4] = {0, p->n, 0, 0};
            if (!multi)
                band_reach(c, bounds, B, b, dom->periodic_y, reach);
            make_windows(pm, rows, nb->kernels->width, nb->index_bits, reach);
        }
        pm->start = pc->start = NULL;
        pm->cap_rows = pc->cap_rows = 0;
    }
    if (failed)
        return DEM2D_ERUN;
    nb->n_blocks = B;
    nb->mie.n_pairs = nb->contact.n_pairs = 0;
    for (b = 0; b <= B; b++) {
        nb->block_row[b] = rows0[b];
        if (b < B) {
            nb->mie.n_pairs += nb->parts[2 * b].n_pairs;
            nb->contact.n_pairs += nb->parts[2 * b + 1].n_pairs;
        }
    }
    return DEM2D_OK;
}

/* The coloured bands of a grid (struct neighbours): as many as fit, up to
 * NEIGHBOURS_MAX_BLOCKS, an even number, each at least sub cell rows high
 * (so that a band's pairs reach no further than the next band); 1 where
 * fewer than two fit, or for the all-pairs fallback. They depend on the
 * grid only, never on the thread count: the sums come out the same on any. */
static int colour_bands(const struct cells *c, size_t n)
{
    int B = c->ny / c->sub;
    if (c->brute || n < 200)
        return 1;
    B = B > NEIGHBOURS_MAX_BLOCKS ? NEIGHBOURS_MAX_BLOCKS : B;
    B -= B % 2;
    return B < 2 ? 1 : B;
}

/* ---------------------------------------------------------- size classes */

#define MAX_CLASSES 16

/* A view of particles [b, e) as a particle set of its own, for the grids. */
static struct particles view(const struct particles *p, size_t b, size_t e)
{
    struct particles v;
    memset(&v, 0, sizeof v);
    v.n = e - b;
    v.x = p->x + b;
    v.y = p->y + b;
    v.radius = p->radius + b;
    return v;
}

/* Sort the particles by size class, then within each class by the cell of
 * its grid; set up the classes' grids and reaches. */
static int classes_sort(struct neighbours *nb, struct particles *p, const struct materials *mt,
                        const struct domain_params *dom, double rmin, int K, int T)
{
    size_t n = p->n, i, count[MAX_CLASSES + 1] = {0}, *perm = util_calloc(n, sizeof *perm);
    unsigned char *cls;
    int c, d;
    if (!perm)
        return DEM2D_ERUN;
    if (!nb->classes || nb->n_classes != K) {
        if (nb->classes)
            for (c = 0; c < nb->n_classes; c++)
                cells_free(&nb->classes[c].grid);
        free(nb->classes);
        free(nb->reach);
        nb->classes = util_calloc((size_t)K, sizeof *nb->classes);
        nb->reach = util_calloc((size_t)K * (size_t)K, sizeof *nb->reach);
        nb->n_classes = K;
        if (!nb->classes || !nb->reach) {
            free(perm);
            return DEM2D_ERUN;
        }
    }
    /* the class of each particle, computed once (the log is the costly part) */
    if (!(cls = util_calloc(n ? n : 1, 1))) {
        free(perm);
        return DEM2D_ERUN;
    }
#pragma omp parallel for num_threads(T) schedule(static) if (n > 10000)
    for (i = 0; i < n; i++)
        cls[i] = (unsigned char)fmin((double)(K - 1), floor(log2(p->radius[i] / rmin)));
    for (i = 0; i < n; i++)
        count[cls[i] + 1]++;
    for (c = 0; c < K; c++)
        count[c + 1] += count[c];
    for (c = 0; c < K; c++) {
        nb->classes[c].begin = count[c];
        nb->classes[c].end = count[c + 1];
        nb->classes[c].rmax = 0;
        nb->classes[c].materials = 0;
        nb->classes[c].pinned = 0;
    }
    for (i = 0; i < n; i++)
        perm[count[cls[i]]++] = i;
    free(cls);
    if (particles_permute(p, perm, T) != DEM2D_OK) {
        free(perm);
        return DEM2D_ERUN;
    }
    for (c = 0; c < K; c++) {
        struct size_class *k = &nb->classes[c];
        for (i = k->begin; i < k->end; i++) {
            k->rmax = p->radius[i] > k->rmax ? p->radius[i] : k->rmax;
            k->materials |= p->material[i] < 63 ? (uint64_t)1 << p->material[i] : ~(uint64_t)0;
            k->pinned |= p->motion[i] == MOTION_FIXED || (p->motion[i] == MOTION_PRESCRIBED && p->group[i] >= 0);
        }
    }
    /* reach between classes: the largest cutoff of the material pairs they hold */
    for (c = 0; c < K; c++)
        for (d = 0; d < K; d++) {
            double cf = 0;
            size_t a, b;
            for (a = 0; a < mt->n; a++)
                for (b = 0; b < mt->n; b++) {
                    const struct pair_law *law = materials_law(mt, (int)a, (int)b);
                    int in_c = a >= 63 ? nb->classes[c].materials == ~(uint64_t)0 : (nb->classes[c].materials >> a) & 1;
                    int in_d = b >= 63 ? nb->classes[d].materials == ~(uint64_t)0 : (nb->classes[d].materials >> b) & 1;
                    if (in_c && in_d && law->kind != PAIR_NONE && law->cutoff_factor > cf)
                        cf = law->cutoff_factor;
                }
            nb->reach[c * K + d] = cf * (nb->classes[c].rmax + nb->classes[d].rmax);
        }
    /* each class by the cells of its own grid */
    for (c = 0; c < K; c++) {
        struct size_class *k = &nb->classes[c];
        struct particles v = view(p, k->begin, k->end);
        double side = nb->reach[c * K + c] + nb->skin;
        if (k->end == k->begin)
            continue;
        if (cells_build(&k->grid, &v, dom, side, grid_sub(v.n, dom, side)) != DEM2D_OK) {
            free(perm);
            return DEM2D_ERUN;
        }
        for (i = 0; i < v.n; i++)
            perm[k->begin + i] = k->begin + k->grid.order[i];
    }
    if (particles_permute(p, perm, T) != DEM2D_OK) {
        free(perm);
        return DEM2D_ERUN;
    }
    free(perm);
    for (c = 0; c < K; c++)
        if (nb->classes[c].end > nb->classes[c].begin &&
            cells_now_sorted(&nb->classes[c].grid, nb->classes[c].end - nb->classes[c].begin, T) != DEM2D_OK)
            return DEM2D_ERUN;
    return DEM2D_OK;
}

/* The one law of every pair inside class k, or NULL: the class holds one
 * material, and no particle of a prescribed group and no fixed one (those
 * of other classes do not matter: a class's own pairs are all its own;
 * the grains of a pore fixed around free hydrate leave the hydrate's class
 * its fast filter). */
static const struct pair_law *class_law(const struct materials *mt, const struct size_class *k)
{
    uint64_t m = k->materials;
    int a;
    if (k->pinned || k->grid.brute || m == 0 || (m & (m - 1)) != 0) /* not one material */
        return NULL;
    for (a = 0; !((m >> a) & 1); a++)
        ;
    return materials_law(mt, a, a);
}

/* Pairs of particle i with the particles of a smaller class o:
 * every cell of o's grid within R of i. Along a periodic axis whose cells
 * within R are fewer than the axis has, the image shift comes from the cell
 * index's wrap; otherwise (a range as wide as the box) from the minimum
 * image, or in a small box (not wide) from every image within R. */
static int cross_pairs(const struct neighbours *nb, const struct particles *p, const struct materials *mt,
                       const struct domain_params *dom, size_t i, const struct size_class *o, double R,
                       struct pair_list *mie, struct pair_list *con)
{
    const struct cells *g = &o->grid;
    double lx = dom->xmax - dom->xmin, ly = dom->ymax - dom->ymin;
    long x0 = (long)floor((p->x[i] - R - dom->xmin) / g->hx), x1 = (long)floor((p->x[i] + R - dom->xmin) / g->hx);
    long y0 = (long)floor((p->y[i] - R - dom->ymin) / g->hy), y1 = (long)floor((p->y[i] + R - dom->ymin) / g->hy);
    long cx, cy, mx0 = 0, mx1 = 0, my0 = 0, my1 = 0;
    /* min_x: the whole axis is scanned, so the image is the nearest one (or every one within R) */
    int min_x = dom->periodic_x && x1 - x0 + 1 >= g->nx, min_y = dom->periodic_y && y1 - y0 + 1 >= g->ny;
    int all = !nb->wide && (min_x || min_y);
    if (all && min_x)
        cells_image_span(p->x[i] - dom->xmin, lx, R, nb->images_x, &mx0, &mx1);
    if (all && min_y)
        cells_image_span(p->y[i] - dom->ymin, ly, R, nb->images_y, &my0, &my1);
    if (!dom->periodic_x || min_x) {
        x0 = x0 < 0 || min_x ? 0 : x0;
        x1 = x1 >= g->nx || min_x ? g->nx - 1 : x1;
    }
    if (!dom->periodic_y || min_y) {
        y0 = y0 < 0 || min_y ? 0 : y0;
        y1 = y1 >= g->ny || min_y ? g->ny - 1 : y1;
    }
    for (cy = y0; cy <= y1; cy++) {
        long wy = cy < 0 ? cy + g->ny : cy >= g->ny ? cy - g->ny : cy;
        double sy = cy < 0 ? -ly : cy >= g->ny ? ly : 0.0;
        for (cx = x0; cx <= x1; cx++) {
            long wx = cx < 0 ? cx + g->nx : cx >= g->nx ? cx - g->nx : cx;
            double sx = cx < 0 ? -lx : cx >= g->nx ? lx : 0.0;
            size_t cell = (size_t)wy * (size_t)g->nx + (size_t)wx, b;
            for (b = g->start[cell]; b < g->start[cell + 1] && all; b++) {
                size_t j = o->begin + b;
                long nx, ny;
                for (ny = my0; ny <= my1; ny++)
                    for (nx = mx0; nx <= mx1; nx++) {
                        double ox = min_x ? (double)nx * lx : sx, oy = min_y ? (double)ny * ly : sy;
                        uint32_t cw = code_word(nb, min_x ? nx : shift_image(sx), min_y ? ny : shift_image(sy));
                        if (consider(nb, p, mt, i, j, p->x[i] - (p->x[j] + ox), p->y[i] - (p->y[j] + oy), cw, mie,
                                     con) != DEM2D_OK)
                            return DEM2D_ERUN;
                    }
            }
            for (b = g->start[cell]; b < g->start[cell + 1] && !all; b++) {
                size_t j = o->begin + b;
                double dx = p->x[i] - (p->x[j] + sx), dy = p->y[i] - (p->y[j] + sy), mx = sx, my = sy;
                if (min_x) {
                    mx = nearbyint(dx / lx);
                    dx -= mx * lx;
                }
                if (min_y) {
                    my = nearbyint(dy / ly);
                    dy -= my * ly;
                }
                if (consider(nb, p, mt, i, j, dx, dy, image_code(nb, mx, my), mie, con) != DEM2D_OK)
                    return DEM2D_ERUN;
            }
        }
    }
    return DEM2D_OK;
}

/* Rows [i0, i1) with size classes: pairs inside a class through its grid's
 * half stencil, pairs with a smaller class by scanning the cells of that
 * class's grid within reach. Each cross pair sits in the row of the larger
 * disk: a large disk visits the cells of a small class once, where every
 * small disk visiting the coarse cells of the large ones would test many
 * more candidates (a grain among a few hundred hydrate disks: about 2
 * candidates per hydrate disk, against some 20). */
static int build_rows_multi(const struct neighbours *nb, const struct particles *p, const struct materials *mt,
                            const struct domain_params *dom, size_t i0, size_t i1, struct pair_list *mie,
                            struct pair_list *con)
{
    size_t i;
    int K = nb->n_classes, c = -1;
    double lx = dom->xmax - dom->xmin, ly = dom->ymax - dom->ymin;
    const struct size_class *k = NULL;
    const struct pair_law *one = NULL;
    struct pair_list *one_list = NULL;
    mie->n_pairs = con->n_pairs = 0;
    if (reserve(mie, i1 - i0, mie->cap_pairs) != DEM2D_OK || reserve(con, i1 - i0, con->cap_pairs) != DEM2D_OK)
        return DEM2D_ERUN;
    for (i = i0; i < i1; i++) {
        size_t ci;
        long gx, gy;
        int st, d;
        if (c < 0 || i >= k->end) {
            while (i >= nb->classes[++c].end)
                ;
            k = &nb->classes[c];
            one = class_law(mt, k);
            one_list = one && one->kind == PAIR_MIE ? mie : con;
        }
        mie->start[i - i0] = mie->n_pairs;
        con->start[i - i0] = con->n_pairs;
        ci = k->grid.cell_of[i - k->begin];
        gx = (long)(ci % (size_t)k->grid.nx);
        gy = (long)(ci / (size_t)k->grid.nx);
        for (st = 0; st < k->grid.n_stencil; st++) {
            size_t cj, b;
            double sx, sy;
            uint32_t code;
            if (!cells_neighbour_xy(&k->grid, gx, gy, st, &cj, &sx, &sy))
                continue;
            if (k->grid.images) {
                if (image_pairs(nb, p, mt, &k->grid, dom, one, i, st == 0 ? i + 1 : k->begin + k->grid.start[cj],
                                k->begin + k->grid.start[cj + 1], sx, sy, st == 0, mie, con) != DEM2D_OK)
                    return DEM2D_ERUN;
                continue;
            }
            code = image_code(nb, sx, sy);
            if (one) {
                if (one->kind != PAIR_NONE &&
                    filter_one_law(nb->kernels, one_list, p->x, p->y, p->radius, p->x[i] - sx, p->y[i] - sy, p->radius[i],
                                   one->cutoff_factor, nb->skin, st == 0 ? i + 1 : k->begin + k->grid.start[cj],
                                   k->begin + k->grid.start[cj + 1], code) != DEM2D_OK)
                    return DEM2D_ERUN;
                continue;
            }
            for (b = k->grid.start[cj]; b < k->grid.start[cj + 1]; b++) {
                size_t j = k->begin + b;
                double dx = p->x[i] - sx - p->x[j], dy = p->y[i] - sy - p->y[j];
                uint32_t cd = code;
                if (st == 0 && j <= i)
                    continue;
                if (k->grid.brute) {
                    double mx = dom->periodic_x ? nearbyint(dx / lx) : 0, my = dom->periodic_y ? nearbyint(dy / ly) : 0;
                    dx -= mx * lx;
                    dy -= my * ly;
                    cd = image_code(nb, mx, my);
                }
                if (consider(nb, p, mt, i, j, dx, dy, cd, mie, con) != DEM2D_OK)
                    return DEM2D_ERUN;
            }
        }
        for (d = 0; d < c; d++) {
            const struct size_class *o = &nb->classes[d];
            double R = nb->reach[c * K + d] + nb->skin;
            if (o->end == o->begin || R <= nb->skin)
                continue;
            if (cross_pairs(nb, p, mt, dom, i, o, R, mie, con) != DEM2D_OK)
                return DEM2D_ERUN;
        }
    }
    mie->start[i1 - i0] = mie->n_pairs;
    con->start[i1 - i0] = con->n_pairs;
    return DEM2D_OK;
}

static int finish(struct neighbours *nb, const struct particles *p);

/* The image codes of a build for reach R (neighbours_images; within the
 * limits of neighbours_check_box) and their shift table. */
static int set_images(struct neighbours *nb, const struct domain_params *dom, double R)
{
    struct neighbours_images im;
    double lx = dom->xmax - dom->xmin, ly = dom->ymax - dom->ymin;
    size_t cap;
    long ix, iy;
    neighbours_images(dom, R, &im);
    /* at least 16 entries, the unused ones 0 */
    cap = im.n_codes > 16 ? im.n_codes : 16;
    if (cap > nb->cap_codes) {
        double *sx = util_realloc(nb->shift_x, cap, sizeof *sx), *sy;
        if (!sx)
            return DEM2D_ERUN;
        nb->shift_x = sx;
        if (!(sy = util_realloc(nb->shift_y, cap, sizeof *sy)))
            return DEM2D_ERUN;
        nb->shift_y = sy;
        nb->cap_codes = cap;
    }
    memset(nb->shift_x, 0, nb->cap_codes * sizeof *nb->shift_x);
    memset(nb->shift_y, 0, nb->cap_codes * sizeof *nb->shift_y);
    nb->wide = im.wide;
    nb->images_x = im.nx;
    nb->images_y = im.ny;
    nb->n_codes = im.n_codes;
    nb->index_bits = im.index_bits;
    for (iy = -im.ny; iy <= im.ny; iy++)
        for (ix = -im.nx; ix <= im.nx; ix++) {
            size_t code = (size_t)((ix + im.nx) + (2 * im.nx + 1) * (iy + im.ny));
            nb->shift_x[code] = (double)ix * lx;
            nb->shift_y[code] = (double)iy * ly;
        }
    return DEM2D_OK;
}

int neighbours_build(struct neighbours *nb, struct particles *p, struct cells *c, const struct materials *mt,
                     const struct domain_params *dom)
{
    size_t i, n = p->n, bounds[NEIGHBOURS_MAX_BLOCKS + 1], all[4] = {0, p->n, 0, 0};
    double range, contact;
    int t, multi;
    int T = nb->n_threads > NEIGHBOURS_MAX_BLOCKS ? NEIGHBOURS_MAX_BLOCKS : nb->n_threads < 1 ? 1 : nb->n_threads;

    if (reaches(p, mt, &range, &contact) != DEM2D_OK)
        return DEM2D_ERUN;
    {
        char why[512];
        if (neighbours_check_box(dom, range + nb->skin, contact > 0 ? contact + nb->skin : 0, n, why, sizeof why)) {
            DEM2D_ERROR("%s", why);
            return DEM2D_ERUN;
        }
    }
    if (set_images(nb, dom, range + nb->skin) != DEM2D_OK)
        return DEM2D_ERUN;
    /* positions are wrapped into the box here only: between builds a particle
     * moves on continuously across a periodic edge and its pairs' image codes
     * stay right */
#pragma omp parallel for num_threads(T) schedule(static) if (n > 10000)
    for (i = 0; i < n; i++) {
        if (dom->periodic_x)
            p->x[i] = util_wrap(p->x[i], dom->xmin, dom->xmax);
        if (dom->periodic_y)
            p->y[i] = util_wrap(p->y[i], dom->ymin, dom->ymax);
    }
    {
        double rmin = INFINITY, rmax = 0;
#pragma omp parallel for num_threads(T) schedule(static) reduction(min : rmin) reduction(max : rmax) if (n > 10000)
        for (i = 0; i < n; i++) {
            rmin = p->radius[i] < rmin ? p->radius[i] : rmin;
            rmax = p->radius[i] > rmax ? p->radius[i] : rmax;
        }
        multi = n > 0 && rmax > 4.0 * rmin;
        if (multi) {
            int K = (int)fmin((double)MAX_CLASSES, floor(log2(rmax / rmin)) + 1.0);
            if (classes_sort(nb, p, mt, dom, rmin, K, T) != DEM2D_OK)
                return DEM2D_ERUN;
        } else if (cells_build(c, p, dom, range + nb->skin, grid_sub(n, dom, range + nb->skin)) != DEM2D_OK ||
                   sort_by_cell(p, c, T) != DEM2D_OK)
            return DEM2D_ERUN;
    }
    nb->max_cutoff_factor = mt->max_cutoff_factor;
    {
        int rigid = 0, fixed = 0;
#pragma omp parallel for num_threads(T) schedule(static) reduction(| : rigid, fixed) if (n > 10000)
        for (i = 0; i < n; i++) {
            rigid |= p->motion[i] == MOTION_PRESCRIBED && p->group[i] >= 0;
            fixed |= p->motion[i] == MOTION_FIXED;
        }
        nb->any_rigid = rigid;
        nb->any_fixed = fixed;
    }
    if (T > 1 && n < 200)
        T = 1;
    nb->n_blocks = 1;
    nb->coloured = 0;
    if (multi) {
        if (T == 1) {
            if (build_rows_multi(nb, p, mt, dom, 0, n, &nb->mie, &nb->contact) != DEM2D_OK)
                return DEM2D_ERUN;
            make_windows(&nb->mie, n, nb->kernels->width, nb->index_bits, all);
            return finish(nb, p);
        }
        for (t = 0; t <= T; t++)
            bounds[t] = t == T ? n : n / (size_t)T * (size_t)t;
        if (build_blocks(nb, p, c, mt, dom, bounds, T, T, 1) != DEM2D_OK)
            return DEM2D_ERUN;
        return finish(nb, p);
    }
    {
        int B = colour_bands(c, n);
        /* bands of ny / B rows, the first ny % B a row higher */
        for (t = 0, bounds[0] = 0; B > 1 && t < B; t++)
            bounds[t + 1] = bounds[t] + (size_t)c->nx * (size_t)(c->ny / B + (t < c->ny % B));
        if (B > 1 && !bands_hold_windows(c, bounds, B, dom->periodic_y, nb->kernels->width))
            B = 1; /* two bands too sparse for a window (a gas): one piece, on buffers */
        if (B == 1) {
            if (build_rows(nb, p, c, mt, dom, 0, c->n_cells, &nb->mie, &nb->contact) != DEM2D_OK)
                return DEM2D_ERUN;
            make_windows(&nb->mie, n, nb->kernels->width, nb->index_bits, all);
            return finish(nb, p);
        }
        if (build_blocks(nb, p, c, mt, dom, bounds, B, T, 0) != DEM2D_OK)
            return DEM2D_ERUN;
        nb->coloured = 1;
    }
    return finish(nb, p);
}

static int ensure_parts(struct neighbours *nb, int B)
{
    if (nb->parts && nb->n_parts >= B)
        return DEM2D_OK;
    if (nb->parts) {
        int t;
        for (t = 0; t < 2 * nb->n_parts; t++)
            list_free(&nb->parts[t]);
        free(nb->parts);
    }
    nb->parts = util_calloc(2 * (size_t)B, sizeof *nb->parts);
    if (!nb->parts)
        return DEM2D_ERUN;
    nb->n_parts = B;
    return DEM2D_OK;
}

/* Remember the state of the build. */
static int finish(struct neighbours *nb, const struct particles *p)
{
    size_t n = p->n;
    if (neighbours_reserve(nb, n) != DEM2D_OK)
        return DEM2D_ERUN;
    {
        size_t i;
#pragma omp parallel for num_threads(nb->n_threads < 1 ? 1 : nb->n_threads) schedule(static) if (n > 10000)
        for (i = 0; i < n; i++) {
            nb->x0[i] = p->x[i];
            nb->y0[i] = p->y[i];
            nb->r0[i] = p->radius[i];
        }
    }
    nb->n = n;
    nb->version = p->version;
    nb->order = p->order;
    /* a pair may be listed through several images only where a periodic side is short */
    nb->repeats_j = !nb->wide;
    if (nb->n_blocks <= 1) {
        nb->block_row[0] = 0;
        nb->block_row[1] = n;
    }
    nb->n_builds++;
    return DEM2D_OK;
}

int neighbours_reserve(struct neighbours *nb, size_t n)
{
    if (n > nb->cap) {
        double *x0 = util_realloc(nb->x0, n, sizeof *x0), *y0, *r0;
        if (!x0)
            return DEM2D_ERUN;
        nb->x0 = x0;
        if (!(y0 = util_realloc(nb->y0, n, sizeof *y0)))
            return DEM2D_ERUN;
        nb->y0 = y0;
        if (!(r0 = util_realloc(nb->r0, n, sizeof *r0)))
            return DEM2D_ERUN;
        nb->r0 = r0;
        nb->cap = n;
    }
    return DEM2D_OK;
}

int neighbours_state(struct neighbours *nb, const struct particles *p, struct state *st)
{
    int err = state_add(st, "neighbours", "x0", STATE_F64, nb->x0, p->n) != DEM2D_OK;
    err |= state_add(st, "neighbours", "y0", STATE_F64, nb->y0, p->n) != DEM2D_OK;
    err |= state_add(st, "neighbours", "r0", STATE_F64, nb->r0, p->n) != DEM2D_OK;
    err |= state_add(st, "neighbours", "n_builds", STATE_I64, &nb->n_builds, 1) != DEM2D_OK;
    /* skin = auto depends on the radii at the start, which growth and decay change */
    err |= state_add(st, "neighbours", "skin", STATE_F64, &nb->skin, 1) != DEM2D_OK;
    return err ? DEM2D_ERUN : DEM2D_OK;
}

int neighbours_restore(struct neighbours *nb, struct particles *p, struct cells *c, const struct materials *mt,
                       const struct domain_params *dom)
{
    size_t n = p->n, i;
    double *keep = util_calloc(3 * (n ? n : 1), sizeof *keep);
    int64_t *ids = util_calloc(n ? n : 1, sizeof *ids);
    int64_t n_builds = nb->n_builds;
    int rc = DEM2D_OK;
    if (!keep || !ids) {
        free(keep);
        free(ids);
        return DEM2D_ERUN;
    }
    for (i = 0; i < n && n_builds >= 1; i++)
        if (!isfinite(nb->x0[i] + nb->y0[i]) || !(nb->r0[i] > 0) || !isfinite(nb->r0[i]))
            n_builds = 0; /* the cell grid cannot bin such a position: not a state dem2d saved */
    if (n_builds < 1) {
        DEM2D_ERROR("resume: the saved state of the last list build is not one dem2d wrote (%lld builds, or a "
                    "position or radius that is not a finite positive number)",
                    (long long)nb->n_builds);
        free(keep);
        free(ids);
        return DEM2D_EINPUT;
    }
    /* the build reads x, y and radius: give it those of the last build */
    memcpy(keep, p->x, n * sizeof *keep);
    memcpy(keep + n, p->y, n * sizeof *keep);
    memcpy(keep + 2 * n, p->radius, n * sizeof *keep);
    memcpy(ids, p->id, n * sizeof *ids);
    memcpy(p->x, nb->x0, n * sizeof *keep);
    memcpy(p->y, nb->y0, n * sizeof *keep);
    memcpy(p->radius, nb->r0, n * sizeof *keep);
    if (neighbours_build(nb, p, c, mt, dom) != DEM2D_OK)
        rc = DEM2D_ERUN;
    for (i = 0; i < n && rc == DEM2D_OK; i++)
        if (p->id[i] != ids[i]) {
            DEM2D_ERROR("resume: the neighbour lists could not be rebuilt in the order of the checkpoint");
            rc = DEM2D_ERUN;
        }
    memcpy(p->x, keep, n * sizeof *keep);
    memcpy(p->y, keep + n, n * sizeof *keep);
    memcpy(p->radius, keep + 2 * n, n * sizeof *keep);
    nb->n_builds = n_builds;
    free(keep);
    free(ids);
    return rc;
}

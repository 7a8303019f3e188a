/** @file test_cells.c
 * The cell list against brute force on random polydisperse disks (radius
 * ratio up to 10), walls and periodic edges, and the tiny-box fallback:
 * identical pair sets, and forces, energies and the pair virial equal to
 * rounding. Newton's third law: the forces sum to zero to rounding. Small
 * periodic boxes (a side shorter than twice the range) against the brute
 * force of the box replicated: every image within range, i with its own. */
#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "dem2d/cells.h"
#include "dem2d/forces.h"
#include "dem2d/kernels.h"
#include "dem2d/neighbours.h"
#include "dem2d/pair.h"


struct ctx {
    const struct materials *mt;
};

static double range2(const struct particles *p, size_t i, size_t j, void *vctx)
{
    const struct ctx *c = vctx;
    double s = p->radius[i] + p->radius[j];
    return materials_law(c->mt, p->material[i], p->material[j])->cutoff2 * s * s;
}

static int cmp_pair(const void *a, const void *b)
{
    const size_t *x = a, *y = b;
    if (x[0] != y[0])
        return x[0] < y[0] ? -1 : 1;
    return x[1] < y[1] ? -1 : x[1] > y[1];
}

/* The images the brute force takes along an axis of side L for a range
 * rc: the nearest only where L >= 2 rc (no other can be in range), else
 * every one up to ceil(rc / L) + 1 boxes away (positions may have moved a
 * little past the edges). */
static long images_to_take(int periodic, double L, double rc)
{
    return !periodic || 2 * rc <= L ? 0 : (long)ceil(rc / L) + 1;
}

/* Two materials; radii log-uniform over [rmin, ratio * rmin]. n_mat: 1 one
 * material, 2 two in turn, 3 two of which only the first interacts, 4 two
 * by size (the large disks one, the small the other: grains and hydrate,
 * each size class then holds one material). */
static void make_system(struct particles *p, struct materials *mt, const struct domain_params *d, size_t n,
                        double ratio, int n_mat, gsl_rng *rng)
{
    size_t i;
    struct law_params l[2] = {{1.0, 0.8, 3.0, 4.0, 0}, {0.5, 1.0, 2.0, 4.0, 1}};
    struct law_params mixed = {sqrt(0.5), sqrt(0.8), 3.0, 4.0, 1};
    memset(mt, 0, sizeof *mt);
    mt->n = 2;
    mt->m = calloc(2, sizeof *mt->m);
    mt->law = calloc(4, sizeof *mt->law);
    mt->m[0].density = 1000;
    mt->m[1].density = 2650;
    materials_resolve_law(&mt->law[0], &l[0]);
    materials_resolve_law(&mt->law[3], &l[1]);
    materials_resolve_law(&mt->law[1], &mixed);
    materials_resolve_law(&mt->law[2], &mixed);
    mt->n = n_mat == 4 ? 2 : (size_t)n_mat;  /* one material: its law is law[0] */
    if (n_mat == 3) {
        /* two materials of which only the first attracts, the other pairs
         * not interacting: the Mie list has one law (the kernel's one_mie) */
        size_t k;
        mt->n = 2;
        for (k = 1; k < 4; k++) {
            mt->law[k].kind = PAIR_NONE;
            mt->law[k].cutoff_factor = mt->law[k].cutoff2 = 0;
        }
    }
    materials_derive(mt);
    particles_init(p, 16);
    for (i = 0; i < n; i++) {
        double r = 0.02 * exp(log(ratio) * gsl_rng_uniform(rng));
        double x = d->xmin + (d->xmax - d->xmin) * gsl_rng_uniform(rng);
        double y = d->ymin + (d->ymax - d->ymin) * gsl_rng_uniform(rng);
        struct particle_spec ps;
        memset(&ps, 0, sizeof ps);
        ps.x = x;
        ps.y = y;
        ps.radius = r;
        ps.material = n_mat == 4 ? r > 0.02 * sqrt(ratio) : (int32_t)(i % mt->n);
        ps.motion = MOTION_FREE;
        ps.group = -1;
        ps.id = PARTICLES_ID_NEXT;
        particles_append(p, mt, &ps);
    }
}

/* All pairs of the box replicated: with the minimum image, and in a small
 * box (a side shorter than twice the range) through every image within
 * range, i with its own images once per pair {+n, -n}. Forces, energy
 * shares, the total energy, the pair virial w (xx, yy, xy: sum r_ij,a
 * F_ij,b) and (if pairs, room for cap) the pair list, a pair once per
 * image. Returns the pair count. */
static size_t brute(const struct particles *p, const struct materials *mt, const struct domain_params *d,
                    double *fx, double *fy, double *pe, double *e, double *w, size_t *pairs, size_t cap)
{
    struct ctx ctx;
    size_t i, j, n = p->n, count = 0;
    double lx = d->xmax - d->xmin, ly = d->ymax - d->ymin, rc = neighbours_range(p, mt);
    long nx = images_to_take(d->periodic_x, lx, rc), ny = images_to_take(d->periodic_y, ly, rc), mx, my;
    ctx.mt = mt;
    memset(fx, 0, n * sizeof *fx);
    memset(fy, 0, n * sizeof *fy);
    memset(pe, 0, n * sizeof *pe);
    *e = 0;
    w[0] = w[1] = w[2] = 0;
    for (i = 0; i < n; i++)
        for (j = i; j < n; j++)
            for (my = -ny; my <= ny; my++)
                for (mx = -nx; mx <= nx; mx++) {
            double dx = p->x[i] - p->x[j], dy = p->y[i] - p->y[j];
            struct pair_result res = {0, 0, 0, 0};
            /* i with itself: one of each {+n, -n}, and not n = 0 */
            if (j == i && !(my > 0 || (my == 0 && mx > 0)))
                continue;
            if (nx == 0 && d->periodic_x)
                dx -= lx * nearbyint(dx / lx);
            if (ny == 0 && d->periodic_y)
                dy -= ly * nearbyint(dy / ly);
            dx -= (double)mx * lx;
            dy -= (double)my * ly;
            if (dx * dx + dy * dy >= range2(p, i, j, &ctx))
                continue;
            if (pairs && count < cap) {
                pairs[2 * count] = i;
                pairs[2 * count + 1] = j;
            }
            count++;
            pair_mie_spring(materials_law(mt, p->material[i], p->material[j]), p->radius[i] + p->radius[j],
                            dx * dx + dy * dy, &res);
            fx[i] += res.f_over_r * dx;
            fy[i] += res.f_over_r * dy;
            fx[j] -= res.f_over_r * dx;
            fy[j] -= res.f_over_r * dy;
            pe[i] += 0.5 * (res.w_mie + res.w_spring);
            pe[j] += 0.5 * (res.w_mie + res.w_spring);
            *e += res.w_mie + res.w_spring;
            w[0] += dx * res.f_over_r * dx;
            w[1] += dy * res.f_over_r * dy;
            w[2] += dx * res.f_over_r * dy;
                }
    return count;
}

/* dem2d's forces through the Verlet list against the brute force, now. */
static void compare_forces_with(const char *label, struct particles *p, const struct neighbours *nb,
                                const struct materials *mt, const struct domain_params *d,
                                const struct kernel_set *k)
{
    size_t i, n = p->n, n_ref;
    double *fx = calloc(n, sizeof *fx), *fy = calloc(n, sizeof *fy), *pe = calloc(n, sizeof *pe);
    double e_ref, w_ref[3], w_scale, fmax = 0, dfmax = 0, sum_fx = 0, sum_fy = 0, sum_abs = 0;
    struct force_totals tot;
    struct contacts ct;
    struct forces_ws one; /* one thread */
    forces_ws_init(&one, 1);
    n_ref = brute(p, mt, d, fx, fy, pe, &e_ref, w_ref, NULL, 0);
    w_scale = fabs(w_ref[0]) > fabs(w_ref[1]) ? fabs(w_ref[0]) : fabs(w_ref[1]);
    w_scale = fabs(w_ref[2]) > w_scale ? fabs(w_ref[2]) : w_scale;
    contacts_init(&ct);
    /* the forces-only kernel (the one most steps take) */
    forces_clear(p, 0);
    CHECK(forces_compute(p, nb, mt, d, &ct, 0.0, 0, &one, &tot) == DEM2D_OK, "%s: forces only", label);
    for (i = 0; i < n; i++) {
        double f = hypot(fx[i], fy[i]), err = hypot(p->fx[i] - fx[i], p->fy[i] - fy[i]);
        fmax = f > fmax ? f : fmax;
        dfmax = err > dfmax ? err : dfmax;
    }
    CHECK(dfmax <= 1e-12 * fmax, "%s: forces-only kernel differs by %g of the largest force", label, dfmax / fmax);
    CHECK(tot.n_pairs == (long)n_ref, "%s: forces only: interacting pairs %ld vs %zu", label, tot.n_pairs, n_ref);
    /* a step without energies computes no virial either */
    CHECK(tot.virial_xx == 0 && tot.virial_yy == 0 && tot.virial_xy == 0, "%s: forces only: a virial", label);
    {
        /* and on threads (a list built in blocks for T threads: each on its own
         * thread; else, coloured bands or one piece, two) */
        struct forces_ws ws;
        forces_ws_init(&ws, nb->n_blocks > 1 && !nb->coloured ? nb->n_blocks : 2);
        forces_clear(p, 0);
        CHECK(forces_compute(p, nb, mt, d, &ct, 0.0, 0, &ws, &tot) == DEM2D_OK, "%s: forces on threads", label);
        dfmax = 0;
        for (i = 0; i < n; i++) {
            double err = hypot(p->fx[i] - fx[i], p->fy[i] - fy[i]);
            dfmax = err > dfmax ? err : dfmax;
        }
        CHECK(dfmax <= 1e-12 * fmax, "%s: forces on %d threads differ by %g of the largest force", label,
              ws.n_threads, dfmax / fmax);
        CHECK(tot.n_pairs == (long)n_ref, "%s: threads: interacting pairs %ld vs %zu", label, tot.n_pairs, n_ref);
        /* with energies, the pair virial summed over the threads' totals */
        forces_clear(p, FORCES_ENERGY);
        CHECK(forces_compute(p, nb, mt, d, &ct, 0.0, FORCES_ENERGY, &ws, &tot) == DEM2D_OK,
              "%s: energies on threads", label);
        CHECK_CLOSE(tot.virial_xx, w_ref[0], 1e-12, w_scale);
        CHECK_CLOSE(tot.virial_yy, w_ref[1], 1e-12, w_scale);
        CHECK_CLOSE(tot.virial_xy, w_ref[2], 1e-12, w_scale);
        forces_ws_free(&ws);
    }
    fmax = dfmax = 0;
    forces_clear(p, FORCES_ENERGY);
    CHECK(forces_compute(p, nb, mt, d, &ct, 0.0, FORCES_ENERGY, &one, &tot) == DEM2D_OK, "%s: forces", label);
    for (i = 0; i < n; i++) {
        double f = hypot(fx[i], fy[i]), err = hypot(p->fx[i] - fx[i], p->fy[i] - fy[i]);
        fmax = f > fmax ? f : fmax;
        dfmax = err > dfmax ? err : dfmax;
        sum_fx += p->fx[i];
        sum_fy += p->fy[i];
        sum_abs += fabs(p->fx[i]) + fabs(p->fy[i]);
        CHECK_CLOSE(p->pe[i], pe[i], 1e-11, 1e-12 * fabs(e_ref) / (double)n);
    }
    CHECK(dfmax <= 1e-12 * fmax, "%s: force differs by %g of the largest force %g", label, dfmax / fmax, fmax);
    CHECK_CLOSE(tot.mie + tot.spring, e_ref, 1e-12, 0);
    CHECK(w_scale > 0, "%s: the case has a pair virial", label);
    CHECK_CLOSE(tot.virial_xx, w_ref[0], 1e-12, w_scale);
    CHECK_CLOSE(tot.virial_yy, w_ref[1], 1e-12, w_scale);
    CHECK_CLOSE(tot.virial_xy, w_ref[2], 1e-12, w_scale);
    CHECK(tot.n_pairs == (long)n_ref, "%s: interacting pairs %ld vs %zu", label, tot.n_pairs, n_ref);
    CHECK(fabs(sum_fx) <= 1e-13 * sum_abs && fabs(sum_fy) <= 1e-13 * sum_abs,
          "%s: Newton's third law: sum F = (%g, %g) of %g", label, sum_fx, sum_fy, sum_abs);
    {
        double dw = fabs(tot.virial_xx - w_ref[0]);
        dw = fabs(tot.virial_yy - w_ref[1]) > dw ? fabs(tot.virial_yy - w_ref[1]) : dw;
        dw = fabs(tot.virial_xy - w_ref[2]) > dw ? fabs(tot.virial_xy - w_ref[2]) : dw;
        printf("%s, %s kernels: %zu disks, %zu pairs in range, %zu in the list, max force error %.2g, virial "
               "error %.2g\n",
               label, k->name, n, n_ref, nb->mie.n_pairs, dfmax / fmax, dw / w_scale);
    }
    {
        /* the force bits do not depend on what else a step asks for (so
         * that a run resumed at a step without energies repeats the bits) */
        unsigned w;
        int differ = 0;
        memcpy(fx, p->fx, n * sizeof *fx);
        memcpy(fy, p->fy, n * sizeof *fy);
        for (w = 0; w <= FORCES_KNOWN; w++) {
            forces_clear(p, w);
            CHECK(forces_compute(p, nb, mt, d, &ct, 0.0, w, &one, &tot) == DEM2D_OK, "%s: request %u", label, w);
            differ += memcmp(fx, p->fx, n * sizeof *fx) != 0 || memcmp(fy, p->fy, n * sizeof *fy) != 0;
        }
        CHECK(differ == 0, "%s, %s kernels: %d of %u requests give other force bits than energies alone", label,
              k->name, differ, FORCES_KNOWN + 1);
    }
    contacts_free(&ct);
    forces_ws_free(&one);
    free(fx);
    free(fy);
    free(pe);
}

/* The list nb again for kernel set k (windows of its width): built from
 * the positions of nb's build, which sort nothing, the positions now kept. */
static void list_for(struct neighbours *out, const struct neighbours *nb, struct particles *p, struct cells *c,
                     const struct materials *mt, const struct domain_params *d, const struct kernel_set *k)
{
    size_t bytes = p->n * sizeof(double);
    double *x = malloc(bytes), *y = malloc(bytes);
    uint64_t order = p->order;
    memcpy(x, p->x, bytes);
    memcpy(y, p->y, bytes);
    memcpy(p->x, nb->x0, bytes);
    memcpy(p->y, nb->y0, bytes);
    neighbours_init(out, nb->skin, nb->n_threads);
    out->kernels = k;
    CHECK(neighbours_build(out, p, c, mt, d) == DEM2D_OK && p->order == order, "list for the %s kernels", k->name);
    memcpy(p->x, x, bytes);
    memcpy(p->y, y, bytes);
    free(x);
    free(y);
}

/* compare_forces_with every kernel set this build has and this processor
 * runs, each through the list nb built for it; the others are named as
 * skipped. */
static void compare_forces(const char *label, struct particles *p, const struct neighbours *nb, struct cells *c,
                           const struct materials *mt, const struct domain_params *d)
{
    int isa;
    for (isa = 0; isa < KERNEL_N_ISA; isa++) {
        const struct kernel_set *k = kernels_compiled((enum kernel_isa)isa);
        if (!k)
            printf("%s: kernel set %d skipped: not in this build\n", label, isa);
        else if (!kernels_supported((enum kernel_isa)isa))
            printf("%s: %s kernels skipped: this processor cannot run them\n", label, k->name);
        else if (k == nb->kernels)
            compare_forces_with(label, p, nb, mt, d, k);
        else {
            struct neighbours nk;
            list_for(&nk, nb, p, c, mt, d, k);
            CHECK(nk.mie.n_pairs > 0 || nb->mie.n_pairs == 0, "%s: a list for the %s kernels", label, k->name);
            compare_forces_with(label, p, &nk, mt, d, k);
            neighbours_free(&nk);
        }
    }
}

/* Row i of the Mie (kind 0) or contact (1) list, whichever block holds it,
 * and its windows' masks (the Mie list's). */
static const uint32_t *list_row(const struct neighbours *nb, int kind, size_t i, size_t *len, const uint8_t **mask)
{
    int b = 0;
    struct pair_list v;
    while (b + 1 < nb->n_blocks && nb->block_row[b + 1] <= i)
        b++;
    neighbours_block(nb, kind ? &nb->contact : &nb->mie, b, &v);
    *len = v.start[i + 1] - v.start[i];
    *mask = v.mask + v.start[i];
    return v.j + v.start[i];
}

/* Forces (and, with energies, the energy shares and totals) on 1, 2 and 3
 * threads from the coloured bands of the list nb, and on 2 from nb2 (built
 * on two threads): the same bits every time. */
static void same_bits_on_threads(const char *label, struct particles *p, const struct neighbours *nb,
                                 const struct neighbours *nb2, const struct materials *mt,
                                 const struct domain_params *d)
{
    size_t n = p->n, bytes = n * sizeof(double);
    double *fx = malloc(bytes), *fy = malloc(bytes), *pe = malloc(bytes);
    unsigned what;
    for (what = 0; what <= FORCES_ENERGY; what += FORCES_ENERGY) {
        int t, differ = 0;
        double e1 = 0, w1[3] = {0, 0, 0};
        for (t = 1; t <= 4; t++) {
            struct forces_ws ws;
            struct force_totals tot;
            struct contacts ct;
            contacts_init(&ct);
            forces_ws_init(&ws, t == 4 ? 2 : t);
            forces_clear(p, what);
            CHECK(forces_compute(p, t == 4 ? nb2 : nb, mt, d, &ct, 0.0, what, &ws, &tot) == DEM2D_OK,
                  "%s: forces on %d threads", label, ws.n_threads);
            if (t == 1) {
                memcpy(fx, p->fx, bytes);
                memcpy(fy, p->fy, bytes);
                memcpy(pe, p->pe, bytes);
                e1 = tot.mie + tot.spring;
                w1[0] = tot.virial_xx;
                w1[1] = tot.virial_yy;
                w1[2] = tot.virial_xy;
            } else
                differ += memcmp(fx, p->fx, bytes) != 0 || memcmp(fy, p->fy, bytes) != 0 ||
                          (what && (memcmp(pe, p->pe, bytes) != 0 || e1 != tot.mie + tot.spring ||
                                    w1[0] != tot.virial_xx || w1[1] != tot.virial_yy || w1[2] != tot.virial_xy));
            forces_ws_free(&ws);
            contacts_free(&ct);
        }
        CHECK(differ == 0, "%s: coloured bands, %s: %d of 3 thread counts give other bits than one thread", label,
              what ? "with energies" : "forces only", differ);
    }
    free(fx);
    free(fy);
    free(pe);
}

static void run_case_n(const char *label, int px, int py, double lx, double ly, size_t n, double ratio,
                       int n_mat, unsigned long seed)
{
    struct domain_params d = {0, lx, 0, ly, px, py, 0, 0, 0};
    struct particles p;
    struct materials mt;
    struct cells c;
    struct neighbours nb;
    struct ctx ctx;
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    size_t *pairs, *ref, n_ref, i;
    long n_pairs;
    double *fx, *fy, *pe, e_ref, w_ref[3], skin;
    char what[128];
    int sub;

    gsl_rng_set(rng, seed);
    make_system(&p, &mt, &d, n, ratio, n_mat, rng);
    ctx.mt = &mt;
    memset(&c, 0, sizeof c);
    /* 1. the cell stencil visits exactly the pairs in range */
    fx = calloc(n, sizeof *fx);
    fy = calloc(n, sizeof *fy);
    pe = calloc(n, sizeof *pe);
    n_ref = brute(&p, &mt, &d, fx, fy, pe, &e_ref, w_ref, NULL, 0);
    ref = malloc(2 * (n_ref + 1) * sizeof *ref);
    brute(&p, &mt, &d, fx, fy, pe, &e_ref, w_ref, ref, n_ref);
    CHECK(n_ref > n / 2, "%s: the case has pairs (%zu)", label, n_ref);
    for (sub = 1; sub <= 2; sub++) {
    CHECK(cells_build(&c, &p, &d, neighbours_range(&p, &mt), sub) == DEM2D_OK, "%s: build", label);
    n_pairs = cells_collect_pairs(&c, &p, range2, &ctx, &pairs);
    CHECK(n_pairs >= 0, "%s: collect", label);
    for (i = 0; i < (size_t)n_pairs; i++)
        if (pairs[2 * i] > pairs[2 * i + 1]) {
            size_t t = pairs[2 * i];
            pairs[2 * i] = pairs[2 * i + 1];
            pairs[2 * i + 1] = t;
        }
    qsort(pairs, (size_t)n_pairs, 2 * sizeof *pairs, cmp_pair);
    CHECK((size_t)n_pairs == n_ref, "%s, %d cells per range: %ld pairs from cells, %zu by brute force", label, sub,
          n_pairs, n_ref);
    if ((size_t)n_pairs == n_ref)
        CHECK(memcmp(pairs, ref, 2 * n_ref * sizeof *ref) == 0, "%s: pair sets differ", label);
    if (c.brute)
        printf("%s, %d cells per range: all-pairs fallback\n", label, sub);
    if (c.images)
        printf("%s, %d cells per range: small box, %d x %d cells, every image along%s%s\n", label, sub, c.nx, c.ny,
               c.image_x ? " x" : "", c.image_y ? " y" : "");
    free(pairs);
    }

    /* 2. the Verlet list (which sorts the particles) gives the brute-force forces */
    skin = 0.2 * 0.02;
    neighbours_init(&nb, skin, 1);
    CHECK(neighbours_build(&nb, &p, &c, &mt, &d) == DEM2D_OK, "%s: list", label);
    compare_forces(label, &p, &nb, &c, &mt, &d);
    if (nb.n_classes > 0)
        printf("%s: %d size classes\n", label, nb.n_classes);
    {
        /* a box is small (images) exactly when a periodic side is shorter than twice the reach */
        double R = neighbours_range(&p, &mt) + skin;
        int small = (px && 2 * R > lx) || (py && 2 * R > ly);
        CHECK(nb.wide == !small && nb.repeats_j == small, "%s: wide %d, repeats_j %d for a %s box", label, nb.wide,
              nb.repeats_j, small ? "small" : "wide");
        CHECK(nb.n_codes == (small ? (size_t)(2 * nb.images_x + 1) * (size_t)(2 * nb.images_y + 1) : 9u) &&
                  nb.index_bits == (nb.n_codes <= 16 ? 28 : 32 - (int)ceil(log2((double)nb.n_codes))),
              "%s: %zu image codes, %d index bits", label, nb.n_codes, nb.index_bits);
        if (small)
            printf("%s: small box, images up to %ld x %ld boxes away, %zu codes, %d index bits%s\n", label,
                   nb.images_x, nb.images_y, nb.n_codes, nb.index_bits, nb.coloured ? ", coloured bands" : "");
    }
    /* the same list built on two threads */
    {
        struct neighbours nb2;
        size_t n_mie = nb.mie.n_pairs, n_con = nb.contact.n_pairs;
        neighbours_init(&nb2, skin, 2);
        CHECK(neighbours_build(&nb2, &p, &c, &mt, &d) == DEM2D_OK, "%s: list on two threads", label);
        CHECK(nb2.mie.n_pairs == n_mie && nb2.contact.n_pairs == n_con, "%s: %zu pairs on two threads, %zu on one",
              label, nb2.mie.n_pairs, n_mie);
        snprintf(what, sizeof what, "%s, list on two threads", label);
        compare_forces(what, &p, &nb2, &c, &mt, &d);
        neighbours_free(&nb2);
        /* the list built on two threads holds, row by row, the list built on one */
        neighbours_init(&nb2, skin, 2);
        CHECK(neighbours_build(&nb2, &p, &c, &mt, &d) == DEM2D_OK, "%s: list on two threads, again", label);
        /* (under 200 disks the list is built on one thread, and so is one grid too
         * small for two bands) */
        CHECK(nb2.n_blocks == (nb2.coloured ? nb.n_blocks : n < 200 || nb.n_classes == 0 ? 1 : 2) &&
                  nb2.coloured == nb.coloured,
              "%s: %d blocks on two threads, %d on one", label, nb2.n_blocks, nb.n_blocks);
        CHECK(nb2.block_row[0] == 0 && nb2.block_row[nb2.n_blocks] == n, "%s: the blocks cover the rows", label);
        {
            size_t rows_differ = 0, len1, len2;
            int kind;
            for (kind = 0; kind < 2; kind++)
                for (i = 0; i < n; i++) {
                    const uint8_t *m1, *m2;
                    const uint32_t *r1 = list_row(&nb, kind, i, &len1, &m1), *r2 = list_row(&nb2, kind, i, &len2, &m2);
                    rows_differ += len1 != len2 || (len1 && (memcmp(r1, r2, len1 * sizeof *r1) ||
                                                             (kind == 0 && memcmp(m1, m2, len1))));
                }
            CHECK(rows_differ == 0, "%s: %zu rows of the blocks differ from the list built on one thread", label,
                  rows_differ);
        }
        if (nb.coloured)
            same_bits_on_threads(label, &p, &nb, &nb2, &mt, &d);
        neighbours_free(&nb2);
        /* three blocks: the middle one's forces reach the rows above and below it */
        neighbours_init(&nb2, skin, 3);
        CHECK(neighbours_build(&nb2, &p, &c, &mt, &d) == DEM2D_OK, "%s: list on three threads", label);
        snprintf(what, sizeof what, "%s, list on three threads", label);
        compare_forces(what, &p, &nb2, &c, &mt, &d);
        neighbours_free(&nb2);
        CHECK(neighbours_build(&nb, &p, &c, &mt, &d) == DEM2D_OK, "%s: list", label);
    }

    /* 3. moved by up to 0.45 skin each (across the periodic edges too): the
     * list still holds, and still gives the brute-force forces */
    for (i = 0; i < n; i++) {
        double a = 2 * DEM2D_PI * gsl_rng_uniform(rng), len = 0.45 * skin * gsl_rng_uniform(rng);
        p.x[i] += len * cos(a);
        p.y[i] += len * sin(a);
    }
    CHECK(!neighbours_stale(&nb, &p), "%s: the list should still hold", label);
    snprintf(what, sizeof what, "%s, moved", label);
    compare_forces(what, &p, &nb, &c, &mt, &d);
    /* and one disk moved by more than half the skin makes it stale */
    p.x[n / 2] = nb.x0[n / 2] + 0.51 * skin;
    p.y[n / 2] = nb.y0[n / 2];
    CHECK(neighbours_stale(&nb, &p), "%s: the list should be stale", label);

    free(ref);
    free(fx);
    free(fy);
    free(pe);
    neighbours_free(&nb);
    cells_free(&c);
    particles_free(&p);
    materials_free(&mt);
    gsl_rng_free(rng);
}

static void run_case(const char *label, int px, int py, double lx, double ly, size_t n, double ratio,
                     unsigned long seed)
{
    run_case_n(label, px, py, lx, ly, n, ratio, 2, seed);
}

/* The limits of a small periodic box: the image count, the particles the
 * index bits left hold, the contact distance; and a wide box as before. */
static void box_limits(void)
{
    struct domain_params d = {0, 1.0, 0, 2.0, 1, 1, 0, 0, 0};
    struct neighbours_images im;
    char why[512];
    neighbours_images(&d, 0.5, &im);
    CHECK(im.wide && im.nx == 1 && im.ny == 1 && im.n_codes == 9 && im.index_bits == 28,
          "a wide box: the 9 codes of the nearest image and 28 index bits");
    neighbours_images(&d, 0.51, &im);
    CHECK(!im.wide && im.nx == 1 && im.ny == 1 && im.n_codes == 9 && im.index_bits == 28,
          "a side under twice the reach: %ld x %ld, %zu codes", im.nx, im.ny, im.n_codes);
    neighbours_images(&d, 2.5, &im);
    CHECK(im.nx == 3 && im.ny == 2 && im.n_codes == 35 && im.index_bits == 26 && im.max_particles == 67108863,
          "reach 2.5 in a 1 x 2 box: %ld x %ld, %zu codes, %d bits", im.nx, im.ny, im.n_codes, im.index_bits);
    CHECK(neighbours_check_box(&d, 2.5, 0, 1000, why, sizeof why) == 0, "reach 2.5: refused (%s)", why);
    CHECK(neighbours_check_box(&d, 2.5, 0, 67108864, why, sizeof why) == 1 && strstr(why, "67108864 particles") &&
              strstr(why, "35 image shifts") && strstr(why, "at most 67108863 particles"),
          "2^26 particles with 35 codes: %s", why);
    CHECK(neighbours_check_box(&d, 50.0, 0, 10, why, sizeof why) == 1 && strstr(why, "101 x 51 periodic images") &&
              strstr(why, "4096 image shifts"),
          "reach 50 in a 1 x 2 box: %s", why);
    CHECK(neighbours_check_box(&d, 1e300, 0, 10, why, sizeof why) == 1 && strstr(why, "at least"),
          "a reach past counting: %s", why);
    /* walls along y: images along x only, 2 nx + 1 codes */
    d.periodic_y = 0;
    neighbours_images(&d, 1000.0, &im);
    CHECK(im.nx == 1000 && im.ny == 0 && im.n_codes == 2001 && im.index_bits == 21, "a slab: %ld x %ld, %zu codes",
          im.nx, im.ny, im.n_codes);
    CHECK(neighbours_check_box(&d, 1000.0, 0, 10, why, sizeof why) == 0, "reach 1000 in a slab: refused (%s)", why);
    /* contacts: a periodic side at least twice the contact distance plus skin */
    d.periodic_y = 1;
    CHECK(neighbours_check_box(&d, 2.5, 0.5, 10, why, sizeof why) == 0, "contact 0.5 in a 1 x 2 box: %s", why);
    CHECK(neighbours_check_box(&d, 2.5, 0.51, 10, why, sizeof why) == 1 && strstr(why, "(1 x 2 m)") &&
              strstr(why, "contact distance plus skin, 0.51 m"),
          "contact 0.51 in a 1 x 2 box: %s", why);
}

int main(void)
{
    box_limits();
    /* rmax = 0.2 with ratio 10, range 3 * 2 * 0.2 = 1.2 m */
    run_case("walls", 0, 0, 10.0, 8.0, 1500, 10.0, 1);
    run_case("periodic", 1, 1, 10.0, 8.0, 1500, 10.0, 2);
    run_case("periodic x", 1, 0, 9.7, 6.1, 1200, 10.0, 3);
    run_case("periodic y", 0, 1, 6.3, 9.1, 1200, 10.0, 4);
    run_case("monodisperse periodic", 1, 1, 4.0, 4.0, 3000, 1.0, 5);
    /* fewer than three cells along a periodic axis: the all-pairs fallback */
    run_case("tiny periodic box", 1, 1, 2.5, 3.3, 150, 10.0, 6);
    run_case("tiny box, walls", 0, 0, 1.0, 1.1, 60, 10.0, 7);
    /* radius ratio 30: several size classes, each with its own grid */
    run_case("ratio 30, periodic", 1, 1, 16.0, 14.0, 2500, 30.0, 8);
    run_case("ratio 30, walls", 0, 0, 12.0, 9.0, 2000, 30.0, 9);
    /* one material (the kernel then has one law; with AVX-512 a vector kernel) */
    run_case_n("one material, periodic", 1, 1, 5.0, 5.0, 3000, 1.0, 1, 10);
    run_case_n("one material, ratio 10, walls", 0, 0, 10.0, 8.0, 1500, 10.0, 1, 11);
    run_case_n("two materials, one Mie law, periodic", 1, 1, 6.0, 6.0, 3000, 3.0, 3, 12);
    /* a material per size: the pairs inside a class take its one law */
    run_case_n("two materials by size, ratio 30, periodic", 1, 1, 16.0, 14.0, 2500, 30.0, 4, 13);
    run_case_n("two materials by size, ratio 30, walls", 0, 0, 12.0, 9.0, 2000, 30.0, 4, 14);
    /* a box narrower than twice the reach of the large disks to the small
     * ones along x (their scan then takes the whole axis, the nearest image),
     * wider along y (the image from the cell index's wrap) */
    run_case_n("ratio 10, box narrower than the cross reach", 1, 1, 1.3, 1.5, 150, 10.0, 2, 15);
    run_case_n("two materials by size, box narrower than the cross reach", 1, 1, 1.3, 1.5, 150, 10.0, 4, 16);
    /* small periodic boxes (a side shorter than twice the range, 0.12 m for
     * radius 0.02 and cutoff 3): a pair through several images, a disk with
     * its own. One grid (ratio up to 3), and size classes (ratio 10). */
    run_case_n("small box, one grid", 1, 1, 0.2, 0.9, 400, 3.0, 2, 17);
    run_case_n("small box, one material", 1, 1, 0.2, 0.9, 400, 3.0, 1, 18);
    run_case_n("thin slab, images 3 boxes away", 1, 1, 0.05, 2.4, 250, 1.0, 2, 19);
    run_case_n("thin slab, one material, walls along y", 1, 0, 0.05, 2.4, 250, 1.0, 1, 20);
    run_case_n("narrow slab along y, walls along x", 0, 1, 3.0, 0.1, 300, 2.0, 2, 21);
    run_case_n("small box along both axes", 1, 1, 0.07, 0.09, 12, 1.0, 2, 22);
    run_case_n("thin slab, ratio 10, size classes", 1, 1, 0.3, 4.0, 600, 10.0, 2, 23);
    run_case_n("thin slab, two materials by size", 1, 1, 0.3, 4.0, 600, 10.0, 4, 24);
    return check_result("test_cells");
}

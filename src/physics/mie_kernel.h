/** @file mie_kernel.h
 * The Mie pair kernel, written once and compiled once per instruction set:
 * kernels_portable.c, kernels_avx2.c and kernels_avx512.c each define a
 * small vector layer and include this file, which defines
 * K_NAME(mie_rows), the struct kernel_set's entry (kernels.h).
 *
 * The layer gives:
 *   KW                      lanes (doubles) per vector
 *   kd, km, ki              vectors of KW doubles, of lane masks, of KW uint32
 *   K_NAME(x)               the set's name for x (kernels_avx2_x, ...)
 *   k_set1(s)               kd with every lane s
 *   k_gather(base, ki)      kd of base[idx[k]]
 *   k_gatheri(base, ki)     ki of the int32 base[idx[k]]
 *   k_fma(a, b, c)          a * b + c (fused where the set has it: the
 *                           same expression gives the same bits on a path)
 *   k_lt(a, b), k_and(m, n), k_andnot(m, n) (m and not n), k_bits(m)
 *   k_lanes(n)              the mask of the first n lanes
 *   k_mask(m)               the mask of the lanes k of the bits k of m
 *   k_popcount(bits)        the number of lanes set
 *   k_sum2(a, b, &sa, &sb)  optional: the lane sums of a and b at once (in a fixed
 *                           order of its own; else each is summed lane by lane)
 *   k_sel(m, a, b)          m ? a : b lane by lane
 *   K_NEWTON, k_rsqrt0(x)   an estimate of 1 / sqrt(x) that K_NEWTON Newton steps
 *                           bring to about an ulp; or K_NEWTON 0 and k_sqrt(x),
 *                           the correctly rounded square root, and 1/r is a divide
 *   k_scatter_add(base, ki, v, bits): base[idx[k]] += v[k] for the lanes in
 *                           bits, one after the other: right also when
 *                           an index repeats (a pair through two images)
 *   K_HW_SCATTER            1 with a vector scatter (k_scatter_add_hw), valid
 *                           only for distinct indices
 *
 * One row i at a time, one window of its list at a time (neighbours.h: KW
 * consecutive j through one image, a bit for each pair). The force of a pair
 * is the same expression whatever the step asks for besides (energies,
 * stiffness sums, attractive parts) and whatever the specialisation (one
 * law or a table, one radius or many): those only add work after it, so
 * that a resumed run repeats the bits at any stop step. Sums over a row
 * and over the rows go lane by lane, then over the lanes in order. */
#include <stdint.h>
#include <string.h>

#include "dem2d/forces.h"
#include "dem2d/kernels.h"
#include "dem2d/mie_law.h"

/* The first bad lane (an overlap past [run] max_overlap), recomputed in
 * scalar for the report: a pair of which neither disk is free is left out,
 * as in the contact loop (forces.c). */
static __attribute__((noinline, cold)) void K_NAME(bad_pair)(struct force_totals *tot, const struct particles *p,
                                                            const struct neighbours *nb, size_t i, uint32_t e)
{
    size_t j = neighbours_j(nb, e), code = neighbours_code(nb, e);
    double dx = p->x[i] - p->x[j] - nb->shift_x[code], dy = p->y[i] - p->y[j] - nb->shift_y[code];
    double rmin = p->radius[i] < p->radius[j] ? p->radius[i] : p->radius[j];
    if (tot->bad_i >= 0 || (p->motion[i] != MOTION_FREE && p->motion[j] != MOTION_FREE))
        return;
    tot->bad_i = p->id[i];
    tot->bad_j = p->id[j];
    tot->bad_overlap = (p->radius[i] + p->radius[j] - sqrt(dx * dx + dy * dy)) / rmin;
}

/* Row i's windows [q, qe) of list l, one law and one radius (sigma and the
 * squared cutoff cut2 for every pair), after an overlap: its pairs
 * overlapping by more than [run] max_overlap, in order, until one is
 * recorded (K_NAME(bad_pair)). */
static __attribute__((noinline, cold)) void K_NAME(bad_row)(struct force_totals *tot, const struct particles *p,
                                                           const struct neighbours *nb, const struct pair_list *l,
                                                           double lim, double sigma, double cut2, size_t i,
                                                           size_t q, size_t qe)
{
    const uint32_t imask = (1u << nb->index_bits) - 1u;
    for (; q < qe && tot->bad_i < 0; q++) {
        uint32_t e = l->j[q];
        size_t j0 = e & imask, code = e >> nb->index_bits;
        unsigned k;
        for (k = 0; k < (unsigned)KW && tot->bad_i < 0; k++) {
            double dx, dy, r2;
            if (!((l->mask[q] >> k) & 1u))
                continue;
            dx = (p->x[i] - p->x[j0 + k]) - nb->shift_x[code];
            dy = (p->y[i] - p->y[j0 + k]) - nb->shift_y[code];
            r2 = dx * dx + dy * dy;
            if (r2 < cut2 && sigma - sqrt(r2) > lim * p->radius[i])
                K_NAME(bad_pair)(tot, p, nb, i, e + k);
        }
    }
}

static inline double K_NAME(sum)(kd v)
{
    double t = v[0];
    int k;
    for (k = 1; k < KW; k++)
        t += v[k];
    return t;
}

/* 1 / sqrt(x): correctly rounded sqrt and divide, or the layer's estimate
 * and K_NEWTON Newton steps y (3/2 - x y^2 / 2) */
static inline kd K_NAME(rsqrt)(kd x)
{
#if K_NEWTON == 0
    return k_set1(1.0) / k_sqrt(x);
#else
    const kd three_halves = k_set1(1.5), hx = k_set1(0.5) * x;
    kd y = k_rsqrt0(x);
    int k;
    for (k = 0; k < K_NEWTON; k++)
        y = y * k_fma(-hx, y * y, three_halves);
    return y;
#endif
}

static inline void K_NAME(add_to)(double *restrict base, ki idx, kd v, unsigned bits, int repeats)
{
#if K_HW_SCATTER
    if (!repeats) {
        k_scatter_add_hw(base, idx, v, bits);
        return;
    }
#endif
    (void)repeats;
    k_scatter_add(base, idx, v, bits);
}

/* The law of a lane: one law (constants) or the table's (gathered), as
 * vectors; the products below are the scalar reference's, lane by lane. */
struct K_NAME(law) {
    kd c42g, kfg, cut2, g, shift;
};

/* The materials' table of laws as gather bases: law[k].field is base[k * stride]. */
struct K_NAME(table) {
    const double *g, *kf, *c2, *sh;
    int stride;
};

static inline struct K_NAME(table) K_NAME(table_of)(const struct materials *mt)
{
    const char *tab = (const char *)mt->law;
    struct K_NAME(table) t;
    t.stride = (int)(sizeof(struct pair_law) / sizeof(double));
    t.g = (const double *)(tab + offsetof(struct pair_law, g));
    t.kf = (const double *)(tab + offsetof(struct pair_law, k_factor));
    t.c2 = (const double *)(tab + offsetof(struct pair_law, cutoff2));
    t.sh = (const double *)(tab + offsetof(struct pair_law, shift));
    return t;
}

/* Law L in every lane (the one law of every Mie pair). */
static inline struct K_NAME(law) K_NAME(law_one)(const struct pair_law *L)
{
    struct K_NAME(law) v;
    v.g = k_set1(L->g);
    v.kfg = k_set1(L->k_factor) * v.g;
    v.c42g = k_set1(42.0) * v.g;
    v.cut2 = k_set1(L->cutoff2);
    v.shift = k_set1(L->shift);
    return v;
}

/* The laws between a row of material m_i (lrow = m_i times the
 * materials' count) and the lanes' materials mj, gathered from the table. */
static inline struct K_NAME(law) K_NAME(law_at)(const struct K_NAME(table) *t, ki mj, int lrow)
{
    ki lv = (mj + (unsigned)lrow) * (unsigned)t->stride;
    struct K_NAME(law) L;
    L.g = k_gather(t->g, lv);
    L.kfg = k_gather(t->kf, lv) * L.g;
    L.c42g = k_set1(42.0) * L.g;
    L.cut2 = k_gather(t->c2, lv);
    L.shift = k_gather(t->sh, lv);
    return L;
}

/* What a row and a call sum up, lane by lane. */
struct K_NAME(acc) {
    kd fxi, fyi, fxai, fyai, pei, kri;         /* row i's */
    kd e_mie, e_spring, w_xx, w_yy, w_xy;      /* the call's */
    long n_pairs;
    unsigned over;                             /* row i's lanes that overlapped past [run] max_overlap
                                                  (one law, one radius) */
};

/* What does not change over a call. */
struct K_NAME(fixed) {
    const struct particles *p;
    const struct neighbours *nb;
    const struct materials *mt;
    double *restrict fx, *restrict fy, *restrict fxa, *restrict fya, *restrict pe, *restrict stiff;
    struct K_NAME(law) law1;
    kd sig_u, cut_u, krep_u, lim_v, lim_r;
    int repeats;
    struct K_NAME(table) tab;
};

/* KW doubles in memory at any double's address. Unlike a memcpy or an
 * intrinsic's type, it aliases doubles only, so that the compiler need not
 * reload the kernel's pointers after each update. */
typedef double K_NAME(du) __attribute__((vector_size(KW * sizeof(double)), aligned(sizeof(double))));

static inline kd K_NAME(load)(const double *at)
{
    return (kd) * (const K_NAME(du) *)at;
}

/* base[j0 + k] += v[k]: the contiguous update of a window */
static inline void K_NAME(add_run)(double *restrict base, size_t j0, kd v)
{
    K_NAME(du) *at = (K_NAME(du) *)(base + j0);
    *at = *at + (K_NAME(du))v;
}

/* One window of row i: the j0 + k of the bits k of m, through image code
 * (list entry e = j0 | code << index_bits). A window within the particles
 * (run = 1, every window but one reaching past the last particle) is
 * loaded and updated as it lies in memory, all KW lanes (those outside m
 * add zero: the list builder places every window where the row's thread
 * may write, neighbours.c); the other lanes by lane, those past the end
 * replaced by i itself. The force is the same expression either way. */
static inline __attribute__((always_inline)) void
K_NAME(chunk)(const struct K_NAME(fixed) *c, struct K_NAME(acc) *acc, size_t i, kd xi, kd yi, kd ri, int lrow,
              uint32_t e, size_t j0, size_t code, unsigned m, ki jv, const int run, const unsigned what,
              const int one_law, const int uniform, struct force_totals *tot)
{
    const struct particles *p = c->p;
    const struct neighbours *nb = c->nb;
    const kd zero = k_set1(0.0), one = k_set1(1.0);
    struct K_NAME(law) L;
    kd xj, yj, sx, sy, dx, dy, r2, sigma, rj, cut, rinv, s, u, s2, s6, s7, f, krep = zero, fdx, fdy;
    km in, over;
    unsigned b_in, b_over;
    if (run) {
        xj = K_NAME(load)(p->x + j0);
        yj = K_NAME(load)(p->y + j0);
    } else {
        xj = k_gather(p->x, jv);
        yj = k_gather(p->y, jv);
    }
    sx = k_set1(nb->shift_x[code]);
    sy = k_set1(nb->shift_y[code]);
    dx = (xi - xj) - sx;
    dy = (yi - yj) - sy;
    r2 = k_fma(dx, dx, dy * dy);
    if (one_law)
        L = c->law1;
    else {
        ki mj;
        if (run)
            memcpy(&mj, p->material + j0, sizeof mj);
        else
            mj = k_gatheri(p->material, jv);
        L = K_NAME(law_at)(&c->tab, mj, lrow);
    }
    if (uniform && one_law) {
        rj = ri;
        sigma = c->sig_u;
        cut = c->cut_u;
    } else {
        if (uniform)
            rj = ri;
        else if (run)
            rj = K_NAME(load)(p->radius + j0);
        else
            rj = k_gather(p->radius, jv);
        sigma = ri + rj;
        cut = L.cut2 * (sigma * sigma);
    }
    in = k_and(k_lt(r2, cut), k_mask(m));
    b_in = k_bits(in);
    if (!b_in)
        return;
    acc->n_pairs += k_popcount(b_in);
    rinv = K_NAME(rsqrt)(k_sel(in, r2, one));
    s = sigma * rinv;
    u = s - one;
    s2 = s * s;
    s6 = s2 * s2 * s2;
    s7 = s6 * s;
    f = MIE_LAW_FR_MIE(L.c42g, s7, u, rinv);
    over = k_and(in, k_lt(one, s));
    b_over = k_bits(over);
    if (uniform && one_law) {
        /* no branch on the overlaps (rare, and known late): the spring
         * everywhere, and the row checked for [run] max_overlap at its end */
        krep = c->krep_u;
        f = k_sel(over, MIE_LAW_FR_SPRING(krep, u), f);
        if (c->mt->max_overlap > 0)
            acc->over |= k_bits(k_and(over, k_lt(c->lim_r, sigma - r2 * rinv)));
    } else if (b_over || (what & (FORCES_ENERGY | FORCES_STIFFNESS)))
        krep = L.kfg / sigma;
    if (!(uniform && one_law) && b_over) {
        f = k_sel(over, MIE_LAW_FR_SPRING(krep, u), f);
        if (c->mt->max_overlap > 0) {
            kd d = sigma - r2 * rinv, rmin = k_sel(k_lt(ri, rj), ri, rj);
            unsigned bad = k_bits(k_and(over, k_lt(c->lim_v * rmin, d)));
            /* each bad lane until one is recorded (a pair of no free disk is not) */
            for (; bad && tot->bad_i < 0; bad &= bad - 1)
                K_NAME(bad_pair)(tot, p, nb, i, e + (uint32_t)__builtin_ctz(bad));
        }
    }
    f = k_sel(in, f, zero);
    fdx = f * dx;
    fdy = f * dy;
    acc->fxi += fdx;
    acc->fyi += fdy;
#define K_ADD(base, v, bits)                                                                                  \
    do {                                                                                                      \
        if (run)                                                                                              \
            K_NAME(add_run)((base), j0, (v));                                                                 \
        else                                                                                                  \
            K_NAME(add_to)((base), jv, (v), (bits), c->repeats);                                              \
    } while (0)
    K_ADD(c->fx, -fdx, b_in);
    K_ADD(c->fy, -fdy, b_in);
    if (what & FORCES_ATTRACTIVE) {
        km att = k_andnot(in, over);
        kd ax = k_sel(att, fdx, zero), ay = k_sel(att, fdy, zero);
        unsigned b_att = k_bits(att);
        acc->fxai += ax;
        acc->fyai += ay;
        if (b_att) {
            K_ADD(c->fxa, -ax, b_att);
            K_ADD(c->fya, -ay, b_att);
        }
    }
    if (what & FORCES_ENERGY) {
        kd gsig = L.g * sigma, d = sigma - r2 * rinv, half;
        kd wm = k_sel(over, MIE_LAW_W_CORE(gsig, L.shift), MIE_LAW_W_MIE(gsig, s6, s7, L.shift));
        kd ws = k_sel(over, MIE_LAW_W_SPRING(krep, d), zero);
        wm = k_sel(in, wm, zero);
        acc->e_mie += wm;
        acc->e_spring += ws;
        half = k_set1(0.5) * (wm + ws);
        acc->pei += half;
        K_ADD(c->pe, half, b_in);
        /* the pair virial r_ij,a F_ij,b, F_ij = f r_ij (central) */
        acc->w_xx += fdx * dx;
        acc->w_yy += fdy * dy;
        acc->w_xy += fdx * dy;
    }
    if (what & FORCES_STIFFNESS) {
        /* time-step stiffness: k_rep where the law is stiff (docs/model.md §9) */
        km st = k_and(in, k_lt(k_set1(7.0), s * k_set1(8.0)));
        kd kr = k_sel(st, krep, zero);
        unsigned b_st = k_bits(st);
        acc->kri += kr;
        if (b_st)
            K_ADD(c->stiff, kr, b_st);
    }
#undef K_ADD
}

static inline __attribute__((always_inline)) void
K_NAME(rows)(const struct mie_args *a, size_t i0, size_t i1, const unsigned what, const int one_law,
             const int uniform, struct force_totals *tot)
{
    const struct particles *p = a->p;
    const struct neighbours *nb = a->nb;
    const struct pair_list *l = a->l;
    const struct materials *mt = a->mt;
    const int ib = nb->index_bits;
    const uint32_t imask = (1u << ib) - 1u;
    const size_t n = p->n;
    const kd zero = k_set1(0.0);
    ki iota;
    struct K_NAME(fixed) c;
    struct K_NAME(acc) acc;
    size_t i;
    int k;

    for (k = 0; k < KW; k++)
        iota[k] = (uint32_t)k;
    memset(&c, 0, sizeof c);
    c.p = p;
    c.nb = nb;
    c.mt = mt;
    c.fx = a->fx;
    c.fy = a->fy;
    c.fxa = a->fxa;
    c.fya = a->fya;
    c.pe = a->pe;
    c.stiff = a->stiff;
    c.repeats = nb->repeats_j;
    c.lim_v = k_set1(mt->max_overlap);
    c.tab = K_NAME(table_of)(mt);
    if (one_law) {
        c.law1 = K_NAME(law_one)(&mt->law[mt->one_mie]);
        if (uniform) {
            c.sig_u = k_set1(a->uniform) + k_set1(a->uniform);
            c.cut_u = c.law1.cut2 * (c.sig_u * c.sig_u);
            c.krep_u = c.law1.kfg / c.sig_u;
            c.lim_r = c.lim_v * k_set1(a->uniform);
        }
    }
    acc.e_mie = acc.e_spring = acc.w_xx = acc.w_yy = acc.w_xy = zero;
    acc.n_pairs = 0;
    for (i = i0; i < i1; i++) {
        const kd xi = k_set1(p->x[i]), yi = k_set1(p->y[i]), ri = k_set1(p->radius[i]);
        const int lrow = p->material[i] * (int)mt->n;
        size_t q = l->start[i], qe = l->start[i + 1];
        acc.fxi = acc.fyi = acc.fxai = acc.fyai = acc.pei = acc.kri = zero;
        acc.over = 0;
        for (; q < qe; q++) {
            const uint32_t e = l->j[q];
            const size_t j0 = e & imask, code = e >> ib;
            const unsigned m = l->mask[q];
            if (j0 + KW <= n)
                K_NAME(chunk)(&c, &acc, i, xi, yi, ri, lrow, e, j0, code, m, iota, 1, what, one_law, uniform, tot);
            else {
                /* the last particles: lanes past them read and add to i (outside m) */
                ki jv = (uint32_t)j0 + iota, keep = (ki)(jv < (uint32_t)n);
                jv = (jv & keep) | (~keep & (uint32_t)i);
                K_NAME(chunk)(&c, &acc, i, xi, yi, ri, lrow, e, j0, code, m, jv, 0, what, one_law, uniform, tot);
            }
        }
        if (uniform && one_law && acc.over)
            K_NAME(bad_row)(tot, p, nb, l, mt->max_overlap, c.sig_u[0], c.cut_u[0], i, l->start[i], qe);
#ifdef k_sum2
        {
            double sx, sy;
            k_sum2(acc.fxi, acc.fyi, &sx, &sy);
            c.fx[i] += sx;
            c.fy[i] += sy;
        }
#else
        c.fx[i] += K_NAME(sum)(acc.fxi);
        c.fy[i] += K_NAME(sum)(acc.fyi);
#endif
        if (what & FORCES_ATTRACTIVE) {
            c.fxa[i] += K_NAME(sum)(acc.fxai);
            c.fya[i] += K_NAME(sum)(acc.fyai);
        }
        if (what & FORCES_ENERGY)
            c.pe[i] += K_NAME(sum)(acc.pei);
        if (what & FORCES_STIFFNESS)
            c.stiff[i] += K_NAME(sum)(acc.kri);
    }
    tot->mie += K_NAME(sum)(acc.e_mie);
    tot->spring += K_NAME(sum)(acc.e_spring);
    tot->virial_xx += K_NAME(sum)(acc.w_xx);
    tot->virial_yy += K_NAME(sum)(acc.w_yy);
    tot->virial_xy += K_NAME(sum)(acc.w_xy);
    tot->n_pairs += acc.n_pairs;
}

/* The energy W(r) of one law at contact distance sigma, lane by lane, as
 * the force step's K_NAME(chunk) gives it: the Mie branch, or past contact
 * the core's value and the overlap spring (its divide only when a lane of
 * `lanes` overlaps). rinv = 1 / r, r = r2 rinv. */
static inline kd K_NAME(w_law)(const struct K_NAME(law) *L, kd sigma, kd r2, kd rinv, km lanes)
{
    const kd one = k_set1(1.0);
    kd s = sigma * rinv, s2 = s * s, s6 = s2 * s2 * s2, s7 = s6 * s, gsig = L->g * sigma;
    kd w = MIE_LAW_W_MIE(gsig, s6, s7, L->shift);
    km over = k_and(k_lt(one, s), lanes);
    if (k_bits(over)) {
        kd krep = L->kfg / sigma, d = sigma - r2 * rinv;
        w = k_sel(over, MIE_LAW_W_CORE(gsig, L->shift) + MIE_LAW_W_SPRING(krep, d), w);
    }
    return w;
}

/* One window of row i for the booking (K_NAME(book_rows)): the lanes of m
 * within the cutoff at the radii now (rn) add W, those within it at the
 * radii before (rb) take W off; a NaN radius (a disk not alive then) puts
 * its lanes out of both. */
static inline __attribute__((always_inline)) kd
K_NAME(book_chunk)(const struct book_args *a, const struct K_NAME(law) *law1, const struct K_NAME(table) *tab,
                   kd xi, kd yi, kd rin, kd rib, int lrow, size_t j0, size_t code, unsigned m, ki jv, const int run,
                   const int one_law)
{
    const struct particles *p = a->p;
    const struct neighbours *nb = a->nb;
    const kd zero = k_set1(0.0), one = k_set1(1.0);
    struct K_NAME(law) L;
    kd xj, yj, rjn, rjb, dx, dy, r2, sn, sb, rinv, w;
    km in_n, in_b, in;
    unsigned bits_n, bits_b;
    if (run) {
        xj = K_NAME(load)(p->x + j0);
        yj = K_NAME(load)(p->y + j0);
        rjn = K_NAME(load)(a->rn + j0);
        rjb = K_NAME(load)(a->rb + j0);
    } else {
        xj = k_gather(p->x, jv);
        yj = k_gather(p->y, jv);
        rjn = k_gather(a->rn, jv);
        rjb = k_gather(a->rb, jv);
    }
    dx = (xi - xj) - k_set1(nb->shift_x[code]);
    dy = (yi - yj) - k_set1(nb->shift_y[code]);
    r2 = k_fma(dx, dx, dy * dy);
    if (one_law)
        L = *law1;
    else {
        ki mj;
        if (run)
            memcpy(&mj, p->material + j0, sizeof mj);
        else
            mj = k_gatheri(p->material, jv);
        L = K_NAME(law_at)(tab, mj, lrow);
    }
    sn = rin + rjn;
    sb = rib + rjb;
    in_n = k_and(k_lt(r2, L.cut2 * (sn * sn)), k_mask(m));
    in_b = k_and(k_lt(r2, L.cut2 * (sb * sb)), k_mask(m));
    bits_n = k_bits(in_n);
    bits_b = k_bits(in_b);
    if (!(bits_n | bits_b))
        return zero;
    in = k_mask(bits_n | bits_b);
    rinv = K_NAME(rsqrt)(k_sel(in, r2, one));
    w = k_sel(in_n, K_NAME(w_law)(&L, k_sel(in_n, sn, one), r2, rinv, in_n), zero);
    return w - k_sel(in_b, K_NAME(w_law)(&L, k_sel(in_b, sb, one), r2, rinv, in_b), zero);
}

static inline __attribute__((always_inline)) void K_NAME(book)(const struct book_args *a, size_t i0, size_t i1,
                                                               const int one_law)
{
    const struct particles *p = a->p;
    const struct neighbours *nb = a->nb;
    const struct pair_list *l = a->l;
    const struct materials *mt = a->mt;
    const int ib = nb->index_bits;
    const uint32_t imask = (1u << ib) - 1u;
    const size_t n = p->n;
    const struct K_NAME(table) tab = K_NAME(table_of)(mt);
    struct K_NAME(law) law1;
    ki iota;
    size_t i;
    int k;
    for (k = 0; k < KW; k++)
        iota[k] = (uint32_t)k;
    memset(&law1, 0, sizeof law1);
    if (one_law)
        law1 = K_NAME(law_one)(&mt->law[mt->one_mie]);
    for (i = i0; i < i1; i++) {
        const kd xi = k_set1(p->x[i]), yi = k_set1(p->y[i]), rin = k_set1(a->rn[i]), rib = k_set1(a->rb[i]);
        const int lrow = p->material[i] * (int)mt->n;
        const unsigned ci = a->chg[i];
        size_t q = l->start[i], qe = l->start[i + 1];
        kd acc = k_set1(0.0);
        for (; q < qe; q++) {
            const uint32_t e = l->j[q];
            const size_t j0 = e & imask, code = e >> ib;
            unsigned m = l->mask[q], cj = 0;
            /* a window of no changed disk adds exactly zero: the same bits before and after */
            for (k = 0; k < KW; k++)
                cj |= (unsigned)a->chg[j0 + (size_t)k] << k;
            if (!ci && !(cj & m))
                continue;
            if (j0 + KW <= n)
                acc += K_NAME(book_chunk)(a, &law1, &tab, xi, yi, rin, rib, lrow, j0, code, m, iota, 1, one_law);
            else {
                ki jv = (uint32_t)j0 + iota, keep = (ki)(jv < (uint32_t)n);
                jv = (jv & keep) | (~keep & (uint32_t)i);
                acc += K_NAME(book_chunk)(a, &law1, &tab, xi, yi, rin, rib, lrow, j0, code, m, jv, 0, one_law);
            }
        }
        a->e[i] += K_NAME(sum)(acc);
    }
}

static void K_NAME(book_rows)(const struct book_args *a, size_t i0, size_t i1)
{
    if (a->mt->one_mie >= 0)
        K_NAME(book)(a, i0, i1, 1);
    else
        K_NAME(book)(a, i0, i1, 0);
}

/* The list builder's inner loop (neighbours.c): append to out the entries
 * entry_b + (j - b) of every j of [b, e) closer to (xi, yi) than
 * cf (ri + r_j) + skin, in order; returns how many. The distance and reach
 * are the scalar expressions, unfused, so every set builds the same lists.
 * out has room for e - b + KW entries: each lane is written, and the count
 * moves on only past those within reach. */
#if KW > KERNELS_FILTER_SLACK
#error "the filter writes KW lanes past its last candidate: KERNELS_FILTER_SLACK must be at least KW"
#endif
static size_t K_NAME(filter)(uint32_t *restrict out, const double *x, const double *y, const double *rad, double xi,
                             double yi, double ri, double cf, double skin, size_t b, size_t e, uint32_t entry_b)
{
    const kd vxi = k_set1(xi), vyi = k_set1(yi), vri = k_set1(ri), vcf = k_set1(cf), vskin = k_set1(skin);
    size_t n = 0, q;
    for (q = b; q < e; q += KW) {
        unsigned n_in = e - q < (size_t)KW ? (unsigned)(e - q) : (unsigned)KW, bits;
        kd xj, yj, rj, dx, dy, reach;
        int k;
        if (n_in == KW) {
            memcpy(&xj, x + q, sizeof xj);
            memcpy(&yj, y + q, sizeof yj);
            memcpy(&rj, rad + q, sizeof rj);
        } else {
            xj = yj = rj = k_set1(0.0);
            for (k = 0; k < (int)n_in; k++) {
                xj[k] = x[q + k];
                yj[k] = y[q + k];
                rj[k] = rad[q + k];
            }
        }
        dx = vxi - xj;
        dy = vyi - yj;
        reach = vcf * (vri + rj) + vskin;
        bits = k_bits(k_and(k_lt(dx * dx + dy * dy, reach * reach), k_lanes(n_in)));
        for (k = 0; k < KW; k++) {
            out[n] = entry_b + (uint32_t)(q - b) + (uint32_t)k;
            n += (bits >> k) & 1u;
        }
    }
    return n;
}

/* Every combination of the request bits (FORCES_KNOWN), one law or a
 * table, one radius or many: each a specialisation of K_NAME(rows) with
 * constants, so the compiler drops the work a step does not need. */
#define K_CASE(w, o, un)                                                                                      \
    case (w) | (o) << 3 | (un) << 4:                                                                          \
        K_NAME(rows)(a, i0, i1, (w), (o), (un), tot);                                                         \
        break;
#define K_CASES(o, un)                                                                                        \
    K_CASE(0u, o, un) K_CASE(1u, o, un) K_CASE(2u, o, un) K_CASE(3u, o, un) K_CASE(4u, o, un)                 \
        K_CASE(5u, o, un) K_CASE(6u, o, un) K_CASE(7u, o, un)
#if FORCES_KNOWN != 7u
#error "a new request bit needs its cases in K_CASES"
#endif

static void K_NAME(mie_rows)(const struct mie_args *a, unsigned what, size_t i0, size_t i1, struct force_totals *tot)
{
    unsigned one = a->mt->one_mie >= 0, un = a->uniform > 0;
    switch ((what & FORCES_KNOWN) | one << 3 | un << 4) {
        K_CASES(0u, 0u)
        K_CASES(1u, 0u)
        K_CASES(0u, 1u)
        K_CASES(1u, 1u)
    default:
        break;
    }
}
#undef K_CASE
#undef K_CASES

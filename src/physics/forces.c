/** @file forces.c
 * The loop over cell pairs that applies the pair kernels (pair.h): the Mie
 * law with its overlap spring (MODEL.md 2-3) and the linear frictional
 * contact (MODEL.md 4, its loop in contact_loop.c), chosen per material
 * pair; and the rigid, non-attracting edges of the domain:
 * F = wall_stiffness * overlap along the edge normal, energy
 * wall_stiffness * overlap^2 / 2 (spring energy).
 * With the energies, the pair virial sum_pairs r_ij,a F_ij,b of the
 * pressure tensor (docs/model.md, "Pressure tensor"); the edges add
 * nothing to it, their stress is the walls'. */
#include "dem2d/forces.h"

#include <assert.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <omp.h>

#include "dem2d/pair.h"
#include "forces_internal.h"

int forces_ws_init(struct forces_ws *ws, int threads)
{
    memset(ws, 0, sizeof *ws);
    ws->n_threads = threads > 0 ? threads : omp_get_max_threads();
    if (ws->n_threads < 1)
        ws->n_threads = 1;
    return DEM2D_OK;
}

void forces_ws_free(struct forces_ws *ws)
{
    int k;
    for (k = 0; k < 6; k++)
        free(ws->buf[k]);
    contact_loop_free(ws);
    memset(ws, 0, sizeof *ws);
}

/* The other threads' buffers of the fields this step fills (a fluid's
 * force-only steps need two of the six: at a million disks 16 MB, not 48). */
static int ws_reserve(struct forces_ws *ws, size_t n, unsigned what)
{
    int k;
    if (ws->n_threads <= 1)
        return DEM2D_OK;
    if (n > ws->cap) {
        for (k = 0; k < 6; k++) {
            free(ws->buf[k]);
            ws->buf[k] = NULL;
        }
        ws->cap = n;
    }
    for (k = 0; k < 6; k++) {
        int need = k < 2 || (k < 4 && (what & FORCES_ATTRACTIVE)) || (k == 4 && (what & FORCES_ENERGY)) ||
                   (k == 5 && (what & FORCES_STIFFNESS));
        if (need && !ws->buf[k] && !(ws->buf[k] = util_calloc((size_t)(ws->n_threads - 1) * ws->cap, sizeof(double))))
            return DEM2D_ERUN;
    }
    return DEM2D_OK;
}

void forces_clear(struct particles *p, unsigned what)
{
    size_t n = p->n;
    memset(p->fx, 0, n * sizeof *p->fx);
    memset(p->fy, 0, n * sizeof *p->fy);
    if (p->optional & PARTICLES_CONTACT) {
        memset(p->fdx, 0, n * sizeof *p->fdx);
        memset(p->fdy, 0, n * sizeof *p->fdy);
        memset(p->torque, 0, n * sizeof *p->torque);
    }
    /* the rest only when asked for: what is not asked for has no meaning */
    if ((what & FORCES_ATTRACTIVE) && (p->optional & PARTICLES_ATTRACTIVE)) {
        memset(p->fxa, 0, n * sizeof *p->fxa);
        memset(p->fya, 0, n * sizeof *p->fya);
    }
    if (what & FORCES_ENERGY)
        memset(p->pe, 0, n * sizeof *p->pe);
    if (what & FORCES_STIFFNESS) {
        memset(p->stiff, 0, n * sizeof *p->stiff);
        if (p->optional & PARTICLES_CONTACT)
            memset(p->stiff_rot, 0, n * sizeof *p->stiff_rot);
    }
}

static void edge_walls(struct particles *p, const struct domain_params *dom, struct force_totals *tot)
{
    size_t i;
    double k = dom->wall_stiffness;
    for (i = 0; i < p->n; i++) {
        double r = p->radius[i], d[4] = {0, 0, 0, 0};
        int e;
        if (p->motion[i] == MOTION_FIXED)
            continue;
        if (!dom->periodic_x) {
            d[0] = dom->xmin - (p->x[i] - r);
            d[1] = p->x[i] + r - dom->xmax;
        }
        if (!dom->periodic_y) {
            d[2] = dom->ymin - (p->y[i] - r);
            d[3] = p->y[i] + r - dom->ymax;
        }
        for (e = 0; e < 4; e++) {
            double f, w;
            if (d[e] <= 0)
                continue;
            f = k * d[e];
            w = 0.5 * k * d[e] * d[e];
            if (e < 2)
                p->fx[i] += e == 0 ? f : -f;
            else
                p->fy[i] += e == 2 ? f : -f;
            p->pe[i] += w;
            p->stiff[i] += k;
            tot->spring += w;
        }
    }
}

/* The Mie pairs of rows [i0, i1) of the list: the hot loop. It is inlined
 * with constant flags (what) and, for a single material, a constant law
 * (one_law), so the compiler drops the work a step does not need. Forces on
 * j go to fx, fy (and fxa, fya, pe, stiff), which may be a thread's buffers. */
static inline void mie_rows(const struct particles *p, const struct neighbours *nb, const struct pair_list *l,
                            const struct materials *mt, const unsigned what, const int one_law, size_t i0, size_t i1,
                            double *restrict fx, double *restrict fy, double *restrict fxa, double *restrict fya,
                            double *restrict pe, double *restrict stiff, struct force_totals *tot)
{
    const double *restrict x = p->x, *restrict y = p->y, *restrict rad = p->radius;
    const int32_t *restrict mat = p->material;
    const uint32_t *restrict jl = l->j;
    const size_t *restrict start = l->start;
    const double *shx = nb->shift_x, *shy = nb->shift_y;
    const struct pair_law *law0 = &mt->law[0];
    const double lim = mt->max_overlap;
    double e_mie = 0, e_spring = 0, w_xx = 0, w_yy = 0, w_xy = 0;
    long n_pairs = 0;
    size_t i;

    for (i = i0; i < i1; i++) {
        double xi = x[i], yi = y[i], ri = rad[i];
        double fxi = 0, fyi = 0, fxai = 0, fyai = 0, pei = 0, ki = 0;
        const struct pair_law *row = &mt->law[(size_t)mat[i] * mt->n];
        size_t q, qe = start[i + 1];
        for (q = start[i]; q < qe; q++) {
            size_t j = neighbours_j(nb, jl[q]), code = neighbours_code(nb, jl[q]);
            double dx = xi - x[j] - shx[code], dy = yi - y[j] - shy[code];
            double r2 = dx * dx + dy * dy, sigma = ri + rad[j], f;
            const struct pair_law *law = one_law ? law0 : &row[mat[j]];
            double g = law->g, rinv, s;
            if (r2 >= law->cutoff2 * sigma * sigma)
                continue;
            n_pairs++;
            rinv = 1.0 / sqrt(r2);
            s = sigma * rinv;
            if (s > 1.0) {
                /* overlap: the spring k_rep (sigma - r), MODEL.md 3 */
                double k = law->k_factor * g / sigma, d = sigma - r2 * rinv, rmin = ri < rad[j] ? ri : rad[j];
                f = k * d * rinv;
                if (d > lim * rmin && lim > 0)
                    note_overlap(tot, p, i, j, d, rmin);
                if (what & FORCES_ENERGY) {
                    double w_mie = -g * sigma * (1.0 + law->shift), w_spring = 0.5 * k * d * d;
                    pei += 0.5 * (w_mie + w_spring);
                    pe[j] += 0.5 * (w_mie + w_spring);
                    e_mie += w_mie;
                    e_spring += w_spring;
                }
            } else {
                /* Mie 6/7: F = 42 g s^7 (s - 1), repulsive positive (MODEL.md 2) */
                double s2 = s * s, s6 = s2 * s2 * s2, s7 = s6 * s;
                f = 42.0 * g * s7 * (s - 1.0) * rinv;
                if (what & FORCES_ATTRACTIVE) {
                    fxai += f * dx;
                    fyai += f * dy;
                    fxa[j] -= f * dx;
                    fya[j] -= f * dy;
                }
                if (what & FORCES_ENERGY) {
                    double w_mie = g * sigma * (-7.0 * s6 + 6.0 * s7 - law->shift);
                    pei += 0.5 * w_mie;
                    pe[j] += 0.5 * w_mie;
                    e_mie += w_mie;
                }
            }
            fxi += f * dx;
            fyi += f * dy;
            fx[j] -= f * dx;
            fy[j] -= f * dy;
            if (what & FORCES_ENERGY) {
                /* the pair virial r_ij,a F_ij,b, F_ij = f r_ij (central) */
                w_xx += f * dx * dx;
                w_yy += f * dy * dy;
                w_xy += f * dx * dy;
            }
            /* time-step stiffness: k_rep where the law is stiff, r < 8/7 sigma (MODEL.md 7) */
            if ((what & FORCES_STIFFNESS) && s * 8.0 > 7.0) {
                double kr = law->k_factor * g / sigma;
                ki += kr;
                stiff[j] += kr;
            }
        }
        fx[i] += fxi;
        fy[i] += fyi;
        if (what & FORCES_ATTRACTIVE) {
            fxa[i] += fxai;
            fya[i] += fyai;
        }
        if (what & FORCES_ENERGY)
            pe[i] += pei;
        if (what & FORCES_STIFFNESS)
            stiff[i] += ki;
    }
    tot->mie += e_mie;
    tot->spring += e_spring;
    tot->virial_xx += w_xx;
    tot->virial_yy += w_yy;
    tot->virial_xy += w_xy;
    tot->n_pairs += n_pairs;
}

/* mie_rows for every combination of the request bits (FORCES_KNOWN), with
 * and without the one-law specialisation: a switch on the bits alone, in
 * one of two switches, so that the specialisation shares no bit with the
 * requests. */
#define MIE_CASE(w, one)                                                                                      \
    case (w):                                                                                                 \
        mie_rows(p, nb, l, mt, (w), (one), i0, i1, fx, fy, fxa, fya, pe, stiff, tot);                         \
        break;
#define MIE_CASES(one)                                                                                        \
    MIE_CASE(0u, one) MIE_CASE(1u, one) MIE_CASE(2u, one) MIE_CASE(3u, one) MIE_CASE(4u, one) MIE_CASE(5u, one) \
        MIE_CASE(6u, one) MIE_CASE(7u, one)
#if FORCES_KNOWN != 7u
#error "a new request bit needs its cases in MIE_CASES"
#endif

#if defined(__AVX512F__) && defined(__AVX512VL__) && defined(__AVX512BW__)
#include <immintrin.h>
#define DEM2D_HAVE_AVX512 1

/* 1/sqrt(x) to double precision: the 14-bit estimate and two Newton steps
 * (relative error below 1e-16: within an ulp or so of 1.0 / sqrt(x)). */
static inline __m512d rsqrt_pd(__m512d x)
{
    const __m512d half = _mm512_set1_pd(0.5), three_halves = _mm512_set1_pd(1.5);
    __m512d y = _mm512_rsqrt14_pd(x), hx = _mm512_mul_pd(half, x);
    y = _mm512_mul_pd(y, _mm512_fnmadd_pd(hx, _mm512_mul_pd(y, y), three_halves));
    y = _mm512_mul_pd(y, _mm512_fnmadd_pd(hx, _mm512_mul_pd(y, y), three_halves));
    return y;
}

/* The force-only step on one law, eight pairs at a time (the j of a row are
 * distinct, so the scatter into fx[j], fy[j] has no conflicts). The image
 * shift comes from a 16-entry table held in two registers, not from memory;
 * when every disk has the same radius (uniform > 0, the radius) sigma and the
 * cutoff are constants and the radii are not read. Built only with
 * -Dnative=true on a machine with AVX-512. */
/* The first lane of `bad`, recomputed in scalar, for the blow-up report. */
static void bad_lane(struct force_totals *tot, const struct particles *p, const struct neighbours *nb,
                     const struct pair_list *l, size_t q, size_t i, __mmask8 bad, const double *x, const double *y,
                     const double *rad)
{
    uint32_t e = l->j[q + (size_t)__builtin_ctz(bad)];
    size_t j = neighbours_j(nb, e), code = neighbours_code(nb, e);
    double dx = x[i] - x[j] - nb->shift_x[code], dy = y[i] - y[j] - nb->shift_y[code];
    double rmin = rad[i] < rad[j] ? rad[i] : rad[j];
    note_overlap(tot, p, i, j, rad[i] + rad[j] - sqrt(dx * dx + dy * dy), rmin);
}

static inline __attribute__((always_inline)) void
mie_rows_avx512_impl(const struct particles *p, const struct neighbours *nb, const struct pair_list *l,
                     const struct pair_law *law, double uniform, double max_overlap, size_t i0, size_t i1,
                     double *restrict fx, double *restrict fy, struct force_totals *tot)
{
    const double *x = p->x, *y = p->y, *rad = p->radius;
    const __m512d cut2 = _mm512_set1_pd(law->cutoff2);
    const __m512d c42g = _mm512_set1_pd(42.0 * law->g), kg = _mm512_set1_pd(law->k_factor * law->g);
    const __m512d one = _mm512_set1_pd(1.0), zero = _mm512_setzero_pd();
    const __m512d sx_lo = _mm512_loadu_pd(nb->shift_x), sy_lo = _mm512_loadu_pd(nb->shift_y);
    const __m512d sx_hi = _mm512_set_pd(0, 0, 0, 0, 0, 0, 0, nb->shift_x[8]);
    const __m512d sy_hi = _mm512_set_pd(0, 0, 0, 0, 0, 0, 0, nb->shift_y[8]);
    const __m512d sig_u = _mm512_set1_pd(2.0 * uniform);
    const __m512d cut_u = _mm512_set1_pd(law->cutoff2 * ((2.0 * uniform) * (2.0 * uniform)));
    const __m512d kg_u = _mm512_set1_pd(law->k_factor * law->g / (2.0 * uniform));
    /* blow-up limit: overlap > lim rmin; for equal disks s = sigma / r > 1 / (1 - lim / 2) */
    const double lim = max_overlap;
    const __m512d s_lim = _mm512_set1_pd(lim > 0 && lim < 2 ? 1.0 / (1.0 - 0.5 * lim) : INFINITY);
    const __m512d lim_v = _mm512_set1_pd(lim > 0 ? lim : INFINITY);
    long n_pairs = 0;
    size_t i;
    for (i = i0; i < i1; i++) {
        __m512d xi = _mm512_set1_pd(x[i]), yi = _mm512_set1_pd(y[i]), ri = _mm512_set1_pd(rad[i]);
        __m512d fxi = zero, fyi = zero;
        size_t q = l->start[i], qe = l->start[i + 1];
        for (; q < qe; q += 8) {
            __mmask8 m = qe - q >= 8 ? (__mmask8)0xff : (__mmask8)((1u << (qe - q)) - 1u);
            __m256i ev = _mm256_maskz_loadu_epi32(m, l->j + q);
            __m256i jv = _mm256_and_si256(ev, _mm256_set1_epi32((int)NEIGHBOURS_INDEX_MASK));
            __m512i cv = _mm512_cvtepu32_epi64(_mm256_srli_epi32(ev, NEIGHBOURS_INDEX_BITS));
            __m512d xj = _mm512_mask_i32gather_pd(zero, m, jv, x, 8);
            __m512d yj = _mm512_mask_i32gather_pd(zero, m, jv, y, 8);
            __m512d sx = _mm512_permutex2var_pd(sx_lo, cv, sx_hi);
            __m512d sy = _mm512_permutex2var_pd(sy_lo, cv, sy_hi);
            __m512d dx = _mm512_sub_pd(_mm512_sub_pd(xi, xj), sx), dy = _mm512_sub_pd(_mm512_sub_pd(yi, yj), sy);
            __m512d r2 = _mm512_fmadd_pd(dx, dx, _mm512_mul_pd(dy, dy));
            __m512d sigma, cut;
            __m512d rinv, s, u, s2, s7, f, fxj, fyj;
            __mmask8 in, over;
            if (uniform > 0) {
                sigma = sig_u;
                cut = cut_u;
            } else {
                sigma = _mm512_add_pd(ri, _mm512_mask_i32gather_pd(one, m, jv, rad, 8));
                cut = _mm512_mul_pd(cut2, _mm512_mul_pd(sigma, sigma));
            }
            in = _mm512_mask_cmp_pd_mask(m, r2, cut, _CMP_LT_OQ);
            if (!in)
                continue;
            n_pairs += __builtin_popcount(in);
            rinv = rsqrt_pd(_mm512_mask_blend_pd(in, one, r2));
            s = _mm512_mul_pd(sigma, rinv);
            u = _mm512_sub_pd(s, one);
            s2 = _mm512_mul_pd(s, s);
            s7 = _mm512_mul_pd(_mm512_mul_pd(_mm512_mul_pd(s2, s2), s2), s);
            /* Mie: F/r = 42 g s^7 (s - 1) / r; spring: F/r = k_rep (s - 1) */
            f = _mm512_mul_pd(_mm512_mul_pd(c42g, s7), _mm512_mul_pd(u, rinv));
            over = _mm512_mask_cmp_pd_mask(in, s, one, _CMP_GT_OQ);
            if (uniform > 0) { /* no branch: overlaps come at random */
                __mmask8 bad = _mm512_mask_cmp_pd_mask(over, s, s_lim, _CMP_GT_OQ);
                f = _mm512_mask_mul_pd(f, over, kg_u, u);
                if (bad)
                    bad_lane(tot, p, nb, l, q, i, bad, x, y, rad);
            } else if (over) {
                __m512d rj = _mm512_sub_pd(sigma, ri), d = _mm512_sub_pd(sigma, _mm512_mul_pd(r2, rinv));
                __mmask8 bad = _mm512_mask_cmp_pd_mask(over, d, _mm512_mul_pd(lim_v, _mm512_min_pd(ri, rj)),
                                                       _CMP_GT_OQ);
                f = _mm512_mask_mul_pd(f, over, _mm512_div_pd(kg, sigma), u);
                if (bad)
                    bad_lane(tot, p, nb, l, q, i, bad, x, y, rad);
            }
            f = _mm512_maskz_mov_pd(in, f);
            fxi = _mm512_fmadd_pd(f, dx, fxi);
            fyi = _mm512_fmadd_pd(f, dy, fyi);
            fxj = _mm512_mask_i32gather_pd(zero, in, jv, fx, 8);
            fyj = _mm512_mask_i32gather_pd(zero, in, jv, fy, 8);
            _mm512_mask_i32scatter_pd(fx, in, jv, _mm512_fnmadd_pd(f, dx, fxj), 8);
            _mm512_mask_i32scatter_pd(fy, in, jv, _mm512_fnmadd_pd(f, dy, fyj), 8);
        }
        fx[i] += _mm512_reduce_add_pd(fxi);
        fy[i] += _mm512_reduce_add_pd(fyi);
    }
    tot->n_pairs += n_pairs;
}

static void mie_rows_avx512(const struct particles *p, const struct neighbours *nb, const struct pair_list *l,
                            const struct pair_law *law, double uniform, double max_overlap, size_t i0, size_t i1,
                            double *restrict fx, double *restrict fy, struct force_totals *tot)
{
    if (uniform > 0)
        mie_rows_avx512_impl(p, nb, l, law, uniform, max_overlap, i0, i1, fx, fy, tot);
    else
        mie_rows_avx512_impl(p, nb, l, law, 0.0, max_overlap, i0, i1, fx, fy, tot);
}
/* The common radius of the disks, or 0 when they differ (or there are none):
 * a monodisperse system lets the kernel skip reading the radii. */
static double uniform_radius(const struct particles *p, int threads)
{
    size_t i;
    int same = 1;
    if (p->n == 0)
        return 0.0;
#pragma omp parallel for num_threads(threads) schedule(static) reduction(& : same) if (p->n > 10000)
    for (i = 1; i < p->n; i++)
        same &= p->radius[i] == p->radius[0];
    return same ? p->radius[0] : 0.0;
}
#endif

/* Rows [i0, i1) of list l (the Mie list or one of its blocks). */
static void mie_dispatch(const struct particles *p, const struct neighbours *nb, const struct pair_list *l,
                         const struct materials *mt, unsigned what, double uniform, size_t i0, size_t i1, double *fx,
                         double *fy, double *fxa, double *fya, double *pe, double *stiff, struct force_totals *tot)
{
    (void)uniform; /* only the AVX-512 kernel uses it */
#ifdef DEM2D_HAVE_AVX512
    /* one Mie law (one material, or grains with one attracting material), nothing requested but forces:
     * never on a step with energies, so this kernel needs no energy or virial sums */
    if (what == 0 && mt->one_mie >= 0) {
        mie_rows_avx512(p, nb, l, &mt->law[mt->one_mie], uniform, mt->max_overlap, i0, i1, fx, fy, tot);
        return;
    }
#endif
    if (mt->n == 1)
        switch (what) {
            MIE_CASES(1)
        default:
            break;
        }
    else
        switch (what) {
            MIE_CASES(0)
        default:
            break;
        }
}

/* Add the pair totals of parts [0, k) to tot, in their order (the first
 * overlap past the blow-up limit: the first part's that has one). */
static void add_parts(struct force_totals *tot, const struct force_totals *part, int k)
{
    int t;
    for (t = 0; t < k; t++) {
        if (tot->bad_i < 0 && part[t].bad_i >= 0) {
            tot->bad_i = part[t].bad_i;
            tot->bad_j = part[t].bad_j;
            tot->bad_overlap = part[t].bad_overlap;
        }
        tot->mie += part[t].mie;
        tot->spring += part[t].spring;
        tot->virial_xx += part[t].virial_xx;
        tot->virial_yy += part[t].virial_yy;
        tot->virial_xy += part[t].virial_xy;
        tot->n_pairs += part[t].n_pairs;
    }
}

static void clear_parts(struct force_totals *part, int k)
{
    int t;
    for (t = 0; t < k; t++) {
        memset(&part[t], 0, sizeof part[t]);
        part[t].bad_i = part[t].bad_j = -1;
    }
}

/* The Mie pairs of a list in coloured bands (struct neighbours): the even
 * bands on the T threads, whichever thread takes which, then the odd ones,
 * all straight into the particles' arrays. The same bits on any T: each
 * particle gets its own band's pairs and the band's below in a fixed order,
 * and the totals are summed band by band. */
static void mie_bands(struct particles *p, const struct neighbours *nb, const struct materials *mt, unsigned what,
                      double uniform, int T, struct force_totals *tot)
{
    struct force_totals part[NEIGHBOURS_MAX_BLOCKS];
    int B = nb->n_blocks;
    clear_parts(part, B);
#pragma omp parallel num_threads(T) if (T > 1)
    {
        int colour, b;
        for (colour = 0; colour < 2; colour++) {
#pragma omp for schedule(dynamic, 1)
            for (b = colour; b < B; b += 2) {
                struct pair_list v;
                neighbours_block(nb, &nb->mie, b, &v);
                mie_dispatch(p, nb, &v, mt, what, uniform, nb->block_row[b], nb->block_row[b + 1], p->fx, p->fy,
                             p->fxa, p->fya, p->pe, p->stiff, &part[b]);
            }
        }
    }
    add_parts(tot, part, B);
}

/* The Mie pairs, on threads: coloured bands (above); a list built in
 * blocks for T threads (size classes), each block on the thread of its
 * number with its own force buffers, summed in thread order; a list in one
 * piece on ws->n_threads threads, its rows split so that each has about the
 * same number of pairs, also with buffers. */
static int mie_pairs(struct particles *p, const struct neighbours *nb, const struct materials *mt, unsigned what,
                     struct forces_ws *ws, struct force_totals *tot)
{
    int T = ws ? ws->n_threads : 1, t;
    size_t n = p->n, bounds[NEIGHBOURS_MAX_BLOCKS + 1];
    struct force_totals part[NEIGHBOURS_MAX_BLOCKS];
    double uniform = 0; /* a monodisperse system, for the AVX-512 kernel */
#ifdef DEM2D_HAVE_AVX512
    if (what == 0 && mt->one_mie >= 0)
        uniform = uniform_radius(p, T);
#endif
    if (nb->coloured) {
        mie_bands(p, nb, mt, what, uniform, T, tot);
        return DEM2D_OK;
    }
    if (T > NEIGHBOURS_MAX_BLOCKS)
        T = NEIGHBOURS_MAX_BLOCKS;
    if (nb->n_blocks > 1 && nb->n_blocks <= T)
        T = nb->n_blocks;
    else if (nb->n_blocks > 1)
        T = 1; /* fewer threads than blocks (never, in a run): one thread takes them all */
    if (T == 1 || n < 200) {
        int b;
        for (b = 0; b < nb->n_blocks; b++) {
            struct pair_list v;
            neighbours_block(nb, &nb->mie, b, &v);
            mie_dispatch(p, nb, &v, mt, what, uniform, nb->block_row[b], nb->block_row[b + 1], p->fx, p->fy, p->fxa,
                         p->fya, p->pe, p->stiff, tot);
        }
        return DEM2D_OK;
    }
    if (ws_reserve(ws, n, what) != DEM2D_OK)
        return DEM2D_ERUN;
    if (nb->n_blocks > 1)
        memcpy(bounds, nb->block_row, ((size_t)T + 1) * sizeof *bounds);
    else {
        bounds[0] = 0;
        for (t = 1; t < T; t++) {
            size_t target = nb->mie.n_pairs / (size_t)T * (size_t)t, lo = bounds[t - 1], hi = n;
            while (lo < hi) {
                size_t mid = lo + (hi - lo) / 2;
                if (nb->mie.start[mid] < target)
                    lo = mid + 1;
                else
                    hi = mid;
            }
            bounds[t] = lo;
        }
    }
    bounds[T] = n;
    clear_parts(part, T);
#pragma omp parallel num_threads(T)
    {
        int me = omp_get_thread_num();
        size_t off = me ? (size_t)(me - 1) * ws->cap : 0;
        /* a field this step does not fill may have no buffer: its pointer is then never used */
#define WS(k, own) (me ? (ws->buf[k] ? ws->buf[k] + off : NULL) : (own))
        double *fx = WS(0, p->fx), *fy = WS(1, p->fy), *fxa = WS(2, p->fxa), *fya = WS(3, p->fya);
        double *pe = WS(4, p->pe), *stiff = WS(5, p->stiff);
#undef WS
        if (me) {
            size_t len = n * sizeof(double);
            memset(fx, 0, len);
            memset(fy, 0, len);
            if (what & FORCES_ATTRACTIVE) {
                memset(fxa, 0, len);
                memset(fya, 0, len);
            }
            if (what & FORCES_ENERGY)
                memset(pe, 0, len);
            if (what & FORCES_STIFFNESS)
                memset(stiff, 0, len);
        }
        {
            struct pair_list v;
            neighbours_block(nb, &nb->mie, nb->n_blocks > 1 ? me : 0, &v);
            mie_dispatch(p, nb, &v, mt, what, uniform, bounds[me], bounds[me + 1], fx, fy, fxa, fya, pe, stiff,
                         &part[me]);
        }
#pragma omp barrier
        /* sum the buffers into the particles' arrays, in thread order (each
         * particle's sum: thread 0's part, then 1's, 2's, ...) */
        {
            size_t i, c = ws->cap;
            int u;
            for (u = 1; u < T; u++) {
#pragma omp for schedule(static)
                for (i = 0; i < n; i++) {
                    size_t q = (size_t)(u - 1) * c + i;
                    p->fx[i] += ws->buf[0][q];
                    p->fy[i] += ws->buf[1][q];
                    if (what & FORCES_ATTRACTIVE) {
                        p->fxa[i] += ws->buf[2][q];
                        p->fya[i] += ws->buf[3][q];
                    }
                    if (what & FORCES_ENERGY)
                        p->pe[i] += ws->buf[4][q];
                    if (what & FORCES_STIFFNESS)
                        p->stiff[i] += ws->buf[5][q];
                }
            }
        }
    }
    add_parts(tot, part, T);
    return DEM2D_OK;
}

int forces_compute(struct particles *p, const struct neighbours *nb, const struct materials *mt,
                   const struct domain_params *dom, struct contacts *ct, double dt, unsigned what,
                   struct forces_ws *ws, struct force_totals *tot)
{
    memset(tot, 0, sizeof *tot);
    tot->bad_i = tot->bad_j = -1;
    if (what & ~FORCES_KNOWN) {
        DEM2D_ERROR("forces: request bits %#x are not known to the force loop", what & ~FORCES_KNOWN);
        return DEM2D_ERUN;
    }
    /* the lists hold indices: they must be those of the store's present order and set */
    assert(nb->order == p->order && nb->version == p->version);
    /* without the optional fields there is nothing to fill */
    if (!(p->optional & PARTICLES_ATTRACTIVE))
        what &= ~FORCES_ATTRACTIVE;
    if (mie_pairs(p, nb, mt, what, ws, tot) != DEM2D_OK)
        return DEM2D_ERUN;
    if (contact_loop_compute(p, nb, mt, ct, dt, what, ws, tot) != DEM2D_OK)
        return DEM2D_ERUN;
    if (!dom->periodic_x || !dom->periodic_y)
        edge_walls(p, dom, tot);
    return DEM2D_OK;
}

int forces_check(const struct particles *p, const struct force_totals *ft, const struct materials *mt, double dt,
                 int threads, char *msg, size_t size)
{
    size_t i, n = p->n;
    double sum = 0;
    /* x * 0 is 0 for a finite x and NaN otherwise: one cheap pass, and the
     * search for the particle only when something is not finite */
#pragma omp parallel for num_threads(threads) schedule(static) reduction(+ : sum) if (n > 10000)
    for (i = 0; i < n; i++)
        sum += (p->x[i] + p->y[i] + p->vx[i] + p->vy[i] + p->omega[i] + p->fx[i] + p->fy[i]) * 0.0;
    for (i = 0; sum != 0 && i < n; i++) {
        const char *what = !isfinite(p->x[i]) || !isfinite(p->y[i])    ? "position"
                           : !isfinite(p->vx[i]) || !isfinite(p->vy[i]) ? "velocity"
                           : !isfinite(p->omega[i])                     ? "angular velocity"
                           : !isfinite(p->fx[i]) || !isfinite(p->fy[i]) ? "force"
                                                                        : NULL;
        if (!what)
            continue;
        snprintf(msg, size,
                 "particle %lld (radius %g m) has a non-finite %s; the time step (%g s) is likely too large for the "
                 "stiffness, or two disks started on top of each other",
                 (long long)p->id[i], p->radius[i], what, dt);
        return 1;
    }
    if (ft->bad_i < 0)
        return 0;
    snprintf(msg, size,
             "particles %lld and %lld overlap by %.3g of the smaller radius ([run] max_overlap = %g); the time step "
             "(%g s) is likely too large or the stiffness too low for the speeds and forces",
             (long long)ft->bad_i, (long long)ft->bad_j, ft->bad_overlap, mt->max_overlap, dt);
    return 1;
}

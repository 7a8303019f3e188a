/** @file kernels_portable.c
 * The Mie kernel (mie_kernel.h) on GCC vectors of two doubles and no
 * intrinsics: the compiler maps them to what the target has (an SSE2
 * register on a plain x86-64, a NEON one on ARM, or scalar code). 1/r is
 * 1 / sqrt(r^2), both correctly rounded: on a plain x86-64 (AMD EPYC,
 * Zen 3) that was 14 % faster than the exponent-halving estimate and four
 * Newton steps, which without FMA form a long chain of dependent products
 * (bench/README.md). Windows of two j (neighbours.h). Four lanes were
 * slower than two, with the windows too (1.9 times the time at 6 sigma):
 * GCC lowers vectors wider than the target's registers through memory. */
#include <math.h>
#include <stddef.h>

#include "dem2d/kernels.h"

#define KW 2
typedef double kd __attribute__((vector_size(KW * sizeof(double))));
typedef long long km __attribute__((vector_size(KW * sizeof(double))));
typedef uint32_t ki __attribute__((vector_size(KW * sizeof(uint32_t))));
#define K_NAME(x) kernels_portable_##x
#define K_NEWTON 0
#define K_HW_SCATTER 0

static inline kd k_set1(double s)
{
    kd v = {s, s};
    return v;
}

static inline kd k_gather(const double *base, ki idx)
{
    kd v = {base[idx[0]], base[idx[1]]};
    return v;
}

static inline ki k_gatheri(const int32_t *base, ki idx)
{
    ki v = {(uint32_t)base[idx[0]], (uint32_t)base[idx[1]]};
    return v;
}

#define k_fma(a, b, c) ((a) * (b) + (c))
#define k_lt(a, b) ((km)((a) < (b)))
#define k_and(m, n) ((m) & (n))
#define k_andnot(m, n) ((m) & ~(n))
#define k_sel(m, a, b) ((kd)(((m) & (km)(a)) | (~(m) & (km)(b))))

static inline unsigned k_bits(km m)
{
    return (unsigned)(m[0] & 1) | (unsigned)(m[1] & 2);
}

/* the lanes set in bits (no POPCNT instruction on a plain x86-64) */
#define k_popcount(bits) ((int)((bits) & 1u) + (int)((bits) >> 1))

static inline km k_lanes(unsigned n)
{
    const kd iota = {0, 1};
    return (km)(iota < (double)n);
}

/* the lanes of the bits of m */
static inline km k_mask(unsigned m)
{
    km v = {-(long long)(m & 1u), -(long long)((m >> 1) & 1u)};
    return v;
}

static inline kd k_sqrt(kd x)
{
    kd v = {sqrt(x[0]), sqrt(x[1])};
    return v;
}
#define k_sqrt k_sqrt

/* both lanes, one after the other (a lane outside adds zero): no branch */
static inline void k_scatter_add(double *restrict base, ki idx, kd v, unsigned bits)
{
    (void)bits;
    base[idx[0]] += v[0];
    base[idx[1]] += v[1];
}

#include "mie_kernel.h"

const struct kernel_set kernels_portable = {"portable", "no intrinsics: 2-double GCC vectors", KERNEL_PORTABLE, KW,
                                            kernels_portable_mie_rows,
                                            kernels_portable_filter, kernels_portable_book_rows};

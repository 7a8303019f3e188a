/** @file kernels_avx2.c
 * The Mie kernel (mie_kernel.h) for AVX2 with FMA: four doubles a
 * register, windows of four j (neighbours.h), hardware gathers only for a
 * list of fewer than four disks, the squared distance fused. 1/r is 1 / sqrt(r^2), both correctly rounded: on an AMD
 * EPYC (Zen 3) that was 12 % faster than the exponent-halving estimate
 * (AVX2 has no double-precision one) and four fused Newton steps, whose
 * chain of dependent products the divider does not have (bench/README.md).
 * Compiled with -mavx2 -mfma whatever the building machine
 * (src/meson.build); run only where the processor has both. */
#include <immintrin.h>
#include <math.h>
#include <stddef.h>

#include "dem2d/kernels.h"

#define KW 4
typedef __m256d kd;
typedef __m256d km; /* all-ones lanes */
typedef uint32_t ki __attribute__((vector_size(KW * sizeof(uint32_t))));
#define K_NAME(x) kernels_avx2_##x
#define K_NEWTON 0
#define k_sqrt(x) _mm256_sqrt_pd(x)
#define K_HW_SCATTER 0

#define k_set1(s) _mm256_set1_pd(s)
#define k_gather(base, idx) _mm256_i32gather_pd((base), (__m128i)(idx), 8)
#define k_gatheri(base, idx) ((ki)_mm_i32gather_epi32((const int *)(base), (__m128i)(idx), 4))
#define k_popcount(bits) __builtin_popcount(bits)
#define k_fma(a, b, c) _mm256_fmadd_pd((a), (b), (c))
#define k_lt(a, b) _mm256_cmp_pd((a), (b), _CMP_LT_OQ)
#define k_and(m, n) _mm256_and_pd((m), (n))
#define k_andnot(m, n) _mm256_andnot_pd((n), (m))
#define k_sel(m, a, b) _mm256_blendv_pd((b), (a), (m))
#define k_bits(m) ((unsigned)_mm256_movemask_pd(m))

static inline km k_lanes(unsigned n)
{
    return _mm256_castsi256_pd(_mm256_cmpgt_epi64(_mm256_set1_epi64x((long long)n), _mm256_setr_epi64x(0, 1, 2, 3)));
}

/* the lanes of the bits of m */
static inline km k_mask(unsigned m)
{
    const __m256i bit = _mm256_setr_epi64x(1, 2, 4, 8);
    return _mm256_castsi256_pd(_mm256_cmpeq_epi64(_mm256_and_si256(_mm256_set1_epi64x((long long)m), bit), bit));
}

/* the lane sums of a and b at once: (a0 + a1) + (a2 + a3), the same for b */
static inline void k_sum2(kd a, kd b, double *sa, double *sb)
{
    __m256d h = _mm256_hadd_pd(a, b); /* a0 + a1, b0 + b1, a2 + a3, b2 + b3 */
    __m128d t = _mm_add_pd(_mm256_castpd256_pd128(h), _mm256_extractf128_pd(h, 1));
    *sa = _mm_cvtsd_f64(t);
    *sb = _mm_cvtsd_f64(_mm_unpackhi_pd(t, t));
}
#define k_sum2 k_sum2

/* every lane, one after the other (a lane outside adds zero): no branch */
static inline void k_scatter_add(double *restrict base, ki idx, kd v, unsigned bits)
{
    (void)bits;
    base[idx[0]] += v[0];
    base[idx[1]] += v[1];
    base[idx[2]] += v[2];
    base[idx[3]] += v[3];
}

#include "mie_kernel.h"

const struct kernel_set kernels_avx2 = {"avx2", "AVX2 + FMA, 4 doubles", KERNEL_AVX2, KW, kernels_avx2_mie_rows,
                                        kernels_avx2_filter, kernels_avx2_book_rows};

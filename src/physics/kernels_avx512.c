/** @file kernels_avx512.c
 * The Mie kernel (mie_kernel.h) for AVX-512F: eight doubles a register,
 * windows of eight j (neighbours.h), lane masks in mask registers; hardware
 * gathers and (for rows whose j are distinct) scatters only for a list of
 * fewer than eight disks. 1/r starts from the 14-bit estimate and takes two
 * Newton steps. Compiled with -mavx512f -mavx2 -mfma whatever the building
 * machine (src/meson.build); run only where the processor has AVX-512F. */
#include <immintrin.h>
#include <math.h>
#include <stddef.h>

#include "dem2d/kernels.h"

#define KW 8
typedef __m512d kd;
typedef __mmask8 km;
typedef uint32_t ki __attribute__((vector_size(KW * sizeof(uint32_t))));
#define K_NAME(x) kernels_avx512_##x
#define K_NEWTON 2
#define K_HW_SCATTER 1

#define k_set1(s) _mm512_set1_pd(s)
#define k_gather(base, idx) _mm512_i32gather_pd((__m256i)(idx), (base), 8)
#define k_gatheri(base, idx) ((ki)_mm256_i32gather_epi32((const int *)(base), (__m256i)(idx), 4))
#define k_popcount(bits) __builtin_popcount(bits)
#define k_fma(a, b, c) _mm512_fmadd_pd((a), (b), (c))
#define k_lt(a, b) _mm512_cmp_pd_mask((a), (b), _CMP_LT_OQ)
#define k_and(m, n) ((km)((m) & (n)))
#define k_andnot(m, n) ((km)((m) & ~(n)))
#define k_sel(m, a, b) _mm512_mask_blend_pd((m), (b), (a))
#define k_bits(m) ((unsigned)(m))
#define k_lanes(n) ((km)((n) >= 8 ? 0xffu : (1u << (n)) - 1u))
#define k_mask(m) ((km)(m))
#define k_rsqrt0(x) _mm512_rsqrt14_pd(x)

static inline void k_scatter_add(double *restrict base, ki idx, kd v, unsigned bits)
{
    while (bits) {
        int k = __builtin_ctz(bits);
        base[idx[k]] += v[k];
        bits &= bits - 1;
    }
}

/* the j of the lanes distinct: gather, add, scatter */
static inline void k_scatter_add_hw(double *restrict base, ki idx, kd v, unsigned bits)
{
    __m256i iv = (__m256i)idx;
    __m512d old = _mm512_mask_i32gather_pd(_mm512_setzero_pd(), (km)bits, iv, base, 8);
    _mm512_mask_i32scatter_pd(base, (km)bits, iv, _mm512_add_pd(old, v), 8);
}

#include "mie_kernel.h"

const struct kernel_set kernels_avx512 = {"avx512", "AVX-512F, 8 doubles", KERNEL_AVX512, KW, kernels_avx512_mie_rows,
                                          kernels_avx512_filter, kernels_avx512_book_rows};

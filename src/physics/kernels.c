/** @file kernels.c
 * Which of the compiled kernel sets a run takes (kernels.h). */
#include "dem2d/kernels.h"

#include <stdio.h>
#include <string.h>

extern const struct kernel_set kernels_portable;
#ifdef DEM2D_KERNEL_AVX2
extern const struct kernel_set kernels_avx2;
#endif
#ifdef DEM2D_KERNEL_AVX512
extern const struct kernel_set kernels_avx512;
#endif

static const char *const isa_names[KERNEL_N_ISA] = {"portable", "avx2", "avx512"};

const char *kernels_isa_name(enum kernel_isa isa)
{
    return isa >= 0 && isa < KERNEL_N_ISA ? isa_names[isa] : "unknown";
}

const struct kernel_set *kernels_compiled(enum kernel_isa isa)
{
    switch (isa) {
    case KERNEL_PORTABLE:
        return &kernels_portable;
#ifdef DEM2D_KERNEL_AVX2
    case KERNEL_AVX2:
        return &kernels_avx2;
#endif
#ifdef DEM2D_KERNEL_AVX512
    case KERNEL_AVX512:
        return &kernels_avx512;
#endif
    default:
        return NULL;
    }
}

int kernels_supported(enum kernel_isa isa)
{
    if (isa == KERNEL_PORTABLE)
        return 1;
#if defined(__x86_64__) && defined(__GNUC__)
    /* libgcc's CPUID reading also checks that the operating system saves
     * the registers (XGETBV) before it reports AVX or AVX-512 */
    __builtin_cpu_init();
    if (isa == KERNEL_AVX2)
        return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    if (isa == KERNEL_AVX512)
        return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#endif
    return 0;
}

const struct kernel_set *kernels_best(void)
{
    int isa;
    for (isa = KERNEL_N_ISA - 1; isa > KERNEL_PORTABLE; isa--)
        if (kernels_compiled((enum kernel_isa)isa) && kernels_supported((enum kernel_isa)isa))
            return kernels_compiled((enum kernel_isa)isa);
    return &kernels_portable;
}

const struct kernel_set *kernels_choose(const char *name, char *msg, size_t size)
{
    int isa;
    if (!name || !*name || strcmp(name, "auto") == 0)
        return kernels_best();
    for (isa = 0; isa < KERNEL_N_ISA; isa++)
        if (strcmp(name, isa_names[isa]) == 0)
            break;
    if (isa == KERNEL_N_ISA) {
        snprintf(msg, size, "unknown kernel set '%s': auto, avx512, avx2 or portable", name);
        return NULL;
    }
    if (!kernels_compiled((enum kernel_isa)isa)) {
        char have[64] = "";
        int k;
        for (k = 0; k < KERNEL_N_ISA; k++)
            if (kernels_compiled((enum kernel_isa)k))
                snprintf(have + strlen(have), sizeof have - strlen(have), "%s%s", *have ? ", " : "", isa_names[k]);
        snprintf(msg, size, "this build of dem2d has no %s kernels (it has %s)", name, have);
        return NULL;
    }
    if (!kernels_supported((enum kernel_isa)isa)) {
        snprintf(msg, size, "this processor cannot run the %s kernels (the best it runs: %s)", name,
                 kernels_best()->name);
        return NULL;
    }
    return kernels_compiled((enum kernel_isa)isa);
}

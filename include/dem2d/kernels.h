/** @file kernels.h
 * The instruction sets the Mie pair loop is compiled for, in one binary,
 * and the choice among them when a run starts: the best the processor
 * supports, or a lower one forced by [run] simd or the environment variable
 * DEM2D_SIMD (so that one machine can measure every path).
 *
 * Every path expands the same kernel (src/physics/mie_kernel.h) and the
 * same law (mie_law.h); they differ in the vector width, in how 1/r is got
 * (a correctly rounded square root and divide, or an estimate and Newton
 * steps) and in rounding: a pair's force agrees between paths to about
 * 1e-15 relative, a particle's sum of many to about 1e-15 of the largest
 * force (the tests hold them to 1e-12), not bit for bit. One path gives the
 * same bits run after run, and the same force bits whether or not a step
 * also asks for energies, stiffness sums or attractive parts. Only an
 * x86-64 build (with a compiler that takes -mavx2 and -mavx512f) has the
 * avx2 and avx512 paths; every build has the portable one. */
#ifndef DEM2D_KERNELS_H
#define DEM2D_KERNELS_H

#include <stddef.h>

#include "dem2d/materials.h"
#include "dem2d/neighbours.h"
#include "dem2d/particles.h"

struct force_totals;

/** The instruction sets, lowest first. */
enum kernel_isa { KERNEL_PORTABLE, KERNEL_AVX2, KERNEL_AVX512, KERNEL_N_ISA };

/** One call of the Mie kernel: rows [i0, i1) of list l (windows of the
 * set's width: the list must have been built with this set), forces on j into
 * fx, fy (and fxa, fya, pe, stiff as requested), which may be a thread's
 * buffers. uniform: the common radius of all disks, 0 when they differ. */
struct mie_args {
    const struct particles *p;
    const struct neighbours *nb;
    const struct pair_list *l;
    const struct materials *mt;
    double uniform;
    double *fx, *fy, *fxa, *fya, *pe, *stiff;
};

typedef void (*mie_rows_fn)(const struct mie_args *a, unsigned what, size_t i0, size_t i1,
                            struct force_totals *tot);

/** One call of the booking kernel (growth_book.c): for each row i of
 * [i0, i1) of the Mie list l, e[i] += the sum over its pairs of
 * W(r; rn_i + rn_j) - W(r; rb_i + rb_j) at the positions now, each term
 * within its own cutoff, a NaN radius leaving its pairs out (a disk not
 * alive then). rn, rb and chg hold p->n values and, past them, room for
 * KERNELS_MAX_WIDTH more; a window whose disks all have chg 0 is skipped
 * (it adds exactly zero). The pair energy is the force step's, on the same
 * set, so that the booking and the log's energies agree to rounding. */
struct book_args {
    const struct particles *p;
    const struct neighbours *nb;
    const struct pair_list *l;
    const struct materials *mt;
    const double *rn, *rb;
    const unsigned char *chg;
    double *e;
};

typedef void (*book_rows_fn)(const struct book_args *a, size_t i0, size_t i1);

/** The list build's candidates j of [b, e) (consecutive particles of a
 * cell) within cf (ri + r_j) + skin of (xi, yi): their entries
 * entry_b + (j - b) appended to out, which has room for e - b + KERNELS_FILTER_SLACK;
 * returns how many. The same entries on every set (the Mie list's
 * windows, made of them, depend on the set's width). */
typedef size_t (*filter_fn)(uint32_t *out, const double *x, const double *y, const double *rad, double xi,
                            double yi, double ri, double cf, double skin, size_t b, size_t e, uint32_t entry_b);
/** Room a filter may write past its last candidate. */
#define KERNELS_FILTER_SLACK 8
/** The widest set's width: a window's mask fits a byte. */
#define KERNELS_MAX_WIDTH 8

struct kernel_set {
    const char *name;          /**< "portable", "avx2", "avx512": the values of DEM2D_SIMD */
    const char *detail;        /**< what it is built for, for the run's first lines */
    enum kernel_isa isa;
    unsigned width;            /**< doubles a vector: the Mie list's windows are this many j (neighbours.h) */
    mie_rows_fn mie_rows;
    filter_fn filter;
    book_rows_fn book_rows;
};

/** The name of an instruction set, as DEM2D_SIMD and [run] simd spell it. */
const char *kernels_isa_name(enum kernel_isa isa);
/** The set of an instruction set, NULL when this build does not contain it
 * (not an x86-64 build, or a compiler without the flags). */
const struct kernel_set *kernels_compiled(enum kernel_isa isa);
/** Does this processor run it (CPUID, and the operating system's support for its registers)? */
int kernels_supported(enum kernel_isa isa);
/** The best set this build has and this processor runs. */
const struct kernel_set *kernels_best(void);
/** The set a name asks for ("auto" or NULL: the best), or NULL with the
 * reason in msg (unknown name, not built in, not supported here). */
const struct kernel_set *kernels_choose(const char *name, char *msg, size_t size);

#endif

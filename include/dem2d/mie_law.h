/** @file mie_law.h
 * The Mie 6/7 law and its overlap spring (docs/model.md §2), written once for
 * every kernel: the scalar reference (pair.h) and each instruction set's
 * vector kernel (src/physics/mie_kernel.h) expand these same expressions,
 * on a double or on a GCC vector of doubles alike (their operators apply
 * lane by lane, a double operand to every lane).
 *
 * In s = sigma / r, with g = gamma * correction, sigma = r_i + r_j, rinv = 1 / r,
 * u = s - 1, s6 = s^6, s7 = s^7, c42g = 42 g, krep = k_factor g / sigma
 * (k_factor = 42 * stiffness_factor), gsig = g sigma and shift = w(r_cut) / (g sigma):
 *   r >= sigma:  F / r = 42 g s^7 (s - 1) / r      w = g sigma (-7 s^6 + 6 s^7 - shift)
 *   r <  sigma:  F / r = krep (sigma - r) / r = krep (s - 1)
 *                w = -g sigma (1 + shift) + krep (sigma - r)^2 / 2
 * F is repulsive-positive: F_i = (F / r) (x_i - x_j). The law is stiff
 * (k_rep enters the time step, docs/model.md §9) where r < 8/7 sigma. */
#ifndef DEM2D_MIE_LAW_H
#define DEM2D_MIE_LAW_H

/** F / r on the Mie branch (r >= sigma). */
#define MIE_LAW_FR_MIE(c42g, s7, u, rinv) ((c42g) * (s7) * ((u) * (rinv)))
/** F / r on the spring branch (r < sigma). */
#define MIE_LAW_FR_SPRING(krep, u) ((krep) * (u))
/** Pair energy on the Mie branch. */
#define MIE_LAW_W_MIE(gsig, s6, s7, shift) ((gsig) * (6.0 * (s7) - 7.0 * (s6) - (shift)))
/** The Mie part of the pair energy on the spring branch (its minimum, shifted). */
#define MIE_LAW_W_CORE(gsig, shift) (-(gsig) * (1.0 + (shift)))
/** The spring part on the spring branch, d = sigma - r. */
#define MIE_LAW_W_SPRING(krep, d) (0.5 * (krep) * (d) * (d))
/** The stiff range, r < 8/7 sigma, as a comparison of s. */
#define MIE_LAW_STIFF(s) ((s) * 8.0 > 7.0)

#endif

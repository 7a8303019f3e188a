/** @file pair.h
 * The pair law for one pair of disks, in scalar: Mie 6/7 attraction
 * between separated disks, linear spring for overlap (docs/model.md §2), from
 * the expressions of mie_law.h that the vector kernels expand too, here
 * with r and 1 / r correctly rounded: the reference the tests hold the
 * kernels (kernels.h) to. It knows nothing of cells.
 *
 * With sigma = r_i + r_j, g = gamma * correction and s = sigma / r:
 *   sigma <= r < r_cut:  w = g sigma (-7 s^6 + 6 s^7)
 *                        (= -A r^-6 + B r^-7, A = 7 g sigma^7, B = 6 A sigma / 7)
 *                        dw/dr = 42 g (s^7 - s^8)  (> 0: the disks attract)
 *   r < sigma:           w = -g sigma + k_rep (sigma - r)^2 / 2,
 *                        k_rep = stiffness_factor * 42 g / sigma
 * Minimum w(sigma) = -g sigma, zero force at sigma, k_mie = w''(sigma) = 42 g / sigma.
 * With the energy shift, w(r_cut) is subtracted for every r < r_cut.
 * Units: lengths m, g J/m^2 (unit thickness), forces N, energies J.
 */
#ifndef DEM2D_PAIR_H
#define DEM2D_PAIR_H

#include <math.h>
#include "dem2d/materials.h"
#include "dem2d/mie_law.h"

/** Result of one pair evaluation. */
struct pair_result {
    double f_over_r;  /**< repulsive-positive force / r: F_i = f_over_r * (x_i - x_j) */
    double w_mie;     /**< Mie part of the energy (incl. -g sigma under overlap and the shift) */
    double w_spring;  /**< overlap spring energy */
    int attractive;   /**< 1 on the Mie branch (r >= sigma), 0 on the spring branch */
};

/** Evaluate the law at squared distance r2 for contact distance sigma.
 * Returns 0 (and leaves *res alone) when r >= r_cut. */
static inline int pair_mie_spring(const struct pair_law *law, double sigma, double r2, struct pair_result *res)
{
    double r, g = law->g;
    if (r2 >= law->cutoff2 * sigma * sigma)
        return 0;
    r = sqrt(r2);
    if (r < sigma) {
        /* u = s - 1 as (sigma - r) / r: exact to an ulp also where the overlap is tiny */
        double krep = law->k_factor * g / sigma, u = (sigma - r) / r;
        res->f_over_r = r > 0 ? MIE_LAW_FR_SPRING(krep, u) : 0.0;
        res->w_mie = MIE_LAW_W_CORE(g * sigma, law->shift);
        res->w_spring = MIE_LAW_W_SPRING(krep, sigma - r);
        res->attractive = 0;
    } else {
        double rinv = 1.0 / r, s = sigma * rinv, s2 = s * s, s6 = s2 * s2 * s2, s7 = s6 * s;
        res->f_over_r = MIE_LAW_FR_MIE(42.0 * g, s7, s - 1.0, rinv);
        res->w_mie = MIE_LAW_W_MIE(g * sigma, s6, s7, law->shift);
        res->w_spring = 0.0;
        res->attractive = 1;
    }
    return 1;
}

/** One linear contact (docs/model.md §4, Cundall & Strack as in PFC), for a pair
 * of disks or a disk and a wall. Normal n points from body j to body i,
 * tangent t = (-n_y, n_x). Inputs are the overlap, the relative velocity
 * of i with respect to j at the contact split into vn = v_rel . n and
 * vt = v_rel . t - (omega_i a_i + omega_j a_j), a the lever arms from the
 * centres to the contact point (r - overlap/2 for two disks, the distance
 * to the wall for a wall: PFC's contact point), the stiffnesses (already
 * in series), the friction coefficient, the normal damping coefficient
 * c = 2 beta sqrt(m_eff kn), the time step and last step's shear force.
 *
 * Normal: elastic kn * overlap (repulsive) plus damping -c vn.
 * Shear: fs = fs_old - ks vt dt (incremental), capped at mu * kn * overlap.
 * Under the cap the energy dissipated by slip in the step is the work done
 * on the contact, -(fs_old + fs)/2 vt dt (the forces the bodies feel in the
 * kicks), less the change of the shear spring energy fs^2 / (2 ks); it is
 * zero when the cap does not act. Force on i: (fn + fd) n + fs t, on j the
 * opposite; torque -a fs on each. */
struct contact_result {
    double fn, fd, fs;     /**< elastic normal, damping normal, shear force [N] */
    double w_spring;       /**< kn overlap^2 / 2 [J] */
    double w_shear;        /**< fs^2 / (2 ks) [J] */
    double slip;           /**< energy dissipated by slip in this step [J] */
};

static inline void pair_contact(double overlap, double vn, double vt, double kn, double ks, double mu, double c,
                                double dt, double fs_old, struct contact_result *res)
{
    double fn = kn * overlap;
    res->fn = fn;
    res->fd = -c * vn;
    res->w_spring = 0.5 * kn * overlap * overlap;
    res->fs = res->w_shear = res->slip = 0.0;
    if (ks > 0) {
        double trial = fs_old - ks * vt * dt, cap = mu * fn, fs = trial;
        if (fabs(trial) > cap) {
            fs = trial > 0 ? cap : -cap;
            /* the work the bodies did on the contact, with the forces they
             * felt (fs_old, then fs), less the change of its spring energy */
            res->slip = -0.5 * (fs_old + fs) * vt * dt - (fs * fs - fs_old * fs_old) / (2.0 * ks);
        }
        res->fs = fs;
        res->w_shear = fs * fs / (2.0 * ks);
    }
}

/** The adhesion tail of a repulsive law beyond contact (docs/model.md §5):
 * at a gap h = r - sigma in [0, l), x = h / l, the energy
 * w = -e (1 - 3 x^2 + 2 x^3) and the normal force f = -dw/dr =
 * -6 e x (1 - x) / l (attraction: negative), both zero at x = 1 and the
 * force zero at contact, where the overlap spring takes over with the
 * energy -e; *k = 6 e / l^2 is the largest |w''| (for the time step).
 * e is the binding at contact [J], l the reach [m]. */
static inline void pair_adhesion(double gap, double ell, double e, double *f, double *w, double *k)
{
    double x = gap / ell;
    *w = -e * (1.0 - x * x * (3.0 - 2.0 * x));
    *f = -6.0 * e * x * (1.0 - x) / ell;
    *k = 6.0 * e / (ell * ell);
}

#endif

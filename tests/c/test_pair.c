/** @file test_pair.c
 * The pair kernel against docs/model.md §2: w(sigma) = -g sigma, zero force at
 * sigma, k_mie = 42 g / sigma by finite differences, the force as -dw/dr by
 * finite differences on both branches, continuity at sigma, the spring
 * branch, the cutoff and the energy shift, and the A/B form of eq. (1). */
#include <math.h>
#include <string.h>

#include "check.h"
#include "dem2d/pair.h"

static struct pair_law make_law(double gamma, double correction, double cutoff, double sf, int shift)
{
    struct law_params src;
    struct pair_law law;
    src.gamma = gamma;
    src.correction = correction;
    src.cutoff_factor = cutoff;
    src.stiffness_factor = sf;
    src.energy_shift = shift;
    materials_resolve_law(&law, &src);
    return law;
}

/* Energy and repulsive-positive scalar force at distance r (0 beyond the cutoff). */
static double energy(const struct pair_law *law, double sigma, double r)
{
    struct pair_result res = {0, 0, 0, 0};
    if (!pair_mie_spring(law, sigma, r * r, &res))
        return 0;
    return res.w_mie + res.w_spring;
}

static double force(const struct pair_law *law, double sigma, double r)
{
    struct pair_result res = {0, 0, 0, 0};
    if (!pair_mie_spring(law, sigma, r * r, &res))
        return 0;
    return res.f_over_r * r;
}

int main(void)
{
    const double gammas[] = {1.0, 0.039, 0.078};
    const double sigmas[] = {0.5, 1.0, 1.8e-5};
    size_t a, b;

    for (a = 0; a < 3; a++)
        for (b = 0; b < 3; b++) {
            double gamma = gammas[a], sigma = sigmas[b], corr = 1 / 1.25, g = gamma * corr;
            struct pair_law law = make_law(gamma, corr, 6.0, 4.0, 0);
            double h = 1e-5 * sigma, k_mie, r;
            int i;

            /* minimum at sigma: w = -g sigma, F = 0 (docs/model.md §2) */
            CHECK_CLOSE(energy(&law, sigma, sigma), -g * sigma, 1e-14, 0);
            CHECK(fabs(force(&law, sigma, sigma)) <= 1e-15 * g, "F(sigma) = %g", force(&law, sigma, sigma));
            /* continuity at sigma from both sides */
            CHECK(fabs(force(&law, sigma, sigma * (1 - 1e-12))) < 1e-9 * g, "F(sigma-)");
            CHECK(fabs(force(&law, sigma, sigma * (1 + 1e-12))) < 1e-9 * g, "F(sigma+)");
            CHECK_CLOSE(energy(&law, sigma, sigma * (1 + 1e-9)), -g * sigma, 1e-12, 0);
            CHECK_CLOSE(energy(&law, sigma, sigma * (1 - 1e-9)), -g * sigma, 1e-12, 0);
            /* k_mie = w''(sigma+) = -dF/dr = 42 g / sigma, one-sided difference of the force */
            k_mie = -(-3 * force(&law, sigma, sigma) + 4 * force(&law, sigma, sigma + h) -
                      force(&law, sigma, sigma + 2 * h)) / (2 * h);
            CHECK_CLOSE(k_mie, 42 * g / sigma, 1e-6, 0);
            /* the energy curvature at sigma+ by finite differences of w */
            CHECK_CLOSE((energy(&law, sigma, sigma + 2 * h) - 2 * energy(&law, sigma, sigma + h) +
                         energy(&law, sigma, sigma)) / (h * h),
                        42 * g / sigma, 1e-3, 0);
            /* F = -dw/dr on both branches, central differences */
            for (i = 1; i < 40; i++) {
                double rr = sigma * (0.9 + 0.13 * i), hh = 1e-6 * sigma, f_fd;
                if (fabs(rr - sigma) < 10 * hh || rr > 5.9 * sigma)
                    continue;
                f_fd = -(energy(&law, sigma, rr + hh) - energy(&law, sigma, rr - hh)) / (2 * hh);
                CHECK_CLOSE(force(&law, sigma, rr), f_fd, 1e-6, 1e-6 * g);
            }
            /* the A/B form of eq. (1), (12), (13) with pow() */
            for (r = 1.01 * sigma; r < 6 * sigma; r *= 1.37) {
                double A = 7 * g * pow(sigma, 7), B = 6 * A * sigma / 7;
                CHECK_CLOSE(energy(&law, sigma, r), -A * pow(r, -6) + B * pow(r, -7), 1e-12, 1e-12 * g * sigma);
                CHECK_CLOSE(force(&law, sigma, r), -(6 * A * pow(r, -7) - 7 * B * pow(r, -8)), 1e-12, 1e-12 * g);
            }
            /* spring branch: F = k_rep (sigma - r), k_rep = 4 * 42 g / sigma (docs/model.md §2) */
            for (r = 0.5 * sigma; r < sigma; r += 0.1 * sigma) {
                double k = 4 * 42 * g / sigma;
                CHECK_CLOSE(force(&law, sigma, r), k * (sigma - r), 1e-13, 0);
                CHECK_CLOSE(energy(&law, sigma, r), -g * sigma + 0.5 * k * (sigma - r) * (sigma - r), 1e-13, 0);
            }
            /* cutoff at 6 sigma: nothing at or beyond it, attraction just below */
            CHECK(energy(&law, sigma, 6 * sigma * (1 + 1e-13)) == 0 && force(&law, sigma, 6 * sigma * (1 + 1e-13)) == 0, "at r_cut");
            CHECK(energy(&law, sigma, 6.0001 * sigma) == 0, "beyond r_cut");
            CHECK(force(&law, sigma, 5.9999 * sigma) < 0, "attractive below r_cut: %g",
                  force(&law, sigma, 5.9999 * sigma));
            {
                struct pair_law l3 = make_law(gamma, corr, 3.0, 4.0, 0);
                CHECK(energy(&l3, sigma, 3.0001 * sigma) == 0 && energy(&l3, sigma, 2.9999 * sigma) < 0,
                      "cutoff factor 3");
            }
            /* energy shift: w(r_cut-) -> 0, forces unchanged, constant offset */
            {
                struct pair_law ls = make_law(gamma, corr, 6.0, 4.0, 1);
                double w_rc = g * sigma * (-7 * pow(6.0, -6) + 6 * pow(6.0, -7));
                CHECK(fabs(energy(&ls, sigma, 6 * sigma * (1 - 1e-12))) < 1e-15 * g * sigma, "shifted w(r_cut-)");
                CHECK_CLOSE(energy(&ls, sigma, 2 * sigma), energy(&law, sigma, 2 * sigma) - w_rc, 1e-12, 0);
                CHECK_CLOSE(energy(&ls, sigma, 0.9 * sigma), energy(&law, sigma, 0.9 * sigma) - w_rc, 1e-12, 0);
                CHECK(force(&ls, sigma, 2 * sigma) == force(&law, sigma, 2 * sigma), "shift keeps forces");
            }
            /* separation energy of a disk losing two neighbours: 2 g sigma (8) */
            CHECK_CLOSE(-2 * energy(&law, sigma, sigma), 2 * g * sigma, 1e-14, 0);
        }
    /* linear contact (docs/model.md §4): normal kn overlap, damping -c vn, incremental
     * shear capped by friction, slip energy only under the cap */
    {
        struct contact_result res;
        double kn = 2e6, ks = 1e6, mu = 0.4, dt = 1e-4, d = 1e-3;
        pair_contact(d, -0.2, 0.0, kn, ks, mu, 50.0, dt, 0.0, &res);
        CHECK_CLOSE(res.fn, kn * d, 1e-15, 0);
        CHECK_CLOSE(res.fd, 50.0 * 0.2, 1e-15, 0);
        CHECK_CLOSE(res.w_spring, 0.5 * kn * d * d, 1e-15, 0);
        CHECK(res.fs == 0 && res.slip == 0, "no tangential motion, no shear");
        /* under the cap: elastic increment, nothing dissipated */
        pair_contact(d, 0.0, 0.3, kn, ks, mu, 0.0, dt, 100.0, &res);
        CHECK_CLOSE(res.fs, 100.0 - ks * 0.3 * dt, 1e-15, 0);
        CHECK(res.slip == 0, "slip %g under the cap", res.slip);
        CHECK_CLOSE(res.w_shear, res.fs * res.fs / (2 * ks), 1e-15, 0);
        /* steady sliding at the cap: the work mu Fn |vt| dt is dissipated */
        pair_contact(d, 0.0, 0.3, kn, ks, mu, 0.0, dt, -mu * kn * d, &res);
        CHECK_CLOSE(res.fs, -mu * kn * d, 1e-15, 0);
        CHECK_CLOSE(res.slip, mu * kn * d * 0.3 * dt, 1e-12, 0);
        /* sliding the other way */
        pair_contact(d, 0.0, -0.3, kn, ks, mu, 0.0, dt, mu * kn * d, &res);
        CHECK_CLOSE(res.fs, mu * kn * d, 1e-15, 0);
        CHECK_CLOSE(res.slip, mu * kn * d * 0.3 * dt, 1e-12, 0);
        /* the cap drops (the overlap shrinks): the spring gives up the energy above it */
        pair_contact(0.1 * d, 0.0, 0.0, kn, ks, mu, 0.0, dt, mu * kn * d, &res);
        CHECK_CLOSE(res.fs, mu * kn * 0.1 * d, 1e-15, 0);
        CHECK_CLOSE(res.slip, (mu * kn * d * mu * kn * d - res.fs * res.fs) / (2 * ks), 1e-12, 0);
    }
    /* the paper's check: gamma = 1 J/m^2, sigma = 0.5 m gives E_sep = 1 J */
    {
        struct pair_law law = make_law(1.0, 1.0, 6.0, 4.0, 0);
        CHECK_CLOSE(-2 * energy(&law, 0.5, 0.5), 1.0, 1e-15, 0);
    }
    return check_result("test_pair");
}

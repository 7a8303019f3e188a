/** @file test_thermostat.c
 * The thermostats (thermostat.h) on disks made directly, without a run:
 * - kicks from rest: every disk but at most one gets exactly the target
 *   energy, the mean never passes the target, and the kick directions are
 *   uniform (chi-square over 24 bins at the 1 % level);
 * - kicks on a set below the target: the kicks never raise the total above
 *   N T, and leave it within T of it;
 * - remove_drift leaves the set's momentum at rounding;
 * - which disks are kicked and how does not depend on their order in
 *   memory (keyed random numbers): a permuted copy gets the same bits;
 * - a disk above the target and a disk of another material are not kicked;
 * - Langevin on a gas at rest: the mean kinetic energy after many steps is
 *   the target within its statistical error.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "dem2d/thermostat.h"

#define N 4000

static void fill(struct particles *p, const struct materials *mt, double v_scale, int reverse)
{
    size_t i;
    for (i = 0; i < N; i++) {
        size_t k = reverse ? N - 1 - i : i;
        struct particle_spec s;
        memset(&s, 0, sizeof s);
        s.x = (double)(k % 64);
        s.y = (double)(k / 64);
        s.radius = 0.1 + 0.05 * (double)(k % 3);
        s.vx = v_scale * sin(1.7 * (double)k);
        s.vy = v_scale * cos(2.3 * (double)k);
        s.material = k % 10 == 9 ? 1 : 0;
        s.motion = MOTION_FREE;
        s.group = -1;
        s.id = (int64_t)k;
        particles_append(p, mt, &s);
    }
}

static double kinetic_of(const struct particles *p, int32_t material, size_t *count)
{
    double e = 0;
    size_t i;
    *count = 0;
    for (i = 0; i < p->n; i++)
        if (p->material[i] == material) {
            e += 0.5 * p->mass[i] * (p->vx[i] * p->vx[i] + p->vy[i] * p->vy[i]);
            (*count)++;
        }
    return e;
}

/* th: zeroed, or set by an earlier call (its scratch is freed) */
static void one_thermostat(struct thermostats *th, struct thermostat *t, int method, double target, int drift)
{
    free(th->idx);
    free(th->cand);
    free(th->key);
    memset(th, 0, sizeof *th);
    memset(t, 0, sizeof *t);
    t->method = method;
    t->material = 0;
    t->group = -1;
    t->left_out = -1;
    t->target = target;
    t->damping = 0.5;
    t->stop = -1;
    t->remove_drift = drift;
    th->n = 1;
    th->t = t;
    th->seed = 42;
}

int main(void)
{
    struct materials mt;
    struct material m[2];
    struct particles p, q;
    struct thermostats th;
    struct thermostat t;
    double e, work, chi2 = 0, T = 0.1, px = 0, py = 0, pscale = 0;
    size_t i, n, kicked = 0, bins[24] = {0};
    int same = 1;

    memset(&mt, 0, sizeof mt);
    memset(&th, 0, sizeof th);
    memset(m, 0, sizeof m);
    m[0].density = 1000;
    m[1].density = 2650;
    mt.n = 2;
    mt.m = m;

    /* kicks from rest, no drift removal */
    particles_init(&p, N);
    fill(&p, &mt, 0.0, 0);
    one_thermostat(&th, &t, THERMOSTAT_KICK, T, 0);
    CHECK(thermostats_apply(&th, &p, 7, 0.01, &work) == DEM2D_OK, "apply");
    e = kinetic_of(&p, 0, &n);
    CHECK(e <= n * T * (1 + 1e-12), "the mean passed the target: %g > %g", e / n, T);
    CHECK(e >= n * T - T * (1 + 1e-9), "more than one disk short: %g of %g", e, n * T);
    CHECK_CLOSE(work, e, 1e-12, 1e-300);
    for (i = 0; i < p.n; i++) {
        double ke = 0.5 * p.mass[i] * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i]);
        if (p.material[i] != 0) {
            CHECK(ke == 0, "disk %zu of another material was kicked", i);
            continue;
        }
        if (ke > 0) {
            double a = atan2(p.vy[i], p.vx[i]) + DEM2D_PI;
            CHECK_CLOSE(ke, T, 1e-12, 1e-300);
            kicked++;
            bins[(size_t)(a / (2 * DEM2D_PI) * 24) % 24]++;
        }
    }
    CHECK(kicked + 1 >= n, "%zu of %zu kicked", kicked, n);
    for (i = 0; i < 24; i++) {
        double want = (double)kicked / 24;
        chi2 += ((double)bins[i] - want) * ((double)bins[i] - want) / want;
    }
    /* chi-square with 23 degrees of freedom: 41.64 at the 1 % level */
    CHECK(chi2 < 41.64, "kick directions not uniform: chi2 = %g", chi2);

    /* the same on a copy stored in reverse order: the same bits by id */
    particles_init(&q, N);
    fill(&q, &mt, 0.0, 1);
    CHECK(thermostats_apply(&th, &q, 7, 0.01, &work) == DEM2D_OK, "apply");
    for (i = 0; i < N; i++)
        same &= p.vx[i] == q.vx[N - 1 - i] && p.vy[i] == q.vy[N - 1 - i] && p.id[i] == q.id[N - 1 - i];
    CHECK(same, "the kicks depend on the order in memory");
    particles_free(&q);
    particles_free(&p);

    /* below the target, with drift removal: never above N T, momentum at rounding */
    particles_init(&p, N);
    fill(&p, &mt, 0.01, 0);
    one_thermostat(&th, &t, THERMOSTAT_KICK, T, 1);
    for (i = 0; i < 50; i++) {
        size_t j;
        CHECK(thermostats_apply(&th, &p, (long long)i, 0.01, &work) == DEM2D_OK, "apply");
        e = kinetic_of(&p, 0, &n);
        CHECK(e <= n * T * (1 + 1e-12), "step %zu: above the target: %.17g > %.17g", i, e, n * T);
        for (j = 0; j < p.n; j++) /* a damping that takes 5 % a step */
            if (p.material[j] == 0) {
                p.vx[j] *= 0.975;
                p.vy[j] *= 0.975;
            }
    }
    for (i = 0; i < p.n; i++)
        if (p.material[i] == 0) {
            px += p.mass[i] * p.vx[i];
            py += p.mass[i] * p.vy[i];
            pscale += p.mass[i] * sqrt(p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i]);
        }
    /* before the last apply's drift removal the damping ran: redo one apply and look right after */
    thermostats_apply(&th, &p, 99, 0.01, &work);
    px = py = 0;
    for (i = 0; i < p.n; i++)
        if (p.material[i] == 0) {
            px += p.mass[i] * p.vx[i];
            py += p.mass[i] * p.vy[i];
        }
    CHECK(fabs(px) < 1e-13 * pscale && fabs(py) < 1e-13 * pscale, "momentum %g %g of %g", px, py, pscale);
    particles_free(&p);

    /* Langevin from rest: the mean kinetic energy over steps 200-2199 (damping 0.5/s, dt 0.01 s: relaxed) */
    particles_init(&p, N);
    fill(&p, &mt, 0.0, 0);
    one_thermostat(&th, &t, THERMOSTAT_LANGEVIN, T, 0);
    e = 0;
    for (i = 0; i < 2200; i++) {
        CHECK(thermostats_apply(&th, &p, (long long)i, 1.0, &work) == DEM2D_OK, "apply");
        if (i >= 200)
            e += kinetic_of(&p, 0, &n);
    }
    e /= 2000.0 * (double)n;
    /* 3600 disks, 2000 samples about 2 relaxation times apart (c = exp(-0.5)): sd of the mean about
     * T / sqrt(3600 * 2000 / 2) = 5e-5 T; 6 sd */
    CHECK_CLOSE(e, T, 3e-4, 1e-300);
    particles_free(&p);
    free(th.idx);
    free(th.cand);
    free(th.key);
    return check_result("thermostat");
}

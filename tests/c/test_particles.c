/** @file test_particles.c
 * The lifecycle of a particle (particles.h):
 * - particles_append derives mass rho pi r^2 and inertia m r^2 / 2 and zeroes
 *   the forces and the optional fields, whoever calls it;
 * - ids: the counter's, a given one (the counter then passes it), or given
 *   later by particles_number after every given id;
 * - particles_kill marks, returns the kinetic energy it takes, and bumps the
 *   version; particles_compact keeps the order of the rest, returns the
 *   removed ids, and no id is ever used again;
 * - the neighbour lists are stale after a kill and an append that leave the
 *   count unchanged (the version, not the count), and a list built again on
 *   sorted particles keeps their order (the identity is no permutation);
 * - particles_order_by_id, with and without gaps in the ids;
 * - contacts_forget returns the shear energy of the removed bodies' contacts,
 *   which contacts_end then does not book as opened.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "dem2d/contacts.h"
#include "dem2d/neighbours.h"
#include "dem2d/particles.h"

static struct particle_spec disk(double x, double y, double r, int64_t id)
{
    struct particle_spec s;
    memset(&s, 0, sizeof s);
    s.x = x;
    s.y = y;
    s.radius = r;
    s.vx = 0.5;
    s.vy = -0.25;
    s.omega = 2.0;
    s.material = 0;
    s.motion = MOTION_FREE;
    s.group = -1;
    s.id = id;
    return s;
}

int main(void)
{
    struct materials mt;
    struct material m0;
    struct particles p;
    struct particle_spec s;
    size_t i, *order, n_removed;
    int64_t *removed;
    uint64_t v;
    double e;

    memset(&mt, 0, sizeof mt);
    memset(&m0, 0, sizeof m0);
    m0.density = 2650;
    mt.n = 1;
    mt.m = &m0;
    CHECK(particles_init(&p, 2) == DEM2D_OK, "init");
    CHECK(particles_enable(&p, PARTICLES_CONTACT | PARTICLES_ATTRACTIVE) == DEM2D_OK, "enable");

    /* appended: mass and inertia derived, fields zeroed (also after growth past cap 2) */
    for (i = 0; i < 5; i++) {
        p.fx[0] = 99; /* stale values in the arrays must not leak into a new particle */
        s = disk((double)i, 0, 0.1 * (double)(i + 1), PARTICLES_ID_NEXT);
        CHECK(particles_append(&p, &mt, &s) == DEM2D_OK, "append %zu", i);
    }
    for (i = 0; i < 5; i++) {
        double r = 0.1 * (double)(i + 1), m = 2650 * DEM2D_PI * r * r;
        CHECK_CLOSE(p.mass[i], m, 1e-15, 0);
        CHECK_CLOSE(p.inertia[i], 0.5 * m * r * r, 1e-15, 0);
        CHECK(p.id[i] == (int64_t)i, "counter id %lld", (long long)p.id[i]);
        CHECK(p.torque[i] == 0 && p.fdx[i] == 0 && p.fxa[i] == 0 && p.pe[i] == 0 && p.layer[i] == -1,
              "fields of %zu start at zero", i);
    }
    CHECK(p.fx[4] == 0, "a new particle's force is zero");

    /* a given id moves the counter past it; later ones come after every given id */
    s = disk(10, 0, 0.1, 40);
    particles_append(&p, &mt, &s);
    s = disk(11, 0, 0.1, PARTICLES_ID_LATER);
    particles_append(&p, &mt, &s);
    s = disk(12, 0, 0.1, 50);
    particles_append(&p, &mt, &s);
    CHECK(p.id[6] == -1 && p.n_unnumbered == 1, "not numbered yet");
    particles_number(&p);
    CHECK(p.id[6] == 51 && p.next_id == 52 && p.n_unnumbered == 0, "numbered after every given id: %lld",
          (long long)p.id[6]);

    /* kill: the kinetic energy it takes, the version; compact: order kept, ids returned, never reused */
    v = p.version;
    e = particles_kill(&p, 1);
    CHECK_CLOSE(e, 0.5 * p.mass[1] * (0.25 + 0.0625) + 0.5 * p.inertia[1] * 4.0, 1e-15, 0);
    CHECK(particles_kill(&p, 1) == 0 && p.n_dead == 1, "a second kill of the same particle does nothing");
    p.motion[3] = MOTION_FIXED;
    CHECK(particles_kill(&p, 3) == 0, "a fixed particle takes no kinetic energy out of the log");
    CHECK(p.version > v && p.n_dead == 2, "kills bump the version");
    v = p.order;
    CHECK(particles_compact(&p, &removed, &n_removed) == DEM2D_OK, "compact");
    CHECK(n_removed == 2 && removed[0] == 1 && removed[1] == 3, "removed ids %lld %lld", (long long)removed[0],
          (long long)removed[1]);
    free(removed);
    CHECK(p.n == 6 && p.n_dead == 0 && p.order > v, "compacted to %zu", p.n);
    {
        static const int64_t want[] = {0, 2, 4, 40, 51, 50};
        for (i = 0; i < 6; i++)
            CHECK(p.id[i] == want[i] && p.x[i] == (i < 3 ? 2.0 * (double)i : (double)(i + 7)),
                  "order kept: %zu: id %lld at %g", i, (long long)p.id[i], p.x[i]);
        CHECK_CLOSE(p.mass[1], 2650 * DEM2D_PI * 0.09, 1e-15, 0);
    }
    s = disk(20, 0, 0.1, PARTICLES_ID_NEXT);
    particles_append(&p, &mt, &s);
    CHECK(p.id[6] == 52, "no id is used again: %lld", (long long)p.id[6]);

    /* by id, with gaps */
    order = calloc(p.n, sizeof *order);
    CHECK(particles_order_by_id(&p, order) == DEM2D_OK, "order by id");
    for (i = 1; i < p.n; i++)
        CHECK(p.id[order[i - 1]] < p.id[order[i]], "sorted at %zu", i);
    free(order);
    particles_free(&p);

    /* the lists go stale on a change of the set, not only of the count */
    {
        struct neighbours nb;
        struct cells c;
        struct domain_params d;
        struct pair_law law;
        struct law_params lp = {0.078, 1.0, 2.0, 4.0, 0};
        memset(&c, 0, sizeof c);
        memset(&d, 0, sizeof d);
        d.xmax = d.ymax = 20;
        d.periodic_x = d.periodic_y = 1;
        materials_resolve_law(&law, &lp);
        mt.law = &law;
        materials_derive(&mt);
        particles_init(&p, 16);
        for (i = 0; i < 100; i++) {
            s = disk(0.2 + 2.0 * (double)(i % 10), 0.2 + 2.0 * (double)(i / 10), 0.5, PARTICLES_ID_NEXT);
            particles_append(&p, &mt, &s);
        }
        neighbours_init(&nb, 0.3, 1);
        CHECK(neighbours_build(&nb, &p, &c, &mt, &d) == DEM2D_OK, "build");
        CHECK(!neighbours_stale(&nb, &p), "fresh lists are not stale");
        v = p.order;
        CHECK(neighbours_build(&nb, &p, &c, &mt, &d) == DEM2D_OK && p.order == v && nb.order == v,
              "a build on sorted particles changes no index");
        particles_kill(&p, 17);
        CHECK(particles_compact(&p, &removed, &n_removed) == DEM2D_OK && n_removed == 1, "one removed");
        free(removed);
        s = disk(p.x[17], p.y[17], 0.5, PARTICLES_ID_NEXT); /* the same count again, on a free spot */
        s.x = 19.9;
        s.y = 19.9;
        particles_append(&p, &mt, &s);
        CHECK(p.n == nb.n, "the count is back to %zu", nb.n);
        CHECK(neighbours_stale(&nb, &p), "a kill and an append with the count unchanged make the lists stale");
        neighbours_free(&nb);
        cells_free(&c);
        particles_free(&p);
    }

    /* contact histories of removed bodies: their energy leaves with them, not as an opened contact */
    {
        struct contacts ct;
        int64_t gone[2] = {7, 3};
        contacts_init(&ct);
        contacts_begin(&ct);
        contacts_put(&ct, 1, 7, 2.0, 4.0);   /* with a removed body: 2^2 / 8 = 0.5 J */
        contacts_put(&ct, -1, 3, 1.0, 2.0);  /* a wall and a removed body: 0.25 J */
        contacts_put(&ct, 1, 2, 3.0, 1.0);   /* both stay: 4.5 J when it opens */
        contacts_end(&ct);
        CHECK_CLOSE(contacts_forget(&ct, gone, 2), 0.75, 1e-15, 0);
        CHECK(contacts_forget(&ct, gone, 2) == 0, "forgotten once");
        contacts_begin(&ct); /* a step that sees no contact: only the one of bodies still here opened */
        CHECK_CLOSE(contacts_end(&ct), 4.5, 1e-15, 0);
        contacts_free(&ct);
    }
    return check_result("test_particles");
}

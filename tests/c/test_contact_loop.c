/** @file test_contact_loop.c
 * The contact pairs' loop on threads (contact_loop.c) against the serial
 * loop it replaced, written out here as the oracle (rows in list order,
 * contacts_get and contacts_put pair by pair), over four steps of disks
 * moved along their velocities (so the history carries over), with and
 * without energies and stiffness sums:
 * - the contact history table after each step is the oracle's slot for slot
 *   (a, b, fs, ks and the sizes of both tables), and the energy of the
 *   contacts that opened is its bits, on any thread count;
 * - frictional grains on one cell grid (coloured bands): the same bits on
 *   1, 2, 3 and 4 threads (and with no workspace), forces and totals equal
 *   to the oracle's to rounding, the counts and the first overlap past the
 *   limit exactly;
 * - grains with hydrate disks 30 times smaller (size classes, frictional
 *   grain-hydrate contacts): one thread is the oracle bit for bit; 2, 3 and 4
 *   threads repeat their own bits and agree with it to rounding. */
#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "dem2d/cells.h"
#include "dem2d/contacts.h"
#include "dem2d/forces.h"
#include "dem2d/neighbours.h"
#include "dem2d/pair.h"

#define N_STEPS 4
#define DT 1e-3
/* the request of each step: the buffers of pe and the stiffness sums come and go */
static const unsigned step_what[N_STEPS] = {FORCES_ENERGY | FORCES_STIFFNESS, 0u, FORCES_ENERGY, FORCES_STIFFNESS};

/* The fields a contact adds to. */
#define N_FIELDS 8
static double *field(struct particles *p, int k)
{
    double *f[N_FIELDS] = {p->fx, p->fy, p->fdx, p->fdy, p->torque, p->pe, p->stiff, p->stiff_rot};
    return f[k];
}
static const char *field_name[N_FIELDS] = {"fx", "fy", "fdx", "fdy", "torque", "pe", "stiff", "stiff_rot"};

/* Does step request `what` define field k? */
static int defined(int k, unsigned what)
{
    return k < 5 || (k == 5 && (what & FORCES_ENERGY)) || (k >= 6 && (what & FORCES_STIFFNESS));
}

static void contact_law(struct pair_law *l, double friction, double damping, int kind)
{
    memset(l, 0, sizeof *l);
    l->kind = kind;
    l->friction = friction;
    l->damping = damping;
    l->cutoff_factor = l->cutoff2 = 1.0;
}

/* Grains (material 0: kn, ks, friction 0.3, normal damping 0.1, radii
 * 0.4-0.6 m) at random places, overlapping, with random velocities and
 * spins; with hydrate, disks of 1/30 the radius (material 1, attracting
 * each other) press against them with a frictional repulsive law. */
static void make_system(struct particles *p, struct materials *mt, const struct domain_params *d, size_t n_grains,
                        size_t n_hydrate, unsigned long seed)
{
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    size_t i, n_mat = n_hydrate ? 2 : 1;
    struct law_params mie = {0.078, 0.8, 3.0, 4.0, 1};
    gsl_rng_set(rng, seed);
    memset(mt, 0, sizeof *mt);
    mt->n = n_mat;
    mt->m = calloc(n_mat, sizeof *mt->m);
    mt->law = calloc(n_mat * n_mat, sizeof *mt->law);
    mt->m[0].density = 2650;
    mt->m[0].kn = 1e5;
    mt->m[0].ks = 5e4;
    mt->m[0].friction = 0.3;
    mt->m[0].normal_damping = 0.1;
    contact_law(&mt->law[0], 0.3, 0.1, PAIR_CONTACT);
    mt->max_overlap = 0.05; /* some pairs beyond it: the first one noted */
    if (n_hydrate) {
        mt->m[1].density = 920;
        mt->m[1].attraction = 1;
        mt->m[1].law = mie;
        mt->m[1].ks = 2e3;
        materials_resolve_law(&mt->law[3], &mie);
        contact_law(&mt->law[1], 0.2, 0.05, PAIR_REPULSIVE);
        mt->law[2] = mt->law[1];
    }
    materials_derive(mt);
    particles_init(p, 16);
    particles_enable(p, PARTICLES_CONTACT);
    for (i = 0; i < n_grains + n_hydrate; i++) {
        struct particle_spec ps;
        int grain = i < n_grains;
        memset(&ps, 0, sizeof ps);
        ps.x = d->xmin + (d->xmax - d->xmin) * gsl_rng_uniform(rng);
        ps.y = d->ymin + (d->ymax - d->ymin) * gsl_rng_uniform(rng);
        ps.radius = (grain ? 0.4 + 0.2 * gsl_rng_uniform(rng) : (0.95 + 0.1 * gsl_rng_uniform(rng)) / 60.0);
        ps.vx = gsl_rng_uniform(rng) - 0.5;
        ps.vy = gsl_rng_uniform(rng) - 0.5;
        ps.omega = 2.0 * gsl_rng_uniform(rng) - 1.0;
        ps.material = grain ? 0 : 1;
        /* a few fixed grains: their pairs with free disks stay in the lists */
        ps.motion = grain && i % 97 == 0 ? MOTION_FIXED : MOTION_FREE;
        ps.group = -1;
        ps.id = PARTICLES_ID_NEXT;
        particles_append(p, mt, &ps);
    }
    gsl_rng_free(rng);
}

/* The serial loop as it was before the threads: the oracle. */
static void reference_pair(struct particles *p, const struct materials *mt, const struct pair_law *law,
                           struct contacts *ct, double dt, unsigned what, size_t i, size_t j, double dx, double dy,
                           double r, struct force_totals *tot)
{
    const struct material *mi = &mt->m[p->material[i]], *mj = &mt->m[p->material[j]];
    double ri = p->radius[i], rj = p->radius[j], overlap = ri + rj - r;
    double ai = ri - 0.5 * overlap, aj = rj - 0.5 * overlap;
    double nx = dx / r, ny = dy / r, tx = -ny, ty = nx;
    double dvx = p->vx[i] - p->vx[j], dvy = p->vy[i] - p->vy[j];
    double vn = dvx * nx + dvy * ny, vt = dvx * tx + dvy * ty - (p->omega[i] * ai + p->omega[j] * aj);
    double kn = materials_contact_kn(law, mi, ri, mj, rj);
    double ks = law->kind == PAIR_CONTACT || law->friction > 0 ? materials_contact_ks(law, mi, mj) : 0.0;
    double c = 0, fsx, fsy;
    struct contact_result res;
    if (law->damping > 0) {
        double mti = p->motion[i] == MOTION_FREE ? p->mass[i] : 0, mtj = p->motion[j] == MOTION_FREE ? p->mass[j] : 0;
        double meff = mti > 0 && mtj > 0 ? mti * mtj / (mti + mtj) : mti + mtj;
        c = 2.0 * law->damping * sqrt(meff * kn);
    }
    if (mt->max_overlap > 0 && overlap > mt->max_overlap * fmin(ri, rj) &&
        (p->motion[i] == MOTION_FREE || p->motion[j] == MOTION_FREE) && tot->bad_i < 0) {
        tot->bad_i = p->id[i];
        tot->bad_j = p->id[j];
        tot->bad_overlap = overlap / fmin(ri, rj);
    }
    pair_contact(overlap, vn, vt, kn, ks, law->friction, c, dt, ks > 0 ? contacts_get(ct, p->id[i], p->id[j]) : 0,
                 &res);
    if (ks > 0 && res.fs != 0)
        CHECK(contacts_put(ct, p->id[i], p->id[j], res.fs, ks) == DEM2D_OK, "reference: put");
    fsx = res.fn * nx + res.fs * tx;
    fsy = res.fn * ny + res.fs * ty;
    p->fx[i] += fsx;
    p->fy[i] += fsy;
    p->fx[j] -= fsx;
    p->fy[j] -= fsy;
    p->fdx[i] += res.fd * nx;
    p->fdy[i] += res.fd * ny;
    p->fdx[j] -= res.fd * nx;
    p->fdy[j] -= res.fd * ny;
    p->torque[i] -= ai * res.fs;
    p->torque[j] -= aj * res.fs;
    p->pe[i] += 0.5 * (res.w_spring + res.w_shear);
    p->pe[j] += 0.5 * (res.w_spring + res.w_shear);
    p->stiff[i] += kn;
    p->stiff[j] += kn;
    p->stiff_rot[i] += ks * ri * ri;
    p->stiff_rot[j] += ks * rj * rj;
    tot->spring += res.w_spring;
    tot->shear += res.w_shear;
    tot->slip += res.slip;
    if (what & FORCES_ENERGY) {
        double fx_ij = fsx + res.fd * nx, fy_ij = fsy + res.fd * ny;
        tot->virial_xx += dx * fx_ij;
        tot->virial_yy += dy * fy_ij;
        tot->virial_xy += dx * fy_ij;
    }
    tot->n_contacts++;
    tot->contact_force += sqrt((res.fn + res.fd) * (res.fn + res.fd) + res.fs * res.fs);
}

static void reference(struct particles *p, const struct neighbours *nb, const struct materials *mt,
                      struct contacts *ct, double dt, unsigned what, struct force_totals *tot)
{
    int b;
    memset(tot, 0, sizeof *tot);
    tot->bad_i = tot->bad_j = -1;
    for (b = 0; b < nb->n_blocks; b++) {
        struct pair_list v;
        size_t i, q;
        neighbours_block(nb, &nb->contact, b, &v);
        for (i = nb->block_row[b]; i < nb->block_row[b + 1]; i++)
            for (q = v.start[i]; q < v.start[i + 1]; q++) {
                size_t j = neighbours_j(nb, v.j[q]), code = neighbours_code(nb, v.j[q]);
                double dx = p->x[i] - p->x[j] - nb->shift_x[code], dy = p->y[i] - p->y[j] - nb->shift_y[code];
                double r2 = dx * dx + dy * dy, sigma = p->radius[i] + p->radius[j];
                if (r2 >= sigma * sigma || r2 == 0)
                    continue;
                tot->n_pairs++;
                reference_pair(p, mt, materials_law(mt, p->material[i], p->material[j]), ct, dt, what, i, j, dx,
                               dy, sqrt(r2), tot);
            }
    }
}

/* What one run of the steps leaves: per step the defined fields, the
 * totals, the table looked up next and the energy of the opened contacts. */
struct record {
    double *f[N_STEPS][N_FIELDS];
    struct force_totals tot[N_STEPS];
    double lost[N_STEPS];
    size_t cap[N_STEPS], cur_cap[N_STEPS], n[N_STEPS];
    int64_t *a[N_STEPS], *b[N_STEPS];
    double *fs[N_STEPS], *ks[N_STEPS];
    int coloured, n_blocks;  /* the list's */
};

static void record_free(struct record *r)
{
    int s, k;
    for (s = 0; s < N_STEPS; s++) {
        for (k = 0; k < N_FIELDS; k++)
            free(r->f[s][k]);
        free(r->a[s]);
        free(r->b[s]);
        free(r->fs[s]);
        free(r->ks[s]);
    }
    memset(r, 0, sizeof *r);
}

static void *copy(const void *src, size_t bytes)
{
    void *d = malloc(bytes ? bytes : 1);
    if (d && bytes)
        memcpy(d, src, bytes);
    return d;
}

/* The steps on `threads` threads (0: forces_compute without workspace;
 * -1: the oracle, contact pairs only). */
static void run_steps(const char *label, int threads, size_t n_grains, size_t n_hydrate, unsigned long seed,
                      const struct domain_params *d, struct record *out)
{
    struct particles p;
    struct materials mt;
    struct cells c;
    struct neighbours nb;
    struct contacts ct;
    struct forces_ws ws;
    int s, k;
    size_t i;
    memset(out, 0, sizeof *out);
    memset(&c, 0, sizeof c);
    make_system(&p, &mt, d, n_grains, n_hydrate, seed);
    neighbours_init(&nb, 0.02, threads > 1 ? threads : 1);
    forces_ws_init(&ws, threads > 1 ? threads : 1);
    contacts_init(&ct);
    CHECK(neighbours_build(&nb, &p, &c, &mt, d) == DEM2D_OK, "%s: list", label);
    out->coloured = nb.coloured;
    out->n_blocks = nb.n_blocks;
    for (s = 0; s < N_STEPS; s++) {
        unsigned what = step_what[s];
        struct contact_table *t;
        CHECK(!neighbours_stale(&nb, &p), "%s: the list holds at step %d", label, s);
        contacts_begin(&ct);
        forces_clear(&p, what);
        if (threads < 0) {
            /* every field cleared: the oracle fills them all */
            forces_clear(&p, FORCES_ENERGY | FORCES_STIFFNESS);
            reference(&p, &nb, &mt, &ct, DT, what, &out->tot[s]);
        } else
            CHECK(forces_compute(&p, &nb, &mt, d, &ct, DT, what, threads ? &ws : NULL, &out->tot[s]) == DEM2D_OK,
                  "%s: forces on %d threads", label, threads);
        out->lost[s] = contacts_end(&ct);
        for (k = 0; k < N_FIELDS; k++)
            out->f[s][k] = defined(k, what) ? copy(field(&p, k), p.n * sizeof(double)) : NULL;
        t = &ct.old;
        out->cap[s] = t->cap;
        out->cur_cap[s] = ct.cur.cap;
        out->n[s] = t->n;
        out->a[s] = copy(t->a, t->cap * sizeof *t->a);
        out->b[s] = copy(t->b, t->cap * sizeof *t->b);
        out->fs[s] = copy(t->fs, t->cap * sizeof *t->fs);
        out->ks[s] = copy(t->ks, t->cap * sizeof *t->ks);
        /* along the velocities (the same motion whatever the forces) */
        for (i = 0; i < p.n; i++)
            if (p.motion[i] == MOTION_FREE) {
                p.x[i] += p.vx[i] * DT;
                p.y[i] += p.vy[i] * DT;
            }
    }
    contacts_free(&ct);
    forces_ws_free(&ws);
    neighbours_free(&nb);
    cells_free(&c);
    particles_free(&p);
    materials_free(&mt);
}

/* The table of step s of x and y: the same slot for slot. */
static int same_table(const struct record *x, const struct record *y, int s)
{
    size_t c = x->cap[s];
    return c == y->cap[s] && x->cur_cap[s] == y->cur_cap[s] && x->n[s] == y->n[s] &&
           !memcmp(x->a[s], y->a[s], c * sizeof *x->a[s]) && !memcmp(x->b[s], y->b[s], c * sizeof *x->b[s]) &&
           !memcmp(x->fs[s], y->fs[s], c * sizeof *x->fs[s]) && !memcmp(x->ks[s], y->ks[s], c * sizeof *x->ks[s]) &&
           !memcmp(&x->lost[s], &y->lost[s], sizeof x->lost[s]);
}

static int same_totals(const struct force_totals *x, const struct force_totals *y)
{
    return !memcmp(&x->spring, &y->spring, sizeof x->spring) && !memcmp(&x->shear, &y->shear, sizeof x->shear) &&
           !memcmp(&x->slip, &y->slip, sizeof x->slip) && !memcmp(&x->mie, &y->mie, sizeof x->mie) &&
           !memcmp(&x->contact_force, &y->contact_force, sizeof x->contact_force) &&
           !memcmp(&x->virial_xx, &y->virial_xx, sizeof x->virial_xx) &&
           !memcmp(&x->virial_yy, &y->virial_yy, sizeof x->virial_yy) &&
           !memcmp(&x->virial_xy, &y->virial_xy, sizeof x->virial_xy) && x->n_pairs == y->n_pairs &&
           x->n_contacts == y->n_contacts && x->bad_i == y->bad_i && x->bad_j == y->bad_j &&
           !memcmp(&x->bad_overlap, &y->bad_overlap, sizeof x->bad_overlap);
}

/* The fields of step s that x and y both define and that `fields` selects
 * (bit k: field k), bit for bit; the number that differ. */
static int fields_differ(const struct record *x, const struct record *y, int s, size_t n, unsigned fields)
{
    int k, differ = 0;
    for (k = 0; k < N_FIELDS; k++)
        if ((fields >> k & 1u) && x->f[s][k] && y->f[s][k])
            differ += memcmp(x->f[s][k], y->f[s][k], n * sizeof(double)) != 0;
    return differ;
}

/* The largest difference of field k at step s over its largest value. */
static double field_error(const struct record *x, const struct record *ref, int s, int k, size_t n)
{
    double big = 0, err = 0;
    size_t i;
    for (i = 0; i < n; i++) {
        big = fmax(big, fabs(ref->f[s][k][i]));
        err = fmax(err, fabs(x->f[s][k][i] - ref->f[s][k][i]));
    }
    return big > 0 ? err / big : err;
}

static void close_totals(const char *label, int s, const struct force_totals *x, const struct force_totals *ref)
{
    CHECK(x->n_pairs == ref->n_pairs && x->n_contacts == ref->n_contacts, "%s, step %d: %ld pairs, %ld contacts (%ld, %ld)",
          label, s, x->n_pairs, x->n_contacts, ref->n_pairs, ref->n_contacts);
    CHECK(x->bad_i == ref->bad_i && x->bad_j == ref->bad_j, "%s, step %d: the first overlap (%lld, %lld), not (%lld, %lld)",
          label, s, (long long)x->bad_i, (long long)x->bad_j, (long long)ref->bad_i, (long long)ref->bad_j);
    CHECK_CLOSE(x->spring, ref->spring, 1e-12, 0);
    CHECK_CLOSE(x->shear, ref->shear, 1e-12, 0);
    CHECK_CLOSE(x->slip, ref->slip, 1e-12, 1e-12 * ref->shear);
    CHECK_CLOSE(x->contact_force, ref->contact_force, 1e-12, 0);
    CHECK_CLOSE(x->virial_xx, ref->virial_xx, 1e-12, fabs(ref->virial_yy));
    CHECK_CLOSE(x->virial_yy, ref->virial_yy, 1e-12, fabs(ref->virial_xx));
    CHECK_CLOSE(x->virial_xy, ref->virial_xy, 1e-12, fabs(ref->virial_xx));
}

/* Frictional grains on one grid: coloured bands. */
static void grains(void)
{
    struct domain_params d = {0, 40.0, 0, 40.0, 1, 1, 0, 0, 0};
    struct record ref, one, other;
    const size_t n = 2000;
    int t, s, k;
    run_steps("grains, oracle", -1, n, 0, 11, &d, &ref);
    run_steps("grains, 1 thread", 1, n, 0, 11, &d, &one);
    CHECK(ref.coloured && ref.n_blocks >= 4, "grains: %d blocks, coloured %d", ref.n_blocks, ref.coloured);
    CHECK(ref.tot[0].n_contacts > (long)n && ref.n[0] > n / 2, "grains: %ld contacts, %zu with history",
          ref.tot[0].n_contacts, ref.n[0]);
    CHECK(ref.tot[0].bad_i >= 0 && ref.tot[1].slip > 0, "grains: an overlap past the limit, and slip");
    for (s = 0; s < N_STEPS; s++) {
        CHECK(same_table(&one, &ref, s), "grains, step %d: the table is not the serial loop's", s);
        close_totals("grains", s, &one.tot[s], &ref.tot[s]);
        for (k = 0; k < N_FIELDS; k++)
            if (one.f[s][k]) {
                double e = field_error(&one, &ref, s, k, n);
                CHECK(e <= 1e-12, "grains, step %d: %s differs from the serial loop's by %.3g", s, field_name[k], e);
            }
    }
    for (t = 0; t <= 4; t++) {
        char label[64];
        if (t == 1)
            continue;
        snprintf(label, sizeof label, "grains, %d threads", t);
        run_steps(label, t, n, 0, 11, &d, &other);
        for (s = 0; s < N_STEPS; s++) {
            CHECK(same_table(&other, &ref, s), "%s, step %d: the table is not the serial loop's", label, s);
            CHECK(same_totals(&other.tot[s], &one.tot[s]), "%s, step %d: totals differ from one thread's", label, s);
            CHECK(fields_differ(&other, &one, s, n, 0xffu) == 0, "%s, step %d: forces differ from one thread's",
                  label, s);
        }
        record_free(&other);
    }
    printf("grains: %zu disks, %ld contacts, %zu in the table, slip %.3g J\n", n, ref.tot[0].n_contacts, ref.n[0],
           ref.tot[1].slip);
    record_free(&ref);
    record_free(&one);
}

/* Grains with hydrate: size classes. */
static void hydrate(void)
{
    struct domain_params d = {0, 12.0, 0, 12.0, 1, 1, 0, 0, 0};
    struct record ref, one, other, again;
    const size_t n_g = 100, n_h = 6000, n = n_g + n_h;
    /* only the contacts fill these: fdx, fdy, torque, stiff_rot */
    const unsigned contact_only = 1u << 2 | 1u << 3 | 1u << 4 | 1u << 7;
    int t, s, k;
    run_steps("hydrate, oracle", -1, n_g, n_h, 12, &d, &ref);
    run_steps("hydrate, 1 thread", 1, n_g, n_h, 12, &d, &one);
    CHECK(ref.tot[0].n_contacts > 1000 && ref.n[0] > 1000, "hydrate: %ld contacts, %zu with history",
          ref.tot[0].n_contacts, ref.n[0]);
    for (s = 0; s < N_STEPS; s++) {
        CHECK(same_table(&one, &ref, s), "hydrate, step %d: the table is not the serial loop's", s);
        CHECK(fields_differ(&one, &ref, s, n, contact_only) == 0, "hydrate, step %d: one thread is not the serial loop",
              s);
        CHECK(one.tot[s].n_contacts == ref.tot[s].n_contacts && one.tot[s].shear == ref.tot[s].shear &&
                  one.tot[s].slip == ref.tot[s].slip && one.tot[s].contact_force == ref.tot[s].contact_force,
              "hydrate, step %d: one thread's contact totals are not the serial loop's", s);
    }
    for (t = 2; t <= 4; t++) {
        char label[64];
        snprintf(label, sizeof label, "hydrate, %d threads", t);
        run_steps(label, t, n_g, n_h, 12, &d, &other);
        run_steps(label, t, n_g, n_h, 12, &d, &again);
        CHECK(!other.coloured && other.n_blocks == t, "%s: %d blocks, coloured %d", label, other.n_blocks,
              other.coloured);
        for (s = 0; s < N_STEPS; s++) {
            CHECK(same_table(&other, &ref, s), "%s, step %d: the table is not the serial loop's", label, s);
            CHECK(same_table(&again, &other, s) && same_totals(&again.tot[s], &other.tot[s]) &&
                      fields_differ(&again, &other, s, n, 0xffu) == 0,
                  "%s, step %d: a second run gives other bits", label, s);
            close_totals(label, s, &other.tot[s], &one.tot[s]);
            CHECK_CLOSE(other.tot[s].mie, one.tot[s].mie, 1e-12, 0);
            for (k = 0; k < N_FIELDS; k++)
                if (other.f[s][k]) {
                    double e = field_error(&other, &one, s, k, n);
                    CHECK(e <= 1e-12, "%s, step %d: %s differs from one thread's by %.3g", label, s, field_name[k], e);
                }
        }
        record_free(&other);
        record_free(&again);
    }
    printf("hydrate: %zu grains, %zu hydrate disks, %ld contacts, %zu in the table\n", n_g, n_h,
           ref.tot[0].n_contacts, ref.n[0]);
    record_free(&ref);
    record_free(&one);
}

int main(void)
{
    grains();
    hydrate();
    return check_result("contact_loop");
}

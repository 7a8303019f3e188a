/** @file contact_loop.c
 * The loop over the pairs under a contact law (nb->contact): the linear
 * frictional contact of docs/model.md §4 (pair_contact, pair.h) between two
 * disks, its normal force kn * overlap and damping -c vn along the normal n
 * from j to i, its shear force fs along t = (-n_y, n_x) from last step's
 * (contact history, contacts.h), torque -a fs about each centre with the
 * lever arm a to the middle of the overlap (PFC); units N, N m, J. On
 * threads, with the history table only read on them:
 *
 * - Each pair with a shear stiffness looks up last step's shear force
 *   (contacts_lookup, read-only) and writes a record of the slot it found
 *   and of the shear force and stiffness to keep, in its run's part of an
 *   array as long as the list (the part from the run's first pair on).
 *   After the pairs, one thread goes through the records in list order,
 *   marks the slots looked up and puts the forces into this step's table:
 *   the calls, their order and so the table, slot for slot, are those of
 *   the serial loop (contacts_get, contacts_put pair by pair), on any
 *   thread count: checkpoints hold the same table.
 * - Coloured bands (struct neighbours) add straight into the particles'
 *   arrays, the even bands at once, then the odd ones, as the Mie pairs
 *   do: each particle's sum has one order on any thread count, and each
 *   band's totals are summed on their own and then in band order. One
 *   thread takes the bands in that order too, so its last bits differ from
 *   a loop in list order (before the threads, this loop).
 * - Size classes: the contact pairs sit in few rows, the grains' (in the
 *   mix of bench/lammps_compare.py --mix all of them in the last of the Mie
 *   loop's blocks), so the rows are split afresh into runs of about the
 *   same number of contact pairs, one per thread. Thread 0 adds into the
 *   particles' arrays; thread t > 0 touches few particles (the grains and
 *   the disks at their surface), so it lists the ones it touched and keeps
 *   one row of sums for each (its eight fields in one cache line: 2 rows a
 *   pair at most, not a buffer the size of the system per field), added
 *   into the particles' arrays afterwards in thread order. The same thread
 *   count gives the same bits.
 * - One thread on a list that is not coloured (or few pairs in size
 *   classes): the serial loop, the history read and written pair by pair,
 *   the totals added as it goes.
 */
#include "forces_internal.h"

#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <omp.h>

#include "dem2d/pair.h"
#include "dem2d/util.h"

/* Fewer contact pairs than this run on one thread (coloured bands: the
 * same bits either way; size classes: a choice made from the list alone,
 * so the same thread count still gives the same bits). */
#define CONTACT_LOOP_MIN_PAIRS 256

/* The fields a contact adds to, in the order of the buffers. */
enum { F_FX, F_FY, F_FDX, F_FDY, F_TORQUE, F_PE, F_STIFF, F_STIFF_ROT, N_FIELDS };

/* What a contact with a shear stiffness does to the history: the slot of
 * last step's table it looked up, and the shear force and stiffness to
 * put into this step's (the put skipped when the force is 0). */
struct contact_record {
    int64_t a, b;  /* the ids of its disks, i then j */
    size_t slot;   /* CONTACTS_NO_SLOT: no history */
    double fs, ks;
};

/* A run of pairs touches at most two particles a pair: the threads' sums
 * and their lists of particles take, for the run from pair k of the list
 * on, the room from 2 k on. */
struct contact_ws {
    size_t pair_cap;             /* pairs of the list the arrays below have room for */
    struct contact_record *rec;  /* pair_cap, a run's records from its first pair on */
    uint32_t *touched;           /* 2 pair_cap: the particles each thread's sums are for */
    double *sums;                /* 2 pair_cap x N_FIELDS: their sums, a particle's N_FIELDS in one cache line */
    size_t n_cap;                /* particles slot_of has room for, on each of slot_threads threads */
    int slot_threads;
    uint32_t *slot_of;           /* slot_threads x n_cap, thread t's from (t - 1) n_cap on: 1 + the
                                    particle's place in the thread's list, 0 if not on it; all 0
                                    between calls */
};

/* Where a run of pairs adds its forces: the particles' arrays (f), or a
 * thread's sums, one row of N_FIELDS for each particle it touched. */
struct sink {
    double *f[N_FIELDS];  /* pe, stiff and stiff_rot may be NULL: not kept */
    uint32_t *slot_of;    /* NULL for the particles' arrays */
    uint32_t *touched;
    double *sums;
    size_t n_touched;
};

/* How a run of pairs meets the history: contacts_get and contacts_put as
 * it goes (rec NULL: one thread, in list order), or look-ups only, with
 * records to put afterwards. */
struct history {
    struct contacts *ct;
    struct contact_record *rec;
    size_t n_rec;
};

/* Does this step fill field k? The forces, always; the rest when asked for
 * (pe, stiff) and when the particles have it (stiff_rot). */
static int wanted(int k, unsigned what, const struct particles *p)
{
    return k <= F_TORQUE || (k == F_PE && (what & FORCES_ENERGY)) || (k == F_STIFF && (what & FORCES_STIFFNESS)) ||
           (k == F_STIFF_ROT && (what & FORCES_STIFFNESS) && p->stiff_rot);
}

/* Add one pair's share v (a value per field) to particle i's row of a
 * thread's sums, which its first touch starts. */
static inline void sink_row_add(struct sink *s, size_t i, const double *v)
{
    double *row;
    uint32_t at = s->slot_of[i];
    int k;
    if (!at) {
        s->touched[s->n_touched] = (uint32_t)i;
        at = s->slot_of[i] = (uint32_t)++s->n_touched;
        memset(s->sums + (size_t)(at - 1) * N_FIELDS, 0, N_FIELDS * sizeof *s->sums);
    }
    row = s->sums + (size_t)(at - 1) * N_FIELDS;
    for (k = 0; k < N_FIELDS; k++)
        row[k] += v[k];
}

/* One pair's shares vi, vj (a value per field) into i's and j's rows: a
 * thread's sums, or the particles' arrays, field by field, i then j (a
 * field the arrays do not keep, NULL, is left out). */
static inline void sink_pair_add(struct sink *s, size_t i, size_t j, const double *vi, const double *vj)
{
    int k;
    if (s->slot_of) {
        sink_row_add(s, i, vi);
        sink_row_add(s, j, vj);
        return;
    }
    for (k = 0; k < N_FIELDS; k++)
        if (s->f[k]) {
            s->f[k][i] += vi[k];
            s->f[k][j] += vj[k];
        }
}

/* A frictional (or spring-only) contact between disks i and j, the latter
 * shifted by the periodic image (dx, dy = x_i - x_j). */
static inline int contact_pair(const struct particles *p, const struct materials *mt, const struct pair_law *law,
                               struct history *h, double dt, unsigned what, size_t i, size_t j, double dx, double dy,
                               double r, struct sink *s, struct force_totals *tot)
{
    const struct material *mi = &mt->m[p->material[i]], *mj = &mt->m[p->material[j]];
    double ri = p->radius[i], rj = p->radius[j], overlap = ri + rj - r;
    /* lever arms to the contact point, the middle of the overlap (PFC) */
    double ai = ri - 0.5 * overlap, aj = rj - 0.5 * overlap;
    double nx = dx / r, ny = dy / r, tx = -ny, ty = nx;
    double dvx = p->vx[i] - p->vx[j], dvy = p->vy[i] - p->vy[j];
    double vn = dvx * nx + dvy * ny, vt = dvx * tx + dvy * ty - (p->omega[i] * ai + p->omega[j] * aj);
    /* the pair's own kn, ks where [pair.A.B] gives them, else the disks' in series */
    double kn = materials_contact_kn(law, mi, ri, mj, rj);
    double ks = law->kind == PAIR_CONTACT || law->friction > 0 ? materials_contact_ks(law, mi, mj) : 0.0;
    double c = 0, fsx, fsy, fs_old = 0, e_bind = 0;
    size_t slot = CONTACTS_NO_SLOT;
    struct contact_result res;
    if (law->damping > 0) {
        double mti = p->motion[i] == MOTION_FREE ? p->mass[i] : 0, mtj = p->motion[j] == MOTION_FREE ? p->mass[j] : 0;
        double meff = mti > 0 && mtj > 0 ? mti * mtj / (mti + mtj) : mti + mtj;
        c = 2.0 * law->damping * sqrt(meff * kn);
    }
    if (mt->max_overlap > 0 && overlap > mt->max_overlap * fmin(ri, rj))
        note_overlap(tot, p, i, j, overlap, fmin(ri, rj));
    if (ks > 0)
        fs_old = h->rec ? contacts_lookup(h->ct, p->id[i], p->id[j], &slot) : contacts_get(h->ct, p->id[i], p->id[j]);
    pair_contact(overlap, vn, vt, kn, ks, law->friction, c, dt, fs_old, &res);
    if (ks > 0 && h->rec) {
        struct contact_record *q = &h->rec[h->n_rec++];
        q->a = p->id[i];
        q->b = p->id[j];
        q->slot = slot;
        q->fs = res.fs;
        q->ks = ks;
    } else if (ks > 0 && res.fs != 0 && contacts_put(h->ct, p->id[i], p->id[j], res.fs, ks) != DEM2D_OK)
        return DEM2D_ERUN;
    fsx = res.fn * nx + res.fs * tx;
    fsy = res.fn * ny + res.fs * ty;
    if (law->adhesion > 0) {
        /* the adhesion's binding at contact, where its tail ends (pair_adhesion) */
        double ell;
        e_bind = -materials_adhesion_energy(law, ri, rj, ri + rj, &ell);
    }
    {
        /* what i gains, j loses (a - b and a + (-b) are the same double) */
        double w = 0.5 * (res.w_spring + res.w_shear + e_bind);
        double vi[N_FIELDS], vj[N_FIELDS];
        vi[F_FX] = fsx;
        vi[F_FY] = fsy;
        vi[F_FDX] = res.fd * nx;
        vi[F_FDY] = res.fd * ny;
        vi[F_TORQUE] = -(ai * res.fs);
        vi[F_PE] = w;
        vi[F_STIFF] = kn;
        vi[F_STIFF_ROT] = ks * ri * ri;
        vj[F_FX] = -fsx;
        vj[F_FY] = -fsy;
        vj[F_FDX] = -vi[F_FDX];
        vj[F_FDY] = -vi[F_FDY];
        vj[F_TORQUE] = -(aj * res.fs);
        vj[F_PE] = w;
        vj[F_STIFF] = kn;
        vj[F_STIFF_ROT] = ks * rj * rj;
        sink_pair_add(s, i, j, vi, vj);
    }
    tot->spring += res.w_spring;
    tot->shear += res.w_shear;
    tot->slip += res.slip;
    tot->mie += e_bind;
    if (what & FORCES_ENERGY) {
        /* the pair virial r_ij,a F_ij,b with the whole force on i: normal, damping and shear */
        double fx_ij = fsx + res.fd * nx, fy_ij = fsy + res.fd * ny;
        tot->virial_xx += dx * fx_ij;
        tot->virial_yy += dy * fy_ij;
        tot->virial_xy += dx * fy_ij;
    }
    tot->n_contacts++;
    tot->contact_force += sqrt((res.fn + res.fd) * (res.fn + res.fd) + res.fs * res.fs);
    return DEM2D_OK;
}

/* The adhesion tail of a repulsive law between disks i and j that do not
 * overlap (sigma <= r < (1 + adhesion_range) sigma; docs/model.md §5): a
 * central attraction with no history, no damping and no shear, its energy
 * booked with the Mie pairs' (tot->mie) as the attraction it is. */
static inline void adhesion_pair(const struct particles *p, const struct pair_law *law, unsigned what, size_t i,
                                 size_t j, double dx, double dy, double r, struct sink *s, struct force_totals *tot)
{
    double ri = p->radius[i], rj = p->radius[j], sigma = ri + rj, ell, e, fn, w, k, fx, fy;
    e = materials_adhesion_energy(law, ri, rj, sigma, &ell);
    pair_adhesion(r - sigma, ell, e, &fn, &w, &k);
    fx = fn * dx / r;
    fy = fn * dy / r;
    {
        double vi[N_FIELDS] = {0}, vj[N_FIELDS] = {0};
        vi[F_FX] = fx;
        vi[F_FY] = fy;
        vi[F_PE] = vj[F_PE] = 0.5 * w;
        vi[F_STIFF] = vj[F_STIFF] = k;
        vj[F_FX] = -fx;
        vj[F_FY] = -fy;
        sink_pair_add(s, i, j, vi, vj);
    }
    tot->mie += w;
    if (what & FORCES_ENERGY) {
        tot->virial_xx += dx * fx;
        tot->virial_yy += dy * fy;
        tot->virial_xy += dx * fy;
    }
}

/* The first row k in [i, i1) with contact pairs, i1 if none (rows i to
 * k - 1 hold none: start[k] = start[i] < start[k + 1]). A galloping search:
 * a few probes over a long run of empty rows (in size classes, the many
 * small disks' rows), one where there is none. */
static size_t next_row(const size_t *start, size_t i, size_t i1)
{
    size_t s, lo = i, hi, step = 1;
    if (i >= i1)
        return i1;
    s = start[i];
    if (start[i + 1] > s)
        return i;
    /* row lo is empty; find a row hi beyond it with pairs, or i1 */
    for (;;) {
        hi = i + step;
        if (hi >= i1) {
            hi = i1;
            break;
        }
        if (start[hi + 1] > s)
            break;
        lo = hi;
        step *= 2;
    }
    while (hi - lo > 1) {
        size_t mid = lo + (hi - lo) / 2;
        if (start[mid + 1] > s)
            hi = mid;
        else
            lo = mid;
    }
    return hi;
}

/* The contact pairs of rows [i0, i1) of block b (rows of that block),
 * their totals added to *tot through a copy of it on this thread's stack
 * (the threads' totals lie side by side: adding to them pair by pair would
 * pass cache lines from thread to thread). */
static int contact_rows(const struct particles *p, const struct neighbours *nb, const struct materials *mt,
                        struct history *h, double dt, unsigned what, int b, size_t i0, size_t i1, struct sink *s,
                        struct force_totals *tot)
{
    struct pair_list v;
    struct force_totals acc = *tot;
    size_t i;
    int rc = DEM2D_OK;
    neighbours_block(nb, &nb->contact, b, &v);
    for (i = next_row(v.start, i0, i1); i < i1 && rc == DEM2D_OK; i = next_row(v.start, i + 1, i1)) {
        size_t q;
        for (q = v.start[i]; q < v.start[i + 1] && rc == DEM2D_OK; q++) {
            size_t j = neighbours_j(nb, v.j[q]), code = neighbours_code(nb, v.j[q]);
            double dx = p->x[i] - p->x[j] - nb->shift_x[code], dy = p->y[i] - p->y[j] - nb->shift_y[code];
            double r2 = dx * dx + dy * dy, sigma = p->radius[i] + p->radius[j];
            if (r2 == 0)
                continue;
            if (r2 >= sigma * sigma) {
                /* only an adhesive repulsive law acts beyond contact */
                const struct pair_law *law = mt->adhesive ? materials_law(mt, p->material[i], p->material[j]) : NULL;
                if (law && law->adhesion > 0 && r2 < law->cutoff2 * sigma * sigma) {
                    acc.n_pairs++;
                    adhesion_pair(p, law, what, i, j, dx, dy, sqrt(r2), s, &acc);
                }
                continue;
            }
            acc.n_pairs++;
            rc = contact_pair(p, mt, materials_law(mt, p->material[i], p->material[j]), h, dt, what, i, j, dx, dy,
                              sqrt(r2), s, &acc);
        }
    }
    *tot = acc;
    return rc;
}

/* The contact pairs of rows [i0, i1), across the blocks that hold them. */
static int contact_span(const struct particles *p, const struct neighbours *nb, const struct materials *mt,
                        struct history *h, double dt, unsigned what, size_t i0, size_t i1, struct sink *s,
                        struct force_totals *tot)
{
    int b;
    for (b = 0; b < nb->n_blocks; b++) {
        size_t lo = i0 > nb->block_row[b] ? i0 : nb->block_row[b];
        size_t hi = i1 < nb->block_row[b + 1] ? i1 : nb->block_row[b + 1];
        if (lo < hi && contact_rows(p, nb, mt, h, dt, what, b, lo, hi, s, tot) != DEM2D_OK)
            return DEM2D_ERUN;
    }
    return DEM2D_OK;
}

/* The number of contact pairs in the rows before row i (0 <= i <= n), the
 * blocks taken in their order: the place of row i's first pair in the
 * list read as one. */
static size_t pairs_before(const struct neighbours *nb, size_t i)
{
    struct pair_list v;
    size_t off = 0;
    int b = 0;
    for (; b + 1 < nb->n_blocks && nb->block_row[b + 1] <= i; b++) {
        neighbours_block(nb, &nb->contact, b, &v);
        off += v.n_pairs;
    }
    neighbours_block(nb, &nb->contact, b, &v);
    return off + (v.start[i] - v.start[nb->block_row[b]]);
}

/* The records of the runs [0, k) into the table, run by run (in list
 * order): each run's records from rec + off[r], count[r] of them. */
static int put_records(struct contacts *ct, const struct contact_record *rec, const size_t *off, const size_t *count,
                       int k)
{
    int r;
    for (r = 0; r < k; r++) {
        const struct contact_record *q = rec + off[r], *e = q + count[r];
        for (; q < e; q++) {
            if (q + 16 < e)
                contacts_prefetch_put(ct, q[16].a, q[16].b);
            contacts_mark(ct, q->slot);
            if (q->fs != 0 && contacts_put(ct, q->a, q->b, q->fs, q->ks) != DEM2D_OK)
                return DEM2D_ERUN;
        }
    }
    return DEM2D_OK;
}

/* Room for the records of n_pairs pairs, and with sums (T > 1 threads
 * on n particles) for the threads' sums and lists. */
static int reserve(struct contact_ws *c, size_t n_pairs, int sums, int T, size_t n)
{
    if (n_pairs > c->pair_cap) {
        free(c->rec);
        free(c->touched);
        free(c->sums);
        c->touched = NULL;
        c->sums = NULL;
        c->pair_cap = 0;
        if (!(c->rec = util_calloc(n_pairs, sizeof *c->rec)))
            return DEM2D_ERUN;
        c->pair_cap = n_pairs;
    }
    if (!sums)
        return DEM2D_OK;
    if ((!c->touched && !(c->touched = util_calloc(2 * c->pair_cap, sizeof *c->touched))) ||
        (!c->sums && !(c->sums = util_calloc(2 * c->pair_cap * N_FIELDS, sizeof *c->sums))))
        return DEM2D_ERUN;
    if (n > c->n_cap || T - 1 > c->slot_threads) {
        free(c->slot_of);
        c->n_cap = 0;
        c->slot_threads = 0;
        /* zeroed, and kept so */
        if (!(c->slot_of = util_calloc((size_t)(T - 1) * n, sizeof *c->slot_of)))
            return DEM2D_ERUN;
        c->n_cap = n;
        c->slot_threads = T - 1;
    }
    return DEM2D_OK;
}

static struct contact_ws *workspace(struct forces_ws *ws)
{
    if (!ws->contact)
        ws->contact = util_calloc(1, sizeof *ws->contact);
    return ws->contact;
}

void contact_loop_free(struct forces_ws *ws)
{
    if (!ws->contact)
        return;
    free(ws->contact->rec);
    free(ws->contact->touched);
    free(ws->contact->sums);
    free(ws->contact->slot_of);
    free(ws->contact);
    ws->contact = NULL;
}

/* The particles' own arrays as a sink: pe, stiff and stiff_rot as the
 * serial loop always wrote them (what a step does not ask for has no
 * meaning, forces.h). */
static struct sink own_arrays(struct particles *p)
{
    struct sink s;
    memset(&s, 0, sizeof s);
    s.f[F_FX] = p->fx;
    s.f[F_FY] = p->fy;
    s.f[F_FDX] = p->fdx;
    s.f[F_FDY] = p->fdy;
    s.f[F_TORQUE] = p->torque;
    s.f[F_PE] = p->pe;
    s.f[F_STIFF] = p->stiff;
    s.f[F_STIFF_ROT] = p->stiff_rot;
    return s;
}

/* Coloured bands: the even bands on the T threads, whichever thread takes
 * which, then the odd ones. */
static int bands(struct particles *p, const struct neighbours *nb, const struct materials *mt, struct contacts *ct,
                 double dt, unsigned what, int T, struct contact_record *rec, struct force_totals *tot)
{
    struct force_totals part[NEIGHBOURS_MAX_BLOCKS];
    size_t off[NEIGHBOURS_MAX_BLOCKS], count[NEIGHBOURS_MAX_BLOCKS];
    int B = nb->n_blocks, b;
    forces_parts_clear(part, B);
    for (b = 0, off[0] = 0; b < B; b++) {
        struct pair_list v;
        neighbours_block(nb, &nb->contact, b, &v);
        if (b + 1 < B)
            off[b + 1] = off[b] + v.n_pairs;
    }
#pragma omp parallel num_threads(T) if (T > 1)
    {
        struct sink s = own_arrays(p);
        int colour, c;
        for (colour = 0; colour < 2; colour++) {
#pragma omp for schedule(dynamic, 1)
            for (c = colour; c < B; c += 2) {
                struct history h;
                h.ct = ct;
                h.rec = rec + off[c];
                h.n_rec = 0;
                /* no failure: the look-ups allocate nothing */
                (void)contact_rows(p, nb, mt, &h, dt, what, c, nb->block_row[c], nb->block_row[c + 1], &s, &part[c]);
                count[c] = h.n_rec;
            }
        }
    }
    forces_parts_add(tot, part, B);
    return put_records(ct, rec, off, count, B);
}

/* Size classes on T > 1 threads: runs of rows with about the same number
 * of contact pairs, thread t's the t-th; thread 0 adds into the particles'
 * arrays, thread t > 0 into its rows of sums. */
static int runs(struct particles *p, const struct neighbours *nb, const struct materials *mt, struct contacts *ct,
                double dt, unsigned what, int T, struct contact_ws *c, struct force_totals *tot)
{
    struct force_totals part[NEIGHBOURS_MAX_BLOCKS];
    size_t rows[NEIGHBOURS_MAX_BLOCKS + 1], off[NEIGHBOURS_MAX_BLOCKS], count[NEIGHBOURS_MAX_BLOCKS];
    size_t n_touched[NEIGHBOURS_MAX_BLOCKS];
    size_t n = p->n, total = nb->contact.n_pairs;
    int t;
    rows[0] = 0;
    for (t = 1; t < T; t++) {
        size_t target = total / (size_t)T * (size_t)t, lo = rows[t - 1], hi = n;
        while (lo < hi) {
            size_t mid = lo + (hi - lo) / 2;
            if (pairs_before(nb, mid) < target)
                lo = mid + 1;
            else
                hi = mid;
        }
        rows[t] = lo;
    }
    rows[T] = n;
    for (t = 0; t < T; t++)
        off[t] = pairs_before(nb, rows[t]);
    forces_parts_clear(part, T);
#pragma omp parallel num_threads(T)
    {
        int me, k, u;
        struct sink own = own_arrays(p);
        /* part me on any thread: each part has its own sums (part 0: the
         * particles' arrays), so a runtime that gives fewer threads than asked
         * (OMP_THREAD_LIMIT, OMP_DYNAMIC) skips none and changes no bit */
        for (me = omp_get_thread_num(); me < T; me += omp_get_num_threads()) {
            struct sink s = own_arrays(p);
            struct history h;
            if (me) {
                s.slot_of = c->slot_of + (size_t)(me - 1) * c->n_cap;
                s.touched = c->touched + 2 * off[me];
                s.sums = c->sums + 2 * off[me] * N_FIELDS;
            }
            h.ct = ct;
            h.rec = c->rec + off[me];
            h.n_rec = 0;
            (void)contact_span(p, nb, mt, &h, dt, what, rows[me], rows[me + 1], &s, &part[me]);
            count[me] = h.n_rec;
            n_touched[me] = s.n_touched;
        }
#pragma omp barrier
        /* the sums into the particles' arrays, in thread order (each
         * particle's sum: thread 0's part, then 1's, 2's, ...), those of the
         * fields this step fills; the thread's slots zeroed again */
        for (u = 1; u < T; u++) {
            size_t q, m = n_touched[u];
            const uint32_t *list = c->touched + 2 * off[u];
            const double *sums = c->sums + 2 * off[u] * N_FIELDS;
            uint32_t *slot_of = c->slot_of + (size_t)(u - 1) * c->n_cap;
#pragma omp for schedule(static)
            for (q = 0; q < m; q++) {
                size_t i = list[q];
                for (k = 0; k < N_FIELDS; k++)
                    if (wanted(k, what, p))
                        own.f[k][i] += sums[q * N_FIELDS + (size_t)k];
                slot_of[i] = 0;
            }
        }
    }
    forces_parts_add(tot, part, T);
    return put_records(ct, c->rec, off, count, T);
}

int contact_loop_compute(struct particles *p, const struct neighbours *nb, const struct materials *mt,
                         struct contacts *ct, double dt, unsigned what, struct forces_ws *ws, struct force_totals *tot)
{
    size_t total = nb->contact.n_pairs;
    int T = ws ? ws->n_threads : 1;
    T = T > NEIGHBOURS_MAX_BLOCKS ? NEIGHBOURS_MAX_BLOCKS : T < 1 ? 1 : T;
    if (total == 0)
        return DEM2D_OK;
    assert(p->fdx && p->fdy && p->torque);
    if (nb->coloured) {
        /* on one thread too: the bands' order, which any other count repeats */
        struct contact_ws local, *c = ws ? workspace(ws) : &local;
        int rc;
        if (!ws)
            memset(&local, 0, sizeof local);
        rc = c && reserve(c, total, 0, T, p->n) == DEM2D_OK
                 ? bands(p, nb, mt, ct, dt, what, total < CONTACT_LOOP_MIN_PAIRS ? 1 : T, c->rec, tot)
                 : DEM2D_ERUN;
        if (!ws)
            free(local.rec);
        return rc;
    }
    /* size classes (a list in blocks that are not bands); a list in one piece stays on one thread: a
     * system on one cell grid then gives the same bits on any thread count */
    if (nb->n_blocks > 1 && T > 1 && total >= CONTACT_LOOP_MIN_PAIRS) {
        struct contact_ws *c = workspace(ws);
        if (!c || reserve(c, total, 1, T, p->n) != DEM2D_OK)
            return DEM2D_ERUN;
        return runs(p, nb, mt, ct, dt, what, T, c, tot);
    }
    {
        /* the serial loop */
        struct sink s = own_arrays(p);
        struct history h;
        h.ct = ct;
        h.rec = NULL;
        h.n_rec = 0;
        return contact_span(p, nb, mt, &h, dt, what, 0, p->n, &s, tot);
    }
}

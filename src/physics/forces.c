/** @file forces.c
 * The loop over the lists' pairs: the Mie law with its overlap spring
 * (docs/model.md §2) by the run's kernel set (kernels.h) and the linear
 * frictional contact (docs/model.md §4, its loop in contact_loop.c), chosen per
 * material pair; and the rigid, non-attracting edges of the domain:
 * F = wall_stiffness * overlap along the edge normal, energy
 * wall_stiffness * overlap^2 / 2 (spring energy).
 * With the energies, the pair virial sum_pairs r_ij,a F_ij,b of the
 * pressure tensor (docs/model.md, "Pressure tensor"); the edges add
 * nothing to it, their stress is the walls'. */
#include "dem2d/forces.h"

#include <assert.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <omp.h>

#include "dem2d/kernels.h"
#include "forces_internal.h"

int forces_ws_init(struct forces_ws *ws, int threads)
{
    memset(ws, 0, sizeof *ws);
    ws->n_threads = threads > 0 ? threads : omp_get_max_threads();
    if (ws->n_threads < 1)
        ws->n_threads = 1;
    return DEM2D_OK;
}

void forces_ws_free(struct forces_ws *ws)
{
    int k;
    for (k = 0; k < 6; k++)
        free(ws->buf[k]);
    contact_loop_free(ws);
    memset(ws, 0, sizeof *ws);
}

/* The other threads' buffers of the fields this step fills (a fluid's
 * force-only steps need two of the six: at a million disks 16 MB, not 48). */
static int ws_reserve(struct forces_ws *ws, size_t n, unsigned what)
{
    int k;
    if (ws->n_threads <= 1)
        return DEM2D_OK;
    if (n > ws->cap) {
        for (k = 0; k < 6; k++) {
            free(ws->buf[k]);
            ws->buf[k] = NULL;
        }
        ws->cap = n;
    }
    for (k = 0; k < 6; k++) {
        int need = k < 2 || (k < 4 && (what & FORCES_ATTRACTIVE)) || (k == 4 && (what & FORCES_ENERGY)) ||
                   (k == 5 && (what & FORCES_STIFFNESS));
        if (need && !ws->buf[k] && !(ws->buf[k] = util_calloc((size_t)(ws->n_threads - 1) * ws->cap, sizeof(double))))
            return DEM2D_ERUN;
    }
    return DEM2D_OK;
}

void forces_clear(struct particles *p, unsigned what)
{
    size_t n = p->n;
    memset(p->fx, 0, n * sizeof *p->fx);
    memset(p->fy, 0, n * sizeof *p->fy);
    if (p->optional & PARTICLES_CONTACT) {
        memset(p->fdx, 0, n * sizeof *p->fdx);
        memset(p->fdy, 0, n * sizeof *p->fdy);
        memset(p->torque, 0, n * sizeof *p->torque);
    }
    /* the rest only when asked for: what is not asked for has no meaning */
    if ((what & FORCES_ATTRACTIVE) && (p->optional & PARTICLES_ATTRACTIVE)) {
        memset(p->fxa, 0, n * sizeof *p->fxa);
        memset(p->fya, 0, n * sizeof *p->fya);
    }
    if (what & FORCES_ENERGY)
        memset(p->pe, 0, n * sizeof *p->pe);
    if (what & FORCES_STIFFNESS) {
        memset(p->stiff, 0, n * sizeof *p->stiff);
        if (p->optional & PARTICLES_CONTACT)
            memset(p->stiff_rot, 0, n * sizeof *p->stiff_rot);
    }
}

static void edge_walls(struct particles *p, const struct domain_params *dom, struct force_totals *tot)
{
    size_t i;
    double k = dom->wall_stiffness;
    for (i = 0; i < p->n; i++) {
        double d[4];
        int e;
        if (p->motion[i] == MOTION_FIXED)
            continue;
        forces_edge_overlaps(dom, p->x[i], p->y[i], p->radius[i], d);
        for (e = 0; e < 4; e++) {
            double f, w;
            if (d[e] <= 0)
                continue;
            f = k * d[e];
            w = 0.5 * k * d[e] * d[e];
            if (e < 2)
                p->fx[i] += e == 0 ? f : -f;
            else
                p->fy[i] += e == 2 ? f : -f;
            p->pe[i] += w;
            p->stiff[i] += k;
            tot->spring += w;
        }
    }
}

/* The common radius of the disks, or 0 when they differ (or there are none):
 * a monodisperse system lets the kernel skip reading the radii. */
static double uniform_radius(const struct particles *p, int threads)
{
    size_t i;
    int same = 1;
    if (p->n == 0)
        return 0.0;
#pragma omp parallel for num_threads(threads) schedule(static) reduction(& : same) if (p->n > 10000)
    for (i = 1; i < p->n; i++)
        same &= p->radius[i] == p->radius[0];
    return same ? p->radius[0] : 0.0;
}

/* Rows [i0, i1) of list l (the Mie list or one of its blocks), by the
 * kernel set the list was built for (nb->kernels: its windows have that
 * set's width, kernels.h). */
static void mie_dispatch(const struct particles *p, const struct neighbours *nb, const struct pair_list *l,
                         const struct materials *mt, unsigned what, double uniform,
                         size_t i0, size_t i1, double *fx, double *fy, double *fxa, double *fya, double *pe,
                         double *stiff, struct force_totals *tot)
{
    struct mie_args a;
    a.p = p;
    a.nb = nb;
    a.l = l;
    a.mt = mt;
    a.uniform = uniform;
    a.fx = fx;
    a.fy = fy;
    a.fxa = fxa;
    a.fya = fya;
    a.pe = pe;
    a.stiff = stiff;
    nb->kernels->mie_rows(&a, what, i0, i1, tot);
}

/* The Mie pairs of a list in coloured bands (struct neighbours): the even
 * bands on the T threads, whichever thread takes which, then the odd ones,
 * all straight into the particles' arrays. The same bits on any T: each
 * particle gets its own band's pairs and the band's below in a fixed order,
 * and the totals are summed band by band. */
static void mie_bands(struct particles *p, const struct neighbours *nb, const struct materials *mt, unsigned what,
                      double uniform, int T, struct force_totals *tot)
{
    struct force_totals part[NEIGHBOURS_MAX_BLOCKS];
    int B = nb->n_blocks;
    forces_parts_clear(part, B);
#pragma omp parallel num_threads(T) if (T > 1)
    {
        int colour, b;
        for (colour = 0; colour < 2; colour++) {
#pragma omp for schedule(dynamic, 1)
            for (b = colour; b < B; b += 2) {
                struct pair_list v;
                neighbours_block(nb, &nb->mie, b, &v);
                mie_dispatch(p, nb, &v, mt, what, uniform, nb->block_row[b], nb->block_row[b + 1], p->fx, p->fy,
                             p->fxa, p->fya, p->pe, p->stiff, &part[b]);
            }
        }
    }
    forces_parts_add(tot, part, B);
}

/* The Mie pairs, on threads: coloured bands (above); a list built in
 * blocks for T threads (size classes), each block on the thread of its
 * number with its own force buffers, summed in thread order; a list in one
 * piece on ws->n_threads threads, its rows split so that each has about the
 * same number of pairs, also with buffers. */
static int mie_pairs(struct particles *p, const struct neighbours *nb, const struct materials *mt, unsigned what,
                     struct forces_ws *ws, struct force_totals *tot)
{
    int T = ws ? ws->n_threads : 1, t;
    size_t n = p->n, bounds[NEIGHBOURS_MAX_BLOCKS + 1];
    struct force_totals part[NEIGHBOURS_MAX_BLOCKS];
    double uniform = uniform_radius(p, T); /* a monodisperse system: the kernel reads no radii */
    if (nb->coloured) {
        mie_bands(p, nb, mt, what, uniform, T, tot);
        return DEM2D_OK;
    }
    if (T > NEIGHBOURS_MAX_BLOCKS)
        T = NEIGHBOURS_MAX_BLOCKS;
    if (nb->n_blocks > 1 && nb->n_blocks <= T)
        T = nb->n_blocks;
    else if (nb->n_blocks > 1)
        T = 1; /* fewer threads than blocks (never, in a run): one thread takes them all */
    if (T == 1 || n < 200) {
        int b;
        for (b = 0; b < nb->n_blocks; b++) {
            struct pair_list v;
            neighbours_block(nb, &nb->mie, b, &v);
            mie_dispatch(p, nb, &v, mt, what, uniform, nb->block_row[b], nb->block_row[b + 1], p->fx, p->fy, p->fxa,
                         p->fya, p->pe, p->stiff, tot);
        }
        return DEM2D_OK;
    }
    if (ws_reserve(ws, n, what) != DEM2D_OK)
        return DEM2D_ERUN;
    if (nb->n_blocks > 1)
        memcpy(bounds, nb->block_row, ((size_t)T + 1) * sizeof *bounds);
    else {
        bounds[0] = 0;
        for (t = 1; t < T; t++) {
            size_t target = nb->mie.n_pairs / (size_t)T * (size_t)t, lo = bounds[t - 1], hi = n;
            while (lo < hi) {
                size_t mid = lo + (hi - lo) / 2;
                if (nb->mie.start[mid] < target)
                    lo = mid + 1;
                else
                    hi = mid;
            }
            bounds[t] = lo;
        }
    }
    bounds[T] = n;
    forces_parts_clear(part, T);
#pragma omp parallel num_threads(T)
    {
        int me;
        /* part me on any thread: each part has its own buffer (part 0: the
         * particles' arrays), so a runtime that gives fewer threads than asked
         * (OMP_THREAD_LIMIT, OMP_DYNAMIC) skips none and changes no bit */
        for (me = omp_get_thread_num(); me < T; me += omp_get_num_threads()) {
            size_t off = me ? (size_t)(me - 1) * ws->cap : 0;
            /* a field this step does not fill may have no buffer: its pointer is then never used */
#define WS(k, own) (me ? (ws->buf[k] ? ws->buf[k] + off : NULL) : (own))
            double *fx = WS(0, p->fx), *fy = WS(1, p->fy), *fxa = WS(2, p->fxa), *fya = WS(3, p->fya);
            double *pe = WS(4, p->pe), *stiff = WS(5, p->stiff);
#undef WS
            if (me) {
                size_t len = n * sizeof(double);
                memset(fx, 0, len);
                memset(fy, 0, len);
                if (what & FORCES_ATTRACTIVE) {
                    memset(fxa, 0, len);
                    memset(fya, 0, len);
                }
                if (what & FORCES_ENERGY)
                    memset(pe, 0, len);
                if (what & FORCES_STIFFNESS)
                    memset(stiff, 0, len);
            }
            {
                struct pair_list v;
                neighbours_block(nb, &nb->mie, nb->n_blocks > 1 ? me : 0, &v);
                mie_dispatch(p, nb, &v, mt, what, uniform, bounds[me], bounds[me + 1], fx, fy, fxa, fya, pe, stiff,
                             &part[me]);
            }
        }
#pragma omp barrier
        /* sum the buffers into the particles' arrays, in thread order (each
         * particle's sum: thread 0's part, then 1's, 2's, ...) */
        {
            size_t i, c = ws->cap;
            int u;
            for (u = 1; u < T; u++) {
#pragma omp for schedule(static)
                for (i = 0; i < n; i++) {
                    size_t q = (size_t)(u - 1) * c + i;
                    p->fx[i] += ws->buf[0][q];
                    p->fy[i] += ws->buf[1][q];
                    if (what & FORCES_ATTRACTIVE) {
                        p->fxa[i] += ws->buf[2][q];
                        p->fya[i] += ws->buf[3][q];
                    }
                    if (what & FORCES_ENERGY)
                        p->pe[i] += ws->buf[4][q];
                    if (what & FORCES_STIFFNESS)
                        p->stiff[i] += ws->buf[5][q];
                }
            }
        }
    }
    forces_parts_add(tot, part, T);
    return DEM2D_OK;
}

int forces_compute(struct particles *p, const struct neighbours *nb, const struct materials *mt,
                   const struct domain_params *dom, struct contacts *ct, double dt, unsigned what,
                   struct forces_ws *ws, struct force_totals *tot)
{
    memset(tot, 0, sizeof *tot);
    tot->bad_i = tot->bad_j = -1;
    if (what & ~FORCES_KNOWN) {
        DEM2D_ERROR("forces: request bits %#x are not known to the force loop", what & ~FORCES_KNOWN);
        return DEM2D_ERUN;
    }
    /* the lists hold indices: they must be those of the store's present order and set */
    assert(nb->order == p->order && nb->version == p->version);
    /* without the optional fields there is nothing to fill */
    if (!(p->optional & PARTICLES_ATTRACTIVE))
        what &= ~FORCES_ATTRACTIVE;
    if (mie_pairs(p, nb, mt, what, ws, tot) != DEM2D_OK)
        return DEM2D_ERUN;
    if (contact_loop_compute(p, nb, mt, ct, dt, what, ws, tot) != DEM2D_OK)
        return DEM2D_ERUN;
    if (!dom->periodic_x || !dom->periodic_y)
        edge_walls(p, dom, tot);
    return DEM2D_OK;
}

int forces_check(const struct particles *p, const struct force_totals *ft, const struct materials *mt, double dt,
                 int threads, char *msg, size_t size)
{
    size_t i, n = p->n;
    double sum = 0;
    /* x * 0 is 0 for a finite x and NaN otherwise: one cheap pass, and the
     * search for the particle only when something is not finite */
#pragma omp parallel for num_threads(threads) schedule(static) reduction(+ : sum) if (n > 10000)
    for (i = 0; i < n; i++)
        sum += (p->x[i] + p->y[i] + p->vx[i] + p->vy[i] + p->omega[i] + p->fx[i] + p->fy[i]) * 0.0;
    for (i = 0; sum != 0 && i < n; i++) {
        const char *what = !isfinite(p->x[i]) || !isfinite(p->y[i])    ? "position"
                           : !isfinite(p->vx[i]) || !isfinite(p->vy[i]) ? "velocity"
                           : !isfinite(p->omega[i])                     ? "angular velocity"
                           : !isfinite(p->fx[i]) || !isfinite(p->fy[i]) ? "force"
                                                                        : NULL;
        if (!what)
            continue;
        snprintf(msg, size,
                 "particle %lld (radius %g m) has a non-finite %s; the time step (%g s) is likely too large for the "
                 "stiffness, or two disks started on top of each other",
                 (long long)p->id[i], p->radius[i], what, dt);
        return 1;
    }
    if (ft->bad_i < 0)
        return 0;
    snprintf(msg, size,
             "particles %lld and %lld overlap by %.3g of the smaller radius ([run] max_overlap = %g); the time step "
             "(%g s) is likely too large or the stiffness too low for the speeds and forces",
             (long long)ft->bad_i, (long long)ft->bad_j, ft->bad_overlap, mt->max_overlap, dt);
    return 1;
}

/** @file thermostat.c
 * Random kicks and Langevin friction and noise (thermostat.h, docs/model.md §11). */
#include "dem2d/thermostat.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dem2d/util.h"

/* What a keyed number is for, per thermostat: the purpose is k * 8 + one of these. */
enum { PICK, ANGLE, NOISE_A, NOISE_B };

/* splitmix64's finaliser: a bijection that mixes every bit. */
static uint64_t mix(uint64_t z)
{
    z += 0x9E3779B97F4A7C15u;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9u;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBu;
    return z ^ (z >> 31);
}

double thermostat_uniform(uint64_t seed, int64_t id, long long step, uint64_t purpose)
{
    uint64_t h = mix(mix(mix(mix(seed) ^ (uint64_t)id) ^ (uint64_t)step) ^ purpose);
    return ((double)(h >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

int thermostats_init(struct thermostats *th, const struct params *prm, const struct materials *mt)
{
    size_t k, n = params_count(prm, SECTION_THERMOSTAT), g;
    memset(th, 0, sizeof *th);
    th->seed = (uint64_t)params_run(prm)->seed;
    if (n == 0)
        return DEM2D_OK;
    if (!(th->t = util_calloc(n, sizeof *th->t)))
        return DEM2D_ERUN;
    th->n = n;
    for (k = 0; k < n; k++) {
        const struct param_section *s = params_nth(prm, SECTION_THERMOSTAT, k);
        const struct thermostat_params *tp = s->data;
        struct thermostat *t = &th->t[k];
        t->method = tp->method;
        t->material = params_is_set(s, "material") ? materials_find(mt, tp->material) : -1;
        t->group = -1;
        t->left_out = -1;
        if (params_is_set(s, "group"))
            for (g = 0; g < params_count(prm, SECTION_GROUP); g++)
                if (strcmp(params_nth(prm, SECTION_GROUP, g)->sub[0], tp->group) == 0)
                    t->group = (int32_t)g;
        t->target = params_is_set(s, "kinetic_energy") ? tp->kinetic_energy : 0;
        if (params_is_set(s, "reduced_temperature") && t->material >= 0) {
            const struct pair_law *law = materials_law(mt, t->material, t->material);
            t->reduced = tp->reduced_temperature;
            t->g = law->kind == PAIR_MIE ? law->g : 0;
        }
        t->damping = params_is_set(s, "damping") ? tp->damping : 0;
        t->start = tp->start_step;
        t->stop = params_is_set(s, "stop_step") ? tp->stop_step : -1;
        t->remove_drift = tp->remove_drift;
    }
    return DEM2D_OK;
}

/* Do the step windows of thermostats a and b overlap? */
static int same_time(const struct thermostat *a, const struct thermostat *b)
{
    return (a->stop < 0 || b->start < a->stop) && (b->stop < 0 || a->start < b->stop);
}

static int acts_on(const struct thermostat *t, const struct particles *p, size_t i);

int thermostats_check(const struct thermostats *th, struct params *prm, const struct particles *p)
{
    size_t k, j, i;
    int rc = DEM2D_OK;
    for (k = 0; k < th->n; k++) {
        const struct param_section *s = params_nth(prm, SECTION_THERMOSTAT, k);
        size_t n = 0;
        for (i = 0; i < p->n; i++)
            n += acts_on(&th->t[k], p, i) != 0;
        if (th->t[k].reduced > 0 && !(th->t[k].g > 0)) {
            params_key_error(prm, s, "reduced_temperature",
                             "material '%s' does not attract itself under the Mie law: no g sets its energy scale",
                             ((const struct thermostat_params *)s->data)->material);
            rc = DEM2D_EINPUT;
        }
        if (n == 0) {
            const char *key = params_is_set(s, "group") ? "group" : params_is_set(s, "material") ? "material" : NULL;
            params_key_error(prm, s, key ? key : "method",
                             "acts on no free disk (%s): it would never act; give the %s of free disks", key
                             ? "none of its disks moves freely" : "the system has no free disk", key ? key : "system");
            rc = DEM2D_EINPUT;
            continue;
        }
        for (j = 0; j < k; j++) {
            const struct param_section *o = params_nth(prm, SECTION_THERMOSTAT, j);
            if (!same_time(&th->t[k], &th->t[j]))
                continue;
            for (i = 0; i < p->n; i++)
                if (acts_on(&th->t[k], p, i) && acts_on(&th->t[j], p, i))
                    break;
            if (i < p->n) {
                params_key_error(prm, s, "method",
                                 "acts on disks that [%s] (line %d) also acts on at the same steps (disk id %lld): "
                                 "neither would hold its target; give each its own material or group, or steps "
                                 "that do not overlap",
                                 o->name, o->line, (long long)p->id[i]);
                rc = DEM2D_EINPUT;
                break;
            }
        }
    }
    return rc;
}

void thermostats_free(struct thermostats *th)
{
    free(th->t);
    free(th->idx);
    free(th->cand);
    free(th->key);
    memset(th, 0, sizeof *th);
}

static int acts_on(const struct thermostat *t, const struct particles *p, size_t i)
{
    return p->motion[i] == MOTION_FREE && (t->material < 0 || p->material[i] == t->material) &&
           (t->group < 0 || p->group[i] == t->group) && p->material[i] != t->left_out;
}

void thermostats_leave_out(struct thermostats *th, int32_t m)
{
    size_t k;
    for (k = 0; k < th->n; k++)
        th->t[k].left_out = m;
}

static double kinetic(const struct particles *p, size_t i)
{
    return 0.5 * p->mass[i] * (p->vx[i] * p->vx[i] + p->vy[i] * p->vy[i]);
}

/* Key order, ties by id. */
static int before(const struct thermostats *th, const struct particles *p, size_t a, size_t b)
{
    return th->key[a] < th->key[b] || (th->key[a] == th->key[b] && p->id[th->cand[a]] < p->id[th->cand[b]]);
}

static void swap(struct thermostats *th, size_t a, size_t b)
{
    size_t i = th->cand[a];
    double k = th->key[a];
    th->cand[a] = th->cand[b];
    th->key[a] = th->key[b];
    th->cand[b] = i;
    th->key[b] = k;
}

/* Reorder idx/key[lo .. hi) so that [lo .. k) holds its smallest keys:
 * quickselect, O(hi - lo). */
static void select_range(struct thermostats *th, const struct particles *p, size_t lo, size_t hi, size_t k)
{
    while (hi - lo > 1 && k > lo && k < hi) {
        size_t mid = lo + (hi - lo) / 2, store = lo, j;
        swap(th, mid, hi - 1);
        for (j = lo; j + 1 < hi; j++)
            if (before(th, p, j, hi - 1))
                swap(th, j, store++);
        swap(th, store, hi - 1);
        if (store < k)
            lo = store + 1;
        else
            hi = store;
    }
}

/* Sort idx/key[lo .. hi) by key (ties by id): Shell sort, in place. */
static void sort_range(struct thermostats *th, const struct particles *p, size_t lo, size_t hi)
{
    static const size_t gaps[] = {701, 301, 132, 57, 23, 10, 4, 1};
    size_t g, i, j;
    for (g = 0; g < sizeof gaps / sizeof gaps[0]; g++)
        for (i = lo + gaps[g]; i < hi; i++)
            for (j = i; j >= lo + gaps[g] && before(th, p, j, j - gaps[g]); j -= gaps[g])
                swap(th, j, j - gaps[g]);
}

/* The paper's kicks: while the set's kinetic energy K is below N T, disks
 * whose energy is below T, taken in the order of their keyed numbers, each
 * get the target energy T in a keyed random direction, as long as the
 * kick, which adds T - e_i, keeps the total at or below N T; the first
 * that would pass it ends the step's kicks. The kicks never raise the mean
 * above the target, and leave it short of it by less than T / N. */
static void kick(struct thermostats *th, size_t k_th, const struct particles *p, size_t n, long long step)
{
    const struct thermostat *t = &th->t[k_th];
    double deficit = (double)n * t->target, low = 0;
    size_t j, m, done, n_c = 0;
    for (j = 0; j < n; j++)
        deficit -= kinetic(p, th->idx[j]);
    if (!(deficit > 0))
        return;
    /* the candidates first, keyed */
    for (j = 0; j < n; j++) {
        double e = kinetic(p, th->idx[j]);
        if (e < t->target) {
            th->cand[n_c] = th->idx[j];
            th->key[n_c++] = thermostat_uniform(th->seed, p->id[th->idx[j]], step, k_th * 8 + PICK);
            low += e;
        }
    }
    if (n_c == 0)
        return;
    /* about deficit / (T - mean candidate energy) kicks: select that many (and some) smallest keys, sort
     * them, walk; select again from the rest only if they all fitted */
    m = (size_t)fmin((double)n_c, ceil(deficit / (t->target - low / (double)n_c)) + 16);
    for (done = 0; done < n_c;) {
        size_t hi = done + m < n_c ? done + m : n_c;
        select_range(th, p, done, n_c, hi);
        sort_range(th, p, done, hi);
        for (j = done; j < hi; j++) {
            size_t i = th->cand[j];
            double gain = t->target - kinetic(p, i), a, speed;
            if (gain > deficit)
                return;
            deficit -= gain;
            a = 2 * DEM2D_PI * thermostat_uniform(th->seed, p->id[i], step, k_th * 8 + ANGLE);
            speed = sqrt(2 * t->target / p->mass[i]);
            p->vx[i] = speed * cos(a);
            p->vy[i] = speed * sin(a);
        }
        done = hi;
    }
}

/* Langevin: the exact solution over dt of dv = -gamma v dt + sqrt(2 gamma kT / m) dW per component (the
 * O step of BAOAB), v <- c v + sqrt((1 - c^2) kT / m) xi with c = exp(-gamma dt), which samples the target
 * exactly at any dt; kT is the target (2D: k_B T per disk, kT / 2 per component). */
static void langevin(const struct thermostats *th, size_t k_th, const struct particles *p, size_t n, long long step,
                     double dt)
{
    const struct thermostat *t = &th->t[k_th];
    double c = exp(-t->damping * dt), c2 = -expm1(-2 * t->damping * dt);
    size_t j;
    for (j = 0; j < n; j++) {
        size_t i = th->idx[j];
        double u1 = thermostat_uniform(th->seed, p->id[i], step, k_th * 8 + NOISE_A);
        double u2 = thermostat_uniform(th->seed, p->id[i], step, k_th * 8 + NOISE_B);
        double r = sqrt(-2 * log(u1)), s = sqrt(c2 * t->target / p->mass[i]);
        p->vx[i] = c * p->vx[i] + s * r * cos(2 * DEM2D_PI * u2);
        p->vy[i] = c * p->vy[i] + s * r * sin(2 * DEM2D_PI * u2);
    }
}

static void remove_drift(const struct thermostats *th, const struct particles *p, size_t n)
{
    double m = 0, px = 0, py = 0;
    size_t j;
    for (j = 0; j < n; j++) {
        size_t i = th->idx[j];
        m += p->mass[i];
        px += p->mass[i] * p->vx[i];
        py += p->mass[i] * p->vy[i];
    }
    for (j = 0; j < n && m > 0; j++) {
        p->vx[th->idx[j]] -= px / m;
        p->vy[th->idx[j]] -= py / m;
    }
}

int thermostats_apply(struct thermostats *th, struct particles *p, long long step, double dt, double *work)
{
    size_t k, i, n, j;
    *work = 0;
    if (th->n == 0)
        return DEM2D_OK;
    if (th->cap < p->n) {
        size_t *idx = util_realloc(th->idx, p->n, sizeof *idx);
        double *key;
        if (!idx)
            return DEM2D_ERUN;
        th->idx = idx;
        if (!(idx = util_realloc(th->cand, p->n, sizeof *idx)))
            return DEM2D_ERUN;
        th->cand = idx;
        if (!(key = util_realloc(th->key, p->n, sizeof *key)))
            return DEM2D_ERUN;
        th->key = key;
        th->cap = p->n;
    }
    for (k = 0; k < th->n; k++) {
        const struct thermostat *t = &th->t[k];
        double before = 0, after = 0;
        if (step < t->start || (t->stop >= 0 && step >= t->stop))
            continue;
        for (i = 0, n = 0; i < p->n; i++)
            if (acts_on(t, p, i))
                th->idx[n++] = i;
        if (t->reduced > 0) {
            /* kT = T* g sigma, sigma the mean diameter of the disks it acts on now */
            double sum = 0;
            for (j = 0; j < n; j++)
                sum += 2 * p->radius[th->idx[j]];
            th->t[k].target = n ? t->reduced * t->g * sum / (double)n : 0;
        }
        for (j = 0; j < n; j++)
            before += kinetic(p, th->idx[j]);
        if (t->method == THERMOSTAT_KICK)
            kick(th, k, p, n, step);
        else
            langevin(th, k, p, n, step, dt);
        if (t->remove_drift)
            remove_drift(th, p, n);
        for (j = 0; j < n; j++)
            after += kinetic(p, th->idx[j]);
        *work += after - before;
    }
    return DEM2D_OK;
}

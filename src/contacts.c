/** @file contacts.c
 * An open-addressing hash table (linear probing) per step; two of them
 * alternate, so no deletion is ever needed during a run (forgetting the
 * contacts of removed bodies marks them seen instead). */
#include "dem2d/contacts.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "dem2d/util.h"

static uint64_t hash(int64_t a, int64_t b)
{
    uint64_t h = (uint64_t)a * 0x9E3779B97F4A7C15ull ^ ((uint64_t)b + 0x632BE59BD9B4E019ull);
    h ^= h >> 31;
    h *= 0xBF58476D1CE4E5B9ull;
    h ^= h >> 29;
    return h;
}

static void order(int64_t *a, int64_t *b)
{
    if (*a > *b) {
        int64_t t = *a;
        *a = *b;
        *b = t;
    }
}

static void clear(struct contact_table *t)
{
    memset(t->a, 0, t->cap * sizeof *t->a);
    memset(t->b, 0, t->cap * sizeof *t->b);
    t->n = 0;
}

static void table_free(struct contact_table *t)
{
    free(t->a);
    free(t->b);
    free(t->fs);
    free(t->ks);
    free(t->seen);
    memset(t, 0, sizeof *t);
}

static int table_init(struct contact_table *t, size_t cap)
{
    memset(t, 0, sizeof *t);
    t->a = util_calloc(cap, sizeof *t->a);
    t->b = util_calloc(cap, sizeof *t->b);
    t->fs = util_calloc(cap, sizeof *t->fs);
    t->ks = util_calloc(cap, sizeof *t->ks);
    t->seen = util_calloc(cap, sizeof *t->seen);
    t->cap = cap;
    if (!t->a || !t->b || !t->fs || !t->ks || !t->seen) {
        table_free(t);
        return DEM2D_ERUN;
    }
    return DEM2D_OK;
}

/* The slot of the pair, or the empty slot where it would go. */
static size_t slot(const struct contact_table *t, int64_t a, int64_t b)
{
    size_t mask = t->cap - 1, i = (size_t)hash(a, b) & mask;
    while (t->a[i] != t->b[i] && !(t->a[i] == a && t->b[i] == b))
        i = (i + 1) & mask;
    return i;
}

static void insert(struct contact_table *t, int64_t a, int64_t b, double fs, double ks)
{
    size_t i = slot(t, a, b);
    if (t->a[i] == t->b[i])
        t->n++;
    t->a[i] = a;
    t->b[i] = b;
    t->fs[i] = fs;
    t->ks[i] = ks;
    t->seen[i] = 0;
}

static int grow(struct contact_table *t)
{
    struct contact_table bigger;
    size_t i;
    if (table_init(&bigger, 2 * t->cap) != DEM2D_OK)
        return DEM2D_ERUN;
    for (i = 0; i < t->cap; i++)
        if (t->a[i] != t->b[i])
            insert(&bigger, t->a[i], t->b[i], t->fs[i], t->ks[i]);
    table_free(t);
    *t = bigger;
    return DEM2D_OK;
}

int contacts_init(struct contacts *c)
{
    memset(c, 0, sizeof *c);
    if (table_init(&c->old, 64) != DEM2D_OK || table_init(&c->cur, 64) != DEM2D_OK)
        return DEM2D_ERUN;
    return DEM2D_OK;
}

void contacts_free(struct contacts *c)
{
    table_free(&c->old);
    table_free(&c->cur);
}

int contacts_begin(struct contacts *c)
{
    clear(&c->cur);
    return DEM2D_OK;
}

double contacts_lookup(const struct contacts *c, int64_t a, int64_t b, size_t *where)
{
    const struct contact_table *t = &c->old;
    size_t i;
    order(&a, &b);
    i = slot(t, a, b);
    if (t->a[i] == t->b[i]) {
        *where = CONTACTS_NO_SLOT;
        return 0.0;
    }
    *where = i;
    return t->fs[i];
}

void contacts_mark(struct contacts *c, size_t where)
{
    if (where != CONTACTS_NO_SLOT)
        c->old.seen[where] = 1;
}

double contacts_get(struct contacts *c, int64_t a, int64_t b)
{
    size_t where;
    double fs = contacts_lookup(c, a, b, &where);
    contacts_mark(c, where);
    return fs;
}

void contacts_prefetch_put(const struct contacts *c, int64_t a, int64_t b)
{
#if defined(__GNUC__)
    const struct contact_table *t = &c->cur;
    size_t i;
    order(&a, &b);
    i = (size_t)hash(a, b) & (t->cap - 1);
    __builtin_prefetch(&t->a[i], 1);
    __builtin_prefetch(&t->b[i], 1);
    __builtin_prefetch(&t->fs[i], 1);
    __builtin_prefetch(&t->ks[i], 1);
    __builtin_prefetch(&t->seen[i], 1);
#else
    (void)c;
    (void)a;
    (void)b;
#endif
}

int contacts_put(struct contacts *c, int64_t a, int64_t b, double fs, double ks)
{
    order(&a, &b);
    if (2 * (c->cur.n + 1) > c->cur.cap && grow(&c->cur) != DEM2D_OK)
        return DEM2D_ERUN;
    insert(&c->cur, a, b, fs, ks);
    return DEM2D_OK;
}

double contacts_end(struct contacts *c)
{
    struct contact_table t = c->old;
    double lost = 0;
    size_t i;
    for (i = 0; i < t.cap; i++)
        if (t.a[i] != t.b[i] && !t.seen[i])
            lost += t.fs[i] * t.fs[i] / (2.0 * t.ks[i]);
    c->old = c->cur;
    c->cur = t;
    return lost;
}

size_t contacts_count(const struct contacts *c)
{
    return c->old.n;
}

static int cmp_i64(const void *x, const void *y)
{
    int64_t a = *(const int64_t *)x, b = *(const int64_t *)y;
    return (a > b) - (a < b);
}

static int removed(const int64_t *sorted, size_t n, int64_t id)
{
    return n > 0 && bsearch(&id, sorted, n, sizeof *sorted, cmp_i64) != NULL;
}

double contacts_forget(struct contacts *c, const int64_t *ids, size_t n)
{
    struct contact_table *t = &c->old;
    double e = 0;
    int64_t *sorted;
    size_t i;
    if (n == 0)
        return 0.0;
    if (!(sorted = util_calloc(n, sizeof *sorted)))
        return 0.0; /* the contacts are then counted as opened, their energy as slip: reported by util_calloc */
    memcpy(sorted, ids, n * sizeof *sorted);
    qsort(sorted, n, sizeof *sorted, cmp_i64);
    for (i = 0; i < t->cap; i++)
        if (t->a[i] != t->b[i] && !t->seen[i] && (removed(sorted, n, t->a[i]) || removed(sorted, n, t->b[i]))) {
            /* marked seen: contacts_end does not book it as an opened contact */
            t->seen[i] = 1;
            e += t->fs[i] * t->fs[i] / (2.0 * t->ks[i]);
        }
    free(sorted);
    return e;
}

int contacts_seed(struct contacts *c, int64_t a, int64_t b, double fs, double ks)
{
    order(&a, &b);
    if (a == b)
        return DEM2D_OK;
    if (2 * (c->old.n + 1) > c->old.cap && grow(&c->old) != DEM2D_OK)
        return DEM2D_ERUN;
    insert(&c->old, a, b, fs, ks);
    return DEM2D_OK;
}

int contacts_state(struct contacts *c, struct state *st)
{
    struct contact_table *t = &c->old;
    int err;
    c->cur_cap = (int64_t)c->cur.cap;
    err = state_add(st, "contacts", "a", STATE_I64, t->a, t->cap) != DEM2D_OK;
    err |= state_add(st, "contacts", "b", STATE_I64, t->b, t->cap) != DEM2D_OK;
    err |= state_add(st, "contacts", "fs", STATE_F64, t->fs, t->cap) != DEM2D_OK;
    err |= state_add(st, "contacts", "ks", STATE_F64, t->ks, t->cap) != DEM2D_OK;
    err |= state_add(st, "contacts", "cur_cap", STATE_I64, &c->cur_cap, 1) != DEM2D_OK;
    return err ? DEM2D_ERUN : DEM2D_OK;
}

/* A power of two of at least 1. */
static int power_of_two(long long n)
{
    return n >= 1 && (n & (n - 1)) == 0;
}

int contacts_restore_size(struct contacts *c, const struct state_source *src)
{
    long long cap = src->length(src->ctx, "contacts/a");
    int64_t cur_cap = 0;
    int rc = state_read_i64(src, "contacts/cur_cap", &cur_cap);
    if (rc != DEM2D_OK)
        return rc;
    if (!power_of_two(cap) || !power_of_two(cur_cap)) {
        DEM2D_ERROR("the saved contact tables have sizes %lld and %lld, not powers of two", cap, (long long)cur_cap);
        return DEM2D_EINPUT;
    }
    /* checked before the tables are allocated: the saved one's four arrays of
     * one length, and the other (not saved: only its size) within a factor
     * 64 of the saved one. The two alternate step by step, each grown to
     * hold the contacts of its steps, which differ little from one step to
     * the next: in a run their sizes stay within a factor of a few. */
    if (src->length(src->ctx, "contacts/b") != cap || src->length(src->ctx, "contacts/fs") != cap ||
        src->length(src->ctx, "contacts/ks") != cap) {
        DEM2D_ERROR("the saved contact table's arrays a, b, fs and ks are not all of %lld slots", cap);
        return DEM2D_EINPUT;
    }
    if (cur_cap / 64 > (cap < 64 ? 64 : cap)) {
        DEM2D_ERROR("the saved contact tables have sizes %lld and %lld, too far apart for a table dem2d wrote", cap,
                    (long long)cur_cap);
        return DEM2D_EINPUT;
    }
    contacts_free(c);
    if (table_init(&c->old, (size_t)cap) != DEM2D_OK || table_init(&c->cur, (size_t)cur_cap) != DEM2D_OK)
        return DEM2D_ERUN;
    return DEM2D_OK;
}

int contacts_restored(struct contacts *c)
{
    size_t i, bad = 0;
    c->old.n = 0;
    for (i = 0; i < c->old.cap; i++)
        if (c->old.a[i] != c->old.b[i]) {
            c->old.n++;
            bad += c->old.a[i] > c->old.b[i] || !(c->old.ks[i] > 0) || !isfinite(c->old.fs[i]);
        }
    if (bad || 2 * c->old.n > c->old.cap) {
        DEM2D_ERROR("the saved contact table holds %zu contacts in %zu slots, %zu of them malformed (pairs out of "
                    "order, a shear stiffness not positive, a force not finite): it is not one dem2d wrote",
                    c->old.n, c->old.cap, bad);
        return DEM2D_EINPUT;
    }
    return DEM2D_OK;
}

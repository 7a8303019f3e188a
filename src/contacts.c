/** @file contacts.c
 * An open-addressing hash table (linear probing) per step; two of them
 * alternate, so no deletion is ever needed. */
#include "dem2d/contacts.h"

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
    size_t i;
    for (i = 0; i < t->cap; i++)
        t->e[i].a = t->e[i].b = 0;
    t->n = 0;
}

static int table_init(struct contact_table *t, size_t cap)
{
    t->e = util_calloc(cap, sizeof *t->e);
    if (!t->e)
        return DEM2D_ERUN;
    t->cap = cap;
    t->n = 0;
    return DEM2D_OK;
}

static void insert(struct contact_table *t, int64_t a, int64_t b, double fs, double ks)
{
    size_t mask = t->cap - 1, i = (size_t)hash(a, b) & mask;
    while (t->e[i].a != t->e[i].b && !(t->e[i].a == a && t->e[i].b == b))
        i = (i + 1) & mask;
    if (t->e[i].a == t->e[i].b)
        t->n++;
    t->e[i].a = a;
    t->e[i].b = b;
    t->e[i].fs = fs;
    t->e[i].ks = ks;
    t->e[i].seen = 0;
}

static int grow(struct contact_table *t)
{
    struct contact_table bigger;
    size_t i;
    if (table_init(&bigger, 2 * t->cap) != DEM2D_OK)
        return DEM2D_ERUN;
    for (i = 0; i < t->cap; i++)
        if (t->e[i].a != t->e[i].b)
            insert(&bigger, t->e[i].a, t->e[i].b, t->e[i].fs, t->e[i].ks);
    free(t->e);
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
    free(c->old.e);
    free(c->cur.e);
    memset(c, 0, sizeof *c);
}

int contacts_begin(struct contacts *c)
{
    clear(&c->cur);
    return DEM2D_OK;
}

double contacts_get(struct contacts *c, int64_t a, int64_t b)
{
    struct contact_table *t = &c->old;
    size_t mask = t->cap - 1, i;
    order(&a, &b);
    for (i = (size_t)hash(a, b) & mask; t->e[i].a != t->e[i].b; i = (i + 1) & mask)
        if (t->e[i].a == a && t->e[i].b == b) {
            t->e[i].seen = 1;
            return t->e[i].fs;
        }
    return 0.0;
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
        if (t.e[i].a != t.e[i].b && !t.e[i].seen)
            lost += t.e[i].fs * t.e[i].fs / (2.0 * t.e[i].ks);
    c->old = c->cur;
    c->cur = t;
    return lost;
}

size_t contacts_count(const struct contacts *c)
{
    return c->old.n;
}

/** @file state.c
 * The list of named arrays that describes a run's state (state.h). */
#include "dem2d/state.h"

#include <stdlib.h>
#include <string.h>

#include "dem2d/util.h"

size_t state_type_size(enum state_type t)
{
    switch (t) {
    case STATE_F64:
    case STATE_I64:
        return 8;
    case STATE_I32:
        return 4;
    case STATE_U8:
        break;
    }
    return 1;
}

int state_add(struct state *st, const char *prefix, const char *name, enum state_type type, void *data, size_t n)
{
    struct textbuf path = {0};
    if (st->n == st->cap) {
        size_t cap = st->cap ? 2 * st->cap : 64;
        struct state_item *q = util_realloc(st->item, cap, sizeof *q);
        if (!q)
            return DEM2D_ERUN;
        st->item = q;
        st->cap = cap;
    }
    textbuf_printf(&path, "%s%s%s", prefix ? prefix : "", prefix ? "/" : "", name);
    if (path.failed) {
        textbuf_free(&path);
        return DEM2D_ERUN;
    }
    st->item[st->n].name = path.s;
    st->item[st->n].type = type;
    st->item[st->n].data = data;
    st->item[st->n].n = n;
    st->n++;
    return DEM2D_OK;
}

int state_add_fields(struct state *st, const char *prefix, void *base, const struct state_field *f, size_t n_fields)
{
    size_t k;
    for (k = 0; k < n_fields; k++)
        if (state_add(st, prefix, f[k].name, f[k].type, (char *)base + f[k].offset, 1) != DEM2D_OK)
            return DEM2D_ERUN;
    return DEM2D_OK;
}

const struct state_item *state_find(const struct state *st, const char *name)
{
    size_t k;
    for (k = 0; k < st->n; k++)
        if (strcmp(st->item[k].name, name) == 0)
            return &st->item[k];
    return NULL;
}

void state_free(struct state *st)
{
    size_t k;
    for (k = 0; k < st->n; k++)
        free(st->item[k].name);
    free(st->item);
    memset(st, 0, sizeof *st);
}

int state_read_i64(const struct state_source *src, const char *name, int64_t *v)
{
    struct state one = {0};
    int rc = state_add(&one, NULL, name, STATE_I64, v, 1);
    if (rc == DEM2D_OK)
        rc = src->read(src->ctx, &one);
    state_free(&one);
    return rc;
}

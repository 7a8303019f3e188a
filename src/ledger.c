/** @file ledger.c
 * The accounts and the columns of energy.csv, from the tables of ledger.h. */
#include "dem2d/ledger.h"

#include <stdlib.h>
#include <string.h>

#include "dem2d/util.h"

struct column {
    const char *name, *unit, *meaning, *role;
};

static const struct column state_columns[] = {
#define DEM2D_ROW(name, unit, meaning) {#name, unit, meaning, "state"},
    LEDGER_STATE(DEM2D_ROW)
#undef DEM2D_ROW
};
static const struct column account_columns[] = {
#define DEM2D_ROW(name, unit, role, meaning) {#name, unit, meaning, (role) > 0 ? "out" : "in"},
    LEDGER_ACCOUNTS(DEM2D_ROW)
#undef DEM2D_ROW
};
static const struct column wall_columns[] = {
#define DEM2D_ROW(name, member, unit, meaning) {#name, unit, meaning, "wall"},
    LEDGER_WALL_COLUMNS(DEM2D_ROW)
#undef DEM2D_ROW
};
static const struct column probe_columns[] = {
#define DEM2D_ROW(name, member, unit, meaning) {#name, unit, meaning, "probe"},
    LEDGER_PROBE_COLUMNS(DEM2D_ROW)
#undef DEM2D_ROW
};
static const struct column face_columns[] = {
#define DEM2D_ROW(name, unit, meaning) {#name, unit, meaning, "state"},
    LEDGER_FACE_COLUMNS(DEM2D_ROW)
#undef DEM2D_ROW
};
#define N_OF(a) (sizeof(a) / sizeof((a)[0]))

size_t ledger_n_base(void)
{
    return N_OF(state_columns) + N_OF(account_columns);
}

static int add(struct ledger_columns *c, const char *prefix, const struct column *col, const char *suffix)
{
    struct textbuf t = {0};
    textbuf_printf(&t, "%s%s%s", prefix, col->name, suffix);
    if (t.failed) {
        textbuf_free(&t);
        return DEM2D_ERUN;
    }
    c->name[c->n] = t.s;
    c->unit[c->n] = col->unit;
    c->meaning[c->n] = col->meaning;
    c->role[c->n] = col->role;
    c->n++;
    return DEM2D_OK;
}

int ledger_columns_init(struct ledger_columns *c, const char *const *walls, size_t n_walls,
                        const char *const *probes, size_t n_probes, int face)
{
    size_t k, j;
    memset(c, 0, sizeof *c);
    c->cap = ledger_n_base() + N_OF(wall_columns) * n_walls + N_OF(probe_columns) * n_probes +
             (face ? N_OF(face_columns) : 0);
    c->name = util_calloc(c->cap, sizeof *c->name);
    c->unit = util_calloc(c->cap, sizeof *c->unit);
    c->meaning = util_calloc(c->cap, sizeof *c->meaning);
    c->role = util_calloc(c->cap, sizeof *c->role);
    if (!c->name || !c->unit || !c->meaning || !c->role)
        return DEM2D_ERUN;
    for (k = 0; k < N_OF(state_columns); k++)
        if (add(c, "", &state_columns[k], "") != DEM2D_OK)
            return DEM2D_ERUN;
    for (k = 0; k < N_OF(account_columns); k++)
        if (add(c, "", &account_columns[k], "") != DEM2D_OK)
            return DEM2D_ERUN;
    for (j = 0; j < n_walls; j++) {
        struct textbuf prefix = {0};
        textbuf_printf(&prefix, "wall_%s_", walls[j]);
        for (k = 0; k < N_OF(wall_columns) && !prefix.failed; k++)
            if (add(c, prefix.s, &wall_columns[k], "") != DEM2D_OK)
                prefix.failed = 1;
        k = prefix.failed;
        textbuf_free(&prefix);
        if (k)
            return DEM2D_ERUN;
    }
    for (j = 0; j < n_probes; j++) {
        struct textbuf suffix = {0};
        textbuf_printf(&suffix, "%s%s", n_probes > 1 ? "_" : "", n_probes > 1 ? probes[j] : "");
        for (k = 0; k < N_OF(probe_columns) && !suffix.failed; k++)
            if (add(c, "", &probe_columns[k], suffix.s) != DEM2D_OK)
                suffix.failed = 1;
        k = suffix.failed;
        textbuf_free(&suffix);
        if (k)
            return DEM2D_ERUN;
    }
    for (k = 0; face && k < N_OF(face_columns); k++)
        if (add(c, "", &face_columns[k], "") != DEM2D_OK)
            return DEM2D_ERUN;
    return DEM2D_OK;
}

void ledger_columns_free(struct ledger_columns *c)
{
    size_t k;
    if (c->name)
        for (k = 0; k < c->n; k++)
            free(c->name[k]);
    free(c->name);
    free((void *)c->unit);
    free((void *)c->meaning);
    free((void *)c->role);
    memset(c, 0, sizeof *c);
}

double ledger_balance(const struct ledger *l, double total)
{
    double b = total;
#define DEM2D_TERM(name, unit, role, meaning) b += (role) * l->name;
    LEDGER_ACCOUNTS(DEM2D_TERM)
#undef DEM2D_TERM
    return b;
}

void ledger_values(const struct ledger_state *s, const struct ledger *l, double *v)
{
#define DEM2D_STATE(name, unit, meaning) *v++ = s->name;
#define DEM2D_ACCOUNT(name, unit, role, meaning) *v++ = l->name;
    LEDGER_STATE(DEM2D_STATE)
    LEDGER_ACCOUNTS(DEM2D_ACCOUNT)
#undef DEM2D_STATE
#undef DEM2D_ACCOUNT
}

int ledger_state(struct ledger *l, struct state *st)
{
    int err = 0;
#define DEM2D_ITEM(name, unit, role, meaning) err |= state_add(st, "ledger", #name, STATE_F64, &l->name, 1);
    LEDGER_ACCOUNTS(DEM2D_ITEM)
#undef DEM2D_ITEM
    return err ? DEM2D_ERUN : DEM2D_OK;
}

static void table(FILE *f, const struct column *c, size_t n)
{
    size_t k;
    fprintf(f, "| column | unit | meaning |\n|---|---|---|\n");
    for (k = 0; k < n; k++)
        fprintf(f, "| `%s` | %s | %s |\n", c[k].name, c[k].unit, c[k].meaning);
}

void ledger_write_markdown(FILE *f)
{
    size_t k;
    fprintf(f, "The state at the logged step:\n\n");
    table(f, state_columns, N_OF(state_columns));
    fprintf(f, "\nThe accounts, each summed from the start of the run (`balance` adds those marked out and "
               "subtracts those marked in):\n\n| column | unit | in the balance | meaning |\n|---|---|---|---|\n");
    {
        static const struct {
            const char *name, *unit, *meaning;
            int role;
        } acc[] = {
#define DEM2D_ROW(name, unit, role, meaning) {#name, unit, meaning, role},
            LEDGER_ACCOUNTS(DEM2D_ROW)
#undef DEM2D_ROW
        };
        for (k = 0; k < N_OF(acc); k++)
            fprintf(f, "| `%s` | %s | %s | %s |\n", acc[k].name, acc[k].unit, acc[k].role > 0 ? "out (+)" : "in (-)",
                    acc[k].meaning);
    }
    fprintf(f, "\nThen, for each `[wall.NAME]`, in the order of the configuration:\n\n");
    fprintf(f, "| column | unit | meaning |\n|---|---|---|\n");
    for (k = 0; k < N_OF(wall_columns); k++)
        fprintf(f, "| `wall_NAME_%s` | %s | %s |\n", wall_columns[k].name, wall_columns[k].unit,
                wall_columns[k].meaning);
    fprintf(f, "\nThen, for the prescribed groups (`_NAME` appended to each when there are several):\n\n");
    table(f, probe_columns, N_OF(probe_columns));
    fprintf(f, "\nLast, with `[growth] crystallisation_pressure` (the crystal-face bound, docs/model.md §13.2):\n\n");
    table(f, face_columns, N_OF(face_columns));
}

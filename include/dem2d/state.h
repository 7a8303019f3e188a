/** @file state.h
 * The state of a run described as a list of named arrays (REBOUND's field
 * descriptors, taken to the whole run): each module says which of its
 * fields a step reads, under a path-like name ("particles/x",
 * "walls/top/vx", "ledger/work_walls"), and the checkpoint writes and
 * reads whatever the list holds without knowing any module's struct.
 *
 * A description borrows the module's memory: writing reads through it,
 * restoring fills it. It is made fresh each time (its pointers are valid
 * until the next change of size or list build) and freed with state_free.
 */
#ifndef DEM2D_STATE_H
#define DEM2D_STATE_H

#include <stddef.h>
#include <stdint.h>

enum state_type { STATE_F64, STATE_I64, STATE_I32, STATE_U8 };

struct state_item {
    char *name;
    enum state_type type;
    void *data;   /**< n elements of the type, borrowed */
    size_t n;
};

struct state {
    size_t n, cap;
    struct state_item *item;
};

/** A field of a struct, for module tables: its name, type and offset. */
struct state_field {
    const char *name;
    enum state_type type;
    size_t offset;
};

/** Bytes of one element of a type. */
size_t state_type_size(enum state_type t);
/** Add the array data[0 .. n) under prefix/name (prefix may be NULL). */
int state_add(struct state *st, const char *prefix, const char *name, enum state_type type, void *data, size_t n);
/** Add every field of a table, each one element of the struct at base. */
int state_add_fields(struct state *st, const char *prefix, void *base, const struct state_field *f, size_t n_fields);
/** The item of that name, NULL if none. */
const struct state_item *state_find(const struct state *st, const char *name);
void state_free(struct state *st);

/** Saved state to restore from (a checkpoint): the length of a saved array
 * (-1 when it is absent), and the filling of every item of a live
 * description from the saved arrays of the same names. read returns
 * DEM2D_OK, or DEM2D_EINPUT after naming the array that is missing or
 * does not match (type or length). check is read without the reading:
 * every item saved with its type and length, said the same way; a restore
 * calls it on the description of the sizes it found, before it allocates
 * anything for them (the data pointers are then not used). */
struct state_source {
    void *ctx;
    long long (*length)(void *ctx, const char *name);
    int (*read)(void *ctx, const struct state *live);
    int (*check)(void *ctx, const struct state *live);
};

/** One saved scalar of type STATE_I64 (the sizes a restore needs before it
 * can describe the rest); DEM2D_EINPUT when it is missing. */
int state_read_i64(const struct state_source *src, const char *name, int64_t *v);

#endif

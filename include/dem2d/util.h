/** @file util.h
 * Status codes, checked allocation and diagnostics shared by every module.
 *
 * Modules return a status and never exit; only main.c turns a status into
 * the process exit code (0 success, 1 runtime failure, 2 bad input).
 */
#ifndef DEM2D_UTIL_H
#define DEM2D_UTIL_H

#include <stddef.h>
#include <stdio.h>

#define DEM2D_PI 3.14159265358979323846

enum dem2d_status {
    DEM2D_OK = 0,
    DEM2D_ERUN = 1,   /**< failure while running (I/O, memory) */
    DEM2D_EINPUT = 2  /**< bad usage, configuration or particle file */
};

/** Print "dem2d: error: ..." to stderr. */
#define DEM2D_ERROR(...) util_message("error", __VA_ARGS__)
#define DEM2D_WARN(...) util_message("warning", __VA_ARGS__)

void util_message(const char *kind, const char *fmt, ...);

/** Checked allocation: NULL with a message on failure, never exits.
 * Sizes are multiplied with an overflow check. */
void *util_calloc(size_t n, size_t size);
void *util_realloc(void *p, size_t n, size_t size);
char *util_strdup(const char *s);

/** Growable text buffer used to assemble messages and INI text. */
struct textbuf {
    char *s;
    size_t len, cap;
    int failed;
};
void textbuf_printf(struct textbuf *b, const char *fmt, ...);
void textbuf_free(struct textbuf *b);

/** What util_parse_double found. */
enum util_number {
    UTIL_NUMBER_OK,         /**< a finite double: zero or normal */
    UTIL_NUMBER_BAD,        /**< not a number, or text after it */
    UTIL_NUMBER_INFINITE,   /**< inf, nan, or beyond the largest double */
    UTIL_NUMBER_SUBNORMAL   /**< not zero, but below the smallest normal double (DBL_MIN): a
                                 subnormal, or 0 after underflow; *x holds what strtod made of it */
};
/** The whole of s as a double (strtod, nothing after it). */
enum util_number util_parse_double(const char *s, double *x);

/** Shortest "%.{15,16,17}g" form of x that reads back to the same double. */
void util_format_double(char *out, size_t size, double x);

/** x wrapped into the periodic interval [lo, hi); unchanged if already in it. */
double util_wrap(double x, double lo, double hi);

/** fsync a path (a file or a directory); 0 or -1. */
int util_fsync_path(const char *path);

/** The SHA-256 of n bytes as 64 lowercase hex digits (sha256.c). */
void util_sha256_hex(const void *data, size_t n, char out[65]);

/** Text for a roff (man page) source: backslashes and hyphens escaped,
 * a line that would start with '.' or '\'' guarded with \&. */
void util_roff(FILE *f, const char *s);

/** Levenshtein distance, for did-you-mean suggestions. */
size_t util_edit_distance(const char *a, const char *b);

/** fopen(path, mode) for reading a regular file only: NULL with errno
 * EINVAL for a FIFO, socket or device (whose open or read could wait
 * forever), EISDIR for a folder, or open's errno. */
FILE *util_fopen_regular(const char *path, const char *mode);
/** The reason to print for util_fopen_regular's errno. */
const char *util_open_error(int err);

/** Write s to f with every control character (newline and escape
 * included) as \xNN: a message stays one line whatever text it quotes. */
void util_put_escaped(FILE *f, const char *s);

#endif

/** @file util.c
 * Checked allocation, diagnostics and small string helpers. */
/* madvise(MADV_HUGEPAGE) is Linux, beyond POSIX */
#define _DEFAULT_SOURCE
#include "dem2d/util.h"

#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdlib.h>
#include <errno.h>
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include <string.h>

void util_put_escaped(FILE *f, const char *s)
{
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c < 0x20 || c == 0x7f)
            fprintf(f, "\\x%02x", c);
        else
            fputc(c, f);
    }
}

void util_message(const char *kind, const char *fmt, ...)
{
    va_list ap, again;
    char small[1024], *text = small;
    int n;
    va_start(ap, fmt);
    va_copy(again, ap);
    n = vsnprintf(small, sizeof small, fmt, ap);
    va_end(ap);
    if (n >= (int)sizeof small && (text = malloc((size_t)n + 1)) != NULL)
        (void)vsnprintf(text, (size_t)n + 1, fmt, again);
    va_end(again);
    fprintf(stderr, "dem2d: %s: ", kind);
    /* one message, one line: a crafted name's newline or escape sequence is shown, not obeyed */
    util_put_escaped(stderr, n < 0 ? "(a message that cannot be formatted)" : text ? text : small);
    fputc('\n', stderr);
    if (text != small)
        free(text);
}

/* Large arrays (particle fields, pair lists of big runs) on huge pages
 * where the kernel offers them on request: fewer TLB misses in the force
 * loop's gathers. Only the 2 MiB-aligned interior can use them; a refusal
 * changes nothing. */
static void *huge_pages(void *p, size_t bytes)
{
#ifdef MADV_HUGEPAGE
    const uintptr_t huge = (uintptr_t)2 << 20;
    uintptr_t a = ((uintptr_t)p + huge - 1) & ~(huge - 1), e = ((uintptr_t)p + bytes) & ~(huge - 1);
    if (p && bytes >= 4 * huge && e > a)
        (void)madvise((void *)a, (size_t)(e - a), MADV_HUGEPAGE);
#else
    (void)bytes;
#endif
    return p;
}

void *util_calloc(size_t n, size_t size)
{
    void *p;
    if (n == 0 || size == 0) {
        n = 1;
        size = 1;
    }
    p = calloc(n, size);
    if (!p)
        DEM2D_ERROR("out of memory allocating %zu x %zu bytes", n, size);
    return huge_pages(p, n <= SIZE_MAX / size ? n * size : 0);
}

void *util_realloc(void *p, size_t n, size_t size)
{
    void *q;
    if (size != 0 && n > SIZE_MAX / size) {
        DEM2D_ERROR("allocation of %zu x %zu bytes overflows", n, size);
        return NULL;
    }
    q = realloc(p, (n != 0 && size != 0) ? n * size : 1);
    if (!q)
        DEM2D_ERROR("out of memory allocating %zu x %zu bytes", n, size);
    return huge_pages(q, n * size);
}

char *util_strdup(const char *s)
{
    size_t n = strlen(s) + 1;
    char *d = util_calloc(n, 1);
    if (d)
        memcpy(d, s, n);
    return d;
}

void textbuf_printf(struct textbuf *b, const char *fmt, ...)
{
    va_list ap;
    int need;
    if (b->failed)
        return;
    for (;;) {
        size_t room = b->cap - b->len;
        va_start(ap, fmt);
        need = vsnprintf(b->s ? b->s + b->len : NULL, room, fmt, ap);
        va_end(ap);
        if (need < 0) {
            b->failed = 1;
            return;
        }
        if ((size_t)need < room) {
            b->len += (size_t)need;
            return;
        }
        {
            size_t cap = b->cap ? b->cap : 256;
            char *s;
            while (cap - b->len <= (size_t)need)
                cap *= 2;
            s = util_realloc(b->s, cap, 1);
            if (!s) {
                b->failed = 1;
                return;
            }
            b->s = s;
            b->cap = cap;
        }
    }
}

void textbuf_free(struct textbuf *b)
{
    free(b->s);
    b->s = NULL;
    b->len = b->cap = 0;
}

enum util_number util_parse_double(const char *s, double *x)
{
    char *end;
    errno = 0;
    *x = strtod(s, &end);
    if (end == s || *end != '\0')
        return UTIL_NUMBER_BAD;
    if (!isfinite(*x))
        return UTIL_NUMBER_INFINITE;
    /* strtod sets ERANGE on overflow (caught above) and on underflow, to a
     * subnormal or to 0; an exact 0 ("0", "-0e5") sets nothing */
    if ((*x != 0 && fabs(*x) < DBL_MIN) || (*x == 0 && errno == ERANGE))
        return UTIL_NUMBER_SUBNORMAL;
    return UTIL_NUMBER_OK;
}

void util_format_double(char *out, size_t size, double x)
{
    int prec;
    for (prec = 15; prec <= 17; prec++) {
        snprintf(out, size, "%.*g", prec, x);
        if (strtod(out, NULL) == x)
            return;
    }
}

size_t util_edit_distance(const char *a, const char *b)
{
    size_t la = strlen(a), lb = strlen(b), i, j;
    size_t *row = util_calloc(lb + 1, sizeof *row), d;
    if (!row)
        return (size_t)-1;
    for (j = 0; j <= lb; j++)
        row[j] = j;
    for (i = 1; i <= la; i++) {
        size_t diag = row[0];
        row[0] = i;
        for (j = 1; j <= lb; j++) {
            size_t up = row[j];
            size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
            size_t best = diag + cost;
            if (up + 1 < best)
                best = up + 1;
            if (row[j - 1] + 1 < best)
                best = row[j - 1] + 1;
            row[j] = best;
            diag = up;
        }
    }
    d = row[lb];
    free(row);
    return d;
}

double util_wrap(double x, double lo, double hi)
{
    double l = hi - lo;
    if (x >= lo && x < hi)
        return x;
    x = lo + fmod(x - lo, l);
    if (x < lo)
        x += l;
    /* fmod can round up to exactly hi */
    return x >= hi ? lo : x;
}

int util_fsync_path(const char *path)
{
    int fd = open(path, O_RDONLY), rc = 0;
    if (fd < 0)
        return -1;
    if (fsync(fd) != 0 && errno != EINVAL)
        rc = -1;
    close(fd);
    return rc;
}

void util_roff(FILE *f, const char *s)
{
    int start = 1;
    for (; *s; s++) {
        if (start && (*s == '.' || *s == '\''))
            fputs("\\&", f);
        start = *s == '\n';
        if (*s == '\\')
            fputs("\\e", f);
        else if (*s == '-')
            fputs("\\-", f);
        else
            fputc(*s, f);
    }
}

FILE *util_fopen_regular(const char *path, const char *mode)
{
    struct stat st;
    int fd = open(path, O_RDONLY | O_NONBLOCK), flags;
    FILE *f;
    if (fd < 0)
        return NULL;
    if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        int e = S_ISDIR(st.st_mode) ? EISDIR : EINVAL;
        close(fd);
        errno = e;
        return NULL;
    }
    /* a regular file's reads never block: the flag only kept a FIFO's open from waiting */
    if ((flags = fcntl(fd, F_GETFL)) >= 0)
        (void)fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);
    if (!(f = fdopen(fd, mode)))
        close(fd);
    return f;
}

const char *util_open_error(int err)
{
    return err == EINVAL ? "not a regular file (a FIFO, socket or device is never read: it could wait forever)"
                         : strerror(err);
}

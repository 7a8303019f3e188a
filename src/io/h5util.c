/** @file h5util.c
 * HDF5 helpers shared by the writers, the checkpoint and the readers
 * (h5util.h). */
#include "dem2d/h5util.h"

#include <errno.h>
#include <fcntl.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "dem2d/crc32c.h"
#include "dem2d/util.h"

void h5util_init(void)
{
    H5dont_atexit();
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
}

int h5util_attr_string(hid_t loc, const char *name, const char *value)
{
    hid_t t = H5Tcopy(H5T_C_S1), sp = H5Screate(H5S_SCALAR), a;
    herr_t st = -1;
    H5Tset_size(t, H5T_VARIABLE);
    H5Tset_cset(t, H5T_CSET_UTF8);
    a = H5Acreate2(loc, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
    if (a >= 0) {
        st = H5Awrite(a, t, &value);
        H5Aclose(a);
    }
    H5Sclose(sp);
    H5Tclose(t);
    return st < 0 ? -1 : 0;
}

int h5util_attr_fixed_string(hid_t loc, const char *name, const char *value)
{
    hid_t t = H5Tcopy(H5T_C_S1), sp = H5Screate(H5S_SCALAR), a;
    herr_t st = -1;
    H5Tset_size(t, strlen(value) + 1);
    H5Tset_strpad(t, H5T_STR_NULLTERM);
    H5Tset_cset(t, H5T_CSET_UTF8);
    a = H5Acreate2(loc, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
    if (a >= 0) {
        st = H5Awrite(a, t, value);
        H5Aclose(a);
    }
    H5Sclose(sp);
    H5Tclose(t);
    return st < 0 ? -1 : 0;
}

int h5util_attr_scalar(hid_t loc, const char *name, hid_t type, const void *value)
{
    hid_t sp = H5Screate(H5S_SCALAR), a = H5Acreate2(loc, name, type, sp, H5P_DEFAULT, H5P_DEFAULT);
    herr_t st = -1;
    if (a >= 0) {
        st = H5Awrite(a, type, value);
        H5Aclose(a);
    }
    H5Sclose(sp);
    return st < 0 ? -1 : 0;
}

/* The attribute, open, when it holds one value of that type class and, a
 * string, of fixed length (a file is not trusted: an array would be read
 * past the caller's variable, and a variable-length string sends libhdf5
 * into its global heap, whose reader a crafted file crashes). */
static hid_t open_attr(hid_t loc, const char *name, H5T_class_t cls)
{
    hid_t a, sp, t;
    int ok;
    if (H5Aexists(loc, name) <= 0 || (a = H5Aopen(loc, name, H5P_DEFAULT)) < 0)
        return -1;
    sp = H5Aget_space(a);
    t = H5Aget_type(a);
    ok = sp >= 0 && t >= 0 && H5Sget_simple_extent_npoints(sp) == 1 && H5Tget_class(t) == cls &&
         (cls != H5T_STRING || H5Tis_variable_str(t) == 0);
    if (sp >= 0)
        H5Sclose(sp);
    if (t >= 0)
        H5Tclose(t);
    if (!ok) {
        H5Aclose(a);
        return -1;
    }
    return a;
}

int h5util_read_attr_ll(hid_t loc, const char *name, long long *v)
{
    hid_t a = open_attr(loc, name, H5T_INTEGER);
    herr_t st;
    if (a < 0)
        return -1;
    st = H5Aread(a, H5T_NATIVE_LLONG, v);
    H5Aclose(a);
    return st < 0 ? -1 : 0;
}

char *h5util_read_attr_string(hid_t loc, const char *name)
{
    hid_t a, t, mt = -1, file;
    hsize_t bytes = 0;
    size_t width = 0;
    char *v = NULL;
    if ((a = open_attr(loc, name, H5T_STRING)) < 0)
        return NULL;
    t = H5Aget_type(a);
    file = H5Iget_file_id(a);
    if (t >= 0 && file >= 0 && H5Fget_filesize(file, &bytes) >= 0)
        width = H5Tget_size(t);
    /* its length, like any size a file states, within the file */
    if (width > 0 && width <= bytes && (mt = H5Tcopy(H5T_C_S1)) >= 0 && H5Tset_size(mt, width) >= 0 &&
        H5Tset_strpad(mt, H5T_STR_NULLPAD) >= 0 && H5Tset_cset(mt, H5Tget_cset(t)) >= 0 &&
        (v = util_calloc(width + 1, 1)) && H5Aread(a, mt, v) < 0) {
        free(v);
        v = NULL;
    }
    if (mt >= 0)
        H5Tclose(mt);
    if (file >= 0)
        H5Fclose(file);
    if (t >= 0)
        H5Tclose(t);
    H5Aclose(a);
    return v;
}

/* The dataset at a path of groups, or -1 (no error printed: every link on
 * the way is checked first). */
static hid_t open_path(hid_t loc, const char *path)
{
    char buf[1024];
    size_t k, len = strlen(path);
    if (len >= sizeof buf)
        return -1;
    memcpy(buf, path, len + 1);
    for (k = 0; k <= len; k++)
        if (buf[k] == '/' || buf[k] == '\0') {
            char keep = buf[k];
            buf[k] = '\0';
            if (H5Lexists(loc, buf, H5P_DEFAULT) <= 0)
                return -1;
            buf[k] = keep;
        }
    return H5Dopen2(loc, path, H5P_DEFAULT);
}

long long h5util_length(hid_t loc, const char *path)
{
    hid_t d = open_path(loc, path), sp;
    hsize_t dims[1];
    long long n = -1;
    if (d < 0)
        return -1;
    sp = H5Dget_space(d);
    if (H5Sget_simple_extent_ndims(sp) == 1 && H5Sget_simple_extent_dims(sp, dims, NULL) >= 0)
        n = (long long)dims[0];
    H5Sclose(sp);
    H5Dclose(d);
    return n;
}

int h5util_read(hid_t loc, const char *path, hid_t mem_type, size_t n, void *data)
{
    hid_t d = open_path(loc, path), sp;
    hsize_t dims[1];
    int err = 0;
    if (d < 0)
        return -1;
    {
        /* the stored type must be the one asked for (byte order aside): no
         * silent conversion of a double into an integer or back */
        hid_t t = H5Dget_type(d);
        err |= t < 0 || H5Tget_class(t) != H5Tget_class(mem_type) || H5Tget_size(t) != H5Tget_size(mem_type) ||
               (H5Tget_class(mem_type) == H5T_INTEGER && H5Tget_sign(t) != H5Tget_sign(mem_type));
        if (t >= 0)
            H5Tclose(t);
    }
    sp = H5Dget_space(d);
    err |= H5Sget_simple_extent_ndims(sp) != 1 || H5Sget_simple_extent_dims(sp, dims, NULL) < 0;
    err |= !err && dims[0] != (hsize_t)n;
    if (!err && n > 0 && data)
        err |= H5Dread(d, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0;
    H5Sclose(sp);
    H5Dclose(d);
    return err ? -1 : 0;
}

/* A finished temporary file takes its final name: rename, then fsync of
 * the directory; on failure the temporary file goes. */
static int publish(const char *tmp_path, const char *final_path, const char *dir, const char *what)
{
    if (rename(tmp_path, final_path) != 0) {
        DEM2D_ERROR("%s: cannot rename the finished %s: %s", final_path, what, strerror(errno));
        unlink(tmp_path);
        return DEM2D_ERUN;
    }
    util_fsync_path(dir);
    return DEM2D_OK;
}

/* ----------------------------------------------------------- sum block */

/* The sum block as written: its text, NUL-padded to H5UTIL_SUM_BYTES. */
static void sum_block(char *block, long long length, uint32_t crc)
{
    memset(block, 0, H5UTIL_SUM_BYTES);
    snprintf(block, H5UTIL_SUM_BYTES, "%s\nlength %lld\ncrc32c %08lx\n", H5UTIL_SUM_MAGIC, length,
             (unsigned long)crc);
}

/* Read n bytes at offset (short only at the end of the file); -1 on error. */
static ssize_t read_at(int fd, void *buf, size_t n, off_t offset)
{
    size_t done = 0;
    while (done < n) {
        ssize_t r = pread(fd, (char *)buf + done, n - done, offset + (off_t)done);
        if (r < 0 && errno == EINTR)
            continue;
        if (r < 0)
            return -1;
        if (r == 0)
            break;
        done += (size_t)r;
    }
    return (ssize_t)done;
}

/* The CRC-32C of bytes [H5UTIL_SUM_BYTES, length) of fd, streamed in
 * blocks of 1 MiB; 0, or -1 on a read error or a file shorter than length. */
static int crc_of_file(int fd, long long length, uint32_t *crc)
{
    enum { BLOCK = 1 << 20 };
    struct crc32c *c = malloc(sizeof *c);
    unsigned char *buf = malloc(BLOCK);
    long long at = H5UTIL_SUM_BYTES;
    int rc = 0;
    if (!c || !buf) {
        free(c);
        free(buf);
        errno = ENOMEM;
        return -1;
    }
    crc32c_init(c);
    while (at < length && rc == 0) {
        size_t want = length - at < BLOCK ? (size_t)(length - at) : BLOCK;
        ssize_t got = read_at(fd, buf, want, (off_t)at);
        if (got != (ssize_t)want) {
            if (got >= 0)
                errno = EIO;
            rc = -1;
            break;
        }
        crc32c_update(c, buf, want);
        at += (long long)want;
    }
    *crc = crc32c_value(c);
    free(c);
    free(buf);
    return rc;
}

/* Write bytes [0, n) of buf at offset 0; -1 on error. */
static int write_all(int fd, const void *buf, size_t n)
{
    size_t done = 0;
    while (done < n) {
        ssize_t w = pwrite(fd, (const char *)buf + done, n - done, (off_t)done);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0) {
            if (w == 0)
                errno = ENOSPC;
            return -1;
        }
        done += (size_t)w;
    }
    return 0;
}

/* The sum block of a closed HDF5 file: the CRC of its bytes after the
 * block (in the page cache, just written), the block written in front of
 * them, then fsync. */
static int seal(const char *path)
{
    struct stat st;
    char block[H5UTIL_SUM_BYTES];
    uint32_t crc;
    int fd = open(path, O_RDWR), err;
    if (fd < 0)
        return -1;
    err = fstat(fd, &st) != 0 || st.st_size < H5UTIL_SUM_BYTES || crc_of_file(fd, (long long)st.st_size, &crc) != 0;
    if (!err) {
        sum_block(block, (long long)st.st_size, crc);
        err = write_all(fd, block, sizeof block) != 0 || fsync(fd) != 0;
    }
    if (close(fd) != 0)
        err = 1;
    return err ? -1 : 0;
}

/* The length and CRC a sum block states; -1 when it is not one, exactly as
 * sum_block writes it (any other byte of the block, padding included, is
 * damage). */
static int parse_sum_block(const char *block, long long *length, uint32_t *crc)
{
    char again[H5UTIL_SUM_BYTES];
    unsigned long c;
    size_t m = strlen(H5UTIL_SUM_MAGIC);
    if (memchr(block, '\0', H5UTIL_SUM_BYTES) == NULL || strncmp(block, H5UTIL_SUM_MAGIC "\n", m + 1) != 0)
        return -1;
    if (sscanf(block + m, "\nlength %lld\ncrc32c %8lx\n", length, &c) != 2 || c > 0xFFFFFFFFul)
        return -1;
    *crc = (uint32_t)c;
    sum_block(again, *length, *crc);
    return memcmp(again, block, H5UTIL_SUM_BYTES) == 0 ? 0 : -1;
}

int h5util_verify(const char *path, char *why, size_t size)
{
    char block[H5UTIL_SUM_BYTES];
    struct stat st;
    long long length = 0;
    uint32_t stored = 0, crc = 0;
    /* O_NONBLOCK: a FIFO's open would wait for a writer */
    int fd = open(path, O_RDONLY | O_NONBLOCK), rc = -1;
    if (fd < 0) {
        snprintf(why, size, "cannot open: %s", strerror(errno));
        return -1;
    }
    if (fstat(fd, &st) != 0)
        snprintf(why, size, "cannot read: %s", strerror(errno));
    else if (!S_ISREG(st.st_mode))
        snprintf(why, size, "it is not a regular file (a FIFO, socket or device is never read)");
    else if (st.st_size < H5UTIL_SUM_BYTES || read_at(fd, block, sizeof block, 0) != (ssize_t)sizeof block ||
             strncmp(block, H5UTIL_SUM_MAGIC "\n", strlen(H5UTIL_SUM_MAGIC) + 1) != 0)
        snprintf(why, size, "no dem2d sum block (damaged, or written by a dem2d older than the sum blocks of "
                            "checkpoint format 3, whose files cannot be verified)");
    else if (parse_sum_block(block, &length, &stored) != 0)
        snprintf(why, size, "its sum block is damaged");
    else if (length != (long long)st.st_size)
        snprintf(why, size, "it holds %lld bytes where its sum block says %lld (truncated or extended)",
                 (long long)st.st_size, length);
    else if (crc_of_file(fd, length, &crc) != 0)
        snprintf(why, size, "cannot read: %s", strerror(errno));
    else if (crc != stored)
        snprintf(why, size, "its bytes do not match their checksum (CRC-32C %08lx, the sum block says %08lx)",
                 (unsigned long)crc, (unsigned long)stored);
    else
        rc = 0;
    close(fd);
    return rc;
}

hid_t h5util_open_verified(const char *path, char *why, size_t size)
{
    hid_t f;
    if (h5util_verify(path, why, size) != 0)
        return -1;
    if ((f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT)) < 0)
        snprintf(why, size, "its checksum matches, but HDF5 cannot open it (not an HDF5 file)");
    return f;
}

/* A file-creation property list that leaves room for the sum block. */
static hid_t sum_fcpl(void)
{
    hid_t fcpl = H5Pcreate(H5P_FILE_CREATE);
    if (fcpl >= 0 && H5Pset_userblock(fcpl, H5UTIL_SUM_BYTES) < 0) {
        H5Pclose(fcpl);
        return -1;
    }
    return fcpl;
}

hid_t h5util_create_file(const char *tmp_path)
{
    hid_t fcpl = sum_fcpl(), f = -1;
    if (fcpl >= 0) {
        f = H5Fcreate(tmp_path, H5F_ACC_TRUNC, fcpl, H5P_DEFAULT);
        H5Pclose(fcpl);
    }
    return f;
}

int h5util_finish_file(hid_t file, const char *tmp_path, const char *final_path, const char *dir, const char *what)
{
    errno = 0;
    if (H5Fclose(file) < 0 || seal(tmp_path) != 0) {
        DEM2D_ERROR("%s: writing the %s failed (%s): %s", final_path, what, h5util_cause(errno),
                    errno ? strerror(errno) : "HDF5 write error");
        unlink(tmp_path);
        return DEM2D_ERUN;
    }
    return publish(tmp_path, final_path, dir, what);
}

/* An in-memory file, new (path NULL: named name) or read whole from path:
 * the core driver, growing by 1 MiB, with no backing store, so the library
 * writes nothing to disk. */
static hid_t core_file(const char *name, const char *path)
{
    hid_t fapl = H5Pcreate(H5P_FILE_ACCESS), fcpl = path ? H5P_DEFAULT : sum_fcpl(), f = -1;
    if (fapl >= 0 && fcpl >= 0 && H5Pset_fapl_core(fapl, (size_t)1 << 20, 0) >= 0)
        f = path ? H5Fopen(path, H5F_ACC_RDWR, fapl) : H5Fcreate(name, H5F_ACC_TRUNC, fcpl, fapl);
    if (fapl >= 0)
        H5Pclose(fapl);
    if (fcpl >= 0 && fcpl != H5P_DEFAULT)
        H5Pclose(fcpl);
    return f;
}

hid_t h5util_create_memory(const char *name)
{
    return core_file(name, NULL);
}

hid_t h5util_open_memory(const char *path, char *why, size_t size)
{
    hid_t f;
    if (h5util_verify(path, why, size) != 0)
        return -1;
    if ((f = core_file(NULL, path)) < 0)
        snprintf(why, size, "its checksum matches, but HDF5 cannot open it (not an HDF5 file)");
    return f;
}

int h5util_write_image(hid_t f, const char *tmp_path, const char *final_path, const char *dir, const char *what)
{
    ssize_t size;
    char *buf = NULL;
    int fd = -1, err = 0;
    struct crc32c *c = NULL;
    /* the image starts at HDF5's base address, after the user block: the
     * sum block goes in front of it, as seal() puts it in front of a file */
    if (H5Fflush(f, H5F_SCOPE_GLOBAL) < 0 || (size = H5Fget_file_image(f, NULL, 0)) <= 0 ||
        !(buf = malloc(H5UTIL_SUM_BYTES + (size_t)size)) ||
        H5Fget_file_image(f, buf + H5UTIL_SUM_BYTES, (size_t)size) != size || !(c = malloc(sizeof *c))) {
        DEM2D_ERROR("%s: building the %s in memory failed", final_path, what);
        free(buf);
        return DEM2D_ERUN;
    }
    crc32c_init(c);
    crc32c_update(c, buf + H5UTIL_SUM_BYTES, (size_t)size);
    sum_block(buf, H5UTIL_SUM_BYTES + (long long)size, crc32c_value(c));
    free(c);
    if ((fd = open(tmp_path, O_WRONLY | O_CREAT | O_TRUNC, 0666)) < 0 ||
        write_all(fd, buf, H5UTIL_SUM_BYTES + (size_t)size) != 0 || fsync(fd) != 0)
        err = 1;
    if (fd >= 0 && close(fd) != 0 && !err)
        err = 1;
    free(buf);
    if (err) {
        DEM2D_ERROR("%s: writing the %s failed (%s): %s", final_path, what, h5util_cause(errno), strerror(errno));
        unlink(tmp_path);
        return DEM2D_ERUN;
    }
    return publish(tmp_path, final_path, dir, what);
}

int h5util_fits(hid_t file, hssize_t n, size_t size)
{
    hsize_t bytes = 0;
    if (n < 0 || size == 0 || H5Fget_filesize(file, &bytes) < 0)
        return 0;
    return (hsize_t)n <= bytes / size;
}

/* ------------------------------------------------------------- sizes */

struct sizes_ctx {
    hsize_t file_bytes;
    char *why;
    size_t size;
    int bad;
    int read_whole;
};

/* Every stored chunk holds what dem2d writes: the chunk's values, and a
 * Fletcher-32 sum (4 bytes) when the dataset has that filter, which is the
 * only one dem2d uses. libhdf5 1.10 copies a chunk's logical size out of a
 * buffer of its stored size (tests/fuzz/libhdf5/), so a chunk stored in
 * fewer bytes is damage, not something to read. 1 if bad. */
static int check_chunk_bytes(hid_t d, hid_t sp, hid_t dcpl, const char *name, hsize_t chunk_bytes, hsize_t n_chunks,
                             struct sizes_ctx *v)
{
    int k, n_filters = H5Pget_nfilters(dcpl);
    hsize_t i, want = chunk_bytes;
    for (k = 0; k < n_filters; k++) {
        unsigned flags, cd[8];
        size_t n_cd = 8;
        char fname[64];
        if (H5Pget_filter2(dcpl, (unsigned)k, &flags, &n_cd, cd, sizeof fname, fname, NULL) != H5Z_FILTER_FLETCHER32) {
            snprintf(v->why, v->size, "%s is stored through a filter dem2d does not use", name);
            return 1;
        }
        want += 4;
    }
    for (i = 0; i < n_chunks; i++) {
        hsize_t offset[H5S_MAX_RANK], size = 0;
        haddr_t addr;
        unsigned mask = 0;
        if (H5Dget_chunk_info(d, sp, i, offset, &mask, &addr, &size) < 0 || size != want || mask != 0) {
            snprintf(v->why, v->size, "%s has a chunk stored in %llu bytes, not the %llu its values take", name,
                     (unsigned long long)size, (unsigned long long)want);
            return 1;
        }
    }
    return 0;
}

/* One dataset's extent, chunks and storage against the file's length. */
static herr_t check_one(hid_t obj, const char *name, const H5O_info_t *info, void *op_data)
{
    struct sizes_ctx *v = op_data;
    hid_t d, sp, t, dcpl;
    hssize_t n;
    size_t elem;
    if (info->type != H5O_TYPE_DATASET)
        return 0;
    if ((d = H5Dopen2(obj, name, H5P_DEFAULT)) < 0) {
        snprintf(v->why, v->size, "%s cannot be opened", name);
        v->bad = 1;
        return 1;
    }
    sp = H5Dget_space(d);
    t = H5Dget_type(d);
    dcpl = H5Dget_create_plist(d);
    n = sp >= 0 ? H5Sget_simple_extent_npoints(sp) : -1;
    elem = t >= 0 ? H5Tget_size(t) : 0;
    v->bad = 1;
    if (n < 0 || elem == 0 || dcpl < 0)
        snprintf(v->why, v->size, "%s has no readable extent or type", name);
    else if ((hsize_t)n > v->file_bytes / elem)
        snprintf(v->why, v->size, "%s holds %lld values of %zu bytes, more than the file's %llu bytes", name,
                 (long long)n, elem, (unsigned long long)v->file_bytes);
    else if (H5Pget_layout(dcpl) == H5D_CHUNKED) {
        /* a chunk is allocated whole when it is read: it must fit the file
         * too. And every chunk is stored: HDF5 reads one its index lacks as
         * fill values (zeros), and dem2d writes every value. */
        hsize_t chunk[H5S_MAX_RANK], dims[H5S_MAX_RANK], values = 1, want = 1, have = 0;
        int k, rank = H5Pget_chunk(dcpl, H5S_MAX_RANK, chunk);
        v->bad = rank < 1 || H5Sget_simple_extent_ndims(sp) != rank || H5Sget_simple_extent_dims(sp, dims, NULL) < 0;
        for (k = 0; k < rank && !v->bad; k++) {
            v->bad = chunk[k] == 0 || chunk[k] > v->file_bytes / elem / values;
            values *= v->bad ? 1 : chunk[k];
            want *= v->bad ? 1 : (dims[k] + chunk[k] - 1) / chunk[k];
        }
        if (v->bad)
            snprintf(v->why, v->size, "%s is stored in chunks of more values than the file's %llu bytes can hold",
                     name, (unsigned long long)v->file_bytes);
        else if (n > 0 && (H5Dget_num_chunks(d, sp, &have) < 0 || have != want)) { /* (1.10 refuses H5S_ALL) */
            snprintf(v->why, v->size, "%s has %llu of its %llu chunks stored (the others would read as zeros)", name,
                     (unsigned long long)have, (unsigned long long)want);
            v->bad = 1;
        } else if (n > 0)
            v->bad = check_chunk_bytes(d, sp, dcpl, name, values * elem, have, v);
    } else if (H5Pget_layout(dcpl) == H5D_CONTIGUOUS) {
        /* stored whole: its storage is its extent (none would read as zeros) */
        hsize_t stored = H5Dget_storage_size(d);
        v->bad = n > 0 && stored != (hsize_t)n * elem;
        if (v->bad)
            snprintf(v->why, v->size, "%s holds %lld values of %zu bytes in %llu bytes of storage", name,
                     (long long)n, elem, (unsigned long long)stored);
    } else /* compact (or virtual): dem2d writes none, and libhdf5 1.10 reads a compact one's extent past
            * its stored bytes (tests/fuzz/libhdf5/) */
        snprintf(v->why, v->size, "%s is stored in a layout dem2d does not write (compact or virtual)", name);
    if (!v->bad && v->read_whole && n > 0) {
        /* sized above: reading it checks each chunk's Fletcher-32 sum */
        void *buf = util_calloc((size_t)n, elem);
        if (!buf || H5Dread(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0) {
            snprintf(v->why, v->size, "%s cannot be read whole (a chunk's Fletcher-32 sum does not match)", name);
            v->bad = 1;
        }
        free(buf);
    }
    if (dcpl >= 0)
        H5Pclose(dcpl);
    if (t >= 0)
        H5Tclose(t);
    if (sp >= 0)
        H5Sclose(sp);
    H5Dclose(d);
    return v->bad ? 1 : 0;
}

int h5util_check_sizes(hid_t file, int read_whole, char *why, size_t size)
{
    struct sizes_ctx v;
    v.why = why;
    v.size = size;
    v.bad = 0;
    v.read_whole = read_whole;
    if (H5Fget_filesize(file, &v.file_bytes) < 0) {
        snprintf(why, size, "its length cannot be read");
        return -1;
    }
    if (H5Ovisit(file, H5_INDEX_NAME, H5_ITER_NATIVE, check_one, &v) < 0 && !v.bad) {
        snprintf(why, size, "its groups cannot be read whole");
        v.bad = 1;
    }
    return v.bad ? -1 : 0;
}

int h5util_reserve(size_t bytes, const char *path, const char *what)
{
    size_t margin = (size_t)3 << 20, want = bytes > (SIZE_MAX - margin) / 2 ? SIZE_MAX : margin + bytes + bytes / 2;
    void *p = want == SIZE_MAX ? NULL : malloc(want);
    if (!p) {
        DEM2D_ERROR("%s: the %s is not written: out of memory (%.3g MB for its data and HDF5's buffers could not "
                    "be had)", path, what, (double)want / 1048576.0);
        return DEM2D_ERUN;
    }
    free(p);
    return DEM2D_OK;
}

const char *h5util_cause(int err)
{
    return err == ENOMEM ? "out of memory" : "disk full?";
}

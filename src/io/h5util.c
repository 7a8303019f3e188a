/** @file h5util.c
 * HDF5 helpers shared by the writers, the checkpoint and the readers
 * (h5util.h). */
#include "dem2d/h5util.h"

#include <errno.h>
#include <fcntl.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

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

/* The attribute, open, when it holds one value of that type class (a file
 * is not trusted: an array would be read past the caller's variable). */
static hid_t open_attr(hid_t loc, const char *name, H5T_class_t cls)
{
    hid_t a, sp, t;
    int ok;
    if (H5Aexists(loc, name) <= 0 || (a = H5Aopen(loc, name, H5P_DEFAULT)) < 0)
        return -1;
    sp = H5Aget_space(a);
    t = H5Aget_type(a);
    ok = sp >= 0 && t >= 0 && H5Sget_simple_extent_npoints(sp) == 1 && H5Tget_class(t) == cls &&
         (cls != H5T_STRING || H5Tis_variable_str(t) > 0);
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
    hid_t a, t;
    char *v = NULL, *copy = NULL;
    if ((a = open_attr(loc, name, H5T_STRING)) < 0)
        return NULL;
    t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, H5T_VARIABLE);
    H5Tset_cset(t, H5T_CSET_UTF8); /* as h5util_attr_string writes them */
    if (H5Aread(a, t, &v) >= 0 && v) {
        copy = util_strdup(v);
        H5free_memory(v);
    }
    H5Tclose(t);
    H5Aclose(a);
    return copy;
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
    if (!err && n > 0)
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

hid_t h5util_create_file(const char *tmp_path)
{
    return H5Fcreate(tmp_path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
}

int h5util_finish_file(hid_t file, const char *tmp_path, const char *final_path, const char *dir, const char *what)
{
    errno = 0;
    if (H5Fclose(file) < 0 || util_fsync_path(tmp_path) != 0) {
        DEM2D_ERROR("%s: writing the %s failed (disk full?): %s", final_path, what,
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
    hid_t fapl = H5Pcreate(H5P_FILE_ACCESS), f = -1;
    if (fapl < 0)
        return -1;
    if (H5Pset_fapl_core(fapl, (size_t)1 << 20, 0) >= 0)
        f = path ? H5Fopen(path, H5F_ACC_RDWR, fapl) : H5Fcreate(name, H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
    H5Pclose(fapl);
    return f;
}

hid_t h5util_create_memory(const char *name)
{
    return core_file(name, NULL);
}

hid_t h5util_open_memory(const char *path)
{
    return core_file(NULL, path);
}

int h5util_write_image(hid_t f, const char *tmp_path, const char *final_path, const char *dir, const char *what)
{
    ssize_t size;
    char *buf = NULL;
    size_t done = 0;
    int fd = -1, err = 0;
    if (H5Fflush(f, H5F_SCOPE_GLOBAL) < 0 || (size = H5Fget_file_image(f, NULL, 0)) <= 0 ||
        !(buf = malloc((size_t)size)) || H5Fget_file_image(f, buf, (size_t)size) != size) {
        DEM2D_ERROR("%s: building the %s in memory failed", final_path, what);
        free(buf);
        return DEM2D_ERUN;
    }
    if ((fd = open(tmp_path, O_WRONLY | O_CREAT | O_TRUNC, 0666)) < 0)
        err = 1;
    while (!err && done < (size_t)size) {
        ssize_t w = write(fd, buf + done, (size_t)size - done);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0) {
            if (w == 0)
                errno = ENOSPC;
            err = 1;
            break;
        }
        done += (size_t)w;
    }
    if (!err && fsync(fd) != 0)
        err = 1;
    if (fd >= 0 && close(fd) != 0 && !err)
        err = 1;
    free(buf);
    if (err) {
        DEM2D_ERROR("%s: writing the %s failed (disk full?): %s", final_path, what, strerror(errno));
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

/** @file h5util.h
 * The HDF5 helpers that the writers (snapshots, probes.h5), the checkpoint
 * and the readers of earlier runs share: attributes, one-dimensional
 * datasets, and files written under a temporary name and published
 * atomically (close, fsync, rename, fsync of the directory), so that a
 * killed run or a full disk never leaves a damaged file under a final name.
 *
 * Every file dem2d writes with these helpers starts with a sum block: the
 * first H5UTIL_SUM_BYTES bytes (an HDF5 user block, which HDF5 readers
 * skip) hold the text
 *
 *     dem2d sum 1
 *     length <bytes of the whole file>
 *     crc32c <8 hex digits: the CRC-32C of bytes 512 .. the end>
 *
 * NUL-padded. It is written after the HDF5 library has closed the file and
 * before the rename; a reader verifies the length and the sum (and that the
 * block is exactly as written) before HDF5 reads a byte, so that one flipped
 * bit anywhere, in data or in HDF5's own metadata, is found.
 *
 * Every function returns 0 (or a valid id) on success and reports nothing:
 * the caller names the file in its message.
 */
#ifndef DEM2D_H5UTIL_H
#define DEM2D_H5UTIL_H

#include <stddef.h>
#include <hdf5.h>

/** The sum block: its size (the HDF5 user block) and its first line. */
#define H5UTIL_SUM_BYTES 512
#define H5UTIL_SUM_MAGIC "dem2d sum 1"

/** Call before anything else of HDF5: no automatic error printing, and no
 * clean-up at exit (a file whose close failed on a full disk stays in the
 * library's table, and its clean-up at exit would touch it again). */
void h5util_init(void);

/** Can n elements of size bytes be the data of a dataset of this file?
 * (dem2d compresses nothing, so they cannot take more than the file does:
 * a larger extent is a damaged or crafted file, never to be allocated.) */
int h5util_fits(hid_t file, hssize_t n, size_t size);

/** Every dataset of the file against the file's length, before anything is
 * allocated for one: its extent and its chunks (each allocated whole on
 * reading) within the file's bytes; and its storage complete, every chunk
 * of the extent in the chunk index or, stored whole, extent times element
 * size (HDF5 would read what is missing as zeros). With read_whole, each
 * dataset is then read whole once its sizes passed (which checks its
 * chunks' Fletcher-32 sums). 0, or -1 with the dataset and what is wrong
 * in why. */
int h5util_check_sizes(hid_t file, int read_whole, char *why, size_t size);

/** The sum block of the file at path against its bytes (open(2) and reads
 * in blocks of 1 MiB, no HDF5): 0, or -1 with what is wrong in why
 * (missing, damaged, the length, the checksum, or a read error). */
int h5util_verify(const char *path, char *why, size_t size);
/** h5util_verify, then the file opened read-only; negative (why says why)
 * on failure. */
hid_t h5util_open_verified(const char *path, char *why, size_t size);

/** A UTF-8 string attribute (variable length, as h5py reads it as str) / of
 * fixed length (what h5util_read_attr_string reads) / a scalar attribute
 * of a native type; 0 or -1. */
int h5util_attr_string(hid_t loc, const char *name, const char *value);
int h5util_attr_fixed_string(hid_t loc, const char *name, const char *value);
int h5util_attr_scalar(hid_t loc, const char *name, hid_t type, const void *value);
/** Read a scalar integer attribute; 0, or -1 when it is missing, unreadable,
 * not an integer or not a single value. */
int h5util_read_attr_ll(hid_t loc, const char *name, long long *v);
/** Read a string attribute as a new string (to free), NULL when missing or
 * not a single fixed-length string no longer than the file. Variable-length
 * strings are not read: libhdf5 1.10 reads them from its global heap with
 * the lengths the file states, and a crafted one crashes it. */
char *h5util_read_attr_string(hid_t loc, const char *name);

/** The length of the 1-D dataset at path (groups included, "a/b/c"); -1
 * when it is missing or not one-dimensional. */
long long h5util_length(hid_t loc, const char *path);
/** Read the 1-D dataset at path, which must hold exactly n elements of
 * mem_type's class, size and (integers) sign; 0, or -1 on any mismatch or
 * read error (a bad checksum). data NULL: only the check, nothing read. */
int h5util_read(hid_t loc, const char *path, hid_t mem_type, size_t n, void *data);

/** A new file at tmp_path (an id, negative on failure) with room for the
 * sum block, to be finished by h5util_finish_file: close, the sum block
 * written, fsync, rename to final_path, fsync of dir. On failure the
 * temporary file is removed. `what` names it in messages. */
hid_t h5util_create_file(const char *tmp_path);
int h5util_finish_file(hid_t file, const char *tmp_path, const char *final_path, const char *dir, const char *what);

/** An HDF5 file kept in memory (the core driver, no backing store), named
 * after the file it stands for: new, or read whole from path once its sum
 * block is verified (negative, why saying why, when it is not). */
hid_t h5util_create_memory(const char *name);
hid_t h5util_open_memory(const char *path, char *why, size_t size);
/** Write an in-memory file's bytes, its sum block filled in, to tmp_path,
 * fsync, rename to final_path and fsync dir, leaving it open; reports a
 * failure. */
int h5util_write_image(hid_t file, const char *tmp_path, const char *final_path, const char *dir, const char *what);

/** Before writing a file of about `bytes` bytes of data: take and give
 * back address space for them and libhdf5's own buffers (3 MiB and 1.5 times
 * the data; libhdf5 1.10 crashed writing a checkpoint with 2 MB less than
 * it needed), so that a lack of memory is found here, with a message
 * naming memory and `path`, and not inside libhdf5, which does not check
 * every allocation. DEM2D_ERUN when it cannot be had. */
int h5util_reserve(size_t bytes, const char *path, const char *what);
/** The likely cause of a failed write, for its message: "out of memory"
 * when errno says so, else "disk full?". */
const char *h5util_cause(int err);

#endif

/** @file crc32c.h
 * CRC-32C (Castagnoli: the reflected polynomial 0x82F63B78, initial value
 * and final xor 0xFFFFFFFF; iSCSI's and ext4's checksum), computed eight
 * bytes at a time with the slice-by-8 tables. The check value of the nine
 * bytes "123456789" is 0xE3069283. The tables live in the caller's struct
 * (8 KiB), built by crc32c_init: no global state.
 */
#ifndef DEM2D_CRC32C_H
#define DEM2D_CRC32C_H

#include <stddef.h>
#include <stdint.h>

/** A running CRC-32C and its tables. */
struct crc32c {
    uint32_t table[8][256];
    uint32_t state; /**< the running remainder, inverted */
};

/** The tables, and the CRC of the empty message (0). */
void crc32c_init(struct crc32c *c);
/** Extend the message by n bytes; any split of a message gives its CRC. */
void crc32c_update(struct crc32c *c, const void *data, size_t n);
/** The CRC-32C of the bytes given so far. */
uint32_t crc32c_value(const struct crc32c *c);

#endif

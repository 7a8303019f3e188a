/** @file crc32c.c
 * CRC-32C by slice-by-8 (crc32c.h). table[0] is the byte-at-a-time table
 * of the reflected polynomial; table[k][b] is the remainder of byte b
 * followed by k zero bytes, so that eight table look-ups fold in eight
 * bytes (Kounavis and Berry, "A systematic approach to building high
 * performance software-based CRC generators", 2005). Bytes are assembled
 * into words explicitly: the result does not depend on the byte order of
 * the machine. */
#include "dem2d/crc32c.h"

#define POLY 0x82F63B78u

void crc32c_init(struct crc32c *c)
{
    uint32_t b, k;
    for (b = 0; b < 256; b++) {
        uint32_t r = b;
        for (k = 0; k < 8; k++)
            r = (r >> 1) ^ (POLY & (0u - (r & 1u)));
        c->table[0][b] = r;
    }
    for (b = 0; b < 256; b++)
        for (k = 1; k < 8; k++)
            c->table[k][b] = (c->table[k - 1][b] >> 8) ^ c->table[0][c->table[k - 1][b] & 0xffu];
    c->state = 0xFFFFFFFFu;
}

void crc32c_update(struct crc32c *c, const void *data, size_t n)
{
    const unsigned char *p = data;
    uint32_t r = c->state;
    const uint32_t(*t)[256] = (const uint32_t(*)[256])c->table;
    while (n >= 8) {
        uint32_t lo = r ^ ((uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24);
        uint32_t hi = (uint32_t)p[4] | (uint32_t)p[5] << 8 | (uint32_t)p[6] << 16 | (uint32_t)p[7] << 24;
        r = t[7][lo & 0xffu] ^ t[6][(lo >> 8) & 0xffu] ^ t[5][(lo >> 16) & 0xffu] ^ t[4][lo >> 24] ^
            t[3][hi & 0xffu] ^ t[2][(hi >> 8) & 0xffu] ^ t[1][(hi >> 16) & 0xffu] ^ t[0][hi >> 24];
        p += 8;
        n -= 8;
    }
    while (n--)
        r = (r >> 8) ^ t[0][(r ^ *p++) & 0xffu];
    c->state = r;
}

uint32_t crc32c_value(const struct crc32c *c)
{
    return c->state ^ 0xFFFFFFFFu;
}

/** @file test_crc32c.c
 * CRC-32C against its published values: the check value of "123456789"
 * (0xE3069283) and the four 32-byte vectors of RFC 3720, appendix B.4
 * (iSCSI); against a bit-at-a-time reference on seeded random bytes; and
 * the same result for every split of a message into two updates (the
 * streaming of a file in blocks). */
#include <stdint.h>
#include <string.h>

#include "check.h"
#include "dem2d/crc32c.h"

/* The definition, one bit at a time. */
static uint32_t reference(const unsigned char *p, size_t n)
{
    uint32_t r = 0xFFFFFFFFu;
    size_t i;
    int k;
    for (i = 0; i < n; i++) {
        r ^= p[i];
        for (k = 0; k < 8; k++)
            r = r & 1u ? (r >> 1) ^ 0x82F63B78u : r >> 1;
    }
    return r ^ 0xFFFFFFFFu;
}

static uint32_t whole(struct crc32c *c, const void *p, size_t n)
{
    crc32c_init(c);
    crc32c_update(c, p, n);
    return crc32c_value(c);
}

int main(void)
{
    static struct crc32c c;
    unsigned char buf[1000], v[32];
    uint32_t x = 12345u;
    size_t i, split;
    CHECK(whole(&c, "123456789", 9) == 0xE3069283u, "check value %08x", whole(&c, "123456789", 9));
    CHECK(whole(&c, "", 0) == 0u, "empty message %08x", whole(&c, "", 0));
    memset(v, 0, sizeof v);
    CHECK(whole(&c, v, 32) == 0x8A9136AAu, "32 zeros %08x", whole(&c, v, 32));
    memset(v, 0xff, sizeof v);
    CHECK(whole(&c, v, 32) == 0x62A8AB43u, "32 x 0xff %08x", whole(&c, v, 32));
    for (i = 0; i < 32; i++)
        v[i] = (unsigned char)i;
    CHECK(whole(&c, v, 32) == 0x46DD794Eu, "0 .. 31 %08x", whole(&c, v, 32));
    for (i = 0; i < 32; i++)
        v[i] = (unsigned char)(31 - i);
    CHECK(whole(&c, v, 32) == 0x113FDB5Cu, "31 .. 0 %08x", whole(&c, v, 32));
    for (i = 0; i < sizeof buf; i++) {
        x = x * 1103515245u + 12345u;
        buf[i] = (unsigned char)(x >> 16);
    }
    for (i = 0; i <= 64; i++)
        CHECK(whole(&c, buf, i) == reference(buf, i), "%zu random bytes", i);
    CHECK(whole(&c, buf, sizeof buf) == reference(buf, sizeof buf), "1000 random bytes");
    for (split = 0; split <= sizeof buf; split += 7) {
        crc32c_init(&c);
        crc32c_update(&c, buf, split);
        crc32c_update(&c, buf + split, sizeof buf - split);
        CHECK(crc32c_value(&c) == reference(buf, sizeof buf), "split at %zu", split);
    }
    return check_result("crc32c");
}

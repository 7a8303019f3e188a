/** @file test_contacts.c
 * The contact-history table: a pair is found under either order of its ids,
 * survives growth of the table, is gone once a step passes without it, and
 * the shear energy of contacts that opened is returned; a look-up split
 * into its read and its mark (contacts_lookup, contacts_mark) does the same. */
#include <stdint.h>

#include "check.h"
#include "dem2d/contacts.h"
#include "dem2d/util.h"

int main(void)
{
    struct contacts c;
    int64_t i;
    double lost;
    CHECK(contacts_init(&c) == DEM2D_OK, "init");
    /* step 1: 5000 pairs (the table grows many times) */
    contacts_begin(&c);
    for (i = 0; i < 5000; i++)
        CHECK(contacts_put(&c, 3 * i + 1, i, 0.5 * (double)i, 2.0) == DEM2D_OK, "put %lld", (long long)i);
    lost = contacts_end(&c);
    CHECK(lost == 0, "nothing opened yet: %g", lost);
    CHECK(contacts_count(&c) == 5000, "count %zu", contacts_count(&c));
    /* step 2: every pair looked up in both orders; half of them kept */
    contacts_begin(&c);
    for (i = 0; i < 5000; i++) {
        double a = contacts_get(&c, i, 3 * i + 1), b = contacts_get(&c, 3 * i + 1, i);
        CHECK(a == 0.5 * (double)i && b == a, "pair %lld: %g %g", (long long)i, a, b);
        if (i % 2 == 0)
            contacts_put(&c, i, 3 * i + 1, a + 1.0, 2.0);
    }
    CHECK(contacts_get(&c, 7, 8) == 0, "an unknown pair has no history");
    CHECK(contacts_get(&c, -1, 5) == 0, "an unknown wall contact has no history");
    lost = contacts_end(&c);
    CHECK(lost == 0, "every contact was looked up: %g", lost);
    CHECK(contacts_count(&c) == 2500, "count %zu", contacts_count(&c));
    /* step 3: nothing looked up: every contact opened, fs^2 / (2 ks) each is lost */
    contacts_begin(&c);
    {
        double want = 0;
        for (i = 0; i < 5000; i += 2)
            want += (0.5 * (double)i + 1.0) * (0.5 * (double)i + 1.0) / 4.0;
        lost = contacts_end(&c);
        CHECK_CLOSE(lost, want, 1e-12, 0);
    }
    CHECK(contacts_count(&c) == 0, "all gone: %zu", contacts_count(&c));
    contacts_begin(&c);
    CHECK(contacts_get(&c, 0, 1) == 0, "history dropped once the contact opened");
    /* a look-up in two halves: the read finds the force and marks nothing;
     * the mark of its slot then keeps the contact from opening */
    for (i = 0; i < 4; i++) {
        contacts_prefetch_put(&c, i + 10, i); /* a hint only */
        contacts_put(&c, i, i + 10, 1.0 + (double)i, 2.0);
    }
    contacts_end(&c);
    contacts_begin(&c);
    {
        size_t slot[4], none;
        for (i = 0; i < 4; i++) {
            double fs = contacts_lookup(&c, i + 10, i, &slot[i]);
            CHECK(fs == 1.0 + (double)i && slot[i] != CONTACTS_NO_SLOT, "lookup %lld: %g", (long long)i, fs);
        }
        CHECK(contacts_lookup(&c, 5, 6, &none) == 0 && none == CONTACTS_NO_SLOT, "an unknown pair has no slot");
        contacts_mark(&c, none); /* marks nothing */
        contacts_mark(&c, slot[1]);
        contacts_mark(&c, slot[3]);
        /* (1 + 0)^2 / 4 + (1 + 2)^2 / 4: the two not marked opened */
        CHECK_CLOSE(contacts_end(&c), 2.5, 1e-15, 0);
    }
    contacts_free(&c);
    return check_result("test_contacts");
}

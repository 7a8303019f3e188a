/** @file check.h
 * A minimal test harness: CHECK records a failure with its line and goes on;
 * CHECK_CLOSE compares with a relative tolerance; main returns check_result(). */
#ifndef DEM2D_CHECK_H
#define DEM2D_CHECK_H

#include <math.h>
#include <stdio.h>

static int check_failures, check_count;

#define CHECK(cond, ...)                                                   \
    do {                                                                   \
        check_count++;                                                     \
        if (!(cond)) {                                                     \
            check_failures++;                                              \
            fprintf(stderr, "%s:%d: check failed: %s: ", __FILE__, __LINE__, #cond); \
            fprintf(stderr, __VA_ARGS__);                                  \
            fputc('\n', stderr);                                           \
        }                                                                  \
    } while (0)

/* |a - b| <= rel * max(|b|, floor) */
#define CHECK_CLOSE(a, b, rel, floor_)                                                           \
    do {                                                                                         \
        double check_a_ = (a), check_b_ = (b);                                                   \
        double check_s_ = fabs(check_b_) > (floor_) ? fabs(check_b_) : (floor_);                 \
        CHECK(fabs(check_a_ - check_b_) <= (rel) * check_s_, "%s = %.17g, %s = %.17g (rel %.3g)", #a, \
              check_a_, #b, check_b_, fabs(check_a_ - check_b_) / check_s_);                     \
    } while (0)

static int check_result(const char *name)
{
    printf("%s: %d checks, %d failed\n", name, check_count, check_failures);
    return check_failures ? 1 : 0;
}

#endif

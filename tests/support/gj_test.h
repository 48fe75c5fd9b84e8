/* Shared cmocka glue: one binary holds several groups, and each meson test
 * runs one group chosen by argv[1] (cmocka 1.1.5 prints a TAP plan per group,
 * and meson's TAP reader calls several plans in one run an error). */
#ifndef GJ_TEST_H
#define GJ_TEST_H

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <math.h>
#include <cmocka.h>

typedef struct {
    const char *name;
    const struct CMUnitTest *tests;
    size_t count;
} gj_test_group;

#define GJ_GROUP(name, array) {name, array, sizeof(array) / sizeof((array)[0])}

static inline int gj_test_main(int argc, char **argv, const gj_test_group *groups, size_t ngroups)
{
    if (argc < 2) {
        fprintf(stderr, "usage: %s GROUP   (groups:", argv[0]);
        for (size_t i = 0; i < ngroups; i++) fprintf(stderr, " %s", groups[i].name);
        fprintf(stderr, ")\n");
        return 2;
    }
    for (size_t i = 0; i < ngroups; i++)
        if (strcmp(argv[1], groups[i].name) == 0)
            return _cmocka_run_group_tests(groups[i].name, groups[i].tests, groups[i].count, NULL,
                                           NULL);
    fprintf(stderr, "%s: no test group named '%s'\n", argv[0], argv[1]);
    return 2;
}

#define GJ_TEST_MAIN(...)                                                          \
    int main(int argc, char **argv)                                                \
    {                                                                              \
        static const gj_test_group groups[] = {__VA_ARGS__};                       \
        return gj_test_main(argc, argv, groups, sizeof groups / sizeof groups[0]); \
    }

/* Whether long double arithmetic is extended at run time. Valgrind runs x87
 * long double at double precision, so a reference computed in long double
 * is then only a double one; GJ_LD_TOL(tol) loosens a tolerance that rests
 * on such a reference to 1e-9 there (still far below any real error). */
static inline int gj_long_double_extended(void)
{
    volatile long double one = 1.0L, tiny = 1.0L / 4294967296.0L / 4294967296.0L * 2.0L;
    return one + tiny != one; /* 2^-63: visible only with a 64-bit mantissa */
}
#define GJ_LD_TOL(tol) (gj_long_double_extended() || (tol) > 1e-9 ? (tol) : 1e-9)

/* |actual - expected| <= tol * max(1, |expected|) with a readable failure. */
#define gj_assert_close(actual, expected, tol)                                                 \
    do {                                                                                       \
        double gj_a_ = (actual), gj_e_ = (expected), gj_t_ = (tol);                            \
        double gj_s_ = fabs(gj_e_) > 1.0 ? fabs(gj_e_) : 1.0;                                  \
        if (!(fabs(gj_a_ - gj_e_) <= gj_t_ * gj_s_)) {                                         \
            print_error("%s = %.17g, expected %.17g (tolerance %.3g, off by %.3g)\n", #actual, \
                        gj_a_, gj_e_, gj_t_, fabs(gj_a_ - gj_e_));                             \
            fail();                                                                            \
        }                                                                                      \
    } while (0)

/* A call must fail with `code` and leave a message containing `needle`. */
#define gj_assert_fails(call, code, errmsg_expr, needle)                                   \
    do {                                                                                   \
        int gj_st_ = (call);                                                               \
        if (gj_st_ != (code)) {                                                            \
            print_error("%s returned %d, expected %d\n", #call, gj_st_, (int)(code));      \
            fail();                                                                        \
        }                                                                                  \
        const char *gj_m_ = (errmsg_expr);                                                 \
        if ((needle) != NULL && strstr(gj_m_, (needle)) == NULL) {                         \
            print_error("%s: message '%s' does not mention '%s'\n", #call, gj_m_, (needle)); \
            fail();                                                                        \
        }                                                                                  \
    } while (0)

#endif

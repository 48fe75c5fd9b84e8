/* GSL's error handler must never fire inside the library: it aborts the
 * host by default. This test installs a handler that records every call and
 * drives each module through valid, extreme and invalid inputs. */
#include "gj_test.h"
#include <granjet/granjet.h>
#include <gsl/gsl_errno.h>

static int handler_calls;
static char last_reason[256];

static void recording_handler(const char *reason, const char *file, int line, int gsl_errno)
{
    (void)gsl_errno;
    handler_calls++;
    snprintf(last_reason, sizeof last_reason, "%s (%s:%d)", reason, file, line);
}

static void no_gsl_error_anywhere(void **state)
{
    (void)state;
    gsl_set_error_handler(recording_handler);
    const double specials[] = {0.0, -0.0, 1e-300, 1e-12, 0.5, 1.0, 2.0, 1e12, 1e300, INFINITY,
                               -1.0, -INFINITY, NAN};
    const size_t ns = sizeof specials / sizeof specials[0];
    double v, w, x, y;

    gj_pb *pb;
    assert_int_equal(gj_pb_create(&pb), GJ_OK);
    uint64_t counts[8];
    for (size_t i = 0; i < ns; i++) {
        gj_pb_set(pb, "lambda", specials[i]);
        gj_pb_set(pb, "gap", specials[i]);
        for (size_t j = 0; j < ns; j++) {
            gj_pb_density(pb, specials[j], &v);
            gj_pb_bin(pb, 0.0, specials[j], &v);
            gj_pb_bin_polydisperse(pb, 0.0, specials[j], &v, &w);
        }
        gj_pb_sample(pb, 1, 1000, 8, counts);
    }
    gj_pb_destroy(pb);

    gj_dissipation *d;
    assert_int_equal(gj_dissipation_create(&d), GJ_OK);
    for (size_t i = 0; i < ns; i++) {
        gj_dissipation_set(d, "lambda", specials[i]);
        gj_dissipation_set(d, "q", specials[i] > 1 ? 1 : specials[i]);
        for (size_t j = 0; j < ns; j++) {
            gj_dissipation_integral(d, specials[j], &v, &w, &x);
            gj_dissipation_gamma(d, specials[j], 0.999999, &v);
            gj_dissipation_bstar(d, specials[j], &v);
        }
    }
    gj_dissipation_destroy(d);

    gj_euler *e;
    assert_int_equal(gj_euler_create(&e), GJ_OK);
    for (size_t i = 0; i < ns; i++) {
        gj_euler_theta(e, specials[i], &v);
        gj_euler_chi(e, specials[i], &v);
        gj_euler_a(e, specials[i], &v);
    }
    gj_euler_destroy(e);

    gj_cone *c;
    assert_int_equal(gj_cone_create(&c), GJ_OK);
    for (size_t i = 0; i < ns; i++)
        for (size_t j = 0; j < ns; j++) {
            gj_cone_psi0_from_ab(c, specials[i], specials[j], &v);
            gj_cone_ab_from_psi0(c, specials[i], specials[j], &v);
        }
    double px[4] = {1, -1, 2, -2}, py[4] = {-300, -300, -300, 0}, pv[4] = {1, -1, NAN, 0},
           pw[4] = {-1, -1, -1, -1};
    gj_cone_estimate(c, 4, px, py, pv, pw, NULL, &v, NULL);
    gj_cone_destroy(c);

    gj_fit *f;
    assert_int_equal(gj_fit_create(&f), GJ_OK);
    double fx[6] = {0.1, 0.2, 0.3, 0.1, 0.2, 0.3}, fy[6] = {1, 0.9, 0.8, 1.1, 1.0, 0.9};
    double fs[6] = {0.01, 0.01, 0.01, 0.01, 0.01, 0.01}, coef[3], cov[9];
    int group[6] = {0, 0, 0, 1, 1, 1};
    gj_fit_line(f, 6, fx, fy, fs, coef, cov, &v);
    gj_fit_joint(f, 6, fx, fy, fs, group, coef, cov, &v);
    gj_fit_shared_slope_test(f, 6, fx, fy, fs, group, &v, &w, &x, &y);
    double same[6] = {0.2, 0.2, 0.2, 0.2, 0.2, 0.2}, zero[6] = {0};
    gj_fit_line(f, 6, same, fy, fs, coef, cov, &v);
    gj_fit_line(f, 6, fx, fy, zero, coef, cov, &v);
    gj_fit_destroy(f);

    if (handler_calls != 0) print_error("GSL handler fired %d time(s): %s\n", handler_calls, last_reason);
    assert_int_equal(handler_calls, 0);
    gsl_set_error_handler(NULL);
}

static const struct CMUnitTest guard_tests[] = {
    cmocka_unit_test(no_gsl_error_anywhere),
};

GJ_TEST_MAIN(GJ_GROUP("handler", guard_tests))

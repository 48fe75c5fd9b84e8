/* The ideal-fluid reference: chi(theta), theta(chi), A_Euler, checked against
 * independent evaluations, their limits and the momentum balance. */
#include "gj_test.h"
#include <float.h>
#include <granjet/granjet.h>

#define PI_L 3.141592653589793238462643383279502884L
#define PI_2 1.57079632679489661923132169163975144
#define C2 (0.5 + 2.0 / 3.14159265358979323846) /* chi ~ C2 theta^2 */

/* |actual - expected| <= tol * |expected|. */
#define assert_rel(actual, expected, tol)                                                       \
    do {                                                                                        \
        double r_a_ = (actual), r_e_ = (expected);                                              \
        if (!(fabs(r_a_ - r_e_) <= (tol) * fabs(r_e_))) {                                       \
            print_error("%s = %.17g, expected %.17g (relative tolerance %.3g, off by %.3g)\n", \
                        #actual, r_a_, r_e_, (double)(tol), fabs(r_a_ - r_e_) / fabs(r_e_));    \
            fail();                                                                             \
        }                                                                                       \
    } while (0)

static gj_euler *new_euler(void)
{
    gj_euler *h = NULL;
    assert_int_equal(gj_euler_create(&h), GJ_OK);
    assert_non_null(h);
    return h;
}

static double theta_of(gj_euler *h, double chi)
{
    double t = -1;
    assert_int_equal(gj_euler_theta(h, chi, &t), GJ_OK);
    return t;
}

static double chi_of(gj_euler *h, double theta)
{
    double c = -1;
    assert_int_equal(gj_euler_chi(h, theta, &c), GJ_OK);
    return c;
}

static double a_of(gj_euler *h, double chi)
{
    double a = -1;
    assert_int_equal(gj_euler_a(h, chi, &a), GJ_OK);
    return a;
}

/* ---- chi(theta) against independent evaluations ----------------------- */

/* The paper's form in long double (64-bit mantissa here): 1 - cos and
 * 1 - sin cancel, but with 11 more bits than double the loss stays below
 * 1e-16 relative for theta <= 1.55. */
static long double chi_paper_ld(long double t)
{
    long double s = sinl(t);
    return 1.0L - cosl(t) + s / PI_L * logl((1.0L + s) / (1.0L - s));
}

/* Power series in long double, no libm: for theta <= 0.3 every series
 * converges fast and the terms are summed without cancellation of note. */
static long double chi_series_ld(long double t)
{
    long double t2 = t * t, term, omc = 0, s = 0;
    term = t2 / 2; /* 1 - cos t = t^2/2 - t^4/24 + ... */
    for (int k = 1; k < 40; k++) {
        omc += term;
        term *= -t2 / ((2.0L * k + 1) * (2.0L * k + 2));
    }
    term = t; /* sin t */
    for (int k = 1; k < 40; k++) {
        s += term;
        term *= -t2 / ((2.0L * k) * (2.0L * k + 1));
    }
    long double at = 0, sp = s, s2 = s * s; /* atanh s = s + s^3/3 + ... */
    for (int k = 0; k < 400; k++) {
        at += sp / (2 * k + 1);
        sp *= s2;
    }
    return omc + 2.0L * s / PI_L * at;
}

static void chi_matches_independent(void **state)
{
    (void)state;
    gj_euler *h = new_euler();
    /* Long double, paper form. */
    const double mid[] = {0.3, 0.5, 0.8, 1.0, 1.2, 1.3, 1.5, 1.55};
    for (size_t i = 0; i < sizeof mid / sizeof mid[0]; i++)
        assert_rel(chi_of(h, mid[i]), (double)chi_paper_ld(mid[i]), GJ_LD_TOL(1e-14));
    /* Long double power series: small angles, down to where chi ~ 1e-16. */
    const double small[] = {1e-8, 1e-5, 1e-3, 0.01, 0.1, 0.2, 0.3};
    for (size_t i = 0; i < sizeof small / sizeof small[0]; i++)
        assert_rel(chi_of(h, small[i]), (double)chi_series_ld(small[i]), GJ_LD_TOL(1e-14));
    /* The two independent forms agree where both hold (checks the checkers). */
    assert_rel((double)chi_series_ld(0.3L), (double)chi_paper_ld(0.3L), GJ_LD_TOL(1e-15));
    /* mpmath, 50 digits, the paper's form (doc/theory.md, sections 4-5). */
    assert_rel(chi_of(h, 0.001), 1.136619730700930259729e-6, 1e-15);
    assert_rel(chi_of(h, 0.1), 0.01136204663331160017593, 1e-15);
    assert_rel(chi_of(h, 1.0), 1.116564707713071990897, 1e-15);
    assert_rel(chi_of(h, 1.5), 3.050676659543328468966, 1e-15);
    assert_rel(chi_of(h, 1.55), 3.885439808263210667092, 1e-15);
    /* Ends of the domain. */
    assert_true(chi_of(h, 0.0) == 0.0);
    assert_true(isinf(chi_of(h, PI_2)));
    /* The largest angle below M_PI_2 has a finite chi near 24.2. */
    double below = nextafter(PI_2, 0.0);
    assert_rel(chi_of(h, below), 24.2323269471653, 1e-12);
    gj_euler_destroy(h);
}

static void theta_matches_reference(void **state)
{
    (void)state;
    gj_euler *h = new_euler();
    /* mpmath, 50 digits, bisection on the paper's form. */
    assert_rel(theta_of(h, 0.5), 0.6676910013544779387803, 1e-15);
    assert_rel(theta_of(h, 1.0), 0.9466430500910395012231, 1e-15);
    assert_rel(theta_of(h, 2.0), 1.312247793950946957725, 1e-15);
    assert_rel(theta_of(h, 3.0), 1.49483705930275216542, 1e-15);
    assert_rel(theta_of(h, 10.0), 1.570794876903695550885, 1e-15);
    assert_rel(a_of(h, 0.5), 0.4294931381041378168957, 1e-15);
    assert_rel(a_of(h, 1.0), 0.4155895980829928488254, 1e-15);
    assert_rel(a_of(h, 2.0), 0.3721612008657955007663, 1e-15);
    assert_rel(a_of(h, 10.0), 0.09999985501087989321622, 1e-15);
    /* Limits: chi = 0, inf and chi past where theta rounds to M_PI_2. */
    assert_true(theta_of(h, 0.0) == 0.0);
    assert_true(theta_of(h, INFINITY) == PI_2);
    assert_true(theta_of(h, 30.0) == PI_2);
    assert_true(theta_of(h, DBL_MAX) == PI_2);
    gj_euler_destroy(h);
}

/* ---- Round trip and monotonicity --------------------------------------- */

static void round_trip(void **state)
{
    (void)state;
    gj_euler *h = new_euler();
    double worst_abs = 0, worst_rel = 0;
    /* Uniform in (0, pi/2), and approaching pi/2 geometrically. */
    for (int i = 1; i < 20000; i++) {
        double t = PI_2 * i / 20000.0;
        double back = theta_of(h, chi_of(h, t));
        worst_abs = fmax(worst_abs, fabs(back - t));
    }
    for (int k = 1; k <= 15; k++) {
        double t = PI_2 - pow(10.0, -k);
        worst_abs = fmax(worst_abs, fabs(theta_of(h, chi_of(h, t)) - t));
    }
    /* Small angles: relative error, down to theta = 1e-150 (chi ~ 1e-300). */
    for (int k = 0; k <= 1500; k++) {
        double t = pow(10.0, -0.1 * k);
        if (t >= PI_2) continue;
        double back = theta_of(h, chi_of(h, t));
        worst_rel = fmax(worst_rel, fabs(back - t) / t);
    }
    print_message("round trip: worst |error| %.3g rad, worst relative error %.3g (theta <= 1)\n",
                  worst_abs, worst_rel);
    assert_true(worst_abs <= 1e-12);
    assert_true(worst_rel <= 1e-14);
    gj_euler_destroy(h);
}

static void monotone(void **state)
{
    (void)state;
    gj_euler *h = new_euler();
    double prev = -1;
    for (int i = 0; i <= 5000; i++) {
        double c = chi_of(h, PI_2 * i / 5000.0);
        assert_true(c > prev);
        prev = c;
    }
    /* theta(chi) is increasing: strictly while steps of 0.005 in chi move
     * theta by more than an ulp (pi/2 - theta ~ 2 exp(-(pi/2)(chi - 1)), so up
     * to chi = 20), never decreasing beyond. */
    prev = -1;
    for (int i = 0; i <= 6000; i++) {
        double chi = 30.0 * i / 6000.0, t = theta_of(h, chi);
        assert_true(chi <= 20.0 ? t > prev : t >= prev);
        prev = t;
    }
    assert_true(prev == PI_2);
    prev = -1;
    for (int k = 300; k >= 0; k--) {
        double t = theta_of(h, pow(10.0, -k));
        assert_true(t > prev);
        prev = t;
    }
    /* A_Euler decreases from pi/(pi+4) towards 0. */
    prev = INFINITY;
    for (int i = 0; i <= 3000; i++) {
        double a = a_of(h, 30.0 * i / 3000.0);
        assert_true(a < prev);
        prev = a;
    }
    gj_euler_destroy(h);
}

/* ---- Limits and the momentum balance ----------------------------------- */

static void small_chi_limits(void **state)
{
    (void)state;
    gj_euler *h = new_euler();
    /* chi = C2 t^2 - t^4/24 + O(t^6) inverts to
     * theta = sqrt(chi/C2) (1 + chi/(48 C2^2) + O(chi^2)) and gives
     * A = pi/(pi+4) + (1/(48 C2^3) - 1/(24 C2^2)) chi + O(chi^2); mpmath puts
     * the O(chi^2) coefficients at -0.00438 and -0.00487. */
    const double a0 = 3.14159265358979323846 / (3.14159265358979323846 + 4.0);
    const double a1 = 1.0 / (48 * C2 * C2 * C2) - 1.0 / (24 * C2 * C2);
    assert_rel(a0, 1.0 / (2.0 * C2), 1e-15);
    assert_true(a_of(h, 0.0) == a0);
    const double chis[] = {1e-2, 1e-3, 1e-4, 1e-6, 1e-8, 1e-12, 1e-16, 1e-50, 1e-100, 1e-200, 1e-300};
    for (size_t i = 0; i < sizeof chis / sizeof chis[0]; i++) {
        double chi = chis[i];
        double t0 = sqrt(chi / C2);
        double dev_t = theta_of(h, chi) / t0 - 1.0 - chi / (48 * C2 * C2);
        double dev_a = a_of(h, chi) - a0 - a1 * chi;
        if (!(fabs(dev_t) <= 0.0045 * chi * chi + 1e-15)) {
            print_error("chi %g: theta off the two-term expansion by %.3g (relative)\n", chi, dev_t);
            fail();
        }
        if (!(fabs(dev_a) <= 0.0050 * chi * chi + 1e-15)) {
            print_error("chi %g: A off the two-term expansion by %.3g\n", chi, dev_a);
            fail();
        }
    }
    /* The O(chi^2) terms are really there (the bounds above are not loose). */
    double chi = 1e-2, t0 = sqrt(chi / C2);
    assert_true(theta_of(h, chi) / t0 - 1.0 - chi / (48 * C2 * C2) < -0.004 * chi * chi);
    assert_true(a_of(h, chi) - a0 - a1 * chi < -0.0045 * chi * chi);
    /* Large chi: A ~ 1/chi. */
    assert_rel(a_of(h, 1e6), 1e-6, 1e-15);
    assert_true(a_of(h, INFINITY) == 0.0);
    gj_euler_destroy(h);
}

static void momentum_balance(void **state)
{
    (void)state;
    gj_euler *h = new_euler();
    gj_cone *cone = NULL;
    assert_int_equal(gj_cone_create(&cone), GJ_OK);
    double worst = 0;
    for (int k = -60; k <= 13; k++) {
        double chi = pow(10.0, 0.1 * k); /* 1e-6 .. 20 */
        double t = theta_of(h, chi), a = a_of(h, chi);
        /* Force balance: A chi = 1 - cos theta (long double reference). */
        assert_rel(a * chi, (double)(1.0L - cosl((long double)t)), GJ_LD_TOL(1e-13));
        /* B = 0: the cone model with A_Euler returns the Euler angle. */
        double psi0 = -1;
        assert_int_equal(gj_cone_psi0_from_ab(cone, a, chi, &psi0), GJ_OK);
        worst = fmax(worst, fabs(psi0 - t));
    }
    print_message("cone psi0_from_ab(A_Euler, chi) vs theta: worst %.3g rad\n", worst);
    assert_true(worst <= 1e-12);
    gj_cone_destroy(cone);
    gj_euler_destroy(h);
}

/* ---- Array form, tolerance, bad input ---------------------------------- */

static void eval_array(void **state)
{
    (void)state;
    gj_euler *h = new_euler();
    double chi[] = {0.0, 1e-200, 1e-3, 0.5, 1.0, 2.0, 24.8, 1e3, INFINITY};
    enum { N = sizeof chi / sizeof chi[0] };
    double theta[N], a[N];
    assert_int_equal(gj_euler_eval(h, N, chi, theta, a), GJ_OK);
    for (size_t i = 0; i < N; i++) {
        assert_true(theta[i] == theta_of(h, chi[i]));
        assert_true(a[i] == a_of(h, chi[i]));
    }
    /* One output only. */
    double t2[N], a2[N];
    assert_int_equal(gj_euler_eval(h, N, chi, t2, NULL), GJ_OK);
    assert_int_equal(gj_euler_eval(h, N, chi, NULL, a2), GJ_OK);
    assert_memory_equal(t2, theta, sizeof theta);
    assert_memory_equal(a2, a, sizeof a);
    /* In place: both outputs may alias chi as long as chi is read first. */
    double inplace[N];
    memcpy(inplace, chi, sizeof chi);
    assert_int_equal(gj_euler_eval(h, N, inplace, NULL, inplace), GJ_OK);
    assert_memory_equal(inplace, a, sizeof a);
    memcpy(inplace, chi, sizeof chi);
    assert_int_equal(gj_euler_eval(h, N, inplace, inplace, a2), GJ_OK);
    assert_memory_equal(inplace, theta, sizeof theta);
    assert_memory_equal(a2, a, sizeof a);
    /* A bad element: its index and value in the message, outputs untouched. */
    double bad[] = {0.5, 1.0, -2.5, 3.0};
    double out[4] = {7, 7, 7, 7};
    gj_assert_fails(gj_euler_eval(h, 4, bad, out, NULL), GJ_ERR_INVALID, gj_euler_errmsg(h),
                    "chi[2] must be in [0, inf], got -2.5");
    for (int i = 0; i < 4; i++) assert_true(out[i] == 7);
    bad[2] = NAN;
    gj_assert_fails(gj_euler_eval(h, 4, bad, NULL, out), GJ_ERR_INVALID, gj_euler_errmsg(h),
                    "chi[2]");
    gj_assert_fails(gj_euler_eval(h, 0, chi, theta, a), GJ_ERR_SIZE, gj_euler_errmsg(h), "n must");
    gj_assert_fails(gj_euler_eval(h, N, NULL, theta, a), GJ_ERR_NULL, gj_euler_errmsg(h), "chi");
    gj_assert_fails(gj_euler_eval(h, N, chi, NULL, NULL), GJ_ERR_NULL, gj_euler_errmsg(h),
                    "both be NULL");
    assert_int_equal(gj_euler_eval(NULL, N, chi, theta, a), GJ_ERR_NULL);
    gj_euler_destroy(h);
}

static void tolerance_param(void **state)
{
    (void)state;
    gj_euler *h = new_euler(), *ref = new_euler();
    double v = 0;
    assert_int_equal(gj_euler_get(h, "tolerance", &v), GJ_OK);
    assert_true(v == 1e-15);
    size_t n = 0;
    assert_int_equal(gj_euler_param_count(h, &n), GJ_OK);
    assert_int_equal(n, 1);
    double lo, hi;
    assert_int_equal(gj_euler_param_bounds(h, "tolerance", &lo, &hi), GJ_OK);
    assert_true(lo == 1e-16 && hi == 1e-6);
    gj_assert_fails(gj_euler_set(h, "tolerance", 0.0), GJ_ERR_INVALID, gj_euler_errmsg(h),
                    "tolerance must be in [");
    assert_non_null(strstr(gj_euler_errmsg(h), "got 0"));
    gj_assert_fails(gj_euler_set(h, "tolerance", 1e-5), GJ_ERR_INVALID, gj_euler_errmsg(h), "1e-05");
    gj_assert_fails(gj_euler_set(h, "tolerance", NAN), GJ_ERR_INVALID, gj_euler_errmsg(h), "got nan");
    gj_assert_fails(gj_euler_set_text(h, "tolerance", "tight"), GJ_ERR_PARSE, gj_euler_errmsg(h),
                    "tight");
    gj_assert_fails(gj_euler_set(h, "tol", 1e-10), GJ_ERR_UNKNOWN_PARAM, gj_euler_errmsg(h), "tol");
    assert_int_equal(gj_euler_get(h, "tolerance", &v), GJ_OK);
    assert_true(v == 1e-15);

    /* The loosest tolerance still meets it (Newton is quadratic, so by far);
     * the tightest converges everywhere and agrees with the default. */
    assert_int_equal(gj_euler_set_text(h, "tolerance", "1e-6"), GJ_OK);
    double worst_loose = 0;
    for (int k = -3000; k <= 140; k++) {
        double chi = pow(10.0, 0.01 * k);
        double t = theta_of(h, chi), r = theta_of(ref, chi);
        worst_loose = fmax(worst_loose, fabs(t - r) / fmin(1.0, r));
    }
    print_message("tolerance 1e-6: worst deviation %.3g (relative below 1 rad)\n", worst_loose);
    assert_true(worst_loose <= 1e-6);
    assert_int_equal(gj_euler_set(h, "tolerance", 1e-16), GJ_OK);
    for (int k = -3000; k <= 140; k++) {
        double chi = pow(10.0, 0.01 * k);
        assert_rel(theta_of(h, chi), theta_of(ref, chi), 4.5e-16);
    }
    gj_euler_destroy(ref);
    gj_euler_destroy(h);
}

static void bad_input(void **state)
{
    (void)state;
    gj_euler *h = new_euler();
    double out = 42;
    gj_assert_fails(gj_euler_theta(h, -1.0, &out), GJ_ERR_INVALID, gj_euler_errmsg(h),
                    "chi must be in [0, inf], got -1");
    gj_assert_fails(gj_euler_theta(h, NAN, &out), GJ_ERR_INVALID, gj_euler_errmsg(h), "nan");
    gj_assert_fails(gj_euler_theta(h, -INFINITY, &out), GJ_ERR_INVALID, gj_euler_errmsg(h), "-inf");
    gj_assert_fails(gj_euler_theta(h, -0x1p-1074, &out), GJ_ERR_INVALID, gj_euler_errmsg(h), "chi");
    gj_assert_fails(gj_euler_a(h, -3.0, &out), GJ_ERR_INVALID, gj_euler_errmsg(h), "got -3");
    gj_assert_fails(gj_euler_a(h, NAN, &out), GJ_ERR_INVALID, gj_euler_errmsg(h), "chi");
    gj_assert_fails(gj_euler_chi(h, 1.6, &out), GJ_ERR_INVALID, gj_euler_errmsg(h),
                    "theta must be in [0, pi/2], got 1.6");
    gj_assert_fails(gj_euler_chi(h, nextafter(PI_2, 2.0), &out), GJ_ERR_INVALID,
                    gj_euler_errmsg(h), "theta");
    gj_assert_fails(gj_euler_chi(h, -1e-300, &out), GJ_ERR_INVALID, gj_euler_errmsg(h), "theta");
    gj_assert_fails(gj_euler_chi(h, NAN, &out), GJ_ERR_INVALID, gj_euler_errmsg(h), "theta");
    gj_assert_fails(gj_euler_chi(h, INFINITY, &out), GJ_ERR_INVALID, gj_euler_errmsg(h), "inf");
    assert_true(isnan(out)); /* a failure's output is NaN */
    gj_assert_fails(gj_euler_theta(h, 1.0, NULL), GJ_ERR_NULL, gj_euler_errmsg(h), "theta");
    gj_assert_fails(gj_euler_chi(h, 1.0, NULL), GJ_ERR_NULL, gj_euler_errmsg(h), "chi");
    gj_assert_fails(gj_euler_a(h, 1.0, NULL), GJ_ERR_NULL, gj_euler_errmsg(h), "a_euler");
    /* The handle stays usable after failures. */
    assert_rel(theta_of(h, 1.0), 0.9466430500910395012231, 1e-15);
    /* NULL handles. */
    assert_int_equal(gj_euler_theta(NULL, 1.0, &out), GJ_ERR_NULL);
    assert_int_equal(gj_euler_chi(NULL, 1.0, &out), GJ_ERR_NULL);
    assert_int_equal(gj_euler_a(NULL, 1.0, &out), GJ_ERR_NULL);
    assert_int_equal(gj_euler_set(NULL, "tolerance", 1e-10), GJ_ERR_NULL);
    assert_string_equal(gj_euler_errmsg(NULL), "handle is NULL");
    assert_int_equal(gj_euler_create(NULL), GJ_ERR_NULL);
    gj_euler_destroy(NULL);
    gj_euler_destroy(h);
}

static const struct CMUnitTest values_tests[] = {
    cmocka_unit_test(chi_matches_independent),
    cmocka_unit_test(theta_matches_reference),
};
static const struct CMUnitTest inverse_tests[] = {
    cmocka_unit_test(round_trip),
    cmocka_unit_test(monotone),
};
static const struct CMUnitTest limits_tests[] = {
    cmocka_unit_test(small_chi_limits),
    cmocka_unit_test(momentum_balance),
};
static const struct CMUnitTest api_tests[] = {
    cmocka_unit_test(eval_array),
    cmocka_unit_test(tolerance_param),
    cmocka_unit_test(bad_input),
};

GJ_TEST_MAIN(GJ_GROUP("values", values_tests), GJ_GROUP("inverse", inverse_tests),
             GJ_GROUP("limits", limits_tests), GJ_GROUP("api", api_tests))

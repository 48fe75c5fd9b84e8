/* gamma(b) and D(mu): the collision rule itself, closed forms, an independent
 * quadrature, limits, monotonicity, continuity, bad inputs. */
#include "gj_test.h"
#include <granjet/granjet.h>
#include <float.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_integration.h>

#define PI 3.14159265358979323846

static gj_dissipation *new_d(double eps, double lambda, double q, double beta0, int energy)
{
    gj_dissipation *d = NULL;
    assert_int_equal(gj_dissipation_create(&d), GJ_OK);
    assert_int_equal(gj_dissipation_set(d, "eps", eps), GJ_OK);
    assert_int_equal(gj_dissipation_set(d, "lambda", lambda), GJ_OK);
    assert_int_equal(gj_dissipation_set(d, "q", q), GJ_OK);
    assert_int_equal(gj_dissipation_set(d, "beta0", beta0), GJ_OK);
    assert_int_equal(gj_dissipation_set(d, "energy", energy), GJ_OK);
    return d;
}

/* A tiny xorshift stream for reproducible random cases. */
static uint64_t rng_state = 88172645463325252ULL;
static double uniform(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return (double)(rng_state >> 11) / 9007199254740992.0;
}

/* Two discs collide under the rule of doc/theory.md, section 2, written out here
 * independently of the library. Returns the fraction of translational
 * (total) kinetic energy lost. kappa = I / (m r^2). */
static void collide(double b, double mu, double eps, double beta0, double kappa, double ri,
                    double rj, double *lost_tr, double *lost_tot)
{
    double mi = ri * ri, mj = rj * rj; /* constant density */
    double Ii = kappa * mi * ri * ri, Ij = kappa * mj * rj * rj;
    /* Contact normal n = (0, 1) from i to j; relative velocity of i w.r.t. j
     * makes angle with n such that the collision parameter is b. */
    double vi[2] = {b / mi, sqrt(1 - b * b) / mi}, vj[2] = {-b / mj, -sqrt(1 - b * b) / mj};
    double wi = 0, wj = 0;
    double n[2] = {0, 1}, t[2] = {-1, 0};
    double e0_tr = 0.5 * mi * (vi[0] * vi[0] + vi[1] * vi[1]) + 0.5 * mj * (vj[0] * vj[0] + vj[1] * vj[1]);
    double g[2] = {vi[0] - vj[0] + (ri * wi + rj * wj) * t[0], vi[1] - vj[1] + (ri * wi + rj * wj) * t[1]};
    double gn = g[0] * n[0] + g[1] * n[1], gt = g[0] * t[0] + g[1] * t[1];
    double mn = 1 / (1 / mi + 1 / mj), mt = 1 / (1 / mi + 1 / mj + ri * ri / Ii + rj * rj / Ij);
    double Jn = (1 + eps) * mn * gn, Jt_stick = (1 + beta0) * mt * gt;
    double Jt = fabs(Jt_stick) <= mu * Jn ? Jt_stick : copysign(mu * Jn, gt);
    double P[2] = {Jn * n[0] + Jt * t[0], Jn * n[1] + Jt * t[1]};
    for (int k = 0; k < 2; k++) {
        vi[k] -= P[k] / mi;
        vj[k] += P[k] / mj;
    }
    wi -= ri * Jt / Ii;
    wj -= rj * Jt / Ij;
    double e1_tr = 0.5 * mi * (vi[0] * vi[0] + vi[1] * vi[1]) + 0.5 * mj * (vj[0] * vj[0] + vj[1] * vj[1]);
    double e1_rot = 0.5 * Ii * wi * wi + 0.5 * Ij * wj * wj;
    *lost_tr = 1 - e1_tr / e0_tr;
    *lost_tot = 1 - (e1_tr + e1_rot) / e0_tr;
}

static void gamma_matches_collision_rule(void **state)
{
    (void)state;
    const double kappas[] = {0.5, 0.4, 1.0}; /* discs, spheres, rings */
    for (int trial = 0; trial < 3000; trial++) {
        double kappa = kappas[trial % 3], q = 1 / (1 + 1 / kappa);
        double b = uniform(), eps = uniform(), beta0 = 2 * uniform() - 1;
        double mu = trial % 7 == 0 ? 1e6 * uniform() : 2 * uniform();
        double ri = 0.5 + uniform(), rj = 0.5 + uniform();
        double tr, tot, g_tr, g_tot;
        collide(b, mu, eps, beta0, kappa, ri, rj, &tr, &tot);
        gj_dissipation *d = new_d(eps, 2.0, q, beta0, GJ_ENERGY_TRANSLATIONAL);
        assert_int_equal(gj_dissipation_gamma(d, mu, b, &g_tr), GJ_OK);
        assert_int_equal(gj_dissipation_set(d, "energy", GJ_ENERGY_TOTAL), GJ_OK);
        assert_int_equal(gj_dissipation_gamma(d, mu, -b, &g_tot), GJ_OK);
        gj_assert_close(g_tr, tr, 1e-12);
        gj_assert_close(g_tot, tot, 1e-12);
        gj_dissipation_destroy(d);
    }
    /* The paper's stick branch for discs: (1-eps^2)(1-b^2) + 5 b^2 / 9. */
    gj_dissipation *d = new_d(0.9, 2.0, 1.0 / 3.0, 0.0, GJ_ENERGY_TRANSLATIONAL);
    double g;
    assert_int_equal(gj_dissipation_gamma(d, 10.0, 0.6, &g), GJ_OK);
    gj_assert_close(g, 0.19 * 0.64 + 5.0 * 0.36 / 9.0, 1e-15);
    gj_dissipation_destroy(d);
}

static void gamma_continuous_nonnegative(void **state)
{
    (void)state;
    const double qs[] = {1.0 / 3.0, 2.0 / 7.0, 0.5, 1.0, 0.0};
    const double betas[] = {-1.0, -0.3, 0.0, 0.5, 1.0};
    const double mus[] = {0.0, 1e-3, 0.05, 0.3, 1.0, 10.0, 1e3, 1e200, 1e307, INFINITY};
    for (int energy = 0; energy < 2; energy++)
        for (size_t iq = 0; iq < 5; iq++)
            for (size_t ib = 0; ib < 5; ib++)
                for (size_t im = 0; im < 10; im++) {
                    gj_dissipation *d = new_d(0.7, 2.0, qs[iq], betas[ib], energy);
                    double bstar;
                    assert_int_equal(gj_dissipation_bstar(d, mus[im], &bstar), GJ_OK);
                    assert_true(bstar >= 0.0 && bstar <= 1.0);
                    /* Continuity at b*: the step across it is no larger than
                     * the neighbouring steps (a jump would dwarf them). */
                    if (bstar > 0.0 && bstar < 1.0) {
                        double h = fmin(1e-9, fmin(bstar, 1.0 - bstar) / 4), g[4];
                        const double at[4] = {bstar - 2 * h, bstar - h, bstar + h, bstar + 2 * h};
                        for (int k = 0; k < 4; k++)
                            assert_int_equal(gj_dissipation_gamma(d, mus[im], at[k], &g[k]), GJ_OK);
                        double side = fmax(fabs(g[1] - g[0]), fabs(g[3] - g[2]));
                        assert_true(fabs(g[2] - g[1]) <= 3.0 * side + 1e-14);
                    }
                    for (int k = 0; k <= 1000; k++) {
                        double g;
                        assert_int_equal(gj_dissipation_gamma(d, mus[im], k / 1000.0, &g), GJ_OK);
                        assert_true(g >= -1e-15 && g <= 1.0 + 1e-15);
                    }
                    gj_dissipation_destroy(d);
                }
}

/* Dense limit closed form: with b = sin(phi), P db = dphi / (pi/2). The
 * slip piece over [phi*, pi/2] is written in delta = pi/2 - phi* and long
 * double, since for large mu it is a difference of nearly equal terms. */
static double dense_closed_form(double eps, double mu, double q, double beta0, int total)
{
    long double e = 1 - (long double)eps * eps, a = (long double)mu * (1 + eps);
    long double k = (1 + (long double)beta0) * q;
    long double K = total ? (1 - (long double)beta0 * beta0) * q : 2 * k - k * k;
    long double pi = 3.14159265358979323846264338327950288L;
    long double ps = isinf(mu) || k == 0 ? pi / 2 : atan2l(a, k), delta = pi / 2 - ps;
    long double cos2_0 = ps / 2 + sinl(2 * ps) / 4, sin2_0 = ps / 2 - sinl(2 * ps) / 4;
    long double cos2_1 = (2 * delta - sinl(2 * delta)) / 4, sincos_1 = sinl(delta) * sinl(delta) / 2;
    long double slip = delta == 0 ? 0 : 2 * a * sincos_1 - (total ? a * a / q : a * a) * cos2_1;
    return (double)((2 / pi) * (e * (cos2_0 + cos2_1) + K * sin2_0 + slip));
}

static void integral_dense_closed_form(void **state)
{
    (void)state;
    const double mus[] = {0.0, 1e-4, 1e-3, 0.01, 0.1, 0.2, 0.5, 1.0, 2.0, 10.0, 100.0, INFINITY};
    const double qs[] = {1.0 / 3.0, 2.0 / 7.0, 0.5};
    double worst = 0;
    for (int total = 0; total < 2; total++)
        for (size_t iq = 0; iq < 3; iq++)
            for (size_t im = 0; im < 12; im++) {
                gj_dissipation *d = new_d(0.9, 2.0, qs[iq], 0.0, total);
                double D, err;
                assert_int_equal(gj_dissipation_integral(d, mus[im], &D, &err, NULL), GJ_OK);
                double ref = dense_closed_form(0.9, mus[im], qs[iq], 0.0, total);
                double rel = fabs(D - ref) / ref;
                if (rel > worst) worst = rel;
                if (!(rel < 1e-12))
                    print_error("total=%d q=%g mu=%g: D=%.17g closed form %.17g\n", total, qs[iq],
                                mus[im], D, ref);
                assert_true(rel < 1e-12);
                assert_true(err < 1e-12 * D);
                gj_dissipation_destroy(d);
            }
    print_message("dense limit: largest relative difference from the closed form %.2e\n", worst);
    /* The limits of doc/theory.md, section 3 ("Limits"). */
    gj_dissipation *d = new_d(0.9, 2.0, 1.0 / 3.0, 0.0, GJ_ENERGY_TRANSLATIONAL);
    double D0, Dinf;
    assert_int_equal(gj_dissipation_integral(d, 0.0, &D0, NULL, NULL), GJ_OK);
    assert_int_equal(gj_dissipation_integral(d, INFINITY, &Dinf, NULL, NULL), GJ_OK);
    gj_assert_close(D0, 0.19 / 2, 1e-14);
    gj_assert_close(Dinf, 0.19 / 2 + (2.0 / 3.0 - 1.0 / 9.0) / 2, 1e-14);
    gj_dissipation_destroy(d);
}

/* For any lambda the mu = 0 and mu = inf limits need only <b^2>, which for
 * P(b) = 1/(A sqrt(L^2 - b^2)) is L^2/2 - sqrt(L^2 - 1)/(2A). */
static void integral_limits_any_lambda(void **state)
{
    (void)state;
    const double lambdas[] = {2.0, 2.001, 2.1, 2.5, 4.0, 20.0};
    for (size_t i = 0; i < 6; i++) {
        double L = lambdas[i] / 2, A = asin(1 / L);
        double b2 = L * L / 2 - sqrt(L * L - 1) / (2 * A);
        for (int total = 0; total < 2; total++) {
            gj_dissipation *d = new_d(0.8, lambdas[i], 2.0 / 7.0, 0.25, total);
            double k = 1.25 * 2.0 / 7.0, K = total ? (1 - 0.0625) * 2.0 / 7.0 : 2 * k - k * k;
            double D0, Dinf;
            assert_int_equal(gj_dissipation_integral(d, 0.0, &D0, NULL, NULL), GJ_OK);
            assert_int_equal(gj_dissipation_integral(d, INFINITY, &Dinf, NULL, NULL), GJ_OK);
            gj_assert_close(D0, 0.36 * (1 - b2), 1e-13);
            gj_assert_close(Dinf, 0.36 * (1 - b2) + K * b2, 1e-13);
            gj_dissipation_destroy(d);
        }
    }
    /* Dilute limit (uniform P): <b^2> = 1/3. */
    gj_dissipation *d = new_d(0.5, INFINITY, 1.0 / 3.0, 0.0, GJ_ENERGY_TRANSLATIONAL);
    double D0;
    assert_int_equal(gj_dissipation_integral(d, 0.0, &D0, NULL, NULL), GJ_OK);
    gj_assert_close(D0, 0.75 * 2.0 / 3.0, 1e-14);
    gj_dissipation_destroy(d);
}

/* An independent quadrature: GSL's QAGP in the approach angle theta
 * (b = L sin theta, P db = dtheta / A), which keeps the square-root
 * endpoint singularity of gamma that the library's substitution removes. */
typedef struct {
    gj_dissipation *d;
    double mu, L;
} ref_params;

static double ref_integrand(double theta, void *vp)
{
    ref_params *p = vp;
    double b = fmin(1.0, p->L * sin(theta)), g;
    if (gj_dissipation_gamma(p->d, p->mu, b, &g) != GJ_OK) return NAN;
    return g;
}

static double reference_D(gj_dissipation *d, double mu, double lambda, double bstar)
{
    ref_params p = {d, mu, lambda / 2};
    double A = asin(1 / p.L), ts = asin(fmin(1.0, bstar / p.L));
    gsl_function f = {ref_integrand, &p};
    gsl_integration_workspace *w = gsl_integration_workspace_alloc(2000);
    double pts[3] = {0, ts, A}, result, err;
    size_t npts = ts > 0 && ts < A ? 3 : 2;
    if (npts == 2) pts[1] = A;
    int st = gsl_integration_qagp(&f, pts, npts, 1e-15, 1e-13, 2000, w, &result, &err);
    gsl_integration_workspace_free(w);
    assert_true(st == GSL_SUCCESS || st == GSL_EROUND);
    return result / A;
}

static void integral_independent_quadrature(void **state)
{
    (void)state;
    gsl_set_error_handler_off(); /* the test's own GSL calls only */
    const double lambdas[] = {2.0, 2.0 + 1e-6, 2.05, 2.1, 3.0, 10.0};
    const double mus[] = {0.0, 1e-3, 0.03, 0.2, 0.7, 3.0, 50.0, INFINITY};
    const double eps_values[] = {0.0, 0.5, 0.9, 1.0};
    double worst = 0, worst_ratio = 0;
    for (size_t il = 0; il < 6; il++)
        for (size_t im = 0; im < 8; im++)
            for (size_t ie = 0; ie < 4; ie++)
                for (int total = 0; total < 2; total++) {
                    gj_dissipation *d = new_d(eps_values[ie], lambdas[il], 1.0 / 3.0, 0.0, total);
                    double D, err, bstar;
                    assert_int_equal(gj_dissipation_integral(d, mus[im], &D, &err, &bstar), GJ_OK);
                    double ref = reference_D(d, mus[im], lambdas[il], bstar);
                    if (ref == 0.0) {
                        assert_true(fabs(D) < 1e-15);
                    } else {
                        double rel = fabs(D - ref) / ref;
                        if (rel > worst) worst = rel;
                        if (err / D > worst_ratio) worst_ratio = err / D;
                        assert_true(rel < 1e-10);
                        assert_true(err < 1e-12 * D);
                    }
                    gj_dissipation_destroy(d);
                }
    print_message("independent quadrature: largest relative difference %.2e, largest "
                  "relative error estimate %.2e\n", worst, worst_ratio);
}

static void integral_monotonic_in_mu(void **state)
{
    (void)state;
    const double lambdas[] = {2.0, 2.1, 5.0};
    for (size_t il = 0; il < 3; il++)
        for (int total = 0; total < 2; total++) {
            gj_dissipation *d = new_d(0.9, lambdas[il], 1.0 / 3.0, 0.0, total);
            enum { N = 602 };
            double mu[N], D[N];
            mu[0] = 0.0;
            for (int i = 1; i < N - 1; i++) mu[i] = pow(10.0, -5.0 + 20.0 * (i - 1) / (N - 3));
            mu[N - 1] = INFINITY;
            assert_int_equal(gj_dissipation_integral_array(d, N, mu, D, NULL, NULL), GJ_OK);
            /* Non-decreasing up to rounding (D saturates at large mu). */
            for (int i = 1; i < N; i++) assert_true(D[i] >= D[i - 1] * (1.0 - 4.0 * DBL_EPSILON));
            assert_true(D[N - 1] - D[N - 2] < 1e-12); /* mu = 1e15 is nearly infinite */
            gj_dissipation_destroy(d);
        }
}

static void bad_inputs(void **state)
{
    (void)state;
    gj_dissipation *d = new_d(0.9, 2.0, 1.0 / 3.0, 0.0, 0);
    double v, arr[2] = {0.5, 2.0}, out[2];
    const char *m = NULL;
#define MSG gj_dissipation_errmsg(d)
    gj_assert_fails(gj_dissipation_gamma(d, -1.0, 0.5, &v), GJ_ERR_INVALID, MSG, "mu must be >= 0 (inf allowed), got -1");
    gj_assert_fails(gj_dissipation_gamma(d, NAN, 0.5, &v), GJ_ERR_INVALID, MSG, "nan");
    gj_assert_fails(gj_dissipation_gamma(d, 0.5, 1.5, &v), GJ_ERR_INVALID, MSG, "b[0] must be in [-1, 1], got 1.5");
    gj_assert_fails(gj_dissipation_gamma(d, 0.5, NAN, &v), GJ_ERR_INVALID, MSG, "nan");
    gj_assert_fails(gj_dissipation_gamma(d, 0.5, 0.5, NULL), GJ_ERR_NULL, MSG, "gamma");
    gj_assert_fails(gj_dissipation_gamma_array(d, 0.5, 2, arr, out), GJ_ERR_INVALID, MSG, "b[1]");
    gj_assert_fails(gj_dissipation_gamma_array(d, 0.5, 0, arr, out), GJ_ERR_SIZE, MSG, "n must be >= 1");
    gj_assert_fails(gj_dissipation_gamma_array(d, 0.5, 2, NULL, out), GJ_ERR_NULL, MSG, "b");
    gj_assert_fails(gj_dissipation_bstar(d, -INFINITY, &v), GJ_ERR_INVALID, MSG, "-inf");
    gj_assert_fails(gj_dissipation_bstar(d, 0.1, NULL), GJ_ERR_NULL, MSG, "bstar");
    gj_assert_fails(gj_dissipation_integral(d, -0.1, &v, NULL, NULL), GJ_ERR_INVALID, MSG, "-0.1");
    gj_assert_fails(gj_dissipation_integral(d, 0.1, NULL, NULL, NULL), GJ_ERR_NULL, MSG, "value");
    double mus[3] = {0.1, -2.0, 0.3}, D[3] = {0, 0, 0};
    gj_assert_fails(gj_dissipation_integral_array(d, 3, mus, D, NULL, NULL), GJ_ERR_INVALID, MSG, "mu[1] must be >= 0");
    assert_true(D[0] == 0.0 && D[2] == 0.0); /* every mu checked before any work */
    gj_assert_fails(gj_dissipation_integral_array(d, 0, mus, D, NULL, NULL), GJ_ERR_SIZE, MSG, "n must be >= 1");
    gj_assert_fails(gj_dissipation_integral_array(d, 3, NULL, D, NULL, NULL), GJ_ERR_NULL, MSG, "mu");
    gj_assert_fails(gj_dissipation_set(d, "eps", 1.1), GJ_ERR_INVALID, MSG, "eps must be in [0, 1], got 1.1");
    gj_assert_fails(gj_dissipation_set(d, "eps", -0.1), GJ_ERR_INVALID, MSG, "-0.1");
    gj_assert_fails(gj_dissipation_set(d, "lambda", 1.0), GJ_ERR_INVALID, MSG, "lambda must be in [2, inf], got 1");
    gj_assert_fails(gj_dissipation_set(d, "q", 1.5), GJ_ERR_INVALID, MSG, "q must be in [0, 1]");
    gj_assert_fails(gj_dissipation_set(d, "beta0", -2.0), GJ_ERR_INVALID, MSG, "beta0");
    gj_assert_fails(gj_dissipation_set(d, "energy", 2.0), GJ_ERR_INVALID, MSG, "energy must be a choice index in [0, 1], got 2");
    gj_assert_fails(gj_dissipation_set_text(d, "energy", "kinetic"), GJ_ERR_PARSE, MSG, "translational, total");
    assert_int_equal(gj_dissipation_set_text(d, "energy", "total"), GJ_OK);
    char buf[32];
    assert_int_equal(gj_dissipation_get_text(d, "energy", buf, sizeof buf), GJ_OK);
    assert_string_equal(buf, "total");
    assert_int_equal(gj_dissipation_param_doc(d, "energy", &m), GJ_OK);
    assert_int_equal(gj_dissipation_gamma(NULL, 0.5, 0.5, &v), GJ_ERR_NULL);
    assert_int_equal(gj_dissipation_integral(NULL, 0.5, &v, NULL, NULL), GJ_ERR_NULL);
    assert_int_equal(gj_dissipation_integral_array(NULL, 1, mus, D, NULL, NULL), GJ_ERR_NULL);
    assert_int_equal(gj_dissipation_bstar(NULL, 0.5, &v), GJ_ERR_NULL);
    assert_int_equal(gj_dissipation_create(NULL), GJ_ERR_NULL);
    /* Still usable. */
    assert_int_equal(gj_dissipation_integral(d, 0.0, &v, NULL, NULL), GJ_OK);
#undef MSG
    gj_dissipation_destroy(d);
    gj_dissipation_destroy(NULL);
}

static const struct CMUnitTest gamma_tests[] = {
    cmocka_unit_test(gamma_matches_collision_rule),
    cmocka_unit_test(gamma_continuous_nonnegative),
};
static const struct CMUnitTest integral_tests[] = {
    cmocka_unit_test(integral_dense_closed_form),
    cmocka_unit_test(integral_limits_any_lambda),
    cmocka_unit_test(integral_independent_quadrature),
    cmocka_unit_test(integral_monotonic_in_mu),
};
static const struct CMUnitTest error_tests[] = {
    cmocka_unit_test(bad_inputs),
};

GJ_TEST_MAIN(GJ_GROUP("gamma", gamma_tests), GJ_GROUP("integral", integral_tests),
             GJ_GROUP("errors", error_tests))

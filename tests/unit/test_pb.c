/* P(b): normalisation, dense limit, Monte Carlo against the exact expectation. */
#include "gj_test.h"
#include <granjet/granjet.h>

#define PI 3.14159265358979323846

static gj_pb *new_pb(double lambda)
{
    gj_pb *pb = NULL;
    assert_int_equal(gj_pb_create(&pb), GJ_OK);
    assert_int_equal(gj_pb_set(pb, "lambda", lambda), GJ_OK);
    return pb;
}

static const double lambdas[] = {2.0, 2.0 + 1e-12, 2.0 + 1e-6, 2.01, 2.1, 2.5, 3.0, 10.0, 1e3, 1e10, INFINITY};
#define NLAMBDA (sizeof lambdas / sizeof lambdas[0])

static void normalised_for_every_lambda(void **state)
{
    (void)state;
    for (size_t i = 0; i < NLAMBDA; i++) {
        gj_pb *pb = new_pb(lambdas[i]);
        double p;
        assert_int_equal(gj_pb_bin(pb, 0.0, 1.0, &p), GJ_OK);
        gj_assert_close(p, 1.0, 1e-15);
        const size_t nbins[] = {1, 7, 100, 1000};
        for (size_t k = 0; k < 4; k++) {
            double dens[1000], sum = 0;
            assert_int_equal(gj_pb_histogram(pb, nbins[k], dens), GJ_OK);
            for (size_t j = 0; j < nbins[k]; j++) {
                assert_true(dens[j] >= 0.0);
                sum += dens[j];
            }
            gj_assert_close(sum / (double)nbins[k], 1.0, 1e-13);
        }
        /* The density integrates to the bin probability (midpoint rule on a
         * fine grid, away from the dense-limit singularity at b = 1). */
        double integral = 0, lo = 0.1, hi = 0.9;
        const int steps = 20000;
        for (int j = 0; j < steps; j++) {
            double d;
            assert_int_equal(gj_pb_density(pb, lo + (hi - lo) * (j + 0.5) / steps, &d), GJ_OK);
            integral += d * (hi - lo) / steps;
        }
        assert_int_equal(gj_pb_bin(pb, lo, hi, &p), GJ_OK);
        gj_assert_close(integral, p, 1e-8);
        gj_pb_destroy(pb);
    }
}

/* Narrow bins keep full relative accuracy anywhere: against composite
 * Simpson on the density, 8 panels (its own relative error, of order
 * (width/8)^4 P''''/P, is below 1e-15 for these bins even next to the
 * dense-limit singularity; mpmath agrees with gj_pb_bin to 2e-16 there). */
static void narrow_bins_and_extremes(void **state)
{
    (void)state;
    const double ls[] = {2.0, 2.0 + 1e-9, 2.2, 7.0, 1e6};
    const double centres[] = {0.0, 0.3, 0.7, 0.999, 0.9999};
    const double widths[] = {1e-7, 1e-9, 1e-12};
    double worst = 0;
    for (size_t il = 0; il < 5; il++) {
        gj_pb *pb = new_pb(ls[il]);
        for (size_t ic = 0; ic < 5; ic++)
            for (size_t iw = 0; iw < 3; iw++) {
                double lo = centres[ic], hi = lo + widths[iw], p, d = 0;
                assert_int_equal(gj_pb_bin(pb, lo, hi, &p), GJ_OK);
                enum { PANELS = 8 };
                for (int k = 0; k <= 2 * PANELS; k++) {
                    double dk, wk = (k == 0 || k == 2 * PANELS) ? 1 : (k % 2 ? 4 : 2);
                    assert_int_equal(gj_pb_density(pb, lo + (hi - lo) * k / (2.0 * PANELS), &dk), GJ_OK);
                    d += wk * dk / (6.0 * PANELS);
                }
                double rel = fabs(p / ((hi - lo) * d) - 1.0);
                if (rel > worst) worst = rel;
                if (!(rel < 1e-11))
                    print_error("lambda %.17g [%.17g, %.17g]: P %.17g, density x width %.17g\n",
                                ls[il], lo, hi, p, (hi - lo) * d);
                assert_true(rel < 1e-13);
            }
        gj_pb_destroy(pb);
    }
    print_message("narrow bins: largest relative deviation from Simpson on the density %.2e\n", worst);
    /* Huge spacings: no overflow of L^2, the density tends to 1. */
    const double huge[] = {1e200, 1e308};
    for (size_t i = 0; i < 2; i++) {
        gj_pb *pb = new_pb(huge[i]);
        double d, p;
        assert_int_equal(gj_pb_density(pb, 0.5, &d), GJ_OK);
        gj_assert_close(d, 1.0, 1e-15);
        assert_int_equal(gj_pb_bin(pb, 0.0, 1.0, &p), GJ_OK);
        gj_assert_close(p, 1.0, 1e-15);
        gj_pb_destroy(pb);
    }
    /* Nearly monodisperse, and enormous radii: the polydisperse expectation
     * still integrates to 1. */
    const double spans[][2] = {{1.0 - 5e-16, 1.0 + 5e-16}, {1.0 - 1e-13, 1.0 + 1e-13},
                               {0.99999, 1.00001}, {1e150, 3e150}, {1e-300, 1e-299}};
    for (size_t i = 0; i < 5; i++) {
        gj_pb *pb = new_pb(2.1);
        double p, err;
        assert_int_equal(gj_pb_set(pb, "r_min", spans[i][0]), GJ_OK);
        assert_int_equal(gj_pb_set(pb, "r_max", spans[i][1]), GJ_OK);
        assert_int_equal(gj_pb_bin_polydisperse(pb, 0.0, 1.0, &p, &err), GJ_OK);
        gj_assert_close(p, 1.0, 1e-13);
        gj_pb_destroy(pb);
    }
    /* A gap that overflows L for tiny grains: the dilute limit, uniform. */
    gj_pb *pb = new_pb(2.1);
    assert_int_equal(gj_pb_set(pb, "gap", 1e308), GJ_OK);
    assert_int_equal(gj_pb_set(pb, "r_min", 1e-3), GJ_OK);
    assert_int_equal(gj_pb_set(pb, "r_max", 2e-3), GJ_OK);
    uint64_t counts[10];
    assert_int_equal(gj_pb_sample(pb, 5, 100000, 10, counts), GJ_OK);
    for (int i = 0; i < 10; i++) assert_true(counts[i] > 9000 && counts[i] < 11000);
    double p;
    assert_int_equal(gj_pb_bin_polydisperse(pb, 0.2, 0.5, &p, NULL), GJ_OK);
    gj_assert_close(p, 0.3, 1e-13);
    gj_pb_destroy(pb);
}

static void dense_limit(void **state)
{
    (void)state;
    gj_pb *pb = new_pb(2.0);
    for (double b = 0.0; b < 0.999; b += 0.0625) {
        double d;
        assert_int_equal(gj_pb_density(pb, b, &d), GJ_OK);
        gj_assert_close(d, 2.0 / (PI * sqrt(1.0 - b * b)), 1e-15);
    }
    double d1;
    assert_int_equal(gj_pb_density(pb, 1.0, &d1), GJ_OK);
    assert_true(isinf(d1) && d1 > 0);
    /* Narrow bins next to the singularity keep full relative accuracy:
     * P[1 - h, 1] = (2/pi) acos(1 - h). */
    const double widths[] = {1e-3, 1e-8, 1e-12};
    for (size_t i = 0; i < 3; i++) {
        double p, lo = 1.0 - widths[i], h = 1.0 - lo; /* the width actually asked */
        assert_int_equal(gj_pb_bin(pb, lo, 1.0, &p), GJ_OK);
        double expect = (2.0 / PI) * 2.0 * asin(sqrt(h / 2.0));
        gj_assert_close(p / expect, 1.0, 1e-4 * h + 1e-9);
    }
    /* The limit is continuous: lambda slightly above 2 is close to 2. */
    gj_pb *near = new_pb(2.0 + 1e-10);
    double a, b;
    assert_int_equal(gj_pb_bin(pb, 0.5, 0.99, &a), GJ_OK);
    assert_int_equal(gj_pb_bin(near, 0.5, 0.99, &b), GJ_OK);
    gj_assert_close(a, b, 1e-4);
    /* Dilute limit: uniform. */
    gj_pb *dilute = new_pb(INFINITY);
    assert_int_equal(gj_pb_density(dilute, 0.7, &a), GJ_OK);
    assert_true(a == 1.0);
    gj_pb_destroy(pb);
    gj_pb_destroy(near);
    gj_pb_destroy(dilute);
}

/* Pearson chi-squared of counts against expected bin probabilities. */
static double chi_squared(const uint64_t *counts, const double *prob, size_t nbins, double n)
{
    double chi2 = 0;
    for (size_t i = 0; i < nbins; i++) {
        double expect = prob[i] * n;
        assert_true(expect > 20.0); /* chi-squared approximation valid */
        chi2 += ((double)counts[i] - expect) * ((double)counts[i] - expect) / expect;
    }
    return chi2;
}

/* 50 bins: 49 degrees of freedom, mean 49, sd 9.9. The bound 49 + 5 sd is
 * exceeded by chance with probability about 1e-5. At the paper's p = 0.4 the
 * monodisperse P(b) is too close to tell apart (doc/theory.md, section 1);
 * the wide-radius case below is where a sampler that ignored the radii
 * would fail. */
#define NBINS 50
#define CHI2_BOUND (49.0 + 5.0 * 9.9)

static void montecarlo_monodisperse(void **state)
{
    (void)state;
    gj_pb *pb = new_pb(2.2);
    assert_int_equal(gj_pb_set(pb, "gap", 0.2), GJ_OK);
    assert_int_equal(gj_pb_set(pb, "r_min", 1.0), GJ_OK);
    assert_int_equal(gj_pb_set(pb, "r_max", 1.0), GJ_OK);
    uint64_t counts[NBINS];
    double prob[NBINS], poly[NBINS];
    const uint64_t n = 2000000;
    assert_int_equal(gj_pb_sample(pb, 12345, n, NBINS, counts), GJ_OK);
    uint64_t total = 0;
    for (size_t i = 0; i < NBINS; i++) {
        total += counts[i];
        assert_int_equal(gj_pb_bin(pb, (double)i / NBINS, (double)(i + 1) / NBINS, &prob[i]), GJ_OK);
        assert_int_equal(gj_pb_bin_polydisperse(pb, (double)i / NBINS, (double)(i + 1) / NBINS,
                                                &poly[i], NULL), GJ_OK);
        gj_assert_close(poly[i], prob[i], 1e-14); /* r_min = r_max: the same model */
    }
    assert_int_equal(total, n);
    double chi2 = chi_squared(counts, prob, NBINS, (double)n);
    print_message("monodisperse lambda = 2.2: chi2 = %.1f (49 dof)\n", chi2);
    assert_true(chi2 < CHI2_BOUND);
    gj_pb_destroy(pb);
}

static void montecarlo_polydisperse(void **state)
{
    (void)state;
    gj_pb *pb = new_pb(2.1);
    assert_int_equal(gj_pb_set(pb, "gap", 0.1), GJ_OK);
    uint64_t counts[NBINS];
    double prob[NBINS], mono[NBINS], sum = 0;
    const uint64_t n = 4000000;
    assert_int_equal(gj_pb_sample(pb, 7, n, NBINS, counts), GJ_OK);
    for (size_t i = 0; i < NBINS; i++) {
        double err;
        assert_int_equal(gj_pb_bin_polydisperse(pb, (double)i / NBINS, (double)(i + 1) / NBINS,
                                                &prob[i], &err), GJ_OK);
        assert_true(err < 1e-12);
        assert_int_equal(gj_pb_bin(pb, (double)i / NBINS, (double)(i + 1) / NBINS, &mono[i]), GJ_OK);
        sum += prob[i];
    }
    gj_assert_close(sum, 1.0, 1e-12);
    double chi2 = chi_squared(counts, prob, NBINS, (double)n);
    double chi2_mono = chi_squared(counts, mono, NBINS, (double)n);
    print_message("polydisperse p = 0.4, gap 0.1: chi2 = %.1f against the exact expectation, "
                  "%.1f against the monodisperse P(b) (49 dof, 4e6 samples)\n", chi2, chi2_mono);
    assert_true(chi2 < CHI2_BOUND);
    gj_pb_destroy(pb);
}

/* Radii on [0.2, 1.8]: the exact polydisperse expectation differs from the
 * monodisperse P(b) by 4.2e-5 in chi-squared per sample, so at 4e6 samples
 * the monodisperse comparison must fail (expected chi-squared about 217)
 * while the exact one passes. */
static void montecarlo_wide_radii(void **state)
{
    (void)state;
    gj_pb *pb = new_pb(2.1);
    assert_int_equal(gj_pb_set(pb, "gap", 0.1), GJ_OK);
    assert_int_equal(gj_pb_set(pb, "r_min", 0.2), GJ_OK);
    assert_int_equal(gj_pb_set(pb, "r_max", 1.8), GJ_OK);
    uint64_t counts[NBINS];
    double prob[NBINS], mono[NBINS];
    const uint64_t n = 4000000;
    assert_int_equal(gj_pb_sample(pb, 11, n, NBINS, counts), GJ_OK);
    for (size_t i = 0; i < NBINS; i++) {
        assert_int_equal(gj_pb_bin_polydisperse(pb, (double)i / NBINS, (double)(i + 1) / NBINS,
                                                &prob[i], NULL), GJ_OK);
        assert_int_equal(gj_pb_bin(pb, (double)i / NBINS, (double)(i + 1) / NBINS, &mono[i]), GJ_OK);
    }
    double chi2 = chi_squared(counts, prob, NBINS, (double)n);
    double chi2_mono = chi_squared(counts, mono, NBINS, (double)n);
    print_message("radii 0.2-1.8, gap 0.1: chi2 = %.1f against the exact expectation, %.1f "
                  "against the monodisperse P(b) (49 dof, 4e6 samples)\n", chi2, chi2_mono);
    assert_true(chi2 < CHI2_BOUND);
    assert_true(chi2_mono > CHI2_BOUND);
    gj_pb_destroy(pb);
}

static void montecarlo_deterministic(void **state)
{
    (void)state;
    gj_pb *pb = new_pb(2.1);
    uint64_t a[20], b[20], c[20], d[20];
    assert_int_equal(gj_pb_sample(pb, 99, 100000, 20, a), GJ_OK);
    assert_int_equal(gj_pb_sample(pb, 99, 100000, 20, b), GJ_OK);
    assert_int_equal(gj_pb_sample(pb, 100, 100000, 20, c), GJ_OK);
    assert_int_equal(gj_pb_sample(pb, 99 + (UINT64_C(1) << 32), 100000, 20, d), GJ_OK);
    assert_memory_equal(a, b, sizeof a);
    assert_memory_not_equal(a, c, sizeof a);
    assert_memory_not_equal(a, d, sizeof a); /* 64-bit seeds are not truncated */
    /* Dense (gap 0) and dilute (gap inf) extremes stay inside [0, 1]. */
    assert_int_equal(gj_pb_set(pb, "gap", 0.0), GJ_OK);
    assert_int_equal(gj_pb_sample(pb, 1, 100000, 20, a), GJ_OK);
    assert_int_equal(gj_pb_set(pb, "gap", INFINITY), GJ_OK);
    assert_int_equal(gj_pb_sample(pb, 1, 100000, 20, b), GJ_OK);
    uint64_t ta = 0, tb = 0;
    for (int i = 0; i < 20; i++) {
        ta += a[i];
        tb += b[i];
        assert_true(b[i] > 4500 && b[i] < 5500); /* uniform: 5000 +- 7 sd */
    }
    assert_int_equal(ta, 100000);
    assert_int_equal(tb, 100000);
    assert_true(a[19] > a[0]); /* dense: piles up at b = 1 */
    gj_pb_destroy(pb);
}

static void bad_inputs(void **state)
{
    (void)state;
    gj_pb *pb = new_pb(2.1);
    double v;
    uint64_t counts[4];
    double dens[4];
    gj_assert_fails(gj_pb_density(pb, 1.5, &v), GJ_ERR_INVALID, gj_pb_errmsg(pb), "b must be in [0, 1], got 1.5");
    gj_assert_fails(gj_pb_density(pb, -0.1, &v), GJ_ERR_INVALID, gj_pb_errmsg(pb), "-0.1");
    gj_assert_fails(gj_pb_density(pb, NAN, &v), GJ_ERR_INVALID, gj_pb_errmsg(pb), "nan");
    gj_assert_fails(gj_pb_density(pb, 0.5, NULL), GJ_ERR_NULL, gj_pb_errmsg(pb), "density");
    gj_assert_fails(gj_pb_bin(pb, 0.6, 0.5, &v), GJ_ERR_INVALID, gj_pb_errmsg(pb), "b_lo (0.6");
    gj_assert_fails(gj_pb_bin(pb, 0.0, INFINITY, &v), GJ_ERR_INVALID, gj_pb_errmsg(pb), "b_hi");
    gj_assert_fails(gj_pb_bin(pb, 0.0, 1.0, NULL), GJ_ERR_NULL, gj_pb_errmsg(pb), "probability");
    gj_assert_fails(gj_pb_histogram(pb, 0, dens), GJ_ERR_SIZE, gj_pb_errmsg(pb), "nbins");
    gj_assert_fails(gj_pb_histogram(pb, 4, NULL), GJ_ERR_NULL, gj_pb_errmsg(pb), "density");
    /* Counts whose byte size would overflow are refused before any write. */
    gj_assert_fails(gj_pb_histogram(pb, SIZE_MAX, dens), GJ_ERR_SIZE, gj_pb_errmsg(pb), "nbins must be <= 2^32");
    gj_assert_fails(gj_pb_sample(pb, 1, 10, SIZE_MAX, counts), GJ_ERR_SIZE, gj_pb_errmsg(pb), "2^32");
    gj_assert_fails(gj_pb_sample(pb, 1, 10, ((size_t)1 << 61) + 1, counts), GJ_ERR_SIZE, gj_pb_errmsg(pb), "2^32");
    gj_assert_fails(gj_pb_sample(pb, 1, 0, 4, counts), GJ_ERR_SIZE, gj_pb_errmsg(pb), "nsamples");
    gj_assert_fails(gj_pb_sample(pb, 1, UINT64_C(1000000000001), 4, counts), GJ_ERR_SIZE,
                    gj_pb_errmsg(pb), "1e12");
    gj_assert_fails(gj_pb_sample(pb, 1, 10, 0, counts), GJ_ERR_SIZE, gj_pb_errmsg(pb), "nbins");
    gj_assert_fails(gj_pb_sample(pb, 1, 10, 4, NULL), GJ_ERR_NULL, gj_pb_errmsg(pb), "counts");
    gj_assert_fails(gj_pb_bin_polydisperse(pb, 0.2, 0.1, &v, NULL), GJ_ERR_INVALID, gj_pb_errmsg(pb), "b_lo");
    gj_assert_fails(gj_pb_set(pb, "lambda", 1.99), GJ_ERR_INVALID, gj_pb_errmsg(pb), "1.99");
    gj_assert_fails(gj_pb_set(pb, "gap", -1.0), GJ_ERR_INVALID, gj_pb_errmsg(pb), "gap");
    assert_int_equal(gj_pb_set(pb, "r_min", 1.3), GJ_OK);
    gj_assert_fails(gj_pb_sample(pb, 1, 10, 4, counts), GJ_ERR_INVALID, gj_pb_errmsg(pb), "r_min (1.3");
    gj_assert_fails(gj_pb_bin_polydisperse(pb, 0.0, 1.0, &v, NULL), GJ_ERR_INVALID, gj_pb_errmsg(pb), "r_max");
    /* The handle stays usable after errors. */
    assert_int_equal(gj_pb_bin(pb, 0.0, 1.0, &v), GJ_OK);
    gj_assert_close(v, 1.0, 1e-15);
    assert_int_equal(gj_pb_density(NULL, 0.5, &v), GJ_ERR_NULL);
    assert_int_equal(gj_pb_bin(NULL, 0.0, 1.0, &v), GJ_ERR_NULL);
    assert_int_equal(gj_pb_histogram(NULL, 4, dens), GJ_ERR_NULL);
    assert_int_equal(gj_pb_sample(NULL, 1, 10, 4, counts), GJ_ERR_NULL);
    assert_int_equal(gj_pb_bin_polydisperse(NULL, 0.0, 1.0, &v, NULL), GJ_ERR_NULL);
    gj_pb_destroy(pb);
}

static const struct CMUnitTest density_tests[] = {
    cmocka_unit_test(normalised_for_every_lambda),
    cmocka_unit_test(dense_limit),
    cmocka_unit_test(narrow_bins_and_extremes),
};
static const struct CMUnitTest montecarlo_tests[] = {
    cmocka_unit_test(montecarlo_monodisperse),
    cmocka_unit_test(montecarlo_polydisperse),
    cmocka_unit_test(montecarlo_wide_radii),
    cmocka_unit_test(montecarlo_deterministic),
};
static const struct CMUnitTest error_tests[] = {
    cmocka_unit_test(bad_inputs),
};

GJ_TEST_MAIN(GJ_GROUP("density", density_tests), GJ_GROUP("montecarlo", montecarlo_tests),
             GJ_GROUP("errors", error_tests))

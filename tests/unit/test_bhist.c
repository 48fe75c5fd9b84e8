/* Collision-parameter histogram: the chi-squared tail against closed forms,
 * the histogram and its density, the chi-square test against the mean-field
 * P(b) with samples drawn from it (pass) and from another lambda (fail),
 * lambda from phi, bad input. Links the library statically (base/stats.h is
 * private). */
#include "gj_test.h"
#include <stdlib.h>
#include <granjet/granjet.h>

#include "base/stats.h"

#define PI 3.14159265358979323846

/* ---- The chi-squared tail ------------------------------------------------ */

static double q_of(double a, double x)
{
    double q = -1.0;
    assert_int_equal(gj_stat_gamma_q(a, x, &q), 0);
    return q;
}

/* Q(k, x) for integer k is the Poisson probability of fewer than k events,
 * summed here term by term in logs: an independent reference. */
static double poisson_below(int k, double x)
{
    double sum = 0.0, lt = -x; /* log of x^j e^-x / j! */
    for (int j = 0; j < k; j++) {
        sum += exp(lt);
        lt += log(x) - log((double)j + 1.0);
    }
    return sum;
}

static void gamma_tail(void **state)
{
    (void)state;
    gj_assert_close(gj_stat_lngamma(0.5), 0.5 * log(PI), 1e-14);
    gj_assert_close(gj_stat_lngamma(1.0), 0.0, 1e-14);
    gj_assert_close(gj_stat_lngamma(10.0), log(362880.0), 1e-14);
    gj_assert_close(gj_stat_lngamma(3.7), log(tgamma(3.7)), 1e-14);
    gj_assert_close(gj_stat_lngamma(150.5), log(tgamma(150.5)), 1e-14);
    const double xs[] = {1e-3, 0.1, 0.7, 1.0, 2.5, 5.0, 12.0, 30.0, 200.0};
    for (size_t i = 0; i < sizeof xs / sizeof xs[0]; i++) {
        double x = xs[i];
        /* Relative accuracy, also deep in the tail. */
        double want1 = exp(-x), want_half = erfc(sqrt(x));
        assert_true(fabs(q_of(1.0, x) - want1) <= 1e-13 * want1);
        assert_true(fabs(q_of(0.5, x) - want_half) <= 1e-13 * want_half + 1e-300);
        double want5 = poisson_below(5, x);
        assert_true(fabs(q_of(5.0, x) - want5) <= 1e-12 * want5 + 1e-300);
        /* Q(3/2, x) = erfc(sqrt x) + 2 sqrt(x / pi) e^-x. */
        double want32 = erfc(sqrt(x)) + 2.0 * sqrt(x / PI) * exp(-x);
        assert_true(fabs(q_of(1.5, x) - want32) <= 1e-12 * want32 + 1e-300);
    }
    /* Large a (dof = 1000) on both sides of the mean. */
    const double big[] = {400.0, 480.0, 500.0, 520.0, 600.0};
    for (size_t i = 0; i < 5; i++)
        gj_assert_close(q_of(500.0, big[i]), poisson_below(500, big[i]), 1e-11);
    /* Ends and domain. */
    assert_true(q_of(3.0, 0.0) == 1.0);
    assert_true(q_of(3.0, INFINITY) == 0.0);
    double q = 7.0;
    assert_int_equal(gj_stat_gamma_q(0.0, 1.0, &q), -1);
    assert_int_equal(gj_stat_gamma_q(1.0, -1.0, &q), -1);
    assert_int_equal(gj_stat_gamma_q(1.0, NAN, &q), -1);
    assert_true(q == 7.0);
    /* Textbook quantiles: chi2(10) at 23.209 has tail 0.01. */
    assert_int_equal(gj_stat_chi2_q(23.209251, 10.0, &q), 0);
    gj_assert_close(q, 0.01, 1e-8);
}

/* ---- Histogram -------------------------------------------------------------- */

static gj_bhist *new_bhist(double bins)
{
    gj_bhist *h = NULL;
    assert_int_equal(gj_bhist_create(&h), GJ_OK);
    assert_int_equal(gj_bhist_set(h, "bins", bins), GJ_OK);
    return h;
}

static void histogram(void **state)
{
    (void)state;
    gj_bhist *h = new_bhist(4);
    double b[] = {0.0, 0.1, 0.25, 0.3, 0.74999, 0.75, 1.0, 0.999};
    assert_int_equal(gj_bhist_accumulate(h, 8, b), GJ_OK);
    double count[4], dens[4], edges[5], centres[4];
    assert_int_equal(gj_bhist_result(h, "count", 4, count), GJ_OK);
    assert_true(count[0] == 2 && count[1] == 2 && count[2] == 1 && count[3] == 3);
    assert_int_equal(gj_bhist_result(h, "density", 4, dens), GJ_OK);
    double integral = 0.0;
    for (int k = 0; k < 4; k++) integral += dens[k] * 0.25;
    gj_assert_close(integral, 1.0, 1e-15);
    gj_assert_close(dens[3], 3.0 / 8.0 / 0.25, 1e-15);
    assert_int_equal(gj_bhist_result(h, "edges", 5, edges), GJ_OK);
    assert_int_equal(gj_bhist_result(h, "centres", 4, centres), GJ_OK);
    for (int k = 0; k < 4; k++) {
        gj_assert_close(edges[k], 0.25 * k, 1e-15);
        gj_assert_close(centres[k], 0.25 * k + 0.125, 1e-15);
    }
    assert_true(edges[4] == 1.0);
    uint64_t total = 0;
    assert_int_equal(gj_bhist_sample_count(h, &total), GJ_OK);
    assert_int_equal(total, 8);
    assert_int_equal(gj_bhist_reset(h), GJ_OK);
    assert_int_equal(gj_bhist_sample_count(h, &total), GJ_OK);
    assert_int_equal(total, 0);
    assert_int_equal(gj_bhist_result(h, "count", 4, count), GJ_OK);
    assert_true(count[0] == 0 && count[3] == 0);
    gj_bhist_destroy(h);
}

/* ---- The test against P(b) ---------------------------------------------------- */

/* N collisions of the mean-field model drawn by gj_pb_sample() on 1000 fine
 * bins, each given to the histogram at its fine bin's centre (the fine bins
 * nest in the histogram's, so its counts are exactly the sampler's). */
#define FINE 1000

static gj_bhist *sampled(gj_pb *pb, uint64_t seed, uint64_t n, double bins)
{
    uint64_t *counts = malloc(FINE * sizeof *counts);
    double *b = malloc(n * sizeof *b);
    assert_true(counts && b);
    assert_int_equal(gj_pb_sample(pb, seed, n, FINE, counts), GJ_OK);
    size_t m = 0;
    for (size_t k = 0; k < FINE; k++)
        for (uint64_t c = 0; c < counts[k]; c++) b[m++] = ((double)k + 0.5) / FINE;
    assert_int_equal(m, n);
    gj_bhist *h = new_bhist(bins);
    assert_int_equal(gj_bhist_accumulate(h, m, b), GJ_OK);
    free(counts);
    free(b);
    return h;
}

static void compare_theory(void **state)
{
    (void)state;
    enum { N = 100000, BINS = 20 };
    gj_pb *pb = NULL;
    assert_int_equal(gj_pb_create(&pb), GJ_OK);
    /* Monodisperse sampling at lambda = 2.1: equal radii, gap 0.1. */
    assert_int_equal(gj_pb_set(pb, "r_min", 1.0), GJ_OK);
    assert_int_equal(gj_pb_set(pb, "r_max", 1.0), GJ_OK);
    assert_int_equal(gj_pb_set(pb, "gap", 0.1), GJ_OK);
    double chi2, dof, p;
    for (uint64_t seed = 1; seed <= 3; seed++) {
        gj_bhist *h = sampled(pb, seed, N, BINS);
        assert_int_equal(gj_bhist_compare(h, 2.1, &chi2, &dof, &p), GJ_OK);
        print_message("seed %llu, lambda 2.1 vs 2.1: chi2 = %.2f, dof = %g, p = %.3g\n",
                      (unsigned long long)seed, chi2, dof, p);
        assert_true(dof == BINS - 1); /* every bin expects far more than 5 */
        assert_true(p > 0.01);
        /* A different lambda is rejected at this N. */
        double chi2b, pb_;
        assert_int_equal(gj_bhist_compare(h, 2.2, &chi2b, &dof, &pb_), GJ_OK);
        print_message("          lambda 2.1 vs 2.2: chi2 = %.1f, p = %.3g\n", chi2b, pb_);
        assert_true(pb_ < 1e-6);
        assert_int_equal(gj_bhist_compare(h, INFINITY, &chi2b, &dof, &pb_), GJ_OK);
        assert_true(pb_ < 1e-6);
        /* The measured density matches the theory's bin averages. */
        double dens[BINS], theory[BINS], integral = 0.0;
        assert_int_equal(gj_bhist_result(h, "density", BINS, dens), GJ_OK);
        assert_int_equal(gj_pb_histogram(pb, BINS, theory), GJ_OK);
        for (int k = 0; k < BINS; k++) {
            integral += dens[k] / BINS;
            double se = sqrt(theory[k] * BINS / N); /* Poisson, density units */
            assert_true(fabs(dens[k] - theory[k]) < 5.0 * se);
        }
        gj_assert_close(integral, 1.0, 1e-12);
        gj_bhist_destroy(h);
    }

    /* The paper's polydisperse model (radii U[0.8, 1.2], gap 0.1) against its
     * own exact bin probabilities passes; against the monodisperse P(b) at
     * lambda = 2.1 it is "indistinguishable" in the paper's figure, and the
     * test's verdict at this N is printed for the record. */
    assert_int_equal(gj_pb_set(pb, "r_min", 0.8), GJ_OK);
    assert_int_equal(gj_pb_set(pb, "r_max", 1.2), GJ_OK);
    gj_bhist *h = sampled(pb, 7, N, BINS);
    double prob[BINS];
    for (int k = 0; k < BINS; k++)
        assert_int_equal(gj_pb_bin_polydisperse(pb, (double)k / BINS,
                                                k + 1 == BINS ? 1.0 : (double)(k + 1) / BINS,
                                                &prob[k], NULL),
                         GJ_OK);
    double sum = 0.0;
    for (int k = 0; k < BINS; k++) sum += prob[k];
    for (int k = 0; k < BINS; k++) prob[k] /= sum; /* quadrature rounding */
    assert_int_equal(gj_bhist_compare_probs(h, BINS, prob, &chi2, &dof, &p), GJ_OK);
    print_message("polydisperse vs its own model: chi2 = %.2f, p = %.3g\n", chi2, p);
    assert_true(p > 0.01);
    assert_int_equal(gj_bhist_compare(h, 2.1, &chi2, &dof, &p), GJ_OK);
    print_message("polydisperse vs monodisperse lambda = 2.1: chi2 = %.2f, p = %.3g\n", chi2, p);
    gj_bhist_destroy(h);
    gj_pb_destroy(pb);
}

/* Hand-computed statistics, with and without merging. */
static void compare_by_hand(void **state)
{
    (void)state;
    gj_bhist *h = new_bhist(4);
    double b[40];
    const int counts[4] = {20, 10, 5, 5};
    int m = 0;
    for (int k = 0; k < 4; k++)
        for (int c = 0; c < counts[k]; c++) b[m++] = 0.25 * k + 0.1;
    assert_int_equal(gj_bhist_accumulate(h, 40, b), GJ_OK);
    const double uni[4] = {0.25, 0.25, 0.25, 0.25};
    double chi2, dof, p;
    assert_int_equal(gj_bhist_compare_probs(h, 4, uni, &chi2, &dof, &p), GJ_OK);
    /* E = 10 each: (100 + 0 + 25 + 25) / 10. */
    gj_assert_close(chi2, 15.0, 1e-14);
    assert_true(dof == 3.0);
    gj_assert_close(p, erfc(sqrt(7.5)) + 2.0 * sqrt(7.5 / PI) * exp(-7.5), 1e-13);
    /* The dilute limit (lambda = inf) is the uniform model. */
    double chi2_inf;
    assert_int_equal(gj_bhist_compare(h, INFINITY, &chi2_inf, NULL, NULL), GJ_OK);
    gj_assert_close(chi2_inf, 15.0, 1e-13);

    /* E = 2, 48, 48, 2 for 100 values: groups {0, 1} and {2, 3}. */
    gj_bhist_destroy(h);
    h = new_bhist(4);
    double v[100];
    const int c2[4] = {5, 50, 40, 5};
    m = 0;
    for (int k = 0; k < 4; k++)
        for (int c = 0; c < c2[k]; c++) v[m++] = 0.25 * k + 0.2;
    assert_int_equal(gj_bhist_accumulate(h, 100, v), GJ_OK);
    const double edge[4] = {0.02, 0.48, 0.48, 0.02};
    assert_int_equal(gj_bhist_compare_probs(h, 4, edge, &chi2, &dof, &p), GJ_OK);
    gj_assert_close(chi2, 1.0, 1e-14); /* (55 - 50)^2 / 50 + (45 - 50)^2 / 50 */
    assert_true(dof == 1.0);
    gj_assert_close(p, erfc(sqrt(0.5)), 1e-13);
    gj_bhist_destroy(h);
}

static void lambda_phi(void **state)
{
    (void)state;
    gj_bhist *h = new_bhist(20);
    double l;
    const double phi_hex = PI / (2.0 * sqrt(3.0));
    assert_int_equal(gj_bhist_lambda_from_phi(h, 0.82, 0.0, &l), GJ_OK);
    gj_assert_close(l, 2.0 * sqrt(phi_hex / 0.82), 1e-15);
    assert_true(fabs(l - 2.1) < 0.005); /* the paper's lambda = 2.1 r */
    assert_int_equal(gj_bhist_lambda_from_phi(h, phi_hex, 0.0, &l), GJ_OK);
    gj_assert_close(l, 2.0, 1e-15); /* close packing: contact */
    assert_int_equal(gj_bhist_lambda_from_phi(h, 0.82, 0.4, &l), GJ_OK);
    gj_assert_close(l, 2.0 * sqrt((1.0 + 0.16 / 12.0) * phi_hex / 0.82), 1e-15);
    l = -1.0;
    gj_assert_fails(gj_bhist_lambda_from_phi(h, 0.95, 0.0, &l), GJ_ERR_INVALID,
                    gj_bhist_errmsg(h), "denser than the triangular packing");
    gj_assert_fails(gj_bhist_lambda_from_phi(h, 0.0, 0.0, &l), GJ_ERR_INVALID,
                    gj_bhist_errmsg(h), "phi must be in (0, 1), got 0");
    gj_assert_fails(gj_bhist_lambda_from_phi(h, 0.5, 2.0, &l), GJ_ERR_INVALID,
                    gj_bhist_errmsg(h), "p must be in [0, 2), got 2");
    gj_assert_fails(gj_bhist_lambda_from_phi(h, 0.5, 0.0, NULL), GJ_ERR_NULL, gj_bhist_errmsg(h),
                    "lambda");
    assert_true(isnan(l)); /* a failure's output is NaN */
    gj_bhist_destroy(h);
}

/* ---- Errors --------------------------------------------------------------- */

static void errors(void **state)
{
    (void)state;
    assert_int_equal(gj_bhist_create(NULL), GJ_ERR_NULL);
    gj_bhist_destroy(NULL);
    assert_string_equal(gj_bhist_errmsg(NULL), "handle is NULL");
    gj_bhist *h = new_bhist(20);
    gj_assert_fails(gj_bhist_set(h, "bins", 0), GJ_ERR_INVALID, gj_bhist_errmsg(h), "bins");
    gj_assert_fails(gj_bhist_set(h, "bins", 2e6), GJ_ERR_INVALID, gj_bhist_errmsg(h), "bins");
    gj_assert_fails(gj_bhist_set(h, "bins", 3.5), GJ_ERR_INVALID, gj_bhist_errmsg(h), "integer");

    double b[3] = {0.5, 1.5, 0.2}, out[21], chi2 = -1.0;
    uint64_t total;
    assert_int_equal(gj_bhist_accumulate(NULL, 3, b), GJ_ERR_NULL);
    gj_assert_fails(gj_bhist_accumulate(h, 3, NULL), GJ_ERR_NULL, gj_bhist_errmsg(h), "b");
    gj_assert_fails(gj_bhist_accumulate(h, 3, b), GJ_ERR_INVALID, gj_bhist_errmsg(h),
                    "b[1] must be in [0, 1], got 1.5");
    b[1] = NAN;
    gj_assert_fails(gj_bhist_accumulate(h, 3, b), GJ_ERR_INVALID, gj_bhist_errmsg(h), "got nan");
    b[1] = -0.1;
    gj_assert_fails(gj_bhist_accumulate(h, 3, b), GJ_ERR_INVALID, gj_bhist_errmsg(h), "b[1]");
    assert_int_equal(gj_bhist_sample_count(h, &total), GJ_OK);
    assert_int_equal(total, 0); /* nothing was added */
    gj_assert_fails(gj_bhist_sample_count(h, NULL), GJ_ERR_NULL, gj_bhist_errmsg(h), "total");

    /* Before any value. */
    gj_assert_fails(gj_bhist_result(h, "density", 20, out), GJ_ERR_STATE, gj_bhist_errmsg(h),
                    "no");
    gj_assert_fails(gj_bhist_compare(h, 2.1, &chi2, NULL, NULL), GJ_ERR_STATE,
                    gj_bhist_errmsg(h), "no values");
    gj_assert_fails(gj_bhist_result(h, "edges", 20, out), GJ_ERR_SIZE, gj_bhist_errmsg(h),
                    "n must be >= 21 for 'edges' (bins = 20), got 20");
    gj_assert_fails(gj_bhist_result(h, "Density", 20, out), GJ_ERR_UNKNOWN_PARAM,
                    gj_bhist_errmsg(h), "no result named 'Density'");
    gj_assert_fails(gj_bhist_result(h, "count", 20, NULL), GJ_ERR_NULL, gj_bhist_errmsg(h),
                    "out");

    /* Too few values for two groups of 5 expected. */
    b[1] = 0.7;
    assert_int_equal(gj_bhist_accumulate(h, 3, b), GJ_OK);
    gj_assert_fails(gj_bhist_compare(h, 2.1, &chi2, NULL, NULL), GJ_ERR_STATE,
                    gj_bhist_errmsg(h), "3 values leave 0 group(s)");
    gj_assert_fails(gj_bhist_compare(h, 1.9, &chi2, NULL, NULL), GJ_ERR_INVALID,
                    gj_bhist_errmsg(h), "lambda must be >= 2");
    gj_assert_fails(gj_bhist_compare(h, NAN, &chi2, NULL, NULL), GJ_ERR_INVALID,
                    gj_bhist_errmsg(h), "got nan");
    gj_assert_fails(gj_bhist_compare(h, 2.1, NULL, NULL, NULL), GJ_ERR_NULL, gj_bhist_errmsg(h),
                    "chi2");
    assert_true(isnan(chi2)); /* a failure's output is NaN */

    /* Caller probabilities. */
    double prob[20];
    for (int k = 0; k < 20; k++) prob[k] = 0.05;
    gj_assert_fails(gj_bhist_compare_probs(h, 19, prob, &chi2, NULL, NULL), GJ_ERR_SIZE,
                    gj_bhist_errmsg(h), "n must equal bins = 20, got 19");
    prob[4] = -0.05;
    gj_assert_fails(gj_bhist_compare_probs(h, 20, prob, &chi2, NULL, NULL), GJ_ERR_INVALID,
                    gj_bhist_errmsg(h), "prob[4] must be finite and >= 0");
    prob[4] = 0.06;
    gj_assert_fails(gj_bhist_compare_probs(h, 20, prob, &chi2, NULL, NULL), GJ_ERR_INVALID,
                    gj_bhist_errmsg(h), "prob must sum to 1");

    /* bins is fixed while values are held. */
    assert_int_equal(gj_bhist_set(h, "bins", 10), GJ_OK);
    gj_assert_fails(gj_bhist_accumulate(h, 3, b), GJ_ERR_STATE, gj_bhist_errmsg(h), "gj_bhist_reset");
    gj_assert_fails(gj_bhist_result(h, "count", 20, out), GJ_ERR_STATE, gj_bhist_errmsg(h),
                    "bins changed (now 10) while 3 values are held in 20 bins");
    assert_int_equal(gj_bhist_reset(h), GJ_OK);
    assert_int_equal(gj_bhist_accumulate(h, 3, b), GJ_OK);
    gj_assert_fails(gj_bhist_result(h, "count", 9, out), GJ_ERR_SIZE, gj_bhist_errmsg(h),
                    "n must be >= 10");
    assert_int_equal(gj_bhist_result(h, "count", 10, out), GJ_OK);
    assert_true(out[5] == 1.0 && out[7] == 1.0 && out[2] == 1.0);
    gj_bhist_destroy(h);
}

static const struct CMUnitTest gamma_tests[] = {
    cmocka_unit_test(gamma_tail),
};
static const struct CMUnitTest histogram_tests[] = {
    cmocka_unit_test(histogram),
};
static const struct CMUnitTest compare_tests[] = {
    cmocka_unit_test(compare_theory),
    cmocka_unit_test(compare_by_hand),
    cmocka_unit_test(lambda_phi),
};
static const struct CMUnitTest error_tests[] = {
    cmocka_unit_test(errors),
};

GJ_TEST_MAIN(GJ_GROUP("gamma", gamma_tests), GJ_GROUP("histogram", histogram_tests),
             GJ_GROUP("compare", compare_tests), GJ_GROUP("errors", error_tests))

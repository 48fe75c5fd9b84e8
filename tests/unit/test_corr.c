/* Pair correlation: exact pair counts and peaks of a triangular lattice,
 * g(r) = 1 for an ideal gas, the decay length of a synthetic g(r), bad
 * input. */
#include "gj_test.h"
#include "gj_rng.h"
#include <stdlib.h>
#include <granjet/granjet.h>

#define PI 3.14159265358979323846

static double gauss(rng *r)
{
    double u = 1.0 - uniform(r), v = uniform(r);
    return sqrt(-2.0 * log(u)) * cos(2.0 * PI * v);
}

static gj_corr *new_corr(double r_max, double bins, double x0, double x1, double y0, double y1)
{
    gj_corr *c = NULL;
    assert_int_equal(gj_corr_create(&c), GJ_OK);
    assert_int_equal(gj_corr_set(c, "r_max", r_max), GJ_OK);
    assert_int_equal(gj_corr_set(c, "bins", bins), GJ_OK);
    assert_int_equal(gj_corr_set(c, "x_min", x0), GJ_OK);
    assert_int_equal(gj_corr_set(c, "x_max", x1), GJ_OK);
    assert_int_equal(gj_corr_set(c, "y_min", y0), GJ_OK);
    assert_int_equal(gj_corr_set(c, "y_max", y1), GJ_OK);
    return c;
}

/* ---- Triangular lattice ------------------------------------------------- */

#define LAT_A 2.03 /* spacing: no neighbour distance near a bin edge of 0.1 */
#define LAT_RMAX 20.0
#define LAT_BINS 200
#define LAT_HALF 50.0 /* region [-50, 50]^2, inner region [-30, 30]^2 */

/* Lattice points covering [-60, 60]^2 (more than the region). */
static size_t lattice(double *x, double *y, size_t cap)
{
    size_t n = 0;
    const double h = LAT_A * sqrt(3.0) / 2.0;
    for (int j = -40; j <= 40; j++)
        for (int i = -35; i <= 35; i++) {
            double px = (i + 0.5 * (j & 1)) * LAT_A, py = j * h;
            if (fabs(px) > 60.0 || fabs(py) > 60.0) continue;
            assert_true(n < cap);
            x[n] = px;
            y[n] = py;
            n++;
        }
    return n;
}

static void lattice_counts_and_peaks(void **state)
{
    (void)state;
    enum { CAP = 6000 };
    double *x = malloc(CAP * sizeof *x), *y = malloc(CAP * sizeof *y);
    assert_true(x && y);
    size_t n = lattice(x, y, CAP);

    /* Expected: every first centre sees the same lattice vectors. */
    const double dr = LAT_RMAX / LAT_BINS;
    double shells[LAT_BINS] = {0};
    for (int j = -15; j <= 15; j++)
        for (int i = -15; i <= 15; i++) {
            if (i == 0 && j == 0) continue;
            double vx = (i + 0.5 * j) * LAT_A, vy = j * LAT_A * sqrt(3.0) / 2.0;
            double d = sqrt(vx * vx + vy * vy);
            if (d >= LAT_RMAX) continue;
            double u = d / dr;
            assert_true(fabs(u - round(u)) > 1e-6); /* binning is unambiguous */
            shells[(size_t)u] += 1.0;
        }
    size_t inner = 0;
    for (size_t k = 0; k < n; k++)
        if (fabs(x[k]) <= LAT_HALF - LAT_RMAX && fabs(y[k]) <= LAT_HALF - LAT_RMAX) inner++;

    /* Through a grains handle, and through plain arrays: the same counts. */
    gj_grains *g = NULL;
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    double *zero = calloc(n, sizeof *zero), *one = malloc(n * sizeof *one);
    assert_true(zero && one);
    for (size_t k = 0; k < n; k++) one[k] = 1.0;
    assert_int_equal(gj_grains_add(g, n, x, y, zero, zero, zero, one, NULL), GJ_OK);
    gj_corr *c = new_corr(LAT_RMAX, LAT_BINS, -LAT_HALF, LAT_HALF, -LAT_HALF, LAT_HALF);
    gj_corr *c2 = new_corr(LAT_RMAX, LAT_BINS, -LAT_HALF, LAT_HALF, -LAT_HALF, LAT_HALF);
    assert_int_equal(gj_corr_accumulate(c, g), GJ_OK);
    assert_int_equal(gj_corr_accumulate_array(c2, n, x, y), GJ_OK);

    size_t frames = 0;
    uint64_t centres = 0;
    assert_int_equal(gj_corr_frame_count(c, &frames, &centres), GJ_OK);
    assert_int_equal(frames, 1);
    assert_int_equal(centres, inner);
    double count[LAT_BINS], count2[LAT_BINS], r[LAT_BINS], C[LAT_BINS];
    assert_int_equal(gj_corr_result(c, "count", LAT_BINS, count), GJ_OK);
    assert_int_equal(gj_corr_result(c2, "count", LAT_BINS, count2), GJ_OK);
    assert_int_equal(gj_corr_result(c, "r", LAT_BINS, r), GJ_OK);
    assert_int_equal(gj_corr_result(c, "C", LAT_BINS, C), GJ_OK);
    for (size_t k = 0; k < LAT_BINS; k++) {
        assert_true(count[k] == shells[k] * (double)inner); /* exact */
        assert_true(count2[k] == count[k]);
        gj_assert_close(r[k], (k + 0.5) * dr, 1e-14);
        /* C per first centre: the shell's multiplicity over dr r. */
        gj_assert_close(C[k], shells[k] / (dr * r[k]), 1e-13);
    }
    /* The first shells: 6 neighbours at a, sqrt 3 a and 2 a. */
    assert_true(shells[(size_t)(LAT_A / dr)] == 6.0);
    assert_true(shells[(size_t)(sqrt(3.0) * LAT_A / dr)] == 6.0);
    assert_true(shells[(size_t)(2.0 * LAT_A / dr)] == 6.0);

    /* Peaks, resolved one bin apart: at a sqrt(n) for the Loeschian n. */
    assert_int_equal(gj_corr_set(c, "peak_window", 0.1), GJ_OK);
    static const double loesch[] = {1, 3, 4, 7, 9, 12, 13, 16, 19, 21, 25};
    const size_t nl = sizeof loesch / sizeof loesch[0];
    double rp[LAT_BINS], gp[LAT_BINS];
    size_t np = 0;
    assert_int_equal(gj_corr_peaks(c, 0, NULL, NULL, &np), GJ_OK);
    assert_true(np >= nl);
    assert_int_equal(gj_corr_peaks(c, LAT_BINS, rp, gp, &np), GJ_OK);
    for (size_t p = 0; p < nl; p++) {
        double want = LAT_A * sqrt(loesch[p]);
        if (!(fabs(rp[p] - want) <= 0.5 * dr)) {
            print_error("peak %zu at %.4f, expected %.4f\n", p, rp[p], want);
            fail();
        }
        assert_true(gp[p] > 1.0);
    }
    /* Only shell bins can be peaks. */
    for (size_t p = 0; p < np; p++) assert_true(shells[(size_t)(rp[p] / dr)] > 0.0);

    /* A second frame doubles every count. */
    assert_int_equal(gj_corr_accumulate(c, g), GJ_OK);
    assert_int_equal(gj_corr_result(c, "count", LAT_BINS, count2), GJ_OK);
    for (size_t k = 0; k < LAT_BINS; k++) assert_true(count2[k] == 2.0 * count[k]);

    gj_corr_destroy(c);
    gj_corr_destroy(c2);
    gj_grains_destroy(g);
    free(zero);
    free(one);
    free(x);
    free(y);
}

/* ---- Ideal gas ------------------------------------------------------------ */

/* N uniform points in [0, L]^2, region = the box: g = 1 in every bin. The
 * ordered pair counts are correlated (a pair of two first centres counts
 * twice; shells of neighbouring centres overlap), so the standard error of
 * g_k, measured over 40 seeds of one frame, is 1.0 to 1.6 times
 * sqrt(2 / H_k). Every bin must lie within 6 sqrt(2 / H_k) of 1, and the
 * mean of the outer half (r in [5, 10), where an edge bias would show most:
 * without the guard it is several per cent) within 0.3 %. */
static void ideal_gas(void **state)
{
    (void)state;
    enum { N = 20000, FRAMES = 4, BINS = 20 };
    const double L = 200.0, rmax = 10.0;
    double *x = malloc(N * sizeof *x), *y = malloc(N * sizeof *y);
    assert_true(x && y);
    gj_corr *c = new_corr(rmax, BINS, 0.0, L, 0.0, L);
    rng s = {12345};
    for (int f = 0; f < FRAMES; f++) {
        for (int k = 0; k < N; k++) {
            x[k] = L * uniform(&s);
            y[k] = L * uniform(&s);
        }
        assert_int_equal(gj_corr_accumulate_array(c, N, x, y), GJ_OK);
    }
    double g[BINS], count[BINS], C[BINS];
    assert_int_equal(gj_corr_result(c, "g", BINS, g), GJ_OK);
    assert_int_equal(gj_corr_result(c, "count", BINS, count), GJ_OK);
    assert_int_equal(gj_corr_result(c, "C", BINS, C), GJ_OK);
    double outer = 0.0, worst = 0.0;
    const double n_density = N / (L * L);
    for (int k = 0; k < BINS; k++) {
        double se = sqrt(2.0 / count[k]), z = (g[k] - 1.0) / se;
        if (k >= BINS / 2) outer += g[k] / (BINS / 2);
        worst = fmax(worst, fabs(z));
        if (!(fabs(z) <= 6.0)) {
            print_error("bin %d: g = %.5f, %.2f standard errors from 1\n", k, g[k], z);
            fail();
        }
        /* C tends to 2 pi n g (n = N / A, not (N - 1) / A: 5e-5 apart). */
        gj_assert_close(C[k] / (2.0 * PI * n_density), g[k], 1e-4);
    }
    print_message("ideal gas: worst bin %.2f sqrt(2 / H), outer mean g - 1 = %.2e\n", worst,
                  outer - 1.0);
    assert_true(fabs(outer - 1.0) < 3e-3);
    /* No structure in a gas: no peak is significant enough to fit. */
    double ell;
    gj_assert_fails(gj_corr_decay(c, &ell, NULL, NULL, NULL), GJ_ERR_STATE, gj_corr_errmsg(c),
                    "usable peaks");
    gj_corr_destroy(c);
    free(x);
    free(y);
}

/* ---- Decay of a synthetic g(r) ------------------------------------------- */

/* g(r) = 1 + A exp(-r / ell) cos(2 pi (r - 2) / xi) beyond contact, sampled
 * every 0.05 radii; xi is a multiple of the step, so every peak sits at the
 * same offset from its sample and the noiseless peak heights decay exactly
 * as exp(-r / ell). */
#define SYN_N 401
#define SYN_DR 0.05

static void synthetic(double *r, double *g, double ell, double amp, double noise, uint64_t seed)
{
    rng s = {seed};
    for (int k = 0; k < SYN_N; k++) {
        r[k] = k * SYN_DR;
        g[k] = r[k] < 1.8 ? 0.0 : 1.0 + amp * exp(-r[k] / ell) * cos(PI * (r[k] - 2.0));
        if (noise > 0.0) g[k] += noise * gauss(&s);
    }
}

static void decay_exact(void **state)
{
    (void)state;
    gj_corr *c = NULL;
    assert_int_equal(gj_corr_create(&c), GJ_OK);
    double r[SYN_N], g[SYN_N], rp[32], gp[32], ell, err, amp;
    size_t np, used;
    const double ells[] = {2.8, 3.5, 6.0};
    for (int e = 0; e < 3; e++) {
        synthetic(r, g, ells[e], 3.0, 0.0, 1);
        assert_int_equal(gj_corr_find_peaks(c, SYN_N, r, g, 32, rp, gp, &np), GJ_OK);
        /* Near 2, 4, ..., 18, and 20 unless its maximum falls on the last sample. */
        assert_true(np == 9 || np == 10);
        for (size_t p = 0; p < np; p++) assert_true(fabs(rp[p] - 2.0 * (p + 1)) < 0.1);
        assert_int_equal(gj_corr_fit_decay(c, np, rp, gp, NULL, &ell, &err, &amp, &used), GJ_OK);
        assert_int_equal(used, np - 1); /* decay_skip = 1 leaves out the first */
        gj_assert_close(ell, ells[e], 1e-9);
        assert_true(err < 1e-8);
        gj_assert_close(amp, 3.0, 0.01 * 3.0);
    }
    gj_corr_destroy(c);
}

/* With Gaussian noise of sigma = 0.003 on g, over 20 seeds: each fit within
 * 5 of its standard errors of ell (measured worst 3.7), the mean within 1.5 %
 * (measured +0.97 %: taking the largest noisy sample near a flat maximum
 * overestimates the smaller, farther peaks, which lengthens ell), and the
 * reported error honest: the spread over the seeds within a factor 2 of it
 * (measured 1.3). */
static void decay_noisy(void **state)
{
    (void)state;
    gj_corr *c = NULL;
    assert_int_equal(gj_corr_create(&c), GJ_OK);
    enum { SEEDS = 20 };
    const double ell0 = 3.5, noise = 0.003;
    double r[SYN_N], g[SYN_N], rp[64], gp[64], sg[64], ell, err;
    double sum = 0.0, sum2 = 0.0, sum_err = 0.0, worst = 0.0;
    for (int s = 0; s < SEEDS; s++) {
        synthetic(r, g, ell0, 3.0, noise, 100 + (uint64_t)s);
        size_t np, used;
        assert_int_equal(gj_corr_find_peaks(c, SYN_N, r, g, 64, rp, gp, &np), GJ_OK);
        assert_true(np >= 4 && np <= 64);
        for (size_t p = 0; p < np; p++) sg[p] = noise;
        assert_int_equal(gj_corr_fit_decay(c, np, rp, gp, sg, &ell, &err, NULL, &used), GJ_OK);
        assert_true(used >= 3);
        double z = (ell - ell0) / err;
        worst = fmax(worst, fabs(z));
        assert_true(fabs(z) < 5.0);
        sum += ell;
        sum2 += ell * ell;
        sum_err += err;
    }
    double mean = sum / SEEDS, spread = sqrt((sum2 - SEEDS * mean * mean) / (SEEDS - 1));
    double mean_err = sum_err / SEEDS;
    print_message("noisy decay: mean ell %.4f, spread %.4f, mean error %.4f, worst %.2f sigma\n",
                  mean, spread, mean_err, worst);
    assert_true(fabs(mean - ell0) < 0.015 * ell0);
    assert_true(spread < 2.0 * mean_err && spread > 0.5 * mean_err);
    gj_corr_destroy(c);
}

/* ---- Errors ---------------------------------------------------------------- */

static void errors(void **state)
{
    (void)state;
    assert_int_equal(gj_corr_create(NULL), GJ_ERR_NULL);
    gj_corr_destroy(NULL);
    gj_corr *c = NULL;
    assert_int_equal(gj_corr_create(&c), GJ_OK);
    double v = 0.0;
    assert_int_equal(gj_corr_get(c, "r_max", &v), GJ_OK);
    assert_true(v == 20.0);
    assert_int_equal(gj_corr_get(c, "bins", &v), GJ_OK);
    assert_true(v == 200.0);

    /* Parameters out of their domain. */
    gj_assert_fails(gj_corr_set(c, "r_max", 0.0), GJ_ERR_INVALID, gj_corr_errmsg(c), "r_max");
    gj_assert_fails(gj_corr_set(c, "r_max", -1.0), GJ_ERR_INVALID, gj_corr_errmsg(c), "got -1");
    gj_assert_fails(gj_corr_set(c, "bins", 0.0), GJ_ERR_INVALID, gj_corr_errmsg(c), "bins");
    gj_assert_fails(gj_corr_set(c, "bins", 1e7), GJ_ERR_INVALID, gj_corr_errmsg(c),
                    "bins must be in [1, 1000000], got 10000000");
    gj_assert_fails(gj_corr_set(c, "bins", 2.5), GJ_ERR_INVALID, gj_corr_errmsg(c), "integer");
    gj_assert_fails(gj_corr_set(c, "x_min", NAN), GJ_ERR_INVALID, gj_corr_errmsg(c), "nan");
    assert_int_equal(gj_corr_set(c, "nope", 1.0), GJ_ERR_UNKNOWN_PARAM);
    assert_int_equal(gj_corr_get(c, "r_max", &v), GJ_OK);
    assert_true(v == 20.0); /* unchanged */

    /* NULL arguments. */
    double x[4] = {1, 2, 3, 4}, y[4] = {1, 2, 3, 4}, out[200];
    size_t np;
    assert_int_equal(gj_corr_accumulate(NULL, NULL), GJ_ERR_NULL);
    gj_assert_fails(gj_corr_accumulate(c, NULL), GJ_ERR_NULL, gj_corr_errmsg(c), "grains");
    gj_assert_fails(gj_corr_accumulate_array(c, 4, NULL, y), GJ_ERR_NULL, gj_corr_errmsg(c), "x");
    gj_assert_fails(gj_corr_result(c, "r", 200, NULL), GJ_ERR_NULL, gj_corr_errmsg(c), "out");
    gj_assert_fails(gj_corr_peaks(c, 0, NULL, NULL, NULL), GJ_ERR_NULL, gj_corr_errmsg(c),
                    "npeaks");
    gj_assert_fails(gj_corr_peaks(c, 5, NULL, out, &np), GJ_ERR_NULL, gj_corr_errmsg(c),
                    "r_peak");
    assert_int_equal(gj_corr_frame_count(NULL, NULL, NULL), GJ_ERR_NULL);
    assert_string_equal(gj_corr_errmsg(NULL), "handle is NULL");

    /* Region too small for the guard, in either direction. */
    assert_int_equal(gj_corr_set(c, "x_min", 0.0), GJ_OK);
    assert_int_equal(gj_corr_set(c, "x_max", 30.0), GJ_OK);
    gj_assert_fails(gj_corr_accumulate_array(c, 4, x, y), GJ_ERR_INVALID, gj_corr_errmsg(c),
                    "region width x_max - x_min = 30 - 0 must be finite and > 2 r_max = 40");
    assert_int_equal(gj_corr_set(c, "x_max", -10.0), GJ_OK);
    gj_assert_fails(gj_corr_accumulate_array(c, 4, x, y), GJ_ERR_INVALID, gj_corr_errmsg(c),
                    "region width");
    assert_int_equal(gj_corr_set(c, "x_max", 100.0), GJ_OK);
    assert_int_equal(gj_corr_set(c, "y_min", 0.0), GJ_OK);
    assert_int_equal(gj_corr_set(c, "y_max", 40.0), GJ_OK);
    gj_assert_fails(gj_corr_accumulate_array(c, 4, x, y), GJ_ERR_INVALID, gj_corr_errmsg(c),
                    "region height");
    assert_int_equal(gj_corr_set(c, "y_max", 1e308), GJ_OK);
    assert_int_equal(gj_corr_set(c, "y_min", -1e308), GJ_OK);
    gj_assert_fails(gj_corr_accumulate_array(c, 4, x, y), GJ_ERR_INVALID, gj_corr_errmsg(c),
                    "must be finite");
    assert_int_equal(gj_corr_set(c, "y_max", 1e200), GJ_OK);
    assert_int_equal(gj_corr_set(c, "y_min", 0.0), GJ_OK);
    assert_int_equal(gj_corr_set(c, "x_max", 1e200), GJ_OK);
    gj_assert_fails(gj_corr_accumulate_array(c, 4, x, y), GJ_ERR_INVALID, gj_corr_errmsg(c),
                    "region area 1e+200 x 1e+200 overflows");
    assert_int_equal(gj_corr_set(c, "x_max", 100.0), GJ_OK);
    assert_int_equal(gj_corr_set(c, "y_max", 100.0), GJ_OK);
    size_t frames = 9;
    assert_int_equal(gj_corr_frame_count(c, &frames, NULL), GJ_OK);
    assert_int_equal(frames, 0);

    /* Bad coordinates: the message names the entry; nothing is added. */
    x[2] = NAN;
    gj_assert_fails(gj_corr_accumulate_array(c, 4, x, y), GJ_ERR_INVALID, gj_corr_errmsg(c),
                    "x[2] must be finite, got nan");
    x[2] = 3.0;
    y[3] = -INFINITY;
    gj_assert_fails(gj_corr_accumulate_array(c, 4, x, y), GJ_ERR_INVALID, gj_corr_errmsg(c),
                    "y[3]");
    y[3] = 4.0;

    /* Results: names, sizes, state. */
    gj_assert_fails(gj_corr_result(c, "G", 200, out), GJ_ERR_UNKNOWN_PARAM, gj_corr_errmsg(c),
                    "no result named 'G'");
    gj_assert_fails(gj_corr_result(c, "r", 199, out), GJ_ERR_SIZE, gj_corr_errmsg(c),
                    "n must be >= bins = 200, got 199");
    assert_int_equal(gj_corr_result(c, "r", 200, out), GJ_OK); /* before any frame */
    gj_assert_fails(gj_corr_result(c, "g", 200, out), GJ_ERR_STATE, gj_corr_errmsg(c),
                    "no pair statistics");
    gj_assert_fails(gj_corr_peaks(c, 0, NULL, NULL, &np), GJ_ERR_STATE, gj_corr_errmsg(c),
                    "no pair statistics");
    double ell = -1.0;
    gj_assert_fails(gj_corr_decay(c, &ell, NULL, NULL, NULL), GJ_ERR_STATE, gj_corr_errmsg(c),
                    "no pair statistics");
    assert_true(isnan(ell)); /* a failure's output is NaN */
    /* A frame whose points all miss the inner region counts, but gives no
     * statistics. */
    assert_int_equal(gj_corr_accumulate_array(c, 4, x, y), GJ_OK);
    gj_assert_fails(gj_corr_result(c, "C", 200, out), GJ_ERR_STATE, gj_corr_errmsg(c),
                    "1 frames with 0 first centres");

    /* The histogram geometry is fixed by the first frame. */
    assert_int_equal(gj_corr_set(c, "bins", 100), GJ_OK);
    gj_assert_fails(gj_corr_accumulate_array(c, 4, x, y), GJ_ERR_STATE, gj_corr_errmsg(c),
                    "gj_corr_reset");
    gj_assert_fails(gj_corr_result(c, "r", 200, out), GJ_ERR_STATE, gj_corr_errmsg(c),
                    "changed");
    assert_int_equal(gj_corr_set(c, "bins", 200), GJ_OK);
    assert_int_equal(gj_corr_set(c, "r_max", 10), GJ_OK);
    gj_assert_fails(gj_corr_accumulate_array(c, 4, x, y), GJ_ERR_STATE, gj_corr_errmsg(c),
                    "r_max or bins changed");
    assert_int_equal(gj_corr_reset(c), GJ_OK);
    assert_int_equal(gj_corr_accumulate_array(c, 4, x, y), GJ_OK);
    assert_int_equal(gj_corr_result(c, "r", 200, out), GJ_OK);
    gj_assert_close(out[0], 0.025, 1e-15); /* the new geometry: 10 / 200 / 2 */

    /* Peak search and fit on caller arrays. */
    double r3[3] = {0, 1, 1}, g3[3] = {0, 2, 0}, rp[4], gp[4];
    gj_assert_fails(gj_corr_find_peaks(c, 2, r3, g3, 4, rp, gp, &np), GJ_ERR_SIZE,
                    gj_corr_errmsg(c), "nr must be >= 3, got 2");
    gj_assert_fails(gj_corr_find_peaks(c, 3, r3, g3, 4, rp, gp, &np), GJ_ERR_INVALID,
                    gj_corr_errmsg(c), "r must increase strictly: r[2] = 1 after r[1] = 1");
    r3[2] = 2.0;
    g3[0] = INFINITY;
    gj_assert_fails(gj_corr_find_peaks(c, 3, r3, g3, 4, rp, gp, &np), GJ_ERR_INVALID,
                    gj_corr_errmsg(c), "g[0]");
    g3[0] = 0.0;
    assert_int_equal(gj_corr_find_peaks(c, 3, r3, g3, 4, rp, gp, &np), GJ_OK);
    assert_int_equal(np, 1);
    assert_true(rp[0] == 1.0 && gp[0] == 2.0);
    g3[1] = 0.9; /* a maximum below the ideal-gas level is no peak */
    assert_int_equal(gj_corr_find_peaks(c, 3, r3, g3, 4, rp, gp, &np), GJ_OK);
    assert_int_equal(np, 0);

    double pr[4] = {2, 4, 6, 8}, ph[4] = {3, 2, 1.5, 1.25}, ps[4] = {0.01, 0.01, 0.01, 0.01};
    double err, amp;
    size_t used;
    assert_int_equal(gj_corr_fit_decay(c, 4, pr, ph, ps, &ell, &err, &amp, &used), GJ_OK);
    /* g - 1 = 2, 1, 0.5, 0.25 with the first skipped: halves every 2 radii. */
    gj_assert_close(ell, 2.0 / log(2.0), 1e-12);
    assert_int_equal(used, 3);
    ps[2] = 0.0;
    gj_assert_fails(gj_corr_fit_decay(c, 4, pr, ph, ps, &ell, &err, &amp, &used), GJ_ERR_INVALID,
                    gj_corr_errmsg(c), "sigma[2] must be finite and > 0, got 0");
    ps[2] = 0.01;
    pr[3] = 6.0;
    gj_assert_fails(gj_corr_fit_decay(c, 4, pr, ph, ps, &ell, &err, &amp, &used), GJ_ERR_INVALID,
                    gj_corr_errmsg(c), "r_peak must increase strictly");
    pr[3] = 8.0;
    /* The snr cut stops at the first insignificant peak. */
    assert_int_equal(gj_corr_set(c, "decay_snr", 60.0), GJ_OK);
    gj_assert_fails(gj_corr_fit_decay(c, 4, pr, ph, ps, &ell, &err, &amp, &used), GJ_ERR_STATE,
                    gj_corr_errmsg(c), "at least 2 usable peaks, has 1");
    assert_int_equal(gj_corr_set(c, "decay_snr", 3.0), GJ_OK);
    /* Equal weights need 3 points; growing heights do not decay. */
    gj_assert_fails(gj_corr_fit_decay(c, 3, pr, ph, NULL, &ell, &err, &amp, &used), GJ_ERR_STATE,
                    gj_corr_errmsg(c), "at least 3 usable peaks, has 2");
    double up[4] = {1.5, 2, 3, 4};
    gj_assert_fails(gj_corr_fit_decay(c, 4, pr, up, ps, &ell, &err, &amp, &used), GJ_ERR_STATE,
                    gj_corr_errmsg(c), "do not decay");
    gj_corr_destroy(c);
}

static const struct CMUnitTest lattice_tests[] = {
    cmocka_unit_test(lattice_counts_and_peaks),
};
static const struct CMUnitTest gas_tests[] = {
    cmocka_unit_test(ideal_gas),
};
static const struct CMUnitTest decay_tests[] = {
    cmocka_unit_test(decay_exact),
    cmocka_unit_test(decay_noisy),
};
static const struct CMUnitTest error_tests[] = {
    cmocka_unit_test(errors),
};

GJ_TEST_MAIN(GJ_GROUP("lattice", lattice_tests), GJ_GROUP("gas", gas_tests),
             GJ_GROUP("decay", decay_tests), GJ_GROUP("errors", error_tests))

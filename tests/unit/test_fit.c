/* fit: weighted lines of A - B against D(mu), the joint stick/slip fit with
 * a shared slope, the shared-slope test and its distribution tails.
 *
 * The Monte Carlo tests use seeded GSL streams, so they are deterministic;
 * their tolerances are 4 standard errors of the estimated quantity (derived
 * beside each check), i.e. the seeds are not tuned: any seed passes with
 * probability ~ 1 - 6e-5 per check. The measured numbers are printed on
 * stderr (see the meson test log) and recorded in doc/theory.md, section 6. */
#include "gj_test.h"
#include <granjet/granjet.h>

#include <float.h>
#include <stdlib.h>
#include <gsl/gsl_randist.h>

#include "base/stats.h" /* private: the tails (granjet_internal_dep) */
#include "base/rng.h"       /* private: seeded GSL streams */

#define PI_L 3.141592653589793238462643383279502884L

static gj_fit *new_fit(void)
{
    gj_fit *fit = NULL;
    assert_int_equal(gj_fit_create(&fit), GJ_OK);
    assert_non_null(fit);
    return fit;
}

static gsl_rng *new_rng(uint64_t seed)
{
    gsl_rng *r = gj_rng_new(seed);
    assert_non_null(r);
    return r;
}

/* Running mean and standard deviation (Welford). */
typedef struct {
    double n, mean, m2;
} moments;

static void mom_add(moments *m, double v)
{
    m->n += 1.0;
    double d = v - m->mean;
    m->mean += d / m->n;
    m->m2 += d * (v - m->mean);
}

static double mom_std(const moments *m)
{
    return sqrt(m->m2 / (m->n - 1.0));
}

/* |a - e| <= tol (absolute), with a readable failure. */
#define assert_within(actual, expected, tol)                                                       \
    do {                                                                                           \
        double a_ = (actual), e_ = (expected), t_ = (tol);                                         \
        if (!(fabs(a_ - e_) <= t_)) {                                                              \
            print_error("%s = %.10g, expected %.10g +- %.3g\n", #actual, a_, e_, t_);              \
            fail();                                                                                \
        }                                                                                          \
    } while (0)

/* |a - e| <= tol |e| (relative). */
#define assert_rel(actual, expected, tol)                                                          \
    do {                                                                                           \
        double a_ = (actual), e_ = (expected), t_ = (tol);                                         \
        if (!(fabs(a_ - e_) <= t_ * fabs(e_))) {                                                   \
            print_error("%s = %.17g, expected %.17g (relative tolerance %.3g, off by %.3g)\n",     \
                        #actual, a_, e_, t_, fabs(a_ - e_) / fabs(e_));                            \
            fail();                                                                                \
        }                                                                                          \
    } while (0)

/* ------------------------------------------------------------------------ */
/* exact: noise-free data                                                    */

static void line_exact(void **state)
{
    (void)state;
    gj_fit *fit = new_fit();
    const double x[] = {0.1, 0.25, 0.4, 0.55, 0.7, 0.9};
    const double sigma[] = {0.01, 0.02, 0.015, 0.03, 0.01, 0.05};
    const double c0 = 0.62, c1 = 1.7;
    double y[6];
    for (int i = 0; i < 6; i++) y[i] = c0 - c1 * x[i];
    double coef[2], cov[4], chi2;
    assert_int_equal(gj_fit_line(fit, 6, x, y, sigma, coef, cov, &chi2), GJ_OK);
    gj_assert_close(coef[0], c0, 1e-12);
    gj_assert_close(coef[1], c1, 1e-12);
    assert_true(chi2 >= 0.0 && chi2 < 1e-20);
    fprintf(stderr, "line_exact: C0 err %.2e, C1 err %.2e, chi2 %.2e\n", coef[0] - c0, coef[1] - c1,
            chi2);
    /* cov and chi2 may be NULL; coef is the same. */
    double coef2[2];
    assert_int_equal(gj_fit_line(fit, 6, x, y, sigma, coef2, NULL, NULL), GJ_OK);
    assert_true(coef2[0] == coef[0] && coef2[1] == coef[1]);
    /* Order of the points does not matter (to rounding). */
    const double xr[] = {0.9, 0.1, 0.7, 0.25, 0.55, 0.4};
    const double sr[] = {0.05, 0.01, 0.01, 0.02, 0.03, 0.015};
    double yr[6];
    for (int i = 0; i < 6; i++) yr[i] = c0 - c1 * xr[i];
    assert_int_equal(gj_fit_line(fit, 6, xr, yr, sr, coef2, NULL, NULL), GJ_OK);
    gj_assert_close(coef2[0], coef[0], 1e-14);
    gj_assert_close(coef2[1], coef[1], 1e-14);
    gj_fit_destroy(fit);
}

static void joint_exact(void **state)
{
    (void)state;
    gj_fit *fit = new_fit();
    const double x[] = {0.10, 0.30, 0.50, 0.70, 0.20, 0.45, 0.80, 0.95};
    const int g[] = {0, 0, 0, 0, 1, 1, 1, 1};
    const double sigma[] = {0.01, 0.02, 0.01, 0.03, 0.02, 0.01, 0.04, 0.02};
    const double c0[2] = {0.50, 0.42}, c1 = 1.3;
    double y[8];
    for (int i = 0; i < 8; i++) y[i] = c0[g[i]] - c1 * x[i];
    double coef[3], cov[9], chi2;
    assert_int_equal(gj_fit_joint(fit, 8, x, y, sigma, g, coef, cov, &chi2), GJ_OK);
    gj_assert_close(coef[0], c0[0], 1e-12);
    gj_assert_close(coef[1], c0[1], 1e-12);
    gj_assert_close(coef[2], c1, 1e-12);
    assert_true(chi2 >= 0.0 && chi2 < 1e-20);
    fprintf(stderr, "joint_exact: errors %.2e %.2e %.2e, chi2 %.2e\n", coef[0] - c0[0],
            coef[1] - c0[1], coef[2] - c1, chi2);

    /* A group of one point: its offset is determined by that point alone. */
    const double x1[] = {0.10, 0.30, 0.50, 0.70, 0.45};
    const int g1[] = {0, 0, 0, 0, 1};
    double y1[5];
    for (int i = 0; i < 5; i++) y1[i] = c0[g1[i]] - c1 * x1[i];
    assert_int_equal(gj_fit_joint(fit, 5, x1, y1, sigma, g1, coef, NULL, NULL), GJ_OK);
    gj_assert_close(coef[0], c0[0], 1e-12);
    gj_assert_close(coef[1], c0[1], 1e-12);
    gj_assert_close(coef[2], c1, 1e-12);

    /* The slip group alone may carry the slope. */
    const double x2[] = {0.3, 0.2, 0.45, 0.8, 0.95};
    const int g2[] = {0, 1, 1, 1, 1};
    double y2[5];
    for (int i = 0; i < 5; i++) y2[i] = c0[g2[i]] - c1 * x2[i];
    assert_int_equal(gj_fit_joint(fit, 5, x2, y2, sigma, g2, coef, NULL, NULL), GJ_OK);
    gj_assert_close(coef[0], c0[0], 1e-12);
    gj_assert_close(coef[1], c0[1], 1e-12);
    gj_assert_close(coef[2], c1, 1e-12);

    /* Shared slope exactly true: delta_chi2 at rounding level, p = 1. */
    double d, pc;
    assert_int_equal(gj_fit_shared_slope_test(fit, 8, x, y, sigma, g, &d, &pc, NULL, NULL), GJ_OK);
    assert_true(d >= 0.0 && d < 1e-20);
    gj_assert_close(pc, 1.0, 1e-9);
    gj_fit_destroy(fit);
}

/* ------------------------------------------------------------------------ */
/* covariance: against analytic and independently computed inverses        */

static void line_covariance_equal_sigma(void **state)
{
    (void)state;
    gj_fit *fit = new_fit();
    /* Equal sigma: var C1 = s^2 / Sxx, var C0 = s^2 (1/n + xbar^2 / Sxx),
     * cov(C0, C1) = + s^2 xbar / Sxx (C1 is minus the slope). x = 0..4:
     * Sxx = 10, xbar = 2; s = 0.5. */
    const double x[] = {0, 1, 2, 3, 4};
    const double y[] = {0.3, -0.2, 0.7, 0.1, -0.4}; /* the covariance ignores y */
    const double s[] = {0.5, 0.5, 0.5, 0.5, 0.5};
    double coef[2], cov[4], chi2;
    assert_int_equal(gj_fit_line(fit, 5, x, y, s, coef, cov, &chi2), GJ_OK);
    gj_assert_close(cov[3], 0.25 / 10.0, 1e-15);
    gj_assert_close(cov[0], 0.25 * (1.0 / 5.0 + 4.0 / 10.0), 1e-15);
    gj_assert_close(cov[1], 0.25 * 2.0 / 10.0, 1e-15);
    gj_assert_close(cov[2], cov[1], 0.0);
    /* chi2 is the sum of the squared normalised residuals of the returned line. */
    double q = 0;
    for (int i = 0; i < 5; i++) {
        double r = (y[i] - (coef[0] - coef[1] * x[i])) / s[i];
        q += r * r;
    }
    gj_assert_close(chi2, q, 1e-13);
    gj_fit_destroy(fit);
}

/* Inverse of a symmetric positive definite k x k matrix (k <= 3) by
 * Gauss-Jordan in long double: an independent reference for the covariance. */
static void inverse_ld(int k, long double a[3][3], long double inv[3][3])
{
    for (int i = 0; i < k; i++)
        for (int j = 0; j < k; j++) inv[i][j] = (i == j);
    for (int c = 0; c < k; c++) {
        long double p = a[c][c];
        assert_true(p > 0);
        for (int j = 0; j < k; j++) {
            a[c][j] /= p;
            inv[c][j] /= p;
        }
        for (int r = 0; r < k; r++) {
            if (r == c) continue;
            long double f = a[r][c];
            for (int j = 0; j < k; j++) {
                a[r][j] -= f * a[c][j];
                inv[r][j] -= f * inv[c][j];
            }
        }
    }
}

static void covariance_vs_normal_equations(void **state)
{
    (void)state;
    gj_fit *fit = new_fit();
    const double x[] = {0.05, 0.2, 0.33, 0.5, 0.61, 0.8, 0.95, 0.4};
    const double y[] = {0.61, 0.52, 0.47, 0.33, 0.3, 0.2, 0.07, 0.4};
    const double s[] = {0.01, 0.03, 0.02, 0.05, 0.01, 0.02, 0.04, 0.015};
    const int g[] = {0, 1, 0, 1, 0, 1, 0, 1};
    /* Line: parameters (C0, C1), Jacobian row (1, -x). */
    long double a[3][3] = {{0}}, inv[3][3];
    for (int i = 0; i < 8; i++) {
        long double w = 1.0L / ((long double)s[i] * s[i]), j[2] = {1.0L, -(long double)x[i]};
        for (int r = 0; r < 2; r++)
            for (int c = 0; c < 2; c++) a[r][c] += w * j[r] * j[c];
    }
    inverse_ld(2, a, inv);
    double coef[2], cov[4];
    assert_int_equal(gj_fit_line(fit, 8, x, y, s, coef, cov, NULL), GJ_OK);
    for (int r = 0; r < 2; r++)
        for (int c = 0; c < 2; c++) assert_rel(cov[2 * r + c], (double)inv[r][c], 1e-12);

    /* Joint: parameters (C0_stick, C0_slip, C1), row (g == 0, g == 1, -x). */
    long double b[3][3] = {{0}};
    for (int i = 0; i < 8; i++) {
        long double w = 1.0L / ((long double)s[i] * s[i]);
        long double j[3] = {g[i] == 0, g[i] == 1, -(long double)x[i]};
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 3; c++) b[r][c] += w * j[r] * j[c];
    }
    inverse_ld(3, b, inv);
    double coef3[3], cov9[9];
    assert_int_equal(gj_fit_joint(fit, 8, x, y, s, g, coef3, cov9, NULL), GJ_OK);
    double worst = 0;
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) {
            assert_rel(cov9[3 * r + c], (double)inv[r][c], 1e-12);
            double e = fabs(cov9[3 * r + c] - (double)inv[r][c]) / fabs((double)inv[r][c]);
            if (e > worst) worst = e;
        }
    fprintf(stderr, "joint covariance vs long-double normal equations: max rel err %.2e\n", worst);
    gj_fit_destroy(fit);
}

/* ------------------------------------------------------------------------ */
/* conditioning: x clustered within 1e-4 of 0.3                              */

static void clustered_x(void **state)
{
    (void)state;
    gj_fit *fit = new_fit();
    /* x_i = x0 + k_i 2^-16 and y_i = y0 - 1.25 k_i 2^-16 are exact doubles
     * (multiples of 2^-54 below 1/2), so the data lie exactly on
     * y = (y0 + 1.25 x0) - 1.25 x: C1 = 1.25 exactly, and C0 is formed
     * exactly in long double (56 significant bits). */
    const int k[] = {-6, -4, -1, 0, 2, 3, 5, 6};
    const double x0 = 0.3, y0 = 0.35, h = 0x1p-16;
    double x[8], y[8], s[8];
    for (int i = 0; i < 8; i++) {
        x[i] = x0 + k[i] * h;
        y[i] = y0 - 1.25 * k[i] * h;
        s[i] = 0.01 * (1.0 + 0.3 * i);
        assert_true(fabs(x[i] - 0.3) <= 1e-4);
    }
    const double c0 = (double)((long double)y0 + 1.25L * (long double)x0);
    double coef[2], chi2;
    assert_int_equal(gj_fit_line(fit, 8, x, y, s, coef, NULL, &chi2), GJ_OK);
    fprintf(stderr, "clustered x: C1 rel err %.2e, C0 rel err %.2e\n", (coef[1] - 1.25) / 1.25,
            (coef[0] - c0) / c0);
    assert_rel(coef[1], 1.25, 1e-12);
    assert_rel(coef[0], c0, 1e-12);
    assert_true(chi2 < 1e-20);

    /* Same for the joint fit, the slip group shifted by an exact 0.0625 in y. */
    double yj[8];
    int g[8];
    for (int i = 0; i < 8; i++) {
        g[i] = i % 2;
        yj[i] = y[i] - 0.0625 * g[i];
    }
    double c3[3];
    assert_int_equal(gj_fit_joint(fit, 8, x, yj, s, g, c3, NULL, &chi2), GJ_OK);
    fprintf(stderr, "clustered x, joint: C1 rel err %.2e\n", (c3[2] - 1.25) / 1.25);
    assert_rel(c3[2], 1.25, 1e-12);
    assert_rel(c3[0], c0, 1e-12);
    assert_rel(c3[1], c0 - 0.0625, 1e-12);

    /* A large offset: x near 1e6 with unit spread. */
    double xb[8], yb[8];
    for (int i = 0; i < 8; i++) {
        xb[i] = 1e6 + k[i];
        yb[i] = 3.0 - 0.5 * k[i]; /* y = (3 + 0.5e6) - 0.5 x */
    }
    assert_int_equal(gj_fit_line(fit, 8, xb, yb, s, coef, NULL, NULL), GJ_OK);
    assert_rel(coef[1], 0.5, 1e-12);
    assert_rel(coef[0], 3.0 + 0.5e6, 1e-14);
    gj_fit_destroy(fit);
}

static void sigma_scale_invariance(void **state)
{
    (void)state;
    gj_fit *fit = new_fit();
    const double x[] = {0.1, 0.3, 0.35, 0.6, 0.9};
    const double y[] = {0.5, 0.41, 0.43, 0.2, 0.05};
    const double s[] = {0.01, 0.02, 0.05, 0.01, 0.03};
    double c_ref[2], v_ref[4], q_ref;
    assert_int_equal(gj_fit_line(fit, 5, x, y, s, c_ref, v_ref, &q_ref), GJ_OK);
    /* Scaling sigma by 2^+-400 (exact) changes no coefficient, scales the
     * covariance by 2^+-800 and chi2 by 2^-+800 - without overflow. */
    const double scale[2] = {0x1p-400, 0x1p400};
    for (int t = 0; t < 2; t++) {
        double ss[5], c[2], v[4], q;
        for (int i = 0; i < 5; i++) ss[i] = s[i] * scale[t];
        assert_int_equal(gj_fit_line(fit, 5, x, y, ss, c, v, &q), GJ_OK);
        assert_true(c[0] == c_ref[0] && c[1] == c_ref[1]);
        for (int i = 0; i < 4; i++) assert_rel(v[i], v_ref[i] * scale[t] * scale[t], 1e-15);
        if (t == 1) assert_rel(q, q_ref / (scale[t] * scale[t]), 1e-14);
    }
    gj_fit_destroy(fit);
}

/* ------------------------------------------------------------------------ */
/* noise: repeated fits of seeded Gaussian data                              */

enum { NREP = 10000 };

static void line_pulls(void **state)
{
    (void)state;
    gj_fit *fit = new_fit();
    gsl_rng *rng = new_rng(20240611);
    enum { N = 10 };
    double x[N], y[N], s[N];
    const double c0 = 0.6, c1 = 0.8;
    for (int i = 0; i < N; i++) {
        x[i] = 0.05 + 0.1 * i;
        s[i] = 0.01 + 0.002 * (i % 4);
    }
    moments p0 = {0}, p1 = {0}, q = {0}, prod = {0};
    double rho = 0;
    for (int r = 0; r < NREP; r++) {
        for (int i = 0; i < N; i++) y[i] = c0 - c1 * x[i] + gsl_ran_gaussian(rng, s[i]);
        double c[2], v[4], chi2;
        assert_int_equal(gj_fit_line(fit, N, x, y, s, c, v, &chi2), GJ_OK);
        double a = (c[0] - c0) / sqrt(v[0]), b = (c[1] - c1) / sqrt(v[3]);
        mom_add(&p0, a);
        mom_add(&p1, b);
        mom_add(&prod, a * b);
        mom_add(&q, chi2);
        rho = v[1] / sqrt(v[0] * v[3]);
    }
    fprintf(stderr,
            "line pulls (%d fits, dof %d): C0 mean %+.4f std %.4f; C1 mean %+.4f std %.4f; "
            "<pull0 pull1> %.4f (rho %.4f); mean chi2 %.4f\n",
            NREP, N - 2, p0.mean, mom_std(&p0), p1.mean, mom_std(&p1), prod.mean, rho, q.mean);
    /* Standard errors: mean of pulls 1/sqrt(NREP) = 0.01; sample std of a
     * unit Gaussian sqrt(1/(2 NREP)) = 0.0071; mean chi2 sqrt(2 dof / NREP)
     * = 0.04; <pull0 pull1> sqrt((1 + rho^2) / NREP) <= 0.0142. 4 of each. */
    assert_within(p0.mean, 0.0, 0.04);
    assert_within(p1.mean, 0.0, 0.04);
    assert_within(mom_std(&p0), 1.0, 0.0285);
    assert_within(mom_std(&p1), 1.0, 0.0285);
    assert_within(prod.mean, rho, 4.0 * sqrt((1.0 + rho * rho) / NREP));
    assert_within(q.mean, N - 2, 0.16);
    gj_rng_free(rng);
    gj_fit_destroy(fit);
}

/* ------------------------------------------------------------------------ */
/* joint                                                                     */

static void joint_pulls(void **state)
{
    (void)state;
    gj_fit *fit = new_fit();
    gsl_rng *rng = new_rng(7);
    enum { N = 12 };
    double x[N], y[N], s[N];
    int g[N];
    const double c0[2] = {0.55, 0.45}, c1 = 0.9;
    for (int i = 0; i < N; i++) {
        g[i] = i < 6 ? GJ_FIT_STICK : GJ_FIT_SLIP;
        x[i] = g[i] == 0 ? 0.1 + 0.12 * i : 0.3 + 0.1 * (i - 6); /* overlapping ranges */
        s[i] = 0.02 + 0.005 * (i % 3);
    }
    moments pull[3] = {{0}}, q = {0};
    for (int r = 0; r < NREP; r++) {
        for (int i = 0; i < N; i++) y[i] = c0[g[i]] - c1 * x[i] + gsl_ran_gaussian(rng, s[i]);
        double c[3], v[9], chi2;
        assert_int_equal(gj_fit_joint(fit, N, x, y, s, g, c, v, &chi2), GJ_OK);
        const double truth[3] = {c0[0], c0[1], c1};
        for (int k = 0; k < 3; k++) mom_add(&pull[k], (c[k] - truth[k]) / sqrt(v[4 * k]));
        mom_add(&q, chi2);
    }
    fprintf(stderr,
            "joint pulls (%d fits, dof %d): C0_stick %+.4f/%.4f, C0_slip %+.4f/%.4f, "
            "C1 %+.4f/%.4f (mean/std); mean chi2 %.4f\n",
            NREP, N - 3, pull[0].mean, mom_std(&pull[0]), pull[1].mean, mom_std(&pull[1]),
            pull[2].mean, mom_std(&pull[2]), q.mean);
    for (int k = 0; k < 3; k++) {
        assert_within(pull[k].mean, 0.0, 0.04);
        assert_within(mom_std(&pull[k]), 1.0, 0.0285);
    }
    assert_within(q.mean, N - 3, 4.0 * sqrt(2.0 * (N - 3) / NREP));
    gj_rng_free(rng);
    gj_fit_destroy(fit);
}

static void joint_combines_separate_slopes(void **state)
{
    (void)state;
    gj_fit *fit = new_fit();
    /* The shared slope is the inverse-variance mean of the two separate
     * slopes, and each offset is the group's weighted mean of y + C1 x. */
    const double x[] = {0.1, 0.3, 0.5, 0.7, 0.2, 0.45, 0.8, 0.95, 0.6};
    const double y[] = {0.41, 0.2, 0.02, -0.2, 0.3, 0.05, -0.33, -0.5, -0.1};
    const double s[] = {0.02, 0.01, 0.03, 0.02, 0.01, 0.02, 0.05, 0.02, 0.03};
    const int g[] = {0, 0, 0, 0, 1, 1, 1, 1, 1};
    double xs[2][9], ys[2][9], ss[2][9];
    size_t m[2] = {0, 0};
    for (int i = 0; i < 9; i++) {
        xs[g[i]][m[g[i]]] = x[i];
        ys[g[i]][m[g[i]]] = y[i];
        ss[g[i]][m[g[i]]] = s[i];
        m[g[i]]++;
    }
    double c[2][2], v[2][4];
    for (int k = 0; k < 2; k++)
        assert_int_equal(gj_fit_line(fit, m[k], xs[k], ys[k], ss[k], c[k], v[k], NULL), GJ_OK);
    double cj[3], vj[9];
    assert_int_equal(gj_fit_joint(fit, 9, x, y, s, g, cj, vj, NULL), GJ_OK);
    double w0 = 1.0 / v[0][3], w1 = 1.0 / v[1][3];
    gj_assert_close(cj[2], (w0 * c[0][1] + w1 * c[1][1]) / (w0 + w1), 1e-13);
    gj_assert_close(vj[8], 1.0 / (w0 + w1), 1e-13);
    for (int k = 0; k < 2; k++) {
        double sw = 0, swy = 0;
        for (size_t i = 0; i < m[k]; i++) {
            double w = 1.0 / (ss[k][i] * ss[k][i]);
            sw += w;
            swy += w * (ys[k][i] + cj[2] * xs[k][i]);
        }
        gj_assert_close(cj[k], swy / sw, 1e-13);
    }
    gj_fit_destroy(fit);
}

/* ------------------------------------------------------------------------ */
/* slope_test                                                                */

static void slope_test_consistency(void **state)
{
    (void)state;
    gj_fit *fit = new_fit();
    const double x[] = {0.1, 0.3, 0.5, 0.7, 0.2, 0.45, 0.8, 0.95, 0.6};
    const double y[] = {0.41, 0.2, 0.02, -0.2, 0.3, 0.05, -0.33, -0.5, -0.1};
    const double s[] = {0.02, 0.01, 0.03, 0.02, 0.01, 0.02, 0.05, 0.02, 0.03};
    const int g[] = {0, 0, 0, 0, 1, 1, 1, 1, 1};
    double q0, q1, qj, cc[3];
    assert_int_equal(gj_fit_line(fit, 4, x, y, s, cc, NULL, &q0), GJ_OK);
    assert_int_equal(gj_fit_line(fit, 5, x + 4, y + 4, s + 4, cc, NULL, &q1), GJ_OK);
    assert_int_equal(gj_fit_joint(fit, 9, x, y, s, g, cc, NULL, &qj), GJ_OK);
    double d, pc, f, pf;
    assert_int_equal(gj_fit_shared_slope_test(fit, 9, x, y, s, g, &d, &pc, &f, &pf), GJ_OK);
    fprintf(stderr, "slope test: chi2 joint %.6f, separate %.6f + %.6f; delta %.6f; F %.6f\n", qj,
            q0, q1, d, f);
    gj_assert_close(d, qj - (q0 + q1), 1e-10);
    assert_rel(f, d / ((q0 + q1) / 5.0), 1e-13);
    assert_rel(pc, erfc(sqrt(d / 2.0)), 1e-14);
    double pref;
    assert_int_equal(gj_stat_f1_q(f, 5.0, &pref), 0);
    assert_rel(pf, pref, 1e-15);
    /* Every output may be NULL. */
    assert_int_equal(gj_fit_shared_slope_test(fit, 9, x, y, s, g, NULL, NULL, NULL, NULL), GJ_OK);
    gj_fit_destroy(fit);
}

static void slope_test_edges(void **state)
{
    (void)state;
    gj_fit *fit = new_fit();
    /* Identical data in both groups: the slopes are bitwise equal, so
     * delta = 0 exactly: f = 0, p_f = 1, p_chi2 = 1. */
    const double x[] = {0.1, 0.4, 0.5, 0.9, 0.1, 0.4, 0.5, 0.9};
    const double y[] = {0.4, 0.22, 0.19, -0.1, 0.4, 0.22, 0.19, -0.1};
    const double s[] = {0.01, 0.02, 0.01, 0.03, 0.01, 0.02, 0.01, 0.03};
    const int g[] = {0, 0, 0, 0, 1, 1, 1, 1};
    double d = -1, pc = -1, f = -1, pf = -1;
    assert_int_equal(gj_fit_shared_slope_test(fit, 8, x, y, s, g, &d, &pc, &f, &pf), GJ_OK);
    assert_true(d == 0.0 && pc == 1.0 && f == 0.0 && pf == 1.0);
    /* Exact dyadic lines of different slopes: both separate fits are exact
     * (chi2_separate = 0), delta > 0: f = inf, p_f = 0. */
    const double xe[] = {0, 0.25, 0.5, 0.75, 0, 0.25, 0.5, 0.75};
    const double ye[] = {1, 0.875, 0.75, 0.625, 1, 0.75, 0.5, 0.25};
    const double se[] = {1, 1, 1, 1, 1, 1, 1, 1};
    assert_int_equal(gj_fit_shared_slope_test(fit, 8, xe, ye, se, g, &d, &pc, &f, &pf), GJ_OK);
    /* delta = (0.5 - 1)^2 Sxx0 Sxx1 / (Sxx0 + Sxx1), Sxx = 0.3125 each. */
    gj_assert_close(d, 0.25 * 0.3125 / 2.0, 1e-15);
    assert_true(isinf(f) && f > 0 && pf == 0.0);
    gj_fit_destroy(fit);
}

static void slope_test_null_uniform(void **state)
{
    (void)state;
    gj_fit *fit = new_fit();
    gsl_rng *rng = new_rng(99);
    enum { N = 12, NBIN = 10 };
    const double dof = N - 4;
    double x[N], y[N], s[N];
    int g[N];
    const double c0[2] = {0.55, 0.45}, c1 = 0.9;
    for (int i = 0; i < N; i++) {
        g[i] = i % 2;
        x[i] = 0.05 + 0.075 * i;
        s[i] = 0.02 + 0.01 * (i % 3);
    }
    /* Two runs: sigma exact (k = 1), and the true errors three times the
     * given sigma (k = 3: the sigma are only relative). */
    for (int run = 0; run < 2; run++) {
        const double k = run == 0 ? 1.0 : 3.0;
        moments dm = {0}, fm = {0};
        int below_c = 0, below_f = 0, hist_c[NBIN] = {0}, hist_f[NBIN] = {0};
        for (int r = 0; r < NREP; r++) {
            for (int i = 0; i < N; i++)
                y[i] = c0[g[i]] - c1 * x[i] + gsl_ran_gaussian(rng, k * s[i]);
            double d, pc, f, pf;
            assert_int_equal(gj_fit_shared_slope_test(fit, N, x, y, s, g, &d, &pc, &f, &pf), GJ_OK);
            assert_true(d >= 0 && pc >= 0 && pc <= 1 && pf >= 0 && pf <= 1);
            mom_add(&dm, d);
            mom_add(&fm, f);
            below_c += pc < 0.05;
            below_f += pf < 0.05;
            hist_c[pc >= 1.0 ? NBIN - 1 : (int)(pc * NBIN)]++;
            hist_f[pf >= 1.0 ? NBIN - 1 : (int)(pf * NBIN)]++;
        }
        const double frac_c = (double)below_c / NREP, frac_f = (double)below_f / NREP;
        int worst_c = 0, worst_f = 0;
        for (int b = 0; b < NBIN; b++) {
            if (abs(hist_c[b] - NREP / NBIN) > worst_c) worst_c = abs(hist_c[b] - NREP / NBIN);
            if (abs(hist_f[b] - NREP / NBIN) > worst_f) worst_f = abs(hist_f[b] - NREP / NBIN);
        }
        fprintf(stderr,
                "shared-slope null, true errors %.0f x sigma (%d data sets, n = %d): mean delta "
                "%.4f, mean F %.4f (expect %.4f); P(p_chi2 < 0.05) = %.4f, P(p_F < 0.05) = %.4f; "
                "largest decile deviation: p_chi2 %d, p_F %d of %d\n",
                k, NREP, N, dm.mean, fm.mean, dof / (dof - 2), frac_c, frac_f, worst_c, worst_f,
                NREP / NBIN);
        /* Binomial standard errors: fraction 0.05 -> sqrt(0.05 0.95 / NREP)
         * = 0.0022; a decile count 1000 -> sqrt(NREP 0.1 0.9) = 30. */
        assert_within(frac_f, 0.05, 4 * 0.00218);
        for (int b = 0; b < NBIN; b++) assert_within(hist_f[b], NREP / NBIN, 4 * 30.0);
        /* F(1, dof) has mean dof / (dof - 2) and variance
         * 2 dof^2 (dof - 1) / ((dof - 2)^2 (dof - 4)) = 6.2 at dof 8:
         * standard error of the mean 0.025, 5 of them (heavy tail). */
        assert_within(fm.mean, dof / (dof - 2), 5 * 0.025);
        if (run == 0) {
            /* delta ~ chi2(1): mean 1, standard error sqrt(2 / NREP) = 0.014. */
            assert_within(dm.mean, 1.0, 4 * 0.0142);
            assert_within(frac_c, 0.05, 4 * 0.00218);
            for (int b = 0; b < NBIN; b++) assert_within(hist_c[b], NREP / NBIN, 4 * 30.0);
        } else {
            /* Wrong absolute errors: delta ~ 9 chi2(1), the chi2 test rejects
             * P(chi2_1 > 3.8415 / 9) = 0.5135 of the time (binomial standard
             * error 0.0050); the F test is unaffected. */
            assert_within(dm.mean, 9.0, 4 * 9 * 0.0142);
            assert_within(frac_c, 0.5135, 4 * 0.0050);
        }
    }
    gj_rng_free(rng);
    gj_fit_destroy(fit);
}

static void slope_test_rejects_different_slopes(void **state)
{
    (void)state;
    gj_fit *fit = new_fit();
    gsl_rng *rng = new_rng(5);
    enum { N = 12 };
    double x[N], y[N], s[N];
    int g[N];
    for (int i = 0; i < N; i++) {
        g[i] = i < 6 ? GJ_FIT_STICK : GJ_FIT_SLIP;
        x[i] = 0.1 + 0.16 * (i % 6);
        s[i] = 0.01;
    }
    /* Slopes 0.9 and 1.5: the difference is 28 standard errors. */
    const double c0[2] = {0.55, 0.45}, c1[2] = {0.9, 1.5};
    double worst_c = 0, worst_f = 0;
    for (int r = 0; r < 100; r++) {
        for (int i = 0; i < N; i++) y[i] = c0[g[i]] - c1[g[i]] * x[i] + gsl_ran_gaussian(rng, s[i]);
        double d, pc, f, pf;
        assert_int_equal(gj_fit_shared_slope_test(fit, N, x, y, s, g, &d, &pc, &f, &pf), GJ_OK);
        assert_true(pc < 1e-10);
        assert_true(pf < 1e-4);
        if (pc > worst_c) worst_c = pc;
        if (pf > worst_f) worst_f = pf;
    }
    fprintf(stderr, "different slopes (28 sigma): largest p_chi2 %.3g, largest p_F %.3g\n", worst_c,
            worst_f);
    gj_rng_free(rng);
    gj_fit_destroy(fit);
}

/* ------------------------------------------------------------------------ */
/* relative: absolute_sigma = 0                                              */

static void relative_sigma_scaling(void **state)
{
    (void)state;
    gj_fit *fit = new_fit();
    double v = -1;
    assert_int_equal(gj_fit_get(fit, "absolute_sigma", &v), GJ_OK);
    assert_true(v == 1.0);
    const double x[] = {0.1, 0.3, 0.5, 0.7, 0.2, 0.45, 0.8, 0.95, 0.6};
    const double y[] = {0.41, 0.2, 0.02, -0.2, 0.3, 0.05, -0.33, -0.5, -0.1};
    const double s[] = {0.02, 0.01, 0.03, 0.02, 0.01, 0.02, 0.05, 0.02, 0.03};
    const int g[] = {0, 0, 0, 0, 1, 1, 1, 1, 1};
    double ca[2], va[4], qa, cr[2], vr[4], qr;
    double ja[3], wa[9], pa, jr[3], wr[9], pr;
    assert_int_equal(gj_fit_line(fit, 9, x, y, s, ca, va, &qa), GJ_OK);
    assert_int_equal(gj_fit_joint(fit, 9, x, y, s, g, ja, wa, &pa), GJ_OK);
    assert_int_equal(gj_fit_set(fit, "absolute_sigma", 0), GJ_OK);
    assert_int_equal(gj_fit_line(fit, 9, x, y, s, cr, vr, &qr), GJ_OK);
    assert_int_equal(gj_fit_joint(fit, 9, x, y, s, g, jr, wr, &pr), GJ_OK);
    /* Same coefficients and chi2; covariance times chi2 / dof. */
    assert_true(ca[0] == cr[0] && ca[1] == cr[1] && qa == qr && pa == pr);
    for (int k = 0; k < 4; k++) assert_rel(vr[k], va[k] * qa / 7.0, 1e-14);
    for (int k = 0; k < 9; k++) assert_rel(wr[k], wa[k] * pa / 6.0, 1e-14);
    /* Relative errors: multiplying every sigma by 7 leaves the covariance. */
    double s7[9], c7[2], v7[4];
    for (int i = 0; i < 9; i++) s7[i] = 7.0 * s[i];
    assert_int_equal(gj_fit_line(fit, 9, x, y, s7, c7, v7, NULL), GJ_OK);
    for (int k = 0; k < 4; k++) assert_rel(v7[k], vr[k], 1e-13);
    /* Set by text, bounds enforced, value unchanged after a refusal. */
    assert_int_equal(gj_fit_set_text(fit, "absolute_sigma", "1"), GJ_OK);
    gj_assert_fails(gj_fit_set(fit, "absolute_sigma", 0.5), GJ_ERR_INVALID, gj_fit_errmsg(fit),
                    "integer");
    gj_assert_fails(gj_fit_set(fit, "absolute_sigma", 2), GJ_ERR_INVALID, gj_fit_errmsg(fit),
                    "[0, 1]");
    assert_int_equal(gj_fit_get(fit, "absolute_sigma", &v), GJ_OK);
    assert_true(v == 1.0);
    size_t count = 0;
    const char *name = NULL, *doc = NULL;
    assert_int_equal(gj_fit_param_count(fit, &count), GJ_OK);
    assert_int_equal(count, 1);
    assert_int_equal(gj_fit_param_name(fit, 0, &name), GJ_OK);
    assert_string_equal(name, "absolute_sigma");
    assert_int_equal(gj_fit_param_doc(fit, name, &doc), GJ_OK);
    assert_true(strlen(doc) > 10);
    gj_fit_destroy(fit);
}

static void relative_sigma_pulls(void **state)
{
    (void)state;
    gj_fit *fit = new_fit();
    gsl_rng *rng = new_rng(31337);
    enum { N = 30 };
    const double dof = N - 2, k = 3.0;
    double x[N], y[N], s[N];
    for (int i = 0; i < N; i++) {
        x[i] = 0.02 + 0.03 * i;
        s[i] = 0.01 * (1 + i % 5);
    }
    moments rel = {0}, abs_ = {0};
    for (int r = 0; r < NREP; r++) {
        for (int i = 0; i < N; i++) y[i] = 0.6 - 0.8 * x[i] + gsl_ran_gaussian(rng, k * s[i]);
        double c[2], v[4];
        assert_int_equal(gj_fit_set(fit, "absolute_sigma", 0), GJ_OK);
        assert_int_equal(gj_fit_line(fit, N, x, y, s, c, v, NULL), GJ_OK);
        mom_add(&rel, (c[1] - 0.8) / sqrt(v[3]));
        assert_int_equal(gj_fit_set(fit, "absolute_sigma", 1), GJ_OK);
        assert_int_equal(gj_fit_line(fit, N, x, y, s, c, v, NULL), GJ_OK);
        mom_add(&abs_, (c[1] - 0.8) / sqrt(v[3]));
    }
    const double t_std = sqrt(dof / (dof - 2.0));
    fprintf(stderr,
            "true errors 3 x sigma, n = %d: C1 pull std %.4f with absolute_sigma = 0 (Student t "
            "%.0f: %.4f), %.4f with absolute_sigma = 1 (expect 3)\n",
            N, mom_std(&rel), dof, t_std, mom_std(&abs_));
    /* With the scale estimated the pull is Student-t with dof degrees of
     * freedom: std sqrt(dof / (dof - 2)) = 1.0377, excess kurtosis
     * 6 / (dof - 4) = 0.25, so the sample std has standard error
     * std sqrt((2 + 0.25) / (4 NREP)) = 0.0078. With sigma taken as
     * absolute the pull is Gaussian of std 3 (standard error 0.021). */
    assert_within(mom_std(&rel), t_std, 4 * 0.0078);
    assert_within(mom_std(&abs_), 3.0, 4 * 0.0213);
    gj_rng_free(rng);
    gj_fit_destroy(fit);
}

/* ------------------------------------------------------------------------ */
/* tails: the private distribution functions against independent values      */

/* Two-sided Student-t tail P(|T| > t), nu integer >= 1, from the finite
 * series of Abramowitz & Stegun 26.7.3 / 26.7.4 in long double. Equals the
 * F(1, nu) tail at f = t^2. Loses accuracy as 1 - A for small tails. */
static long double t_two_sided(long double f, int nu)
{
    long double c2 = (long double)nu / (nu + f), s = sqrtl(f / (nu + f));
    long double a;
    if (nu % 2 == 1) {
        long double theta = atan2l(s, sqrtl(c2)), c = sqrtl(c2), term = c, sum = 0;
        if (nu > 1) {
            sum = c;
            for (int k = 1; 2 * k + 1 <= nu - 2; k++) {
                term *= c2 * (2.0L * k) / (2.0L * k + 1.0L);
                sum += term;
            }
        }
        a = 2.0L / PI_L * (theta + s * sum);
    } else {
        long double term = 1, sum = 1;
        for (int k = 1; 2 * k <= nu - 2; k++) {
            term *= c2 * (2.0L * k - 1.0L) / (2.0L * k);
            sum += term;
        }
        a = s * sum;
    }
    return 1.0L - a;
}

static void tails_chi2(void **state)
{
    (void)state;
    /* Near the 10%, 5%, 1%, 0.1% points, and deep in the tail: the
     * references are erfc(sqrt(x / 2)) at these exact doubles x, evaluated
     * independently to 100 digits (Python decimal, erf power series; the
     * script is in doc/theory.md, section 6). */
    const double x[] = {2.7055434540954106, 3.8414588206941236, 6.634896601021211,
                        10.827566170662935, 100.0};
    const double p[] = {1.00000000000000241474e-01, 5.00000000000000721645e-02,
                        1.00000000000000244943e-02, 9.99999999999890299557e-04,
                        1.52397060483210509011e-23};
    for (int i = 0; i < 5; i++) assert_rel(gj_stat_chi2_1_q(x[i]), p[i], 1e-14);
    assert_true(gj_stat_chi2_1_q(0.0) == 1.0);
    assert_true(gj_stat_chi2_1_q(INFINITY) == 0.0);
    /* chi2(1) is the nu -> inf limit of F(1, nu): difference O(1/nu). */
    for (double f = 0.5; f < 20; f *= 2) {
        double q;
        assert_int_equal(gj_stat_f1_q(f, 1e7, &q), 0);
        assert_rel(q, gj_stat_chi2_1_q(f), 1e-5);
    }
}

/* Slack for the tolerances that rest on long double: 1 where long double
 * arithmetic really is extended at run time, 10 where it is not. Valgrind
 * runs x87 long double at double precision; the library then degrades to
 * double accuracy as base/stats.c documents, and so do this file's own long
 * double references. */
static double long_double_slack(void)
{
    volatile long double one = 1.0L, tiny = LDBL_EPSILON;
    static int said = 0;
    int extended = LDBL_MANT_DIG > DBL_MANT_DIG && one + tiny != one;
    if (!extended && !said) {
        printf("long double runs at double precision here (valgrind?): tolerances x10\n");
        said = 1;
    }
    return extended ? 1.0 : 10.0;
}

static void tails_f(void **state)
{
    (void)state;
    /* Without extended long double (valgrind) the tails lose what the
     * condition number a / (1 - x) costs in double: up to ~1e-11. */
    const double degraded = long_double_slack() > 1.0 ? 100.0 : 1.0;
    const double fs[] = {1e-6, 0.01, 0.3, 1.0, 2.5, 4.0, 7.7, 15.0, 40.0};
    double worst = 0;
    /* nu = 1 (Cauchy): P = (2/pi) atan(1/sqrt f); nu = 2: P = 1 - sqrt(f/(f+2))
     * = 2 / ((f + 2)(1 + sqrt(f / (f + 2)))). Both cancellation free, so
     * also valid deep in the tail. */
    const double deep[] = {1e3, 1e6, 1e12, 1e20};
    for (int i = 0; i < 9 + 4; i++) {
        double f = i < 9 ? fs[i] : deep[i - 9], q1, q2;
        assert_int_equal(gj_stat_f1_q(f, 1.0, &q1), 0);
        assert_int_equal(gj_stat_f1_q(f, 2.0, &q2), 0);
        double r = sqrt(f / (f + 2.0));
        double e1 = (double)(2.0L / PI_L * atanl(1.0L / sqrtl(f)));
        double e2 = 2.0 / ((f + 2.0) * (1.0 + r));
        assert_rel(q1, e1, 1e-13 * degraded);
        assert_rel(q2, e2, 1e-13 * degraded);
        if (fabs(q1 - e1) / e1 > worst) worst = fabs(q1 - e1) / e1;
        if (fabs(q2 - e2) / e2 > worst) worst = fabs(q2 - e2) / e2;
    }
    /* Other nu against the Student-t series (tails >= 1e-6 so that the
     * series' 1 - A keeps 13 digits in long double). */
    const int nus[] = {3, 4, 5, 8, 13, 20, 101, 1000, 10000};
    for (int j = 0; j < 9; j++) {
        for (int i = 0; i < 9; i++) {
            double q;
            assert_int_equal(gj_stat_f1_q(fs[i], nus[j], &q), 0);
            double e = (double)t_two_sided(fs[i], nus[j]);
            if (e < 1e-6) continue;
            /* The series' 1 - A cancels to e: in double (no extended long
             * double) it keeps only ~DBL_EPSILON / e relative, and its many
             * terms add rounding of their own: 1e-10 at least. */
            assert_rel(q, e, long_double_slack() > 1.0 ? fmax(1e-10, 8.0 * DBL_EPSILON / e) : 1e-12);
            if (fabs(q - e) / e > worst) worst = fabs(q - e) / e;
        }
    }
    /* Even nu, deep tails included: the same series evaluated in exact
     * decimal arithmetic with 200 digits (script in doc/theory.md, section 6). */
    static const struct {
        int nu;
        double f, p;
    } ref[] = {
        {6, 0.5, 5.06021422888183525224e-01},     {6, 4.0, 9.24263115316751315831e-02},
        {6, 40.0, 7.30315366298930250880e-04},    {6, 400.0, 1.01425527516995805123e-06},
        {20, 0.5, 4.87658095051375639617e-01},    {20, 4.0, 5.92655354465704761746e-02},
        {20, 40.0, 3.57622039250733337145e-06},   {20, 400.0, 1.07998645342104767521e-14},
        {100, 0.5, 4.81144676985739316866e-01},   {100, 4.0, 4.82121787311336827409e-02},
        {100, 40.0, 7.18481498464279973788e-09},  {100, 400.0, 9.99426786133695627683e-37},
        {1000, 0.5, 4.79664862437773120707e-01},  {1000, 4.0, 4.57703464932516373986e-02},
        {1000, 40.0, 3.82310714780534070050e-10}, {1000, 400.0, 4.06228849952477128882e-75},
        {10000, 0.5, 4.79516599045624325459e-01}, {10000, 4.0, 4.55272606614354410914e-02},
        {10000, 40.0, 2.64821730938936047795e-10}, {10000, 400.0, 2.76465258654077337237e-87},
    };
    double worst_ref = 0;
    for (size_t i = 0; i < sizeof ref / sizeof ref[0]; i++) {
        double q;
        assert_int_equal(gj_stat_f1_q(ref[i].f, ref[i].nu, &q), 0);
        assert_rel(q, ref[i].p, 1e-13 * degraded);
        if (fabs(q - ref[i].p) / ref[i].p > worst_ref) worst_ref = fabs(q - ref[i].p) / ref[i].p;
    }
    fprintf(stderr, "F(1, nu) tail vs 200-digit references: max rel err %.2e\n", worst_ref);
    fprintf(stderr, "F(1, nu) tail vs closed forms and t series: max rel err %.2e\n", worst);
    double q;
    assert_int_equal(gj_stat_f1_q(0.0, 5.0, &q), 0);
    assert_true(q == 1.0);
    assert_int_equal(gj_stat_f1_q(INFINITY, 5.0, &q), 0);
    assert_true(q == 0.0);
}

static long double binom_upper(int m, int k, long double p)
{
    /* P(Bin(m, p) >= k) summed directly. */
    long double sum = 0;
    for (int j = k; j <= m; j++) {
        long double c = 1;
        for (int i = 1; i <= j; i++) c = c * (m - j + i) / i;
        sum += c * powl(p, j) * powl(1 - p, m - j);
    }
    return sum;
}

static void tails_beta(void **state)
{
    (void)state;
    double lo, up;
    double worst = 0;
    /* I_x(a, 1) = x^a, I_x(1, b) = 1 - (1 - x)^b. */
    const double xs[] = {1e-9, 0.01, 0.2, 0.5, 0.77, 0.99, 1 - 1e-9};
    const double as[] = {0.3, 1.0, 2.5, 17.0, 250.0};
    for (int i = 0; i < 7; i++)
        for (int j = 0; j < 5; j++) {
            double x = xs[i], a = as[j], y = i == 6 ? 1e-9 : 1 - x;
            assert_int_equal(gj_stat_beta_reg(x, y, a, 1.0, &lo, &up), 0);
            double e = pow(x, a);
            if (e > 1e-300) assert_rel(lo, e, 1e-12);
            assert_int_equal(gj_stat_beta_reg(x, y, 1.0, a, &lo, &up), 0);
            assert_rel(up, pow(y, a), 1e-12);
            gj_assert_close(lo + up, 1.0, 1e-15);
        }
    /* I_p(k, m - k + 1) = P(Bin(m, p) >= k). */
    const double ps[] = {0.03, 0.3, 0.5, 0.8};
    const int ms[] = {5, 20, 60};
    for (int a = 0; a < 4; a++)
        for (int b = 0; b < 3; b++)
            for (int k = 1; k <= ms[b]; k += 1 + ms[b] / 7) {
                double p = ps[a];
                long double e = binom_upper(ms[b], k, p);
                if (e < 1e-200L) continue;
                assert_int_equal(gj_stat_beta_reg(p, 1 - p, k, ms[b] - k + 1, &lo, &up), 0);
                assert_rel(lo, (double)e, 1e-12);
                if (fabs(lo - (double)e) / (double)e > worst)
                    worst = fabs(lo - (double)e) / (double)e;
            }
    fprintf(stderr, "incomplete beta vs binomial sums: max rel err %.2e\n", worst);
    /* I_{1/2}(a, a) = 1/2. */
    const double sym[] = {0.5, 3.0, 50.0, 1e4};
    for (int i = 0; i < 4; i++) {
        assert_int_equal(gj_stat_beta_reg(0.5, 0.5, sym[i], sym[i], &lo, &up), 0);
        gj_assert_close(lo, 0.5, 1e-12);
        gj_assert_close(up, 0.5, 1e-12);
    }
    /* ln B: closed forms and lgammal (single-threaded test) for big args. */
    assert_rel(gj_stat_lbeta(0.5, 0.5), log(3.14159265358979323846), 1e-15);
    gj_assert_close(gj_stat_lbeta(1.0, 7.0), -log(7.0), 1e-15);
    gj_assert_close(gj_stat_lbeta(3.0, 4.0), -log(60.0), 1e-15);
    const double big[][2] = {{0.5, 10.0}, {0.5, 1e3}, {0.5, 1e6}, {12.0, 30.0}, {1e3, 1e5}};
    for (int i = 0; i < 5; i++) {
        long double a = big[i][0], b = big[i][1];
        long double e = lgammal(a) + lgammal(b) - lgammal(a + b);
        /* lgammal is good to a few long-double ulps of each term. */
        double tol =
            1e-14 * fmax(1.0, fabs((double)e)) +
            1e-18 * long_double_slack() * long_double_slack() * long_double_slack() *
                (double)(fabsl(lgammal(a)) + fabsl(lgammal(b)) + fabsl(lgammal(a + b)));
        assert_within(gj_stat_lbeta((double)a, (double)b), (double)e, tol);
    }
}

/* ------------------------------------------------------------------------ */
/* errors: every bad input gets a code and a message naming it               */

static void errors_line(void **state)
{
    (void)state;
    gj_fit *fit = new_fit();
    double x[] = {0.1, 0.2, 0.3, 0.4}, y[] = {1, 2, 3, 4}, s[] = {0.1, 0.1, 0.1, 0.1};
    double coef[2] = {-7, -7}, cov[4] = {-7, -7, -7, -7}, chi2 = -7;
    const char *m = NULL;
#define ERRMSG gj_fit_errmsg(fit)
    assert_int_equal(gj_fit_line(NULL, 4, x, y, s, coef, cov, &chi2), GJ_ERR_NULL);
    gj_assert_fails(gj_fit_line(fit, 4, NULL, y, s, coef, cov, &chi2), GJ_ERR_NULL, ERRMSG,
                    "x must");
    gj_assert_fails(gj_fit_line(fit, 4, x, NULL, s, coef, cov, &chi2), GJ_ERR_NULL, ERRMSG,
                    "y must");
    gj_assert_fails(gj_fit_line(fit, 4, x, y, NULL, coef, cov, &chi2), GJ_ERR_NULL, ERRMSG,
                    "sigma");
    gj_assert_fails(gj_fit_line(fit, 4, x, y, s, NULL, cov, &chi2), GJ_ERR_NULL, ERRMSG, "coef");
    gj_assert_fails(gj_fit_line(fit, 2, x, y, s, coef, cov, &chi2), GJ_ERR_SIZE, ERRMSG, "got 2");
    gj_assert_fails(gj_fit_line(fit, 0, x, y, s, coef, cov, &chi2), GJ_ERR_SIZE, ERRMSG, ">= 3");
    const double bad[] = {NAN, INFINITY, -INFINITY};
    const char *badtxt[] = {"nan", "inf", "-inf"};
    for (int b = 0; b < 3; b++) {
        char want[80];
        x[2] = bad[b];
        snprintf(want, sizeof want, "x[2] must be finite, got %s", badtxt[b]);
        gj_assert_fails(gj_fit_line(fit, 4, x, y, s, coef, cov, &chi2), GJ_ERR_INVALID, ERRMSG,
                        want);
        x[2] = 0.3;
        y[3] = bad[b];
        snprintf(want, sizeof want, "y[3] must be finite, got %s", badtxt[b]);
        gj_assert_fails(gj_fit_line(fit, 4, x, y, s, coef, cov, &chi2), GJ_ERR_INVALID, ERRMSG,
                        want);
        y[3] = 4;
        s[1] = bad[b];
        snprintf(want, sizeof want, "sigma[1] must be finite and > 0, got %s", badtxt[b]);
        gj_assert_fails(gj_fit_line(fit, 4, x, y, s, coef, cov, &chi2), GJ_ERR_INVALID, ERRMSG,
                        want);
        s[1] = 0.1;
    }
    s[0] = 0.0;
    gj_assert_fails(gj_fit_line(fit, 4, x, y, s, coef, cov, &chi2), GJ_ERR_INVALID, ERRMSG,
                    "sigma[0] must be finite and > 0, got 0");
    s[0] = -0.5;
    gj_assert_fails(gj_fit_line(fit, 4, x, y, s, coef, cov, &chi2), GJ_ERR_INVALID, ERRMSG,
                    "sigma[0] must be finite and > 0, got -0.5");
    s[0] = 0.1;
    const double xd[] = {0.25, 0.25, 0.25, 0.25};
    gj_assert_fails(gj_fit_line(fit, 4, xd, y, s, coef, cov, &chi2), GJ_ERR_INVALID, ERRMSG,
                    "all 4 are 0.25");
    /* Weights that underflow: the only point off x = 0.3 has weight 0. */
    const double xu[] = {0.3, 0.3, 0.5}, yu[] = {1, 2, 3}, su[] = {1e-300, 1e-300, 1e300};
    gj_assert_fails(gj_fit_line(fit, 3, xu, yu, su, coef, cov, &chi2), GJ_ERR_NUMERIC, ERRMSG,
                    "underflow");
    /* Overflow: (x - xbar)^2 or the residuals beyond DBL_MAX. */
    const double xo[] = {-1e300, 0, 1e300}, yo[] = {1, 2, 3}, so[] = {1, 1, 1};
    gj_assert_fails(gj_fit_line(fit, 3, xo, yo, so, coef, cov, &chi2), GJ_ERR_NUMERIC, ERRMSG,
                    "not finite");
    const double xo2[] = {0, 1, 2}, yo2[] = {1e300, -1e300, 1e300};
    gj_assert_fails(gj_fit_line(fit, 3, xo2, yo2, so, coef, cov, &chi2), GJ_ERR_NUMERIC, ERRMSG,
                    "not finite");
    /* Every failure left NaN in the outputs; the handle still works. */
    assert_true(isnan(coef[0]) && isnan(coef[1]) && isnan(chi2));
    for (int k = 0; k < 4; k++) assert_true(isnan(cov[k]));
    assert_int_equal(gj_fit_line(fit, 4, x, y, s, coef, cov, &chi2), GJ_OK);
    /* Handle functions. */
    assert_int_equal(gj_fit_create(NULL), GJ_ERR_NULL);
    gj_fit_destroy(NULL);
    assert_string_equal(gj_fit_errmsg(NULL), "handle is NULL");
    assert_int_equal(gj_fit_set(NULL, "absolute_sigma", 0), GJ_ERR_NULL);
    double v;
    assert_int_equal(gj_fit_get(NULL, "absolute_sigma", &v), GJ_ERR_NULL);
    gj_assert_fails(gj_fit_set(fit, "absolute", 0), GJ_ERR_UNKNOWN_PARAM, ERRMSG, "absolute");
    gj_assert_fails(gj_fit_param_name(fit, 1, &m), GJ_ERR_RANGE, ERRMSG, "index 1");
    gj_fit_destroy(fit);
}

static void errors_joint(void **state)
{
    (void)state;
    gj_fit *fit = new_fit();
    double x[] = {0.1, 0.2, 0.3, 0.4, 0.5}, y[] = {1, 2, 3, 4, 5};
    double s[] = {0.1, 0.1, 0.1, 0.1, 0.1};
    int g[] = {0, 0, 1, 1, 1};
    double coef[3] = {-7, -7, -7}, cov[9], chi2 = -7;
    for (int k = 0; k < 9; k++) cov[k] = -7;
    assert_int_equal(gj_fit_joint(NULL, 5, x, y, s, g, coef, cov, &chi2), GJ_ERR_NULL);
    gj_assert_fails(gj_fit_joint(fit, 5, NULL, y, s, g, coef, cov, &chi2), GJ_ERR_NULL, ERRMSG,
                    "x must");
    gj_assert_fails(gj_fit_joint(fit, 5, x, NULL, s, g, coef, cov, &chi2), GJ_ERR_NULL, ERRMSG,
                    "y must");
    gj_assert_fails(gj_fit_joint(fit, 5, x, y, NULL, g, coef, cov, &chi2), GJ_ERR_NULL, ERRMSG,
                    "sigma");
    gj_assert_fails(gj_fit_joint(fit, 5, x, y, s, NULL, coef, cov, &chi2), GJ_ERR_NULL, ERRMSG,
                    "group");
    gj_assert_fails(gj_fit_joint(fit, 5, x, y, s, g, NULL, cov, &chi2), GJ_ERR_NULL, ERRMSG,
                    "coef");
    gj_assert_fails(gj_fit_joint(fit, 3, x, y, s, g, coef, cov, &chi2), GJ_ERR_SIZE, ERRMSG,
                    ">= 4");
    x[4] = NAN;
    gj_assert_fails(gj_fit_joint(fit, 5, x, y, s, g, coef, cov, &chi2), GJ_ERR_INVALID, ERRMSG,
                    "x[4]");
    x[4] = 0.5;
    s[2] = -1;
    gj_assert_fails(gj_fit_joint(fit, 5, x, y, s, g, coef, cov, &chi2), GJ_ERR_INVALID, ERRMSG,
                    "sigma[2] must be finite and > 0, got -1");
    s[2] = 0.1;
    g[3] = 2;
    gj_assert_fails(gj_fit_joint(fit, 5, x, y, s, g, coef, cov, &chi2), GJ_ERR_INVALID, ERRMSG,
                    "group[3] must be 0 (stick) or 1 (slip), got 2");
    g[3] = -1;
    gj_assert_fails(gj_fit_joint(fit, 5, x, y, s, g, coef, cov, &chi2), GJ_ERR_INVALID, ERRMSG,
                    "group[3] must be 0 (stick) or 1 (slip), got -1");
    const int g0[] = {0, 0, 0, 0, 0}, g1[] = {1, 1, 1, 1, 1};
    gj_assert_fails(gj_fit_joint(fit, 5, x, y, s, g0, coef, cov, &chi2), GJ_ERR_SIZE, ERRMSG,
                    "group 1 (slip) has no points");
    gj_assert_fails(gj_fit_joint(fit, 5, x, y, s, g1, coef, cov, &chi2), GJ_ERR_SIZE, ERRMSG,
                    "group 0 (stick) has no points");
    /* Each group with a single x value: C1 undetermined. */
    const double xd[] = {0.2, 0.2, 0.7, 0.7, 0.7};
    g[3] = 1;
    gj_assert_fails(gj_fit_joint(fit, 5, xd, y, s, g, coef, cov, &chi2), GJ_ERR_INVALID, ERRMSG,
                    "undetermined");
    assert_non_null(strstr(gj_fit_errmsg(fit), "0.7"));
    assert_true(isnan(coef[0]) && isnan(coef[1]) && isnan(coef[2]) && isnan(chi2));
    for (int k = 0; k < 9; k++) assert_true(isnan(cov[k]));
    assert_int_equal(gj_fit_joint(fit, 5, x, y, s, g, coef, NULL, NULL), GJ_OK);
    gj_fit_destroy(fit);
}

static void errors_slope_test(void **state)
{
    (void)state;
    gj_fit *fit = new_fit();
    double x[] = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7};
    double y[] = {1, 2, 3, 4, 5, 6, 7.5};
    double s[] = {0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1};
    int g[] = {0, 0, 0, 1, 1, 1, 1};
    double d = -7, pc = -7, f = -7, pf = -7;
    assert_int_equal(gj_fit_shared_slope_test(NULL, 7, x, y, s, g, &d, &pc, &f, &pf), GJ_ERR_NULL);
    gj_assert_fails(gj_fit_shared_slope_test(fit, 7, NULL, y, s, g, &d, &pc, &f, &pf), GJ_ERR_NULL,
                    ERRMSG, "x must");
    gj_assert_fails(gj_fit_shared_slope_test(fit, 7, x, NULL, s, g, &d, &pc, &f, &pf), GJ_ERR_NULL,
                    ERRMSG, "y must");
    gj_assert_fails(gj_fit_shared_slope_test(fit, 7, x, y, NULL, g, &d, &pc, &f, &pf), GJ_ERR_NULL,
                    ERRMSG, "sigma");
    gj_assert_fails(gj_fit_shared_slope_test(fit, 7, x, y, s, NULL, &d, &pc, &f, &pf), GJ_ERR_NULL,
                    ERRMSG, "group");
    gj_assert_fails(gj_fit_shared_slope_test(fit, 5, x, y, s, g, &d, &pc, &f, &pf), GJ_ERR_SIZE,
                    ERRMSG, "got 5");
    y[6] = INFINITY;
    gj_assert_fails(gj_fit_shared_slope_test(fit, 7, x, y, s, g, &d, &pc, &f, &pf), GJ_ERR_INVALID,
                    ERRMSG, "y[6] must be finite, got inf");
    y[6] = 7.5;
    s[5] = 0;
    gj_assert_fails(gj_fit_shared_slope_test(fit, 7, x, y, s, g, &d, &pc, &f, &pf), GJ_ERR_INVALID,
                    ERRMSG, "sigma[5]");
    s[5] = 0.1;
    g[0] = 5;
    gj_assert_fails(gj_fit_shared_slope_test(fit, 7, x, y, s, g, &d, &pc, &f, &pf), GJ_ERR_INVALID,
                    ERRMSG, "group[0] must be 0 (stick) or 1 (slip), got 5");
    /* A group of two points cannot have its own line (dof). */
    g[0] = 1;
    gj_assert_fails(gj_fit_shared_slope_test(fit, 7, x, y, s, g, &d, &pc, &f, &pf), GJ_ERR_SIZE,
                    ERRMSG, "group 0 (stick) has 2 points");
    g[0] = 0;
    /* A group with one x value has no slope of its own. */
    const double xd[] = {0.1, 0.2, 0.3, 0.45, 0.45, 0.45, 0.45};
    gj_assert_fails(gj_fit_shared_slope_test(fit, 7, xd, y, s, g, &d, &pc, &f, &pf), GJ_ERR_INVALID,
                    ERRMSG, "group 1 (slip) needs two distinct x");
    assert_non_null(strstr(gj_fit_errmsg(fit), "all 4 are 0.45"));
    assert_true(isnan(d) && isnan(pc) && isnan(f) && isnan(pf));
    assert_int_equal(gj_fit_shared_slope_test(fit, 7, x, y, s, g, &d, &pc, &f, &pf), GJ_OK);
    assert_true(d >= 0 && pc > 0 && pc <= 1 && f >= 0 && pf > 0 && pf <= 1);
#undef ERRMSG
    gj_fit_destroy(fit);
}

static const struct CMUnitTest exact_tests[] = {
    cmocka_unit_test(line_exact),
    cmocka_unit_test(joint_exact),
};
static const struct CMUnitTest covariance_tests[] = {
    cmocka_unit_test(line_covariance_equal_sigma),
    cmocka_unit_test(covariance_vs_normal_equations),
};
static const struct CMUnitTest conditioning_tests[] = {
    cmocka_unit_test(clustered_x),
    cmocka_unit_test(sigma_scale_invariance),
};
static const struct CMUnitTest noise_tests[] = {
    cmocka_unit_test(line_pulls),
};
static const struct CMUnitTest joint_tests[] = {
    cmocka_unit_test(joint_pulls),
    cmocka_unit_test(joint_combines_separate_slopes),
};
static const struct CMUnitTest slope_tests[] = {
    cmocka_unit_test(slope_test_consistency),
    cmocka_unit_test(slope_test_edges),
    cmocka_unit_test(slope_test_null_uniform),
    cmocka_unit_test(slope_test_rejects_different_slopes),
};
static const struct CMUnitTest relative_tests[] = {
    cmocka_unit_test(relative_sigma_scaling),
    cmocka_unit_test(relative_sigma_pulls),
};
static const struct CMUnitTest tails_tests[] = {
    cmocka_unit_test(tails_chi2),
    cmocka_unit_test(tails_f),
    cmocka_unit_test(tails_beta),
};
static const struct CMUnitTest errors_tests[] = {
    cmocka_unit_test(errors_line),
    cmocka_unit_test(errors_joint),
    cmocka_unit_test(errors_slope_test),
};

GJ_TEST_MAIN(GJ_GROUP("exact", exact_tests), GJ_GROUP("covariance", covariance_tests),
             GJ_GROUP("conditioning", conditioning_tests), GJ_GROUP("noise", noise_tests),
             GJ_GROUP("joint", joint_tests), GJ_GROUP("slope_test", slope_tests),
             GJ_GROUP("relative", relative_tests), GJ_GROUP("tails", tails_tests),
             GJ_GROUP("errors", errors_tests))

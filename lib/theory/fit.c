/* Weighted straight-line fits of A - B against D(mu): one line, stick and
 * slip with a shared slope, and the test of the shared slope. Formulas:
 * include/granjet/fit.h, doc/theory.md, section 6.
 *
 * Method: weighted centring per group (corrected two-pass means), so no
 * normal equations are formed and the conditioning is that of the centred
 * design. Weights are normalised, w_i = (s0 / sigma_i)^2 with s0 the
 * smallest sigma, so they lie in (0, 1] whatever the scale of sigma; the
 * covariance is s0^2 times the inverse of the normalised information. */
#include "granjet/fit.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "base/stats.h"
#include "base/object.h"

struct gj_fit {
    gj_object base;
    double absolute_sigma;
};

static const gj_param_desc fit_params[] = {
    {"absolute_sigma",
     "1: sigma are absolute standard errors; 0: sigma are relative, covariance scaled by chi2/dof",
     GJ_PARAM_INT, 0.0, 1.0, 0, 0, 1.0, offsetof(gj_fit, absolute_sigma), NULL},
};
static const gj_param_table fit_table = {fit_params, sizeof fit_params / sizeof fit_params[0]};

static const char *const group_names[2] = {"stick", "slip"};

GJ_API gj_status gj_fit_create(gj_fit **out)
{
    if (out == NULL) return GJ_ERR_NULL;
    *out = NULL;
    gj_fit *fit = malloc(sizeof *fit);
    if (fit == NULL) return GJ_ERR_NOMEM;
    gj_object_init(&fit->base, &fit_table);
    *out = fit;
    return GJ_OK;
}

GJ_API void gj_fit_destroy(gj_fit *fit)
{
    free(fit);
}

GJ_DEFINE_OBJECT_API(gj_fit, gj_fit)

/* ---- argument checks ---------------------------------------------------- */

/* Checks the values of x, y, sigma (and group, if not NULL); the pointers
 * have been checked already. On success *s0 is the smallest sigma. */
static gj_status check_data(const gj_fit *fit, size_t n, const double *x, const double *y,
                            const double *sigma, const int *group, double *s0)
{
    double smin = INFINITY;
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(x[i]))
            return gj_fail(&fit->base, GJ_ERR_INVALID, "x[%zu] must be finite, got %s", i,
                           GJ_NUM(x[i]));
        if (!isfinite(y[i]))
            return gj_fail(&fit->base, GJ_ERR_INVALID, "y[%zu] must be finite, got %s", i,
                           GJ_NUM(y[i]));
        if (!(isfinite(sigma[i]) && sigma[i] > 0.0))
            return gj_fail(&fit->base, GJ_ERR_INVALID, "sigma[%zu] must be finite and > 0, got %s",
                           i, GJ_NUM(sigma[i]));
        if (group != NULL && group[i] != 0 && group[i] != 1)
            return gj_fail(&fit->base, GJ_ERR_INVALID,
                           "group[%zu] must be 0 (stick) or 1 (slip), got %d", i, group[i]);
        if (sigma[i] < smin) smin = sigma[i];
    }
    *s0 = smin;
    return GJ_OK;
}

/* ---- weighted centred sums ---------------------------------------------- */

typedef struct {
    size_t count;      /* points in the group */
    int distinct;      /* nonzero if the group has two distinct x */
    double x_first;    /* its first x (for messages) */
    double s;          /* sum of normalised weights */
    double xbar, ybar; /* weighted means */
    double sxx, sxy;   /* weighted centred sums */
} group_sums;

static int in_group(const int *group, int g, size_t i)
{
    return group == NULL || group[i] == g;
}

/* Sums over the points with group[i] == g (all points if group is NULL).
 * Weighted means by the corrected two-pass method: the first pass gives the
 * mean to rounding, the second adds the weighted mean of the residuals. */
static void accumulate(size_t n, const double *x, const double *y, const double *sigma,
                       const int *group, int g, double s0, group_sums *out)
{
    group_sums r = {0, 0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    double sx = 0.0, sy = 0.0;
    for (size_t i = 0; i < n; i++) {
        if (!in_group(group, g, i)) continue;
        if (r.count == 0)
            r.x_first = x[i];
        else if (x[i] != r.x_first)
            r.distinct = 1;
        r.count++;
        const double u = s0 / sigma[i], w = u * u;
        r.s += w;
        sx += w * x[i];
        sy += w * y[i];
    }
    if (r.count == 0) {
        *out = r;
        return;
    }
    double mx = sx / r.s, my = sy / r.s;
    double dx = 0.0, dy = 0.0;
    for (size_t i = 0; i < n; i++) {
        if (!in_group(group, g, i)) continue;
        const double u = s0 / sigma[i], w = u * u;
        dx += w * (x[i] - mx);
        dy += w * (y[i] - my);
    }
    mx += dx / r.s;
    my += dy / r.s;
    double sxx = 0.0, sxy = 0.0;
    for (size_t i = 0; i < n; i++) {
        if (!in_group(group, g, i)) continue;
        const double u = s0 / sigma[i], w = u * u;
        const double ex = x[i] - mx;
        sxx += w * ex * ex;
        sxy += w * ex * (y[i] - my);
    }
    r.xbar = mx;
    r.ybar = my;
    r.sxx = sxx;
    r.sxy = sxy;
    *out = r;
}

/* Sum of squared normalised residuals of the points of group g about the
 * line through (xbar, ybar) of slope beta (in y = a + beta x). */
static double group_chi2(size_t n, const double *x, const double *y, const double *sigma,
                         const int *group, int g, const group_sums *gs, double beta)
{
    double chi2 = 0.0;
    for (size_t i = 0; i < n; i++) {
        if (!in_group(group, g, i)) continue;
        const double r = ((y[i] - gs->ybar) - beta * (x[i] - gs->xbar)) / sigma[i];
        chi2 += r * r;
    }
    return chi2;
}

static int all_finite(const double *v, size_t k)
{
    for (size_t i = 0; i < k; i++)
        if (!isfinite(v[i])) return 0;
    return 1;
}

static gj_status overflow(const gj_fit *fit, const char *what)
{
    return gj_fail(&fit->base, GJ_ERR_NUMERIC,
                   "%s: the result is not finite (data too large or sigma spanning too many "
                   "decades for double precision)",
                   what);
}

/* ---- one line ------------------------------------------------------------ */

GJ_API gj_status gj_fit_line(const gj_fit *fit, size_t n, const double *x, const double *y,
                             const double *sigma, double coef[2], double cov[4], double *chi2)
{
    GJ_OUT_NAN(chi2);
    GJ_OUT_NAN_N(coef, 2);
    GJ_OUT_NAN_N(cov, 4);
    GJ_CHECK_HANDLE(fit);
    GJ_CHECK_COUNT(&fit->base, n, sizeof(double));
    GJ_CHECK_PTR(&fit->base, x);
    GJ_CHECK_PTR(&fit->base, y);
    GJ_CHECK_PTR(&fit->base, sigma);
    GJ_CHECK_PTR(&fit->base, coef);
    if (n < 3)
        return gj_fail(&fit->base, GJ_ERR_SIZE,
                       "n must be >= 3 (two parameters and one degree of freedom), got %zu", n);
    double s0;
    gj_status st = check_data(fit, n, x, y, sigma, NULL, &s0);
    if (st != GJ_OK) return st;

    group_sums gs;
    accumulate(n, x, y, sigma, NULL, 0, s0, &gs);
    if (!gs.distinct)
        return gj_fail(&fit->base, GJ_ERR_INVALID,
                       "x must take at least two distinct values; all %zu are %s", n,
                       GJ_NUM(gs.x_first));
    if (!isfinite(gs.sxx)) return overflow(fit, "gj_fit_line");
    if (!(gs.sxx > 0.0))
        return gj_fail(&fit->base, GJ_ERR_NUMERIC,
                       "the weighted spread of x is %.3g: the weights of the points with distinct "
                       "x underflow (sigma span too many decades)",
                       gs.sxx);

    const double beta = gs.sxy / gs.sxx; /* y = a + beta x, so C1 = -beta */
    const double c[2] = {gs.ybar - beta * gs.xbar, -beta};
    const double q = group_chi2(n, x, y, sigma, NULL, 0, &gs, beta);
    const double scale = fit->absolute_sigma != 0.0 ? 1.0 : q / (double)(n - 2);
    const double v = s0 * s0 * scale;
    const double var_c1 = v / gs.sxx;
    /* clang-format off */
    const double m[4] = {v / gs.s + gs.xbar * gs.xbar * var_c1, gs.xbar * var_c1,
                         gs.xbar * var_c1,                      var_c1};
    /* clang-format on */
    if (!all_finite(c, 2) || !all_finite(m, 4) || !isfinite(q)) return overflow(fit, "gj_fit_line");

    coef[0] = c[0];
    coef[1] = c[1];
    if (cov != NULL)
        for (int k = 0; k < 4; k++) cov[k] = m[k];
    if (chi2 != NULL) *chi2 = q;
    return GJ_OK;
}

/* ---- stick and slip, shared slope ---------------------------------------- */

/* Checks pointers, the count, labels and values, then sums both groups. */
static gj_status joint_sums(const gj_fit *fit, size_t n, size_t min_n, const char *why, const double *x,
                            const double *y, const double *sigma, const int *group, double *s0,
                            group_sums gs[2])
{
    GJ_CHECK_PTR(&fit->base, x);
    GJ_CHECK_PTR(&fit->base, y);
    GJ_CHECK_PTR(&fit->base, sigma);
    GJ_CHECK_PTR(&fit->base, group);
    if (n < min_n)
        return gj_fail(&fit->base, GJ_ERR_SIZE, "n must be >= %zu (%s), got %zu", min_n, why, n);
    gj_status st = check_data(fit, n, x, y, sigma, group, s0);
    if (st != GJ_OK) return st;
    for (int g = 0; g < 2; g++) accumulate(n, x, y, sigma, group, g, *s0, &gs[g]);
    return GJ_OK;
}

GJ_API gj_status gj_fit_joint(const gj_fit *fit, size_t n, const double *x, const double *y,
                              const double *sigma, const int *group, double coef[3], double cov[9],
                              double *chi2)
{
    GJ_OUT_NAN(chi2);
    GJ_OUT_NAN_N(coef, 3);
    GJ_OUT_NAN_N(cov, 9);
    GJ_CHECK_HANDLE(fit);
    GJ_CHECK_COUNT(&fit->base, n, sizeof(double));
    GJ_CHECK_PTR(&fit->base, coef);
    double s0;
    group_sums gs[2];
    gj_status st = joint_sums(fit, n, 4, "three parameters and one degree of freedom", x, y, sigma,
                              group, &s0, gs);
    if (st != GJ_OK) return st;
    for (int g = 0; g < 2; g++)
        if (gs[g].count == 0)
            return gj_fail(&fit->base, GJ_ERR_SIZE,
                           "group %d (%s) has no points; each group needs at least one", g,
                           group_names[g]);
    if (!gs[0].distinct && !gs[1].distinct)
        return gj_fail(&fit->base, GJ_ERR_INVALID,
                       "C1 is undetermined: neither group has two distinct x (stick: all %s, "
                       "slip: all %s)",
                       GJ_NUM(gs[0].x_first), GJ_NUM(gs[1].x_first));
    const double sxx = gs[0].sxx + gs[1].sxx;
    if (!isfinite(sxx)) return overflow(fit, "gj_fit_joint");
    if (!(sxx > 0.0))
        return gj_fail(&fit->base, GJ_ERR_NUMERIC,
                       "the weighted spread of x is %.3g: the weights of the points with distinct "
                       "x underflow (sigma span too many decades)",
                       sxx);

    const double beta = (gs[0].sxy + gs[1].sxy) / sxx;
    const double c[3] = {gs[0].ybar - beta * gs[0].xbar, gs[1].ybar - beta * gs[1].xbar, -beta};
    const double q = group_chi2(n, x, y, sigma, group, 0, &gs[0], beta) +
                     group_chi2(n, x, y, sigma, group, 1, &gs[1], beta);
    const double scale = fit->absolute_sigma != 0.0 ? 1.0 : q / (double)(n - 3);
    const double v = s0 * s0 * scale;
    const double var_c1 = v / sxx;
    const double x0 = gs[0].xbar, x1 = gs[1].xbar;
    const double v00 = v / gs[0].s + x0 * x0 * var_c1, v11 = v / gs[1].s + x1 * x1 * var_c1;
    const double v01 = x0 * x1 * var_c1, v02 = x0 * var_c1, v12 = x1 * var_c1;
    const double m[9] = {v00, v01, v02, v01, v11, v12, v02, v12, var_c1};
    if (!all_finite(c, 3) || !all_finite(m, 9) || !isfinite(q))
        return overflow(fit, "gj_fit_joint");

    for (int k = 0; k < 3; k++) coef[k] = c[k];
    if (cov != NULL)
        for (int k = 0; k < 9; k++) cov[k] = m[k];
    if (chi2 != NULL) *chi2 = q;
    return GJ_OK;
}

/* ---- shared slope vs separate slopes ------------------------------------- */

GJ_API gj_status gj_fit_shared_slope_test(const gj_fit *fit, size_t n, const double *x, const double *y,
                                          const double *sigma, const int *group, double *delta_chi2,
                                          double *p_chi2, double *f_stat, double *p_f)
{
    GJ_OUT_NAN(delta_chi2);
    GJ_OUT_NAN(p_chi2);
    GJ_OUT_NAN(f_stat);
    GJ_OUT_NAN(p_f);
    GJ_CHECK_HANDLE(fit);
    GJ_CHECK_COUNT(&fit->base, n, sizeof(double));
    double s0;
    group_sums gs[2];
    gj_status st =
        joint_sums(fit, n, 6, "each group needs at least 3 points", x, y, sigma, group, &s0, gs);
    if (st != GJ_OK) return st;
    for (int g = 0; g < 2; g++) {
        if (gs[g].count < 3)
            return gj_fail(&fit->base, GJ_ERR_SIZE,
                           "group %d (%s) has %zu points; each group needs at least 3 for its "
                           "own line",
                           g, group_names[g], gs[g].count);
        if (!gs[g].distinct)
            return gj_fail(&fit->base, GJ_ERR_INVALID,
                           "group %d (%s) needs two distinct x for its own slope; all %zu are "
                           "%s",
                           g, group_names[g], gs[g].count, GJ_NUM(gs[g].x_first));
        if (!isfinite(gs[g].sxx)) return overflow(fit, "gj_fit_shared_slope_test");
        if (!(gs[g].sxx > 0.0))
            return gj_fail(&fit->base, GJ_ERR_NUMERIC,
                           "group %d (%s): the weighted spread of x is %.3g (weights underflow)", g,
                           group_names[g], gs[g].sxx);
    }

    /* chi2_joint - chi2_sep = sum_g Sxx_g (beta - beta_g)^2 / s0^2
     *                       = (beta_0 - beta_1)^2 / (s0^2 (1/Sxx_0 + 1/Sxx_1)). */
    const double b0 = gs[0].sxy / gs[0].sxx, b1 = gs[1].sxy / gs[1].sxx;
    const double d = (b0 - b1) / s0;
    const double h = gs[0].sxx / (gs[0].sxx + gs[1].sxx) * gs[1].sxx;
    const double delta = d * d * h;
    const double chi2_sep = group_chi2(n, x, y, sigma, group, 0, &gs[0], b0) +
                            group_chi2(n, x, y, sigma, group, 1, &gs[1], b1);
    if (!isfinite(delta) || !isfinite(chi2_sep)) return overflow(fit, "gj_fit_shared_slope_test");

    const double dof = (double)(n - 4);
    double f, pf;
    if (delta == 0.0) {
        f = 0.0;
        pf = 1.0;
    } else if (chi2_sep == 0.0) {
        f = INFINITY;
        pf = 0.0;
    } else {
        f = delta / (chi2_sep / dof);
        if (gj_stat_f1_q(f, dof, &pf) != 0)
            return gj_fail(&fit->base, GJ_ERR_NUMERIC,
                           "F(1, %.0f) tail at f = %s: the continued fraction did not converge",
                           dof, GJ_NUM(f));
    }

    if (delta_chi2 != NULL) *delta_chi2 = delta;
    if (p_chi2 != NULL) *p_chi2 = gj_stat_chi2_1_q(delta);
    if (f_stat != NULL) *f_stat = f;
    if (p_f != NULL) *p_f = pf;
    return GJ_OK;
}

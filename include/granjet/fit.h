/**
 * @file fit.h
 * @brief Weighted straight-line fits of A - B against the dissipation
 *        integral D(mu), for one boundary rule or for stick and slip
 *        together (paper Eq. "FitEq" and Fig. 7; doc/theory.md, section 6).
 *
 * The model is
 *
 *     y = C0 - C1 x,   x = D(mu),  y = A - B,  sigma = measured error of y,
 *
 * fitted by weighted least squares (weights 1 / sigma^2). In the paper only
 * C0 differs between the stick and slip targets; gj_fit_joint() fits that
 * model (one C1, two offsets) and gj_fit_shared_slope_test() tests it
 * against two independent lines.
 *
 * Covariances: with absolute_sigma = 1 (the default) sigma are taken as the
 * true standard errors of y and the covariance is (J^T W J)^-1. With
 * absolute_sigma = 0 sigma are only relative weights and the covariance is
 * multiplied by chi2 / dof (dof = n - number of parameters), which is what
 * one does when the error bars are known only up to a common factor. The
 * returned chi2 is always the raw sum of squared normalised residuals.
 *
 * The estimators use weighted centring (no normal equations are formed), so
 * data with x clustered in a narrow range are fitted to close to working
 * precision. Formulas and their verification: doc/theory.md, section 6.
 *
 * Arrays are caller-owned and only read during the call; nothing is kept.
 * On failure the outputs are left unchanged and the handle's message
 * (gj_fit_errmsg()) names the offending argument, index and value.
 *
 * Parameters (by name, see common.h):
 * | name           | meaning                                          | default | bounds      |
 * |----------------|--------------------------------------------------|---------|-------------|
 * | absolute_sigma | 1: sigma absolute; 0: relative, cov * chi2 / dof | 1       | integer 0-1 |
 */
#ifndef GRANJET_FIT_H
#define GRANJET_FIT_H

#include <stddef.h>
#include "granjet/common.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Opaque handle: fit options and the last error. */
typedef struct gj_fit gj_fit;

/** Group label of a point measured with the stick target rule. */
#define GJ_FIT_STICK 0
/** Group label of a point measured with the slip target rule. */
#define GJ_FIT_SLIP 1

/**
 * Creates a handle with the defaults above.
 * @param[out] out receives the new handle (owned by the caller, freed with
 *                 gj_fit_destroy()); set to NULL on failure.
 * @return #GJ_OK, #GJ_ERR_NULL if out is NULL, #GJ_ERR_NOMEM.
 */
GJ_API gj_status gj_fit_create(gj_fit **out);

/** Frees the handle; NULL is a no-op. */
GJ_API void gj_fit_destroy(gj_fit *fit);

/** @name By-name parameters and errors (conventions in common.h)
 *  @{ */
/** The last error message recorded on fit ("handle is NULL" for NULL). */
GJ_API const char *gj_fit_errmsg(const gj_fit *fit);
/** Sets parameter `name` to `value` (checked against its bounds; unchanged on error). */
GJ_API gj_status gj_fit_set(gj_fit *fit, const char *name, double value);
/** Reads parameter `name` into *value. */
GJ_API gj_status gj_fit_get(const gj_fit *fit, const char *name, double *value);
/** Sets parameter `name` from text: a number, "inf", or a choice name. */
GJ_API gj_status gj_fit_set_text(gj_fit *fit, const char *name, const char *text);
/** Writes the text form of parameter `name` (shortest round-trip number or choice name) into buf. */
GJ_API gj_status gj_fit_get_text(const gj_fit *fit, const char *name, char *buf, size_t size);
/** Number of parameters of the handle. */
GJ_API gj_status gj_fit_param_count(const gj_fit *fit, size_t *count);
/** Name of parameter number `index` (static string); #GJ_ERR_RANGE past the end. */
GJ_API gj_status gj_fit_param_name(const gj_fit *fit, size_t index, const char **name);
/** Lower and upper bound of parameter `name` (the header table says which ends are open). */
GJ_API gj_status gj_fit_param_bounds(const gj_fit *fit, const char *name, double *lo, double *hi);
/** One-line description of parameter `name` (static string). */
GJ_API gj_status gj_fit_param_doc(const gj_fit *fit, const char *name, const char **doc);
/** Kind of parameter `name` (GJ_PARAM_KIND_*) and whether each bound is
 *  excluded (lo_open, hi_open may be NULL). */
GJ_API gj_status gj_fit_param_info(const gj_fit *fit, const char *name, int *kind, int *lo_open,
                                   int *hi_open);
/** Name of choice number `index` of choice parameter `name` (static string);
 *  #GJ_ERR_RANGE past the end, #GJ_ERR_STATE if `name` is not a choice. */
GJ_API gj_status gj_fit_param_choice(const gj_fit *fit, const char *name, size_t index,
                                     const char **choice);
/** @} */

/**
 * Weighted least-squares fit of y = C0 - C1 x.
 *
 * @param fit   handle (options, error message).
 * @param n     number of points, >= 3 (at least one degree of freedom).
 * @param x     n abscissae (D(mu)), finite, at least two distinct values.
 * @param y     n ordinates (A - B), finite.
 * @param sigma n standard errors of y, finite and > 0.
 * @param[out] coef  {C0, C1}.
 * @param[out] cov   row-major 2x2 covariance of (C0, C1); may be NULL.
 * @param[out] chi2  sum of ((y_i - C0 + C1 x_i) / sigma_i)^2; may be NULL.
 * @return #GJ_OK; #GJ_ERR_NULL (NULL argument), #GJ_ERR_SIZE (n < 3),
 *         #GJ_ERR_INVALID (non-finite value, sigma <= 0, all x equal),
 *         #GJ_ERR_NUMERIC (the result overflowed or the weights underflowed).
 */
GJ_API gj_status gj_fit_line(const gj_fit *fit, size_t n, const double *x, const double *y,
                             const double *sigma, double coef[2], double cov[4], double *chi2);

/**
 * Joint weighted fit of stick and slip data with a shared slope:
 * y_i = C0[group_i] - C1 x_i.
 *
 * @param fit   handle (options, error message).
 * @param n     number of points, >= 4 (at least one degree of freedom).
 * @param x     n abscissae, finite.
 * @param y     n ordinates, finite.
 * @param sigma n standard errors of y, finite and > 0.
 * @param group n labels, #GJ_FIT_STICK (0) or #GJ_FIT_SLIP (1); each group
 *              needs at least one point, and at least one group needs two
 *              distinct x (otherwise C1 is undetermined).
 * @param[out] coef  {C0_stick, C0_slip, C1}.
 * @param[out] cov   row-major 3x3 covariance of coef; may be NULL.
 * @param[out] chi2  sum of squared normalised residuals; may be NULL.
 * @return #GJ_OK; #GJ_ERR_NULL, #GJ_ERR_SIZE (n < 4 or an empty group),
 *         #GJ_ERR_INVALID (non-finite value, sigma <= 0, bad label,
 *         undetermined slope), #GJ_ERR_NUMERIC.
 */
GJ_API gj_status gj_fit_joint(const gj_fit *fit, size_t n, const double *x, const double *y,
                              const double *sigma, const int *group, double coef[3],
                              double cov[9], double *chi2);

/**
 * Tests the shared-slope model of gj_fit_joint() (3 parameters) against
 * separate lines for stick and slip (4 parameters).
 *
 * delta_chi2 = chi2_joint - chi2_separate >= 0, computed in the cancellation
 * free form (C1_stick - C1_slip)^2 / (var C1_stick + var C1_slip) with the
 * absolute-sigma variances of the separate fits. Under the shared-slope
 * hypothesis with Gaussian errors:
 * - if sigma are the true errors, delta_chi2 ~ chi-squared(1), and p_chi2 is
 *   its upper tail probability;
 * - if sigma are only relative, f_stat = delta_chi2 / (chi2_separate /
 *   (n - 4)) ~ F(1, n - 4), and p_f is its upper tail probability.
 * Both are always returned; the absolute_sigma parameter does not change
 * them. When the separate fits are exact (chi2_separate = 0), f_stat is
 * +inf and p_f = 0 if delta_chi2 > 0; when delta_chi2 = 0, f_stat = 0 and
 * p_f = 1.
 *
 * @param fit   handle (error message).
 * @param n     number of points.
 * @param x     n abscissae, finite.
 * @param y     n ordinates, finite.
 * @param sigma n standard errors of y, finite and > 0.
 * @param group n labels, 0 (stick) or 1 (slip); each group needs >= 3 points
 *              with at least two distinct x (so n >= 6, n - 4 >= 2).
 * @param[out] delta_chi2 chi2_joint - chi2_separate; may be NULL.
 * @param[out] p_chi2     chi-squared(1) upper tail of delta_chi2; may be NULL.
 * @param[out] f_stat     the F statistic; may be NULL.
 * @param[out] p_f        F(1, n - 4) upper tail of f_stat; may be NULL.
 * @return #GJ_OK; #GJ_ERR_NULL, #GJ_ERR_SIZE (a group with < 3 points),
 *         #GJ_ERR_INVALID (non-finite value, sigma <= 0, bad label, a group
 *         with all x equal), #GJ_ERR_NUMERIC.
 */
GJ_API gj_status gj_fit_shared_slope_test(const gj_fit *fit, size_t n, const double *x,
                                          const double *y, const double *sigma, const int *group,
                                          double *delta_chi2, double *p_chi2, double *f_stat,
                                          double *p_f);

#ifdef __cplusplus
}
#endif

#endif

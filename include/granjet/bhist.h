/**
 * @file bhist.h
 * @brief Histogram of the collision parameters b resolved in the flow, and
 *        its chi-square test against the mean-field P(b) (pb.h; paper
 *        Fig. 5; doc/analysis.md and doc/theory.md, section 1).
 *
 * The mean-field theory of the dissipation assumes that the collisions of
 * the dense flow have the collision parameters of a random gas,
 * P(b) = 1 / (asin(1/L) sqrt(L^2 - b^2)) on 0 <= b <= 1 with L = lambda / 2r.
 * This module tests that assumption in the real flow: it histograms the b
 * values that the stepper actually resolved (gj_stepper_collisions() with
 * "record_collisions" = 1) and compares them with the theory.
 *
 * **Histogram.** `bins` equal bins on [0, 1]; bin k covers
 * [k / bins, (k + 1) / bins), the last bin includes b = 1. Counts are exact
 * 64-bit integers; the density is count / (total / bins), so that it
 * integrates to 1. Which collisions enter is the caller's choice: pass only
 * those of a region (e.g. grain a above the target) or a time window. The
 * bin count is fixed by the first value added: changing "bins" while counts
 * are held makes gj_bhist_accumulate(), gj_bhist_result() and the comparisons fail
 * with #GJ_ERR_STATE until gj_bhist_reset().
 *
 * **Chi-square test.** With N values and theory bin probabilities p_k, the
 * expected counts are E_k = N p_k. Adjacent bins are merged from b = 0
 * upwards until each group expects at least 5 (a last group short of 5
 * joins the one before), then chi2 = sum (O - E)^2 / E over the G groups,
 * dof = G - 1 (lambda is given, not fitted) and the p-value is the
 * chi-squared upper tail Q(dof / 2, chi2 / 2), computed by the library's
 * own regularised incomplete gamma function (no GSL). A small p-value
 * (say < 0.01) says the resolved b are not distributed as the theory.
 *
 * **lambda from the packing fraction.** The paper gives lambda ("the mean
 * distance between grains") only as an input (Fig. 5: lambda = 2.1 r in a
 * pack near phi = 0.82); it does not relate it to phi. gj_bhist_lambda_from_phi()
 * offers the natural mean-field relation, derived here: the centre spacing
 * of a triangular arrangement uniformly dilated to packing fraction phi,
 *
 *     lambda = 2 sqrt(<r^2>) sqrt(phi_hex / phi),  phi_hex = pi / (2 sqrt 3),
 *
 * with <r^2> = 1 + p^2 / 12 for radii uniform on [1 - p/2, 1 + p/2] (mean
 * radius 1). At phi = 0.82 and p = 0 it gives lambda = 2.103 r, the paper's
 * 2.1 r. It is a model, not a measurement: compare the measured histogram
 * with several lambda to see how sensitive the conclusion is.
 *
 * Parameters (by name, see common.h):
 * | name | meaning                     | default | bounds         |
 * |------|-----------------------------|---------|----------------|
 * | bins | number of equal bins of [0, 1] | 20   | integer 1..1e6 |
 *
 * **Ownership and threads.** The caller creates and destroys the handle;
 * arrays are borrowed for the duration of a call only. One handle is used
 * by one thread at a time (every call may record an error message);
 * distinct handles are independent.
 */
#ifndef GRANJET_BHIST_H
#define GRANJET_BHIST_H

#include <stddef.h>
#include <stdint.h>
#include "granjet/common.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Opaque handle: bins, the counts, the last error. */
typedef struct gj_bhist gj_bhist;

/**
 * Creates a handle with the defaults above and no counts.
 * @param[out] out receives the handle (owned by the caller, freed with
 *                 gj_bhist_destroy()); NULL on failure.
 * @return #GJ_OK, #GJ_ERR_NULL if out is NULL, #GJ_ERR_NOMEM.
 */
GJ_API gj_status gj_bhist_create(gj_bhist **out);
/** Frees the handle and its counts; NULL is a no-op. */
GJ_API void gj_bhist_destroy(gj_bhist *h);

/** @name By-name parameters and errors (conventions in common.h)
 *  @{ */
/** The last error message recorded on h ("handle is NULL" for NULL). */
GJ_API const char *gj_bhist_errmsg(const gj_bhist *h);
/** Sets parameter `name` to `value` (checked against its bounds; unchanged on error). */
GJ_API gj_status gj_bhist_set(gj_bhist *h, const char *name, double value);
/** Reads parameter `name` into *value. */
GJ_API gj_status gj_bhist_get(const gj_bhist *h, const char *name, double *value);
/** Sets parameter `name` from text: a number, "inf", or a choice name. */
GJ_API gj_status gj_bhist_set_text(gj_bhist *h, const char *name, const char *text);
/** Writes the text form of parameter `name` (shortest round-trip number or choice name) into buf. */
GJ_API gj_status gj_bhist_get_text(const gj_bhist *h, const char *name, char *buf, size_t size);
/** Number of parameters of the handle. */
GJ_API gj_status gj_bhist_param_count(const gj_bhist *h, size_t *count);
/** Name of parameter number `index` (static string); #GJ_ERR_RANGE past the end. */
GJ_API gj_status gj_bhist_param_name(const gj_bhist *h, size_t index, const char **name);
/** Lower and upper bound of parameter `name` (the header table says which ends are open). */
GJ_API gj_status gj_bhist_param_bounds(const gj_bhist *h, const char *name, double *lo, double *hi);
/** One-line description of parameter `name` (static string). */
GJ_API gj_status gj_bhist_param_doc(const gj_bhist *h, const char *name, const char **doc);
/** Kind of parameter `name` (GJ_PARAM_KIND_*) and whether each bound is
 *  excluded (lo_open, hi_open may be NULL). */
GJ_API gj_status gj_bhist_param_info(const gj_bhist *h, const char *name, int *kind, int *lo_open,
                                     int *hi_open);
/** Name of choice number `index` of choice parameter `name` (static string);
 *  #GJ_ERR_RANGE past the end, #GJ_ERR_STATE if `name` is not a choice. */
GJ_API gj_status gj_bhist_param_choice(const gj_bhist *h, const char *name, size_t index,
                                       const char **choice);
/** @} */

/**
 * Adds n collision parameters b[0 .. n - 1] (caller array; n = 0 adds
 * nothing, b must still be non-NULL).
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_INVALID for a value outside [0, 1]
 *         or NaN (the message names the index and value); #GJ_ERR_STATE if
 *         bins changed while counts are held; #GJ_ERR_NOMEM if the counts
 *         cannot be allocated. On error nothing is added.
 */
GJ_API gj_status gj_bhist_accumulate(gj_bhist *h, size_t n, const double *b);

/** Total number of values added (required output). */
GJ_API gj_status gj_bhist_sample_count(const gj_bhist *h, uint64_t *total);

/** Drops every count; parameters are kept. */
GJ_API gj_status gj_bhist_reset(gj_bhist *h);

/**
 * Copies a result into the caller array out of n entries: "edges" (bins + 1
 * bin edges k / bins), "centres" (bins values), "count" (bins counts, exact
 * below 2^53) or "density" (bins values, count / (total / bins), integrating
 * to 1).
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_UNKNOWN_PARAM for an unknown name;
 *         #GJ_ERR_SIZE if n is too small (the message says how many are
 *         needed); #GJ_ERR_STATE for "density" with no values, or after a
 *         change of bins. out is unchanged on error.
 */
GJ_API gj_status gj_bhist_result(const gj_bhist *h, const char *name, size_t n, double *out);

/**
 * Chi-square test of the counts against the monodisperse mean-field P(b)
 * at centre spacing lambda (mean radii, lambda >= 2, +inf allowed: the
 * dilute limit, uniform b), as in gj_pb_bin(). Merging and statistic as
 * described above.
 * @param h            the handle holding the counts.
 * @param lambda       centre spacing of the theory (mean radii).
 * @param[out] chi2    the statistic (required).
 * @param[out] dof     degrees of freedom, groups - 1 (may be NULL).
 * @param[out] p_value upper tail probability (may be NULL).
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_INVALID for lambda < 2 or NaN;
 *         #GJ_ERR_STATE with no values, after a change of bins, or if
 *         fewer than 2 groups remain after merging (too few values);
 *         #GJ_ERR_NUMERIC if the p-value did not converge.
 */
GJ_API gj_status gj_bhist_compare(const gj_bhist *h, double lambda, double *chi2, double *dof,
                                  double *p_value);

/**
 * The same test against any model given by its bin probabilities prob[0 ..
 * n - 1] (n equal to bins; finite, >= 0, summing to 1 within 1e-9), e.g.
 * the polydisperse model of gj_pb_bin_polydisperse() bin by bin. Outputs and
 * errors as gj_bhist_compare(), plus #GJ_ERR_SIZE if n is not bins and
 * #GJ_ERR_INVALID for a bad probability (the message names the index) or
 * sum.
 */
GJ_API gj_status gj_bhist_compare_probs(const gj_bhist *h, size_t n, const double *prob,
                                        double *chi2, double *dof, double *p_value);

/**
 * Mean-field centre spacing lambda (mean radii) of a pack at packing
 * fraction phi with radii uniform of width p around the mean radius 1
 * (relation and caveats above). The handle only records errors.
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_INVALID if phi is not in (0, 1), p
 *         not in [0, 2), or the pack is denser than the dilated triangular
 *         arrangement allows (lambda < 2: the message gives the limit).
 */
GJ_API gj_status gj_bhist_lambda_from_phi(const gj_bhist *h, double phi, double p, double *lambda);

#ifdef __cplusplus
}
#endif

#endif

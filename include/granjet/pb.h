/**
 * @file pb.h
 * @brief P(b): the distribution of collision parameters in a mean-field
 *        granular gas (paper Fig. 5; doc/theory.md, section 1).
 *
 * The collision parameter b is the offset of the two centres perpendicular
 * to their relative velocity at contact, over r_i + r_j; the library reports
 * |b| on [0, 1]. For grains whose centres start lambda apart (lambda in units
 * of the mean radius r = 1, so lambda >= 2 and lambda = 2 is the dense
 * limit), with L = lambda / 2r and the approach angle uniform on the
 * colliding band [0, asin(1/L)],
 *
 *     P(b) = 1 / (asin(1/L) sqrt(L^2 - b^2)),   0 <= b <= 1,
 *
 * which integrates to 1 for every L >= 1, is 2 / (pi sqrt(1 - b^2)) at L = 1
 * and tends to the uniform density as L -> infinity (lambda = inf allowed).
 *
 * The polydisperse model (paper: 5e7 samples, radii uniform on [0.8, 1.2])
 * holds the surface gap g fixed: a pair of radii r_i, r_j drawn from
 * U[r_min, r_max] has L_ij = (r_i + r_j + g) / (r_i + r_j). The sampler draws
 * such collisions; gj_pb_bin_polydisperse() gives their exact expectation.
 *
 * Parameters (by name, see common.h):
 * | name    | meaning                                         | default | bounds      |
 * |---------|-------------------------------------------------|---------|-------------|
 * | lambda  | centre spacing / mean radius (monodisperse P)    | 2.1     | [2, inf]    |
 * | gap     | surface gap / mean radius (polydisperse model)   | 0.1     | [0, inf]    |
 * | r_min   | smallest radius / mean radius                   | 0.8     | (0, inf)    |
 * | r_max   | largest radius / mean radius (>= r_min)         | 1.2     | (0, inf)    |
 */
#ifndef GRANJET_PB_H
#define GRANJET_PB_H

#include <stddef.h>
#include <stdint.h>
#include "granjet/common.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Opaque handle: P(b) parameters and the last error. */
typedef struct gj_pb gj_pb;

/** Creates a handle with the defaults above. *out is NULL on failure. */
GJ_API gj_status gj_pb_create(gj_pb **out);
/** Frees the handle; NULL is a no-op. */
GJ_API void gj_pb_destroy(gj_pb *pb);

/** @name By-name parameters and errors (conventions in common.h)
 *  @{ */
/** The last error message recorded on pb ("handle is NULL" for NULL). */
GJ_API const char *gj_pb_errmsg(const gj_pb *pb);
/** Sets parameter `name` to `value` (checked against its bounds; unchanged on error). */
GJ_API gj_status gj_pb_set(gj_pb *pb, const char *name, double value);
/** Reads parameter `name` into *value. */
GJ_API gj_status gj_pb_get(const gj_pb *pb, const char *name, double *value);
/** Sets parameter `name` from text: a number, "inf", or a choice name. */
GJ_API gj_status gj_pb_set_text(gj_pb *pb, const char *name, const char *text);
/** Writes the text form of parameter `name` (shortest round-trip number or choice name) into buf. */
GJ_API gj_status gj_pb_get_text(const gj_pb *pb, const char *name, char *buf, size_t size);
/** Number of parameters of the handle. */
GJ_API gj_status gj_pb_param_count(const gj_pb *pb, size_t *count);
/** Name of parameter number `index` (static string); #GJ_ERR_RANGE past the end. */
GJ_API gj_status gj_pb_param_name(const gj_pb *pb, size_t index, const char **name);
/** Lower and upper bound of parameter `name` (the header table says which ends are open). */
GJ_API gj_status gj_pb_param_bounds(const gj_pb *pb, const char *name, double *lo, double *hi);
/** One-line description of parameter `name` (static string). */
GJ_API gj_status gj_pb_param_doc(const gj_pb *pb, const char *name, const char **doc);
/** Kind of parameter `name` (GJ_PARAM_KIND_*) and whether each bound is
 *  excluded (lo_open, hi_open may be NULL). */
GJ_API gj_status gj_pb_param_info(const gj_pb *pb, const char *name, int *kind, int *lo_open,
                                   int *hi_open);
/** Name of choice number `index` of choice parameter `name` (static string);
 *  #GJ_ERR_RANGE past the end, #GJ_ERR_STATE if `name` is not a choice. */
GJ_API gj_status gj_pb_param_choice(const gj_pb *pb, const char *name, size_t index,
                                     const char **choice);
/** @} */

/**
 * Monodisperse density P(b) at the handle's lambda, for 0 <= b <= 1.
 * In the dense limit (lambda = 2) P(1) is +inf (an integrable singularity).
 */
GJ_API gj_status gj_pb_density(const gj_pb *pb, double b, double *density);

/**
 * Probability that |b| lies in [b_lo, b_hi] (0 <= b_lo <= b_hi <= 1) for the
 * monodisperse P(b) at the handle's lambda. Exact (closed form).
 */
GJ_API gj_status gj_pb_bin(const gj_pb *pb, double b_lo, double b_hi, double *probability);

/**
 * Bin-averaged monodisperse density on nbins equal bins of [0, 1]:
 * density[i] = (probability of bin i) * nbins. density must hold nbins values.
 */
GJ_API gj_status gj_pb_histogram(const gj_pb *pb, size_t nbins, double *density);

/**
 * Exact probability of [b_lo, b_hi] under the polydisperse model (radii
 * U[r_min, r_max], fixed gap): the average of the pair's monodisperse bin
 * probability over the triangular distribution of r_i + r_j, by adaptive
 * quadrature. abserr (may be NULL) receives the quadrature's error estimate.
 */
GJ_API gj_status gj_pb_bin_polydisperse(const gj_pb *pb, double b_lo, double b_hi,
                                        double *probability, double *abserr);

/**
 * Monte Carlo of nsamples mean-field collisions under the polydisperse model,
 * histogrammed on nbins equal bins of [0, 1]: counts[i] is the number of
 * samples with |b| in bin i (the last bin includes b = 1). The same seed
 * gives the same counts on every platform with the same GSL. The paper's
 * 5e7 samples take about 3 s on one core (doc/performance.md); at most 1e12
 * samples per call (#GJ_ERR_SIZE beyond: about a day).
 */
GJ_API gj_status gj_pb_sample(const gj_pb *pb, uint64_t seed, uint64_t nsamples, size_t nbins,
                              uint64_t *counts);

#ifdef __cplusplus
}
#endif

#endif

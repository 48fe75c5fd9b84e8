/**
 * @file dissipation.h
 * @brief gamma(b), the fraction of energy a single collision dissipates, and
 *        the mean-field dissipation integral D(mu) = integral of P(b) gamma(b)
 *        (paper Figs. 6 and 7; doc/theory.md, sections 2 and 3).
 *
 * Two rough grains collide with no initial spin at collision parameter b
 * (|b| in [0, 1]) under the Walton-type rule: normal restitution eps,
 * Coulomb friction mu, tangential restitution beta0 when sticking. With
 * q = 1/(1 + m r^2 / I) (1/3 discs, 2/7 spheres, 1/2 rings),
 * k = (1 + beta0) q, a = mu (1 + eps) and s = sqrt(1 - b^2), the contact
 * sticks when k |b| <= a s, i.e. for |b| <= b* = sin(atan2(a, k)), and
 *
 *  - translational convention (the paper's; spin created counts as lost):
 *      stick: gamma = (1 - eps^2) s^2 + (2k - k^2) b^2
 *      slip:  gamma = (1 - eps^2) s^2 + 2 a |b| s - a^2 s^2
 *  - total convention (rotational energy counted as kept):
 *      stick: gamma = (1 - eps^2) s^2 + (1 - beta0^2) q b^2
 *      slip:  gamma = (1 - eps^2) s^2 + 2 a |b| s - a^2 s^2 / q
 *
 * gamma is continuous at b*. With beta0 = 0, q = 1/3 these are the
 * paper's formulas (doc/theory.md, section 2).
 *
 * D(mu) integrates gamma against the monodisperse P(b) at spacing lambda
 * (pb.h). It is computed by adaptive Gauss-Kronrod quadrature in u with
 * |b| = cos(u), which removes the square-root singularities of both P (dense
 * limit) and gamma (at b = 1), split at the stick/slip switch so that each
 * piece is analytic, with breakpoints for the boundary layer near the dense
 * limit. Verified against a 30-digit mpmath quadrature over 540 cases from
 * the dense limit to lambda = inf and mu from 0 to inf: relative error below
 * 1e-15, always within the returned estimate (doc/theory.md, section 3).
 *
 * Limits in the dense limit lambda = 2, translational convention:
 * D(0) = (1 - eps^2)/2 and D(inf) = (1 - eps^2)/2 + (2k - k^2)/2.
 *
 * Parameters (by name, see common.h):
 * | name   | meaning                                            | default        | bounds   |
 * |--------|----------------------------------------------------|----------------|----------|
 * | eps    | normal coefficient of restitution                  | 0.9            | [0, 1]   |
 * | lambda | centre spacing / mean radius for P(b); 2 = dense   | 2              | [2, inf] |
 * | q      | inertia factor 1/(1 + m r^2/I)                     | 1/3 (discs)    | [0, 1]   |
 * | beta0  | tangential restitution of a sticking contact       | 0              | [-1, 1]  |
 * | energy | "translational" (paper) or "total"                 | translational  | choice   |
 *
 * mu is an argument of each call, not a parameter: mu in [0, inf], with
 * mu = inf meaning a contact that always sticks.
 */
#ifndef GRANJET_DISSIPATION_H
#define GRANJET_DISSIPATION_H

#include <stddef.h>
#include "granjet/common.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Opaque handle: collision-rule parameters and the last error. */
typedef struct gj_dissipation gj_dissipation;

/** Values of the "energy" parameter. */
enum {
    GJ_ENERGY_TRANSLATIONAL = 0, /**< the paper's convention: spin created counts as lost */
    GJ_ENERGY_TOTAL = 1          /**< rotational kinetic energy counted as kept */
};

/** Creates a handle with the defaults above. *out is NULL on failure. */
GJ_API gj_status gj_dissipation_create(gj_dissipation **out);
/** Frees the handle; NULL is a no-op. */
GJ_API void gj_dissipation_destroy(gj_dissipation *d);

/** @name By-name parameters and errors (conventions in common.h)
 *  @{ */
/** The last error message recorded on d ("handle is NULL" for NULL). */
GJ_API const char *gj_dissipation_errmsg(const gj_dissipation *d);
/** Sets parameter `name` to `value` (checked against its bounds; unchanged on error). */
GJ_API gj_status gj_dissipation_set(gj_dissipation *d, const char *name, double value);
/** Reads parameter `name` into *value. */
GJ_API gj_status gj_dissipation_get(const gj_dissipation *d, const char *name, double *value);
/** Sets parameter `name` from text: a number, "inf", or a choice name. */
GJ_API gj_status gj_dissipation_set_text(gj_dissipation *d, const char *name, const char *text);
/** Writes the text form of parameter `name` (shortest round-trip number or choice name) into buf. */
GJ_API gj_status gj_dissipation_get_text(const gj_dissipation *d, const char *name, char *buf,
                                         size_t size);
/** Number of parameters of the handle. */
GJ_API gj_status gj_dissipation_param_count(const gj_dissipation *d, size_t *count);
/** Name of parameter number `index` (static string); #GJ_ERR_RANGE past the end. */
GJ_API gj_status gj_dissipation_param_name(const gj_dissipation *d, size_t index, const char **name);
/** Lower and upper bound of parameter `name` (the header table says which ends are open). */
GJ_API gj_status gj_dissipation_param_bounds(const gj_dissipation *d, const char *name, double *lo,
                                             double *hi);
/** One-line description of parameter `name` (static string). */
GJ_API gj_status gj_dissipation_param_doc(const gj_dissipation *d, const char *name, const char **doc);
/** Kind of parameter `name` (GJ_PARAM_KIND_*) and whether each bound is
 *  excluded (lo_open, hi_open may be NULL). */
GJ_API gj_status gj_dissipation_param_info(const gj_dissipation *d, const char *name, int *kind, int *lo_open,
                                   int *hi_open);
/** Name of choice number `index` of choice parameter `name` (static string);
 *  #GJ_ERR_RANGE past the end, #GJ_ERR_STATE if `name` is not a choice. */
GJ_API gj_status gj_dissipation_param_choice(const gj_dissipation *d, const char *name, size_t index,
                                     const char **choice);
/** @} */

/**
 * The stick/slip switch b* for friction mu: contacts with |b| <= b* stick.
 * b* = 1 when mu = inf or when no tangential impulse is possible (k = 0);
 * b* = 0 when mu = 0 (and k > 0).
 */
GJ_API gj_status gj_dissipation_bstar(const gj_dissipation *d, double mu, double *bstar);

/** gamma(b) for friction mu; b in [-1, 1] (gamma is even in b). */
GJ_API gj_status gj_dissipation_gamma(const gj_dissipation *d, double mu, double b, double *gamma);

/** gamma over an array of n collision parameters (n >= 1). */
GJ_API gj_status gj_dissipation_gamma_array(const gj_dissipation *d, double mu, size_t n,
                                            const double *b, double *gamma);

/**
 * D(mu) = integral over |b| in [0, 1] of P(b) gamma(b). abserr (may be NULL)
 * receives an estimate of the absolute error (quadrature plus rounding);
 * bstar (may be NULL) the stick/slip switch. GJ_ERR_NUMERIC if the requested
 * relative accuracy 1e-13 could not be reached (the best estimate is still
 * stored).
 */
GJ_API gj_status gj_dissipation_integral(const gj_dissipation *d, double mu, double *value,
                                         double *abserr, double *bstar);

/**
 * D over an array of n friction coefficients in one call; abserr and bstar
 * may be NULL. On a bad element nothing past it is written and the message
 * names its index.
 */
GJ_API gj_status gj_dissipation_integral_array(const gj_dissipation *d, size_t n, const double *mu,
                                               double *value, double *abserr, double *bstar);

#ifdef __cplusplus
}
#endif

#endif

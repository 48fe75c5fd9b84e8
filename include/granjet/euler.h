/**
 * @file euler.h
 * @brief The ideal-fluid reference: a 2D Euler (free-streamline) jet
 *        hitting a flat plate normally (doc/theory.md, "The ideal-fluid reference").
 *
 * A planar jet of width b meets a plate of width l at right angles and
 * leaves as two jets deflected by theta from its direction of travel, with
 *
 *     chi = l / b = 1 - cos(theta) + (sin(theta) / pi) ln((1 + sin theta) / (1 - sin theta)),
 *
 * and the force on the plate is rho U^2 b (1 - cos theta). In the cone
 * model cos Psi0 = (1 - A chi) / (1 - B chi) (cone.h) this fluid has
 * Psi0 = theta, B = 0 and
 *
 *     A_Euler(chi) = (1 - cos theta) / chi.
 *
 * Limits: theta ~ sqrt(chi / (1/2 + 2/pi)) and A_Euler -> pi / (pi + 4) as
 * chi -> 0; theta -> pi/2 and A_Euler ~ 1/chi as chi -> infinity.
 * Derivations and measured accuracy: doc/theory.md, section 4.
 *
 * Angles are in radians. pi/2 itself is not a double: the double nearest
 * it (M_PI_2, 6e-17 below pi/2) stands for pi/2, so gj_euler_chi() maps it
 * to +inf, and gj_euler_theta() returns it for every chi from about 24.7 on,
 * where the true angle is closer to M_PI_2 than to the next double down
 * (whose chi is 24.23).
 *
 * Parameters (by name, see common.h):
 * | name      | meaning                                             | default | bounds        |
 * |-----------|-----------------------------------------------------|---------|---------------|
 * | tolerance | stop when the last Newton step on theta is below     | 1e-15   | [1e-16, 1e-6] |
 * |           | tolerance * min(1, theta) (absolute for theta >= 1, |         |               |
 * |           | relative below, so tiny chi keep their precision)   |         |               |
 *
 * Ownership: the handle is created and freed by the caller; every array is
 * borrowed for the duration of the call only.
 */
#ifndef GRANJET_EULER_H
#define GRANJET_EULER_H

#include <stddef.h>
#include "granjet/common.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Opaque handle: the solver tolerance and the last error. */
typedef struct gj_euler gj_euler;

/** Creates a handle with the defaults above. *out is NULL on failure. */
GJ_API gj_status gj_euler_create(gj_euler **out);
/** Frees the handle; NULL is a no-op. */
GJ_API void gj_euler_destroy(gj_euler *euler);

/** @name By-name parameters and errors (conventions in common.h)
 *  @{ */
/** The last error message ("handle is NULL" for a NULL handle). */
GJ_API const char *gj_euler_errmsg(const gj_euler *euler);
/** Sets a parameter by name. */
GJ_API gj_status gj_euler_set(gj_euler *euler, const char *name, double value);
/** Reads a parameter by name. */
GJ_API gj_status gj_euler_get(const gj_euler *euler, const char *name, double *value);
/** Sets a parameter from text ("1e-14", "inf"). */
GJ_API gj_status gj_euler_set_text(gj_euler *euler, const char *name, const char *text);
/** Writes a parameter as text into buf (size bytes, NUL included). */
GJ_API gj_status gj_euler_get_text(const gj_euler *euler, const char *name, char *buf, size_t size);
/** Number of parameters. */
GJ_API gj_status gj_euler_param_count(const gj_euler *euler, size_t *count);
/** Name of parameter index (GJ_ERR_RANGE past the last). */
GJ_API gj_status gj_euler_param_name(const gj_euler *euler, size_t index, const char **name);
/** Inclusive bounds of a parameter. */
GJ_API gj_status gj_euler_param_bounds(const gj_euler *euler, const char *name, double *lo,
                                       double *hi);
/** One-line description of a parameter (static string). */
GJ_API gj_status gj_euler_param_doc(const gj_euler *euler, const char *name, const char **doc);
/** Kind of parameter `name` (GJ_PARAM_KIND_*) and whether each bound is
 *  excluded (lo_open, hi_open may be NULL). */
GJ_API gj_status gj_euler_param_info(const gj_euler *euler, const char *name, int *kind, int *lo_open,
                                   int *hi_open);
/** Name of choice number `index` of choice parameter `name` (static string);
 *  #GJ_ERR_RANGE past the end, #GJ_ERR_STATE if `name` is not a choice. */
GJ_API gj_status gj_euler_param_choice(const gj_euler *euler, const char *name, size_t index,
                                     const char **choice);
/** @} */

/**
 * Deflection angle theta(chi) of the outgoing jets, the inverse of
 * gj_euler_chi(): chi in [0, +inf], theta(0) = 0, theta(+inf) = pi/2.
 * Safeguarded Newton iteration inside a bracket; absolute error below 1e-15
 * and relative error a few ulps for small chi (doc/theory.md, section 4).
 * Returns GJ_ERR_INVALID for NaN or negative chi, GJ_ERR_NUMERIC if the
 * iteration fails to converge (not observed).
 */
GJ_API gj_status gj_euler_theta(const gj_euler *euler, double chi, double *theta);

/**
 * Plate-to-jet width ratio chi(theta) for theta in [0, pi/2]; M_PI_2 gives
 * +inf. Evaluated as 2 sin^2(theta/2) + (2/pi) sin(theta) asinh(tan(theta))
 * (the same function without the cancellations of 1 - cos and 1 - sin).
 */
GJ_API gj_status gj_euler_chi(const gj_euler *euler, double theta, double *chi);

/**
 * A_Euler(chi) = (1 - cos theta(chi)) / chi for chi in [0, +inf]. chi = 0
 * gives the limit pi / (pi + 4); chi = +inf gives its limit 0 (A_Euler ~
 * 1/chi), so that whole arrays of chi from gj_euler_theta()'s domain can be
 * evaluated.
 */
GJ_API gj_status gj_euler_a(const gj_euler *euler, double chi, double *a_euler);

/**
 * Array form of gj_euler_theta() and gj_euler_a(): for i < n, theta[i] and
 * a_euler[i] at chi[i]. Either output may be NULL if not wanted (not both);
 * an output may be the chi array itself (in place). Every chi is checked
 * before anything is written: a bad element fails the call with its index and
 * value in the message and leaves the outputs untouched. n = 0 is GJ_ERR_SIZE.
 */
GJ_API gj_status gj_euler_eval(const gj_euler *euler, size_t n, const double *chi, double *theta,
                               double *a_euler);

#ifdef __cplusplus
}
#endif

#endif

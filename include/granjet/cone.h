/**
 * @file cone.h
 * @brief Cone angle Psi0 of the outflow and the quantity A - B
 *        (doc/theory.md, "The cone angle Psi0 and A - B").
 *
 * Model: the jet (width D_j) hits a target (width D_t), chi = D_t / D_j in
 * 2D, and leaves as a cone of half-angle Psi0 with
 *
 *     cos Psi0 = (1 - A chi) / (1 - B chi) ~ 1 - (A - B) chi,
 *
 * so this module takes A - B = (1 - cos Psi0) / chi exactly, i.e.
 *
 *     Psi0 = acos(1 - (A - B) chi) = 2 asin(sqrt((A - B) chi / 2)),
 *     A - B = 2 sin^2(Psi0 / 2) / chi,
 *
 * and for small chi Psi0 ~ sqrt(2 (A - B) chi) (relative error
 * (A - B) chi / 12). The paper's reference A - B = 0.35 at chi = 0.5 gives
 * Psi0 = 34.41 degrees. Angles are in radians.
 *
 * Measurement from grains (positions x, y; velocities vx, vy; masses m),
 * with the jet moving in -y:
 * - selection: "downstream" mode takes the grains with y <= cut_y (past the
 *   target: cut_y is an absolute coordinate, so put it the wanted distance
 *   below the target's downstream face); "lateral" mode, for chi >= 2 where
 *   the outflow stays beside the target, takes |x - centre_x| >= cut_dx.
 *   cut_dx is measured from the centre line, not from the target's edge:
 *   for grains that travelled at least s along the surface of a target of
 *   half-width h (the paper: s = 200 radii), set cut_dx = h + s;
 *   "auto" is lateral when chi >= 2, downstream otherwise;
 * - split at the centre line x = centre_x: the outward velocity is +vx right
 *   of it and -vx left of it (0 for a grain exactly on the line);
 * - with mass-weighted means V_out of the outward vx and V_y of vy,
 *   Psi0 = atan2(V_out, -V_y). Psi0 > pi/2 means the sheet goes back
 *   upstream; Psi0 < 0 means the selected grains converge on the centre line.
 *
 * Error bars (the paper uses four time windows): gj_cone_accumulate() adds
 * frames to the open window, gj_cone_close_window() turns it into one
 * (Psi0, A - B) sample, gj_cone_result() gives their mean and sample
 * standard deviation.
 *
 * Parameters (by name, see common.h):
 * | name     | meaning                                            | default | bounds      |
 * |----------|----------------------------------------------------|---------|-------------|
 * | chi      | D_t / D_j: picks the auto mode, converts Psi0 to A-B| 0.5     | (0, inf)    |
 * | centre_x | x of the centre line (the jet axis)                | 0       | (-inf, inf) |
 * | cut_y    | downstream mode selects y <= cut_y                 | -200    | (-inf, inf) |
 * | cut_dx   | lateral mode selects abs(x - centre_x) >= cut_dx   | 200     | [0, inf)    |
 * | mode     | selection: "auto", "downstream" or "lateral"       | auto    | 0..2        |
 *
 * The selection uses the parameters in force when the grains are passed in;
 * the window's A - B uses chi at gj_cone_close_window().
 *
 * Ownership: the handle is created and freed by the caller; the grain arrays
 * are borrowed for the duration of each call only.
 */
#ifndef GRANJET_CONE_H
#define GRANJET_CONE_H

#include <stddef.h>
#include "granjet/common.h"
#include "granjet/grains.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Opaque handle: parameters, the open window's sums, the closed windows. */
typedef struct gj_cone gj_cone;

/** The choices of parameter "mode" (passed as a double by gj_cone_set()).
 *  Values are part of the ABI: never renumbered, only appended. */
typedef enum gj_cone_mode {
    GJ_CONE_AUTO = 0,       /**< lateral when chi >= 2, downstream otherwise */
    GJ_CONE_DOWNSTREAM = 1, /**< the grains with y <= cut_y */
    GJ_CONE_LATERAL = 2     /**< the grains with abs(x - centre_x) >= cut_dx */
} gj_cone_mode;

/** Creates a handle with the defaults above and no windows. *out is NULL on failure. */
GJ_API gj_status gj_cone_create(gj_cone **out);
/** Frees the handle and its windows; NULL is a no-op. */
GJ_API void gj_cone_destroy(gj_cone *cone);

/** @name By-name parameters and errors (conventions in common.h)
 *  @{ */
/** The last error message ("handle is NULL" for a NULL handle). */
GJ_API const char *gj_cone_errmsg(const gj_cone *cone);
/** Sets a parameter by name (mode by index: #GJ_CONE_AUTO, #GJ_CONE_DOWNSTREAM, #GJ_CONE_LATERAL). */
GJ_API gj_status gj_cone_set(gj_cone *cone, const char *name, double value);
/** Reads a parameter by name (mode as its index). */
GJ_API gj_status gj_cone_get(const gj_cone *cone, const char *name, double *value);
/** Sets a parameter from text (mode by name: "auto", "downstream", "lateral"). */
GJ_API gj_status gj_cone_set_text(gj_cone *cone, const char *name, const char *text);
/** Writes a parameter as text into buf (size bytes, NUL included). */
GJ_API gj_status gj_cone_get_text(const gj_cone *cone, const char *name, char *buf, size_t size);
/** Number of parameters. */
GJ_API gj_status gj_cone_param_count(const gj_cone *cone, size_t *count);
/** Name of parameter index (GJ_ERR_RANGE past the last). */
GJ_API gj_status gj_cone_param_name(const gj_cone *cone, size_t index, const char **name);
/** Bounds of a parameter (for mode, the first and last index). */
GJ_API gj_status gj_cone_param_bounds(const gj_cone *cone, const char *name, double *lo, double *hi);
/** One-line description of a parameter (static string). */
GJ_API gj_status gj_cone_param_doc(const gj_cone *cone, const char *name, const char **doc);
/** Kind of parameter `name` (GJ_PARAM_KIND_*) and whether each bound is
 *  excluded (lo_open, hi_open may be NULL). */
GJ_API gj_status gj_cone_param_info(const gj_cone *cone, const char *name, int *kind, int *lo_open,
                                   int *hi_open);
/** Name of choice number `index` of choice parameter `name` (static string);
 *  #GJ_ERR_RANGE past the end, #GJ_ERR_STATE if `name` is not a choice. */
GJ_API gj_status gj_cone_param_choice(const gj_cone *cone, const char *name, size_t index,
                                     const char **choice);
/** @} */

/** @name Psi0 <-> A - B (the handle only records errors)
 *  @{ */
/**
 * Exact Psi0 = acos(1 - ab chi), computed as 2 asin(sqrt(ab chi / 2)) to
 * keep its relative precision for small ab chi. chi must be finite and > 0,
 * ab finite and ab * chi in [0, 2]; the result is in [0, pi].
 */
GJ_API gj_status gj_cone_psi0_from_ab(const gj_cone *cone, double ab, double chi, double *psi0);
/**
 * Small-chi form Psi0 = sqrt(2 ab chi). chi finite and > 0, ab finite,
 * ab * chi >= 0 (no upper bound: it is an asymptotic form).
 */
GJ_API gj_status gj_cone_psi0_from_ab_small(const gj_cone *cone, double ab, double chi,
                                            double *psi0);
/** Exact A - B = (1 - cos psi0) / chi = 2 sin^2(psi0 / 2) / chi; psi0 in [0, pi], chi finite > 0. */
GJ_API gj_status gj_cone_ab_from_psi0(const gj_cone *cone, double psi0, double chi, double *ab);
/** Small-chi form A - B = psi0^2 / (2 chi); psi0 in [0, pi], chi finite > 0. */
GJ_API gj_status gj_cone_ab_from_psi0_small(const gj_cone *cone, double psi0, double chi,
                                            double *ab);
/** @} */

/**
 * One-shot Psi0 of n grains (caller arrays of length n; m may be NULL for
 * equal masses) with the handle's selection; does not touch the windows.
 * selected (may be NULL) receives the number of grains that passed the cut.
 * Errors: GJ_ERR_SIZE for n = 0; GJ_ERR_INVALID for a NaN or infinite entry
 * (the message names the array and index) or a negative mass; GJ_ERR_STATE
 * if no grain passes the cut, if their total mass is 0 or their mean
 * velocity is 0 (no angle); GJ_ERR_NUMERIC if the sums overflow. Every entry
 * is checked, not only the selected.
 */
GJ_API gj_status gj_cone_estimate(const gj_cone *cone, size_t n, const double *x, const double *y,
                                  const double *vx, const double *vy, const double *m,
                                  double *psi0, size_t *selected);

/** @name Time windows
 *  @{ */
/**
 * Adds one frame, every grain of `grains` (frozen ones with their own mass
 * and zero velocity), to the open window's mass and momentum sums; the
 * grains are only read. A frame in which no grain passes the cut, or an
 * empty one, is not an error.
 */
GJ_API gj_status gj_cone_accumulate(gj_cone *cone, const gj_grains *grains);
/**
 * The same for n grains given as caller arrays (same arrays and checks as
 * gj_cone_estimate()). On error nothing is added.
 */
GJ_API gj_status gj_cone_accumulate_array(gj_cone *cone, size_t n, const double *x,
                                           const double *y, const double *vx, const double *vy,
                                           const double *m);
/** Number of grains accumulated in the open window so far. */
GJ_API gj_status gj_cone_open_count(const gj_cone *cone, size_t *selected);
/**
 * Closes the open window: stores its Psi0 and A - B (at the handle's chi)
 * and opens an empty one. GJ_ERR_STATE if the window holds no grain or no
 * angle (zero mass or mean velocity); GJ_ERR_NOMEM if the storage cannot
 * grow. On error the open window and the stored ones are unchanged.
 * Storage doubles when full (8 windows fit without allocating).
 */
GJ_API gj_status gj_cone_close_window(gj_cone *cone);
/** Number of closed windows. */
GJ_API gj_status gj_cone_window_count(const gj_cone *cone, size_t *count);
/** Psi0 and A - B of closed window i (GJ_ERR_RANGE if i >= count). Both outputs required. */
GJ_API gj_status gj_cone_window(const gj_cone *cone, size_t i, double *psi0, double *ab);
/**
 * Mean and sample standard deviation (divisor count - 1) of Psi0 and A - B
 * over the closed windows; needs at least 2 (GJ_ERR_STATE otherwise). All
 * four outputs are required.
 */
GJ_API gj_status gj_cone_result(const gj_cone *cone, double *psi0_mean, double *psi0_std,
                                 double *ab_mean, double *ab_std);
/** Drops the closed windows and empties the open one; parameters are kept. */
GJ_API gj_status gj_cone_reset(gj_cone *cone);
/** @} */

#ifdef __cplusplus
}
#endif

#endif

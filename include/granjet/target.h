/**
 * @file target.h
 * @brief The target the jet hits: a square (the paper's), a rectangle or a
 *        disc, placed anywhere; signed distance, normal and bounding box.
 *
 * Geometry only: what happens to a grain that touches the target is the
 * boundary rule's business. Lengths are in mean grain radii. The shapes are
 * axis-aligned (no rotation).
 *
 * **Signed distance.** For a point p, d(p) is the distance from p to the
 * target's surface, negative inside, 0 on the surface. The normal n(p) is the
 * unit outward normal of the surface at the point closest to p, so that
 * p - d(p) n(p) is that closest point and, wherever d is differentiable,
 * n = grad d. Precisely, for a square or rectangle of half-sides hx, hy with
 * local coordinates (u, v) = (x - cx, y - cy), qx = |u| - hx, qy = |v| - hy,
 * and su = +1 if u >= 0 else -1 (sv alike):
 * - outside beside a face (qx > 0 >= qy): d = qx, n = (su, 0) (and the
 *   same with the roles of x and y swapped);
 * - outside a corner (qx > 0 and qy > 0): d = sqrt(qx^2 + qy^2) and n is the
 *   direction from the corner to the point, (su qx, sv qy) / d;
 * - inside or on the surface (qx <= 0 and qy <= 0): d = max(qx, qy) and n is
 *   the normal of the nearest face: (su, 0) if qx >= qy, else (0, sv).
 *
 * Deterministic choices where the closest surface point is not unique (the
 * medial axis, where d has a kink): a point on a centre line (u = 0 or
 * v = 0, including -0.0) takes the + side, so the centre of a square gets
 * n = (1, 0) and that of a wide rectangle (0, 1); a point inside on a
 * diagonal (qx == qy) takes the x face; a corner point itself (qx = qy = 0)
 * is on the surface with the x face's normal. For a disc of radius R,
 * d = |p - c| - R and n = (p - c) / |p - c|, with n = (1, 0) at the centre.
 *
 * **Parameters** (by name, see common.h):
 * | name   | meaning                                                  | default | bounds       |
 * |--------|----------------------------------------------------------|---------|--------------|
 * | shape  | "square", "rectangle" or "disc" (indices 0, 1, 2)         | square  | 0..2         |
 * | cx, cy | centre                                                   | 0, 0    | (-inf, inf)  |
 * | width  | side of the square, width (x extent) of the rectangle     | 100     | (0, inf)     |
 * | height | height (y extent) of the rectangle; unused by the others  | 100     | (0, inf)     |
 * | radius | radius of the disc; unused by the others                  | 50      | (0, inf)     |
 *
 * The default is the paper's reference target: a square of side D_t = 100
 * (chi = D_t / D_j = 0.5 for the paper's jet of width D_j = 200) centred on
 * the jet axis at the origin. The other shapes default to the same extent
 * (a 100 x 100 rectangle, a disc of diameter 100), so switching the shape
 * alone keeps chi.
 *
 * **Errors.** Every function returns a ::gj_status and records a message
 * naming the offending value (gj_target_errmsg()). Query points must be
 * finite (#GJ_ERR_INVALID otherwise). A result that overflows (a point or a
 * target near the limits of double) gives #GJ_ERR_NUMERIC rather than an
 * infinite distance. On failure no output is written.
 *
 * **Ownership and threads.** The caller creates and destroys the handle;
 * caller arrays are borrowed for the duration of a call. One handle is used
 * by one thread at a time (the queries may record an error message).
 */
#ifndef GRANJET_TARGET_H
#define GRANJET_TARGET_H

#include <stddef.h>
#include "granjet/common.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Opaque handle: the target's shape and placement, and the last error. */
typedef struct gj_target gj_target;

/**
 * Indices of the "shape" parameter (gj_target_set(t, "shape", GJ_TARGET_DISC)
 * is the same as gj_target_set_text(t, "shape", "disc")). Part of the ABI:
 * never renumbered, only appended.
 */
typedef enum gj_target_shape {
    GJ_TARGET_SQUARE = 0,    /**< square of side "width" */
    GJ_TARGET_RECTANGLE = 1, /**< rectangle "width" x "height" */
    GJ_TARGET_DISC = 2       /**< disc of radius "radius" */
} gj_target_shape;

/**
 * Creates a handle with the defaults above (square of side 100 centred at
 * the origin). On success *out owns the handle (free it with
 * gj_target_destroy()); on failure *out is NULL.
 * @return #GJ_OK, #GJ_ERR_NULL if out is NULL, #GJ_ERR_NOMEM.
 */
GJ_API gj_status gj_target_create(gj_target **out);
/** Frees the handle; NULL is a no-op. */
GJ_API void gj_target_destroy(gj_target *t);

/** @name By-name parameters and errors (conventions in common.h)
 *  @{ */
/** The last error message recorded on t ("handle is NULL" for NULL). */
GJ_API const char *gj_target_errmsg(const gj_target *t);
/** Sets parameter `name` to `value` (shape by index, see ::gj_target_shape; unchanged on error). */
GJ_API gj_status gj_target_set(gj_target *t, const char *name, double value);
/** Reads parameter `name` into *value (shape as its index). */
GJ_API gj_status gj_target_get(const gj_target *t, const char *name, double *value);
/** Sets parameter `name` from text: a number, "inf", or for shape "square", "rectangle", "disc". */
GJ_API gj_status gj_target_set_text(gj_target *t, const char *name, const char *text);
/** Writes the text form of parameter `name` (shortest round-trip number or shape name) into buf. */
GJ_API gj_status gj_target_get_text(const gj_target *t, const char *name, char *buf, size_t size);
/** Number of parameters of the handle. */
GJ_API gj_status gj_target_param_count(const gj_target *t, size_t *count);
/** Name of parameter number `index` (static string); #GJ_ERR_RANGE past the end. */
GJ_API gj_status gj_target_param_name(const gj_target *t, size_t index, const char **name);
/** Lower and upper bound of parameter `name` (for shape, the first and last index). */
GJ_API gj_status gj_target_param_bounds(const gj_target *t, const char *name, double *lo, double *hi);
/** One-line description of parameter `name` (static string). */
GJ_API gj_status gj_target_param_doc(const gj_target *t, const char *name, const char **doc);
/** Kind of parameter `name` (GJ_PARAM_KIND_*) and whether each bound is
 *  excluded (lo_open, hi_open may be NULL). */
GJ_API gj_status gj_target_param_info(const gj_target *t, const char *name, int *kind, int *lo_open,
                                   int *hi_open);
/** Name of choice number `index` of choice parameter `name` (static string);
 *  #GJ_ERR_RANGE past the end, #GJ_ERR_STATE if `name` is not a choice. */
GJ_API gj_status gj_target_param_choice(const gj_target *t, const char *name, size_t index,
                                     const char **choice);
/** @} */

/**
 * Signed distance from (x, y) to the target's surface (negative inside) and
 * the unit outward normal of the closest surface point (rules and
 * tie-breaks above).
 * @param t        the handle
 * @param x, y     the point (finite)
 * @param distance receives the signed distance (required)
 * @param nx, ny   receive the normal; either may be NULL (not wanted)
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_INVALID for a NaN or infinite
 *         coordinate; #GJ_ERR_NUMERIC if the distance overflows.
 */
GJ_API gj_status gj_target_distance(const gj_target *t, double x, double y, double *distance,
                                    double *nx, double *ny);

/**
 * gj_target_distance() for n points: distance[i], nx[i], ny[i] for
 * (x[i], y[i]). Every point is checked first; on error no output is written.
 * @param t        the handle
 * @param n        number of points (0 is a no-op)
 * @param x, y     n coordinates each (required)
 * @param distance room for n values (required)
 * @param nx, ny   room for n values each, or NULL (not wanted)
 * @return as gj_target_distance(), the message naming the index; #GJ_ERR_SIZE
 *         if n doubles overflow size_t.
 */
GJ_API gj_status gj_target_distance_array(const gj_target *t, size_t n, const double *x,
                                          const double *y, double *distance, double *nx,
                                          double *ny);

/**
 * Axis-aligned bounding box of the target (for laying out a cell grid): a
 * point is inside or on the target only if xmin <= x <= xmax and
 * ymin <= y <= ymax, and the box touches the target on all four sides. All
 * four outputs are required.
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_NUMERIC if a bound overflows.
 */
GJ_API gj_status gj_target_bounds(const gj_target *t, double *xmin, double *ymin, double *xmax,
                                  double *ymax);

#ifdef __cplusplus
}
#endif

#endif

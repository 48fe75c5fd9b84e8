/**
 * @file boundary.h
 * @brief The rule at the target: what a grain touching it feels (doc/method.md).
 *
 * - "slip": the velocity component normal to the surface is reversed;
 *   nothing else changes (no friction, no loss);
 * - "stick": a grain that touches the target is frozen there, at its
 *   touching position; later grains meet it by the grain-grain rule, which
 *   builds the deadzone;
 * - "frictional": the continuum between them (beyond the paper): a wall
 *   with its own restitution eps_t and friction mu_t, resolved by the
 *   grain-grain rule with an immovable partner.
 *
 * A boundary is attached to a stepper together with a target
 * (gj_stepper_attach); it holds parameters only.
 *
 * Parameters (by name, see common.h):
 * | name  | meaning                                  | default | bounds   |
 * |-------|------------------------------------------|---------|----------|
 * | rule  | "slip", "stick" or "frictional"          | stick   | choice   |
 * | eps_t | restitution against the target (frictional) | 0.9  | [0, 1]   |
 * | mu_t  | friction against the target (frictional) | 0.5     | [0, inf] |
 * | xmin, xmax, ymin, ymax | the open domain: after each step, grains outside it are deleted and counted | +-inf | any |
 * | wall_xmin, wall_xmax, wall_ymin, wall_ymax | reflecting walls: a grain's rim stays inside | +-inf (none) | any |
 *
 * The domain's exits apply when the boundary is attached to a stepper (with
 * or without a target: gj_stepper_attach(s, NULL, b) gives exits only).
 *
 * Reflecting walls (axis-aligned lines, any subset) reflect a grain
 * specularly and elastically when its rim reaches them: the normal velocity
 * is reversed at the instant of touching within the step (the grain ends
 * where the continuous trajectory puts it), tangential velocity and spin
 * are kept. They apply to every grain, frozen ones excepted, and conserve
 * energy exactly; the wall impulses are not part of the "virial"
 * diagnostic (which is the grain-grain and target pressure). Grains pushed
 * into a wall by the overlap correction are put back on it. A wall must
 * lie at least one largest diameter inside the box of a periodic direction
 * to make sense; the stepper does not check this.
 */
#ifndef GRANJET_BOUNDARY_H
#define GRANJET_BOUNDARY_H

#include <stddef.h>
#include "granjet/common.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Opaque handle: the target rule's parameters and the last error. */
typedef struct gj_boundary gj_boundary;

/** Values of the "rule" parameter. Frozen. */
enum {
    GJ_RULE_SLIP = 0,      /**< normal velocity reversed, nothing else */
    GJ_RULE_STICK = 1,     /**< frozen on touching */
    GJ_RULE_FRICTIONAL = 2 /**< a wall with eps_t and mu_t */
};

/** Creates a boundary with the defaults above. *out is NULL on failure. */
GJ_API gj_status gj_boundary_create(gj_boundary **out);
/** Frees the boundary; NULL is a no-op. Detach it from steppers first. */
GJ_API void gj_boundary_destroy(gj_boundary *boundary);

/** @name By-name parameters and errors (conventions in common.h)
 *  @{ */
/** The last error message recorded on boundary ("handle is NULL" for NULL). */
GJ_API const char *gj_boundary_errmsg(const gj_boundary *boundary);
/** Sets parameter `name` to `value` (checked against its bounds; unchanged on error). */
GJ_API gj_status gj_boundary_set(gj_boundary *boundary, const char *name, double value);
/** Reads parameter `name` into *value. */
GJ_API gj_status gj_boundary_get(const gj_boundary *boundary, const char *name, double *value);
/** Sets parameter `name` from text: a number, "inf", or a choice name. */
GJ_API gj_status gj_boundary_set_text(gj_boundary *boundary, const char *name, const char *text);
/** Writes the text form of parameter `name` (shortest round-trip number or choice name) into buf. */
GJ_API gj_status gj_boundary_get_text(const gj_boundary *boundary, const char *name, char *buf,
                                      size_t size);
/** Number of parameters of the handle. */
GJ_API gj_status gj_boundary_param_count(const gj_boundary *boundary, size_t *count);
/** Name of parameter number `index` (static string); #GJ_ERR_RANGE past the end. */
GJ_API gj_status gj_boundary_param_name(const gj_boundary *boundary, size_t index, const char **name);
/** Lower and upper bound of parameter `name` (the header table says which ends are open). */
GJ_API gj_status gj_boundary_param_bounds(const gj_boundary *boundary, const char *name, double *lo,
                                          double *hi);
/** One-line description of parameter `name` (static string). */
GJ_API gj_status gj_boundary_param_doc(const gj_boundary *boundary, const char *name, const char **doc);
/** Kind of parameter `name` (GJ_PARAM_KIND_*) and whether each bound is
 *  excluded (lo_open, hi_open may be NULL). */
GJ_API gj_status gj_boundary_param_info(const gj_boundary *boundary, const char *name, int *kind,
                                        int *lo_open, int *hi_open);
/** Name of choice number `index` of choice parameter `name` (static string);
 *  #GJ_ERR_RANGE past the end, #GJ_ERR_STATE if `name` is not a choice. */
GJ_API gj_status gj_boundary_param_choice(const gj_boundary *boundary, const char *name, size_t index,
                                          const char **choice);
/** @} */

#ifdef __cplusplus
}
#endif

#endif

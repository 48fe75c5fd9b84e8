/**
 * @file stepper.h
 * @brief Collision stepping: one call advances a set of grains by one
 *        timestep of the paper's timestep-driven hard-sphere method.
 *
 * Each step: ballistic drift; the pairs that now overlap are the contacts;
 * for a new collision (a pair that did not overlap at the end of the
 * previous step) the touching instant is found by backtracking the straight
 * relative motion, and its normal is used; the collision impulses are solved
 * with the rule of doc/theory.md, section 2 (restitution applied once per collision,
 * Coulomb friction with sticking, spin); each grain of a new collision is
 * moved by its velocity change times the backtracked time, so that an
 * isolated pair ends exactly on its continuous-time trajectory; what overlap
 * remains is pushed out at the position level, which never changes a
 * velocity and so never adds kinetic energy. The method, its error sources
 * and what was verified: doc/method.md.
 *
 * A target and the rule at its surface (boundary.h: slip, stick, frictional)
 * attach with gj_stepper_attach(); without them the stepper steps periodic
 * and open boxes. The boundary also holds the domain's exits (outflow
 * deletion).
 *
 * Parameters (by name, see common.h):
 * | name      | meaning                                                    | default | bounds     |
 * |-----------|------------------------------------------------------------|---------|------------|
 * | dt        | timestep (time units: mean radius / speed unit)            | 0.01    | (0, inf)   |
 * | max_displacement | if > 0, each step's dt = min(dt, this x smallest radius / fastest speed) | 0 | [0, inf) |
 * | eps       | normal coefficient of restitution                          | 0.9     | [0, 1]     |
 * | mu        | Coulomb friction coefficient (inf: always stick)           | 0.5     | [0, inf]   |
 * | beta0     | tangential restitution of a sticking contact               | 0       | [-1, 1]    |
 * | box_x     | period in x (0: open)                                      | 0       | [0, inf)   |
 * | box_y     | period in y (0: open)                                      | 0       | [0, inf)   |
 * | sweeps    | maximum collision-solve sweeps per phase                   | 50      | [1, 1e6]   |
 * | tolerance | the solve stops when no impulse changes by more than this, relative | 1e-10 | [0, 1) |
 * | slop      | overlap left by the position correction, over the smaller radius | 5e-3 | [0, 1) |
 * | passes    | maximum position-correction passes                         | 20      | [0, 1e6]   |
 * | record_collisions | 1: record every new collision of the last advance call (off: no cost) | 0 | [0, 1] |
 * | warm_start | 1: lasting contacts start the solve from last step's impulses | 1 | [0, 1] |
 * | margin    | pairs closer than this gap (over the smallest radius) join the position correction | 0.3 | [0, 10] |
 * | skin      | extra gap (over the smallest radius) of a pair list kept across steps; 0: a cell search every step | 0 | [0, 10] |
 * | accelerate_after | correction passes after which a correction still above the slop is solved by an accelerated gradient over its active pairs (0: never) | 10 | [0, 1e6] |
 * | accelerate_steps | maximum gradient steps of that accelerated stage | 200 | [1, 1e6] |
 * | profile   | 1: time the parts of each step (the seconds_ diagnostics; results unchanged; off: no cost) | 0 | [0, 1] |
 *
 * The position correction moves no grain farther than half the margin
 * from where the step found its pairs, so it never pushes a grain into a
 * pair it does not watch, and the overlap a step reports at its end
 * ("max_overlap_end", over the watched pairs) is that of all pairs. The
 * moves it does not bound: a new collision's shift along its
 * continuous-time path (at most twice that collision's overlap), a grain
 * moved back to where it touched a stick target (along its own path), and
 * the clamp of a rim back inside a reflecting wall; a brute-force check
 * over all pairs of a violent impact backs the claim in
 * tests/unit/test_stepper.c. A push the bound stops is
 * left for another round from where the grains are (up to 4 rounds), which
 * needs a pair list (skin > 0) whose candidates still hold; otherwise the
 * rest waits for the next step. Long steps (large dt) push far: they need a
 * margin (and a skin) that grows with dt (doc/method.md, doc/performance.md).
 *
 * With skin > 0 the stepper keeps every pair closer than margin + skin from
 * one cell search and, while no grain has moved by half the skin since,
 * only filters that list (a Verlet list; the same pairs a search would find,
 * in the order of the list's search). Adding or removing grains, changing a
 * radius, the margin, the skin or the box makes the next step search again;
 * renumbering (gj_grains_sort_spatial()) does not. It pays where grains
 * move little per step and are rarely added or removed (doc/performance.md).
 *
 * Ownership: the stepper keeps no pointer to the grains between calls; it
 * owns its scratch (cell lists, contacts), which grows with the largest
 * system stepped and is never reallocated in a steady state. One stepper per
 * thread at a time. The contact memory (which pairs touched at the end of
 * the last step) refers to grain ids: step one set of grains per stepper,
 * or call gj_stepper_reset() when switching.
 */
#ifndef GRANJET_STEPPER_H
#define GRANJET_STEPPER_H

#include <stddef.h>
#include <stdint.h>
#include "granjet/common.h"
#include "granjet/boundary.h"
#include "granjet/grains.h"
#include "granjet/target.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Opaque handle: step parameters, scratch, contact memory, diagnostics. */
typedef struct gj_stepper gj_stepper;

/** Creates a stepper with the defaults above. *out is NULL on failure. */
GJ_API gj_status gj_stepper_create(gj_stepper **out);
/** Frees the stepper and its scratch; NULL is a no-op. */
GJ_API void gj_stepper_destroy(gj_stepper *stepper);

/** @name By-name parameters and errors (conventions in common.h)
 *  @{ */
/** The last error message recorded on stepper ("handle is NULL" for NULL). */
GJ_API const char *gj_stepper_errmsg(const gj_stepper *stepper);
/** Sets parameter `name` to `value` (checked against its bounds; unchanged on error). */
GJ_API gj_status gj_stepper_set(gj_stepper *stepper, const char *name, double value);
/** Reads parameter `name` into *value. */
GJ_API gj_status gj_stepper_get(const gj_stepper *stepper, const char *name, double *value);
/** Sets parameter `name` from text: a number, "inf", or a choice name. */
GJ_API gj_status gj_stepper_set_text(gj_stepper *stepper, const char *name, const char *text);
/** Writes the text form of parameter `name` (shortest round-trip number or choice name) into buf. */
GJ_API gj_status gj_stepper_get_text(const gj_stepper *stepper, const char *name, char *buf,
                                     size_t size);
/** Number of parameters of the handle. */
GJ_API gj_status gj_stepper_param_count(const gj_stepper *stepper, size_t *count);
/** Name of parameter number `index` (static string); #GJ_ERR_RANGE past the end. */
GJ_API gj_status gj_stepper_param_name(const gj_stepper *stepper, size_t index, const char **name);
/** Lower and upper bound of parameter `name` (the header table says which ends are open). */
GJ_API gj_status gj_stepper_param_bounds(const gj_stepper *stepper, const char *name, double *lo,
                                         double *hi);
/** One-line description of parameter `name` (static string). */
GJ_API gj_status gj_stepper_param_doc(const gj_stepper *stepper, const char *name, const char **doc);
/** Kind of parameter `name` (GJ_PARAM_KIND_*) and whether each bound is
 *  excluded (lo_open, hi_open may be NULL). */
GJ_API gj_status gj_stepper_param_info(const gj_stepper *stepper, const char *name, int *kind,
                                       int *lo_open, int *hi_open);
/** Name of choice number `index` of choice parameter `name` (static string);
 *  #GJ_ERR_RANGE past the end, #GJ_ERR_STATE if `name` is not a choice. */
GJ_API gj_status gj_stepper_param_choice(const gj_stepper *stepper, const char *name, size_t index,
                                         const char **choice);
/** @} */

/**
 * Advances the grains by `steps` timesteps of length dt, or shorter under
 * max_displacement (steps >= 1). In a
 * periodic direction positions are wrapped into [0, period) first; the
 * period must be at least 3 times the largest diameter (GJ_ERR_INVALID).
 * GJ_ERR_NOMEM (scratch growth) stops at the failing step, which leaves no
 * trace: the grains and the stepper (contact memory, diagnostics, time,
 * counters) are as after the last completed step, bit for bit, and the
 * message says which step failed. Calling again continues the run exactly
 * as if nothing had failed. (If the first step fails, the collision record
 * of the previous call is kept too.)
 */
GJ_API gj_status gj_stepper_advance(gj_stepper *stepper, gj_grains *grains, uint64_t steps);

/**
 * A progress callback of gj_stepper_run(): `done` steps of `total` are
 * complete. Return 0 to go on, nonzero to stop there.
 */
typedef int (*gj_progress_fn)(void *user, uint64_t done, uint64_t total);

/**
 * gj_stepper_advance() with a progress callback, for long runs that a
 * caller (a GUI, Python's Ctrl-C) must be able to watch and stop.
 * `progress` (NULL: none) is called after every `every` steps and after
 * the last step, always between steps, when the grains and the stepper
 * are a complete, valid state; a nonzero return stops the run there.
 * Stopping is not an error: the call returns #GJ_OK with *done < steps.
 * The steps done are the same bits as the same number of steps without a
 * callback. The callback must not destroy the stepper or the grains; it may
 * read them (diagnostics, fields).
 * @param stepper  the stepper
 * @param grains   the grains it advances (borrowed for the call)
 * @param steps    timesteps to take (>= 1)
 * @param every    >= 1 when `progress` is given (ignored otherwise)
 * @param progress the callback, or NULL
 * @param user     passed to `progress` as is
 * @param done     steps completed in this call (NULL: not wanted); set on
 *                 every return, also on errors
 * @return as gj_stepper_advance(); #GJ_ERR_SIZE for every = 0 with a
 *         callback.
 */
GJ_API gj_status gj_stepper_run(gj_stepper *stepper, gj_grains *grains, uint64_t steps,
                                uint64_t every, gj_progress_fn progress, void *user,
                                uint64_t *done);

/**
 * A diagnostic of the last step, by name: "contacts" (overlapping pairs
 * after the drift), "collisions" (new collisions that were approaching),
 * "max_overlap" and "mean_overlap" (after the drift, over the smaller
 * radius), "max_overlap_end" (the largest overlap the position correction
 * left at the pairs it watched and at the target, which is that of all
 * pairs (above): what the step hands back), "passes" and "rounds" (the correction's passes, over all its
 * rounds), "accelerated_rows" and "accelerated_steps" (the size of its
 * accelerated stage and its gradient steps; 0 when it did not run),
 * "residual" (largest approach speed left by the solve), "virial"
 * (sum of contact distance x normal impulse: PA = N T + virial / (2 dt) per
 * step), "frozen" (grains frozen on the target in the last step, stick rule),
 * "deleted" (grains that left the domain in the last step) and "deleted_total",
 * "sweeps" (solve sweeps), "dissipated" (kinetic energy, translational
 * plus rotational, lost in the step's collisions), "cold_restarts" (1 when the
 * warm-started solve would have added kinetic energy and the step was solved
 * again from cold, which cannot: doc/method.md), "list_built" (1 when the last
 * step searched the cells for its pairs, 0 when it filtered the kept list),
 * "dt" (the last step's length), and
 * cumulative "time" and "steps" since creation or reset.
 * With "profile" on, "seconds_<part>" is the wall time spent in each part
 * of the steps since creation, reset or load (doc/method.md's steps):
 * "seconds_drift" (1), "seconds_pairs" (2: cell search or pair list),
 * "seconds_room" (growth of scratch), "seconds_adopt" (the pairs' slots,
 * the contact memory and the solve's copy follow the grains),
 * "seconds_contacts" (3, 4),
 * "seconds_active" (the active sets), "seconds_solve" (5),
 * "seconds_shifts" (6), "seconds_correction" (7), "seconds_memory" (8),
 * and "seconds_step" their sum; all 0 with it off.
 */
GJ_API gj_status gj_stepper_diagnostic(const gj_stepper *stepper, const char *name, double *value);

/**
 * Attaches a target and the boundary rule at its surface (both borrowed:
 * they must outlive the stepper or be detached first, and their parameters
 * are read at each gj_stepper_advance). A target without a boundary is
 * GJ_ERR_NULL; a boundary without a target gives the domain's exits only;
 * both NULL detach. After each step, grains outside the boundary's domain
 * are deleted (diagnostics "deleted" and "deleted_total"). Slip: the normal velocity is reversed;
 * stick: a grain touching the target is moved back to where it touched and
 * frozen (diagnostic "frozen"); frictional: a wall with eps_t and mu_t.
 */
GJ_API gj_status gj_stepper_attach(gj_stepper *stepper, const gj_target *target, const gj_boundary *boundary);

/** Number of collisions recorded by the last gj_stepper_advance call (0
 *  unless "record_collisions" is 1). */
GJ_API gj_status gj_stepper_collision_count(const gj_stepper *stepper, size_t *count);

/**
 * Copies the record of the last gj_stepper_advance call into caller arrays
 * of n >= gj_stepper_collision_count entries (any may be NULL): the two
 * grains' ids (id_b = UINT64_MAX for the target), the collision parameter b
 * at contact (offset of the centres perpendicular to their relative
 * velocity, over r_i + r_j; the quantity of pb.h, measured in the flow) and
 * the normal and tangential impulses.
 */
GJ_API gj_status gj_stepper_collisions(const gj_stepper *stepper, size_t n, uint64_t *id_a,
                                       uint64_t *id_b, double *b, double *pn, double *pt);

/** Forgets the contact memory and the cumulative time and step count. */
GJ_API gj_status gj_stepper_reset(gj_stepper *stepper);

#ifdef __cplusplus
}
#endif

#endif

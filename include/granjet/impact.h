/**
 * @file impact.h
 * @brief The granular jet impact experiment as one handle: the scene from
 *        (D_j, chi, ...), the run to a steady state decided from the data,
 *        the measurement windows, the results by name and in files, and
 *        checkpoints of the whole experiment.
 *
 * @code
 * gj_impact *imp;
 * gj_impact_create(&imp);
 * gj_impact_set(imp, "dj", 20);                  // jet width in grain diameters
 * gj_impact_set_text(imp, "rule", "stick");
 * if (gj_impact_run(imp, NULL, NULL) != GJ_OK)   // to the end
 *     fprintf(stderr, "%s\n", gj_impact_errmsg(imp));
 * double psi, sd;
 * gj_impact_result(imp, "psi0_deg_mean", &psi);
 * gj_impact_result(imp, "psi0_deg_std", &sd);
 * gj_impact_write_results(imp, "out");           // results.json and the CSVs
 * gj_impact_destroy(imp);
 * @endcode
 *
 * **The scene** (doc/jet.md has the figures). Lengths in mean grain radii
 * (a grain diameter is 2). A jet of width D_j = 2 dj leaves a nozzle and
 * hits a target of width chi D_j centred at the origin, its upstream face at
 * y = top (half the target's height). The nozzle's exit is `upstream` D_j
 * above the face and the nozzle is `nozzle` D_j long (gj_jet's "nozzle":
 * grains in it fly at (0, -u0) exactly, so the jet leaves it undisturbed).
 * The domain's exits delete the grains that leave: 0.25 D_j above the
 * nozzle's top, and far enough downstream and sideways for the cone's
 * measurement (`cut` D_j past the target, then a band of max(D_j / 2, 20)
 * radii). For chi >= 2 the outflow stays beside the target and the cone
 * takes the grains `cut` D_j beside its edges instead (lateral mode). The
 * run starts with the jet's front just above the target. The time-averaged
 * fields are taken on cells of one grain diameter around the target, C(r)
 * in the upper part of the free jet (bins of 0.1 radii), and the collision
 * parameters b of the grain-grain collisions the stepper resolves in the
 * measured frames.
 *
 * **The protocol.** The run is cut into probe windows of the measurement
 * window's length, each split into 4 quarters with a Psi0 each. The flow is
 * steady at the end of probe window k when (1) every quarter of windows k-1
 * and k had grains past the cut, (2) |Psi0_k - Psi0_k-1| <=
 * 2 sqrt(se_k^2 + se_k-1^2), se being the standard error of a window's Psi0
 * from its quarters, and (3) the mean number of grains in the domain
 * changed by at most 2 %. Then `windows` windows of `window` D_j/U0 each
 * give Psi0 and A - B = (1 - cos Psi0) / chi as mean +- sample standard
 * deviation; the fields, C(r) and the b histogram are accumulated over the
 * same windows, on frames `frame_every` steps apart. If no steady state is
 * found within `max_time` D_j/U0 (checked at the end of each probe window)
 * the run ends without one.
 *
 * **Parameters** (by name, see common.h; all frozen once the run has
 * started: a change is #GJ_ERR_STATE). Lengths in D_j are multiples of the
 * jet width; times in D_j/U0 are multiples of the time the jet takes to
 * travel D_j.
 * | name        | meaning                                                          | default | bounds        |
 * |-------------|------------------------------------------------------------------|---------|---------------|
 * | dj          | jet width D_j in grain diameters                                 | 40      | [8, 1e5]      |
 * | chi         | target width / jet width                                         | 0.5     | (0, 10]       |
 * | target      | #GJ_TARGET_SQUARE, _RECTANGLE or _DISC (width or diameter chi D_j) | square | choice     |
 * | aspect      | rectangle height / width (rectangle only)                        | 0.25    | (0, 100]      |
 * | rule        | #GJ_RULE_SLIP, _STICK or _FRICTIONAL (gj_boundary's rule)         | stick   | choice        |
 * | eps_t, mu_t | restitution and friction of a frictional target (frictional only)| 0.9, 0.5| [0, 1], [0, inf] |
 * | mu          | grain friction (inf: always stick)                               | 0.5     | [0, inf]      |
 * | eps         | grain restitution                                                | 0.9     | [0, 1]        |
 * | beta0       | tangential restitution of sticking contacts                      | 0       | [-1, 1]       |
 * | p           | polydispersity: radii uniform on [1 - p/2, 1 + p/2]              | 0.4     | [0, 1.9]      |
 * | phi         | packing fraction of the jet                                      | 0.82    | (0, 0.9)      |
 * | u0          | jet speed U0                                                     | 1       | (0, 1e6]      |
 * | seed        | seed of the jet (integer)                                        | 1       | [0, 2^53 - 1] |
 * | threads     | threads of the stepper (the engine is single-threaded: 1)        | 1       | [1, 1]        |
 * | upstream    | free jet from the nozzle's exit to the target's face, in D_j     | 2.5     | (0, 100]      |
 * | nozzle      | nozzle length in D_j                                             | 0.25    | (0, 100]      |
 * | dt          | timestep (0: 0.04 / u0)                                          | 0       | [0, 1e3]      |
 * | sweeps      | collision-solve sweeps per phase                                 | 10      | [1, 1e6]      |
 * | tolerance   | relative impulse change that ends the solve                      | 1e-3    | [0, 1]        |
 * | passes      | position-correction passes                                       | 20      | [0, 1e6]      |
 * | cut         | the cone takes grains at least cut D_j past the target           | 1       | (0, 100]      |
 * | windows     | measurement windows                                              | 4       | [2, 1000]     |
 * | window      | length of each window in D_j/U0                                  | 0.5     | (0, 1e4]      |
 * | frame_every | steps between measured frames (0: 0.5 radii of jet travel)       | 0       | [0, 1e9]      |
 * | max_time    | give up if not steady after max_time D_j/U0                      | 30      | (0, 1e6]      |
 *
 * Checked when the run starts (#GJ_ERR_INVALID, nothing run): eps_t and
 * mu_t other than their defaults need rule frictional, aspect other than its
 * default needs target rectangle (a value that would do nothing is a
 * mistake worth saying), a derived frame_every over 1e9, and a window
 * shorter than 4 frames.
 *
 * **Running** follows GSL's INITIALIZE / ITERATE / TEST: gj_impact_start()
 * checks the parameters and sets the scene up (gj_impact_advance() and
 * gj_impact_run() call it when needed); gj_impact_advance() takes at most a
 * given number of steps and says whether the run is finished (steady and
 * measured, or given up); gj_impact_run() goes to the end. A failure inside
 * a step (a library error, e.g. out of memory) leaves the experiment
 * failed: later calls that would run it return #GJ_ERR_STATE with the first
 * failure's message; its results so far and a checkpoint taken before stay
 * usable.
 *
 * **Results** by name, gj_impact_result(); the files of
 * gj_impact_write_results() and the JSON of gj_impact_results_json() hold
 * them all (doc/output.md). Available at any time: "steps", "time",
 * "grains_in_domain", "grains_injected", "grains_deleted", "grains_frozen",
 * "bookkeeping_exact" (0 or 1: injected = in domain + deleted at every
 * frame), "collisions", "max_overlap_end" (the largest overlap, over the
 * smaller radius, any step left at its end), "max_overlap_end_measured"
 * (the same over the measurement windows), "started", "steady_reached",
 * "finished" (0 or 1), "windows_done", "probes", "transit_time" (D_j / U0),
 * "window_time", "dt" and "frame_every" (as used), the scene in radii
 * ("jet_width", "target_width", "target_height", "target_top_y",
 * "y_inject", "y_exit", the deletion box "xmin", "xmax", "ymin", "ymax",
 * the cone's "cone_mode_lateral", "cut_y", "cut_dx", the field grid
 * "field_x_min", "field_x_max", "field_y_min", "field_y_max", "field_nx",
 * "field_ny"), "ideal_fluid_psi0_deg" and "ideal_fluid_a" (the 2D Euler
 * solution at chi), "paper_psi0_deg" (Psi0 of A - B = 0.35 at chi; NaN
 * where 0.35 chi > 2), "bhist_collisions" and "bhist_lambda" (the b
 * histogram's count and the lambda of phi it is compared at). Once steady:
 * "steady_time". Once finished with a steady state (#GJ_ERR_STATE before,
 * the message says why): "psi0_deg_mean", "psi0_deg_std", "a_minus_b_mean",
 * "a_minus_b_std", "deadzone_height" (radii above the face),
 * "corr_decay_length" and "corr_decay_length_err" (radii; #GJ_ERR_NUMERIC
 * with *value NaN when the fit fails), "bhist_chi2", "bhist_dof",
 * "bhist_p_value" (against the mean-field P(b); #GJ_ERR_NUMERIC when no
 * collision was recorded).
 *
 * **The handles it owns** are lent through gj_impact_grains(),
 * gj_impact_jet(), ... for reading during and after the run: their queries,
 * diagnostics and the VTK writers (gj_vtk_write_grains()) are safe between
 * calls on the experiment. Changing them would run another experiment than
 * the one the parameters describe: each gj_impact_advance(),
 * gj_impact_run() and checkpoint save checks every
 * parameter of every owned handle against the experiment's and refuses to
 * go on (#GJ_ERR_STATE, naming the first that differs). Other changes
 * (grains added or removed, a reset) are not detected: do not make them.
 * They live as long as the experiment; a checkpoint load keeps the same
 * pointers (their contents are replaced).
 *
 * **Checkpoints.** gj_checkpoint_add_impact() registers the experiment
 * with a gj_checkpoint: one section holds its parameters, the loop's state
 * and every owned handle, so that a load into a new experiment (another
 * process, say) continues to the same bits as the run without interruption
 * (tests/unit/test_impact.c). A load checks that every handle agrees with the
 * experiment's parameters and refuses the file otherwise. A save may be made
 * from inside gj_impact_run()'s progress callback (the experiment is then
 * between two steps); a load into the running experiment may not (the run
 * stops with #GJ_ERR_STATE if it finds it replaced).
 *
 * **Determinism.** The same parameters give the same bits, whatever the
 * number and size of the advance calls and checkpoints in between.
 *
 * **Ownership and threads.** The caller creates and destroys the handle;
 * the experiment owns its handles (never destroy them). One handle is used
 * by one thread at a time.
 */
#ifndef GRANJET_IMPACT_H
#define GRANJET_IMPACT_H

#include <stddef.h>
#include <stdint.h>
#include "granjet/common.h"
#include "granjet/bhist.h"
#include "granjet/boundary.h"
#include "granjet/checkpoint.h"
#include "granjet/cone.h"
#include "granjet/corr.h"
#include "granjet/field.h"
#include "granjet/grains.h"
#include "granjet/jet.h"
#include "granjet/stepper.h"
#include "granjet/target.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Opaque handle: the parameters, the owned handles and the run's state. */
typedef struct gj_impact gj_impact;

/**
 * Creates an experiment with the default parameters, not started.
 * @param[out] out receives the handle (freed with gj_impact_destroy());
 *                 NULL on failure.
 * @return #GJ_OK, #GJ_ERR_NULL, #GJ_ERR_NOMEM.
 */
GJ_API gj_status gj_impact_create(gj_impact **out);
/** Frees the experiment and every handle it owns; NULL is a no-op. */
GJ_API void gj_impact_destroy(gj_impact *imp);

/** @name By-name parameters and errors (conventions in common.h)
 *  @{ */
/** The last error message ("handle is NULL" for a NULL handle). */
GJ_API const char *gj_impact_errmsg(const gj_impact *imp);
/** Sets a parameter by name; #GJ_ERR_STATE for a change once started. */
GJ_API gj_status gj_impact_set(gj_impact *imp, const char *name, double value);
/** Reads a parameter by name (a choice as its index). */
GJ_API gj_status gj_impact_get(const gj_impact *imp, const char *name, double *value);
/** Sets a parameter from text (choices by name); the same rule as gj_impact_set(). */
GJ_API gj_status gj_impact_set_text(gj_impact *imp, const char *name, const char *text);
/** Writes a parameter as text into buf (size bytes, NUL included). */
GJ_API gj_status gj_impact_get_text(const gj_impact *imp, const char *name, char *buf, size_t size);
/** Number of parameters. */
GJ_API gj_status gj_impact_param_count(const gj_impact *imp, size_t *count);
/** Name of parameter index (#GJ_ERR_RANGE past the last). */
GJ_API gj_status gj_impact_param_name(const gj_impact *imp, size_t index, const char **name);
/** Bounds of a parameter (for a choice, the first and last index). */
GJ_API gj_status gj_impact_param_bounds(const gj_impact *imp, const char *name, double *lo,
                                        double *hi);
/** One-line description of a parameter (static string). */
GJ_API gj_status gj_impact_param_doc(const gj_impact *imp, const char *name, const char **doc);
/** Kind of parameter `name` (GJ_PARAM_KIND_*) and whether each bound is
 *  excluded (lo_open, hi_open may be NULL). */
GJ_API gj_status gj_impact_param_info(const gj_impact *imp, const char *name, int *kind,
                                      int *lo_open, int *hi_open);
/** Name of choice number `index` of choice parameter `name` ("target", "rule"). */
GJ_API gj_status gj_impact_param_choice(const gj_impact *imp, const char *name, size_t index,
                                        const char **choice);
/** @} */

/** @name Running
 *  @{ */
/**
 * Checks the parameters together and sets the scene up: the owned handles
 * configured, the jet filled down to the target. Nothing if started already.
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_INVALID for parameters that do not
 *         go together (the message names them; nothing is changed, the
 *         parameters can be corrected); #GJ_ERR_STATE if the experiment has
 *         failed; #GJ_ERR_NOMEM and the jet's errors (then failed).
 */
GJ_API gj_status gj_impact_start(gj_impact *imp);
/**
 * Runs at most `steps` steps (starting the run if needed) and stops early
 * when the run is finished.
 * @param imp   the experiment
 * @param steps at most this many steps (0: only start)
 * @param done  receives 1 if the run is finished (steady and measured, or
 *              no steady state before max_time), else 0 (NULL: not wanted)
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_STATE if the run was finished
 *         already, if the experiment has failed, or if an owned handle no
 *         longer agrees with the experiment (see above); as
 *         gj_impact_start(); any error of a step (the experiment is then
 *         failed).
 */
GJ_API gj_status gj_impact_advance(gj_impact *imp, uint64_t steps, int *done);
/**
 * Runs to the end. `progress` (NULL: none) is called after every step with
 * the steps done and an estimate of the steps the whole run takes (which
 * grows while the flow settles; done <= total); a nonzero return stops the
 * run there, between two steps (not an error: gj_impact_advance() or
 * gj_impact_run() go on from there). The callback may read the experiment
 * and its handles (results, diagnostics, VTK) and save a checkpoint; it
 * must not change or destroy them, nor load a checkpoint into them.
 * @return as gj_impact_advance().
 */
GJ_API gj_status gj_impact_run(gj_impact *imp, gj_progress_fn progress, void *user);
/** @} */

/** @name Results
 *  @{ */
/**
 * A result by name into *value (the list above); *value is NaN on failure.
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_UNKNOWN_PARAM for another name (the
 *         message lists them); #GJ_ERR_STATE for a result not available yet
 *         (the message says what it waits for); #GJ_ERR_NUMERIC for a fit
 *         that failed.
 */
GJ_API gj_status gj_impact_result(const gj_impact *imp, const char *name, double *value);
/**
 * The content of results.json (doc/output.md) as JSON text: copies at most
 * `size` bytes, NUL included, into buf and the full length (without the
 * NUL) into *length. Call with size 0 (buf may be NULL) to learn the length.
 * "parameters"."out" is null (gj_impact_write_results() writes its
 * directory there); "timing" is this process's.
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_SIZE if size is not larger than
 *         *length (nothing is copied); #GJ_ERR_NOMEM.
 */
GJ_API gj_status gj_impact_results_json(const gj_impact *imp, char *buf, size_t size, size_t *length);
/**
 * Writes results.json and the CSV files of doc/output.md into the existing
 * directory `dir`, each atomically (the previous file or the complete new
 * one, never a truncated file), results.json last. Before the run has a
 * steady state only results.json, cone_windows.csv and steady.csv are
 * written. Stray temporaries of the library's writers that a killed
 * process left in `dir` are removed first.
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_INVALID for an empty path;
 *         #GJ_ERR_STATE before the run has started; #GJ_ERR_IO (the message
 *         names the file and the system's reason); #GJ_ERR_NOMEM.
 */
GJ_API gj_status gj_impact_write_results(const gj_impact *imp, const char *dir);
/** @} */

/** @name The handles it owns (borrowed: valid as long as the experiment)
 * Each returns #GJ_OK, or #GJ_ERR_NULL for a NULL argument.
 *  @{ */
/** The grains in the domain. */
GJ_API gj_status gj_impact_grains(gj_impact *imp, gj_grains **grains);
/** The jet source (with its nozzle). */
GJ_API gj_status gj_impact_jet(gj_impact *imp, gj_jet **jet);
/** The target. */
GJ_API gj_status gj_impact_target(gj_impact *imp, gj_target **target);
/** The boundary rules (the target's rule, the domain's exits). */
GJ_API gj_status gj_impact_boundary(gj_impact *imp, gj_boundary **boundary);
/** The stepper. */
GJ_API gj_status gj_impact_stepper(gj_impact *imp, gj_stepper **stepper);
/** The cone estimator of the measurement windows. */
GJ_API gj_status gj_impact_cone(gj_impact *imp, gj_cone **cone);
/** The time-averaged fields around the target. */
GJ_API gj_status gj_impact_field(gj_impact *imp, gj_field **field);
/** The pair correlation of the incoming jet. */
GJ_API gj_status gj_impact_corr(gj_impact *imp, gj_corr **corr);
/** The histogram of resolved collision parameters. */
GJ_API gj_status gj_impact_bhist(gj_impact *imp, gj_bhist **bhist);
/** @} */

/**
 * Registers the experiment with a checkpoint (checkpoint.h): its section
 * holds the parameters, the run's state and every owned handle (do not
 * register those separately).
 * @return as the gj_checkpoint_add_* functions.
 */
GJ_API gj_status gj_checkpoint_add_impact(gj_checkpoint *ck, gj_impact *imp, const char *name);

#ifdef __cplusplus
}
#endif

#endif

/**
 * @file jet.h
 * @brief The jet source: continuous inflow of a dense, overlap-free random
 *        jet of discs (doc/jet-source.md), leaving a nozzle.
 *
 * The jet has width D_j ("width"), moves at (0, -u0) and has packing
 * fraction phi; radii are uniform on [1 - p/2, 1 + p/2] (mean 1, so lengths
 * are in mean radii). Its grains are made ahead of time in blocks of
 * length L_b ("block_length") along the jet and enter a grains handle when
 * free flight brings them below y = y_inject.
 *
 * **Protocol** (doc/jet-source.md has the details and the measured
 * figures). The column is made block by block, in the jet's own frame
 * (every grain flies with the same velocity, so only relative positions
 * matter): fresh grains are inserted at random centres above the column's
 * top and relaxed at full size (the overlap energy minimised) until no
 * overlap exceeds relax_tol, the paper's random insertion relaxed in
 * flight; a block that jams is drawn again from the stream (three times
 * its fresh grains, four times with its movable top too), then packed with
 * fewer grains. Each block re-packs the top 8 (1 + p/2) of the column (still
 * movable: not final) together with the fresh grains, over a fixed layer
 * 4 (1 + p/2) deep below it; grains below the re-packed top are final and
 * never move again. The column up to each block's end holds grain area
 * phi D_j times its length, less what such looser packings left out
 * ("area_dropped"), to within half a grain. The box is periodic
 * across the jet with period D_j, then cut open: grain centres lie in
 * [centre_x - D_j/2, centre_x + D_j/2), discs stick out by up to a radius
 * (rough free sides), and the density of centres is uniform right up to
 * the edges, so the mass flux is that of phi D_j u0. No two blocks are
 * copies: one random stream runs through them all.
 *
 * **Time.** The handle keeps a clock t (0 at creation or reset). A grain
 * that is s behind the jet's front enters at time s / u0 at
 * y = y_inject - (u0 t - s): where free flight from time 0 puts it. Grains
 * already in the domain that flew undisturbed are therefore exactly where
 * the new grains expect them, and the seam stays overlap-free. Call
 * gj_jet_feed() once after each gj_stepper_advance() with the time that
 * step covered (the stepper's "dt" diagnostic). Grains enter with velocity
 * (0, -u0) and spin 0: no random velocity is added.
 *
 * **The nozzle.** A dense jet carries the deceleration at a target far
 * upstream through its near-contacts (about 1 % of u0 still 2.5 widths up,
 * doc/jet.md), and the entrance check below refuses grains onto a disturbed
 * entrance. So the jet leaves a nozzle, the `nozzle` widths below y_inject:
 * at every feed, each grain the jet injected whose free flight is still in
 * the nozzle is put back on it (position, velocity (0, -u0), spin 0) before
 * the entrance check. The documented loop (advance, feed) then works with a
 * target attached; nozzle = 0 turns it off. The grains it moves are found
 * by their ids (a grain removed meanwhile is skipped; a frozen one is left
 * alone).
 *
 * **Parameters** (by name, see common.h; lengths in mean radii). All are
 * frozen once the jet has started (a block made or the clock moved):
 * changing one is #GJ_ERR_STATE until gj_jet_reset().
 * | name         | meaning                                                     | default | bounds        |
 * |--------------|-------------------------------------------------------------|---------|---------------|
 * | width        | D_j (200: 100 diameters, the paper's developed jet)         | 200     | [16, inf)     |
 * | u0           | jet speed U0                                                | 1       | (0, inf)      |
 * | phi          | packing fraction                                            | 0.82    | (0, 0.9)      |
 * | p            | polydispersity: radii uniform on [1 - p/2, 1 + p/2]         | 0.4     | [0, 1.9]      |
 * | seed         | seed of the random stream (integer)                         | 1       | [0, 2^53 - 1] |
 * | centre_x     | x of the jet axis                                           | 0       | (-inf, inf)   |
 * | y_inject     | y where grains enter (the upstream end of the domain)       | 400     | (-inf, inf)   |
 * | block_length | L_b, length of each block packed at once                    | 40      | [24, inf)     |
 * | relax_tol    | largest overlap the packing leaves, over the smaller radius | 1e-3    | [1e-9, 0.01]  |
 * | nozzle       | nozzle length below y_inject, in jet widths (0: none)       | 0.25    | [0, 100]      |
 *
 * The lower bounds of width and block_length keep the packing's periodic
 * box at least three contact cells wide at p = 1.9. A block holds about
 * phi D_j L_b / (pi (1 + p^2/12)) grains (412 at D_j = 40, L_b = 40, the
 * defaults otherwise); at most 5e7 are allowed (#GJ_ERR_SIZE).
 *
 * **Determinism.** The random stream lives in the handle (MT19937, seeded
 * from "seed"). The same parameters and the same sequence of dt give the
 * same grains, bit for bit. A failed call leaves the handle as it was (the
 * stream is rewound), so a retry after an out-of-memory makes the same jet.
 *
 * **Memory.** gj_jet_feed() allocates when it makes a block (every
 * L_b / (u0 dt) steps) and when its scratch grows; the steady state then
 * reuses it. The grains handle grows as gj_grains_add() says (reserve it).
 *
 * **Errors.** Every function returns a ::gj_status and records a message
 * naming the offending value (gj_jet_errmsg()).
 *
 * **Ownership and threads.** The caller creates and destroys the handle;
 * the grains handle is borrowed for the duration of each call only. One
 * handle is used by one thread at a time; distinct handles are independent.
 */
#ifndef GRANJET_JET_H
#define GRANJET_JET_H

#include <stddef.h>
#include <stdint.h>
#include "granjet/common.h"
#include "granjet/grains.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Opaque handle: parameters, the random stream, the grains made and not
 *  yet injected, the clock. */
typedef struct gj_jet gj_jet;

/**
 * Creates a handle with the defaults above, clock 0 and nothing made.
 * @param[out] out receives the handle (owned by the caller, freed with
 *                 gj_jet_destroy()); NULL on failure.
 * @return #GJ_OK, #GJ_ERR_NULL if out is NULL, #GJ_ERR_NOMEM.
 */
GJ_API gj_status gj_jet_create(gj_jet **out);
/** Frees the handle and everything it made; NULL is a no-op. */
GJ_API void gj_jet_destroy(gj_jet *jet);
/**
 * Back to the state of creation with the current parameters: clock 0,
 * nothing made or injected, the stream to be seeded again from "seed"
 * (so the next feeds repeat the same jet), parameters unfrozen. Grains
 * already injected stay in their grains handle. Keeps the scratch memory.
 * @return #GJ_OK, #GJ_ERR_NULL.
 */
GJ_API gj_status gj_jet_reset(gj_jet *jet);

/** @name By-name parameters and errors (conventions in common.h)
 *  @{ */
/** The last error message ("handle is NULL" for a NULL handle). */
GJ_API const char *gj_jet_errmsg(const gj_jet *jet);
/** Sets a parameter by name; #GJ_ERR_STATE for a change once the jet has started. */
GJ_API gj_status gj_jet_set(gj_jet *jet, const char *name, double value);
/** Reads a parameter by name. */
GJ_API gj_status gj_jet_get(const gj_jet *jet, const char *name, double *value);
/** Sets a parameter from text; the same rule as gj_jet_set(). */
GJ_API gj_status gj_jet_set_text(gj_jet *jet, const char *name, const char *text);
/** Writes a parameter as text into buf (size bytes, NUL included). */
GJ_API gj_status gj_jet_get_text(const gj_jet *jet, const char *name, char *buf, size_t size);
/** Number of parameters. */
GJ_API gj_status gj_jet_param_count(const gj_jet *jet, size_t *count);
/** Name of parameter index (#GJ_ERR_RANGE past the last). */
GJ_API gj_status gj_jet_param_name(const gj_jet *jet, size_t index, const char **name);
/** Bounds of a parameter. */
GJ_API gj_status gj_jet_param_bounds(const gj_jet *jet, const char *name, double *lo, double *hi);
/** One-line description of a parameter (static string). */
GJ_API gj_status gj_jet_param_doc(const gj_jet *jet, const char *name, const char **doc);
/** Kind of parameter `name` (GJ_PARAM_KIND_*) and whether each bound is
 *  excluded (lo_open, hi_open may be NULL). */
GJ_API gj_status gj_jet_param_info(const gj_jet *jet, const char *name, int *kind, int *lo_open,
                                   int *hi_open);
/** Name of choice number `index` of choice parameter `name`: the jet has
 *  none, so #GJ_ERR_STATE for every parameter. */
GJ_API gj_status gj_jet_param_choice(const gj_jet *jet, const char *name, size_t index,
                                     const char **choice);
/** @} */

/** @name Inflow
 *  @{ */
/**
 * Advances the jet's clock by dt and adds to `grains` every grain that has
 * crossed y_inject by then, at its free-flight position, with velocity
 * (0, -u0), spin 0, and mass and inertia from the grains handle's
 * parameters (new ids, in order of entry). Makes the blocks it needs.
 *
 * First the grains in the nozzle are put back on their free flight (see
 * above). Before adding, the grains of `grains` near the entrance are checked: if
 * an entering grain would overlap one of them by more than relax_tol of the
 * smaller radius (the flow near y_inject was disturbed, e.g. by a splash
 * reaching it), nothing is added and the call fails. Keep the target and
 * everything it disturbs well below y_inject.
 *
 * @param jet    the handle
 * @param grains the grains being stepped (borrowed for the call)
 * @param dt     time since the last feed (time units), finite and >= 0
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_INVALID for a bad dt;
 *         #GJ_ERR_STATE if an entering grain would overlap (the message
 *         names the grain in the domain by id and the overlap);
 *         #GJ_ERR_NUMERIC if no room is found to draw a fresh grain, or
 *         if a block still does not relax with every fresh grain left out
 *         (a block that jams is drawn again or packed looser, not an
 *         error); #GJ_ERR_SIZE for a dt that would bring in more
 *         than 5e7 grains at once, or for a block
 *         too large; #GJ_ERR_NOMEM. On error no grain is added, the
 *         clock and the injected count are unchanged and the nozzle's
 *         grains are where they were (blocks already made are kept: they
 *         are the same whatever happens later).
 */
GJ_API gj_status gj_jet_feed(gj_jet *jet, gj_grains *grains, double dt);
/**
 * Fills the domain at once with the jet that free flight would have
 * brought in by the time its front reaches y_front: gj_jet_feed() with
 * dt = (front - y_front) / u0, where front = y_inject - u0 t is the
 * current front. Later feeds continue the same column without a gap; use
 * it to start a run with the jet already at the target.
 * @param jet     the handle
 * @param grains  the grains to add to (borrowed for the call)
 * @param y_front finite and <= the current front (y_inject for a new jet)
 * @return as gj_jet_feed(); #GJ_ERR_INVALID for a y_front above the front.
 */
GJ_API gj_status gj_jet_fill(gj_jet *jet, gj_grains *grains, double y_front);
/**
 * Number of grains added to grains handles since creation or reset, into
 * *count. With a boundary deleting the grains that leave, it equals the
 * grains in the domain plus the stepper's "deleted_total" (when the jet is
 * the only source).
 * @return #GJ_OK, #GJ_ERR_NULL.
 */
GJ_API gj_status gj_jet_injected_count(const gj_jet *jet, uint64_t *count);
/**
 * A diagnostic by name into *value: "time" (the clock), "front_y"
 * (y_inject - u0 time), "injected", "pending" (made, not yet injected),
 * "made" (grains made), "blocks" (blocks made), "made_to" (length of jet
 * made, from the front), "max_overlap" (largest overlap any block's packing
 * left, over the smaller radius), "rounds" (pair lists the packings found),
 * "steps" (their gradient steps: the cost), "redraws" (packing attempts
 * drawn again because the last jammed or pushed a grain too deep), "retopped" (blocks whose movable
 * top was drawn again too), "dropped" (grains left out by looser
 * packings), "area_dropped" (their area), "in_nozzle" (grains the nozzle
 * holds on free flight).
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_UNKNOWN_PARAM for another name
 *         (the message lists the names).
 */
GJ_API gj_status gj_jet_diagnostic(const gj_jet *jet, const char *name, double *value);
/** @} */

#ifdef __cplusplus
}
#endif

#endif

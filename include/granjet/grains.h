/**
 * @file grains.h
 * @brief The state of N hard discs: positions, velocities, spins, radii,
 *        masses, moments of inertia, flags and stable ids.
 *
 * A gj_grains handle holds the grains as a structure of arrays (one
 * contiguous array per quantity, index 0 to count - 1), which is what the
 * collision stepper works on. Each grain has:
 *
 * | quantity | meaning                                               | units            |
 * |----------|-------------------------------------------------------|------------------|
 * | x, y     | centre                                                | mean radii       |
 * | vx, vy   | velocity                                              | radii / time     |
 * | w        | spin, counter-clockwise positive                      | rad / time       |
 * | r        | radius, > 0                                           | mean radii       |
 * | m        | mass, > 0; m = mass_per_r2 * r^2 on adding            | doc/method.md    |
 * | I        | moment of inertia, > 0; I = inertia_factor * m * r^2  | m r^2            |
 * | flags    | bit set (#GJ_GRAIN_FROZEN; the other bits reserved)   |                  |
 * | id       | stable identity (see below)                           |                  |
 *
 * **Ids.** Every grain receives an id when it is added: 0 for the first grain
 * the handle ever holds, then 1, 2, ... An id follows its grain through
 * removals of other grains, spatial sorting and every other reordering, and is
 * never reused within a handle (not even after gj_grains_clear()). The
 * *index* of a grain (its position in the arrays) is not stable: removing a
 * grain moves the last grain into its place, and gj_grains_sort_spatial()
 * permutes all of them. Convert with gj_grains_index_of() and
 * gj_grains_id_at().
 *
 * **Frozen grains** (#GJ_GRAIN_FROZEN, set by gj_grains_freeze() or
 * gj_grains_set_flags(), e.g. by the stick rule at the target) have infinite
 * effective mass and inertia: their velocity and spin are zero, collisions
 * cannot move them, and they are left out of the kinetic energy and
 * momentum sums. They keep their own m and I (what gj_grains_get_column() reports,
 * and what they have again once unfrozen). Freezing discards the velocity
 * and spin: read them first if you account for energy.
 *
 * **Memory.** The arrays live in one block owned by the handle, with room for
 * `capacity` grains. Adding past the capacity grows it (at least doubling),
 * which is the only time the handle allocates after creation. Call
 * gj_grains_reserve() with the largest count a run will reach and no later
 * call allocates: adding, removing, reading, writing, freezing and sorting
 * work inside the reserved block. Memory is 156 to 188 bytes per grain of
 * capacity (state, id map and the sorting scratch).
 *
 * **Parameters** (by name, see common.h). They set the mass and inertia of
 * grains added (or given a new radius) *after* the change; grains already
 * held keep theirs (rewrite them with gj_grains_set_column() if wanted).
 * | name           | meaning                                             | default | bounds    |
 * |----------------|-----------------------------------------------------|---------|-----------|
 * | mass_per_r2    | m = mass_per_r2 * r^2 (constant density)            | 1       | (0, inf)  |
 * | inertia_factor | I = inertia_factor * m * r^2 (1/2: uniform disc)    | 0.5     | (0, 1]    |
 *
 * **Errors.** Every function returns a ::gj_status and, on failure, records
 * a message on the handle naming the offending argument and value
 * (gj_grains_errmsg()). A failed call changes nothing: no grain is added,
 * removed or modified, no id is consumed, no caller output is written.
 * Required pointers must be non-NULL even when a count is 0. Counts whose
 * byte size would overflow size_t give #GJ_ERR_SIZE.
 *
 * **Ownership and threads.** The caller creates and destroys the handle.
 * Caller arrays are borrowed for the duration of a call only. One handle is
 * used by one thread at a time (even the reading calls may record an error
 * message); distinct handles are independent.
 */
#ifndef GRANJET_GRAINS_H
#define GRANJET_GRAINS_H

#include <stddef.h>
#include <stdint.h>
#include "granjet/common.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Opaque handle: the grains' arrays, their id map, parameters, last error. */
typedef struct gj_grains gj_grains;

/**
 * Flag bit: the grain is frozen (infinite mass and inertia, zero velocity
 * and spin). The other 31 bits are reserved: setting them is refused.
 */
#define GJ_GRAIN_FROZEN 1u

/**
 * The per-grain double quantities readable and writable in bulk with
 * gj_grains_get_column() and gj_grains_set_column() (passed as an int). Values are part of
 * the ABI: never renumbered, only appended.
 */
typedef enum gj_grains_column {
    GJ_COLUMN_X = 0,  /**< x of the centre (mean radii) */
    GJ_COLUMN_Y = 1,  /**< y of the centre (mean radii) */
    GJ_COLUMN_VX = 2, /**< x velocity (radii per time unit) */
    GJ_COLUMN_VY = 3, /**< y velocity (radii per time unit) */
    GJ_COLUMN_W = 4,  /**< spin (rad per time unit, counter-clockwise positive) */
    GJ_COLUMN_R = 5,  /**< radius (mean radii) */
    GJ_COLUMN_M = 6,  /**< mass (the grain's own, also when frozen) */
    GJ_COLUMN_I = 7   /**< moment of inertia (the grain's own, also when frozen) */
} gj_grains_column;

/**
 * Creates an empty handle (no grains, capacity 0, next id 0) with the
 * default parameters. On success *out owns the handle (free it with
 * gj_grains_destroy()); on failure *out is NULL.
 * @return #GJ_OK, #GJ_ERR_NULL if out is NULL, #GJ_ERR_NOMEM.
 */
GJ_API gj_status gj_grains_create(gj_grains **out);
/** Frees the handle and all its arrays; NULL is a no-op. */
GJ_API void gj_grains_destroy(gj_grains *g);

/** @name By-name parameters and errors (conventions in common.h)
 *  @{ */
/** The last error message recorded on g ("handle is NULL" for NULL). */
GJ_API const char *gj_grains_errmsg(const gj_grains *g);
/** Sets parameter `name` to `value` (checked against its bounds; unchanged on error). */
GJ_API gj_status gj_grains_set(gj_grains *g, const char *name, double value);
/** Reads parameter `name` into *value. */
GJ_API gj_status gj_grains_get(const gj_grains *g, const char *name, double *value);
/** Sets parameter `name` from text (a number or "inf"). */
GJ_API gj_status gj_grains_set_text(gj_grains *g, const char *name, const char *text);
/** Writes the text form of parameter `name` (shortest round-trip number) into buf. */
GJ_API gj_status gj_grains_get_text(const gj_grains *g, const char *name, char *buf, size_t size);
/** Number of parameters of the handle. */
GJ_API gj_status gj_grains_param_count(const gj_grains *g, size_t *count);
/** Name of parameter number `index` (static string); #GJ_ERR_RANGE past the end. */
GJ_API gj_status gj_grains_param_name(const gj_grains *g, size_t index, const char **name);
/** Lower and upper bound of parameter `name` (the table above says which ends are open). */
GJ_API gj_status gj_grains_param_bounds(const gj_grains *g, const char *name, double *lo, double *hi);
/** One-line description of parameter `name` (static string). */
GJ_API gj_status gj_grains_param_doc(const gj_grains *g, const char *name, const char **doc);
/** Kind of parameter `name` (GJ_PARAM_KIND_*) and whether each bound is
 *  excluded (lo_open, hi_open may be NULL). */
GJ_API gj_status gj_grains_param_info(const gj_grains *g, const char *name, int *kind, int *lo_open,
                                   int *hi_open);
/** Name of choice number `index` of choice parameter `name` (static string);
 *  #GJ_ERR_RANGE past the end, #GJ_ERR_STATE if `name` is not a choice. */
GJ_API gj_status gj_grains_param_choice(const gj_grains *g, const char *name, size_t index,
                                     const char **choice);
/** @} */

/** @name Count and capacity
 *  @{ */
/** Number of grains held, into *n. */
GJ_API gj_status gj_grains_count(const gj_grains *g, size_t *n);
/** Number of grains the handle holds without allocating, into *capacity. */
GJ_API gj_status gj_grains_capacity(const gj_grains *g, size_t *capacity);
/**
 * Makes room for at least `capacity` grains, so that adding up to that many
 * (and every other call) allocates nothing. Never shrinks: a capacity at or
 * below the current one is a no-op. Grains, ids and indices are unchanged.
 * @return #GJ_OK; #GJ_ERR_SIZE if capacity exceeds the largest supported
 *         (SIZE_MAX / 1024 grains, so that no byte count overflows);
 *         #GJ_ERR_NOMEM if the block cannot be allocated (the handle keeps
 *         its old block and stays usable).
 */
GJ_API gj_status gj_grains_reserve(gj_grains *g, size_t capacity);
/** @} */

/** @name Adding and removing
 *  @{ */
/**
 * Adds n grains at the end (indices count .. count + n - 1, in input order),
 * each with m = mass_per_r2 * r^2 and I = inertia_factor * m * r^2 from the
 * current parameters, flags 0, and the next n ids in order.
 *
 * @param g      the handle
 * @param n      number of grains (0 is a no-op)
 * @param x, y   centres, n values each (required)
 * @param vx, vy velocities, n values each, or NULL for zeros
 * @param w      spins, n values, or NULL for zeros
 * @param r      radii, n values (required), finite and > 0
 * @param ids_out NULL, or room for n ids: receives the new grains' ids
 * @return #GJ_OK; #GJ_ERR_NULL for a missing required array;
 *         #GJ_ERR_INVALID for a NaN or infinite entry, a radius <= 0, or a
 *         radius whose mass or inertia (or their inverse) is not a finite
 *         positive number (the message names the array and index);
 *         #GJ_ERR_SIZE if count + n exceeds the largest supported capacity
 *         or the ids would run out; #GJ_ERR_NOMEM if growing fails. Every
 *         entry is checked before anything is added: all n grains are added
 *         or none.
 *
 * Allocates only when count + n exceeds the capacity (see gj_grains_reserve()).
 */
GJ_API gj_status gj_grains_add(gj_grains *g, size_t n, const double *x, const double *y,
                               const double *vx, const double *vy, const double *w,
                               const double *r, uint64_t *ids_out);
/**
 * Removes the grain with this id in O(1): the last grain (highest index)
 * moves into the freed index; every other grain keeps its index.
 * @return #GJ_OK; #GJ_ERR_INVALID if no grain has this id (the message
 *         names it).
 */
GJ_API gj_status gj_grains_remove(gj_grains *g, uint64_t id);
/**
 * Removes the n grains whose ids are listed, each in O(1) as
 * gj_grains_remove() does, in list order (so the final indices are those of
 * removing them one by one).
 * @return #GJ_OK (n = 0 is a no-op); #GJ_ERR_NULL if ids is NULL;
 *         #GJ_ERR_SIZE if n exceeds the count; #GJ_ERR_INVALID if an id is
 *         unknown or listed twice (the message names it and its position).
 *         On error nothing is removed.
 */
GJ_API gj_status gj_grains_remove_many(gj_grains *g, size_t n, const uint64_t *ids);
/**
 * Removes every grain. The capacity is kept (no memory is freed) and ids
 * are not reused: the next grain added gets the next id in sequence.
 */
GJ_API gj_status gj_grains_clear(gj_grains *g);
/** @} */

/** @name Ids and indices
 *  @{ */
/**
 * Current index of the grain with this id, into *index (O(1) expected: a
 * hash map kept at most half full).
 * @return #GJ_OK; #GJ_ERR_INVALID if no grain has this id.
 */
GJ_API gj_status gj_grains_index_of(const gj_grains *g, uint64_t id, size_t *index);
/**
 * Id of the grain at this index, into *id.
 * @return #GJ_OK; #GJ_ERR_RANGE if index >= count.
 */
GJ_API gj_status gj_grains_id_at(const gj_grains *g, size_t index, uint64_t *id);
/**
 * Writes the ids of all grains in index order into out[0 .. count - 1].
 * @param g   the handle
 * @param n   room in out: must be >= count (#GJ_ERR_SIZE otherwise)
 * @param out caller array of at least n ids
 * @return #GJ_OK, #GJ_ERR_NULL, #GJ_ERR_SIZE.
 */
GJ_API gj_status gj_grains_get_ids(const gj_grains *g, size_t n, uint64_t *out);
/** @} */

/** @name Bulk access by column (caller arrays in index order)
 *  @{ */
/**
 * Writes one quantity of all grains in index order into out[0 .. count - 1].
 * For frozen grains, #GJ_COLUMN_M and #GJ_COLUMN_I give the grain's own mass
 * and inertia (its effective ones are infinite), #GJ_COLUMN_VX, VY and W give
 * 0.
 * @param g     the handle
 * @param column one of ::gj_grains_column (#GJ_ERR_INVALID otherwise)
 * @param n     room in out: must be >= count (#GJ_ERR_SIZE otherwise)
 * @param out   caller array of at least n doubles
 * @return #GJ_OK, #GJ_ERR_NULL, #GJ_ERR_INVALID, #GJ_ERR_SIZE.
 */
GJ_API gj_status gj_grains_get_column(const gj_grains *g, int column, size_t n, double *out);
/**
 * Overwrites one quantity of all grains from in[0 .. count - 1] (index
 * order). Every entry is checked first; on error nothing changes.
 * - #GJ_COLUMN_X, Y: finite.
 * - #GJ_COLUMN_VX, VY, W: finite; a frozen grain only accepts 0
 *   (#GJ_ERR_STATE otherwise, naming its index and id: unfreeze it first).
 * - #GJ_COLUMN_R: finite and > 0. The mass and inertia are recomputed from r
 *   and the current parameters, as when the grain was added (set M and I
 *   afterwards to override); allowed on frozen grains (their size still
 *   matters to contacts; their effective inverses stay 0).
 * - #GJ_COLUMN_M, I: finite and > 0 with a finite inverse; only the
 *   quantity itself and its inverse change (I is not rescaled with m). On a
 *   frozen grain it sets the value it has again once unfrozen.
 *
 * @param g     the handle
 * @param column one of ::gj_grains_column (#GJ_ERR_INVALID otherwise)
 * @param n     number of values in `in`: must equal count (#GJ_ERR_SIZE otherwise)
 * @param in    caller array of n doubles
 * @return #GJ_OK, #GJ_ERR_NULL, #GJ_ERR_INVALID (a bad entry: the message
 *         names its index and value), #GJ_ERR_SIZE, #GJ_ERR_STATE.
 */
GJ_API gj_status gj_grains_set_column(gj_grains *g, int column, size_t n, const double *in);
/**
 * Writes the flags of all grains in index order into out[0 .. count - 1].
 * @param g   the handle
 * @param n   room in out: must be >= count (#GJ_ERR_SIZE otherwise)
 * @param out caller array of at least n flag words
 * @return #GJ_OK, #GJ_ERR_NULL, #GJ_ERR_SIZE.
 */
GJ_API gj_status gj_grains_get_flags(const gj_grains *g, size_t n, uint32_t *out);
/**
 * Overwrites the flags of all grains from in[0 .. count - 1]. A grain that
 * becomes frozen loses its velocity and spin (set to 0) and gets infinite
 * effective mass and inertia; a grain that stops being frozen gets its
 * finite mass and inertia back, at rest. Other grains are untouched.
 * @param g  the handle
 * @param n  number of values in `in`: must equal count (#GJ_ERR_SIZE otherwise)
 * @param in caller array of n flag words
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_INVALID if an entry has a reserved bit set (any
 *         bit other than #GJ_GRAIN_FROZEN): then nothing changes.
 */
GJ_API gj_status gj_grains_set_flags(gj_grains *g, size_t n, const uint32_t *in);
/**
 * Freezes the grain with this id (as setting #GJ_GRAIN_FROZEN in its flags
 * does). Freezing a frozen grain is a no-op.
 * @return #GJ_OK; #GJ_ERR_INVALID if no grain has this id.
 */
GJ_API gj_status gj_grains_freeze(gj_grains *g, uint64_t id);
/**
 * Unfreezes the grain with this id: it gets its mass and inertia back and
 * stays at rest until something moves it. Unfreezing a grain that is not
 * frozen is a no-op.
 * @return #GJ_OK; #GJ_ERR_INVALID if no grain has this id.
 */
GJ_API gj_status gj_grains_unfreeze(gj_grains *g, uint64_t id);
/** @} */

/** @name Spatial order
 *  @{ */
/**
 * Reorders all grains so that grains close in space are close in index,
 * keeping every id with its grain. The plane is cut into square cells of
 * side cell_size with corners on multiples of cell_size (cell (i, j) with
 * i = floor(x / cell_size), j = floor(y / cell_size) in floating point), and grains are
 * ordered by the Morton (Z-order) index of their cell, the cell coordinates
 * being counted from the lowest cell occupied. Grains in the same cell keep
 * their relative order (the sort is stable), so the result is deterministic
 * and sorting twice changes nothing the second time. A grain more than
 * 2^32 - 1 cells above the lowest along an axis is ordered as if in the last
 * such cell (only locality suffers).
 *
 * Cost: O(count) (a radix sort on the cell keys, then one gather per array),
 * in scratch space owned by the handle: no allocation. Indices change; use
 * ids to follow grains.
 * @param g         the handle
 * @param cell_size finite and > 0 (typically the stepper's contact cell:
 *        about the largest diameter)
 * @return #GJ_OK; #GJ_ERR_INVALID for a bad cell_size.
 */
GJ_API gj_status gj_grains_sort_spatial(gj_grains *g, double cell_size);
/** @} */

/** @name Diagnostics (O(count), summed in index order, frozen grains excluded)
 *  @{ */
/**
 * Kinetic energy: translational = sum of m (vx^2 + vy^2) / 2 and rotational
 * = sum of I w^2 / 2 over the grains that are not frozen. Both outputs are
 * required. 0 and 0 for no grains.
 */
GJ_API gj_status gj_grains_kinetic_energy(const gj_grains *g, double *translational,
                                          double *rotational);
/**
 * Total momentum (px, py) = sum of m (vx, vy), and angular momentum about
 * the origin, sum of m (x vy - y vx) + I w (counter-clockwise positive), over
 * the grains that are not frozen. All three outputs are required.
 */
GJ_API gj_status gj_grains_momentum(const gj_grains *g, double *px, double *py,
                                    double *angular_momentum_about_origin);
/** @} */

#ifdef __cplusplus
}
#endif

#endif

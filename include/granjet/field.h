/**
 * @file field.h
 * @brief Time-averaged fields on a grid around the target (velocity, L1
 *        speed, packing fraction, samples), the paper's profiles (Figs. 3b,
 *        3c) and the deadzone: its height and the law of the speed's decay
 *        towards the target (Fig. 3).
 *
 * The region [x_min, x_max) x [y_min, y_max) is cut into nx x ny equal
 * cells. gj_field_accumulate() adds one frame: every grain whose centre lies
 * in the region adds to its cell (a grain belongs to the one cell holding its
 * centre). The module only reads the grains; it never changes them.
 *
 * **Estimators** (per cell, summed over all frames; doc/analysis.md):
 * - "vx", "vy": mass-weighted means sum(m v) / sum(m) (the Favre average: the
 *   velocity whose product with the mass density is the momentum density, the
 *   one a continuum description conserves; for equal masses it is the plain
 *   mean over grains);
 * - "speed_l1": |vx| + |vy| of that mean velocity, the L1 norm of the
 *   time-averaged velocity that the paper's Fig. 3 plots; it goes to zero at a
 *   stagnation point;
 * - "grain_speed_l1": mass-weighted mean of each grain's own |vx| + |vy|; it
 *   also holds the velocity fluctuations, so it stays positive at a
 *   stagnation point wherever grains rattle;
 * - "phi": packing fraction, the areas pi r^2 of the grains whose centres lie
 *   in the cell over the cell's area, averaged over the frames. This
 *   centre-binned estimate is unbiased for a statistically uniform packing
 *   (its mean is the true phi) and smears phi over about one grain radius
 *   near gradients; a single frame is noisy unless cells are a few diameters
 *   wide. Cells cut by the target or by the edge of the grains see fewer
 *   centres and read low;
 * - "samples": the number of (grain, frame) pairs the cell received.
 *
 * Frozen grains (the stick rule's layer on the target) count with velocity 0:
 * they are the base of the deadzone. Empty cells give NaN for the four
 * velocity fields and 0 for "phi" and "samples". Sums are plain doubles: a
 * cell receives at most some 10^7 terms in a long run, so the rounding
 * (below 1e-9 relative even in the worst case) stays far under the
 * statistical error of any average.
 *
 * **Lines.** Profiles and the deadzone read the fields along vertical lines
 * x = X, linearly interpolating vx and vy between the centres of the two cell
 * columns around X (the edge column alone within half a cell of the region's
 * side). The L1 speed on the line is |vx| + |vy| of the interpolated
 * velocity. The jet moves in -y; h = y - target_top_y is the height above the
 * target's upstream face.
 *
 * **Parameters** (by name, see common.h; lengths in mean radii):
 * | name              | meaning                                                     | default  | bounds         |
 * |-------------------|-------------------------------------------------------------|----------|----------------|
 * | x_min, x_max      | region in x (x_min < x_max, checked when used)               | -100, 100| (-inf, inf)    |
 * | y_min, y_max      | region in y (y_min < y_max, checked when used)               | 50, 250  | (-inf, inf)    |
 * | nx, ny            | number of cells along x and y (nx * ny <= #GJ_FIELD_MAX_CELLS)| 50, 50   | integer [1, 65536] |
 * | centre_x          | x of the jet axis (the centre line)                          | 0        | (-inf, inf)    |
 * | target_half_width | D_t / 2: the transverse profile is at centre_x + D_t / 4     | 50       | (0, inf)       |
 * | target_top_y      | y of the target's upstream face (h = 0)                      | 50       | (-inf, inf)    |
 * | u0                | jet speed U0                                                 | 1        | (0, inf)       |
 * | moving_threshold  | a point is dead where its L1 speed < moving_threshold * u0   | 0.1      | (0, 1)         |
 * | fit_fraction      | the decay fit ends where the speed first reaches this * u0   | 0.5      | (0, 1]         |
 * | decay_model       | exponential law fitted: "creep" or "saturating" (see below)  | creep    | 0..1           |
 *
 * The defaults fit the defaults of target.h (a square of side 100 centred at
 * the origin): a region 200 wide and 200 high above the target in cells of
 * 4 x 4 (two grain diameters).
 *
 * **Geometry is fixed while frames are held.** Once a frame is accumulated,
 * setting x_min, x_max, y_min, y_max, nx or ny to a different value is
 * refused with #GJ_ERR_STATE (the sums belong to the old grid) until
 * gj_field_reset(). The other parameters act only when results are read and
 * may change at any time.
 *
 * **Memory.** The first frame after creation or a reset with a new cell
 * count allocates the grid (6 nx ny + 2 ny doubles); nothing else allocates,
 * and reading results never does.
 *
 * **Errors.** Every function returns a ::gj_status and records a message
 * naming the offending value (gj_field_errmsg()). A failed call leaves the
 * accumulated sums and the caller's outputs unchanged.
 *
 * **Ownership and threads.** The caller creates and destroys the handle; the
 * grains and the caller arrays are borrowed for the duration of each call
 * only. One handle is used by one thread at a time (every call may record an
 * error message); the grains must not change during gj_field_accumulate().
 */
#ifndef GRANJET_FIELD_H
#define GRANJET_FIELD_H

#include <stddef.h>
#include "granjet/common.h"
#include "granjet/grains.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Opaque handle: parameters, per-cell sums over the frames, scratch. */
typedef struct gj_field gj_field;

/** Largest number of cells nx * ny (2^22: about 200 MB of sums). */
#define GJ_FIELD_MAX_CELLS 4194304

/**
 * Indices of the "decay_model" parameter. Part of the ABI: never
 * renumbered, only appended.
 */
typedef enum gj_field_decay_model {
    /** s = A exp(h / ell): speed decaying exponentially with depth into the
     *  deadzone towards the target (the paper's stick case, Fig. 3b, 3c) */
    GJ_FIELD_CREEP = 0,
    /** s = U (1 - exp(-h / ell)): speed recovering from 0 at the target to U
     *  over the length ell */
    GJ_FIELD_SATURATING = 1
} gj_field_decay_model;

/** Value of the deadzone quantity "law": the exponential model fitted better. */
#define GJ_FIELD_LAW_EXPONENTIAL 0
/** Value of the deadzone quantity "law": the linear law s = a h fitted as well. */
#define GJ_FIELD_LAW_LINEAR 1

/**
 * Creates a handle with the defaults above and no frame.
 * @param[out] out receives the handle (owned by the caller, freed with
 *                 gj_field_destroy()); NULL on failure.
 * @return #GJ_OK, #GJ_ERR_NULL if out is NULL, #GJ_ERR_NOMEM.
 */
GJ_API gj_status gj_field_create(gj_field **out);
/** Frees the handle and its grid; NULL is a no-op. */
GJ_API void gj_field_destroy(gj_field *field);

/** @name By-name parameters and errors (conventions in common.h)
 *  @{ */
/** The last error message ("handle is NULL" for a NULL handle). */
GJ_API const char *gj_field_errmsg(const gj_field *field);
/** Sets a parameter by name (decay_model by index); #GJ_ERR_STATE for a
 *  change of the grid geometry while frames are held. */
GJ_API gj_status gj_field_set(gj_field *field, const char *name, double value);
/** Reads a parameter by name (decay_model as its index). */
GJ_API gj_status gj_field_get(const gj_field *field, const char *name, double *value);
/** Sets a parameter from text (decay_model by name: "creep", "saturating");
 *  the same geometry rule as gj_field_set(). */
GJ_API gj_status gj_field_set_text(gj_field *field, const char *name, const char *text);
/** Writes a parameter as text into buf (size bytes, NUL included). */
GJ_API gj_status gj_field_get_text(const gj_field *field, const char *name, char *buf, size_t size);
/** Number of parameters. */
GJ_API gj_status gj_field_param_count(const gj_field *field, size_t *count);
/** Name of parameter index (#GJ_ERR_RANGE past the last). */
GJ_API gj_status gj_field_param_name(const gj_field *field, size_t index, const char **name);
/** Bounds of a parameter (for decay_model, the first and last index). */
GJ_API gj_status gj_field_param_bounds(const gj_field *field, const char *name, double *lo,
                                       double *hi);
/** One-line description of a parameter (static string). */
GJ_API gj_status gj_field_param_doc(const gj_field *field, const char *name, const char **doc);
/** Kind of parameter `name` (GJ_PARAM_KIND_*) and whether each bound is
 *  excluded (lo_open, hi_open may be NULL). */
GJ_API gj_status gj_field_param_info(const gj_field *field, const char *name, int *kind,
                                     int *lo_open, int *hi_open);
/** Name of choice number `index` of choice parameter `name` (static string);
 *  #GJ_ERR_RANGE past the end, #GJ_ERR_STATE if `name` is not a choice. */
GJ_API gj_status gj_field_param_choice(const gj_field *field, const char *name, size_t index,
                                       const char **choice);
/** @} */

/** @name Accumulating frames
 *  @{ */
/**
 * Adds one frame: every grain of `grains` whose centre lies in the region
 * adds its mass, momentum, L1 speed and area to its cell. Grains outside are
 * ignored; a frame with no grain in the region still counts (it lowers phi).
 * O(count), no allocation except the grid on the first frame.
 * @param field  the handle
 * @param grains the grains, only read (borrowed for the call)
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_INVALID if x_min >= x_max or
 *         y_min >= y_max or a width is not finite; #GJ_ERR_SIZE if nx * ny
 *         exceeds #GJ_FIELD_MAX_CELLS; #GJ_ERR_NOMEM if the grid cannot be
 *         allocated (nothing is added; the handle stays usable).
 */
GJ_API gj_status gj_field_accumulate(gj_field *field, const gj_grains *grains);
/** Number of frames accumulated since creation or the last reset. */
GJ_API gj_status gj_field_frame_count(const gj_field *field, size_t *frames);
/** Drops every frame; parameters are kept, and the grid geometry may change
 *  again. The grid memory is kept for reuse. */
GJ_API gj_status gj_field_reset(gj_field *field);
/** @} */

/** @name Reading the fields
 *  @{ */
/**
 * Writes one time-averaged field, row-major: out[j * nx + i] is the cell in
 * column i (x) and row j (y), row 0 at y_min.
 * @param field the handle
 * @param name  "vx", "vy", "speed_l1", "grain_speed_l1" (radii per time
 *              unit; NaN in empty cells), "phi" (dimensionless; 0 in empty
 *              cells) or "samples" (a count, stored as a double)
 * @param n     room in out: must be >= nx * ny
 * @param out   caller array of n doubles
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_UNKNOWN_PARAM for another name;
 *         #GJ_ERR_SIZE if n < nx * ny; #GJ_ERR_STATE if no frame is held.
 */
GJ_API gj_status gj_field_result(const gj_field *field, const char *name, size_t n, double *out);
/**
 * Centres of the cell columns, x_min + (i + 1/2) (x_max - x_min) / nx for
 * i = 0 .. nx - 1, into out[0 .. nx - 1].
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_SIZE if n < nx; #GJ_ERR_INVALID for
 *         a bad region (as gj_field_accumulate()).
 */
GJ_API gj_status gj_field_cell_x(const gj_field *field, size_t n, double *out);
/** Centres of the cell rows (as gj_field_cell_x(), with y and ny). */
GJ_API gj_status gj_field_cell_y(const gj_field *field, size_t n, double *out);
/**
 * A velocity profile along a vertical line, one point per cell row
 * (coord[j] = the row's centre y, value[j] the velocity interpolated on the
 * line; NaN where a column involved is empty):
 * - "transverse": vx at x = centre_x + target_half_width / 2, i.e. 0.25 D_t
 *   right of the centre line (the paper's Fig. 3b; left of the line vx has the
 *   opposite sign by symmetry);
 * - "longitudinal": vy on the centre line x = centre_x (Fig. 3c; negative:
 *   the jet moves in -y).
 * @param field   the handle
 * @param which   "transverse" or "longitudinal"
 * @param n       room in coord and value: must be >= ny
 * @param coord   caller array of n doubles (mean radii)
 * @param value   caller array of n doubles (radii per time unit)
 * @param written may be NULL; receives ny
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_UNKNOWN_PARAM for another `which`;
 *         #GJ_ERR_SIZE if n < ny; #GJ_ERR_STATE if no frame is held;
 *         #GJ_ERR_RANGE if the line lies outside [x_min, x_max].
 */
GJ_API gj_status gj_field_profile(const gj_field *field, const char *which, size_t n, double *coord,
                                  double *value, size_t *written);
/**
 * The deadzone and the decay of the speed towards the target, from the L1
 * speed s(h) on the centre line at the rows above the target (h > 0; empty
 * rows are skipped), by name:
 * - "height": extent of the dead region, contiguous from the target, where
 *   s < moving_threshold * u0: the height at which s first crosses the
 *   threshold, linearly interpolated between the last dead and the first
 *   moving row centre; 0 if the first row moves, the last row's h if none
 *   does (then the grid is too short);
 * - the fit range: the rows from the target up to and including the first
 *   with s >= fit_fraction * u0 ("fit_height" its h, "fit_points" its number
 *   of rows; all rows if s never gets there). At least 3 rows are needed;
 * - "ell", "ell_err": decay length of the decay_model law fitted by least
 *   squares in s (the amplitude A or U in "amplitude", "amplitude_err");
 *   errors are one standard deviation from the residuals,
 *   sqrt(diag((J^T J)^-1) rss / (n - 2)). ell is searched in
 *   [h_top / 100, 100 h_top] (h_top = "fit_height"); when the best fit runs
 *   to the upper end, the data carry no finite decay length: ell and its
 *   error are +inf, the amplitude and its error NaN;
 * - "slope", "slope_err": the linear law s = a h fitted through the origin;
 * - "rms_exponential", "rms_linear": root mean square residuals of the two
 *   fits;
 * - "law": #GJ_FIELD_LAW_EXPONENTIAL if the exponential fit is better by
 *   an F-type test, (rss_lin - rss_exp) > 4 rss_exp / (n - 2) (roughly the
 *   95 % point of F(1, n - 2) for a dozen rows or more), else
 *   #GJ_FIELD_LAW_LINEAR. The linear law has one parameter fewer, so it wins
 *   unless the exponential one is clearly better.
 *
 * Computed afresh from the sums on each call, without allocating.
 * @param field the handle
 * @param name  one of the quantities above
 * @param value receives the quantity (lengths in mean radii, slope in 1 /
 *              time units, amplitude in radii per time unit)
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_UNKNOWN_PARAM for another name;
 *         #GJ_ERR_STATE if no frame is held, no row above the target holds
 *         grains, (for the fits) the fit range has fewer than 3 rows or s is
 *         0 on all of them; #GJ_ERR_RANGE if the centre line lies outside
 *         [x_min, x_max].
 */
GJ_API gj_status gj_field_deadzone(const gj_field *field, const char *name, double *value);
/** @} */

#ifdef __cplusplus
}
#endif

#endif

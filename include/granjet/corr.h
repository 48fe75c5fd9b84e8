/**
 * @file corr.h
 * @brief Pair correlation of grain centres, C(r) and g(r), its peaks and
 *        the decay length of its oscillations (paper Fig. 8;
 *        doc/analysis.md, "Pair correlation C(r) and g(r)").
 *
 * The paper's two-point function is C(r) = (1/r) sum_ij delta(r_ij - r)
 * over the grain centres of a pack well above the target (at least 400
 * radii up), treating each grain as a point at its centre. Its peaks decay
 * as exp(-r / ell); the paper finds ell at most 3.5 radii for p = 0 and 2.8
 * radii for p = 0.3.
 *
 * **Estimator (guard area, "minus sampling").** The caller gives a
 * rectangular region [x_min, x_max] x [y_min, y_max]. Only centres inside
 * it take part. A pair (i, j), i != j, is counted when the *first* centre i
 * lies in the inner region, the region shrunk by r_max on every side, and
 * r_ij < r_max; the second centre j may be anywhere in the region (it is
 * then always inside it). Every first centre therefore sees its whole disc
 * of radius r_max, so there is no edge bias and no edge correction. Each
 * ordered pair counts once: a pair with both centres in the inner region
 * counts twice. A centre on the region's boundary is inside. The region must
 * be wider and taller than 2 r_max (#GJ_ERR_INVALID otherwise).
 *
 * The distances r_ij < r_max fall into `bins` equal bins of width
 * dr = r_max / bins; bin k covers [k dr, (k + 1) dr) and has centre
 * r_k = (k + 1/2) dr. Over all accumulated frames f, with H_k the ordered
 * pair count of bin k, N_c the number of first centres and, per frame, N_f
 * centres in the region of area A_f and M_f first centres:
 *
 *     C(r_k) = H_k / (N_c dr r_k)                (per first centre)
 *     g(r_k) = H_k / (S pi ((k+1)^2 - k^2) dr^2), S = sum_f M_f (N_f - 1) / A_f
 *
 * C is the paper's C(r) per centre: the mean over first centres of
 * (1/r) sum_j delta(r_ij - r), smoothed over a bin; it tends to
 * 2 pi n g(r) with n the number density. g is the radial distribution
 * function normalised by the ideal-gas pair density of each frame's region:
 * (N_f - 1) / A_f is the density of the *other* centres, so g has
 * expectation exactly 1 in every bin for N_f independent uniform points (a
 * binomial ideal gas), whatever N_f. Since pi ((k+1)^2 - k^2) dr^2 =
 * 2 pi r_k dr, g = C N_c / (2 pi S) bin by bin.
 *
 * **Peaks and decay.** A peak is a bin k (not the first or last) where
 * g_k - 1 > 0, g_k > g_{k-1}, and g_k is the largest value within
 * peak_window of r_k (the first of equal values wins); its position is the
 * bin centre (resolution dr / 2). The envelope of the oscillations,
 * g(r_peak) - 1 = A exp(-r_peak / ell), is fitted by weighted least squares
 * on ln(g - 1) against r, skipping the first decay_skip peaks (by default
 * the contact peak, which in a dense pack is not on the envelope) and
 * stopping at the first peak whose height is not decay_snr times its
 * standard error (beyond it the peaks are noise). The Poisson error of g_k is
 * g_k / sqrt(H_k), so ln(g - 1) has error g_k / ((g_k - 1) sqrt(H_k)). The
 * pair counts of one configuration are correlated, so these errors are
 * lower bounds: the reported error of ell is scaled by sqrt(chi2 / dof)
 * whenever that exceeds 1 (the Birge ratio), which also covers a model
 * that is only approximately exponential.
 *
 * Parameters (by name, see common.h; lengths in mean radii):
 * | name        | meaning                                                 | default | bounds         |
 * |-------------|---------------------------------------------------------|---------|----------------|
 * | r_max       | largest pair distance, also the guard width             | 20      | (0, inf)       |
 * | bins        | number of distance bins on [0, r_max)                   | 200     | integer 1..1e6 |
 * | x_min       | region: left edge                                       | -100    | (-inf, inf)    |
 * | x_max       | region: right edge                                      | 100     | (-inf, inf)    |
 * | y_min       | region: bottom edge                                     | 400     | (-inf, inf)    |
 * | y_max       | region: top edge                                        | 800     | (-inf, inf)    |
 * | peak_window | a peak is the largest g within this distance            | 0.5     | [0, inf)       |
 * | decay_skip  | leading peaks left out of the decay fit                 | 1       | integer 0..1e6 |
 * | decay_snr   | the fit stops at the first peak with g - 1 < snr x error| 3       | [0, inf)       |
 *
 * The default region is the paper's jet (width 200 radii) between 400 and
 * 800 radii above a target at y = 0.
 *
 * **Histogram geometry.** r_max and bins are fixed by the first frame
 * accumulated: changing either while frames are held makes
 * gj_corr_accumulate(), gj_corr_result(), gj_corr_peaks() and gj_corr_decay()
 * fail with #GJ_ERR_STATE until gj_corr_reset(). The region may change from
 * frame to frame (each frame is normalised with its own region).
 *
 * **Cost.** Pairs are counted on the fly, cell by cell, on the library's
 * uniform cell grid with cells of side >= r_max: no pair list is stored,
 * so memory is O(centres in the region + bins) (about 35 bytes per centre
 * of scratch, grown on demand and kept), and time is
 * O(N n pi r_max^2) for N centres at number density n.
 *
 * **Ownership and threads.** The caller creates and destroys the handle;
 * grains and arrays are borrowed for the duration of a call only. One handle
 * is used by one thread at a time (every call may record an error message
 * or grow scratch); distinct handles are independent.
 */
#ifndef GRANJET_CORR_H
#define GRANJET_CORR_H

#include <stddef.h>
#include <stdint.h>
#include "granjet/common.h"
#include "granjet/grains.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Opaque handle: parameters, the pair histogram and its normalisation, scratch. */
typedef struct gj_corr gj_corr;

/**
 * Creates a handle with the defaults above and no frames.
 * @param[out] out receives the handle (owned by the caller, freed with
 *                 gj_corr_destroy()); NULL on failure.
 * @return #GJ_OK, #GJ_ERR_NULL if out is NULL, #GJ_ERR_NOMEM.
 */
GJ_API gj_status gj_corr_create(gj_corr **out);
/** Frees the handle, its histogram and scratch; NULL is a no-op. */
GJ_API void gj_corr_destroy(gj_corr *corr);

/** @name By-name parameters and errors (conventions in common.h)
 *  @{ */
/** The last error message recorded on corr ("handle is NULL" for NULL). */
GJ_API const char *gj_corr_errmsg(const gj_corr *corr);
/** Sets parameter `name` to `value` (checked against its bounds; unchanged on error). */
GJ_API gj_status gj_corr_set(gj_corr *corr, const char *name, double value);
/** Reads parameter `name` into *value. */
GJ_API gj_status gj_corr_get(const gj_corr *corr, const char *name, double *value);
/** Sets parameter `name` from text: a number, "inf", or a choice name. */
GJ_API gj_status gj_corr_set_text(gj_corr *corr, const char *name, const char *text);
/** Writes the text form of parameter `name` (shortest round-trip number or choice name) into buf. */
GJ_API gj_status gj_corr_get_text(const gj_corr *corr, const char *name, char *buf, size_t size);
/** Number of parameters of the handle. */
GJ_API gj_status gj_corr_param_count(const gj_corr *corr, size_t *count);
/** Name of parameter number `index` (static string); #GJ_ERR_RANGE past the end. */
GJ_API gj_status gj_corr_param_name(const gj_corr *corr, size_t index, const char **name);
/** Lower and upper bound of parameter `name` (the header table says which ends are open). */
GJ_API gj_status gj_corr_param_bounds(const gj_corr *corr, const char *name, double *lo, double *hi);
/** One-line description of parameter `name` (static string). */
GJ_API gj_status gj_corr_param_doc(const gj_corr *corr, const char *name, const char **doc);
/** Kind of parameter `name` (GJ_PARAM_KIND_*) and whether each bound is
 *  excluded (lo_open, hi_open may be NULL). */
GJ_API gj_status gj_corr_param_info(const gj_corr *corr, const char *name, int *kind, int *lo_open,
                                    int *hi_open);
/** Name of choice number `index` of choice parameter `name` (static string);
 *  #GJ_ERR_RANGE past the end, #GJ_ERR_STATE if `name` is not a choice. */
GJ_API gj_status gj_corr_param_choice(const gj_corr *corr, const char *name, size_t index,
                                      const char **choice);
/** @} */

/** @name Accumulating frames
 *  @{ */
/**
 * Adds one frame: the centres of every grain of `grains` (frozen ones
 * included) that lie in the region. The grains are only read.
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_INVALID if the region is not wider
 *         and taller than 2 r_max (the message gives both); #GJ_ERR_STATE if
 *         r_max or bins changed since the first frame; #GJ_ERR_NOMEM if the
 *         scratch or histogram cannot grow. On error nothing is added.
 *         A frame with no centre in the inner region is not an error.
 */
GJ_API gj_status gj_corr_accumulate(gj_corr *corr, const gj_grains *grains);

/**
 * Adds one frame of n points (x[i], y[i]) given as caller arrays, which
 * need not be grains: same estimator and errors as gj_corr_accumulate(),
 * plus #GJ_ERR_INVALID for a NaN or infinite coordinate (the message names
 * the array and index). n = 0 is an empty frame; x and y must still be
 * non-NULL.
 */
GJ_API gj_status gj_corr_accumulate_array(gj_corr *corr, size_t n, const double *x,
                                           const double *y);

/**
 * Frames accumulated and the total number of first centres N_c (centres in
 * the inner region, summed over frames). Either output may be NULL.
 */
GJ_API gj_status gj_corr_frame_count(const gj_corr *corr, size_t *frames, uint64_t *centres);

/** Drops every frame (histogram and normalisation); parameters are kept. */
GJ_API gj_status gj_corr_reset(gj_corr *corr);
/** @} */

/** @name Results
 *  @{ */
/**
 * Copies a result into out[0 .. bins - 1] (caller array of n >= bins
 * entries): "r" (bin centres r_k, mean radii), "count" (ordered pair counts
 * H_k, exact below 2^53), "C" (C(r_k), per first centre, 1 / area) or "g"
 * (g(r_k), dimensionless). "r" and "count" are available before any frame
 * (from the current parameters; counts are 0).
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_UNKNOWN_PARAM for an unknown name;
 *         #GJ_ERR_SIZE if n < bins (the message gives bins); #GJ_ERR_STATE
 *         for "C" or "g" before any first centre was accumulated, or if the
 *         geometry changed (see above). out is unchanged on error.
 */
GJ_API gj_status gj_corr_result(const gj_corr *corr, const char *name, size_t n, double *out);

/**
 * Peaks of the accumulated g(r) (definition above): writes the first
 * min(n, found) positions and g values into r_peak and g_peak (both may be
 * NULL when n = 0) and the number found into *npeaks (required), so a first
 * call with n = 0 sizes the arrays.
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_STATE before any first centre or
 *         after a geometry change.
 */
GJ_API gj_status gj_corr_peaks(const gj_corr *corr, size_t n, double *r_peak, double *g_peak,
                               size_t *npeaks);

/**
 * The same peak search on a caller's curve: nr points (r[i], g[i]) with r
 * finite and strictly increasing and g finite (nr >= 3); the handle gives
 * peak_window. Outputs as in gj_corr_peaks().
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_SIZE if nr < 3; #GJ_ERR_INVALID
 *         for a non-finite value or r not increasing (the message names
 *         the index).
 */
GJ_API gj_status gj_corr_find_peaks(const gj_corr *corr, size_t nr, const double *r, const double *g,
                                    size_t n, double *r_peak, double *g_peak, size_t *npeaks);

/**
 * Decay length of the accumulated g(r): its peaks (gj_corr_peaks()) with
 * their Poisson errors fitted as described above.
 * @param corr           the handle holding the frames.
 * @param[out] ell        decay length (mean radii), required.
 * @param[out] ell_err    its standard error (Birge-scaled), may be NULL.
 * @param[out] amplitude  A of A exp(-r / ell), may be NULL.
 * @param[out] used       number of peaks in the fit, may be NULL.
 * @return #GJ_OK; #GJ_ERR_NULL; #GJ_ERR_STATE before any first centre,
 *         after a geometry change, with fewer than 2 usable peaks, or if the
 *         fitted heights do not decay (slope >= 0); #GJ_ERR_NUMERIC if the
 *         fit overflows. On any failure the outputs are NaN and 0 (common.h, "Outputs").
 */
GJ_API gj_status gj_corr_decay(const gj_corr *corr, double *ell, double *ell_err, double *amplitude,
                               size_t *used);

/**
 * The same fit on caller peaks: n peaks at r_peak (finite, increasing) with
 * heights g_peak and standard errors sigma (finite, > 0; sigma may be NULL
 * for equal weights, with the error of ell then taken from the scatter,
 * which needs 3 usable peaks). decay_skip and decay_snr apply (decay_snr
 * only when sigma is given). Outputs and errors as gj_corr_decay(), plus
 * #GJ_ERR_INVALID for a bad entry (the message names the array and index).
 */
GJ_API gj_status gj_corr_fit_decay(const gj_corr *corr, size_t n, const double *r_peak,
                                   const double *g_peak, const double *sigma, double *ell,
                                   double *ell_err, double *amplitude, size_t *used);
/** @} */

#ifdef __cplusplus
}
#endif

#endif

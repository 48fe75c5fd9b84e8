/* Pair correlation C(r), g(r), its peaks and decay length; estimator and
 * normalisation in include/granjet/corr.h, measured figures in
 * doc/analysis.md. Plain libm only (no GSL, so no error handler). */
#include "granjet/corr.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "engine/cells.h"
#include "engine/grains_internal.h"
#include "base/grow.h"
#include "base/mathconst.h"
#include "analysis/ckpt_sections.h"
#include "base/object.h"

/* Per-bin storage, one block of CORR_BIN_BYTES per bin: the counts and the
 * buffers of the peak search, so that results and fits never allocate. */
#define CORR_BIN_BYTES (sizeof(uint64_t) + 3 * sizeof(double) + sizeof(size_t))
/* Scratch per centre in the region: x, y and the inner-region flag. */
#define CORR_POINT_BYTES (2 * sizeof(double) + 1)

struct gj_corr {
    gj_object base;
    double r_max, bins, x_min, x_max, y_min, y_max, peak_window, decay_skip, decay_snr;

    /* accumulated frames; acc_* is the geometry fixed by the first frame */
    size_t frames, acc_bins;
    double acc_rmax;
    uint64_t centres; /* N_c: first centres over all frames */
    double pair_norm; /* S = sum_f M_f (N_f - 1) / A_f */

    /* bin block: hist, gbuf, rbuf, sbuf (g, r, sigma of g) and peak indices */
    void *bin_block;
    size_t bin_cap;
    uint64_t *hist;
    double *gbuf, *rbuf, *sbuf;
    size_t *pidx;

    /* point scratch: the region's centres and their inner flags */
    void *pt_block;
    size_t pt_cap;
    double *px, *py;
    unsigned char *inner;

    gj_cells cells;
};

static const gj_param_desc corr_params[] = {
    {"r_max", "largest pair distance counted, also the guard width of the inner region (radii)",
     GJ_PARAM_REAL, 0.0, INFINITY, 1, 1, 20.0, offsetof(gj_corr, r_max), NULL},
    {"bins", "number of equal distance bins on [0, r_max)", GJ_PARAM_INT, 1.0, 1e6, 0, 0, 200.0,
     offsetof(gj_corr, bins), NULL},
    {"x_min", "region: left edge (radii)", GJ_PARAM_REAL, -INFINITY, INFINITY, 1, 1, -100.0,
     offsetof(gj_corr, x_min), NULL},
    {"x_max", "region: right edge (radii)", GJ_PARAM_REAL, -INFINITY, INFINITY, 1, 1, 100.0,
     offsetof(gj_corr, x_max), NULL},
    {"y_min", "region: bottom edge (radii)", GJ_PARAM_REAL, -INFINITY, INFINITY, 1, 1, 400.0,
     offsetof(gj_corr, y_min), NULL},
    {"y_max", "region: top edge (radii)", GJ_PARAM_REAL, -INFINITY, INFINITY, 1, 1, 800.0,
     offsetof(gj_corr, y_max), NULL},
    {"peak_window", "a peak is the largest g(r) within this distance of it (radii)", GJ_PARAM_REAL,
     0.0, INFINITY, 0, 1, 0.5, offsetof(gj_corr, peak_window), NULL},
    {"decay_skip", "leading peaks left out of the decay fit (1: the contact peak)", GJ_PARAM_INT,
     0.0, 1e6, 0, 0, 1.0, offsetof(gj_corr, decay_skip), NULL},
    {"decay_snr", "the decay fit stops at the first peak with g - 1 below snr standard errors",
     GJ_PARAM_REAL, 0.0, INFINITY, 0, 1, 3.0, offsetof(gj_corr, decay_snr), NULL},
};
static const gj_param_table corr_table = {corr_params,
                                          sizeof corr_params / sizeof corr_params[0]};

GJ_API gj_status gj_corr_create(gj_corr **out)
{
    if (out == NULL) return GJ_ERR_NULL;
    *out = NULL;
    gj_corr *h = calloc(1, sizeof *h);
    if (h == NULL) return GJ_ERR_NOMEM;
    gj_object_init(&h->base, &corr_table);
    gj_cells_init(&h->cells);
    *out = h;
    return GJ_OK;
}

GJ_API void gj_corr_destroy(gj_corr *corr)
{
    if (corr == NULL) return;
    free(corr->bin_block);
    free(corr->pt_block);
    gj_cells_free(&corr->cells);
    free(corr);
}

GJ_DEFINE_OBJECT_API(gj_corr, gj_corr)

/* ---- Storage ------------------------------------------------------------ */

/* Room for `bins` bins; the counts are kept when frames are held (the
 * geometry check guarantees bins <= bin_cap then, so no copy is needed). */
static gj_status reserve_bins(gj_corr *h, size_t bins)
{
    if (bins <= h->bin_cap) return GJ_OK;
    void *block = malloc(bins * CORR_BIN_BYTES);
    if (block == NULL)
        return gj_fail(&h->base, GJ_ERR_NOMEM, "out of memory for a histogram of %zu bins", bins);
    free(h->bin_block);
    h->bin_block = block;
    h->bin_cap = bins;
    /* 8-byte members first: every array stays aligned. */
    h->hist = block;
    h->gbuf = (double *)(h->hist + bins);
    h->rbuf = h->gbuf + bins;
    h->sbuf = h->rbuf + bins;
    h->pidx = (size_t *)(h->sbuf + bins);
    return GJ_OK;
}

/* Room for n region centres; the old contents need not survive. */
static gj_status reserve_points(gj_corr *h, size_t n)
{
    if (n <= h->pt_cap) return GJ_OK;
    size_t cap;
    if (gj_grow_capacity(h->pt_cap, n, CORR_POINT_BYTES, &cap) != 0)
        return gj_fail(&h->base, GJ_ERR_NOMEM, "scratch for %zu centres would overflow", n);
    void *block = malloc(cap * CORR_POINT_BYTES);
    if (block == NULL)
        return gj_fail(&h->base, GJ_ERR_NOMEM, "out of memory for the scratch of %zu centres", n);
    free(h->pt_block);
    h->pt_block = block;
    h->pt_cap = cap;
    h->px = block;
    h->py = h->px + cap;
    h->inner = (unsigned char *)(h->py + cap);
    return GJ_OK;
}

/* ---- Checks -------------------------------------------------------------- */

/* r_max and bins may not change under accumulated counts. */
static gj_status check_geometry(const gj_corr *h)
{
    if (h->frames > 0 && ((size_t)h->bins != h->acc_bins || h->r_max != h->acc_rmax))
        return gj_fail(&h->base, GJ_ERR_STATE,
                       "r_max or bins changed (now %s and %zu) since the first frame (%s and %zu): "
                       "call gj_corr_reset() first",
                       GJ_NUM(h->r_max), (size_t)h->bins, GJ_NUM(h->acc_rmax), h->acc_bins);
    return GJ_OK;
}

/* The inner region (shrunk by r_max) must hold something, and the area must
 * be finite for the normalisation. */
static gj_status check_region(gj_corr *h)
{
    double w = h->x_max - h->x_min, t = h->y_max - h->y_min, guard = 2.0 * h->r_max;
    if (!(w > guard && w < INFINITY))
        return gj_fail(&h->base, GJ_ERR_INVALID,
                       "region width x_max - x_min = %s - %s must be finite and > 2 r_max = %s",
                       GJ_NUM(h->x_max), GJ_NUM(h->x_min), GJ_NUM(guard));
    if (!(t > guard && t < INFINITY))
        return gj_fail(&h->base, GJ_ERR_INVALID,
                       "region height y_max - y_min = %s - %s must be finite and > 2 r_max = %s",
                       GJ_NUM(h->y_max), GJ_NUM(h->y_min), GJ_NUM(guard));
    if (!(w * t < INFINITY))
        return gj_fail(&h->base, GJ_ERR_INVALID, "region area %s x %s overflows", GJ_NUM(w),
                       GJ_NUM(t));
    return GJ_OK;
}

static gj_status check_data(const gj_corr *h)
{
    gj_status st = check_geometry(h);
    if (st != GJ_OK) return st;
    if (h->centres == 0 || !(h->pair_norm > 0.0))
        return gj_fail(&h->base, GJ_ERR_STATE,
                       "no pair statistics yet: %zu frames with %llu first centres in the inner "
                       "region (and at least two centres per region) are needed",
                       h->frames, (unsigned long long)h->centres);
    return GJ_OK;
}

/* ---- Accumulation -------------------------------------------------------- */

/* Adds every pair closer than r_max with at least one first centre to the
 * histogram: unordered pairs from the half stencil of cells.c, weighted by
 * the number of their ends in the inner region (ordered pairs). Counting on
 * the fly keeps memory O(centres) where a pair list at r_max = 20 would hold
 * about 200 pairs per centre. Cells are at least r_max wide, so every such
 * pair is in the same or a neighbouring cell. */
static void count_pairs(gj_corr *h, double rmax, size_t bins)
{
    const gj_cells *c = &h->cells;
    const double *x = h->px, *y = h->py;
    const unsigned char *inner = h->inner;
    uint64_t *hist = h->hist;
    const double r2max = rmax * rmax, inv_dr = (double)bins / rmax;
    static const int stencil[5][2] = {{0, 0}, {1, 0}, {-1, 1}, {0, 1}, {1, 1}};
    for (size_t cy = 0; cy < c->ny; cy++)
        for (size_t cx = 0; cx < c->nx; cx++) {
            size_t home = cy * c->nx + cx;
            for (int s = 0; s < 5; s++) {
                long ox = (long)cx + stencil[s][0], oy = (long)cy + stencil[s][1];
                if (ox < 0 || ox >= (long)c->nx || oy >= (long)c->ny) continue;
                size_t other = (size_t)oy * c->nx + (size_t)ox;
                for (size_t a = c->start[home]; a < c->start[home + 1]; a++) {
                    size_t i = c->order[a];
                    size_t b0 = s == 0 ? a + 1 : c->start[other];
                    for (size_t b = b0; b < c->start[other + 1]; b++) {
                        size_t j = c->order[b];
                        unsigned w = (unsigned)inner[i] + inner[j];
                        if (w == 0) continue;
                        double dx = x[j] - x[i], dy = y[j] - y[i], d2 = dx * dx + dy * dy;
                        if (!(d2 < r2max)) continue;
                        size_t k = (size_t)(sqrt(d2) * inv_dr);
                        hist[k < bins ? k : bins - 1] += w;
                    }
                }
            }
        }
}

/* One frame of n points; the arrays are checked finite by the caller. */
static gj_status accumulate(gj_corr *h, size_t n, const double *x, const double *y)
{
    gj_status st = check_geometry(h);
    if (st == GJ_OK) st = check_region(h);
    if (st != GJ_OK) return st;
    const size_t bins = (size_t)h->bins;
    const double rmax = h->r_max;
    const double x0 = h->x_min, x1 = h->x_max, y0 = h->y_min, y1 = h->y_max;
    size_t m = 0;
    for (size_t k = 0; k < n; k++)
        if (x[k] >= x0 && x[k] <= x1 && y[k] >= y0 && y[k] <= y1) m++;
    /* Every allocation happens before the counts change. */
    st = reserve_bins(h, bins);
    if (st == GJ_OK) st = reserve_points(h, m);
    if (st != GJ_OK) return st;
    size_t inner = 0;
    for (size_t k = 0, p = 0; k < n; k++) {
        if (!(x[k] >= x0 && x[k] <= x1 && y[k] >= y0 && y[k] <= y1)) continue;
        h->px[p] = x[k];
        h->py[p] = y[k];
        h->inner[p] = x[k] >= x0 + rmax && x[k] <= x1 - rmax && y[k] >= y0 + rmax &&
                      y[k] <= y1 - rmax;
        inner += h->inner[p];
        p++;
    }
    if (gj_cells_build(&h->cells, m, h->px, h->py, rmax, 0.0, 0.0) != GJ_OK)
        return gj_fail(&h->base, GJ_ERR_NOMEM, "out of memory for the cell grid of %zu centres", m);
    if (h->frames == 0) {
        memset(h->hist, 0, bins * sizeof *h->hist);
        h->acc_bins = bins;
        h->acc_rmax = rmax;
        h->centres = 0;
        h->pair_norm = 0.0;
    }
    count_pairs(h, rmax, bins);
    h->frames++;
    h->centres += inner;
    if (m > 1) h->pair_norm += (double)inner * ((double)(m - 1) / ((x1 - x0) * (y1 - y0)));
    return GJ_OK;
}

GJ_API gj_status gj_corr_accumulate(gj_corr *corr, const gj_grains *grains)
{
    GJ_CHECK_HANDLE(corr);
    GJ_CHECK_PTR(&corr->base, grains);
    /* The grains' invariants guarantee finite coordinates. */
    return accumulate(corr, grains->count, grains->x, grains->y);
}

GJ_API gj_status gj_corr_accumulate_array(gj_corr *corr, size_t n, const double *x,
                                           const double *y)
{
    GJ_CHECK_HANDLE(corr);
    GJ_CHECK_COUNT(&corr->base, n, sizeof(double));
    GJ_CHECK_PTR(&corr->base, x);
    GJ_CHECK_PTR(&corr->base, y);
    for (size_t k = 0; k < n; k++) {
        if (!isfinite(x[k]))
            return gj_fail(&corr->base, GJ_ERR_INVALID, "x[%zu] must be finite, got %s", k,
                           GJ_NUM(x[k]));
        if (!isfinite(y[k]))
            return gj_fail(&corr->base, GJ_ERR_INVALID, "y[%zu] must be finite, got %s", k,
                           GJ_NUM(y[k]));
    }
    return accumulate(corr, n, x, y);
}

GJ_API gj_status gj_corr_frame_count(const gj_corr *corr, size_t *frames, uint64_t *centres)
{
    GJ_OUT_ZERO(frames);
    GJ_OUT_ZERO(centres);
    GJ_CHECK_HANDLE(corr);
    if (frames != NULL) *frames = corr->frames;
    if (centres != NULL) *centres = corr->centres;
    return GJ_OK;
}

GJ_API gj_status gj_corr_reset(gj_corr *corr)
{
    GJ_CHECK_HANDLE(corr);
    corr->frames = 0;
    corr->centres = 0;
    corr->pair_norm = 0.0;
    return GJ_OK;
}

/* ---- Results ------------------------------------------------------------- */

/* Bin geometry in force: the first frame's, or the parameters' before it. */
static size_t nbins(const gj_corr *h)
{
    return h->frames > 0 ? h->acc_bins : (size_t)h->bins;
}

static double bin_width(const gj_corr *h)
{
    return (h->frames > 0 ? h->acc_rmax : h->r_max) / (double)nbins(h);
}

/* g, r and the Poisson error of g of every bin into the bin block. */
static void fill_g(const gj_corr *h)
{
    const size_t bins = h->acc_bins;
    const double dr = bin_width(h);
    for (size_t k = 0; k < bins; k++) {
        double hk = (double)h->hist[k];
        double g = hk / (h->pair_norm * GJ_PI * (double)(2 * k + 1) * dr * dr);
        h->rbuf[k] = ((double)k + 0.5) * dr;
        h->gbuf[k] = g;
        h->sbuf[k] = hk > 0.0 ? g / sqrt(hk) : 0.0;
    }
}

GJ_API gj_status gj_corr_result(const gj_corr *corr, const char *name, size_t n, double *out)
{
    GJ_CHECK_HANDLE(corr);
    GJ_CHECK_PTR(&corr->base, name);
    GJ_CHECK_PTR(&corr->base, out);
    enum { R, COUNT, C, G } what;
    if (strcmp(name, "r") == 0) what = R;
    else if (strcmp(name, "count") == 0) what = COUNT;
    else if (strcmp(name, "C") == 0) what = C;
    else if (strcmp(name, "g") == 0) what = G;
    else
        return gj_fail(&corr->base, GJ_ERR_UNKNOWN_PARAM,
                       "no result named '%.64s' (r, count, C, g)", name);
    gj_status st = check_geometry(corr);
    if (st == GJ_OK && (what == C || what == G)) st = check_data(corr);
    if (st != GJ_OK) return st;
    const size_t bins = nbins(corr);
    if (n < bins)
        return gj_fail(&corr->base, GJ_ERR_SIZE, "n must be >= bins = %zu, got %zu", bins, n);
    const double dr = bin_width(corr);
    for (size_t k = 0; k < bins; k++) {
        double rk = ((double)k + 0.5) * dr;
        double hk = corr->frames > 0 ? (double)corr->hist[k] : 0.0;
        switch (what) {
        case R: out[k] = rk; break;
        case COUNT: out[k] = hk; break;
        case C: out[k] = hk / ((double)corr->centres * dr * rk); break;
        case G:
            out[k] = hk / (corr->pair_norm * GJ_PI * (double)(2 * k + 1) * dr * dr);
            break;
        }
    }
    return GJ_OK;
}

/* ---- Peaks --------------------------------------------------------------- */

/* Whether bin k of (r, g) is a peak (definition in corr.h). */
static int is_peak(const double *r, const double *g, size_t nr, size_t k, double window)
{
    if (k == 0 || k + 1 >= nr) return 0;
    if (!(g[k] - 1.0 > 0.0 && g[k] > g[k - 1] && g[k] >= g[k + 1])) return 0;
    /* Earlier values must be strictly lower, later ones not higher: of a
     * plateau, the first point is the peak. */
    for (size_t j = k - 1; j < k && r[k] - r[j] <= window; j--)
        if (g[j] >= g[k]) return 0;
    for (size_t j = k + 1; j < nr && r[j] - r[k] <= window; j++)
        if (g[j] > g[k]) return 0;
    return 1;
}

/* Indices of the peaks of (r, g), at most `max` stored in idx (may be NULL
 * when max is 0); returns how many there are. */
static size_t find_peaks(const double *r, const double *g, size_t nr, double window, size_t max,
                         size_t *idx)
{
    size_t found = 0;
    for (size_t k = 1; k + 1 < nr; k++) {
        if (!is_peak(r, g, nr, k, window)) continue;
        if (found < max) idx[found] = k;
        found++;
    }
    return found;
}

GJ_API gj_status gj_corr_peaks(const gj_corr *corr, size_t n, double *r_peak, double *g_peak,
                               size_t *npeaks)
{
    GJ_OUT_ZERO(npeaks);
    GJ_CHECK_HANDLE(corr);
    GJ_CHECK_PTR(&corr->base, npeaks);
    if (n > 0) {
        GJ_CHECK_PTR(&corr->base, r_peak);
        GJ_CHECK_PTR(&corr->base, g_peak);
    }
    gj_status st = check_data(corr);
    if (st != GJ_OK) return st;
    fill_g(corr);
    size_t bins = corr->acc_bins;
    size_t found = find_peaks(corr->rbuf, corr->gbuf, bins, corr->peak_window, bins, corr->pidx);
    for (size_t p = 0; p < found && p < n; p++) {
        r_peak[p] = corr->rbuf[corr->pidx[p]];
        g_peak[p] = corr->gbuf[corr->pidx[p]];
    }
    *npeaks = found;
    return GJ_OK;
}

GJ_API gj_status gj_corr_find_peaks(const gj_corr *corr, size_t nr, const double *r, const double *g,
                                    size_t n, double *r_peak, double *g_peak, size_t *npeaks)
{
    GJ_OUT_ZERO(npeaks);
    GJ_CHECK_HANDLE(corr);
    GJ_CHECK_COUNT(&corr->base, nr, sizeof(double));
    GJ_CHECK_PTR(&corr->base, r);
    GJ_CHECK_PTR(&corr->base, g);
    GJ_CHECK_PTR(&corr->base, npeaks);
    if (n > 0) {
        GJ_CHECK_PTR(&corr->base, r_peak);
        GJ_CHECK_PTR(&corr->base, g_peak);
    }
    if (nr < 3) return gj_fail(&corr->base, GJ_ERR_SIZE, "nr must be >= 3, got %zu", nr);
    for (size_t k = 0; k < nr; k++) {
        if (!isfinite(r[k]))
            return gj_fail(&corr->base, GJ_ERR_INVALID, "r[%zu] must be finite, got %s", k,
                           GJ_NUM(r[k]));
        if (!isfinite(g[k]))
            return gj_fail(&corr->base, GJ_ERR_INVALID, "g[%zu] must be finite, got %s", k,
                           GJ_NUM(g[k]));
        if (k > 0 && !(r[k] > r[k - 1]))
            return gj_fail(&corr->base, GJ_ERR_INVALID,
                           "r must increase strictly: r[%zu] = %s after r[%zu] = %s", k,
                           GJ_NUM(r[k]), k - 1, GJ_NUM(r[k - 1]));
    }
    /* Peak positions go straight to the caller: no index buffer. */
    size_t found = 0;
    for (size_t k = 1; k + 1 < nr; k++) {
        if (!is_peak(r, g, nr, k, corr->peak_window)) continue;
        if (found < n) {
            r_peak[found] = r[k];
            g_peak[found] = g[k];
        }
        found++;
    }
    *npeaks = found;
    return GJ_OK;
}

/* ---- Decay fit ----------------------------------------------------------- */

/* Weighted straight line ln(g - 1) = ln A - r / ell through points
 * idx[first .. n) (idx NULL: the identity) of (r, g, sigma). */
static gj_status fit_decay(const gj_corr *h, size_t n, const double *r, const double *g,
                           const double *sigma, const size_t *idx, double *ell, double *ell_err,
                           double *amplitude, size_t *used)
{
    const size_t skip = (size_t)h->decay_skip;
    const double snr = h->decay_snr;
    size_t end = skip;
    while (end < n) {
        size_t k = idx ? idx[end] : end;
        double height = g[k] - 1.0;
        if (!(height > 0.0) || (sigma != NULL && !(height >= snr * sigma[k]))) break;
        end++;
    }
    size_t m = end > skip ? end - skip : 0, need = sigma != NULL ? 2 : 3;
    if (m < need)
        return gj_fail(&h->base, GJ_ERR_STATE,
                       "the decay fit needs at least %zu usable peaks, has %zu (of %zu peaks, "
                       "decay_skip = %zu, decay_snr = %s)",
                       need, m, n, skip, GJ_NUM(snr));
    /* Weighted centring: no normal equations, so no cancellation. */
    double sw = 0.0, sx = 0.0, sy = 0.0;
    for (size_t p = skip; p < end; p++) {
        size_t k = idx ? idx[p] : p;
        double height = g[k] - 1.0, w = sigma ? (height / sigma[k]) * (height / sigma[k]) : 1.0;
        sw += w;
        sx += w * r[k];
        sy += w * log(height);
    }
    double xm = sx / sw, ym = sy / sw, sxx = 0.0, sxy = 0.0;
    for (size_t p = skip; p < end; p++) {
        size_t k = idx ? idx[p] : p;
        double height = g[k] - 1.0, w = sigma ? (height / sigma[k]) * (height / sigma[k]) : 1.0;
        sxx += w * (r[k] - xm) * (r[k] - xm);
        sxy += w * (r[k] - xm) * (log(height) - ym);
    }
    double slope = sxy / sxx, icpt = ym - slope * xm, chi2 = 0.0;
    for (size_t p = skip; p < end; p++) {
        size_t k = idx ? idx[p] : p;
        double height = g[k] - 1.0, w = sigma ? (height / sigma[k]) * (height / sigma[k]) : 1.0;
        double res = log(height) - icpt - slope * r[k];
        chi2 += w * res * res;
    }
    if (!(isfinite(slope) && isfinite(icpt) && isfinite(chi2) && sxx > 0.0))
        return gj_fail(&h->base, GJ_ERR_NUMERIC,
                       "the decay fit over %zu peaks overflowed (slope %.3g, intercept %.3g)", m,
                       slope, icpt);
    if (!(slope < 0.0))
        return gj_fail(&h->base, GJ_ERR_STATE,
                       "the %zu fitted peak heights do not decay: slope of ln(g - 1) is %s", m,
                       GJ_NUM(slope));
    /* Absolute errors, scaled up by the Birge ratio when the scatter says
     * they are too small; equal weights take the scatter alone. */
    double dof = (double)m - 2.0, var = 1.0 / sxx;
    if (sigma == NULL) var *= chi2 / dof;
    else if (dof > 0.0 && chi2 > dof) var *= chi2 / dof;
    double a = exp(icpt);
    if (!isfinite(a))
        return gj_fail(&h->base, GJ_ERR_NUMERIC, "the decay amplitude exp(%s) overflows",
                       GJ_NUM(icpt));
    *ell = -1.0 / slope;
    if (ell_err != NULL) *ell_err = sqrt(var) / (slope * slope);
    if (amplitude != NULL) *amplitude = a;
    if (used != NULL) *used = m;
    return GJ_OK;
}

GJ_API gj_status gj_corr_decay(const gj_corr *corr, double *ell, double *ell_err, double *amplitude,
                               size_t *used)
{
    GJ_OUT_NAN(ell);
    GJ_OUT_NAN(ell_err);
    GJ_OUT_NAN(amplitude);
    GJ_OUT_ZERO(used);
    GJ_CHECK_HANDLE(corr);
    GJ_CHECK_PTR(&corr->base, ell);
    gj_status st = check_data(corr);
    if (st != GJ_OK) return st;
    fill_g(corr);
    size_t bins = corr->acc_bins;
    size_t found = find_peaks(corr->rbuf, corr->gbuf, bins, corr->peak_window, bins, corr->pidx);
    return fit_decay(corr, found, corr->rbuf, corr->gbuf, corr->sbuf, corr->pidx, ell, ell_err,
                     amplitude, used);
}

GJ_API gj_status gj_corr_fit_decay(const gj_corr *corr, size_t n, const double *r_peak,
                                   const double *g_peak, const double *sigma, double *ell,
                                   double *ell_err, double *amplitude, size_t *used)
{
    GJ_OUT_NAN(ell);
    GJ_OUT_NAN(ell_err);
    GJ_OUT_NAN(amplitude);
    GJ_OUT_ZERO(used);
    GJ_CHECK_HANDLE(corr);
    GJ_CHECK_COUNT(&corr->base, n, sizeof(double));
    GJ_CHECK_PTR(&corr->base, r_peak);
    GJ_CHECK_PTR(&corr->base, g_peak);
    GJ_CHECK_PTR(&corr->base, ell);
    for (size_t k = 0; k < n; k++) {
        if (!isfinite(r_peak[k]))
            return gj_fail(&corr->base, GJ_ERR_INVALID, "r_peak[%zu] must be finite, got %s", k,
                           GJ_NUM(r_peak[k]));
        if (k > 0 && !(r_peak[k] > r_peak[k - 1]))
            return gj_fail(&corr->base, GJ_ERR_INVALID,
                           "r_peak must increase strictly: r_peak[%zu] = %s after %s", k,
                           GJ_NUM(r_peak[k]), GJ_NUM(r_peak[k - 1]));
        if (!isfinite(g_peak[k]))
            return gj_fail(&corr->base, GJ_ERR_INVALID, "g_peak[%zu] must be finite, got %s", k,
                           GJ_NUM(g_peak[k]));
        if (sigma != NULL && !(sigma[k] > 0.0 && sigma[k] < INFINITY))
            return gj_fail(&corr->base, GJ_ERR_INVALID,
                           "sigma[%zu] must be finite and > 0, got %s", k, GJ_NUM(sigma[k]));
    }
    return fit_decay(corr, n, r_peak, g_peak, sigma, NULL, ell, ell_err, amplitude, used);
}

/* ---- Checkpoint (base/ckpt_format.h) ------------------------------------------------- */

void gj_corr_ckpt_save(const gj_corr *h, gj_ckw *w)
{
    gj_ckw_params(w, &h->base);
    gj_ckw_u64(w, h->frames);
    if (h->frames == 0) return; /* the counts and norms start afresh */
    gj_ckw_u64(w, h->acc_bins);
    gj_ckw_f64(w, h->acc_rmax);
    gj_ckw_u64(w, h->centres);
    gj_ckw_f64(w, h->pair_norm);
    for (size_t k = 0; k < h->acc_bins; k++) gj_ckw_u64(w, h->hist[k]);
}

static gj_status load_counts(gj_ckr *r, gj_corr *h)
{
    size_t bins;
    gj_status st = gj_ckr_size(r, "bins of the counts", &bins);
    if (st == GJ_OK) st = gj_ckr_finite(r, "r_max of the counts", &h->acc_rmax);
    if (st == GJ_OK) st = gj_ckr_u64(r, "centres", &h->centres);
    if (st == GJ_OK) st = gj_ckr_nonneg(r, "pair norm", &h->pair_norm);
    if (st != GJ_OK) return st;
    /* The bounds of the "bins" and "r_max" parameters. */
    if (bins < 1 || bins > 1000000)
        return gj_ckr_fail(r, GJ_ERR_PARSE, "bins of the counts must be in [1, 1e6], got %zu",
                           bins);
    if (!(h->acc_rmax > 0.0))
        return gj_ckr_fail(r, GJ_ERR_PARSE, "r_max of the counts must be > 0, got %s",
                           GJ_NUM(h->acc_rmax));
    if (bins > (r->size - r->pos) / 8)
        return gj_ckr_fail(r, GJ_ERR_PARSE, "truncated: %zu counts need %zu bytes, %zu left",
                           bins, bins * 8, r->size - r->pos);
    if (reserve_bins(h, bins) != GJ_OK) return gj_ckr_nomem(r, "the pair counts");
    h->acc_bins = bins;
    for (size_t k = 0; k < bins && st == GJ_OK; k++) st = gj_ckr_u64(r, "pair count", &h->hist[k]);
    return st;
}

gj_status gj_corr_ckpt_load(gj_ckr *r, gj_corr **out)
{
    *out = NULL;
    gj_corr *h;
    if (gj_corr_create(&h) != GJ_OK) return gj_ckr_nomem(r, "a corr handle");
    size_t frames = 0;
    gj_status st = gj_ckr_params(r, &h->base);
    if (st == GJ_OK) st = gj_ckr_size(r, "frames", &frames);
    if (st == GJ_OK && frames > 0) st = load_counts(r, h);
    if (st == GJ_OK) st = gj_ckr_end(r);
    if (st != GJ_OK) {
        gj_corr_destroy(h);
        return st;
    }
    h->frames = frames;
    *out = h;
    return GJ_OK;
}

void gj_corr_ckpt_swap(gj_corr *live, gj_corr *staged)
{
    gj_corr t = *live;
    *live = *staged;
    *staged = t;
}

/* Time-averaged fields on a grid, the paper's velocity profiles and the
 * deadzone fits. Definitions: include/granjet/field.h, doc/analysis.md.
 * Plain libm only (no GSL, so no error handler). Reads grains through the
 * private layout and never writes them. */
#include "granjet/field.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "engine/grains_internal.h"
#include "base/mathconst.h"
#include "analysis/ckpt_sections.h"
#include "base/object.h"

/* Per-cell sums over all frames, one array of ncells each. */
enum { SUM_M, SUM_MVX, SUM_MVY, SUM_ML1, SUM_AREA, SUM_COUNT, NSUMS };

struct gj_field {
    gj_object base;
    double x_min, x_max, y_min, y_max, nx, ny;
    double centre_x, target_half_width, target_top_y, u0, moving_threshold, fit_fraction;
    double decay_model;
    size_t frames;
    /* The grid the block was sized for; the geometry cannot change while
     * frames > 0, so these match the parameters whenever sums are held. */
    size_t ncells, nrows;
    double *block;
    double *sum[NSUMS];
    double *line_h, *line_s; /* nrows each: the centre line for the deadzone */
};

static const char *const field_models[] = {"creep", "saturating", NULL};

static const gj_param_desc field_params[] = {
    {"x_min", "left edge of the grid region (mean radii); must be < x_max", GJ_PARAM_REAL,
     -INFINITY, INFINITY, 1, 1, -100.0, offsetof(gj_field, x_min), NULL},
    {"x_max", "right edge of the grid region (mean radii); must be > x_min", GJ_PARAM_REAL,
     -INFINITY, INFINITY, 1, 1, 100.0, offsetof(gj_field, x_max), NULL},
    {"y_min", "lower edge of the grid region (mean radii); must be < y_max", GJ_PARAM_REAL,
     -INFINITY, INFINITY, 1, 1, 50.0, offsetof(gj_field, y_min), NULL},
    {"y_max", "upper edge of the grid region (mean radii); must be > y_min", GJ_PARAM_REAL,
     -INFINITY, INFINITY, 1, 1, 250.0, offsetof(gj_field, y_max), NULL},
    {"nx", "number of cells along x", GJ_PARAM_INT, 1.0, 65536.0, 0, 0, 50.0,
     offsetof(gj_field, nx), NULL},
    {"ny", "number of cells along y", GJ_PARAM_INT, 1.0, 65536.0, 0, 0, 50.0,
     offsetof(gj_field, ny), NULL},
    {"centre_x", "x of the jet axis: the longitudinal profile and the deadzone are read there",
     GJ_PARAM_REAL, -INFINITY, INFINITY, 1, 1, 0.0, offsetof(gj_field, centre_x), NULL},
    {"target_half_width", "D_t / 2: the transverse profile is read at centre_x + D_t / 4",
     GJ_PARAM_REAL, 0.0, INFINITY, 1, 1, 50.0, offsetof(gj_field, target_half_width), NULL},
    {"target_top_y", "y of the target's upstream face, where the height h is 0 (jet moves in -y)",
     GJ_PARAM_REAL, -INFINITY, INFINITY, 1, 1, 50.0, offsetof(gj_field, target_top_y), NULL},
    {"u0", "jet speed U0, the scale of moving_threshold and fit_fraction", GJ_PARAM_REAL, 0.0,
     INFINITY, 1, 1, 1.0, offsetof(gj_field, u0), NULL},
    {"moving_threshold", "the centre line is dead where its L1 speed < moving_threshold * u0",
     GJ_PARAM_REAL, 0.0, 1.0, 1, 1, 0.1, offsetof(gj_field, moving_threshold), NULL},
    {"fit_fraction", "the decay fit ends at the first row whose speed reaches fit_fraction * u0",
     GJ_PARAM_REAL, 0.0, 1.0, 1, 0, 0.5, offsetof(gj_field, fit_fraction), NULL},
    {"decay_model", "exponential law of the deadzone fit: creep A exp(h/ell) or saturating",
     GJ_PARAM_CHOICE, 0.0, 1.0, 0, 0, GJ_FIELD_CREEP, offsetof(gj_field, decay_model),
     field_models},
};
static const gj_param_table field_table = {field_params,
                                           sizeof field_params / sizeof field_params[0]};

GJ_API gj_status gj_field_create(gj_field **out)
{
    if (out == NULL) return GJ_ERR_NULL;
    *out = NULL;
    gj_field *h = malloc(sizeof *h);
    if (h == NULL) return GJ_ERR_NOMEM;
    memset(h, 0, sizeof *h);
    gj_object_init(&h->base, &field_table);
    *out = h;
    return GJ_OK;
}

GJ_API void gj_field_destroy(gj_field *field)
{
    if (field == NULL) return;
    free(field->block);
    free(field);
}

/* ---- Parameters: the generic ones, except that the grid geometry is
 * frozen while sums are held (they would belong to another grid). --------- */

static int is_geometry(const char *name)
{
    static const char *const geometry[] = {"x_min", "x_max", "y_min", "y_max", "nx", "ny"};
    for (size_t i = 0; i < sizeof geometry / sizeof geometry[0]; i++)
        if (strcmp(name, geometry[i]) == 0) return 1;
    return 0;
}

/* GJ_OK if `name` may take `value` now; a no-op change is always allowed. */
static gj_status check_frozen(gj_field *h, const char *name, double value)
{
    char state[120];
    snprintf(state, sizeof state, "%zu frames are accumulated on this grid (it is grid geometry)",
             h->frames);
    return gj_object_check_frozen(&h->base, name, value,
                                  h->frames > 0 && name != NULL && is_geometry(name), state,
                                  "call gj_field_reset() before changing it to");
}

GJ_DEFINE_FROZEN_SETTERS(gj_field, gj_field, check_frozen)
GJ_DEFINE_OBJECT_QUERIES(gj_field, gj_field)

/* ---- Grid ---------------------------------------------------------------- */

typedef struct {
    size_t nx, ny, ncells;
    double dx, dy;
} grid;

/* The grid of the current parameters, checked. */
static gj_status get_grid(const gj_field *h, grid *gr)
{
    if (!(h->x_min < h->x_max))
        return gj_fail(&h->base, GJ_ERR_INVALID, "x_min must be < x_max, got x_min = %s, x_max = %s",
                       GJ_NUM(h->x_min), GJ_NUM(h->x_max));
    if (!(h->y_min < h->y_max))
        return gj_fail(&h->base, GJ_ERR_INVALID, "y_min must be < y_max, got y_min = %s, y_max = %s",
                       GJ_NUM(h->y_min), GJ_NUM(h->y_max));
    double wx = h->x_max - h->x_min, wy = h->y_max - h->y_min;
    if (!isfinite(wx) || !isfinite(wy))
        return gj_fail(&h->base, GJ_ERR_INVALID, "the region's width %s or height %s is not finite",
                       GJ_NUM(wx), GJ_NUM(wy));
    /* In double: nx * ny cannot overflow there (both <= 65536). */
    double cells = h->nx * h->ny;
    if (cells > (double)GJ_FIELD_MAX_CELLS)
        return gj_fail(&h->base, GJ_ERR_SIZE,
                       "nx * ny = %s * %s = %s cells exceeds the limit of %d", GJ_NUM(h->nx),
                       GJ_NUM(h->ny), GJ_NUM(cells), GJ_FIELD_MAX_CELLS);
    gr->nx = (size_t)h->nx;
    gr->ny = (size_t)h->ny;
    gr->ncells = gr->nx * gr->ny;
    gr->dx = wx / h->nx;
    gr->dy = wy / h->ny;
    return GJ_OK;
}

/* A block for the grid, zeroed; the old one is kept if it fits exactly.
 * Called with frames == 0 only. */
static gj_status ensure_block(gj_field *h, const grid *gr)
{
    if (h->block != NULL && h->ncells == gr->ncells && h->nrows == gr->ny) return GJ_OK;
    /* GJ_FIELD_MAX_CELLS keeps this product far from overflowing. */
    size_t total = NSUMS * gr->ncells + 2 * gr->ny;
    double *b = calloc(total, sizeof *b);
    if (b == NULL)
        return gj_fail(&h->base, GJ_ERR_NOMEM, "out of memory allocating the grid of %zu x %zu cells",
                       gr->nx, gr->ny);
    free(h->block);
    h->block = b;
    h->ncells = gr->ncells;
    h->nrows = gr->ny;
    for (int k = 0; k < NSUMS; k++) h->sum[k] = b + (size_t)k * gr->ncells;
    h->line_h = b + NSUMS * gr->ncells;
    h->line_s = h->line_h + gr->ny;
    return GJ_OK;
}

/* Cell index along one axis of a coordinate known to be in [lo, hi). */
static size_t cell_of(double v, double lo, double d, size_t n)
{
    size_t i = (size_t)((v - lo) / d);
    return i < n ? i : n - 1; /* rounding just below hi */
}

GJ_API gj_status gj_field_accumulate(gj_field *field, const gj_grains *grains)
{
    GJ_CHECK_HANDLE(field);
    GJ_CHECK_PTR(&field->base, grains);
    grid gr;
    gj_status st = get_grid(field, &gr);
    if (st == GJ_OK && field->frames == 0) st = ensure_block(field, &gr);
    if (st != GJ_OK) return st;
    const gj_grains *g = grains;
    const double x0 = field->x_min, x1 = field->x_max, y0 = field->y_min, y1 = field->y_max;
    double *sm = field->sum[SUM_M], *svx = field->sum[SUM_MVX], *svy = field->sum[SUM_MVY];
    double *sl1 = field->sum[SUM_ML1], *sa = field->sum[SUM_AREA], *sc = field->sum[SUM_COUNT];
    for (size_t i = 0; i < g->count; i++) {
        double x = g->x[i], y = g->y[i];
        if (!(x >= x0 && x < x1 && y >= y0 && y < y1)) continue;
        size_t k = cell_of(y, y0, gr.dy, gr.ny) * gr.nx + cell_of(x, x0, gr.dx, gr.nx);
        /* Frozen grains hold vx = vy = 0 exactly (grains_internal.h) and
         * their own finite mass: they count as resting material. */
        double m = g->m[i], vx = g->vx[i], vy = g->vy[i], r = g->r[i];
        sm[k] += m;
        svx[k] += m * vx;
        svy[k] += m * vy;
        sl1[k] += m * (fabs(vx) + fabs(vy));
        sa[k] += GJ_PI * r * r;
        sc[k] += 1.0;
    }
    field->frames++;
    return GJ_OK;
}

GJ_API gj_status gj_field_frame_count(const gj_field *field, size_t *frames)
{
    GJ_OUT_ZERO(frames);
    GJ_CHECK_HANDLE(field);
    GJ_CHECK_PTR(&field->base, frames);
    *frames = field->frames;
    return GJ_OK;
}

GJ_API gj_status gj_field_reset(gj_field *field)
{
    GJ_CHECK_HANDLE(field);
    if (field->block != NULL)
        memset(field->block, 0, (NSUMS * field->ncells + 2 * field->nrows) * sizeof *field->block);
    field->frames = 0;
    return GJ_OK;
}

/* ---- Reading ------------------------------------------------------------- */

static gj_status need_frames(const gj_field *h, grid *gr)
{
    if (h->frames == 0)
        return gj_fail(&h->base, GJ_ERR_STATE, "no frame accumulated yet (gj_field_accumulate())");
    return get_grid(h, gr); /* cannot fail: the geometry is frozen since the first frame */
}

static double cell_mean(const gj_field *h, int which, size_t k)
{
    double m = h->sum[SUM_M][k];
    return m > 0.0 ? h->sum[which][k] / m : NAN;
}

GJ_API gj_status gj_field_result(const gj_field *field, const char *name, size_t n, double *out)
{
    GJ_CHECK_HANDLE(field);
    GJ_CHECK_PTR(&field->base, name);
    GJ_CHECK_PTR(&field->base, out);
    static const char *const names[] = {"vx", "vy", "speed_l1", "grain_speed_l1", "phi",
                                        "samples"};
    size_t which = 0, nnames = sizeof names / sizeof names[0];
    while (which < nnames && strcmp(name, names[which]) != 0) which++;
    if (which == nnames)
        return gj_fail(&field->base, GJ_ERR_UNKNOWN_PARAM,
                       "no field named '%.64s' (vx, vy, speed_l1, grain_speed_l1, phi, samples)",
                       name);
    grid gr;
    gj_status st = need_frames(field, &gr);
    if (st != GJ_OK) return st;
    if (n < gr.ncells)
        return gj_fail(&field->base, GJ_ERR_SIZE, "n = %zu is too small for %zu x %zu = %zu cells",
                       n, gr.nx, gr.ny, gr.ncells);
    const double area = gr.dx * gr.dy * (double)field->frames;
    for (size_t k = 0; k < gr.ncells; k++) {
        double v;
        switch (which) {
        case 0: v = cell_mean(field, SUM_MVX, k); break;
        case 1: v = cell_mean(field, SUM_MVY, k); break;
        case 2: v = fabs(cell_mean(field, SUM_MVX, k)) + fabs(cell_mean(field, SUM_MVY, k)); break;
        case 3: v = cell_mean(field, SUM_ML1, k); break;
        case 4: v = field->sum[SUM_AREA][k] / area; break;
        default: v = field->sum[SUM_COUNT][k]; break;
        }
        out[k] = v;
    }
    return GJ_OK;
}

static gj_status cell_centres(const gj_field *h, size_t n, double *out, int along_y)
{
    GJ_CHECK_HANDLE(h);
    GJ_CHECK_PTR(&h->base, out);
    grid gr;
    gj_status st = get_grid(h, &gr);
    if (st != GJ_OK) return st;
    size_t m = along_y ? gr.ny : gr.nx;
    if (n < m)
        return gj_fail(&h->base, GJ_ERR_SIZE, "n = %zu is too small for %zu cell %s", n, m,
                       along_y ? "rows" : "columns");
    double lo = along_y ? h->y_min : h->x_min, d = along_y ? gr.dy : gr.dx;
    for (size_t i = 0; i < m; i++) out[i] = lo + ((double)i + 0.5) * d;
    return GJ_OK;
}

GJ_API gj_status gj_field_cell_x(const gj_field *field, size_t n, double *out)
{
    return cell_centres(field, n, out, 0);
}

GJ_API gj_status gj_field_cell_y(const gj_field *field, size_t n, double *out)
{
    return cell_centres(field, n, out, 1);
}

/* Interpolation on the vertical line x = X: columns c0, c0 + 1 with weight w
 * on the second (w = 0: c0 alone, so an empty neighbour does not matter). */
typedef struct {
    size_t c0;
    double w;
} line_pos;

static gj_status locate_line(const gj_field *h, const grid *gr, double X, const char *what, line_pos *p)
{
    if (!(X >= h->x_min && X <= h->x_max))
        return gj_fail(&h->base, GJ_ERR_RANGE, "the %s x = %s lies outside [x_min, x_max] = [%s, %s]",
                       what, GJ_NUM(X), GJ_NUM(h->x_min), GJ_NUM(h->x_max));
    double u = (X - h->x_min) / gr->dx - 0.5; /* in units of columns, 0 at the first centre */
    if (u <= 0.0) {
        *p = (line_pos){0, 0.0};
    } else if (u >= (double)(gr->nx - 1)) {
        *p = (line_pos){gr->nx - 1, 0.0};
    } else {
        double f = floor(u);
        *p = (line_pos){(size_t)f, u - f};
    }
    return GJ_OK;
}

static double line_mean(const gj_field *h, const grid *gr, const line_pos *p, size_t row, int which)
{
    size_t k = row * gr->nx + p->c0;
    double a = cell_mean(h, which, k);
    if (p->w == 0.0) return a;
    return (1.0 - p->w) * a + p->w * cell_mean(h, which, k + 1);
}

GJ_API gj_status gj_field_profile(const gj_field *field, const char *which, size_t n, double *coord,
                                  double *value, size_t *written)
{
    GJ_OUT_ZERO(written);
    GJ_CHECK_HANDLE(field);
    GJ_CHECK_PTR(&field->base, which);
    GJ_CHECK_PTR(&field->base, coord);
    GJ_CHECK_PTR(&field->base, value);
    int transverse;
    if (strcmp(which, "transverse") == 0)
        transverse = 1;
    else if (strcmp(which, "longitudinal") == 0)
        transverse = 0;
    else
        return gj_fail(&field->base, GJ_ERR_UNKNOWN_PARAM,
                       "no profile named '%.64s' (transverse, longitudinal)", which);
    grid gr;
    gj_status st = need_frames(field, &gr);
    if (st != GJ_OK) return st;
    if (n < gr.ny)
        return gj_fail(&field->base, GJ_ERR_SIZE, "n = %zu is too small for %zu cell rows", n,
                       gr.ny);
    /* 0.25 D_t = half of D_t / 2 from the centre line. */
    double X = transverse ? field->centre_x + 0.5 * field->target_half_width : field->centre_x;
    line_pos p;
    st = locate_line(field, &gr, X, transverse ? "transverse profile line" : "centre line", &p);
    if (st != GJ_OK) return st;
    for (size_t j = 0; j < gr.ny; j++) {
        coord[j] = field->y_min + ((double)j + 0.5) * gr.dy;
        value[j] = line_mean(field, &gr, &p, j, transverse ? SUM_MVX : SUM_MVY);
    }
    if (written != NULL) *written = gr.ny;
    return GJ_OK;
}

/* ---- Deadzone ------------------------------------------------------------ */

typedef struct {
    double height, fit_height, fit_points;
    double ell, ell_err, amplitude, amplitude_err;
    double slope, slope_err, rms_exp, rms_lin, law;
} deadzone;

/* The exponential law's shape f(h; ell) with its amplitude factored out, and
 * df/dell. The creep law is normalised at the top of the fit range, h_top,
 * so that exp never overflows whatever ell the scan tries. */
static void shape(int model, double h, double h_top, double ell, double *f, double *df)
{
    if (model == GJ_FIELD_CREEP) {
        double e = exp((h - h_top) / ell);
        *f = e;
        *df = -e * (h - h_top) / (ell * ell);
    } else {
        double e = exp(-h / ell);
        *f = -expm1(-h / ell);
        *df = -e * h / (ell * ell);
    }
}

/* Least-squares amplitude for a fixed ell (the model is linear in it) and
 * the residual sum of squares. */
static double profile_rss(int model, const double *hh, const double *s, size_t n, double h_top,
                          double ell, double *amp)
{
    double sff = 0.0, sfs = 0.0, f, df;
    for (size_t i = 0; i < n; i++) {
        shape(model, hh[i], h_top, ell, &f, &df);
        sff += f * f;
        sfs += f * s[i];
    }
    double a = sff > 0.0 ? sfs / sff : 0.0, rss = 0.0;
    for (size_t i = 0; i < n; i++) {
        shape(model, hh[i], h_top, ell, &f, &df);
        double r = s[i] - a * f;
        rss += r * r;
    }
    *amp = a;
    return rss;
}

/* Fits amplitude and ell: the amplitude is solved exactly for each ell
 * (variable projection), so only a one-dimensional search remains: a
 * logarithmic scan over [h_top / 100, 100 h_top], then golden-section
 * refinement around the best point. No starting guess, no divergence. */
static void fit_exponential(int model, const double *hh, const double *s, size_t n, deadzone *d)
{
    enum { SCAN = 241 };
    const double h_top = hh[n - 1];
    const double lo = log(h_top / 100.0), hi = log(h_top * 100.0), step = (hi - lo) / (SCAN - 1);
    double amp, best = INFINITY;
    size_t kbest = 0;
    for (size_t k = 0; k < SCAN; k++) {
        double rss = profile_rss(model, hh, s, n, h_top, exp(lo + step * (double)k), &amp);
        if (rss < best) {
            best = rss;
            kbest = k;
        }
    }
    double rss_exp;
    if (kbest == SCAN - 1) {
        /* The best fit runs off to ell -> inf: no finite decay length. */
        rss_exp = best;
        d->ell = d->ell_err = INFINITY;
        d->amplitude = d->amplitude_err = NAN;
    } else {
        double a = lo + step * (double)(kbest > 0 ? kbest - 1 : 0), b = lo + step * (double)(kbest + 1);
        const double gr = 0.5 * (sqrt(5.0) - 1.0);
        double c = b - gr * (b - a), e = a + gr * (b - a);
        double fc = profile_rss(model, hh, s, n, h_top, exp(c), &amp);
        double fe = profile_rss(model, hh, s, n, h_top, exp(e), &amp);
        for (int it = 0; it < 200 && b - a > 1e-13; it++) {
            if (fc <= fe) {
                b = e;
                e = c;
                fe = fc;
                c = b - gr * (b - a);
                fc = profile_rss(model, hh, s, n, h_top, exp(c), &amp);
            } else {
                a = c;
                c = e;
                fc = fe;
                e = a + gr * (b - a);
                fe = profile_rss(model, hh, s, n, h_top, exp(e), &amp);
            }
        }
        double ell = exp(0.5 * (a + b));
        rss_exp = profile_rss(model, hh, s, n, h_top, ell, &amp);
        /* Covariance (J^T J)^-1 rss / (n - 2), J = [f, amp df/dell]. */
        double j00 = 0.0, j01 = 0.0, j11 = 0.0, f, df;
        for (size_t i = 0; i < n; i++) {
            shape(model, hh[i], h_top, ell, &f, &df);
            j00 += f * f;
            j01 += f * amp * df;
            j11 += amp * df * amp * df;
        }
        double det = j00 * j11 - j01 * j01, s2 = rss_exp / (double)(n - 2);
        double var_a = INFINITY, var_l = INFINITY, cov_al = 0.0;
        if (det > 0.0 && isfinite(det)) {
            var_a = j11 / det * s2;
            var_l = j00 / det * s2;
            cov_al = -j01 / det * s2;
        }
        d->ell = ell;
        d->ell_err = sqrt(var_l);
        if (model == GJ_FIELD_CREEP) {
            /* amp multiplies exp((h - h_top) / ell): A = amp exp(-h_top / ell);
             * its variance by first-order propagation, with the covariance. */
            double q = exp(-h_top / ell), g = amp * h_top / (ell * ell);
            d->amplitude = amp * q;
            d->amplitude_err = q * sqrt(fmax(var_a + 2.0 * g * cov_al + g * g * var_l, 0.0));
        } else {
            d->amplitude = amp;
            d->amplitude_err = sqrt(var_a);
        }
    }
    d->rms_exp = sqrt(rss_exp / (double)n);
    /* Linear law through the origin, closed form. */
    double shh = 0.0, shs = 0.0;
    for (size_t i = 0; i < n; i++) {
        shh += hh[i] * hh[i];
        shs += hh[i] * s[i];
    }
    double slope = shs / shh, rss_lin = 0.0;
    for (size_t i = 0; i < n; i++) {
        double r = s[i] - slope * hh[i];
        rss_lin += r * r;
    }
    d->slope = slope;
    d->slope_err = sqrt(rss_lin / (double)(n - 1) / shh);
    d->rms_lin = sqrt(rss_lin / (double)n);
    /* The exponential law has one parameter more: it must earn it. */
    int exp_wins = rss_exp < rss_lin && (rss_lin - rss_exp) > 4.0 * rss_exp / (double)(n - 2);
    d->law = exp_wins ? GJ_FIELD_LAW_EXPONENTIAL : GJ_FIELD_LAW_LINEAR;
}

static gj_status compute_deadzone(const gj_field *h, int want_fit, deadzone *d)
{
    grid gr;
    gj_status st = need_frames(h, &gr);
    if (st != GJ_OK) return st;
    line_pos p;
    st = locate_line(h, &gr, h->centre_x, "centre line", &p);
    if (st != GJ_OK) return st;
    /* The centre line's rows above the target, bottom up, empty ones skipped. */
    double *hh = h->line_h, *s = h->line_s;
    size_t n = 0;
    for (size_t j = 0; j < gr.ny; j++) {
        double height = h->y_min + ((double)j + 0.5) * gr.dy - h->target_top_y;
        if (!(height > 0.0)) continue;
        double vx = line_mean(h, &gr, &p, j, SUM_MVX), vy = line_mean(h, &gr, &p, j, SUM_MVY);
        double speed = fabs(vx) + fabs(vy);
        if (isnan(speed)) continue;
        hh[n] = height;
        s[n] = speed;
        n++;
    }
    if (n == 0)
        return gj_fail(&h->base, GJ_ERR_STATE,
                       "no cell row above the target (target_top_y = %s) holds grains on the "
                       "centre line x = %s",
                       GJ_NUM(h->target_top_y), GJ_NUM(h->centre_x));
    const double thr = h->moving_threshold * h->u0;
    size_t k = 0;
    while (k < n && s[k] < thr) k++;
    if (k == n)
        d->height = hh[n - 1];
    else if (k == 0)
        d->height = 0.0;
    else /* s[k - 1] < thr <= s[k] */
        d->height = hh[k - 1] + (thr - s[k - 1]) / (s[k] - s[k - 1]) * (hh[k] - hh[k - 1]);
    if (!want_fit) return GJ_OK;
    const double stop = h->fit_fraction * h->u0;
    size_t m = 0;
    while (m < n && s[m] < stop) m++;
    m = m < n ? m + 1 : n;
    d->fit_points = (double)m;
    d->fit_height = hh[m - 1];
    if (m < 3)
        return gj_fail(&h->base, GJ_ERR_STATE,
                       "the decay fit needs at least 3 rows up to the speed fit_fraction * u0 = "
                       "%s, found %zu (up to h = %s): use finer rows or a larger fit_fraction",
                       GJ_NUM(stop), m, GJ_NUM(hh[m - 1]));
    double smax = 0.0;
    for (size_t i = 0; i < m; i++) smax = fmax(smax, s[i]);
    if (!(smax > 0.0))
        return gj_fail(&h->base, GJ_ERR_STATE,
                       "the speed on the centre line is 0 on all %zu rows of the fit range "
                       "(up to h = %s): nothing to fit",
                       m, GJ_NUM(hh[m - 1]));
    fit_exponential((int)h->decay_model, hh, s, m, d);
    return GJ_OK;
}

GJ_API gj_status gj_field_deadzone(const gj_field *field, const char *name, double *value)
{
    GJ_OUT_NAN(value);
    GJ_CHECK_HANDLE(field);
    GJ_CHECK_PTR(&field->base, name);
    GJ_CHECK_PTR(&field->base, value);
    static const struct {
        const char *name;
        size_t offset;
    } quantities[] = {
        {"height", offsetof(deadzone, height)},
        {"fit_height", offsetof(deadzone, fit_height)},
        {"fit_points", offsetof(deadzone, fit_points)},
        {"ell", offsetof(deadzone, ell)},
        {"ell_err", offsetof(deadzone, ell_err)},
        {"amplitude", offsetof(deadzone, amplitude)},
        {"amplitude_err", offsetof(deadzone, amplitude_err)},
        {"slope", offsetof(deadzone, slope)},
        {"slope_err", offsetof(deadzone, slope_err)},
        {"rms_exponential", offsetof(deadzone, rms_exp)},
        {"rms_linear", offsetof(deadzone, rms_lin)},
        {"law", offsetof(deadzone, law)},
    };
    size_t q = 0, nq = sizeof quantities / sizeof quantities[0];
    while (q < nq && strcmp(name, quantities[q].name) != 0) q++;
    if (q == nq)
        return gj_fail(&field->base, GJ_ERR_UNKNOWN_PARAM,
                       "no deadzone quantity named '%.64s' (height, fit_height, fit_points, ell, "
                       "ell_err, amplitude, amplitude_err, slope, slope_err, rms_exponential, "
                       "rms_linear, law)",
                       name);
    deadzone d;
    gj_status st = compute_deadzone(field, q != 0, &d);
    if (st != GJ_OK) return st;
    memcpy(value, (const char *)&d + quantities[q].offset, sizeof *value);
    return GJ_OK;
}

/* ---- Checkpoint (base/ckpt_format.h) ------------------------------------------------- */

void gj_field_ckpt_save(const gj_field *h, gj_ckw *w)
{
    gj_ckw_params(w, &h->base);
    gj_ckw_u64(w, h->frames);
    if (h->frames == 0) return; /* no sums held (the block, if any, is zero) */
    gj_ckw_u64(w, h->ncells);
    gj_ckw_u64(w, h->nrows);
    /* The sums only: line_h and line_s are the deadzone's scratch. */
    for (int k = 0; k < NSUMS; k++) gj_ckw_f64s(w, h->sum[k], h->ncells);
}

static gj_status load_sums(gj_ckr *r, gj_field *h)
{
    size_t ncells, nrows;
    gj_status st = gj_ckr_size(r, "cells", &ncells);
    if (st == GJ_OK) st = gj_ckr_size(r, "rows", &nrows);
    if (st != GJ_OK) return st;
    /* The grid cannot change while frames are held: the parameters must
     * describe the sums' grid. */
    grid gr;
    if (get_grid(h, &gr) != GJ_OK)
        return gj_ckr_fail(r, GJ_ERR_PARSE, "frames are held on an invalid grid: %s",
                           gj_object_errmsg(&h->base));
    if (ncells != gr.ncells || nrows != gr.ny)
        return gj_ckr_fail(r, GJ_ERR_PARSE,
                           "sums of %zu cells in %zu rows, but nx * ny = %zu * %zu", ncells, nrows,
                           gr.nx, gr.ny);
    /* gr.ncells <= GJ_FIELD_MAX_CELLS, so this product cannot overflow. */
    if (NSUMS * ncells > (r->size - r->pos) / 8)
        return gj_ckr_fail(r, GJ_ERR_PARSE,
                           "truncated: %d sums of %zu cells need %zu bytes, %zu left", NSUMS,
                           ncells, NSUMS * ncells * 8, r->size - r->pos);
    if (ensure_block(h, &gr) != GJ_OK) return gj_ckr_nomem(r, "the field's sums");
    static const char *const names[NSUMS] = {"mass sum", "x momentum sum", "y momentum sum",
                                             "L1 momentum sum", "area sum", "sample count"};
    for (int k = 0; k < NSUMS; k++) {
        st = gj_ckr_f64s(r, names[k], h->sum[k], ncells, 1);
        if (st != GJ_OK) return st;
        if (k == SUM_MVX || k == SUM_MVY) continue;
        for (size_t c = 0; c < ncells; c++)
            if (!(h->sum[k][c] >= 0.0))
                return gj_ckr_fail(r, GJ_ERR_PARSE, "%s of cell %zu must be >= 0, got %s",
                                   names[k], c, GJ_NUM(h->sum[k][c]));
    }
    return GJ_OK;
}

gj_status gj_field_ckpt_load(gj_ckr *r, gj_field **out)
{
    *out = NULL;
    gj_field *h;
    if (gj_field_create(&h) != GJ_OK) return gj_ckr_nomem(r, "a field handle");
    size_t frames = 0;
    gj_status st = gj_ckr_params(r, &h->base);
    if (st == GJ_OK) st = gj_ckr_size(r, "frames", &frames);
    if (st == GJ_OK && frames > 0) st = load_sums(r, h);
    if (st == GJ_OK) st = gj_ckr_end(r);
    if (st != GJ_OK) {
        gj_field_destroy(h);
        return st;
    }
    h->frames = frames;
    *out = h;
    return GJ_OK;
}

void gj_field_ckpt_swap(gj_field *live, gj_field *staged)
{
    gj_field t = *live;
    *live = *staged;
    *staged = t;
}

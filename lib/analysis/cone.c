/* Cone angle Psi0 of the outflow, A - B, and their time-window statistics.
 * Formulas: include/granjet/cone.h, doc/theory.md, sections 4-5. Plain libm
 * only (no GSL, so no error handler). */
#include "granjet/cone.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "analysis/ckpt_sections.h"
#include "base/object.h"
#include "base/grow.h"
#include "base/mathconst.h"
#include "engine/grains_internal.h"

/* Mass and outward/axial momentum of the grains that passed the cut. */
typedef struct {
    double mass, p_out, p_y;
    size_t count;
} cone_sums;

typedef struct {
    double psi0, ab;
} cone_window;

struct gj_cone {
    gj_object base;
    double chi, centre_x, cut_y, cut_dx, mode;
    cone_sums open;
    cone_window *windows;
    size_t nwindows, capacity;
};

static const char *const cone_modes[] = {"auto", "downstream", "lateral", NULL};

/* The paper's four windows and a few restarts fit without reallocating. */
#define CONE_INITIAL_WINDOWS 8

static const gj_param_desc cone_params[] = {
    {"chi", "D_t / D_j: picks the auto mode (lateral when >= 2) and converts Psi0 to A - B",
     GJ_PARAM_REAL, 0.0, INFINITY, 1, 1, 0.5, offsetof(gj_cone, chi), NULL},
    {"centre_x", "x of the centre line that splits the outflow into left and right",
     GJ_PARAM_REAL, -INFINITY, INFINITY, 1, 1, 0.0, offsetof(gj_cone, centre_x), NULL},
    {"cut_y", "downstream mode takes the grains with y <= cut_y (mean radii)",
     GJ_PARAM_REAL, -INFINITY, INFINITY, 1, 1, -200.0, offsetof(gj_cone, cut_y), NULL},
    {"cut_dx", "lateral mode takes the grains with |x - centre_x| >= cut_dx (mean radii)",
     GJ_PARAM_REAL, 0.0, INFINITY, 0, 1, 200.0, offsetof(gj_cone, cut_dx), NULL},
    {"mode", "grain selection: auto (lateral when chi >= 2), downstream or lateral",
     GJ_PARAM_CHOICE, 0.0, 2.0, 0, 0, GJ_CONE_AUTO, offsetof(gj_cone, mode), cone_modes},
};
static const gj_param_table cone_table = {cone_params,
                                          sizeof cone_params / sizeof cone_params[0]};

GJ_API gj_status gj_cone_create(gj_cone **out)
{
    if (out == NULL) return GJ_ERR_NULL;
    *out = NULL;
    gj_cone *h = malloc(sizeof *h);
    if (h == NULL) return GJ_ERR_NOMEM;
    h->windows = malloc(CONE_INITIAL_WINDOWS * sizeof *h->windows);
    if (h->windows == NULL) {
        free(h);
        return GJ_ERR_NOMEM;
    }
    gj_object_init(&h->base, &cone_table);
    h->open = (cone_sums){0.0, 0.0, 0.0, 0};
    h->nwindows = 0;
    h->capacity = CONE_INITIAL_WINDOWS;
    *out = h;
    return GJ_OK;
}

GJ_API void gj_cone_destroy(gj_cone *cone)
{
    if (cone == NULL) return;
    free(cone->windows);
    free(cone);
}

GJ_DEFINE_OBJECT_API(gj_cone, gj_cone)

/* ---- Psi0 <-> A - B ---------------------------------------------------- */

static gj_status check_chi(const gj_cone *h, double chi)
{
    if (!(chi > 0.0 && chi < INFINITY))
        return gj_fail(&h->base, GJ_ERR_INVALID, "chi must be finite and > 0, got %s", GJ_NUM(chi));
    return GJ_OK;
}

/* ab and chi valid, their product in [0, hi]. */
static gj_status check_ab(const gj_cone *h, double ab, double chi, double hi, double *x)
{
    gj_status st = check_chi(h, chi);
    if (st != GJ_OK) return st;
    if (!isfinite(ab))
        return gj_fail(&h->base, GJ_ERR_INVALID, "ab must be finite, got %s", GJ_NUM(ab));
    *x = ab * chi;
    if (!(*x >= 0.0 && *x <= hi))
        return gj_fail(&h->base, GJ_ERR_INVALID,
                       "ab * chi must be in [0, %g], got %s (ab = %s, chi = %s)", hi, GJ_NUM(*x),
                       GJ_NUM(ab), GJ_NUM(chi));
    return GJ_OK;
}

static gj_status check_psi0(const gj_cone *h, double psi0, double chi)
{
    gj_status st = check_chi(h, chi);
    if (st != GJ_OK) return st;
    if (!(psi0 >= 0.0 && psi0 <= GJ_PI))
        return gj_fail(&h->base, GJ_ERR_INVALID, "psi0 must be in [0, pi], got %s", GJ_NUM(psi0));
    return GJ_OK;
}

/* A - B overflows for a tiny chi: refuse rather than return inf. */
static gj_status store_ab(const gj_cone *h, double value, double psi0, double chi, double *ab)
{
    if (!isfinite(value))
        return gj_fail(&h->base, GJ_ERR_NUMERIC, "A - B overflows for psi0 = %s at chi = %s",
                       GJ_NUM(psi0), GJ_NUM(chi));
    *ab = value;
    return GJ_OK;
}

/* 1 - cos psi = 2 sin^2(psi/2) without the cancellation near 0. */
static double one_minus_cos(double psi)
{
    double s = sin(0.5 * psi);
    return 2.0 * s * s;
}

GJ_API gj_status gj_cone_psi0_from_ab(const gj_cone *cone, double ab, double chi, double *psi0)
{
    GJ_OUT_NAN(psi0);
    GJ_CHECK_HANDLE(cone);
    GJ_CHECK_PTR(&cone->base, psi0);
    double x;
    gj_status st = check_ab(cone, ab, chi, 2.0, &x);
    if (st != GJ_OK) return st;
    /* acos(1 - x) = 2 asin(sqrt(x / 2)): exact, and accurate for small x. */
    *psi0 = 2.0 * asin(sqrt(0.5 * x));
    return GJ_OK;
}

GJ_API gj_status gj_cone_psi0_from_ab_small(const gj_cone *cone, double ab, double chi, double *psi0)
{
    GJ_OUT_NAN(psi0);
    GJ_CHECK_HANDLE(cone);
    GJ_CHECK_PTR(&cone->base, psi0);
    double x;
    gj_status st = check_ab(cone, ab, chi, INFINITY, &x);
    if (st != GJ_OK) return st;
    *psi0 = sqrt(2.0 * x);
    return GJ_OK;
}

GJ_API gj_status gj_cone_ab_from_psi0(const gj_cone *cone, double psi0, double chi, double *ab)
{
    GJ_OUT_NAN(ab);
    GJ_CHECK_HANDLE(cone);
    GJ_CHECK_PTR(&cone->base, ab);
    gj_status st = check_psi0(cone, psi0, chi);
    if (st != GJ_OK) return st;
    return store_ab(cone, one_minus_cos(psi0) / chi, psi0, chi, ab);
}

GJ_API gj_status gj_cone_ab_from_psi0_small(const gj_cone *cone, double psi0, double chi, double *ab)
{
    GJ_OUT_NAN(ab);
    GJ_CHECK_HANDLE(cone);
    GJ_CHECK_PTR(&cone->base, ab);
    gj_status st = check_psi0(cone, psi0, chi);
    if (st != GJ_OK) return st;
    return store_ab(cone, psi0 * psi0 / (2.0 * chi), psi0, chi, ab);
}

/* ---- Measurement ------------------------------------------------------- */

static int cone_lateral(const gj_cone *h)
{
    int mode = (int)h->mode;
    return mode == GJ_CONE_LATERAL || (mode == GJ_CONE_AUTO && h->chi >= 2.0);
}

/* Checks every entry before anything is summed, so that a bad frame leaves
 * the open window as it was. */
static gj_status check_frame(const gj_cone *h, size_t n, const double *x, const double *y,
                             const double *vx, const double *vy, const double *m)
{
    GJ_CHECK_PTR(&h->base, x);
    GJ_CHECK_PTR(&h->base, y);
    GJ_CHECK_PTR(&h->base, vx);
    GJ_CHECK_PTR(&h->base, vy);
    if (n == 0) return gj_fail(&h->base, GJ_ERR_SIZE, "n must be >= 1, got 0");
    const double *arrays[] = {x, y, vx, vy};
    const char *names[] = {"x", "y", "vx", "vy"};
    for (size_t a = 0; a < 4; a++)
        for (size_t i = 0; i < n; i++)
            if (!isfinite(arrays[a][i]))
                return gj_fail(&h->base, GJ_ERR_INVALID, "%s[%zu] must be finite, got %s",
                               names[a], i, GJ_NUM(arrays[a][i]));
    if (m != NULL)
        for (size_t i = 0; i < n; i++)
            if (!(m[i] >= 0.0 && m[i] < INFINITY))
                return gj_fail(&h->base, GJ_ERR_INVALID, "m[%zu] must be finite and >= 0, got %s",
                               i, GJ_NUM(m[i]));
    return GJ_OK;
}

/* Sums of the grains that pass the handle's cut (arrays already checked). */
static cone_sums tally(const gj_cone *h, size_t n, const double *x, const double *y,
                       const double *vx, const double *vy, const double *m)
{
    cone_sums s = {0.0, 0.0, 0.0, 0};
    const int lateral = cone_lateral(h);
    const double c = h->centre_x, cut_y = h->cut_y, cut_dx = h->cut_dx;
    for (size_t i = 0; i < n; i++) {
        double dx = x[i] - c;
        if (lateral ? !(fabs(dx) >= cut_dx) : !(y[i] <= cut_y)) continue;
        double mi = m != NULL ? m[i] : 1.0;
        /* Outward: +vx right of the line, -vx left; a grain on the line has
         * no outward side and adds only to the mass and v_y. */
        double out = dx > 0.0 ? vx[i] : (dx < 0.0 ? -vx[i] : 0.0);
        s.mass += mi;
        s.p_out += mi * out;
        s.p_y += mi * vy[i];
        s.count++;
    }
    return s;
}

/* Describes the handle's selection for error messages. */
static void describe_cut(const gj_cone *h, char *buf, size_t size)
{
    if (cone_lateral(h))
        snprintf(buf, size, "lateral mode: |x - %s| >= %s", GJ_NUM(h->centre_x), GJ_NUM(h->cut_dx));
    else
        snprintf(buf, size, "downstream mode: y <= %s", GJ_NUM(h->cut_y));
}

/* Psi0 = atan2(V_out, -V_y) of the sums; the common factor 1 / mass of the
 * two mean velocities cancels in atan2. */
static gj_status sums_angle(const gj_cone *h, const cone_sums *s, const char *what, double *psi0)
{
    if (s->count == 0) {
        char cut[160];
        describe_cut(h, cut, sizeof cut);
        return gj_fail(&h->base, GJ_ERR_STATE, "%s: no grain passed the cut (%s)", what, cut);
    }
    if (!(s->mass > 0.0))
        return gj_fail(&h->base, GJ_ERR_STATE,
                       "%s: the %zu selected grains have zero total mass, so no mean velocity",
                       what, s->count);
    if (!(isfinite(s->mass) && isfinite(s->p_out) && isfinite(s->p_y)))
        return gj_fail(&h->base, GJ_ERR_NUMERIC,
                       "%s: the mass or momentum sums overflowed (mass %.3g, p_out %.3g, p_y %.3g)",
                       what, s->mass, s->p_out, s->p_y);
    if (s->p_out == 0.0 && s->p_y == 0.0)
        return gj_fail(&h->base, GJ_ERR_STATE,
                       "%s: the %zu selected grains have zero mean velocity, so no angle", what,
                       s->count);
    *psi0 = atan2(s->p_out, -s->p_y);
    return GJ_OK;
}

GJ_API gj_status gj_cone_estimate(const gj_cone *cone, size_t n, const double *x, const double *y,
                                  const double *vx, const double *vy, const double *m,
                                  double *psi0, size_t *selected)
{
    GJ_OUT_NAN(psi0);
    GJ_OUT_ZERO(selected);
    GJ_CHECK_HANDLE(cone);
    GJ_CHECK_COUNT(&cone->base, n, sizeof(double));
    GJ_CHECK_PTR(&cone->base, psi0);
    gj_status st = check_frame(cone, n, x, y, vx, vy, m);
    if (st != GJ_OK) return st;
    cone_sums s = tally(cone, n, x, y, vx, vy, m);
    if (selected != NULL) *selected = s.count;
    return sums_angle(cone, &s, "estimate", psi0);
}

/* ---- Windows ----------------------------------------------------------- */

/* Summing each frame first, then the frames, keeps the rounding of long
 * windows near that of one frame. */
static void add_frame(gj_cone *cone, cone_sums s)
{
    cone->open.mass += s.mass;
    cone->open.p_out += s.p_out;
    cone->open.p_y += s.p_y;
    cone->open.count += s.count;
}

GJ_API gj_status gj_cone_accumulate(gj_cone *cone, const gj_grains *grains)
{
    GJ_CHECK_HANDLE(cone);
    GJ_CHECK_PTR(&cone->base, grains);
    /* A grains handle holds finite values and positive masses only. */
    add_frame(cone, tally(cone, grains->count, grains->x, grains->y, grains->vx, grains->vy,
                          grains->m));
    return GJ_OK;
}

GJ_API gj_status gj_cone_accumulate_array(gj_cone *cone, size_t n, const double *x,
                                           const double *y, const double *vx, const double *vy,
                                           const double *m)
{
    GJ_CHECK_HANDLE(cone);
    GJ_CHECK_COUNT(&cone->base, n, sizeof(double));
    gj_status st = check_frame(cone, n, x, y, vx, vy, m);
    if (st != GJ_OK) return st;
    add_frame(cone, tally(cone, n, x, y, vx, vy, m));
    return GJ_OK;
}

GJ_API gj_status gj_cone_open_count(const gj_cone *cone, size_t *selected)
{
    GJ_OUT_ZERO(selected);
    GJ_CHECK_HANDLE(cone);
    GJ_CHECK_PTR(&cone->base, selected);
    *selected = cone->open.count;
    return GJ_OK;
}

/* Room for one more window, doubling the storage when full. */
static gj_status reserve_window(gj_cone *h)
{
    if (gj_grow((void **)&h->windows, &h->capacity, h->nwindows + 1, sizeof *h->windows) != 0)
        return gj_fail(&h->base, GJ_ERR_NOMEM, "out of memory growing window storage past %zu windows",
                       h->capacity);
    return GJ_OK;
}

GJ_API gj_status gj_cone_close_window(gj_cone *cone)
{
    GJ_CHECK_HANDLE(cone);
    double psi0;
    gj_status st = sums_angle(cone, &cone->open, "close_window", &psi0);
    if (st == GJ_OK) st = reserve_window(cone);
    if (st != GJ_OK) return st;
    cone->windows[cone->nwindows++] = (cone_window){psi0, one_minus_cos(psi0) / cone->chi};
    cone->open = (cone_sums){0.0, 0.0, 0.0, 0};
    return GJ_OK;
}

GJ_API gj_status gj_cone_window_count(const gj_cone *cone, size_t *count)
{
    GJ_OUT_ZERO(count);
    GJ_CHECK_HANDLE(cone);
    GJ_CHECK_PTR(&cone->base, count);
    *count = cone->nwindows;
    return GJ_OK;
}

GJ_API gj_status gj_cone_window(const gj_cone *cone, size_t i, double *psi0, double *ab)
{
    GJ_OUT_NAN(psi0);
    GJ_OUT_NAN(ab);
    GJ_CHECK_HANDLE(cone);
    GJ_CHECK_PTR(&cone->base, psi0);
    GJ_CHECK_PTR(&cone->base, ab);
    if (i >= cone->nwindows)
        return gj_fail(&cone->base, GJ_ERR_RANGE, "window index %zu is past the last (%zu windows)",
                       i, cone->nwindows);
    *psi0 = cone->windows[i].psi0;
    *ab = cone->windows[i].ab;
    return GJ_OK;
}

GJ_API gj_status gj_cone_result(const gj_cone *cone, double *psi0_mean, double *psi0_std,
                                 double *ab_mean, double *ab_std)
{
    GJ_OUT_NAN(psi0_mean);
    GJ_OUT_NAN(psi0_std);
    GJ_OUT_NAN(ab_mean);
    GJ_OUT_NAN(ab_std);
    GJ_CHECK_HANDLE(cone);
    GJ_CHECK_PTR(&cone->base, psi0_mean);
    GJ_CHECK_PTR(&cone->base, psi0_std);
    GJ_CHECK_PTR(&cone->base, ab_mean);
    GJ_CHECK_PTR(&cone->base, ab_std);
    size_t n = cone->nwindows;
    if (n < 2)
        return gj_fail(&cone->base, GJ_ERR_STATE,
                       "summary needs at least 2 closed windows for a standard deviation, have %zu",
                       n);
    /* Two passes: the spread is small next to the mean. */
    double sp = 0.0, sa = 0.0;
    for (size_t i = 0; i < n; i++) {
        sp += cone->windows[i].psi0;
        sa += cone->windows[i].ab;
    }
    double mp = sp / (double)n, ma = sa / (double)n, vp = 0.0, va = 0.0;
    for (size_t i = 0; i < n; i++) {
        double dp = cone->windows[i].psi0 - mp, da = cone->windows[i].ab - ma;
        vp += dp * dp;
        va += da * da;
    }
    *psi0_mean = mp;
    *psi0_std = sqrt(vp / (double)(n - 1));
    *ab_mean = ma;
    *ab_std = sqrt(va / (double)(n - 1));
    return GJ_OK;
}

GJ_API gj_status gj_cone_reset(gj_cone *cone)
{
    GJ_CHECK_HANDLE(cone);
    cone->open = (cone_sums){0.0, 0.0, 0.0, 0};
    cone->nwindows = 0;
    return GJ_OK;
}

/* ---- Checkpoint (base/ckpt_format.h) ------------------------------------------------- */

void gj_cone_ckpt_save(const gj_cone *h, gj_ckw *w)
{
    gj_ckw_params(w, &h->base);
    gj_ckw_f64(w, h->open.mass);
    gj_ckw_f64(w, h->open.p_out);
    gj_ckw_f64(w, h->open.p_y);
    gj_ckw_u64(w, h->open.count);
    gj_ckw_u64(w, h->nwindows);
    for (size_t k = 0; k < h->nwindows; k++) {
        gj_ckw_f64(w, h->windows[k].psi0);
        gj_ckw_f64(w, h->windows[k].ab);
    }
}

static gj_status load_state(gj_ckr *r, gj_cone *h)
{
    gj_status st = gj_ckr_params(r, &h->base);
    /* The open sums may hold any double: sums_angle() reports a NaN or an
     * overflow when the window closes, as it would have without the
     * checkpoint. */
    if (st == GJ_OK) st = gj_ckr_f64(r, "open mass", &h->open.mass);
    if (st == GJ_OK) st = gj_ckr_f64(r, "open outward momentum", &h->open.p_out);
    if (st == GJ_OK) st = gj_ckr_f64(r, "open axial momentum", &h->open.p_y);
    if (st == GJ_OK) st = gj_ckr_size(r, "open count", &h->open.count);
    size_t n = 0;
    if (st == GJ_OK) st = gj_ckr_count(r, "windows", 16, &n);
    if (st != GJ_OK) return st;
    if (gj_grow((void **)&h->windows, &h->capacity, n, sizeof *h->windows) != 0)
        return gj_ckr_nomem(r, "the cone's windows");
    for (size_t k = 0; k < n; k++) {
        cone_window *w = &h->windows[k];
        st = gj_ckr_finite(r, "window psi0", &w->psi0);
        if (st == GJ_OK) st = gj_ckr_finite(r, "window A - B", &w->ab);
        if (st != GJ_OK) return st;
        if (!(fabs(w->psi0) <= GJ_PI)) /* atan2's range */
            return gj_ckr_fail(r, GJ_ERR_PARSE, "window %zu: psi0 must be in [-pi, pi], got %s",
                               k, GJ_NUM(w->psi0));
        h->nwindows = k + 1;
    }
    return gj_ckr_end(r);
}

gj_status gj_cone_ckpt_load(gj_ckr *r, gj_cone **out)
{
    *out = NULL;
    gj_cone *h;
    if (gj_cone_create(&h) != GJ_OK) return gj_ckr_nomem(r, "a cone handle");
    gj_status st = load_state(r, h);
    if (st != GJ_OK) {
        gj_cone_destroy(h);
        return st;
    }
    *out = h;
    return GJ_OK;
}

void gj_cone_ckpt_swap(gj_cone *live, gj_cone *staged)
{
    gj_cone t = *live;
    *live = *staged;
    *staged = t;
}

/* The jet source through the public API: a jet 40 radii wide (20
 * diameters) moved in free flight by the real stepper, with the measured
 * packing fraction across it, the overlaps, the mass flux, the bookkeeping
 * against the boundary's deletions; determinism; no block repeated; errors;
 * and (group blocks) 10^5 blocks over widths and seeds, none failing, with
 * the packing fraction and the largest overlap of each column. */
#include "gj_test.h"
#include <granjet/granjet.h>

#include <stdlib.h>

#define JET_W 40.0
#define PI_ 3.14159265358979323846

typedef struct {
    size_t n;
    double *x, *y, *r, *vx, *vy;
} snapshot;

static snapshot take(gj_grains *g)
{
    snapshot s;
    assert_int_equal(gj_grains_count(g, &s.n), GJ_OK);
    size_t m = s.n ? s.n : 1;
    s.x = malloc(m * sizeof *s.x);
    s.y = malloc(m * sizeof *s.y);
    s.r = malloc(m * sizeof *s.r);
    s.vx = malloc(m * sizeof *s.vx);
    s.vy = malloc(m * sizeof *s.vy);
    assert_true(s.x && s.y && s.r && s.vx && s.vy);
    assert_int_equal(gj_grains_get_column(g, GJ_COLUMN_X, s.n, s.x), GJ_OK);
    assert_int_equal(gj_grains_get_column(g, GJ_COLUMN_Y, s.n, s.y), GJ_OK);
    assert_int_equal(gj_grains_get_column(g, GJ_COLUMN_R, s.n, s.r), GJ_OK);
    assert_int_equal(gj_grains_get_column(g, GJ_COLUMN_VX, s.n, s.vx), GJ_OK);
    assert_int_equal(gj_grains_get_column(g, GJ_COLUMN_VY, s.n, s.vy), GJ_OK);
    return s;
}

static void drop(snapshot *s)
{
    free(s->x);
    free(s->y);
    free(s->r);
    free(s->vx);
    free(s->vy);
}


/* Largest overlap over the smaller radius among all pairs: a sweep over
 * the grains sorted by y (brute force within 2.4 radii in y). */
static const double *sort_key;
static int cmp_index(const void *a, const void *b)
{
    double u = sort_key[*(const size_t *)a], v = sort_key[*(const size_t *)b];
    return (u > v) - (u < v);
}

static double max_overlap(const snapshot *s)
{
    size_t *order = malloc((s->n ? s->n : 1) * sizeof *order);
    assert_non_null(order);
    for (size_t i = 0; i < s->n; i++) order[i] = i;
    sort_key = s->y;
    qsort(order, s->n, sizeof *order, cmp_index);
    double worst = 0.0;
    for (size_t a = 0; a < s->n; a++)
        for (size_t b = a + 1; b < s->n; b++) {
            size_t i = order[a], j = order[b];
            double dy = s->y[j] - s->y[i];
            if (dy > 4.0) break; /* radii <= 1.2 */
            double dx = s->x[j] - s->x[i], d = sqrt(dx * dx + dy * dy);
            worst = fmax(worst, (s->r[i] + s->r[j] - d) / fmin(s->r[i], s->r[j]));
        }
    free(order);
    return worst;
}

static gj_jet *make_jet(double seed)
{
    gj_jet *j = NULL;
    assert_int_equal(gj_jet_create(&j), GJ_OK);
    assert_int_equal(gj_jet_set(j, "width", JET_W), GJ_OK);
    assert_int_equal(gj_jet_set(j, "y_inject", 0.0), GJ_OK);
    assert_int_equal(gj_jet_set(j, "seed", seed), GJ_OK);
    return j;
}

/* The jet in free flight: filled down to y = -300 (where the boundary
 * deletes it), then fed for 200 radii of travel behind the real stepper.
 * Frames every 10 radii of travel: phi in 4 bins across the interior
 * (x in [-18, 18]: 2 radii left out at each edge; centre-binned areas) and
 * globally over y in [-280, -20]; the flux through y = -150 over each
 * window is the grain area in the band the window's travel swept below
 * it (free flight: every grain moves at u0); injected = in domain +
 * deleted at every frame. */
static void free_flight(void **state)
{
    (void)state;
    gj_jet *j = make_jet(11.0);
    gj_grains *g;
    gj_stepper *st;
    gj_boundary *b;
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    assert_int_equal(gj_stepper_create(&st), GJ_OK);
    assert_int_equal(gj_boundary_create(&b), GJ_OK);
    assert_int_equal(gj_boundary_set(b, "ymin", -300.0), GJ_OK);
    assert_int_equal(gj_stepper_attach(st, NULL, b), GJ_OK);
    const double dt = 0.2;
    assert_int_equal(gj_stepper_set(st, "dt", dt), GJ_OK);
    assert_int_equal(gj_jet_fill(j, g, -300.0), GJ_OK);
    {
        snapshot s = take(g);
        double ov = max_overlap(&s);
        print_message("fill: %zu grains, max overlap %.3g\n", s.n, ov);
        assert_true(ov <= 1e-3 + 1e-9);
        drop(&s);
    }
    enum { NB = 4, FRAMES = 20, STEPS = 50 };
    double bins[NB] = {0}, area_all = 0.0, flux_min = INFINITY, flux_max = 0.0, flux_sum = 0.0;
    /* Flux windows of 20 time units (two frames, overlapping by one). */
    const double y_lo = -280.0, y_hi = -20.0, y_line = -150.0, window = 2 * STEPS * dt;
    double half[2] = {0.0, 0.0};
    for (int f = 0; f < FRAMES; f++) {
        for (int k = 0; k < STEPS; k++) {
            assert_int_equal(gj_stepper_advance(st, g, 1), GJ_OK);
            double h;
            assert_int_equal(gj_stepper_diagnostic(st, "dt", &h), GJ_OK);
            assert_int_equal(gj_jet_feed(j, g, h), GJ_OK);
        }
        snapshot s = take(g);
        uint64_t injected;
        double deleted;
        assert_int_equal(gj_jet_injected_count(j, &injected), GJ_OK);
        assert_int_equal(gj_stepper_diagnostic(st, "deleted_total", &deleted), GJ_OK);
        assert_true(injected == (uint64_t)s.n + (uint64_t)deleted);
        double band = 0.0;
        for (size_t i = 0; i < s.n; i++) {
            const double a = PI_ * s.r[i] * s.r[i];
            assert_true(s.vx[i] == 0.0 && s.vy[i] == -1.0); /* free flight */
            if (s.y[i] >= y_line - window && s.y[i] < y_line) band += a;
            if (s.y[i] < y_lo || s.y[i] >= y_hi) continue;
            area_all += a;
            double u = (s.x[i] + 18.0) / 9.0;
            if (u >= 0.0 && u < NB) bins[(int)u] += a;
        }
        double flux = band / window; /* area per time; expected phi W u0 */
        flux_min = fmin(flux_min, flux);
        flux_max = fmax(flux_max, flux);
        flux_sum += flux;
        half[2 * f / FRAMES] += flux / (FRAMES / 2);
        if (f == FRAMES - 1) {
            double ov = max_overlap(&s);
            print_message("after flight: %zu grains, max overlap %.3g\n", s.n, ov);
            assert_true(ov <= 1e-3 + 1e-9);
        }
        drop(&s);
    }
    const double frame_area = (y_hi - y_lo) * FRAMES;
    double phi_all = area_all / (JET_W * frame_area);
    print_message("global phi %.4f; across x:", phi_all);
    for (int k = 0; k < NB; k++) {
        double phi = bins[k] / (9.0 * frame_area);
        print_message(" %.4f", phi);
        assert_true(fabs(phi - 0.82) <= 0.01);
    }
    print_message("\nflux over %d windows of %g: mean %.4f, min %.4f, max %.4f (phi W u0 = %.4f)\n",
                  FRAMES, window, flux_sum / FRAMES, flux_min, flux_max, 0.82 * JET_W);
    assert_true(fabs(phi_all - 0.82) <= 0.01);
    /* Each window holds about 210 grains: a Poisson stream would scatter
     * by 7% (one standard deviation); the packed jet must stay within 3%
     * of phi W u0 in every window, within 0.5% on average, and the two
     * halves of the run must agree to 1% (no drift). */
    print_message("flux halves %.4f %.4f\n", half[0], half[1]);
    assert_true(fabs(flux_sum / FRAMES - 0.82 * JET_W) <= 0.005 * 0.82 * JET_W);
    assert_true(flux_min >= 0.97 * 0.82 * JET_W && flux_max <= 1.03 * 0.82 * JET_W);
    assert_true(fabs(half[0] - half[1]) <= 0.01 * 0.82 * JET_W);
    double v;
    assert_int_equal(gj_jet_diagnostic(j, "max_overlap", &v), GJ_OK);
    assert_true(v <= 1e-3);
    gj_stepper_destroy(st);
    gj_boundary_destroy(b);
    gj_grains_destroy(g);
    gj_jet_destroy(j);
}

/* Fills, then 30 steps of 0.7 in free flight with a feed after each. */
static snapshot run_steps(gj_jet *j)
{
    gj_grains *g;
    gj_stepper *st;
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    assert_int_equal(gj_stepper_create(&st), GJ_OK);
    assert_int_equal(gj_stepper_set(st, "dt", 0.7), GJ_OK);
    assert_int_equal(gj_jet_fill(j, g, -100.0), GJ_OK);
    for (int step = 0; step < 30; step++) {
        assert_int_equal(gj_stepper_advance(st, g, 1), GJ_OK);
        assert_int_equal(gj_jet_feed(j, g, 0.7), GJ_OK);
    }
    snapshot s = take(g);
    gj_stepper_destroy(st);
    gj_grains_destroy(g);
    return s;
}

/* Same seed, same bits; another seed, another jet; a reset replays it. */
static void determinism(void **state)
{
    (void)state;
    snapshot s[4];
    for (int k = 0; k < 3; k++) {
        gj_jet *j = make_jet(k == 2 ? 12.0 : 11.0);
        s[k] = run_steps(j);
        if (k == 1) { /* the same handle, reset, replays the jet */
            assert_int_equal(gj_jet_reset(j), GJ_OK);
            s[3] = run_steps(j);
        }
        gj_jet_destroy(j);
    }
    for (int k = 1; k < 4; k += 2) {
        assert_true(s[0].n == s[k].n && s[0].n > 1000);
        assert_memory_equal(s[0].x, s[k].x, s[0].n * sizeof(double));
        assert_memory_equal(s[0].y, s[k].y, s[0].n * sizeof(double));
        assert_memory_equal(s[0].r, s[k].r, s[0].n * sizeof(double));
    }
    size_t same = 0, n = s[0].n < s[2].n ? s[0].n : s[2].n;
    for (size_t i = 0; i < n; i++) same += s[0].r[i] == s[2].r[i];
    assert_true(same == 0);
    for (int k = 0; k < 4; k++) drop(&s[k]);
}

/* Past what the packing reaches (phi 0.86 jams most blocks at this width):
 * the attempts drawn again, the tops drawn again and the grains left out
 * make the same jet twice, bit for bit, overlap-free to relax_tol, with
 * the same counts. */
static void jammed_determinism(void **state)
{
    (void)state;
    snapshot s[2];
    double counts[2][4];
    static const char *names[] = {"redraws", "retopped", "dropped", "area_dropped"};
    for (int k = 0; k < 2; k++) {
        gj_jet *j = make_jet(5.0);
        gj_grains *g;
        assert_int_equal(gj_jet_set(j, "width", 16.0), GJ_OK);
        assert_int_equal(gj_jet_set(j, "phi", 0.86), GJ_OK);
        assert_int_equal(gj_grains_create(&g), GJ_OK);
        assert_int_equal(gj_jet_fill(j, g, -480.0), GJ_OK);
        s[k] = take(g);
        for (int q = 0; q < 4; q++)
            assert_int_equal(gj_jet_diagnostic(j, names[q], &counts[k][q]), GJ_OK);
        gj_grains_destroy(g);
        gj_jet_destroy(j);
    }
    print_message("phi 0.86: %.0f redraws, %.0f tops drawn again, %.0f grains (area %.1f) left out\n",
                  counts[0][0], counts[0][1], counts[0][2], counts[0][3]);
    assert_true(counts[0][1] > 0.0 && counts[0][2] > 0.0);
    assert_memory_equal(counts[0], counts[1], sizeof counts[0]);
    assert_true(s[0].n == s[1].n && s[0].n > 1000);
    assert_memory_equal(s[0].x, s[1].x, s[0].n * sizeof(double));
    assert_memory_equal(s[0].y, s[1].y, s[0].n * sizeof(double));
    assert_memory_equal(s[0].r, s[1].r, s[0].n * sizeof(double));
    assert_true(max_overlap(&s[0]) <= 1e-3 + 1e-9);
    for (int k = 0; k < 2; k++) drop(&s[k]);
}

/* No block repeats another: no radius of the grains of one block length
 * (40) occurs in the next (radii are drawn afresh: a copied or translated
 * block would repeat them all), and no grain of the second is the first's
 * translate by one block length along the jet. */
static void no_repetition(void **state)
{
    (void)state;
    gj_jet *j = make_jet(3.0);
    gj_grains *g;
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    assert_int_equal(gj_jet_fill(j, g, -400.0), GJ_OK);
    snapshot s = take(g);
    size_t repeats = 0, translates = 0, in_a = 0, in_b = 0;
    for (int blk = 1; blk < 8; blk++) {
        const double a_hi = -40.0 * blk, a_lo = a_hi - 40.0;
        for (size_t i = 0; i < s.n; i++) {
            if (s.y[i] < a_lo || s.y[i] >= a_hi) continue;
            in_a++;
            for (size_t k = 0; k < s.n; k++) {
                if (s.y[k] < a_lo - 40.0 || s.y[k] >= a_lo) continue;
                in_b++;
                repeats += s.r[k] == s.r[i];
                translates += fabs(s.x[k] - s.x[i]) < 1e-6 && fabs(s.y[k] + 40.0 - s.y[i]) < 1e-6;
            }
        }
    }
    assert_true(in_a > 1000 && in_b > 1000);
    assert_true(repeats == 0);
    assert_true(translates == 0);
    drop(&s);
    gj_grains_destroy(g);
    gj_jet_destroy(j);
}

static void errors(void **state)
{
    (void)state;
    gj_jet *j;
    gj_grains *g;
    assert_int_equal(gj_jet_create(&j), GJ_OK);
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    /* Parameters out of their bounds, by value and by text. */
    gj_assert_fails(gj_jet_set(j, "phi", 0.9), GJ_ERR_INVALID, gj_jet_errmsg(j), "phi");
    gj_assert_fails(gj_jet_set(j, "phi", 0.0), GJ_ERR_INVALID, gj_jet_errmsg(j), "phi");
    gj_assert_fails(gj_jet_set(j, "phi", -0.1), GJ_ERR_INVALID, gj_jet_errmsg(j), "phi");
    gj_assert_fails(gj_jet_set(j, "width", 0.0), GJ_ERR_INVALID, gj_jet_errmsg(j), "width");
    gj_assert_fails(gj_jet_set(j, "width", -5.0), GJ_ERR_INVALID, gj_jet_errmsg(j), "width");
    gj_assert_fails(gj_jet_set(j, "p", 1.95), GJ_ERR_INVALID, gj_jet_errmsg(j), "p");
    gj_assert_fails(gj_jet_set(j, "p", -0.01), GJ_ERR_INVALID, gj_jet_errmsg(j), "p");
    gj_assert_fails(gj_jet_set_text(j, "u0", "0"), GJ_ERR_INVALID, gj_jet_errmsg(j), "u0");
    gj_assert_fails(gj_jet_set(j, "seed", 1.5), GJ_ERR_INVALID, gj_jet_errmsg(j), "seed");
    gj_assert_fails(gj_jet_set(j, "relax_tol", 0.02), GJ_ERR_INVALID, gj_jet_errmsg(j),
                    "relax_tol");
    assert_int_equal(gj_jet_set(j, "p", 1.9), GJ_OK);
    assert_int_equal(gj_jet_set(j, "p", 0.0), GJ_OK);
    assert_int_equal(gj_jet_set(j, "p", 0.4), GJ_OK);
    /* NULL arguments. */
    assert_int_equal(gj_jet_feed(NULL, g, 0.1), GJ_ERR_NULL);
    gj_assert_fails(gj_jet_feed(j, NULL, 0.1), GJ_ERR_NULL, gj_jet_errmsg(j), "NULL");
    assert_int_equal(gj_jet_fill(NULL, g, 0.0), GJ_ERR_NULL);
    gj_assert_fails(gj_jet_fill(j, NULL, 0.0), GJ_ERR_NULL, gj_jet_errmsg(j), "NULL");
    assert_int_equal(gj_jet_injected_count(NULL, NULL), GJ_ERR_NULL);
    gj_assert_fails(gj_jet_injected_count(j, NULL), GJ_ERR_NULL, gj_jet_errmsg(j), "count");
    double v;
    gj_assert_fails(gj_jet_diagnostic(j, NULL, &v), GJ_ERR_NULL, gj_jet_errmsg(j), "name");
    gj_assert_fails(gj_jet_diagnostic(j, "time", NULL), GJ_ERR_NULL, gj_jet_errmsg(j), "value");
    gj_assert_fails(gj_jet_diagnostic(j, "speed", &v), GJ_ERR_UNKNOWN_PARAM, gj_jet_errmsg(j),
                    "speed");
    assert_int_equal(gj_jet_reset(NULL), GJ_ERR_NULL);
    /* Bad times and fronts; nothing happens. */
    gj_assert_fails(gj_jet_feed(j, g, -1.0), GJ_ERR_INVALID, gj_jet_errmsg(j), "-1");
    gj_assert_fails(gj_jet_feed(j, g, NAN), GJ_ERR_INVALID, gj_jet_errmsg(j), "dt");
    /* A finite but absurd dt: refused before any packing (found by the API
     * sweep, tests/python/test_api_sweep.py: it made blocks for ever). */
    gj_assert_fails(gj_jet_feed(j, g, 1e308), GJ_ERR_SIZE, gj_jet_errmsg(j), "smaller steps");
    gj_assert_fails(gj_jet_fill(j, g, -1e12), GJ_ERR_SIZE, gj_jet_errmsg(j), "smaller steps");
    gj_assert_fails(gj_jet_feed(j, g, INFINITY), GJ_ERR_INVALID, gj_jet_errmsg(j), "dt");
    gj_assert_fails(gj_jet_fill(j, g, 401.0), GJ_ERR_INVALID, gj_jet_errmsg(j), "401");
    size_t n;
    assert_int_equal(gj_grains_count(g, &n), GJ_OK);
    assert_true(n == 0);
    /* The entrance check: a grain left in the way of the entering jet. */
    assert_int_equal(gj_jet_set(j, "width", JET_W), GJ_OK);
    double x = 0.0, y = 399.0, r = 1.0;
    assert_int_equal(gj_grains_add(g, 1, &x, &y, NULL, NULL, NULL, &r, NULL), GJ_OK);
    gj_assert_fails(gj_jet_fill(j, g, 380.0), GJ_ERR_STATE, gj_jet_errmsg(j), "id 0");
    uint64_t injected;
    assert_int_equal(gj_jet_injected_count(j, &injected), GJ_OK);
    assert_true(injected == 0);
    assert_int_equal(gj_grains_count(g, &n), GJ_OK);
    assert_true(n == 1);
    /* Started: parameters are frozen (same value allowed) until a reset. */
    gj_assert_fails(gj_jet_set(j, "phi", 0.8), GJ_ERR_STATE, gj_jet_errmsg(j), "reset");
    gj_assert_fails(gj_jet_set_text(j, "seed", "5"), GJ_ERR_STATE, gj_jet_errmsg(j), "seed");
    assert_int_equal(gj_jet_set(j, "phi", 0.82), GJ_OK);
    assert_int_equal(gj_jet_reset(j), GJ_OK);
    assert_int_equal(gj_jet_set(j, "phi", 0.8), GJ_OK);
    assert_int_equal(gj_jet_diagnostic(j, "blocks", &v), GJ_OK);
    assert_true(v == 0.0);
    gj_grains_destroy(g);
    gj_jet_destroy(j);
    gj_jet_destroy(NULL);
    assert_int_equal(gj_jet_create(NULL), GJ_ERR_NULL);
}


/* ---- 10^5 blocks (group blocks, suite stress) ----------------------------- */

/* One column, fed one block length at a time and measured as it enters
 * (doc/jet-source.md, "Measured"): centre-binned grain areas over
 * s in [20, L - 20] (s: distance behind the front, L: the column's length)
 * globally, in bins of 4 radii across x (the edge bins included) and along
 * the jet folded on the block length (the seams); the largest overlap over
 * the smaller radius among all pairs (open across x, as in the domain). */
enum { SEAM_BINS = 10, X_BINS_MAX = 20 };

typedef struct {
    double phi, seam[SEAM_BINS], across[X_BINS_MAX], max_overlap;
    size_t x_bins;
    double redraws, retopped, dropped, steps, blocks;
    double packed; /* the jet's own max_overlap diagnostic */
} column;

/* The pairs of buf[0 .. n) (sorted by s) with at least one grain at index
 * >= from, within reach 2 rmax in s: the largest overlap. */
static double batch_overlap(const double *s, const double *x, const double *r, size_t n,
                            size_t from, double reach)
{
    double worst = 0.0;
    for (size_t i = 0; i < n; i++)
        for (size_t k = i + 1 > from ? i + 1 : from; k < n && s[k] - s[i] < reach; k++) {
            const double dx = x[k] - x[i], ds = s[k] - s[i], d = sqrt(dx * dx + ds * ds);
            worst = fmax(worst, (r[i] + r[k] - d) / fmin(r[i], r[k]));
        }
    return worst;
}

static column run_column(double width, double p, double seed, size_t blocks)
{
    const double lb = 40.0, travel = lb * (double)blocks, reach = 2.0 * (1.0 + 0.5 * p);
    column c;
    memset(&c, 0, sizeof c);
    c.x_bins = (size_t)(width / 4.0);
    assert_true(c.x_bins <= X_BINS_MAX);
    gj_jet *j = NULL;
    gj_grains *g = NULL;
    assert_int_equal(gj_jet_create(&j), GJ_OK);
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    assert_int_equal(gj_jet_set(j, "width", width), GJ_OK);
    assert_int_equal(gj_jet_set(j, "p", p), GJ_OK);
    assert_int_equal(gj_jet_set(j, "seed", seed), GJ_OK);
    assert_int_equal(gj_jet_set(j, "y_inject", 0.0), GJ_OK);
    /* The last batch and this one, end to end and sorted by s (grains enter
     * in order of s). */
    size_t cap = 0, nprev = 0;
    double *s = NULL, *x = NULL, *r = NULL, *y = NULL, area = 0.0;
    for (size_t b = 0; b < blocks; b++) {
        gj_status st = gj_jet_feed(j, g, lb);
        if (st != GJ_OK) print_message("width %g seed %g block %zu: %s\n", width, seed, b, gj_jet_errmsg(j));
        assert_int_equal(st, GJ_OK);
        size_t m;
        assert_int_equal(gj_grains_count(g, &m), GJ_OK);
        if (nprev + m > cap) {
            cap = 2 * (nprev + m);
            s = realloc(s, cap * sizeof *s);
            x = realloc(x, cap * sizeof *x);
            r = realloc(r, cap * sizeof *r);
            y = realloc(y, cap * sizeof *y);
            assert_true(s && x && r && y);
        }
        assert_int_equal(gj_grains_get_column(g, GJ_COLUMN_X, m, x + nprev), GJ_OK);
        assert_int_equal(gj_grains_get_column(g, GJ_COLUMN_Y, m, y), GJ_OK);
        assert_int_equal(gj_grains_get_column(g, GJ_COLUMN_R, m, r + nprev), GJ_OK);
        const double now = lb * (double)(b + 1); /* y_inject 0: s = y + travel */
        for (size_t k = 0; k < m; k++) {
            const double sk = y[k] + now, a = PI_ * r[nprev + k] * r[nprev + k];
            s[nprev + k] = sk;
            x[nprev + k] += 0.5 * width;
            if (k > 0) assert_true(sk >= s[nprev + k - 1]);
            if (sk < 20.0 || sk >= travel - 20.0) continue;
            area += a;
            c.seam[(size_t)(fmod(sk, lb) / 4.0) % SEAM_BINS] += a;
            const size_t bx = (size_t)(x[nprev + k] / 4.0);
            c.across[bx < c.x_bins ? bx : c.x_bins - 1] += a;
        }
        c.max_overlap = fmax(c.max_overlap, batch_overlap(s, x, r, nprev + m, nprev, reach));
        /* Keep this batch as the next one's predecessor. */
        memmove(s, s + nprev, m * sizeof *s);
        memmove(x, x + nprev, m * sizeof *x);
        memmove(r, r + nprev, m * sizeof *r);
        nprev = m;
        assert_int_equal(gj_grains_clear(g), GJ_OK);
    }
    const double len = travel - 40.0;
    c.phi = area / (width * len);
    for (size_t k = 0; k < SEAM_BINS; k++) c.seam[k] /= width * len / SEAM_BINS;
    for (size_t k = 0; k < c.x_bins; k++) c.across[k] /= width / (double)c.x_bins * len;
    const char *names[] = {"redraws", "retopped", "dropped", "steps", "blocks", "max_overlap"};
    double *values[] = {&c.redraws, &c.retopped, &c.dropped, &c.steps, &c.blocks, &c.packed};
    for (size_t k = 0; k < sizeof names / sizeof names[0]; k++)
        assert_int_equal(gj_jet_diagnostic(j, names[k], values[k]), GJ_OK);
    free(s);
    free(x);
    free(r);
    free(y);
    gj_grains_destroy(g);
    gj_jet_destroy(j);
    return c;
}

/* Every column at phi 0.82 within 0.01: globally, in every seam bin and
 * every bin across; no overlap beyond relax_tol = 1e-3 (the entrance check
 * relies on it). */
static void check_column(double width, double p, double seed, size_t blocks)
{
    const column c = run_column(width, p, seed, blocks);
    double lo = 1.0, hi = 0.0, xlo = 1.0, xhi = 0.0;
    for (size_t k = 0; k < SEAM_BINS; k++) {
        lo = fmin(lo, c.seam[k]);
        hi = fmax(hi, c.seam[k]);
    }
    for (size_t k = 0; k < c.x_bins; k++) {
        xlo = fmin(xlo, c.across[k]);
        xhi = fmax(xhi, c.across[k]);
    }
    print_message("width %g p %g seed %g, %.0f blocks: phi %.4f, seams %.4f - %.4f, across %.4f - "
                  "%.4f, largest overlap %.3g; %.1f steps a block, %.0f redraws, %.0f with the "
                  "top drawn again, %.0f grains dropped\n",
                  width, p, seed, c.blocks, c.phi, lo, hi, xlo, xhi, c.max_overlap,
                  c.steps / c.blocks, c.redraws, c.retopped, c.dropped);
    assert_true(fabs(c.phi - 0.82) <= 0.01);
    assert_true(lo >= 0.81 && hi <= 0.83);
    assert_true(xlo >= 0.81 && xhi <= 0.83);
    assert_true(c.max_overlap <= 1e-3 + 1e-9 && c.packed <= 1e-3);
}

/* 10^5 blocks in all at the defaults (phi 0.82, p 0.4, relax_tol 1e-3):
 * most of them narrow, where the packing is cheap and jams most often. */
static void many_blocks(void **state)
{
    (void)state;
    static const struct {
        double width;
        size_t seeds, blocks;
    } runs[] = {{16.0, 5, 17000}, {40.0, 2, 5000}, {80.0, 2, 2500}};
    size_t total = 0;
    for (size_t k = 0; k < sizeof runs / sizeof runs[0]; k++)
        for (size_t q = 0; q < runs[k].seeds; q++) {
            check_column(runs[k].width, 0.4, (double)(q + 1), runs[k].blocks);
            total += runs[k].blocks;
        }
    assert_true(total == 100000);
}

/* Monodisperse grains (they order more readily and jammed the old packer
 * at this width). */
static void monodisperse_blocks(void **state)
{
    (void)state;
    check_column(80.0, 0.0, 2.0, 300);
}

int main(int argc, char **argv)
{
    static const struct CMUnitTest flight[] = {cmocka_unit_test(free_flight)};
    static const struct CMUnitTest det[] = {cmocka_unit_test(determinism),
                                            cmocka_unit_test(jammed_determinism),
                                            cmocka_unit_test(no_repetition)};
    static const struct CMUnitTest err[] = {cmocka_unit_test(errors)};
    static const struct CMUnitTest many[] = {cmocka_unit_test(many_blocks),
                                             cmocka_unit_test(monodisperse_blocks)};
    static const gj_test_group groups[] = {GJ_GROUP("flight", flight), GJ_GROUP("determinism", det),
                                           GJ_GROUP("errors", err), GJ_GROUP("blocks", many)};
    return gj_test_main(argc, argv, groups, sizeof groups / sizeof groups[0]);
}

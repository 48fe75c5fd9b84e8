/* The jet source through the public API: a jet 40 radii wide (20
 * diameters) moved in free flight by the real stepper, with the measured
 * packing fraction across it, the overlaps, the mass flux, the bookkeeping
 * against the boundary's deletions; determinism; no block repeated; errors. */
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
    assert_int_equal(gj_grains_get_field(g, GJ_FIELD_X, s.n, s.x), GJ_OK);
    assert_int_equal(gj_grains_get_field(g, GJ_FIELD_Y, s.n, s.y), GJ_OK);
    assert_int_equal(gj_grains_get_field(g, GJ_FIELD_R, s.n, s.r), GJ_OK);
    assert_int_equal(gj_grains_get_field(g, GJ_FIELD_VX, s.n, s.vx), GJ_OK);
    assert_int_equal(gj_grains_get_field(g, GJ_FIELD_VY, s.n, s.vy), GJ_OK);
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
        assert_int_equal(gj_jet_injected(j, &injected), GJ_OK);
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
    assert_int_equal(gj_jet_injected(NULL, NULL), GJ_ERR_NULL);
    gj_assert_fails(gj_jet_injected(j, NULL), GJ_ERR_NULL, gj_jet_errmsg(j), "count");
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
     * sweep, tests/test_api_sweep.py: it made blocks for ever). */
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
    assert_int_equal(gj_jet_injected(j, &injected), GJ_OK);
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

int main(int argc, char **argv)
{
    static const struct CMUnitTest flight[] = {cmocka_unit_test(free_flight)};
    static const struct CMUnitTest det[] = {cmocka_unit_test(determinism),
                                            cmocka_unit_test(no_repetition)};
    static const struct CMUnitTest err[] = {cmocka_unit_test(errors)};
    static const gj_test_group groups[] = {GJ_GROUP("flight", flight), GJ_GROUP("determinism", det),
                                           GJ_GROUP("errors", err)};
    return gj_test_main(argc, argv, groups, sizeof groups / sizeof groups[0]);
}

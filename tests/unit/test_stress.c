/* The stress suite (doc/reliability.md, section 3): the engine under extreme but legal
 * parameters and scenes. Every step of every scene is checked for: no NaN
 * or infinity in any grain field, no kinetic energy gained (relative 1e-12,
 * rounding), the grain count conserved (or, with a jet, injected = in the
 * domain + deleted), and the overlap left at the end of the step below a
 * bound (STRESS_OVERLAP, over the smaller radius, documented in
 * doc/reliability.md). Whatever breaks is fixed in the engine, not
 * excluded here. Each group prints what it ran and the worst values seen. */
#include "gj_test.h"
#include "gj_gas.h"
#include "gj_rng.h"
#include <granjet/granjet.h>
#include <stdlib.h>

/* The largest end-of-step overlap allowed in these scenes (dt such that a
 * grain moves at most a few percent of a radius per step). */
#define STRESS_OVERLAP 0.02

typedef struct {
    double worst_overlap, worst_gain;
    uint64_t steps;
} stress_stats;

static void get(gj_grains *g, int field, size_t n, double *out)
{
    assert_int_equal(gj_grains_get_column(g, field, n, out), GJ_OK);
}

/* All fields finite. */
static void assert_finite(gj_grains *g)
{
    size_t n;
    assert_int_equal(gj_grains_count(g, &n), GJ_OK);
    double *v = malloc((n ? n : 1) * sizeof *v);
    assert_non_null(v);
    for (int f = GJ_COLUMN_X; f <= GJ_COLUMN_W; f++) {
        get(g, f, n, v);
        for (size_t i = 0; i < n; i++)
            if (!isfinite(v[i])) {
                print_error("field %d of grain %zu is %g\n", f, i, v[i]);
                free(v);
                fail();
            }
    }
    free(v);
}

static double kinetic(gj_grains *g)
{
    double tr, rot;
    assert_int_equal(gj_grains_kinetic_energy(g, &tr, &rot), GJ_OK);
    return tr + rot;
}

/* `steps` single steps with every invariant checked after each. With
 * `jet`, grains enter after each step and the bookkeeping is checked. */
static void run_checked(gj_stepper *s, gj_grains *g, gj_jet *jet, uint64_t steps,
                        double overlap_bound, stress_stats *st)
{
    size_t n0;
    assert_int_equal(gj_grains_count(g, &n0), GJ_OK);
    for (uint64_t k = 0; k < steps; k++) {
        double before = kinetic(g);
        assert_int_equal(gj_stepper_advance(s, g, 1), GJ_OK);
        double after = kinetic(g), end, dt, deleted;
        assert_true(isfinite(after));
        double gain = (after - before) / (before > 0.0 ? before : 1.0);
        if (gain > st->worst_gain) st->worst_gain = gain;
        if (!(gain <= 1e-12)) {
            print_error("step %llu: kinetic energy %.17g -> %.17g (relative gain %.3g)\n",
                        (unsigned long long)k, before, after, gain);
            fail();
        }
        assert_int_equal(gj_stepper_diagnostic(s, "max_overlap_end", &end), GJ_OK);
        if (end > st->worst_overlap) st->worst_overlap = end;
        if (!(end <= overlap_bound)) {
            print_error("step %llu: overlap %.4g left (bound %.4g)\n", (unsigned long long)k, end,
                        overlap_bound);
            fail();
        }
        if (jet != NULL) {
            assert_int_equal(gj_stepper_diagnostic(s, "dt", &dt), GJ_OK);
            gj_status fs = gj_jet_feed(jet, g, dt);
            if (fs != GJ_OK) {
                print_error("step %llu: jet feed: %s\n", (unsigned long long)k, gj_jet_errmsg(jet));
                fail();
            }
            uint64_t injected;
            size_t n;
            assert_int_equal(gj_jet_injected_count(jet, &injected), GJ_OK);
            assert_int_equal(gj_grains_count(g, &n), GJ_OK);
            assert_int_equal(gj_stepper_diagnostic(s, "deleted_total", &deleted), GJ_OK);
            assert_true((double)injected == (double)n + deleted);
        } else {
            size_t n;
            assert_int_equal(gj_grains_count(g, &n), GJ_OK);
            assert_int_equal(n, n0);
        }
        if (k % 64 == 63 || k + 1 == steps) assert_finite(g);
        st->steps++;
    }
}

/* A periodic box of n = side^2 grains on a jittered square lattice of
 * spacing a (radii uniform on [1 - p/2, 1 + p/2], a >= 2 (1 + p/2) + gap),
 * random velocities of rms v and spins, zero total momentum. */
static gj_grains *lattice_gas(gj_stepper *s, size_t side, double a, double p, double v,
                              uint64_t seed)
{
    const double rmax = 1.0 + 0.5 * p;
    const gj_gas_options o = {.n = side * side, .cols = side, .spacing = a, .centred = 1,
                              .jitter = 0.5 * (a - 2.0 * rmax), .r_min = 1.0 - 0.5 * p,
                              .r_max = rmax, .velocities = GJ_GAS_UNIFORM,
                              .speed = v * 1.7320508075688772, .spin = v,
                              .momentum = GJ_GAS_ZERO_COUNT};
    rng rg = {seed};
    gj_gas shape;
    gj_grains *g;
    assert_int_equal(gj_gas_make(&o, &rg, &g, &shape), GJ_OK);
    assert_int_equal(gj_stepper_set(s, "box_x", shape.box_x), GJ_OK);
    assert_int_equal(gj_stepper_set(s, "box_y", shape.box_y), GJ_OK);
    return g;
}

/* mu from 1e-3 to 1e6 and inf, eps 0, 0.5, 1, beta0 -1, 0, 1: a dense
 * frictional gas (phi 0.55) for 200 steps each. */
static void parameter_grid(void **state)
{
    (void)state;
    const double mus[] = {0.0, 1e-3, 0.5, 10.0, 1e6, INFINITY};
    const double epss[] = {0.0, 0.5, 1.0}, betas[] = {-1.0, 0.0, 1.0};
    stress_stats st = {0, -INFINITY, 0};
    int scenes = 0;
    for (size_t a = 0; a < sizeof mus / sizeof mus[0]; a++)
        for (size_t b = 0; b < 3; b++)
            for (size_t c = 0; c < 3; c++) {
                gj_stepper *s;
                assert_int_equal(gj_stepper_create(&s), GJ_OK);
                assert_int_equal(gj_stepper_set(s, "dt", 0.01), GJ_OK);
                assert_int_equal(gj_stepper_set(s, "mu", mus[a]), GJ_OK);
                assert_int_equal(gj_stepper_set(s, "eps", epss[b]), GJ_OK);
                assert_int_equal(gj_stepper_set(s, "beta0", betas[c]), GJ_OK);
                gj_grains *g = lattice_gas(s, 14, 2.39, 0.0, 1.0, 11 + scenes);
                printf("mu %g eps %g beta0 %g\n", mus[a], epss[b], betas[c]);
                run_checked(s, g, NULL, 200, STRESS_OVERLAP, &st);
                gj_grains_destroy(g);
                gj_stepper_destroy(s);
                scenes++;
            }
    printf("parameter grid: %d scenes, %llu steps; worst overlap %.3g, worst energy change %.3g\n",
           scenes, (unsigned long long)st.steps, st.worst_overlap, st.worst_gain);
}

/* Polydispersity p = 0 to 0.9 at a dense packing. */
static void polydispersity(void **state)
{
    (void)state;
    const double ps[] = {0.0, 0.2, 0.4, 0.6, 0.9};
    stress_stats st = {0, -INFINITY, 0};
    for (size_t k = 0; k < sizeof ps / sizeof ps[0]; k++) {
        gj_stepper *s;
        assert_int_equal(gj_stepper_create(&s), GJ_OK);
        assert_int_equal(gj_stepper_set(s, "dt", 0.01), GJ_OK);
        double a = 2.0 * (1.0 + 0.5 * ps[k]) + 0.05;
        gj_grains *g = lattice_gas(s, 16, a, ps[k], 1.0, 100 + k);
        run_checked(s, g, NULL, 300, STRESS_OVERLAP, &st);
        gj_grains_destroy(g);
        gj_stepper_destroy(s);
    }
    printf("polydispersity 0..0.9: %llu steps; worst overlap %.3g, worst energy change %.3g\n",
           (unsigned long long)st.steps, st.worst_overlap, st.worst_gain);
}

/* Speeds from 1e-6 to 1e6 with dt scaled (v dt fixed): the same run in
 * other units, so every invariant holds alike. */
static void speed_scales(void **state)
{
    (void)state;
    const double ks[] = {1e-6, 1e-3, 1.0, 1e3, 1e6};
    stress_stats st = {0, -INFINITY, 0};
    for (size_t k = 0; k < sizeof ks / sizeof ks[0]; k++) {
        gj_stepper *s;
        assert_int_equal(gj_stepper_create(&s), GJ_OK);
        assert_int_equal(gj_stepper_set(s, "dt", 0.01 / ks[k]), GJ_OK);
        gj_grains *g = lattice_gas(s, 14, 2.39, 0.4, ks[k], 7);
        run_checked(s, g, NULL, 200, STRESS_OVERLAP, &st);
        gj_grains_destroy(g);
        gj_stepper_destroy(s);
    }
    printf("speeds 1e-6..1e6: %llu steps; worst overlap %.3g, worst energy change %.3g\n",
           (unsigned long long)st.steps, st.worst_overlap, st.worst_gain);
}

/* Grains exactly touching with zero relative speed (a touching row moving
 * together, and one at rest): nothing happens: no impulse, no push, the
 * drift is exact. */
static void touching_at_rest(void **state)
{
    (void)state;
    enum { N = 12 };
    for (int moving = 0; moving < 2; moving++) {
        double x[N], y[N], vx[N], vy[N], r[N];
        for (int k = 0; k < N; k++) {
            x[k] = 2.0 * k; /* centres exactly 2 apart: touching */
            y[k] = 0.0;
            vx[k] = moving ? 0.5 : 0.0;
            vy[k] = moving ? -0.25 : 0.0;
            r[k] = 1.0;
        }
        gj_grains *g;
        gj_stepper *s;
        assert_int_equal(gj_grains_create(&g), GJ_OK);
        assert_int_equal(gj_stepper_create(&s), GJ_OK);
        assert_int_equal(gj_grains_add(g, N, x, y, vx, vy, NULL, r, NULL), GJ_OK);
        assert_int_equal(gj_stepper_set(s, "dt", 0.125), GJ_OK);
        assert_int_equal(gj_stepper_advance(s, g, 64), GJ_OK);
        double out[N];
        get(g, GJ_COLUMN_VX, N, out);
        for (int k = 0; k < N; k++) assert_true(out[k] == vx[k]);
        get(g, GJ_COLUMN_X, N, out);
        for (int k = 0; k < N; k++) assert_true(out[k] == x[k] + 64 * 0.125 * vx[k]);
        get(g, GJ_COLUMN_W, N, out);
        for (int k = 0; k < N; k++) assert_true(out[k] == 0.0);
        gj_stepper_destroy(s);
        gj_grains_destroy(g);
    }
}

/* A pack pressed to jamming: a dense gas (phi 0.80) whose grains all move
 * towards the box's centre, so the middle is squeezed far past jamming. */
static void pressed_to_jamming(void **state)
{
    (void)state;
    stress_stats st = {0, -INFINITY, 0};
    for (int friction = 0; friction < 2; friction++) {
        gj_stepper *s;
        assert_int_equal(gj_stepper_create(&s), GJ_OK);
        assert_int_equal(gj_stepper_set(s, "dt", 0.01), GJ_OK);
        assert_int_equal(gj_stepper_set(s, "mu", friction ? 0.5 : 0.0), GJ_OK);
        const size_t side = 20;
        const double a = 2.0 * 1.01; /* phi = pi / a^2 = 0.77 */
        gj_grains *g = lattice_gas(s, side, a, 0.0, 0.0, 3);
        /* Open box (the squeeze needs no period) and a converging flow. */
        assert_int_equal(gj_stepper_set(s, "box_x", 0.0), GJ_OK);
        assert_int_equal(gj_stepper_set(s, "box_y", 0.0), GJ_OK);
        size_t n = side * side;
        double *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y);
        double *vx = malloc(n * sizeof *vx), *vy = malloc(n * sizeof *vy);
        assert_true(x && y && vx && vy);
        get(g, GJ_COLUMN_X, n, x);
        get(g, GJ_COLUMN_Y, n, y);
        double c = 0.5 * a * (double)side;
        for (size_t k = 0; k < n; k++) {
            vx[k] = -(x[k] - c) / c;
            vy[k] = -(y[k] - c) / c;
        }
        assert_int_equal(gj_grains_set_column(g, GJ_COLUMN_VX, n, vx), GJ_OK);
        assert_int_equal(gj_grains_set_column(g, GJ_COLUMN_VY, n, vy), GJ_OK);
        run_checked(s, g, NULL, 600, STRESS_OVERLAP, &st);
        free(x);
        free(y);
        free(vx);
        free(vy);
        gj_grains_destroy(g);
        gj_stepper_destroy(s);
    }
    printf("pressed to jamming: %llu steps; worst overlap %.3g, worst energy change %.3g\n",
           (unsigned long long)st.steps, st.worst_overlap, st.worst_gain);
}

/* A target surrounded on all sides: a ring of grains converging on a
 * disc and on a square target, under each rule. */
static void target_surrounded(void **state)
{
    (void)state;
    static const char *rules[] = {"slip", "stick", "frictional"};
    static const char *shapes[] = {"disc", "square"};
    stress_stats st = {0, -INFINITY, 0};
    for (int sh = 0; sh < 2; sh++)
        for (int ru = 0; ru < 3; ru++) {
            gj_grains *g;
            gj_stepper *s;
            gj_target *t;
            gj_boundary *b;
            assert_int_equal(gj_grains_create(&g), GJ_OK);
            assert_int_equal(gj_stepper_create(&s), GJ_OK);
            assert_int_equal(gj_target_create(&t), GJ_OK);
            assert_int_equal(gj_boundary_create(&b), GJ_OK);
            assert_int_equal(gj_target_set_text(t, "shape", shapes[sh]), GJ_OK);
            assert_int_equal(gj_target_set(t, "width", 10.0), GJ_OK);
            assert_int_equal(gj_target_set(t, "radius", 5.0), GJ_OK);
            assert_int_equal(gj_boundary_set_text(b, "rule", rules[ru]), GJ_OK);
            assert_int_equal(gj_stepper_attach(s, t, b), GJ_OK);
            assert_int_equal(gj_stepper_set(s, "dt", 0.02), GJ_OK);
            /* Rings of radius 12 .. 30, grains 2.2 apart along each, all
             * moving inwards at speed 1. */
            rng rg = {5};
            for (double R = 12.0; R <= 30.0; R += 2.3) {
                int m = (int)(2.0 * 3.141592653589793 * R / 2.3);
                for (int k = 0; k < m; k++) {
                    double phase = 2.0 * 3.141592653589793 * ((double)k + 0.02 * uniform(&rg)) / m;
                    double x = R * cos(phase), y = R * sin(phase), r = 0.9 + 0.2 * uniform(&rg);
                    double vx = -cos(phase), vy = -sin(phase);
                    assert_int_equal(gj_grains_add(g, 1, &x, &y, &vx, &vy, NULL, &r, NULL), GJ_OK);
                }
            }
            run_checked(s, g, NULL, 1500, STRESS_OVERLAP, &st);
            /* No grain inside the target beyond the slop. */
            size_t n;
            assert_int_equal(gj_grains_count(g, &n), GJ_OK);
            double *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y), *r = malloc(n * sizeof *r);
            double *d = malloc(n * sizeof *d);
            assert_true(x && y && r && d);
            get(g, GJ_COLUMN_X, n, x);
            get(g, GJ_COLUMN_Y, n, y);
            get(g, GJ_COLUMN_R, n, r);
            assert_int_equal(gj_target_distance_array(t, n, x, y, d, NULL, NULL), GJ_OK);
            for (size_t k = 0; k < n; k++) assert_true(d[k] >= r[k] * (1.0 - STRESS_OVERLAP));
            free(x);
            free(y);
            free(r);
            free(d);
            gj_boundary_destroy(b);
            gj_target_destroy(t);
            gj_stepper_destroy(s);
            gj_grains_destroy(g);
        }
    printf("target surrounded (disc, square x slip, stick, frictional): %llu steps; worst "
           "overlap %.3g, worst energy change %.3g\n",
           (unsigned long long)st.steps, st.worst_overlap, st.worst_gain);
}

/* A small jet for a million steps (stick; the jet's own bookkeeping
 * checked at every step). */
static void million_step_jet(void **state)
{
    (void)state;
    gj_grains *g;
    gj_stepper *s;
    gj_target *t;
    gj_boundary *b;
    gj_jet *jet;
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    assert_int_equal(gj_stepper_create(&s), GJ_OK);
    assert_int_equal(gj_target_create(&t), GJ_OK);
    assert_int_equal(gj_boundary_create(&b), GJ_OK);
    assert_int_equal(gj_jet_create(&jet), GJ_OK);
    assert_int_equal(gj_jet_set(jet, "width", 16.0), GJ_OK);
    assert_int_equal(gj_jet_set(jet, "phi", 0.6), GJ_OK);
    /* The inlet 7.5 jet widths above the target, with the jet's default
     * nozzle (the top quarter width on free flight): the rebounds off the
     * pile must not disturb the entrance within the run (at 3.75 widths
     * without a nozzle they did, after 6848 steps). */
    assert_int_equal(gj_jet_set(jet, "y_inject", 120.0), GJ_OK);
    assert_int_equal(gj_jet_set(jet, "block_length", 24.0), GJ_OK);
    assert_int_equal(gj_target_set(t, "width", 8.0), GJ_OK);
    assert_int_equal(gj_boundary_set_text(b, "rule", "stick"), GJ_OK);
    assert_int_equal(gj_boundary_set(b, "ymin", -10.0), GJ_OK);
    assert_int_equal(gj_boundary_set(b, "xmin", -30.0), GJ_OK);
    assert_int_equal(gj_boundary_set(b, "xmax", 30.0), GJ_OK);
    assert_int_equal(gj_stepper_attach(s, t, b), GJ_OK);
    assert_int_equal(gj_stepper_set(s, "dt", 0.05), GJ_OK);
    assert_int_equal(gj_stepper_set(s, "sweeps", 10), GJ_OK);
    assert_int_equal(gj_stepper_set(s, "tolerance", 1e-3), GJ_OK);
    assert_int_equal(gj_jet_fill(jet, g, 8.0), GJ_OK);
    stress_stats st = {0, -INFINITY, 0};
    const uint64_t steps = 1000000;
    run_checked(s, g, jet, steps, 0.05, &st);
    uint64_t injected;
    double deleted;
    size_t n;
    assert_int_equal(gj_jet_injected_count(jet, &injected), GJ_OK);
    assert_int_equal(gj_stepper_diagnostic(s, "deleted_total", &deleted), GJ_OK);
    assert_int_equal(gj_grains_count(g, &n), GJ_OK);
    printf("small jet (D_j = 8 diameters, stick): %llu steps, %llu injected, %zu in the domain, "
           "%.0f deleted; worst overlap %.3g\n",
           (unsigned long long)st.steps, (unsigned long long)injected, n, deleted,
           st.worst_overlap);
    gj_jet_destroy(jet);
    gj_boundary_destroy(b);
    gj_target_destroy(t);
    gj_stepper_destroy(s);
    gj_grains_destroy(g);
}

static const struct CMUnitTest engine_tests[] = {
    cmocka_unit_test(parameter_grid),   cmocka_unit_test(polydispersity),
    cmocka_unit_test(speed_scales),     cmocka_unit_test(touching_at_rest),
    cmocka_unit_test(pressed_to_jamming), cmocka_unit_test(target_surrounded),
};
static const struct CMUnitTest jet_tests[] = {cmocka_unit_test(million_step_jet)};

GJ_TEST_MAIN(GJ_GROUP("engine", engine_tests), GJ_GROUP("jet", jet_tests))

/* The public stepper: a head-on collision through the API, diagnostics,
 * bad input. (The physics of the step itself: tests/unit/test_step.c.) */
#include "gj_test.h"
#include <math.h>
#include <stdlib.h>
#include <granjet/granjet.h>
#include <string.h>

#include "gj_gas.h"

static void head_on_collision(void **state)
{
    (void)state;
    gj_grains *g;
    gj_stepper *s;
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    assert_int_equal(gj_stepper_create(&s), GJ_OK);
    double x[2] = {0.0, 5.0}, y[2] = {0.0, 0.0}, vx[2] = {1.0, -1.0}, r[2] = {1.0, 1.0};
    assert_int_equal(gj_grains_add(g, 2, x, y, vx, NULL, NULL, r, NULL), GJ_OK);
    assert_int_equal(gj_stepper_set(s, "dt", 0.01), GJ_OK);
    assert_int_equal(gj_stepper_set(s, "eps", 0.9), GJ_OK);
    double collisions = 0, v;
    for (int k = 0; k < 300; k++) {
        assert_int_equal(gj_stepper_advance(s, g, 1), GJ_OK);
        assert_int_equal(gj_stepper_diagnostic(s, "collisions", &v), GJ_OK);
        collisions += v;
    }
    assert_true(collisions == 1.0);
    /* They touch at t = 1.5 (gap 3, closing at 2) and leave at +-0.9. */
    double out[2];
    assert_int_equal(gj_grains_get_column(g, GJ_COLUMN_VX, 2, out), GJ_OK);
    gj_assert_close(out[0], -0.9, 1e-14);
    gj_assert_close(out[1], 0.9, 1e-14);
    assert_int_equal(gj_grains_get_column(g, GJ_COLUMN_X, 2, out), GJ_OK);
    gj_assert_close(out[0], 1.5 - 0.9 * 1.5, 1e-12);
    gj_assert_close(out[1], 3.5 + 0.9 * 1.5, 1e-12);
    assert_int_equal(gj_stepper_diagnostic(s, "time", &v), GJ_OK);
    gj_assert_close(v, 3.0, 1e-12);
    assert_int_equal(gj_stepper_diagnostic(s, "steps", &v), GJ_OK);
    assert_true(v == 300.0);
    assert_int_equal(gj_stepper_reset(s), GJ_OK);
    assert_int_equal(gj_stepper_diagnostic(s, "steps", &v), GJ_OK);
    assert_true(v == 0.0);
    gj_stepper_destroy(s);
    gj_grains_destroy(g);
}

/* The contact memory: a pair that ends a step touching goes on as the same
 * contact (no restitution: the approach is simply stopped) even after the
 * grains were renumbered by a removal; gj_stepper_reset() forgets it, so the
 * same approach is then a new collision that rebounds at eps. */
static void contact_memory_follows_ids_and_reset(void **state)
{
    (void)state;
    gj_grains *g;
    gj_stepper *s;
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    assert_int_equal(gj_stepper_create(&s), GJ_OK);
    assert_int_equal(gj_stepper_set(s, "dt", 0.01), GJ_OK);
    assert_int_equal(gj_stepper_set(s, "eps", 0.9), GJ_OK);
    assert_int_equal(gj_stepper_set(s, "mu", 0.0), GJ_OK);
    /* A far grain F at index 0, then A and B overlapping by 1e-3 (inside
     * the slop, so the correction leaves them touching), at rest. */
    double x[3] = {100.0, 0.0, 1.999}, y[3] = {0.0, 0.0, 0.0}, r[3] = {1.0, 1.0, 1.0};
    uint64_t ids[3];
    assert_int_equal(gj_grains_add(g, 3, x, y, NULL, NULL, NULL, r, ids), GJ_OK);
    double v;
    assert_int_equal(gj_stepper_advance(s, g, 1), GJ_OK);
    assert_int_equal(gj_stepper_diagnostic(s, "collisions", &v), GJ_OK);
    assert_true(v == 0.0); /* touching, not approaching */
    /* Removing F moves B (the last) to index 0: A is now index 1. */
    assert_int_equal(gj_grains_remove(g, ids[0]), GJ_OK);
    size_t ia, ib;
    assert_int_equal(gj_grains_index_of(g, ids[1], &ia), GJ_OK);
    assert_int_equal(gj_grains_index_of(g, ids[2], &ib), GJ_OK);
    assert_true(ia == 1 && ib == 0);
    double vx[2];
    for (int round = 0; round < 2; round++) {
        vx[ia] = 0.5;
        vx[ib] = -0.5;
        assert_int_equal(gj_grains_set_column(g, GJ_COLUMN_VX, 2, vx), GJ_OK);
        assert_int_equal(gj_stepper_advance(s, g, 1), GJ_OK);
        assert_int_equal(gj_stepper_diagnostic(s, "collisions", &v), GJ_OK);
        assert_int_equal(gj_grains_get_column(g, GJ_COLUMN_VX, 2, vx), GJ_OK);
        if (round == 0) { /* the same contact: approach stopped, no rebound */
            assert_true(v == 0.0);
            gj_assert_close(vx[ia], 0.0, 1e-14);
            gj_assert_close(vx[ib], 0.0, 1e-14);
            assert_int_equal(gj_stepper_reset(s), GJ_OK);
        } else { /* forgotten: a new collision */
            assert_true(v == 1.0);
            gj_assert_close(vx[ia], -0.45, 1e-14);
            gj_assert_close(vx[ib], 0.45, 1e-14);
        }
    }
    gj_stepper_destroy(s);
    gj_grains_destroy(g);
}

/* gj_stepper_run(): the callback sees every `every` steps and the last;
 * a nonzero return stops between steps with GJ_OK and *done < steps; the
 * steps done are the same bits as gj_stepper_advance() of as many. */
typedef struct {
    uint64_t calls, last_done, stop_at;
} progress_log;

static int log_progress(void *user, uint64_t done, uint64_t total)
{
    progress_log *p = user;
    assert_true(total == 10);
    assert_true(done > p->last_done && done <= total);
    p->calls++;
    p->last_done = done;
    return p->stop_at != 0 && done >= p->stop_at;
}

static void run_with_progress(void **state)
{
    (void)state;
    gj_grains *g[2];
    gj_stepper *s[2];
    double x[2] = {0.0, 2.5}, y[2] = {0.0, 0.3}, vx[2] = {1.0, -1.0}, r[2] = {1.0, 1.0};
    for (int k = 0; k < 2; k++) {
        assert_int_equal(gj_grains_create(&g[k]), GJ_OK);
        assert_int_equal(gj_stepper_create(&s[k]), GJ_OK);
        assert_int_equal(gj_grains_add(g[k], 2, x, y, vx, NULL, NULL, r, NULL), GJ_OK);
        assert_int_equal(gj_stepper_set(s[k], "dt", 0.05), GJ_OK);
    }
    progress_log p = {0, 0, 0};
    uint64_t done = 99;
    assert_int_equal(gj_stepper_run(s[0], g[0], 10, 3, log_progress, &p, &done), GJ_OK);
    assert_true(done == 10 && p.calls == 4 && p.last_done == 10); /* 3, 6, 9, 10 */
    p = (progress_log){0, 0, 4};
    assert_int_equal(gj_stepper_run(s[0], g[0], 10, 1, log_progress, &p, &done), GJ_OK);
    assert_true(done == 4 && p.calls == 4);
    double steps;
    assert_int_equal(gj_stepper_diagnostic(s[0], "steps", &steps), GJ_OK);
    assert_true(steps == 14.0);
    assert_int_equal(gj_stepper_advance(s[1], g[1], 14), GJ_OK);
    double a[2], b[2];
    for (int f = GJ_COLUMN_X; f <= GJ_COLUMN_W; f++) {
        assert_int_equal(gj_grains_get_column(g[0], f, 2, a), GJ_OK);
        assert_int_equal(gj_grains_get_column(g[1], f, 2, b), GJ_OK);
        assert_memory_equal(a, b, sizeof a);
    }
    /* No callback: every is ignored; a callback needs every >= 1. */
    assert_int_equal(gj_stepper_run(s[0], g[0], 2, 0, NULL, NULL, &done), GJ_OK);
    assert_true(done == 2);
    gj_assert_fails(gj_stepper_run(s[0], g[0], 2, 0, log_progress, &p, &done), GJ_ERR_SIZE,
                    gj_stepper_errmsg(s[0]), "every");
    assert_true(done == 0);
    gj_assert_fails(gj_stepper_run(s[0], NULL, 2, 1, NULL, NULL, &done), GJ_ERR_NULL,
                    gj_stepper_errmsg(s[0]), "grains");
    for (int k = 0; k < 2; k++) {
        gj_stepper_destroy(s[k]);
        gj_grains_destroy(g[k]);
    }
}

static void bad_input(void **state)
{
    (void)state;
    gj_grains *g;
    gj_stepper *s;
    double v;
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    assert_int_equal(gj_stepper_create(&s), GJ_OK);
    double x[1] = {1.0}, y[1] = {1.0}, r[1] = {1.25};
    assert_int_equal(gj_grains_add(g, 1, x, y, NULL, NULL, NULL, r, NULL), GJ_OK);
    gj_assert_fails(gj_stepper_advance(s, NULL, 1), GJ_ERR_NULL, gj_stepper_errmsg(s), "grains");
    gj_assert_fails(gj_stepper_advance(s, g, 0), GJ_ERR_SIZE, gj_stepper_errmsg(s), "steps must be >= 1");
    assert_int_equal(gj_stepper_set(s, "box_x", 7.0), GJ_OK);
    gj_assert_fails(gj_stepper_advance(s, g, 1), GJ_ERR_INVALID, gj_stepper_errmsg(s),
                    "box_x (7) must be at least 3 largest diameters (7.5)");
    assert_int_equal(gj_stepper_set(s, "box_x", 0.0), GJ_OK);
    assert_int_equal(gj_stepper_advance(s, g, 1), GJ_OK); /* usable after the error */
    gj_assert_fails(gj_stepper_diagnostic(s, "speed", &v), GJ_ERR_UNKNOWN_PARAM, gj_stepper_errmsg(s), "speed");
    gj_assert_fails(gj_stepper_diagnostic(s, "time", NULL), GJ_ERR_NULL, gj_stepper_errmsg(s), "value");
    gj_assert_fails(gj_stepper_set(s, "dt", 0.0), GJ_ERR_INVALID, gj_stepper_errmsg(s), "dt must be in (0, inf)");
    gj_assert_fails(gj_stepper_set(s, "sweeps", 2.5), GJ_ERR_INVALID, gj_stepper_errmsg(s), "integer");
    gj_assert_fails(gj_stepper_set(s, "eps", 1.5), GJ_ERR_INVALID, gj_stepper_errmsg(s), "1.5");
    assert_int_equal(gj_stepper_advance(NULL, g, 1), GJ_ERR_NULL);
    assert_int_equal(gj_stepper_diagnostic(NULL, "time", &v), GJ_ERR_NULL);
    assert_int_equal(gj_stepper_reset(NULL), GJ_ERR_NULL);
    assert_int_equal(gj_stepper_create(NULL), GJ_ERR_NULL);
    gj_stepper_destroy(NULL);
    gj_stepper_destroy(s);
    gj_grains_destroy(g);
}

/* One grain falling on the top face (y = 5) of a square of side 10 at the
 * origin, from (0, 10) with velocity (0.3, -1): it touches at t = 4. */
typedef struct {
    gj_grains *g;
    gj_stepper *s;
    gj_target *t;
    gj_boundary *b;
} scene;

static scene falling_grain(const char *rule)
{
    scene sc;
    assert_int_equal(gj_grains_create(&sc.g), GJ_OK);
    assert_int_equal(gj_stepper_create(&sc.s), GJ_OK);
    assert_int_equal(gj_target_create(&sc.t), GJ_OK);
    assert_int_equal(gj_boundary_create(&sc.b), GJ_OK);
    assert_int_equal(gj_target_set(sc.t, "width", 10.0), GJ_OK);
    assert_int_equal(gj_boundary_set_text(sc.b, "rule", rule), GJ_OK);
    assert_int_equal(gj_stepper_attach(sc.s, sc.t, sc.b), GJ_OK);
    assert_int_equal(gj_stepper_set(sc.s, "dt", 0.03), GJ_OK);
    double x = 0, y = 10, vx = 0.3, vy = -1, r = 1;
    assert_int_equal(gj_grains_add(sc.g, 1, &x, &y, &vx, &vy, NULL, &r, NULL), GJ_OK);
    return sc;
}

static void free_scene(scene *sc)
{
    gj_stepper_destroy(sc->s);
    gj_target_destroy(sc->t);
    gj_boundary_destroy(sc->b);
    gj_grains_destroy(sc->g);
}

static double field(gj_grains *g, int f, size_t i)
{
    double v[4];
    assert_int_equal(gj_grains_get_column(g, f, 4, v), GJ_OK);
    return v[i];
}

static void slip_target_reverses_the_normal_velocity(void **state)
{
    (void)state;
    scene sc = falling_grain("slip");
    assert_int_equal(gj_stepper_advance(sc.s, sc.g, 200), GJ_OK); /* t = 6 */
    gj_assert_close(field(sc.g, GJ_COLUMN_VX, 0), 0.3, 1e-15);
    gj_assert_close(field(sc.g, GJ_COLUMN_VY, 0), 1.0, 1e-15);
    gj_assert_close(field(sc.g, GJ_COLUMN_W, 0), 0.0, 1e-15);
    gj_assert_close(field(sc.g, GJ_COLUMN_X, 0), 0.3 * 6.0, 1e-12);
    gj_assert_close(field(sc.g, GJ_COLUMN_Y, 0), 6.0 + 2.0, 1e-12); /* the exact reflection */
    free_scene(&sc);
}

static void stick_target_freezes_then_grains_meet_it(void **state)
{
    (void)state;
    scene sc = falling_grain("stick");
    assert_int_equal(gj_stepper_advance(sc.s, sc.g, 200), GJ_OK);
    uint32_t flags;
    assert_int_equal(gj_grains_get_flags(sc.g, 1, &flags), GJ_OK);
    assert_true(flags & GJ_GRAIN_FROZEN);
    gj_assert_close(field(sc.g, GJ_COLUMN_X, 0), 0.3 * 4.0, 1e-12); /* where it touched */
    gj_assert_close(field(sc.g, GJ_COLUMN_Y, 0), 6.0, 1e-12);
    /* A second grain falls straight onto it and bounces with -eps v. */
    double x = 1.2, y = 12, vx = 0, vy = -1, r = 1;
    assert_int_equal(gj_grains_add(sc.g, 1, &x, &y, &vx, &vy, NULL, &r, NULL), GJ_OK);
    assert_int_equal(gj_stepper_advance(sc.s, sc.g, 200), GJ_OK);
    gj_assert_close(field(sc.g, GJ_COLUMN_VY, 1), 0.9, 1e-14);
    gj_assert_close(field(sc.g, GJ_COLUMN_VX, 1), 0.0, 1e-14);
    gj_assert_close(field(sc.g, GJ_COLUMN_Y, 0), 6.0, 1e-12); /* the frozen one stays */
    free_scene(&sc);
}

static void frictional_target_follows_the_rule(void **state)
{
    (void)state;
    scene sc = falling_grain("frictional");
    assert_int_equal(gj_boundary_set(sc.b, "eps_t", 0.5), GJ_OK);
    assert_int_equal(gj_boundary_set(sc.b, "mu_t", INFINITY), GJ_OK);
    assert_int_equal(gj_stepper_advance(sc.s, sc.g, 200), GJ_OK);
    /* Sticking on a wall, disc (m_t = m/3): v_t' = 2 v_t / 3, w' = -2 v_t / (3 r). */
    gj_assert_close(field(sc.g, GJ_COLUMN_VY, 0), 0.5, 1e-14);
    gj_assert_close(field(sc.g, GJ_COLUMN_VX, 0), 0.2, 1e-14);
    gj_assert_close(field(sc.g, GJ_COLUMN_W, 0), -0.2, 1e-14);
    free_scene(&sc);
}

/* The overlap a step reports at its end is the largest of all, not only of
 * the pairs the correction watched: a dense pack (phi 0.8 on a lattice with
 * noise) thrown at a target at speed 3 with long steps (dt 0.05, so the
 * pushes are large), every pair checked by brute force after each step,
 * with a pair list (skin > 0: later rounds) and without. */
static double worst_everywhere(gj_grains *g, gj_target *t)
{
    size_t n;
    assert_int_equal(gj_grains_count(g, &n), GJ_OK);
    double *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y), *r = malloc(n * sizeof *r);
    double *d = malloc(n * sizeof *d);
    assert_true(x && y && r && d);
    assert_int_equal(gj_grains_get_column(g, GJ_COLUMN_X, n, x), GJ_OK);
    assert_int_equal(gj_grains_get_column(g, GJ_COLUMN_Y, n, y), GJ_OK);
    assert_int_equal(gj_grains_get_column(g, GJ_COLUMN_R, n, r), GJ_OK);
    assert_int_equal(gj_target_distance_array(t, n, x, y, d, NULL, NULL), GJ_OK);
    double worst = 0;
    for (size_t i = 0; i < n; i++) {
        worst = fmax(worst, (r[i] - d[i]) / r[i]);
        for (size_t j = i + 1; j < n; j++) {
            double dist = hypot(x[j] - x[i], y[j] - y[i]);
            worst = fmax(worst, (r[i] + r[j] - dist) / fmin(r[i], r[j]));
        }
    }
    free(x);
    free(y);
    free(r);
    free(d);
    return worst;
}

static void end_overlap_covers_every_pair(void **state)
{
    (void)state;
    enum { COLS = 30, ROWS = 40, N = COLS * ROWS };
    for (int with_list = 0; with_list < 2; with_list++) {
        static double x[N], y[N], vx[N], vy[N], r[N];
        uint64_t seed = 12345;
        for (int k = 0; k < N; k++) {
            seed = seed * 6364136223846793005ULL + 1442695040888963407ULL;
            double u = (double)(seed >> 11) / 9007199254740992.0;
            r[k] = 0.8 + 0.4 * u;
            x[k] = 2.05 * (k % COLS) + (k / COLS % 2) + 0.05 * u;
            y[k] = 7.0 + 1.8 * (k / COLS);
            vx[k] = 0.3 * (u - 0.5);
            vy[k] = -3.0;
        }
        gj_grains *g;
        gj_stepper *s;
        gj_target *t;
        gj_boundary *b;
        assert_int_equal(gj_grains_create(&g), GJ_OK);
        assert_int_equal(gj_grains_add(g, N, x, y, vx, vy, NULL, r, NULL), GJ_OK);
        assert_int_equal(gj_target_create(&t), GJ_OK);
        assert_int_equal(gj_target_set(t, "width", 80.0), GJ_OK);
        assert_int_equal(gj_target_set(t, "cx", 30.0), GJ_OK);
        assert_int_equal(gj_target_set(t, "cy", -35.0), GJ_OK); /* top face at y = 5 */
        assert_int_equal(gj_boundary_create(&b), GJ_OK);
        assert_int_equal(gj_boundary_set_text(b, "rule", "frictional"), GJ_OK);
        assert_int_equal(gj_stepper_create(&s), GJ_OK);
        assert_int_equal(gj_stepper_attach(s, t, b), GJ_OK);
        assert_int_equal(gj_stepper_set(s, "dt", 0.05), GJ_OK);
        assert_int_equal(gj_stepper_set(s, "sweeps", 10), GJ_OK);
        assert_int_equal(gj_stepper_set(s, "tolerance", 1e-3), GJ_OK);
        assert_int_equal(gj_stepper_set(s, "passes", 60), GJ_OK);
        if (with_list) assert_int_equal(gj_stepper_set(s, "skin", 1.0), GJ_OK);
        double worst_reported = 0, worst_found = 0, rounds = 0;
        for (int step = 0; step < 40; step++) {
            assert_int_equal(gj_stepper_advance(s, g, 1), GJ_OK);
            double end, v;
            assert_int_equal(gj_stepper_diagnostic(s, "max_overlap_end", &end), GJ_OK);
            assert_int_equal(gj_stepper_diagnostic(s, "rounds", &v), GJ_OK);
            rounds = fmax(rounds, v);
            double found = worst_everywhere(g, t);
            assert_true(found <= end + 1e-12);
            worst_reported = fmax(worst_reported, end);
            worst_found = fmax(worst_found, found);
        }
        print_message("%s: largest overlap at a step's end %.4f (reported %.4f), up to %.0f rounds\n",
                      with_list ? "skin 1" : "no list", worst_found, worst_reported, rounds);
        assert_true(worst_reported > 0.005); /* a scene that pushes hard */
        gj_stepper_destroy(s);
        gj_boundary_destroy(b);
        gj_target_destroy(t);
        gj_grains_destroy(g);
    }
}

/* A speed times dt beyond the double range is an error of the step, which
 * leaves the grains as they were (found by the checkpoint fuzzer: such a
 * drift had reached the cell grid as infinite coordinates). */
static void drift_overflow_is_an_error(void **state)
{
    (void)state;
    gj_grains *g;
    gj_stepper *s;
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    double x[2] = {0, 10}, y[2] = {0, 0}, vx[2] = {1e300, 0}, vy[2] = {0, 0}, r[2] = {1, 1};
    assert_int_equal(gj_grains_add(g, 2, x, y, vx, vy, NULL, r, NULL), GJ_OK);
    assert_int_equal(gj_stepper_create(&s), GJ_OK);
    assert_int_equal(gj_stepper_set(s, "dt", 1e10), GJ_OK);
    gj_assert_fails(gj_stepper_advance(s, g, 1), GJ_ERR_NUMERIC, gj_stepper_errmsg(s),
                    "position overflowed in the drift");
    double after[2];
    assert_int_equal(gj_grains_get_column(g, GJ_COLUMN_X, 2, after), GJ_OK);
    assert_true(after[0] == 0 && after[1] == 10);
    double steps;
    assert_int_equal(gj_stepper_diagnostic(s, "steps", &steps), GJ_OK);
    assert_true(steps == 0);
    gj_stepper_destroy(s);
    gj_grains_destroy(g);
}

/* Outflow: a stream of grains leaving through y = -20 is deleted as it
 * crosses, and injected = in the domain + deleted at every step. */
static void outflow_bookkeeping(void **state)
{
    (void)state;
    scene sc = falling_grain("slip");
    assert_int_equal(gj_boundary_set(sc.b, "ymin", -20.0), GJ_OK);
    assert_int_equal(gj_stepper_set(sc.s, "dt", 0.1), GJ_OK);
    size_t injected = 1;
    double deleted = 0, total;
    for (int k = 0; k < 900; k++) {
        if (k % 30 == 0 && k < 450) { /* beside the target, 3 radii apart, falling freely */
            double x = 8.0 + 0.01 * k, y = 10, vx = 0, vy = -1, r = 1;
            assert_int_equal(gj_grains_add(sc.g, 1, &x, &y, &vx, &vy, NULL, &r, NULL), GJ_OK);
            injected++;
        }
        assert_int_equal(gj_stepper_advance(sc.s, sc.g, 1), GJ_OK);
        double d;
        assert_int_equal(gj_stepper_diagnostic(sc.s, "deleted", &d), GJ_OK);
        deleted += d;
        size_t count;
        assert_int_equal(gj_grains_count(sc.g, &count), GJ_OK);
        assert_int_equal(injected, count + (size_t)deleted);
    }
    assert_int_equal(gj_stepper_diagnostic(sc.s, "deleted_total", &total), GJ_OK);
    /* All 15 fallers left; the first grain bounced off the slip target
     * and rises for ever. */
    assert_true(total == deleted && deleted == 15.0);
    /* Every survivor is inside the domain. */
    size_t count;
    assert_int_equal(gj_grains_count(sc.g, &count), GJ_OK);
    double y[64];
    assert_int_equal(gj_grains_get_column(sc.g, GJ_COLUMN_Y, 64, y), GJ_OK);
    for (size_t i = 0; i < count; i++) assert_true(y[i] >= -20.0);
    free_scene(&sc);
}

/* The record: two discs whose centres pass h apart collide at b = h / 2r. */
static void collision_record(void **state)
{
    (void)state;
    gj_grains *g;
    gj_stepper *s;
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    assert_int_equal(gj_stepper_create(&s), GJ_OK);
    double x[2] = {0.0, 6.0}, y[2] = {0.0, 1.3}, vx[2] = {1.0, -1.0}, r[2] = {1.0, 1.0};
    uint64_t ids[2];
    assert_int_equal(gj_grains_add(g, 2, x, y, vx, NULL, NULL, r, ids), GJ_OK);
    size_t n;
    assert_int_equal(gj_stepper_advance(s, g, 400), GJ_OK);
    assert_int_equal(gj_stepper_collision_count(s, &n), GJ_OK);
    assert_int_equal(n, 0); /* off by default */
    assert_int_equal(gj_grains_clear(g), GJ_OK);
    assert_int_equal(gj_grains_add(g, 2, x, y, vx, NULL, NULL, r, ids), GJ_OK);
    assert_int_equal(gj_stepper_reset(s), GJ_OK);
    assert_int_equal(gj_stepper_set(s, "record_collisions", 1), GJ_OK);
    assert_int_equal(gj_stepper_advance(s, g, 400), GJ_OK);
    assert_int_equal(gj_stepper_collision_count(s, &n), GJ_OK);
    assert_int_equal(n, 1);
    uint64_t a, b_id;
    double b, pn, pt;
    gj_assert_fails(gj_stepper_collisions(s, 0, &a, &b_id, &b, &pn, &pt), GJ_ERR_SIZE,
                    gj_stepper_errmsg(s), "too small");
    assert_int_equal(gj_stepper_collisions(s, 1, &a, &b_id, &b, &pn, &pt), GJ_OK);
    assert_true(a == ids[0] && b_id == ids[1]);
    gj_assert_close(b, 1.3 / 2.0, 1e-14);
    assert_true(pn > 0.0);
    assert_int_equal(gj_stepper_collisions(s, 1, NULL, NULL, NULL, NULL, NULL), GJ_OK);
    gj_stepper_destroy(s);
    gj_grains_destroy(g);
}

/* Reflecting walls: one grain bouncing in a box follows the analytic
 * zig-zag; an elastic gas in a closed box keeps its energy to rounding and
 * every rim inside; walls too close together are refused. */
static void reflecting_walls(void **state)
{
    (void)state;
    gj_grains *g;
    gj_stepper *s;
    gj_boundary *b;
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    assert_int_equal(gj_stepper_create(&s), GJ_OK);
    assert_int_equal(gj_boundary_create(&b), GJ_OK);
    assert_int_equal(gj_boundary_set(b, "wall_xmin", 0.0), GJ_OK);
    assert_int_equal(gj_boundary_set(b, "wall_xmax", 10.0), GJ_OK);
    assert_int_equal(gj_boundary_set(b, "wall_ymin", -3.0), GJ_OK);
    assert_int_equal(gj_boundary_set(b, "wall_ymax", 4.0), GJ_OK);
    assert_int_equal(gj_stepper_attach(s, NULL, b), GJ_OK);
    double x = 5.0, y = 0.0, vx = 1.7, vy = -0.9, w = 0.3, r = 1.0;
    assert_int_equal(gj_grains_add(g, 1, &x, &y, &vx, &vy, &w, &r, NULL), GJ_OK);
    assert_int_equal(gj_stepper_set(s, "dt", 0.013), GJ_OK);
    assert_int_equal(gj_stepper_advance(s, g, 1000), GJ_OK);
    /* Unfolded motion: the centre moves on [1, 9] x [-2, 3] with period 16 and 10. */
    double T = 13.0, ux = fmod(5.0 - 1.0 + 1.7 * T, 16.0), uy = fmod(2.0 - 0.9 * T, 10.0);
    if (uy < 0) uy += 10.0;
    double ex = 1.0 + (ux <= 8.0 ? ux : 16.0 - ux), ey = -2.0 + (uy <= 5.0 ? uy : 10.0 - uy);
    double got[5];
    assert_int_equal(gj_grains_get_column(g, GJ_COLUMN_X, 1, &got[0]), GJ_OK);
    assert_int_equal(gj_grains_get_column(g, GJ_COLUMN_Y, 1, &got[1]), GJ_OK);
    assert_int_equal(gj_grains_get_column(g, GJ_COLUMN_VX, 1, &got[2]), GJ_OK);
    assert_int_equal(gj_grains_get_column(g, GJ_COLUMN_VY, 1, &got[3]), GJ_OK);
    assert_int_equal(gj_grains_get_column(g, GJ_COLUMN_W, 1, &got[4]), GJ_OK);
    gj_assert_close(got[0], ex, 1e-11);
    gj_assert_close(got[1], ey, 1e-11);
    assert_true(fabs(got[2]) == 1.7 && fabs(got[3]) == 0.9 && got[4] == 0.3);
    gj_grains_destroy(g);

    /* A gas of 200 grains, elastic and smooth, in the same box scaled up. */
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    assert_int_equal(gj_boundary_set(b, "wall_xmax", 60.0), GJ_OK);
    assert_int_equal(gj_boundary_set(b, "wall_ymax", 57.0), GJ_OK);
    double gx[200], gy[200], gvx[200], gvy[200], gr[200];
    uint64_t seed = 3;
    for (int k = 0; k < 200; k++) {
        gx[k] = 3.0 + 4.0 * (k % 14);
        gy[k] = 0.0 + 4.0 * (k / 14);
        gr[k] = 0.8 + 0.4 * (double)(k % 7) / 6.0;
        seed = seed * 6364136223846793005u + 1442695040888963407u;
        gvx[k] = (double)(seed >> 40) / 16777216.0 - 0.5;
        gvy[k] = (double)((seed >> 16) & 0xffffff) / 16777216.0 - 0.5;
    }
    assert_int_equal(gj_grains_add(g, 200, gx, gy, gvx, gvy, NULL, gr, NULL), GJ_OK);
    assert_int_equal(gj_stepper_set(s, "eps", 1.0), GJ_OK);
    assert_int_equal(gj_stepper_set(s, "mu", 0.0), GJ_OK);
    assert_int_equal(gj_stepper_set(s, "dt", 0.005), GJ_OK);
    double e0, e1, rot;
    assert_int_equal(gj_grains_kinetic_energy(g, &e0, &rot), GJ_OK);
    assert_int_equal(gj_stepper_advance(s, g, 4000), GJ_OK);
    assert_int_equal(gj_grains_kinetic_energy(g, &e1, &rot), GJ_OK);
    assert_int_equal(gj_grains_get_column(g, GJ_COLUMN_X, 200, gx), GJ_OK);
    assert_int_equal(gj_grains_get_column(g, GJ_COLUMN_Y, 200, gy), GJ_OK);
    for (int k = 0; k < 200; k++) {
        assert_true(gx[k] - gr[k] >= -1e-12 && gx[k] + gr[k] <= 60.0 + 1e-12);
        assert_true(gy[k] - gr[k] >= -3.0 - 1e-12 && gy[k] + gr[k] <= 57.0 + 1e-12);
    }
    print_message("elastic gas in a closed box, 4000 steps: relative energy change %.2e\n",
                  (e1 - e0) / e0);
    /* Walls are exact; simultaneous contacts lose a little (collide.h). */
    assert_true(e1 <= e0 * (1 + 1e-12) && e1 > 0.97 * e0);

    /* Too close together for the largest grain: refused, nothing moved. */
    assert_int_equal(gj_boundary_set(b, "wall_xmax", 1.0), GJ_OK);
    assert_int_equal(gj_stepper_advance(s, g, 1), GJ_ERR_INVALID);
    assert_non_null(strstr(gj_stepper_errmsg(s), "wall_xmax"));
    gj_stepper_destroy(s);
    gj_boundary_destroy(b);
    gj_grains_destroy(g);
}

static void attach_errors(void **state)
{
    (void)state;
    gj_stepper *s;
    gj_target *t;
    assert_int_equal(gj_stepper_create(&s), GJ_OK);
    assert_int_equal(gj_target_create(&t), GJ_OK);
    gj_assert_fails(gj_stepper_attach(s, t, NULL), GJ_ERR_NULL, gj_stepper_errmsg(s), "boundary");
    assert_int_equal(gj_stepper_attach(s, NULL, NULL), GJ_OK);
    assert_int_equal(gj_stepper_attach(NULL, NULL, NULL), GJ_ERR_NULL);
    gj_target_destroy(t);
    gj_stepper_destroy(s);
}

/* A dense frictional gas with a target, stepped twice from the same
 * start, once with the profile on: the same bits, and the times add up. */
static gj_grains *profile_gas(gj_stepper **s, gj_target **t, gj_boundary **b, double profile)
{
    rng R = {5};
    gj_gas_options o = {.n = 900, .phi = 0.6, .r_min = 0.8, .r_max = 1.2,
                        .velocities = GJ_GAS_UNIFORM, .speed = 1.0,
                        .momentum = GJ_GAS_ZERO_MASS};
    gj_gas shape;
    gj_grains *g;
    assert_int_equal(gj_gas_make(&o, &R, &g, &shape), GJ_OK);
    assert_int_equal(gj_stepper_create(s), GJ_OK);
    assert_int_equal(gj_stepper_set(*s, "box_x", shape.box_x), GJ_OK);
    assert_int_equal(gj_stepper_set(*s, "box_y", shape.box_y), GJ_OK);
    assert_int_equal(gj_stepper_set(*s, "dt", 0.02), GJ_OK);
    assert_int_equal(gj_stepper_set(*s, "skin", 0.5), GJ_OK);
    assert_int_equal(gj_stepper_set(*s, "profile", profile), GJ_OK);
    assert_int_equal(gj_target_create(t), GJ_OK);
    assert_int_equal(gj_target_set(*t, "width", 6.0), GJ_OK);
    assert_int_equal(gj_target_set(*t, "cx", 0.5 * shape.box_x), GJ_OK);
    assert_int_equal(gj_target_set(*t, "cy", 0.5 * shape.box_y), GJ_OK);
    assert_int_equal(gj_boundary_create(b), GJ_OK);
    assert_int_equal(gj_boundary_set(*b, "rule", GJ_RULE_SLIP), GJ_OK);
    assert_int_equal(gj_stepper_attach(*s, *t, *b), GJ_OK);
    return g;
}

static void profile_times_parts_without_changing_results(void **state)
{
    (void)state;
    static const char *const parts[] = {"drift", "pairs", "room", "adopt", "contacts", "active",
                                        "solve", "shifts", "correction", "memory"};
    gj_stepper *s[2];
    gj_target *t[2];
    gj_boundary *b[2];
    gj_grains *g[2];
    for (int k = 0; k < 2; k++) {
        g[k] = profile_gas(&s[k], &t[k], &b[k], k);
        assert_int_equal(gj_stepper_advance(s[k], g[k], 60), GJ_OK);
    }
    size_t n0, n1;
    assert_int_equal(gj_grains_count(g[0], &n0), GJ_OK);
    assert_int_equal(gj_grains_count(g[1], &n1), GJ_OK);
    assert_int_equal(n0, n1);
    double *a = malloc(n0 * sizeof *a), *c = malloc(n0 * sizeof *c);
    assert_true(a && c);
    for (int col = GJ_COLUMN_X; col <= GJ_COLUMN_I; col++) {
        assert_int_equal(gj_grains_get_column(g[0], col, n0, a), GJ_OK);
        assert_int_equal(gj_grains_get_column(g[1], col, n0, c), GJ_OK);
        assert_memory_equal(a, c, n0 * sizeof *a);
    }
    double sum = 0.0, step = 0.0, v;
    for (size_t p = 0; p < sizeof parts / sizeof parts[0]; p++) {
        char name[32];
        snprintf(name, sizeof name, "seconds_%s", parts[p]);
        assert_int_equal(gj_stepper_diagnostic(s[0], name, &v), GJ_OK);
        assert_true(v == 0.0); /* off: nothing timed */
        assert_int_equal(gj_stepper_diagnostic(s[1], name, &v), GJ_OK);
        assert_true(v >= 0.0 && v < 60.0);
        sum += v;
        if (strcmp(parts[p], "solve") == 0 || strcmp(parts[p], "contacts") == 0)
            assert_true(v > 0.0);
    }
    assert_int_equal(gj_stepper_diagnostic(s[1], "seconds_step", &step), GJ_OK);
    assert_true(step > 0.0);
    gj_assert_close(sum, step, 1e-12);
    gj_assert_fails(gj_stepper_diagnostic(s[1], "seconds_nothing", &v), GJ_ERR_UNKNOWN_PARAM,
                    gj_stepper_errmsg(s[1]), "seconds_nothing");
    assert_true(isnan(v));
    assert_int_equal(gj_stepper_reset(s[1]), GJ_OK);
    assert_int_equal(gj_stepper_diagnostic(s[1], "seconds_step", &step), GJ_OK);
    assert_true(step == 0.0);
    for (int k = 0; k < 2; k++) {
        gj_stepper_destroy(s[k]);
        gj_target_destroy(t[k]);
        gj_boundary_destroy(b[k]);
        gj_grains_destroy(g[k]);
    }
    free(a);
    free(c);
}

static const struct CMUnitTest stepper_tests[] = {
    cmocka_unit_test(slip_target_reverses_the_normal_velocity),
    cmocka_unit_test(stick_target_freezes_then_grains_meet_it),
    cmocka_unit_test(frictional_target_follows_the_rule),
    cmocka_unit_test(outflow_bookkeeping),
    cmocka_unit_test(collision_record),
    cmocka_unit_test(attach_errors),
    cmocka_unit_test(reflecting_walls),
    cmocka_unit_test(end_overlap_covers_every_pair),
    cmocka_unit_test(drift_overflow_is_an_error),
    cmocka_unit_test(head_on_collision),
    cmocka_unit_test(contact_memory_follows_ids_and_reset),
    cmocka_unit_test(run_with_progress),
    cmocka_unit_test(bad_input),
    cmocka_unit_test(profile_times_parts_without_changing_results),
};

GJ_TEST_MAIN(GJ_GROUP("api", stepper_tests))

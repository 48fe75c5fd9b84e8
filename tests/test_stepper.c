/* The public stepper: a head-on collision through the API, diagnostics,
 * bad input. (The physics of the step itself: tests/test_step.c.) */
#include "gj_test.h"
#include <granjet/granjet.h>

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
    assert_int_equal(gj_grains_get_field(g, GJ_FIELD_VX, 2, out), GJ_OK);
    gj_assert_close(out[0], -0.9, 1e-14);
    gj_assert_close(out[1], 0.9, 1e-14);
    assert_int_equal(gj_grains_get_field(g, GJ_FIELD_X, 2, out), GJ_OK);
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

static const struct CMUnitTest stepper_tests[] = {
    cmocka_unit_test(head_on_collision),
    cmocka_unit_test(bad_input),
};

GJ_TEST_MAIN(GJ_GROUP("api", stepper_tests))

/* Target geometry through the public API: signed distances and normals
 * against hand-computed cases (faces, corners, inside, on the surface, far
 * away), the normal as the unit gradient of the distance, the disc against
 * the square, the array form, bounds, bad input. */
#include "gj_test.h"
#include "gj_rng.h"
#include <stdlib.h>
#include <granjet/granjet.h>

static gj_target *new_target(const char *shape)
{
    gj_target *t = NULL;
    assert_int_equal(gj_target_create(&t), GJ_OK);
    assert_non_null(t);
    if (shape != NULL) assert_int_equal(gj_target_set_text(t, "shape", shape), GJ_OK);
    return t;
}

static double dist(gj_target *t, double x, double y)
{
    double d = NAN;
    assert_int_equal(gj_target_distance(t, x, y, &d, NULL, NULL), GJ_OK);
    return d;
}

/* Distance and normal at (x, y) must be (d, nx, ny) to within tol. */
#define assert_query(t, x, y, d, nx, ny, tol)                                       \
    do {                                                                            \
        double qd_ = NAN, qx_ = NAN, qy_ = NAN;                                     \
        assert_int_equal(gj_target_distance((t), (x), (y), &qd_, &qx_, &qy_), GJ_OK); \
        gj_assert_close(qd_, (d), (tol));                                           \
        gj_assert_close(qx_, (nx), (tol));                                          \
        gj_assert_close(qy_, (ny), (tol));                                          \
    } while (0)

/* ---- Squares and rectangles ---------------------------------------------------- */

static void square_by_hand(void **state)
{
    (void)state;
    gj_target *t = new_target(NULL);
    /* The default: the paper's square, side 100, centred at the origin. */
    double v = -1;
    assert_int_equal(gj_target_get(t, "shape", &v), GJ_OK);
    assert_true(v == GJ_TARGET_SQUARE);
    assert_int_equal(gj_target_get(t, "width", &v), GJ_OK);
    assert_true(v == 100.0);
    double b[4];
    assert_int_equal(gj_target_bounds(t, &b[0], &b[1], &b[2], &b[3]), GJ_OK);
    assert_true(b[0] == -50 && b[1] == -50 && b[2] == 50 && b[3] == 50);
    /* Beside each face: the distance to the face, its normal (exact). */
    assert_query(t, 60, 0, 10, 1, 0, 0);
    assert_query(t, -60, 10, 10, -1, 0, 0);
    assert_query(t, 5, 70, 20, 0, 1, 0);
    assert_query(t, 49.5, -51, 1, 0, -1, 0);
    /* Outside a corner: the distance to the corner, the direction from it. */
    assert_query(t, 53, 54, 5, 0.6, 0.8, 1e-15);
    assert_query(t, -53, -54, 5, -0.6, -0.8, 1e-15);
    assert_query(t, -54, 53, 5, -0.8, 0.6, 1e-15);
    assert_query(t, 54, -53, 5, 0.8, -0.6, 1e-15);
    /* Inside: minus the distance to the nearest face, that face's normal. */
    assert_query(t, 40, 10, -10, 1, 0, 0);
    assert_query(t, -10, -45, -5, 0, -1, 0);
    assert_query(t, -49, 3, -1, -1, 0, 0);
    /* The documented tie-breaks on the medial axis: the centre takes +x,
     * -0.0 counts as +, a diagonal takes the x face of its side. */
    assert_query(t, 0, 0, -50, 1, 0, 0);
    assert_query(t, -0.0, -0.0, -50, 1, 0, 0);
    assert_query(t, 30, 30, -20, 1, 0, 0);
    assert_query(t, -30, 30, -20, -1, 0, 0);
    assert_query(t, 0, 20, -30, 0, 1, 0);  /* on the x centre line, nearer the top */
    assert_query(t, 20, 0, -30, 1, 0, 0);  /* on the y centre line */
    /* On the surface: 0 exactly, the face's normal; a corner takes x. */
    assert_query(t, 50, 20, 0, 1, 0, 0);
    assert_query(t, 20, -50, 0, 0, -1, 0);
    assert_query(t, 50, 50, 0, 1, 0, 0);
    assert_query(t, -50, -50, 0, -1, 0, 0);
    /* Far away: still exact, and not overflowing near the double limit. */
    assert_query(t, 1e6, 0, 1e6 - 50, 1, 0, 0);
    assert_query(t, 1e6, 1e6, sqrt(2.0) * (1e6 - 50), sqrt(0.5), sqrt(0.5), 1e-15);
    double d = dist(t, 1e300, 1e300);
    gj_assert_close(d / 1e300, sqrt(2.0), 1e-15);
    /* Moving the centre moves everything. */
    assert_int_equal(gj_target_set(t, "cx", 10), GJ_OK);
    assert_int_equal(gj_target_set(t, "cy", -20), GJ_OK);
    assert_query(t, 70, -20, 10, 1, 0, 0);
    assert_query(t, 63, 34, 5, 0.6, 0.8, 1e-15);
    assert_int_equal(gj_target_bounds(t, &b[0], &b[1], &b[2], &b[3]), GJ_OK);
    assert_true(b[0] == -40 && b[1] == -70 && b[2] == 60 && b[3] == 30);
    /* A square ignores height and radius. */
    assert_int_equal(gj_target_set(t, "height", 3), GJ_OK);
    assert_int_equal(gj_target_set(t, "radius", 7), GJ_OK);
    assert_query(t, 63, 34, 5, 0.6, 0.8, 1e-15);
    gj_target_destroy(t);
}

static void rectangle_by_hand(void **state)
{
    (void)state;
    gj_target *t = new_target("rectangle");
    double v;
    assert_int_equal(gj_target_get(t, "shape", &v), GJ_OK);
    assert_true(v == GJ_TARGET_RECTANGLE);
    assert_int_equal(gj_target_set(t, "width", 40), GJ_OK);
    assert_int_equal(gj_target_set(t, "height", 10), GJ_OK);
    assert_int_equal(gj_target_set(t, "cx", 3), GJ_OK);
    assert_int_equal(gj_target_set(t, "cy", -7), GJ_OK);
    double b[4];
    assert_int_equal(gj_target_bounds(t, &b[0], &b[1], &b[2], &b[3]), GJ_OK);
    assert_true(b[0] == -17 && b[1] == -12 && b[2] == 23 && b[3] == -2);
    assert_query(t, 28, -7, 5, 1, 0, 0);
    assert_query(t, 3, -15, 3, 0, -1, 0);
    assert_query(t, 26, 2, 5, 0.6, 0.8, 1e-15);  /* corner (23, -2) + (3, 4) */
    assert_query(t, -20, -16, 5, -0.6, -0.8, 1e-15);
    /* Wide: the centre is nearest the top and bottom faces, +y by the rule. */
    assert_query(t, 3, -7, -5, 0, 1, 0);
    assert_query(t, 13, -8, -4, 0, -1, 0);
    assert_query(t, 20, -7, -3, 1, 0, 0); /* near the right end */
    /* Tall: the centre is nearest the side faces, +x by the rule. */
    assert_int_equal(gj_target_set(t, "width", 4), GJ_OK);
    assert_int_equal(gj_target_set(t, "height", 30), GJ_OK);
    assert_query(t, 3, -7, -2, 1, 0, 0);
    assert_query(t, 3, 7, -1, 0, 1, 0);
    /* width == height: the same bits as a square. */
    gj_target *sq = new_target("square");
    assert_int_equal(gj_target_set(t, "width", 12.5), GJ_OK);
    assert_int_equal(gj_target_set(t, "height", 12.5), GJ_OK);
    assert_int_equal(gj_target_set(sq, "width", 12.5), GJ_OK);
    assert_int_equal(gj_target_set(sq, "cx", 3), GJ_OK);
    assert_int_equal(gj_target_set(sq, "cy", -7), GJ_OK);
    rng R = {4};
    for (int k = 0; k < 1000; k++) {
        double x = between(&R, -20, 20), y = between(&R, -20, 20);
        double a[3], c[3];
        assert_int_equal(gj_target_distance(t, x, y, &a[0], &a[1], &a[2]), GJ_OK);
        assert_int_equal(gj_target_distance(sq, x, y, &c[0], &c[1], &c[2]), GJ_OK);
        assert_memory_equal(a, c, sizeof a);
    }
    gj_target_destroy(sq);
    gj_target_destroy(t);
}

/* ---- Discs ----------------------------------------------------------------------- */

static void disc_by_hand(void **state)
{
    (void)state;
    gj_target *t = new_target("disc");
    double b[4];
    assert_int_equal(gj_target_bounds(t, &b[0], &b[1], &b[2], &b[3]), GJ_OK);
    assert_true(b[0] == -50 && b[1] == -50 && b[2] == 50 && b[3] == 50); /* default diameter 100 */
    assert_int_equal(gj_target_set(t, "radius", 5), GJ_OK);
    assert_int_equal(gj_target_set(t, "cx", 1), GJ_OK);
    assert_int_equal(gj_target_set(t, "cy", 2), GJ_OK);
    assert_query(t, 9, 2, 3, 1, 0, 0);
    assert_query(t, 1, -1, -2, 0, -1, 0);
    assert_query(t, 4, 6, 0, 0.6, 0.8, 1e-15);   /* on the surface */
    assert_query(t, -5, -6, 5, -0.6, -0.8, 1e-15); /* (-6, -8) from the centre */
    assert_query(t, 1, 2, -5, 1, 0, 0);          /* the centre: documented (1, 0) */
    assert_query(t, 1e6 + 1, 2, 1e6 - 5, 1, 0, 0);
    gj_assert_close(dist(t, 3e300, 4e300) / 1e300, 5.0, 1e-15);
    assert_int_equal(gj_target_bounds(t, &b[0], &b[1], &b[2], &b[3]), GJ_OK);
    assert_true(b[0] == -4 && b[1] == -3 && b[2] == 6 && b[3] == 7);
    /* A disc ignores width and height. */
    assert_int_equal(gj_target_set(t, "width", 1), GJ_OK);
    assert_query(t, 9, 2, 3, 1, 0, 0);
    gj_target_destroy(t);
}

/* The inscribed disc (radius R) lies inside the square of side 2R, which
 * lies inside the circumscribed disc (radius R sqrt 2): their distances are
 * ordered everywhere, agree on the axes where the disc touches the square
 * (exactly) and at the corners for the circumscribed disc, and tend to each
 * other far away. */
static void disc_against_square(void **state)
{
    (void)state;
    const double R = 7.0;
    gj_target *sq = new_target("square"), *in = new_target("disc"), *out = new_target("disc");
    assert_int_equal(gj_target_set(sq, "width", 2 * R), GJ_OK);
    assert_int_equal(gj_target_set(in, "radius", R), GJ_OK);
    assert_int_equal(gj_target_set(out, "radius", R * sqrt(2.0)), GJ_OK);
    rng Rg = {8};
    for (int k = 0; k < 5000; k++) {
        double x = between(&Rg, -30, 30), y = between(&Rg, -30, 30);
        double ds = dist(sq, x, y), di = dist(in, x, y), dc = dist(out, x, y);
        assert_true(dc <= ds + 1e-12);
        assert_true(ds <= di + 1e-12);
    }
    for (double s = 0; s <= 100; s += 12.5) {
        assert_true(dist(sq, R + s, 0) == dist(in, R + s, 0));
        assert_true(dist(sq, 0, -R - s) == dist(in, 0, -R - s));
        /* Beyond a corner, along the diagonal: square and circumscribed disc. */
        gj_assert_close(dist(sq, R + s, R + s), s * sqrt(2.0), 1e-13);
        gj_assert_close(dist(out, R + s, R + s), s * sqrt(2.0), 1e-13);
    }
    gj_assert_close(dist(out, R, R), 0.0, 1e-14);
    gj_assert_close(dist(sq, R, R), 0.0, 0.0);
    double far = 1e7;
    gj_assert_close(dist(sq, far, 0.3 * far) / dist(in, far, 0.3 * far), 1.0, 1e-6);
    gj_target_destroy(sq);
    gj_target_destroy(in);
    gj_target_destroy(out);
}

/* ---- The normal is the unit gradient -------------------------------------------------- */

/* Central differences of the distance with step h at points at least delta
 * from the medial axis (where d has a kink) must give the normal; the normal
 * has length 1 everywhere; and p - d n lies on the surface. */
static void check_gradient(gj_target *t, int disc, double hx, double hy, double cx, double cy)
{
    rng R = {31};
    const double h = 1e-5, delta = 1e-2;
    int tested = 0;
    for (int k = 0; k < 20000; k++) {
        double x = cx + between(&R, -3 * hx, 3 * hx), y = cy + between(&R, -3 * hy, 3 * hy);
        double d, nx, ny;
        assert_int_equal(gj_target_distance(t, x, y, &d, &nx, &ny), GJ_OK);
        gj_assert_close(nx * nx + ny * ny, 1.0, 1e-15);
        /* The closest surface point. */
        gj_assert_close(dist(t, x - d * nx, y - d * ny), 0.0, 1e-12);
        double u = x - cx, v = y - cy;
        if (disc) {
            if (hypot(u, v) < delta) continue;
        } else {
            double qx = fabs(u) - hx, qy = fabs(v) - hy;
            int inside = qx < delta && qy < delta;
            if (inside && (fabs(qx - qy) < delta || fabs(u) < delta || fabs(v) < delta)) continue;
        }
        double gx = (dist(t, x + h, y) - dist(t, x - h, y)) / (2 * h);
        double gy = (dist(t, x, y + h) - dist(t, x, y - h)) / (2 * h);
        gj_assert_close(gx, nx, 1e-6);
        gj_assert_close(gy, ny, 1e-6);
        tested++;
    }
    assert_true(tested > 15000);
}

static void normal_is_gradient(void **state)
{
    (void)state;
    gj_target *t = new_target("rectangle");
    assert_int_equal(gj_target_set(t, "width", 8), GJ_OK);
    assert_int_equal(gj_target_set(t, "height", 5), GJ_OK);
    assert_int_equal(gj_target_set(t, "cx", -2), GJ_OK);
    assert_int_equal(gj_target_set(t, "cy", 1.5), GJ_OK);
    check_gradient(t, 0, 4, 2.5, -2, 1.5);
    assert_int_equal(gj_target_set_text(t, "shape", "square"), GJ_OK);
    check_gradient(t, 0, 4, 4, -2, 1.5);
    assert_int_equal(gj_target_set_text(t, "shape", "disc"), GJ_OK);
    assert_int_equal(gj_target_set(t, "radius", 3), GJ_OK);
    check_gradient(t, 1, 3, 3, -2, 1.5);
    gj_target_destroy(t);
}

/* ---- Arrays ------------------------------------------------------------------------------ */

static void array_matches_points(void **state)
{
    (void)state;
    rng R = {12};
    enum { N = 300 };
    double x[N], y[N], d[N], nx[N], ny[N], d2[N];
    for (int i = 0; i < N; i++) {
        x[i] = between(&R, -80, 80);
        y[i] = between(&R, -80, 80);
    }
    const char *shapes[] = {"square", "rectangle", "disc"};
    gj_target *t = new_target(NULL);
    assert_int_equal(gj_target_set(t, "height", 30), GJ_OK);
    for (int s = 0; s < 3; s++) {
        assert_int_equal(gj_target_set_text(t, "shape", shapes[s]), GJ_OK);
        assert_int_equal(gj_target_distance_array(t, N, x, y, d, nx, ny), GJ_OK);
        for (int i = 0; i < N; i++) {
            double e[3], got[3] = {d[i], nx[i], ny[i]};
            assert_int_equal(gj_target_distance(t, x[i], y[i], &e[0], &e[1], &e[2]), GJ_OK);
            assert_memory_equal(e, got, sizeof e);
        }
        /* Normals not wanted. */
        assert_int_equal(gj_target_distance_array(t, N, x, y, d2, NULL, NULL), GJ_OK);
        assert_memory_equal(d, d2, sizeof d);
    }
    /* A bad point anywhere: nothing written. */
    for (int i = 0; i < N; i++) d[i] = nx[i] = 42.0;
    double keep = y[N - 1];
    y[N - 1] = NAN;
    gj_assert_fails(gj_target_distance_array(t, N, x, y, d, nx, NULL), GJ_ERR_INVALID,
                    gj_target_errmsg(t), "y[299] must be finite");
    y[N - 1] = keep;
    x[7] = -INFINITY;
    gj_assert_fails(gj_target_distance_array(t, N, x, y, d, nx, ny), GJ_ERR_INVALID,
                    gj_target_errmsg(t), "x[7] must be finite, got -inf");
    for (int i = 0; i < N; i++) assert_true(d[i] == 42.0 && nx[i] == 42.0);
    assert_int_equal(gj_target_distance_array(t, 0, x, y, d, NULL, NULL), GJ_OK);
    gj_assert_fails(gj_target_distance_array(t, SIZE_MAX, x, y, d, NULL, NULL), GJ_ERR_SIZE,
                    gj_target_errmsg(t), "not a possible array length");
    gj_assert_fails(gj_target_distance_array(t, 1, NULL, y, d, NULL, NULL), GJ_ERR_NULL,
                    gj_target_errmsg(t), "x must not be NULL");
    gj_assert_fails(gj_target_distance_array(t, 1, x, NULL, d, NULL, NULL), GJ_ERR_NULL,
                    gj_target_errmsg(t), "y must not be NULL");
    gj_assert_fails(gj_target_distance_array(t, 1, x, y, NULL, NULL, NULL), GJ_ERR_NULL,
                    gj_target_errmsg(t), "distance must not be NULL");
    gj_target_destroy(t);
}

/* ---- Bad input ------------------------------------------------------------------------------ */

static void bad_input(void **state)
{
    (void)state;
    double d = 7, nx = 7, ny = 7, b = 0, x = 0;
    assert_int_equal(gj_target_create(NULL), GJ_ERR_NULL);
    gj_target_destroy(NULL);
    assert_int_equal(gj_target_distance(NULL, 0, 0, &d, &nx, &ny), GJ_ERR_NULL);
    assert_int_equal(gj_target_distance_array(NULL, 1, &x, &x, &d, NULL, NULL), GJ_ERR_NULL);
    assert_int_equal(gj_target_bounds(NULL, &b, &b, &b, &b), GJ_ERR_NULL);

    gj_target *t = new_target(NULL);
    gj_assert_fails(gj_target_distance(t, NAN, 0, &d, &nx, &ny), GJ_ERR_INVALID,
                    gj_target_errmsg(t), "x must be finite, got");
    gj_assert_fails(gj_target_distance(t, 0, INFINITY, &d, &nx, &ny), GJ_ERR_INVALID,
                    gj_target_errmsg(t), "y must be finite, got inf");
    gj_assert_fails(gj_target_distance(t, 0, 0, NULL, &nx, &ny), GJ_ERR_NULL, gj_target_errmsg(t),
                    "distance must not be NULL");
    assert_true(isnan(d) && isnan(nx) && isnan(ny)); /* a failure's outputs are NaN */
    gj_assert_fails(gj_target_bounds(t, &b, NULL, &b, &b), GJ_ERR_NULL, gj_target_errmsg(t), "ymin");
    /* Parameters: sizes > 0, a shape among the three. */
    gj_assert_fails(gj_target_set(t, "width", 0), GJ_ERR_INVALID, gj_target_errmsg(t),
                    "width must be in (0, inf), got 0");
    gj_assert_fails(gj_target_set(t, "height", -1), GJ_ERR_INVALID, gj_target_errmsg(t), "-1");
    gj_assert_fails(gj_target_set(t, "radius", INFINITY), GJ_ERR_INVALID, gj_target_errmsg(t),
                    "radius");
    gj_assert_fails(gj_target_set(t, "cx", INFINITY), GJ_ERR_INVALID, gj_target_errmsg(t), "cx");
    gj_assert_fails(gj_target_set_text(t, "shape", "triangle"), GJ_ERR_PARSE, gj_target_errmsg(t),
                    "shape must be one of square, rectangle, disc, got 'triangle'");
    gj_assert_fails(gj_target_set(t, "shape", 3), GJ_ERR_INVALID, gj_target_errmsg(t), "shape");
    assert_int_equal(gj_target_set(t, "shape", GJ_TARGET_DISC), GJ_OK);
    char buf[16];
    assert_int_equal(gj_target_get_text(t, "shape", buf, sizeof buf), GJ_OK);
    assert_string_equal(buf, "disc");
    /* Results that overflow a double: an error, not an infinite distance. */
    assert_int_equal(gj_target_set(t, "cx", 1.5e308), GJ_OK);
    gj_assert_fails(gj_target_distance(t, -1.5e308, 0, &d, &nx, &ny), GJ_ERR_NUMERIC,
                    gj_target_errmsg(t), "overflows");
    assert_true(isnan(d)); /* a failure's output is NaN */
    double px[] = {0, -1.5e308}, py[] = {0, 0}, pd[2] = {5, 5};
    gj_assert_fails(gj_target_distance_array(t, 2, px, py, pd, NULL, NULL), GJ_ERR_NUMERIC,
                    gj_target_errmsg(t), "point 1");
    assert_true(pd[0] == 5 && pd[1] == 5);
    assert_int_equal(gj_target_set(t, "radius", 1e308), GJ_OK);
    gj_assert_fails(gj_target_bounds(t, &b, &b, &b, &b), GJ_ERR_NUMERIC, gj_target_errmsg(t),
                    "bounding box");
    gj_target_destroy(t);
}

static const struct CMUnitTest box_tests[] = {
    cmocka_unit_test(square_by_hand),
    cmocka_unit_test(rectangle_by_hand),
};
static const struct CMUnitTest disc_tests[] = {
    cmocka_unit_test(disc_by_hand),
    cmocka_unit_test(disc_against_square),
};
static const struct CMUnitTest gradient_tests[] = {
    cmocka_unit_test(normal_is_gradient),
};
static const struct CMUnitTest array_tests[] = {
    cmocka_unit_test(array_matches_points),
};
static const struct CMUnitTest errors_tests[] = {
    cmocka_unit_test(bad_input),
};

GJ_TEST_MAIN(GJ_GROUP("box", box_tests), GJ_GROUP("disc", disc_tests),
             GJ_GROUP("gradient", gradient_tests), GJ_GROUP("array", array_tests),
             GJ_GROUP("errors", errors_tests))

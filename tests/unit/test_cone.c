/* Cone angle and A - B: the Psi0 <-> A - B conversions, estimates from
 * synthetic outflows whose angle is known, time windows, bad input. */
#include "gj_test.h"
#include "gj_rng.h"
#include <stdlib.h>
#include <granjet/granjet.h>

#define PI 3.14159265358979323846
#define DEG (PI / 180.0)

/* ---- Synthetic grains --------------------------------------------------- */

typedef struct {
    size_t n, cap;
    double *x, *y, *vx, *vy, *m;
} frame;

static frame *frame_new(size_t cap)
{
    frame *f = calloc(1, sizeof *f);
    assert_non_null(f);
    f->cap = cap;
    f->x = malloc(cap * sizeof(double));
    f->y = malloc(cap * sizeof(double));
    f->vx = malloc(cap * sizeof(double));
    f->vy = malloc(cap * sizeof(double));
    f->m = malloc(cap * sizeof(double));
    assert_true(f->x && f->y && f->vx && f->vy && f->m);
    return f;
}

static void frame_free(frame *f)
{
    free(f->x);
    free(f->y);
    free(f->vx);
    free(f->vy);
    free(f->m);
    free(f);
}

static void frame_add(frame *f, double x, double y, double vx, double vy, double m)
{
    assert_true(f->n < f->cap);
    f->x[f->n] = x;
    f->y[f->n] = y;
    f->vx[f->n] = vx;
    f->vy[f->n] = vy;
    f->m[f->n] = m;
    f->n++;
}

/* The paper's grains: radius uniform on [0.8, 1.2], mass r^2. */
static double grain_mass(rng *r)
{
    double rad = between(r, 0.8, 1.2);
    return rad * rad;
}

/* count grains in the sheet leaving on `side` (+1 right, -1 left) of the
 * centre line cx at angle psi from -y, speed 1, each velocity component
 * jittered uniformly on [-noise, noise]; positions drawn in [x0, x1] (outward
 * distance from cx) and [y0, y1]. mass < 0: polydisperse masses. */
static void add_sheet(frame *f, rng *r, size_t count, int side, double psi, double noise,
                      double cx, double x0, double x1, double y0, double y1, double mass)
{
    for (size_t i = 0; i < count; i++) {
        double x = cx + side * between(r, x0, x1);
        double y = between(r, y0, y1);
        double vx = side * sin(psi) + between(r, -noise, noise);
        double vy = -cos(psi) + between(r, -noise, noise);
        frame_add(f, x, y, vx, vy, mass < 0 ? grain_mass(r) : mass);
    }
}

/* Grains that must be ignored: the incoming jet and the flow turning near
 * the target, with velocities that would pull the angle far off. */
static void add_distractors(frame *f, rng *r, size_t count, double x0, double x1, double y0,
                            double y1)
{
    for (size_t i = 0; i < count; i++) {
        double x = between(r, x0, x1), y = between(r, y0, y1);
        if (i % 2 == 0)
            frame_add(f, x, y, 0.05 * between(r, -1, 1), -1.0, grain_mass(r));
        else
            frame_add(f, x, y, x > 0 ? -3.0 : 3.0, 2.0, grain_mass(r)); /* inward, upward */
    }
}

static gj_cone *new_cone(void)
{
    gj_cone *h = NULL;
    assert_int_equal(gj_cone_create(&h), GJ_OK);
    assert_non_null(h);
    return h;
}

static double estimate(gj_cone *h, const frame *f, int weighted, size_t *selected)
{
    double psi0 = NAN;
    gj_status st = gj_cone_estimate(h, f->n, f->x, f->y, f->vx, f->vy, weighted ? f->m : NULL,
                                    &psi0, selected);
    if (st != GJ_OK) print_error("estimate: %s\n", gj_cone_errmsg(h));
    assert_int_equal(st, GJ_OK);
    return psi0;
}

/* Statistical tolerance for an angle from N_eff noisy unit velocities with
 * per-component standard deviation sigma: the angle's standard error is
 * sigma / sqrt(N_eff) whatever psi (the errors of V_out and V_y enter with
 * weights cos psi and sin psi). Five standard errors: a correct estimator
 * fails with probability < 1e-6 for a random seed; the seed is fixed. */
static double angle_tolerance(const frame *f, size_t first, size_t count, double noise)
{
    double sm = 0, sm2 = 0;
    for (size_t i = first; i < first + count; i++) {
        sm += f->m[i];
        sm2 += f->m[i] * f->m[i];
    }
    double n_eff = sm * sm / sm2, sigma = noise / sqrt(3.0);
    return 5.0 * sigma / sqrt(n_eff);
}

/* ---- Psi0 <-> A - B ----------------------------------------------------- */

static void paper_reference(void **state)
{
    (void)state;
    gj_cone *h = new_cone();
    double psi0 = 0, ab = 0;
    assert_int_equal(gj_cone_psi0_from_ab(h, 0.35, 0.5, &psi0), GJ_OK);
    print_message("A - B = 0.35 at chi = 0.5: Psi0 = %.6f degrees\n", psi0 / DEG);
    assert_true(fabs(psi0 / DEG - 34.4) <= 0.05);
    gj_assert_close(psi0, acos(1.0 - 0.35 * 0.5), 1e-15);
    gj_assert_close(psi0 / DEG, 34.411508669769447667, 1e-13); /* mpmath */
    assert_int_equal(gj_cone_ab_from_psi0(h, psi0, 0.5, &ab), GJ_OK);
    gj_assert_close(ab, 0.35, 1e-15);
    /* Ends: ab chi = 0 and 2 give 0 and pi (the sheet going straight back). */
    assert_int_equal(gj_cone_psi0_from_ab(h, 0.0, 0.5, &psi0), GJ_OK);
    assert_true(psi0 == 0.0);
    assert_int_equal(gj_cone_psi0_from_ab(h, 4.0, 0.5, &psi0), GJ_OK);
    gj_assert_close(psi0, PI, 1e-15);
    assert_int_equal(gj_cone_ab_from_psi0(h, PI, 0.5, &ab), GJ_OK);
    gj_assert_close(ab, 4.0, 1e-15);
    gj_cone_destroy(h);
}

static void conversions_round_trip(void **state)
{
    (void)state;
    gj_cone *h = new_cone();
    const double chis[] = {1e-6, 0.01, 0.5, 1.0, 3.0, 1e3};
    double worst_ab = 0, worst_psi = 0;
    for (size_t c = 0; c < sizeof chis / sizeof chis[0]; c++) {
        double chi = chis[c];
        /* ab chi over (0, 2], geometrically from 1e-300. */
        for (int k = 0; k <= 3000; k++) {
            double x = 2.0 * pow(10.0, -0.1 * k), ab = x / chi, psi0, back;
            assert_int_equal(gj_cone_psi0_from_ab(h, ab, chi, &psi0), GJ_OK);
            assert_int_equal(gj_cone_ab_from_psi0(h, psi0, chi, &back), GJ_OK);
            worst_ab = fmax(worst_ab, fabs(back - ab) / ab);
        }
        /* psi0 over [0, pi - 0.01]: the inverse is ill-conditioned only at pi. */
        for (int k = 0; k <= 3000; k++) {
            double psi0 = (PI - 0.01) * k / 3000.0, ab, back;
            assert_int_equal(gj_cone_ab_from_psi0(h, psi0, chi, &ab), GJ_OK);
            assert_int_equal(gj_cone_psi0_from_ab(h, ab, chi, &back), GJ_OK);
            worst_psi = fmax(worst_psi, fabs(back - psi0));
        }
    }
    print_message("round trips: ab relative %.3g, psi0 absolute %.3g rad\n", worst_ab, worst_psi);
    assert_true(worst_ab <= 1e-14);
    assert_true(worst_psi <= 1e-12);
    gj_cone_destroy(h);
}

static void small_chi_forms(void **state)
{
    (void)state;
    gj_cone *h = new_cone();
    /* psi0 = 2 asin(sqrt(x/2)) = sqrt(2x) (1 + x/12 + 3x^2/160 + ...), x = ab chi;
     * ab = 2 sin^2(psi/2)/chi = psi^2/(2 chi) (1 - psi^2/12 + psi^4/360 - ...).
     * So the relative differences are O(chi) with these slopes; the 1e-5
     * covers rounding in the difference of two nearly equal angles. */
    const double ab = 0.35;
    for (int k = 1; k <= 8; k++) {
        double chi = pow(10.0, -k), x = ab * chi, exact, small;
        assert_int_equal(gj_cone_psi0_from_ab(h, ab, chi, &exact), GJ_OK);
        assert_int_equal(gj_cone_psi0_from_ab_small(h, ab, chi, &small), GJ_OK);
        gj_assert_close(small, sqrt(2.0 * ab * chi), 1e-16);
        double ratio = (exact - small) / small / (x / 12.0);
        if (!(fabs(ratio - 1.0) <= 0.25 * x + 1e-5)) {
            print_error("chi %g: psi0 relative difference / (x/12) = %.9g\n", chi, ratio);
            fail();
        }
        double psi0 = exact, ab_exact, ab_small;
        assert_int_equal(gj_cone_ab_from_psi0(h, psi0, chi, &ab_exact), GJ_OK);
        assert_int_equal(gj_cone_ab_from_psi0_small(h, psi0, chi, &ab_small), GJ_OK);
        ratio = (ab_exact - ab_small) / ab_small / (-psi0 * psi0 / 12.0);
        if (!(fabs(ratio - 1.0) <= 0.04 * psi0 * psi0 + 1e-5)) {
            print_error("chi %g: ab relative difference / (-psi0^2/12) = %.9g\n", chi, ratio);
            fail();
        }
    }
    /* At chi = 0.5 the small form is 1.5% low: a visible, not a rounding, gap. */
    double exact, small;
    assert_int_equal(gj_cone_psi0_from_ab(h, ab, 0.5, &exact), GJ_OK);
    assert_int_equal(gj_cone_psi0_from_ab_small(h, ab, 0.5, &small), GJ_OK);
    assert_true((exact - small) / small > 0.014 && (exact - small) / small < 0.016);
    /* The small form has no upper bound on ab chi. */
    assert_int_equal(gj_cone_psi0_from_ab_small(h, 8.0, 1.0, &small), GJ_OK);
    gj_assert_close(small, 4.0, 1e-15);
    gj_cone_destroy(h);
}

/* ---- Estimates ---------------------------------------------------------- */

static void symmetric_sheets(void **state)
{
    (void)state;
    gj_cone *h = new_cone();
    rng r = {20240601};
    frame *f = frame_new(40000);
    const double psi = 35.0 * DEG, noise = 0.1;
    /* 2 x 10000 grains past the cut (y <= -200), 12000 that are not. */
    add_sheet(f, &r, 10000, +1, psi, noise, 0.0, 0.0, 600.0, -900.0, -200.0, -1.0);
    add_sheet(f, &r, 10000, -1, psi, noise, 0.0, 0.0, 600.0, -900.0, -200.0, -1.0);
    double tol = angle_tolerance(f, 0, 20000, noise);
    add_distractors(f, &r, 12000, -300.0, 300.0, -199.999, 600.0);
    size_t selected = 0;
    double est = estimate(h, f, 1, &selected);
    print_message("symmetric sheets at 35 deg: %.5f deg (tolerance %.4f deg)\n", est / DEG,
                  tol / DEG);
    assert_int_equal(selected, 20000);
    assert_true(fabs(est - psi) <= tol);
    assert_true(tol < 0.2 * DEG); /* the test is sharp */
    /* The distractors matter: counting them moves the angle far beyond tol. */
    assert_int_equal(gj_cone_set(h, "cut_y", 1e4), GJ_OK);
    double all = estimate(h, f, 1, &selected);
    assert_int_equal(selected, f->n);
    assert_true(fabs(all - psi) > 20 * tol);
    gj_cone_destroy(h);
    frame_free(f);
}

static void asymmetric_masses(void **state)
{
    (void)state;
    gj_cone *h = new_cone();
    rng r = {7};
    frame *f = frame_new(2000);
    /* Noise-free: 300 heavy grains (m = 4) leave left at 30 deg, 700 light
     * ones (m = 1) right at 50 deg; the mass-weighted angle is exact. */
    const double pl = 30 * DEG, pr = 50 * DEG;
    add_sheet(f, &r, 300, -1, pl, 0.0, 0.0, 1.0, 400.0, -800.0, -200.0, 4.0);
    add_sheet(f, &r, 700, +1, pr, 0.0, 0.0, 1.0, 400.0, -800.0, -200.0, 1.0);
    add_distractors(f, &r, 500, -100.0, 100.0, -150.0, 300.0);
    double ml = 4 * 300, mr = 700;
    double expect = atan2(ml * sin(pl) + mr * sin(pr), ml * cos(pl) + mr * cos(pr));
    double expect_unweighted =
        atan2(300 * sin(pl) + 700 * sin(pr), 300 * cos(pl) + 700 * cos(pr));
    size_t selected = 0;
    gj_assert_close(estimate(h, f, 1, &selected), expect, 1e-12);
    assert_int_equal(selected, 1000);
    /* m = NULL is equal masses: the count-weighted angle, 3.6 deg away. */
    gj_assert_close(estimate(h, f, 0, &selected), expect_unweighted, 1e-12);
    assert_true(fabs(expect - expect_unweighted) > 3 * DEG);
    /* Moving everything and the centre line together changes nothing. */
    for (size_t i = 0; i < f->n; i++) f->x[i] += 1000.0;
    assert_int_equal(gj_cone_set(h, "centre_x", 1000.0), GJ_OK);
    gj_assert_close(estimate(h, f, 1, NULL), expect, 1e-12);
    gj_cone_destroy(h);
    frame_free(f);
}

static void cut_boundaries(void **state)
{
    (void)state;
    gj_cone *h = new_cone();
    /* Grains exactly on the cut are taken; one exactly on the centre line
     * has no outward side: V_out = (1 + 0) / 2, V_y = -1. */
    double x[] = {10.0, 0.0, 10.0, -5.0};
    double y[] = {-200.0, -300.0, -199.99999999, 100.0};
    double vx[] = {1.0, 5.0, 9.0, 9.0};
    double vy[] = {-1.0, -1.0, 9.0, 9.0};
    double psi0 = 0;
    size_t sel = 0;
    assert_int_equal(gj_cone_estimate(h, 4, x, y, vx, vy, NULL, &psi0, &sel), GJ_OK);
    assert_int_equal(sel, 2);
    gj_assert_close(psi0, atan2(0.5, 1.0), 1e-15);
    /* Lateral: |x - centre_x| >= cut_dx, whatever y. */
    assert_int_equal(gj_cone_set_text(h, "mode", "lateral"), GJ_OK);
    assert_int_equal(gj_cone_set(h, "cut_dx", 10.0), GJ_OK);
    assert_int_equal(gj_cone_estimate(h, 4, x, y, vx, vy, NULL, &psi0, &sel), GJ_OK);
    assert_int_equal(sel, 2);
    gj_assert_close(psi0, atan2(5.0, -4.0), 1e-15); /* V_out (1 + 9)/2, V_y (-1 + 9)/2 */
    /* Zero-mass grains count as selected but weigh nothing. */
    double m[] = {0.0, 1.0, 1.0, 1.0};
    assert_int_equal(gj_cone_estimate(h, 4, x, y, vx, vy, m, &psi0, &sel), GJ_OK);
    assert_int_equal(sel, 2);
    gj_assert_close(psi0, atan2(9.0, -9.0), 1e-15); /* upstream: 135 deg */
    gj_cone_destroy(h);
}

static void upstream_lateral(void **state)
{
    (void)state;
    gj_cone *h = new_cone();
    assert_int_equal(gj_cone_set(h, "chi", 3.0), GJ_OK); /* auto -> lateral */
    rng r = {99};
    frame *f = frame_new(30000);
    const double psi = 110.0 * DEG, noise = 0.2;
    /* The sheets beside a wide target climb back upstream (v_y > 0); they are
     * at |x| >= 200 and at every height, and the flow over the target face
     * (|x| < 200, also below the downstream cut) must not count. */
    add_sheet(f, &r, 6000, +1, psi, noise, 0.0, 200.0, 700.0, -400.0, 100.0, -1.0);
    add_sheet(f, &r, 6000, -1, psi, noise, 0.0, 200.0, 700.0, -400.0, 100.0, -1.0);
    double tol = angle_tolerance(f, 0, 12000, noise);
    add_distractors(f, &r, 10000, -199.999, 199.999, -600.0, 300.0);
    size_t selected = 0;
    double est = estimate(h, f, 1, &selected);
    print_message("upstream sheets at 110 deg (chi = 3, auto): %.5f deg (tolerance %.4f deg)\n",
                  est / DEG, tol / DEG);
    assert_int_equal(selected, 12000);
    assert_true(fabs(est - psi) <= tol);
    assert_true(est > 0.5 * PI);
    /* The same grains through the downstream cut give another selection. */
    assert_int_equal(gj_cone_set_text(h, "mode", "downstream"), GJ_OK);
    double down = estimate(h, f, 1, &selected);
    assert_true(selected != 12000);
    assert_true(fabs(down - psi) > 20 * tol);
    /* auto switches at chi = 2 exactly. */
    assert_int_equal(gj_cone_set_text(h, "mode", "auto"), GJ_OK);
    assert_int_equal(gj_cone_set(h, "chi", 2.0), GJ_OK);
    assert_true(estimate(h, f, 1, &selected) == est);
    assert_int_equal(gj_cone_set(h, "chi", nextafter(2.0, 0.0)), GJ_OK);
    assert_true(estimate(h, f, 1, &selected) == down);
    gj_cone_destroy(h);
    frame_free(f);
}

/* ---- Windows ------------------------------------------------------------ */

/* Mean and sample standard deviation of v[0..n). */
static void mean_std(const double *v, size_t n, double *mean, double *std)
{
    double s = 0, q = 0;
    for (size_t i = 0; i < n; i++) s += v[i];
    *mean = s / n;
    for (size_t i = 0; i < n; i++) q += (v[i] - *mean) * (v[i] - *mean);
    *std = sqrt(q / (n - 1));
}

static void four_windows(void **state)
{
    (void)state;
    gj_cone *h = new_cone();
    const double chi = 0.5;
    const double angles[4] = {30.0 * DEG, 32.5 * DEG, 34.0 * DEG, 37.0 * DEG};
    double ab_expect[4];
    rng r = {4};
    frame *f = frame_new(4000);
    for (int w = 0; w < 4; w++) {
        /* Two frames per window, noise-free sheets at the window's angle
         * with polydisperse masses, plus distractors above the cut. */
        for (int frame_no = 0; frame_no < 2; frame_no++) {
            f->n = 0;
            add_sheet(f, &r, 800, +1, angles[w], 0.0, 0.0, 1.0, 500.0, -700.0, -200.0, -1.0);
            add_sheet(f, &r, 1200, -1, angles[w], 0.0, 0.0, 1.0, 500.0, -700.0, -200.0, -1.0);
            add_distractors(f, &r, 1000, -300.0, 300.0, -150.0, 400.0);
            assert_int_equal(gj_cone_accumulate_array(h, f->n, f->x, f->y, f->vx, f->vy, f->m), GJ_OK);
        }
        size_t open = 0;
        assert_int_equal(gj_cone_open_count(h, &open), GJ_OK);
        assert_int_equal(open, 4000);
        assert_int_equal(gj_cone_close_window(h), GJ_OK);
        assert_int_equal(gj_cone_open_count(h, &open), GJ_OK);
        assert_int_equal(open, 0);
        ab_expect[w] = (1.0 - cos(angles[w])) / chi;
    }
    size_t count = 0;
    assert_int_equal(gj_cone_window_count(h, &count), GJ_OK);
    assert_int_equal(count, 4);
    for (size_t w = 0; w < 4; w++) {
        double psi0, ab;
        assert_int_equal(gj_cone_window(h, w, &psi0, &ab), GJ_OK);
        gj_assert_close(psi0, angles[w], 1e-12);
        gj_assert_close(ab, ab_expect[w], 1e-12);
    }
    double pm, ps, am, as, epm, eps, eam, eas;
    assert_int_equal(gj_cone_result(h, &pm, &ps, &am, &as), GJ_OK);
    mean_std(angles, 4, &epm, &eps);
    mean_std(ab_expect, 4, &eam, &eas);
    print_message("4 windows: Psi0 %.4f +- %.4f deg, A - B %.5f +- %.5f\n", pm / DEG, ps / DEG, am,
                  as);
    gj_assert_close(pm, epm, 1e-12);
    gj_assert_close(ps, eps, 1e-12);
    gj_assert_close(am, eam, 1e-12);
    gj_assert_close(as, eas, 1e-12);
    /* Hand-computed for the angles above: sample std of (30, 32.5, 34, 37) deg. */
    gj_assert_close(ps / DEG, 2.9261749776799064, 1e-12);
    gj_assert_close(pm / DEG, 33.375, 1e-12);

    /* Past the end; then reset. */
    double a, b;
    gj_assert_fails(gj_cone_window(h, 4, &a, &b), GJ_ERR_RANGE, gj_cone_errmsg(h),
                    "window index 4 is past the last (4 windows)");
    assert_int_equal(gj_cone_reset(h), GJ_OK);
    assert_int_equal(gj_cone_window_count(h, &count), GJ_OK);
    assert_int_equal(count, 0);
    gj_assert_fails(gj_cone_result(h, &pm, &ps, &am, &as), GJ_ERR_STATE, gj_cone_errmsg(h),
                    "have 0");
    gj_cone_destroy(h);
    frame_free(f);
}

static void windows_grow(void **state)
{
    (void)state;
    gj_cone *h = new_cone();
    /* 50 windows: past the initial storage, each keeps its own angle. */
    for (int w = 0; w < 50; w++) {
        double psi = (10.0 + w) * DEG;
        double x[] = {5.0, -5.0}, y[] = {-300.0, -300.0};
        double vx[] = {sin(psi), -sin(psi)}, vy[] = {-cos(psi), -cos(psi)};
        assert_int_equal(gj_cone_accumulate_array(h, 2, x, y, vx, vy, NULL), GJ_OK);
        assert_int_equal(gj_cone_close_window(h), GJ_OK);
    }
    size_t count = 0;
    assert_int_equal(gj_cone_window_count(h, &count), GJ_OK);
    assert_int_equal(count, 50);
    double v[50];
    for (size_t w = 0; w < 50; w++) {
        double psi0, ab, ab_ref;
        assert_int_equal(gj_cone_window(h, w, &psi0, &ab), GJ_OK);
        gj_assert_close(psi0, (10.0 + w) * DEG, 1e-14);
        assert_int_equal(gj_cone_ab_from_psi0(h, psi0, 0.5, &ab_ref), GJ_OK);
        assert_true(ab == ab_ref);
        v[w] = psi0;
    }
    double pm, ps, am, as, em, es;
    assert_int_equal(gj_cone_result(h, &pm, &ps, &am, &as), GJ_OK);
    mean_std(v, 50, &em, &es);
    gj_assert_close(pm, em, 1e-14);
    gj_assert_close(ps, es, 1e-14);
    gj_cone_destroy(h);
}

/* A frame from a grains handle: the same sums, to the bit, as the same
 * grains given as arrays (frozen ones with zero velocity and their own
 * mass), and an empty handle adds nothing without an error. */
static void grains_frame(void **state)
{
    (void)state;
    rng r = {41};
    frame *f = frame_new(400);
    add_sheet(f, &r, 150, +1, 30.0 * DEG, 0.1, 0.0, 40.0, 150.0, -400.0, -210.0, -1.0);
    add_sheet(f, &r, 150, -1, 30.0 * DEG, 0.1, 0.0, 40.0, 150.0, -400.0, -210.0, -1.0);
    add_distractors(f, &r, 100, -50.0, 50.0, -150.0, 100.0);
    double *rad = malloc(f->n * sizeof *rad);
    assert_non_null(rad);
    for (size_t i = 0; i < f->n; i++) rad[i] = sqrt(f->m[i]);
    gj_grains *g;
    uint64_t ids[400];
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    assert_int_equal(gj_grains_add(g, f->n, f->x, f->y, f->vx, f->vy, NULL, rad, ids), GJ_OK);
    /* the arrays the handle holds: masses as it computed them, one frozen */
    assert_int_equal(gj_grains_freeze(g, ids[7]), GJ_OK);
    assert_int_equal(gj_grains_get_column(g, GJ_COLUMN_M, f->n, f->m), GJ_OK);
    f->vx[7] = f->vy[7] = 0.0;
    gj_cone *a = new_cone(), *b = new_cone();
    for (int w = 0; w < 2; w++) {
        assert_int_equal(gj_cone_accumulate(a, g), GJ_OK);
        assert_int_equal(gj_cone_accumulate_array(b, f->n, f->x, f->y, f->vx, f->vy, f->m), GJ_OK);
        size_t na, nb;
        assert_int_equal(gj_cone_open_count(a, &na), GJ_OK);
        assert_int_equal(gj_cone_open_count(b, &nb), GJ_OK);
        assert_true(na == nb && na > 250);
        assert_int_equal(gj_cone_close_window(a), GJ_OK);
        assert_int_equal(gj_cone_close_window(b), GJ_OK);
        double pa, aa, pb, ab;
        assert_int_equal(gj_cone_window(a, (size_t)w, &pa, &aa), GJ_OK);
        assert_int_equal(gj_cone_window(b, (size_t)w, &pb, &ab), GJ_OK);
        assert_memory_equal(&pa, &pb, sizeof pa);
        assert_memory_equal(&aa, &ab, sizeof aa);
        gj_assert_close(pa, 30.0 * DEG, 0.02);
    }
    gj_grains *empty;
    size_t n = 99;
    assert_int_equal(gj_grains_create(&empty), GJ_OK);
    assert_int_equal(gj_cone_accumulate(a, empty), GJ_OK);
    assert_int_equal(gj_cone_open_count(a, &n), GJ_OK);
    assert_int_equal(n, 0);
    gj_assert_fails(gj_cone_accumulate(a, NULL), GJ_ERR_NULL, gj_cone_errmsg(a), "grains");
    assert_int_equal(gj_cone_accumulate(NULL, g), GJ_ERR_NULL);
    gj_grains_destroy(empty);
    gj_grains_destroy(g);
    gj_cone_destroy(a);
    gj_cone_destroy(b);
    free(rad);
    frame_free(f);
}

static void window_errors(void **state)
{
    (void)state;
    gj_cone *h = new_cone();
    double x[] = {5.0, -5.0, 0.0}, y[] = {-300.0, -300.0, 50.0};
    double vx[] = {0.5, -0.5, 0.0}, vy[] = {-1.0, -1.0, -1.0};
    double pm, ps, am, as;
    gj_assert_fails(gj_cone_close_window(h), GJ_ERR_STATE, gj_cone_errmsg(h), "no grain passed");
    /* A frame with nothing past the cut is fine, but leaves the window empty. */
    assert_int_equal(gj_cone_accumulate_array(h, 1, x + 2, y + 2, vx + 2, vy + 2, NULL), GJ_OK);
    gj_assert_fails(gj_cone_close_window(h), GJ_ERR_STATE, gj_cone_errmsg(h),
                    "no grain passed the cut (downstream mode: y <= -200)");
    assert_int_equal(gj_cone_accumulate_array(h, 3, x, y, vx, vy, NULL), GJ_OK);
    /* A bad frame adds nothing. */
    double bad_vx[] = {0.5, NAN, 0.0};
    gj_assert_fails(gj_cone_accumulate_array(h, 3, x, y, bad_vx, vy, NULL), GJ_ERR_INVALID,
                    gj_cone_errmsg(h), "vx[1] must be finite, got nan");
    double bad_m[] = {1.0, 1.0, -0.5};
    gj_assert_fails(gj_cone_accumulate_array(h, 3, x, y, vx, vy, bad_m), GJ_ERR_INVALID,
                    gj_cone_errmsg(h), "m[2] must be finite and >= 0, got -0.5");
    gj_assert_fails(gj_cone_accumulate_array(h, 0, x, y, vx, vy, NULL), GJ_ERR_SIZE, gj_cone_errmsg(h),
                    "n must be >= 1");
    gj_assert_fails(gj_cone_accumulate_array(h, 3, x, NULL, vx, vy, NULL), GJ_ERR_NULL,
                    gj_cone_errmsg(h), "y must not be NULL");
    size_t open = 0;
    assert_int_equal(gj_cone_open_count(h, &open), GJ_OK);
    assert_int_equal(open, 2);
    assert_int_equal(gj_cone_close_window(h), GJ_OK);
    double psi0, ab;
    assert_int_equal(gj_cone_window(h, 0, &psi0, &ab), GJ_OK);
    gj_assert_close(psi0, atan2(0.5, 1.0), 1e-15);
    gj_assert_fails(gj_cone_result(h, &pm, &ps, &am, &as), GJ_ERR_STATE, gj_cone_errmsg(h),
                    "at least 2 closed windows for a standard deviation, have 1");
    /* Zero mass or zero velocity: no angle, window kept open and unchanged. */
    double zero_m[] = {0.0, 0.0, 0.0};
    assert_int_equal(gj_cone_accumulate_array(h, 3, x, y, vx, vy, zero_m), GJ_OK);
    gj_assert_fails(gj_cone_close_window(h), GJ_ERR_STATE, gj_cone_errmsg(h), "zero total mass");
    double still[] = {0.0, 0.0, 0.0};
    assert_int_equal(gj_cone_accumulate_array(h, 3, x, y, still, still, NULL), GJ_OK);
    gj_assert_fails(gj_cone_close_window(h), GJ_ERR_STATE, gj_cone_errmsg(h), "zero mean velocity");
    size_t count = 0;
    assert_int_equal(gj_cone_window_count(h, &count), GJ_OK);
    assert_int_equal(count, 1);
    /* NULL outputs. */
    gj_assert_fails(gj_cone_open_count(h, NULL), GJ_ERR_NULL, gj_cone_errmsg(h), "selected");
    gj_assert_fails(gj_cone_window_count(h, NULL), GJ_ERR_NULL, gj_cone_errmsg(h), "count");
    gj_assert_fails(gj_cone_window(h, 0, NULL, &ab), GJ_ERR_NULL, gj_cone_errmsg(h), "psi0");
    gj_assert_fails(gj_cone_window(h, 0, &psi0, NULL), GJ_ERR_NULL, gj_cone_errmsg(h), "ab");
    gj_assert_fails(gj_cone_result(h, NULL, &ps, &am, &as), GJ_ERR_NULL, gj_cone_errmsg(h),
                    "psi0_mean");
    gj_assert_fails(gj_cone_result(h, &pm, NULL, &am, &as), GJ_ERR_NULL, gj_cone_errmsg(h),
                    "psi0_std");
    gj_assert_fails(gj_cone_result(h, &pm, &ps, NULL, &as), GJ_ERR_NULL, gj_cone_errmsg(h),
                    "ab_mean");
    gj_assert_fails(gj_cone_result(h, &pm, &ps, &am, NULL), GJ_ERR_NULL, gj_cone_errmsg(h),
                    "ab_std");
    /* NULL handles. */
    assert_int_equal(gj_cone_accumulate_array(NULL, 3, x, y, vx, vy, NULL), GJ_ERR_NULL);
    assert_int_equal(gj_cone_open_count(NULL, &open), GJ_ERR_NULL);
    assert_int_equal(gj_cone_close_window(NULL), GJ_ERR_NULL);
    assert_int_equal(gj_cone_window_count(NULL, &count), GJ_ERR_NULL);
    assert_int_equal(gj_cone_window(NULL, 0, &psi0, &ab), GJ_ERR_NULL);
    assert_int_equal(gj_cone_result(NULL, &pm, &ps, &am, &as), GJ_ERR_NULL);
    assert_int_equal(gj_cone_reset(NULL), GJ_ERR_NULL);
    gj_cone_destroy(h);
}

/* ---- Bad input to the rest ----------------------------------------------- */

static void conversion_errors(void **state)
{
    (void)state;
    gj_cone *h = new_cone();
    double out = 42;
    gj_assert_fails(gj_cone_psi0_from_ab(h, 0.35, 0.0, &out), GJ_ERR_INVALID, gj_cone_errmsg(h),
                    "chi must be finite and > 0, got 0");
    gj_assert_fails(gj_cone_psi0_from_ab(h, 0.35, -1.0, &out), GJ_ERR_INVALID, gj_cone_errmsg(h),
                    "got -1");
    gj_assert_fails(gj_cone_psi0_from_ab(h, 0.35, INFINITY, &out), GJ_ERR_INVALID,
                    gj_cone_errmsg(h), "got inf");
    gj_assert_fails(gj_cone_psi0_from_ab(h, 0.35, NAN, &out), GJ_ERR_INVALID, gj_cone_errmsg(h),
                    "chi");
    gj_assert_fails(gj_cone_psi0_from_ab(h, NAN, 0.5, &out), GJ_ERR_INVALID, gj_cone_errmsg(h),
                    "ab must be finite, got nan");
    gj_assert_fails(gj_cone_psi0_from_ab(h, INFINITY, 0.5, &out), GJ_ERR_INVALID,
                    gj_cone_errmsg(h), "ab must be finite");
    gj_assert_fails(gj_cone_psi0_from_ab(h, -0.1, 0.5, &out), GJ_ERR_INVALID, gj_cone_errmsg(h),
                    "ab * chi must be in [0, 2], got -0.05");
    gj_assert_fails(gj_cone_psi0_from_ab(h, 5.0, 0.5, &out), GJ_ERR_INVALID, gj_cone_errmsg(h),
                    "got 2.5 (ab = 5, chi = 0.5)");
    gj_assert_fails(gj_cone_psi0_from_ab(h, 1e300, 1e300, &out), GJ_ERR_INVALID,
                    gj_cone_errmsg(h), "ab * chi");
    gj_assert_fails(gj_cone_psi0_from_ab_small(h, -0.1, 0.5, &out), GJ_ERR_INVALID,
                    gj_cone_errmsg(h), "ab * chi must be in [0, inf]");
    gj_assert_fails(gj_cone_psi0_from_ab_small(h, 0.35, 0.0, &out), GJ_ERR_INVALID,
                    gj_cone_errmsg(h), "chi");
    gj_assert_fails(gj_cone_psi0_from_ab_small(h, NAN, 0.5, &out), GJ_ERR_INVALID,
                    gj_cone_errmsg(h), "ab");
    gj_assert_fails(gj_cone_ab_from_psi0(h, -0.1, 0.5, &out), GJ_ERR_INVALID, gj_cone_errmsg(h),
                    "psi0 must be in [0, pi], got -0.1");
    gj_assert_fails(gj_cone_ab_from_psi0(h, 3.2, 0.5, &out), GJ_ERR_INVALID, gj_cone_errmsg(h),
                    "got 3.2");
    gj_assert_fails(gj_cone_ab_from_psi0(h, NAN, 0.5, &out), GJ_ERR_INVALID, gj_cone_errmsg(h),
                    "psi0");
    gj_assert_fails(gj_cone_ab_from_psi0(h, 0.5, 0.0, &out), GJ_ERR_INVALID, gj_cone_errmsg(h),
                    "chi");
    gj_assert_fails(gj_cone_ab_from_psi0_small(h, 4.0, 0.5, &out), GJ_ERR_INVALID,
                    gj_cone_errmsg(h), "psi0");
    gj_assert_fails(gj_cone_ab_from_psi0_small(h, 0.5, -2.0, &out), GJ_ERR_INVALID,
                    gj_cone_errmsg(h), "chi");
    assert_true(isnan(out)); /* a failure's output is NaN */
    gj_assert_fails(gj_cone_psi0_from_ab(h, 0.35, 0.5, NULL), GJ_ERR_NULL, gj_cone_errmsg(h), "psi0");
    gj_assert_fails(gj_cone_psi0_from_ab_small(h, 0.35, 0.5, NULL), GJ_ERR_NULL, gj_cone_errmsg(h),
                    "psi0");
    gj_assert_fails(gj_cone_ab_from_psi0(h, 0.5, 0.5, NULL), GJ_ERR_NULL, gj_cone_errmsg(h), "ab");
    gj_assert_fails(gj_cone_ab_from_psi0_small(h, 0.5, 0.5, NULL), GJ_ERR_NULL, gj_cone_errmsg(h),
                    "ab");
    assert_int_equal(gj_cone_psi0_from_ab(NULL, 0.35, 0.5, &out), GJ_ERR_NULL);
    assert_int_equal(gj_cone_psi0_from_ab_small(NULL, 0.35, 0.5, &out), GJ_ERR_NULL);
    assert_int_equal(gj_cone_ab_from_psi0(NULL, 0.5, 0.5, &out), GJ_ERR_NULL);
    assert_int_equal(gj_cone_ab_from_psi0_small(NULL, 0.5, 0.5, &out), GJ_ERR_NULL);
    gj_cone_destroy(h);
}

static void estimate_errors(void **state)
{
    (void)state;
    gj_cone *h = new_cone();
    double x[] = {5.0, -5.0, 1.0, 2.0}, y[] = {-300.0, -300.0, -300.0, -300.0};
    double vx[] = {0.5, -0.5, 0.0, 0.0}, vy[] = {-1.0, -1.0, -1.0, -1.0};
    double m[] = {1.0, 1.0, 1.0, 1.0};
    double psi0 = 42;
    size_t sel = 42;
    gj_assert_fails(gj_cone_estimate(h, 0, x, y, vx, vy, m, &psi0, &sel), GJ_ERR_SIZE,
                    gj_cone_errmsg(h), "n must be >= 1, got 0");
    gj_assert_fails(gj_cone_estimate(h, 4, NULL, y, vx, vy, m, &psi0, &sel), GJ_ERR_NULL,
                    gj_cone_errmsg(h), "x must not be NULL");
    gj_assert_fails(gj_cone_estimate(h, 4, x, NULL, vx, vy, m, &psi0, &sel), GJ_ERR_NULL,
                    gj_cone_errmsg(h), "y must not be NULL");
    gj_assert_fails(gj_cone_estimate(h, 4, x, y, NULL, vy, m, &psi0, &sel), GJ_ERR_NULL,
                    gj_cone_errmsg(h), "vx must not be NULL");
    gj_assert_fails(gj_cone_estimate(h, 4, x, y, vx, NULL, m, &psi0, &sel), GJ_ERR_NULL,
                    gj_cone_errmsg(h), "vy must not be NULL");
    gj_assert_fails(gj_cone_estimate(h, 4, x, y, vx, vy, m, NULL, &sel), GJ_ERR_NULL,
                    gj_cone_errmsg(h), "psi0 must not be NULL");
    x[3] = NAN;
    gj_assert_fails(gj_cone_estimate(h, 4, x, y, vx, vy, m, &psi0, &sel), GJ_ERR_INVALID,
                    gj_cone_errmsg(h), "x[3] must be finite, got nan");
    x[3] = 2.0;
    y[2] = -INFINITY; /* would pass the cut: still refused */
    gj_assert_fails(gj_cone_estimate(h, 4, x, y, vx, vy, m, &psi0, &sel), GJ_ERR_INVALID,
                    gj_cone_errmsg(h), "y[2] must be finite, got -inf");
    y[2] = -300.0;
    vy[1] = INFINITY;
    gj_assert_fails(gj_cone_estimate(h, 4, x, y, vx, vy, m, &psi0, &sel), GJ_ERR_INVALID,
                    gj_cone_errmsg(h), "vy[1] must be finite, got inf");
    vy[1] = -1.0;
    m[2] = -1.0;
    gj_assert_fails(gj_cone_estimate(h, 4, x, y, vx, vy, m, &psi0, &sel), GJ_ERR_INVALID,
                    gj_cone_errmsg(h), "m[2] must be finite and >= 0, got -1");
    m[2] = INFINITY;
    gj_assert_fails(gj_cone_estimate(h, 4, x, y, vx, vy, m, &psi0, &sel), GJ_ERR_INVALID,
                    gj_cone_errmsg(h), "m[2]");
    m[2] = NAN;
    gj_assert_fails(gj_cone_estimate(h, 4, x, y, vx, vy, m, &psi0, &sel), GJ_ERR_INVALID,
                    gj_cone_errmsg(h), "m[2]");
    m[2] = 1.0;
    assert_true(isnan(psi0) && sel == 0); /* a failure's outputs: NaN and 0 */
    /* Nothing past the cut. */
    assert_int_equal(gj_cone_set(h, "cut_y", -1000.0), GJ_OK);
    gj_assert_fails(gj_cone_estimate(h, 4, x, y, vx, vy, m, &psi0, &sel), GJ_ERR_STATE,
                    gj_cone_errmsg(h), "no grain passed the cut (downstream mode: y <= -1000)");
    assert_int_equal(sel, 0);
    assert_int_equal(gj_cone_set(h, "chi", 2.5), GJ_OK);
    gj_assert_fails(gj_cone_estimate(h, 4, x, y, vx, vy, m, &psi0, &sel), GJ_ERR_STATE,
                    gj_cone_errmsg(h), "lateral mode: |x - 0| >= 200");
    assert_int_equal(gj_cone_set(h, "chi", 0.5), GJ_OK);
    assert_int_equal(gj_cone_set(h, "cut_y", -200.0), GJ_OK);
    /* No mass, no velocity. */
    double zero[] = {0.0, 0.0, 0.0, 0.0};
    gj_assert_fails(gj_cone_estimate(h, 4, x, y, vx, vy, zero, &psi0, &sel), GJ_ERR_STATE,
                    gj_cone_errmsg(h), "the 4 selected grains have zero total mass");
    gj_assert_fails(gj_cone_estimate(h, 4, x, y, zero, zero, m, &psi0, &sel), GJ_ERR_STATE,
                    gj_cone_errmsg(h), "zero mean velocity");
    /* Overflowing sums are reported, not returned as NaN. */
    double big_m[] = {1e300, 1e300, 1.0, 1.0}, big_v[] = {-1e300, -1e300, -1.0, -1.0};
    gj_assert_fails(gj_cone_estimate(h, 4, x, y, vx, big_v, big_m, &psi0, &sel), GJ_ERR_NUMERIC,
                    gj_cone_errmsg(h), "overflowed");
    /* Still usable; NULL selected is allowed. */
    assert_int_equal(gj_cone_estimate(h, 4, x, y, vx, vy, m, &psi0, NULL), GJ_OK);
    gj_assert_close(psi0, atan2(0.25, 1.0), 1e-15);
    assert_int_equal(gj_cone_estimate(NULL, 4, x, y, vx, vy, m, &psi0, &sel), GJ_ERR_NULL);
    gj_cone_destroy(h);
}

static void parameters(void **state)
{
    (void)state;
    gj_cone *h = new_cone();
    const char *names[] = {"chi", "centre_x", "cut_y", "cut_dx", "mode"};
    const double defaults[] = {0.5, 0.0, -200.0, 200.0, 0.0};
    size_t n = 0;
    assert_int_equal(gj_cone_param_count(h, &n), GJ_OK);
    assert_int_equal(n, 5);
    for (size_t i = 0; i < n; i++) {
        const char *name = NULL, *doc = NULL;
        double v = NAN;
        assert_int_equal(gj_cone_param_name(h, i, &name), GJ_OK);
        assert_string_equal(name, names[i]);
        assert_int_equal(gj_cone_get(h, name, &v), GJ_OK);
        assert_true(v == defaults[i]);
        assert_int_equal(gj_cone_param_doc(h, name, &doc), GJ_OK);
        assert_true(strlen(doc) > 10);
    }
    char buf[32];
    assert_int_equal(gj_cone_get_text(h, "mode", buf, sizeof buf), GJ_OK);
    assert_string_equal(buf, "auto");
    assert_int_equal(gj_cone_set_text(h, "mode", "lateral"), GJ_OK);
    double v;
    assert_int_equal(gj_cone_get(h, "mode", &v), GJ_OK);
    assert_true(v == 2.0);
    double lo, hi;
    assert_int_equal(gj_cone_param_bounds(h, "mode", &lo, &hi), GJ_OK);
    assert_true(lo == 0.0 && hi == 2.0);
    gj_assert_fails(gj_cone_set_text(h, "mode", "sideways"), GJ_ERR_PARSE, gj_cone_errmsg(h),
                    "mode must be one of auto, downstream, lateral, got 'sideways'");
    gj_assert_fails(gj_cone_set(h, "mode", 3.0), GJ_ERR_INVALID, gj_cone_errmsg(h), "mode");
    gj_assert_fails(gj_cone_set(h, "chi", 0.0), GJ_ERR_INVALID, gj_cone_errmsg(h),
                    "chi must be in (0, inf), got 0");
    gj_assert_fails(gj_cone_set(h, "chi", INFINITY), GJ_ERR_INVALID, gj_cone_errmsg(h), "inf");
    gj_assert_fails(gj_cone_set(h, "cut_dx", -1.0), GJ_ERR_INVALID, gj_cone_errmsg(h),
                    "cut_dx must be in [0, inf), got -1");
    gj_assert_fails(gj_cone_set(h, "cut_y", -INFINITY), GJ_ERR_INVALID, gj_cone_errmsg(h),
                    "cut_y must be in (-inf, inf), got -inf");
    gj_assert_fails(gj_cone_set(h, "centre_x", NAN), GJ_ERR_INVALID, gj_cone_errmsg(h), "got nan");
    gj_assert_fails(gj_cone_set(h, "center_x", 1.0), GJ_ERR_UNKNOWN_PARAM, gj_cone_errmsg(h),
                    "center_x");
    assert_int_equal(gj_cone_get(h, "chi", &v), GJ_OK);
    assert_true(v == 0.5);
    assert_int_equal(gj_cone_set(h, "cut_dx", 0.0), GJ_OK);
    assert_int_equal(gj_cone_set(h, "cut_y", 50.0), GJ_OK);
    assert_int_equal(gj_cone_set(NULL, "chi", 1.0), GJ_ERR_NULL);
    assert_string_equal(gj_cone_errmsg(NULL), "handle is NULL");
    assert_int_equal(gj_cone_create(NULL), GJ_ERR_NULL);
    gj_cone_destroy(NULL);
    gj_cone_destroy(h);
}

static const struct CMUnitTest convert_tests[] = {
    cmocka_unit_test(paper_reference),
    cmocka_unit_test(conversions_round_trip),
    cmocka_unit_test(small_chi_forms),
};
static const struct CMUnitTest estimate_tests[] = {
    cmocka_unit_test(symmetric_sheets),
    cmocka_unit_test(asymmetric_masses),
    cmocka_unit_test(cut_boundaries),
    cmocka_unit_test(upstream_lateral),
};
static const struct CMUnitTest window_tests[] = {
    cmocka_unit_test(four_windows),
    cmocka_unit_test(windows_grow),
    cmocka_unit_test(grains_frame),
    cmocka_unit_test(window_errors),
};
static const struct CMUnitTest error_tests[] = {
    cmocka_unit_test(conversion_errors),
    cmocka_unit_test(estimate_errors),
    cmocka_unit_test(parameters),
};

GJ_TEST_MAIN(GJ_GROUP("convert", convert_tests), GJ_GROUP("estimate", estimate_tests),
             GJ_GROUP("windows", window_tests), GJ_GROUP("errors", error_tests))

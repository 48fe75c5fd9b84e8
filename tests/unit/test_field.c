/* Time-averaged fields: synthetic grains with known answers (uniform flow,
 * lattices, linear fields, stagnation flows with a known decay law, a frozen
 * layer), the geometry rule, and every error path. */
#include "gj_test.h"
#include "gj_rng.h"
#include <stdlib.h>
#include <granjet/granjet.h>

#define PI 3.14159265358979323846

/* Grains to be added in one call. */
typedef struct {
    size_t n, cap;
    double *x, *y, *vx, *vy, *r;
} batch;

static void batch_add(batch *b, double x, double y, double vx, double vy, double r)
{
    if (b->n == b->cap) {
        b->cap = b->cap ? 2 * b->cap : 64;
        double **arrays[] = {&b->x, &b->y, &b->vx, &b->vy, &b->r};
        for (int a = 0; a < 5; a++) {
            *arrays[a] = realloc(*arrays[a], b->cap * sizeof(double));
            assert_non_null(*arrays[a]);
        }
    }
    b->x[b->n] = x;
    b->y[b->n] = y;
    b->vx[b->n] = vx;
    b->vy[b->n] = vy;
    b->r[b->n] = r;
    b->n++;
}

/* A new grains handle holding the batch; the batch is emptied. */
static gj_grains *batch_grains(batch *b)
{
    gj_grains *g = NULL;
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    assert_int_equal(gj_grains_add(g, b->n, b->x, b->y, b->vx, b->vy, NULL, b->r, NULL), GJ_OK);
    free(b->x);
    free(b->y);
    free(b->vx);
    free(b->vy);
    free(b->r);
    memset(b, 0, sizeof *b);
    return g;
}

static gj_field *new_field(double x_min, double x_max, double nx, double y_min, double y_max,
                           double ny)
{
    gj_field *f = NULL;
    assert_int_equal(gj_field_create(&f), GJ_OK);
    assert_int_equal(gj_field_set(f, "x_min", x_min), GJ_OK);
    assert_int_equal(gj_field_set(f, "x_max", x_max), GJ_OK);
    assert_int_equal(gj_field_set(f, "nx", nx), GJ_OK);
    assert_int_equal(gj_field_set(f, "y_min", y_min), GJ_OK);
    assert_int_equal(gj_field_set(f, "y_max", y_max), GJ_OK);
    assert_int_equal(gj_field_set(f, "ny", ny), GJ_OK);
    return f;
}

/* ---- Fields -------------------------------------------------------------- */

/* Grid 10 x 5 cells of 2 x 2 on [0, 20) x [0, 10). Cell (i, j) gets
 * (i + 2 j) % 4 grains of a uniform flow; grains outside are ignored. */
static void uniform_flow_exact(void **state)
{
    (void)state;
    enum { NX = 10, NY = 5, NC = NX * NY };
    const double VX = 0.3, VY = -0.7;
    batch b = {0};
    rng seed = {7};
    double expected[NC], area[NC];
    for (int j = 0; j < NY; j++)
        for (int i = 0; i < NX; i++) {
            int k = j * NX + i, count = (i + 2 * j) % 4;
            expected[k] = count;
            area[k] = 0.0;
            for (int c = 0; c < count; c++) {
                double r = 0.8 + 0.4 * uniform(&seed);
                batch_add(&b, 2.0 * i + 0.1 + 1.8 * uniform(&seed),
                          2.0 * j + 0.1 + 1.8 * uniform(&seed), VX, VY, r);
                area[k] += PI * r * r;
            }
        }
    /* Outside the half-open region: left of it, on its right and top edges. */
    batch_add(&b, -0.5, 3.0, 5.0, 5.0, 1.0);
    batch_add(&b, 20.0, 3.0, 5.0, 5.0, 1.0);
    batch_add(&b, 3.0, 10.0, 5.0, 5.0, 1.0);
    gj_grains *g = batch_grains(&b);
    gj_field *f = new_field(0.0, 20.0, NX, 0.0, 10.0, NY);
    size_t n = 0, frames = 0;
    assert_int_equal(gj_grains_count(g, &n), GJ_OK);
    double *before = malloc(8 * n * sizeof(double)), *after = malloc(8 * n * sizeof(double));
    assert_true(before && after);
    for (int q = GJ_COLUMN_X; q <= GJ_COLUMN_I; q++)
        assert_int_equal(gj_grains_get_column(g, q, n, before + (size_t)q * n), GJ_OK);
    for (int frame = 0; frame < 3; frame++) assert_int_equal(gj_field_accumulate(f, g), GJ_OK);
    /* Observes only: every quantity of every grain unchanged, bit for bit. */
    for (int q = GJ_COLUMN_X; q <= GJ_COLUMN_I; q++)
        assert_int_equal(gj_grains_get_column(g, q, n, after + (size_t)q * n), GJ_OK);
    assert_memory_equal(before, after, 8 * n * sizeof(double));
    assert_int_equal(gj_field_frame_count(f, &frames), GJ_OK);
    assert_int_equal(frames, 3);

    double out[NC];
    const char *names[] = {"vx", "vy", "speed_l1", "grain_speed_l1"};
    const double want[] = {VX, VY, fabs(VX) + fabs(VY), fabs(VX) + fabs(VY)};
    for (int q = 0; q < 4; q++) {
        assert_int_equal(gj_field_result(f, names[q], NC, out), GJ_OK);
        for (int k = 0; k < NC; k++) {
            if (expected[k] == 0)
                assert_true(isnan(out[k])); /* empty cell */
            else
                gj_assert_close(out[k], want[q], 1e-15);
        }
    }
    assert_int_equal(gj_field_result(f, "samples", NC, out), GJ_OK);
    for (int k = 0; k < NC; k++) assert_true(out[k] == 3.0 * expected[k]);
    assert_int_equal(gj_field_result(f, "phi", NC, out), GJ_OK);
    for (int k = 0; k < NC; k++) gj_assert_close(out[k], area[k] / 4.0, 1e-15);

    double xc[NX], yc[NY];
    assert_int_equal(gj_field_cell_x(f, NX, xc), GJ_OK);
    assert_int_equal(gj_field_cell_y(f, NY, yc), GJ_OK);
    for (int i = 0; i < NX; i++) gj_assert_close(xc[i], 2.0 * i + 1.0, 1e-15);
    for (int j = 0; j < NY; j++) gj_assert_close(yc[j], 2.0 * j + 1.0, 1e-15);
    free(before);
    free(after);
    gj_field_destroy(f);
    gj_grains_destroy(g);
}

/* Mass weighting, the two L1 speeds, and frozen grains counted at rest. */
static void weights_and_frozen(void **state)
{
    (void)state;
    batch b = {0};
    /* Cell 0: m = 1 with vx = 1 and m = 4 at rest: mass-weighted vx = 0.2. */
    batch_add(&b, 0.5, 0.5, 1.0, 0.0, 1.0);
    batch_add(&b, 0.6, 0.6, 0.0, 0.0, 2.0);
    /* Cell 1: equal masses with vx = +-1, vy = -0.5: the mean velocity is
     * (0, -0.5), its L1 norm 0.5; each grain's own is 1.5. */
    batch_add(&b, 1.5, 0.5, 1.0, -0.5, 1.0);
    batch_add(&b, 1.6, 0.6, -1.0, -0.5, 1.0);
    /* Cell 2: a moving grain and a frozen one of equal mass. */
    batch_add(&b, 2.5, 0.5, 0.0, -2.0, 1.0);
    batch_add(&b, 2.6, 0.6, 0.0, -2.0, 1.0);
    gj_grains *g = batch_grains(&b);
    uint64_t id;
    assert_int_equal(gj_grains_id_at(g, 5, &id), GJ_OK);
    assert_int_equal(gj_grains_freeze(g, id), GJ_OK);
    gj_field *f = new_field(0.0, 3.0, 3, 0.0, 1.0, 1);
    assert_int_equal(gj_field_accumulate(f, g), GJ_OK);
    double vx[3], vy[3], l1[3], gl1[3];
    assert_int_equal(gj_field_result(f, "vx", 3, vx), GJ_OK);
    assert_int_equal(gj_field_result(f, "vy", 3, vy), GJ_OK);
    assert_int_equal(gj_field_result(f, "speed_l1", 3, l1), GJ_OK);
    assert_int_equal(gj_field_result(f, "grain_speed_l1", 3, gl1), GJ_OK);
    gj_assert_close(vx[0], 0.2, 1e-15);
    gj_assert_close(vx[1], 0.0, 1e-15);
    gj_assert_close(l1[1], 0.5, 1e-15);
    gj_assert_close(gl1[1], 1.5, 1e-15);
    gj_assert_close(vy[2], -1.0, 1e-15);
    gj_assert_close(gl1[2], 1.0, 1e-15);
    gj_field_destroy(f);
    gj_grains_destroy(g);
}

/* Touching discs (r = 1) on a square lattice of spacing 2, in cells of 4 x 4
 * aligned with it: 4 centres per cell, phi = pi / 4 in every cell. */
static void phi_square_lattice(void **state)
{
    (void)state;
    batch b = {0};
    for (int j = 0; j < 20; j++)
        for (int i = 0; i < 20; i++) batch_add(&b, 1.0 + 2.0 * i, 1.0 + 2.0 * j, 0.0, 0.0, 1.0);
    gj_grains *g = batch_grains(&b);
    gj_field *f = new_field(0.0, 40.0, 10, 0.0, 40.0, 10);
    assert_int_equal(gj_field_accumulate(f, g), GJ_OK);
    double phi[100];
    assert_int_equal(gj_field_result(f, "phi", 100, phi), GJ_OK);
    for (int k = 0; k < 100; k++) gj_assert_close(phi[k], PI / 4.0, 1e-15);
    gj_field_destroy(f);
    gj_grains_destroy(g);
}

/* Touching discs on a hexagonal lattice, phi = pi / (2 sqrt 3) = 0.9069,
 * shifted at random in every frame (a time average over a moving packing):
 * cells of 10 x 10 (5 diameters), incommensurate with the lattice. Measured
 * spread over the 64 cells after 400 frames: largest deviation 0.55 %
 * (statistical: it falls as 1 / sqrt(frames)); the mean over all cells is
 * off by 0.004 %. Tolerances 1 % per cell, 0.1 % for the mean. */
static void phi_hex_lattice(void **state)
{
    (void)state;
    const double a = 2.0, h = sqrt(3.0), exact = PI / (2.0 * sqrt(3.0));
    gj_field *f = new_field(0.0, 80.0, 8, 0.0, 80.0, 8);
    rng seed = {11};
    for (int frame = 0; frame < 400; frame++) {
        double ox = a * uniform(&seed), oy = 2.0 * h * uniform(&seed);
        batch b = {0};
        for (int j = -2; j < 50; j++)
            for (int i = -2; i < 44; i++)
                batch_add(&b, ox + a * i + (j % 2 ? 1.0 : 0.0), oy + h * j, 0.0, 0.0, 1.0);
        gj_grains *g = batch_grains(&b);
        assert_int_equal(gj_field_accumulate(f, g), GJ_OK);
        gj_grains_destroy(g);
    }
    double phi[64], mean = 0.0, worst = 0.0;
    assert_int_equal(gj_field_result(f, "phi", 64, phi), GJ_OK);
    for (int k = 0; k < 64; k++) {
        mean += phi[k] / 64.0;
        worst = fmax(worst, fabs(phi[k] / exact - 1.0));
    }
    print_message("hex lattice: mean phi %.6f (exact %.6f), worst cell off by %.3f %%\n", mean,
                  exact, 100.0 * worst);
    assert_true(worst < 0.01);
    gj_assert_close(mean, exact, 0.001);
    gj_field_destroy(f);
}

/* ---- Profiles ------------------------------------------------------------ */

/* One grain at each cell centre of [0, 24) x [50, 70) (cells 2 x 1) with a
 * velocity linear in x and y: interpolation between columns is exact, so the
 * profiles recover the field and its y slope to rounding. */
static void profiles_of_linear_field(void **state)
{
    (void)state;
    enum { NX = 12, NY = 20 };
    batch b = {0};
    for (int j = 0; j < NY; j++)
        for (int i = 0; i < NX; i++) {
            double x = 2.0 * i + 1.0, y = 50.0 + j + 0.5;
            batch_add(&b, x, y, 0.1 * x + 0.02 * y, -1.0 + 0.03 * y + 0.05 * x, 1.0);
        }
    gj_grains *g = batch_grains(&b);
    gj_field *f = new_field(0.0, 24.0, NX, 50.0, 70.0, NY);
    assert_int_equal(gj_field_set(f, "centre_x", 10.3), GJ_OK);
    assert_int_equal(gj_field_set(f, "target_half_width", 4.0), GJ_OK);
    assert_int_equal(gj_field_accumulate(f, g), GJ_OK);
    double y[NY], v[NY];
    size_t written = 0;
    assert_int_equal(gj_field_profile(f, "transverse", NY, y, v, &written), GJ_OK);
    assert_int_equal(written, NY);
    for (int j = 0; j < NY; j++) {
        gj_assert_close(y[j], 50.5 + j, 1e-15);
        gj_assert_close(v[j], 0.1 * 12.3 + 0.02 * y[j], 1e-13); /* 0.25 D_t = 2 from the line */
        if (j > 0) gj_assert_close((v[j] - v[j - 1]) / (y[j] - y[j - 1]), 0.02, 1e-12);
    }
    assert_int_equal(gj_field_profile(f, "longitudinal", NY, y, v, NULL), GJ_OK);
    for (int j = 0; j < NY; j++) {
        gj_assert_close(v[j], -1.0 + 0.03 * y[j] + 0.05 * 10.3, 1e-13);
        if (j > 0) gj_assert_close((v[j] - v[j - 1]) / (y[j] - y[j - 1]), 0.03, 1e-12);
    }
    /* Within half a cell of the side the edge column is used alone. */
    assert_int_equal(gj_field_set(f, "centre_x", 0.5), GJ_OK);
    assert_int_equal(gj_field_profile(f, "longitudinal", NY, y, v, NULL), GJ_OK);
    gj_assert_close(v[0], -1.0 + 0.03 * 50.5 + 0.05 * 1.0, 1e-13);
    gj_field_destroy(f);
    gj_grains_destroy(g);
}

/* ---- Deadzone ------------------------------------------------------------ */

typedef double (*speed_fn)(double h, void *ctx);

/* A stagnation flow above a target whose face is at y = 50: one grain at
 * each cell centre of [-10, 10) x [50, 50 + rows dy), moving straight down
 * at speed s(h). */
static gj_field *stagnation_field(speed_fn s, void *ctx, int rows, double dy)
{
    batch b = {0};
    for (int j = 0; j < rows; j++)
        for (int i = 0; i < 10; i++) {
            double h = (j + 0.5) * dy;
            batch_add(&b, -9.0 + 2.0 * i, 50.0 + h, 0.0, -s(h, ctx), 1.0);
        }
    gj_grains *g = batch_grains(&b);
    gj_field *f = new_field(-10.0, 10.0, 10, 50.0, 50.0 + rows * dy, rows);
    assert_int_equal(gj_field_accumulate(f, g), GJ_OK);
    gj_grains_destroy(g);
    return f;
}

static double dz(gj_field *f, const char *name)
{
    double v = NAN;
    gj_status st = gj_field_deadzone(f, name, &v);
    if (st != GJ_OK) print_error("deadzone %s: %s\n", name, gj_field_errmsg(f));
    assert_int_equal(st, GJ_OK);
    return v;
}

static double saturating(double h, void *ctx)
{
    (void)ctx;
    return 1.0 - exp(-h / 3.0);
}

static double creep(double h, void *ctx)
{
    (void)ctx;
    return fmin(1.0, 0.01 * exp(h / 3.0));
}

static double linear(double h, void *ctx)
{
    (void)ctx;
    return fmin(1.0, 0.05 * h);
}

/* s = 1 - exp(-h / 3) fitted with the saturating law up to s = 0.95 (10
 * rows of 1): ell = 3 and U = 1 to the search's precision. */
static void saturating_decay_length(void **state)
{
    (void)state;
    gj_field *f = stagnation_field(saturating, NULL, 40, 1.0);
    assert_int_equal(gj_field_set_text(f, "decay_model", "saturating"), GJ_OK);
    assert_int_equal(gj_field_set(f, "fit_fraction", 0.95), GJ_OK);
    assert_true(dz(f, "fit_points") == 10.0);
    gj_assert_close(dz(f, "fit_height"), 9.5, 1e-15);
    gj_assert_close(dz(f, "ell"), 3.0, 1e-7);
    gj_assert_close(dz(f, "amplitude"), 1.0, 1e-7);
    assert_true(dz(f, "ell_err") < 1e-6);
    assert_true(dz(f, "rms_exponential") < 1e-8);
    assert_true(dz(f, "law") == GJ_FIELD_LAW_EXPONENTIAL);
    assert_true(dz(f, "rms_linear") > 0.05);
    gj_field_destroy(f);
}

/* s = 0.01 exp(h / 3), the creep law (the default model), up to s = 0.5:
 * ell = 3, A = 0.01. */
static void creep_decay_length(void **state)
{
    (void)state;
    gj_field *f = stagnation_field(creep, NULL, 40, 1.0);
    assert_true(dz(f, "fit_points") == 13.0); /* h = 0.5 .. 12.5, s(12.5) = 0.65 */
    gj_assert_close(dz(f, "ell"), 3.0, 1e-7);
    gj_assert_close(dz(f, "amplitude"), 0.01, 1e-8);
    assert_true(dz(f, "law") == GJ_FIELD_LAW_EXPONENTIAL);
    /* The threshold 0.1 is crossed between h = 6.5 and 7.5. */
    double hc = dz(f, "height");
    assert_true(hc > 6.5 && hc < 7.5);
    gj_field_destroy(f);
}

/* s = 0.05 h (the slip stagnation point): linear under both models, the
 * slope exact, the dead height 0.1 / 0.05 = 2 exact (interpolation). */
static void linear_is_linear(void **state)
{
    (void)state;
    gj_field *f = stagnation_field(linear, NULL, 40, 1.0);
    for (int model = 0; model < 2; model++) {
        assert_int_equal(gj_field_set(f, "decay_model", model), GJ_OK);
        assert_true(dz(f, "law") == GJ_FIELD_LAW_LINEAR);
        gj_assert_close(dz(f, "slope"), 0.05, 1e-14);
        assert_true(dz(f, "slope_err") < 1e-14);
        assert_true(dz(f, "rms_linear") < 1e-14);
        gj_assert_close(dz(f, "height"), 2.0, 1e-13);
    }
    /* The saturating law contains the linear one as ell -> inf: no finite
     * decay length is reported. */
    assert_int_equal(gj_field_set(f, "decay_model", GJ_FIELD_SATURATING), GJ_OK);
    assert_true(isinf(dz(f, "ell")));
    assert_true(isnan(dz(f, "amplitude")));
    gj_field_destroy(f);
}

/* 2 % multiplicative noise on the saturating flow: the fit still finds ell
 * within 4 of its reported standard errors, and the error is a fraction
 * of ell, not 0 or inf (it comes from the residuals). */
typedef struct {
    rng seed;
} noise_ctx;

/* Uniform noise of standard deviation 0.02, relative. */
static double noisy_saturating(double h, void *ctx)
{
    noise_ctx *c = ctx;
    return saturating(h, NULL) * (1.0 + 0.02 * sqrt(3.0) * (2.0 * uniform(&c->seed) - 1.0));
}

static void noisy_fit_error_is_honest(void **state)
{
    (void)state;
    int within = 0;
    for (uint64_t seed = 1; seed <= 20; seed++) {
        noise_ctx c = {{seed}};
        gj_field *f = stagnation_field(noisy_saturating, &c, 30, 0.5);
        assert_int_equal(gj_field_set(f, "decay_model", GJ_FIELD_SATURATING), GJ_OK);
        assert_int_equal(gj_field_set(f, "fit_fraction", 0.95), GJ_OK);
        double ell = dz(f, "ell"), err = dz(f, "ell_err");
        assert_true(err > 0.001 && err < 0.5);
        assert_true(fabs(ell - 3.0) < 5.0 * err);
        within += fabs(ell - 3.0) < err;
        assert_true(dz(f, "law") == GJ_FIELD_LAW_EXPONENTIAL);
        gj_field_destroy(f);
    }
    /* About 68 % of the fits lie within one standard error. */
    print_message("noisy saturating fit: %d of 20 within one standard error\n", within);
    assert_true(within >= 8 && within <= 19);
}

/* A frozen layer 10 thick on the target (the stick rule's deadzone base)
 * under a uniform jet at speed 1, rows of 2: the dead rows are h = 1 .. 9,
 * the first moving one h = 11, so the threshold 0.1 is crossed at 9.2,
 * within a row of the true 10. */
static void frozen_layer_height(void **state)
{
    (void)state;
    batch b = {0};
    for (int j = 0; j < 20; j++)
        for (int i = 0; i < 10; i++) batch_add(&b, -9.0 + 2.0 * i, 51.0 + 2.0 * j, 0.0, -1.0, 1.0);
    gj_grains *g = batch_grains(&b);
    size_t n = 0;
    assert_int_equal(gj_grains_count(g, &n), GJ_OK);
    double *y = malloc(n * sizeof(double));
    assert_non_null(y);
    assert_int_equal(gj_grains_get_column(g, GJ_COLUMN_Y, n, y), GJ_OK);
    for (size_t i = 0; i < n; i++)
        if (y[i] < 60.0) {
            uint64_t id;
            assert_int_equal(gj_grains_id_at(g, i, &id), GJ_OK);
            assert_int_equal(gj_grains_freeze(g, id), GJ_OK);
        }
    free(y);
    gj_field *f = new_field(-10.0, 10.0, 10, 40.0, 90.0, 25); /* rows below the face are skipped */
    assert_int_equal(gj_field_accumulate(f, g), GJ_OK);
    gj_assert_close(dz(f, "height"), 9.2, 1e-13);
    assert_int_equal(gj_field_set(f, "moving_threshold", 0.5), GJ_OK);
    gj_assert_close(dz(f, "height"), 10.0, 1e-13);
    gj_field_destroy(f);
    gj_grains_destroy(g);
}

/* ---- Errors -------------------------------------------------------------- */

static void errors(void **state)
{
    (void)state;
    gj_field *f = NULL;
    double v[64], c[64];
    size_t n;
    assert_int_equal(gj_field_create(NULL), GJ_ERR_NULL);
    assert_int_equal(gj_field_accumulate(NULL, NULL), GJ_ERR_NULL);
    assert_int_equal(gj_field_frame_count(NULL, &n), GJ_ERR_NULL);
    assert_int_equal(gj_field_reset(NULL), GJ_ERR_NULL);
    assert_int_equal(gj_field_result(NULL, "vx", 64, v), GJ_ERR_NULL);
    assert_int_equal(gj_field_cell_x(NULL, 64, v), GJ_ERR_NULL);
    assert_int_equal(gj_field_cell_y(NULL, 64, v), GJ_ERR_NULL);
    assert_int_equal(gj_field_profile(NULL, "transverse", 64, c, v, NULL), GJ_ERR_NULL);
    assert_int_equal(gj_field_deadzone(NULL, "height", v), GJ_ERR_NULL);
    assert_int_equal(gj_field_set(NULL, "nx", 2), GJ_ERR_NULL);
    assert_int_equal(gj_field_set_text(NULL, "nx", "2"), GJ_ERR_NULL);
    assert_string_equal(gj_field_errmsg(NULL), "handle is NULL");
    gj_field_destroy(NULL);

    f = new_field(0.0, 8.0, 4, 0.0, 8.0, 4);
#define FAILS(call, code, needle) gj_assert_fails(call, code, gj_field_errmsg(f), needle)
    FAILS(gj_field_accumulate(f, NULL), GJ_ERR_NULL, "grains");
    FAILS(gj_field_frame_count(f, NULL), GJ_ERR_NULL, "frames");
    FAILS(gj_field_result(f, NULL, 64, v), GJ_ERR_NULL, "name");
    FAILS(gj_field_result(f, "vx", 64, NULL), GJ_ERR_NULL, "out");
    FAILS(gj_field_result(f, "vx", 64, v), GJ_ERR_STATE, "no frame");
    FAILS(gj_field_profile(f, "transverse", 64, c, v, NULL), GJ_ERR_STATE, "no frame");
    FAILS(gj_field_deadzone(f, "height", v), GJ_ERR_STATE, "no frame");
    FAILS(gj_field_cell_x(f, 3, v), GJ_ERR_SIZE, "n = 3");
    FAILS(gj_field_cell_y(f, 4, NULL), GJ_ERR_NULL, "out");
    FAILS(gj_field_set(f, "nx", 0), GJ_ERR_INVALID, "nx");
    FAILS(gj_field_set(f, "nx", 2.5), GJ_ERR_INVALID, "integer");
    FAILS(gj_field_set(f, "ny", 65537), GJ_ERR_INVALID, "ny");
    FAILS(gj_field_set(f, "moving_threshold", 1.0), GJ_ERR_INVALID, "moving_threshold");
    FAILS(gj_field_set(f, "no_such", 1.0), GJ_ERR_UNKNOWN_PARAM, "no_such");
    FAILS(gj_field_set_text(f, "decay_model", "logistic"), GJ_ERR_PARSE, "creep");

    /* Bad geometry is found when the grid is used. */
    batch b = {0};
    batch_add(&b, 1.0, 1.0, 0.0, -1.0, 1.0);
    gj_grains *g = batch_grains(&b);
    assert_int_equal(gj_field_set(f, "x_min", 8.0), GJ_OK);
    FAILS(gj_field_accumulate(f, g), GJ_ERR_INVALID, "x_min must be < x_max, got x_min = 8, x_max = 8");
    FAILS(gj_field_cell_x(f, 64, v), GJ_ERR_INVALID, "x_min");
    assert_int_equal(gj_field_set(f, "x_min", 0.0), GJ_OK);
    assert_int_equal(gj_field_set(f, "y_max", -1.0), GJ_OK);
    FAILS(gj_field_accumulate(f, g), GJ_ERR_INVALID, "y_min must be < y_max");
    assert_int_equal(gj_field_set(f, "y_min", -1e308), GJ_OK);
    assert_int_equal(gj_field_set(f, "y_max", 1e308), GJ_OK);
    FAILS(gj_field_accumulate(f, g), GJ_ERR_INVALID, "not finite");
    assert_int_equal(gj_field_set(f, "y_min", 0.0), GJ_OK);
    assert_int_equal(gj_field_set(f, "y_max", 8.0), GJ_OK);
    assert_int_equal(gj_field_set(f, "nx", 65536), GJ_OK);
    assert_int_equal(gj_field_set(f, "ny", 65536), GJ_OK);
    FAILS(gj_field_accumulate(f, g), GJ_ERR_SIZE, "4294967296 cells exceeds the limit of 4194304");
    assert_int_equal(gj_field_set(f, "nx", 4), GJ_OK);
    assert_int_equal(gj_field_set(f, "ny", 4), GJ_OK);
    assert_int_equal(gj_field_frame_count(f, &n), GJ_OK);
    assert_int_equal(n, 0); /* none of the failures counted a frame */

    /* The geometry is fixed while frames are held. */
    assert_int_equal(gj_field_accumulate(f, g), GJ_OK);
    FAILS(gj_field_set(f, "nx", 8), GJ_ERR_STATE, "gj_field_reset()");
    FAILS(gj_field_set(f, "x_max", 9.0), GJ_ERR_STATE, "x_max = 8");
    FAILS(gj_field_set_text(f, "ny", "8"), GJ_ERR_STATE, "ny");
    FAILS(gj_field_set(f, "nx", NAN), GJ_ERR_INVALID, "nan");
    FAILS(gj_field_set_text(f, "nx", "many"), GJ_ERR_PARSE, "many");
    assert_int_equal(gj_field_set(f, "nx", 4), GJ_OK); /* no change: fine */
    assert_int_equal(gj_field_set_text(f, "y_min", "0"), GJ_OK);
    assert_int_equal(gj_field_set(f, "centre_x", 2.0), GJ_OK); /* not geometry */
    double nx;
    assert_int_equal(gj_field_get(f, "nx", &nx), GJ_OK);
    assert_true(nx == 4.0);

    /* Reading: names, sizes, lines outside the region. */
    FAILS(gj_field_result(f, "vz", 64, v), GJ_ERR_UNKNOWN_PARAM, "vz");
    FAILS(gj_field_result(f, "vx", 15, v), GJ_ERR_SIZE, "4 x 4 = 16 cells");
    assert_int_equal(gj_field_result(f, "vx", 16, v), GJ_OK);
    FAILS(gj_field_profile(f, "diagonal", 64, c, v, NULL), GJ_ERR_UNKNOWN_PARAM, "diagonal");
    FAILS(gj_field_profile(f, "transverse", 3, c, v, NULL), GJ_ERR_SIZE, "4 cell rows");
    FAILS(gj_field_profile(f, "transverse", 64, NULL, v, NULL), GJ_ERR_NULL, "coord");
    FAILS(gj_field_profile(f, "transverse", 64, c, NULL, NULL), GJ_ERR_NULL, "value");
    FAILS(gj_field_profile(f, "transverse", 64, c, v, NULL), GJ_ERR_RANGE,
          "transverse profile line x = 27");
    assert_int_equal(gj_field_set(f, "target_half_width", 4.0), GJ_OK);
    assert_int_equal(gj_field_profile(f, "transverse", 64, c, v, &n), GJ_OK);
    assert_int_equal(n, 4);
    FAILS(gj_field_deadzone(f, "depth", v), GJ_ERR_UNKNOWN_PARAM, "depth");
    FAILS(gj_field_deadzone(f, NULL, v), GJ_ERR_NULL, "name");
    FAILS(gj_field_deadzone(f, "ell", NULL), GJ_ERR_NULL, "value");
    assert_int_equal(gj_field_set(f, "centre_x", -0.5), GJ_OK);
    FAILS(gj_field_deadzone(f, "height", v), GJ_ERR_RANGE, "centre line x = -0.5");
    assert_int_equal(gj_field_set(f, "centre_x", 1.0), GJ_OK);
    /* The only grain is at y = 1: with the face at 50, no row is above it. */
    FAILS(gj_field_deadzone(f, "height", v), GJ_ERR_STATE, "target_top_y = 50");
    /* With the face at 0 one row holds it: a height, but too few for a fit. */
    assert_int_equal(gj_field_set(f, "target_top_y", 0.0), GJ_OK);
    assert_int_equal(gj_field_deadzone(f, "height", v), GJ_OK);
    assert_true(v[0] == 0.0);
    FAILS(gj_field_deadzone(f, "ell", v), GJ_ERR_STATE, "at least 3 rows");
    assert_int_equal(gj_field_reset(f), GJ_OK);
    assert_int_equal(gj_field_frame_count(f, &n), GJ_OK);
    assert_int_equal(n, 0);
    assert_int_equal(gj_field_set(f, "nx", 8), GJ_OK); /* free again after the reset */
    gj_field_destroy(f);

    /* A resting fit range: nothing to fit. */
    batch_add(&b, 1.0, 1.0, 0.0, 0.0, 1.0);
    batch_add(&b, 1.0, 3.0, 0.0, 0.0, 1.0);
    batch_add(&b, 1.0, 5.0, 0.0, 0.0, 1.0);
    gj_grains *rest = batch_grains(&b);
    f = new_field(0.0, 2.0, 1, 0.0, 6.0, 3);
    assert_int_equal(gj_field_set(f, "target_top_y", 0.0), GJ_OK);
    assert_int_equal(gj_field_set(f, "centre_x", 1.0), GJ_OK);
    assert_int_equal(gj_field_accumulate(f, rest), GJ_OK);
    FAILS(gj_field_deadzone(f, "ell", v), GJ_ERR_STATE, "is 0 on all 3 rows");
    gj_assert_close(dz(f, "height"), 5.0, 0.0); /* all dead: the last row */
#undef FAILS
    gj_field_destroy(f);
    gj_grains_destroy(rest);
    gj_grains_destroy(g);
}

static const struct CMUnitTest field_tests[] = {
    cmocka_unit_test(uniform_flow_exact),
    cmocka_unit_test(weights_and_frozen),
    cmocka_unit_test(phi_square_lattice),
    cmocka_unit_test(phi_hex_lattice),
};
static const struct CMUnitTest profile_tests[] = {
    cmocka_unit_test(profiles_of_linear_field),
};
static const struct CMUnitTest deadzone_tests[] = {
    cmocka_unit_test(saturating_decay_length),
    cmocka_unit_test(creep_decay_length),
    cmocka_unit_test(linear_is_linear),
    cmocka_unit_test(noisy_fit_error_is_honest),
    cmocka_unit_test(frozen_layer_height),
};
static const struct CMUnitTest error_tests[] = {
    cmocka_unit_test(errors),
};

GJ_TEST_MAIN(GJ_GROUP("fields", field_tests), GJ_GROUP("profiles", profile_tests),
             GJ_GROUP("deadzone", deadzone_tests), GJ_GROUP("errors", error_tests))

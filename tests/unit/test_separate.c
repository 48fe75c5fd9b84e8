/* Overlap removal: a random pack at phi = 0.5 (heavy overlaps) comes out
 * overlap-free within the slop, the centre of mass stays put, frozen grains
 * do not move, velocities are not read or written, periodic seams work. */
#include "gj_test.h"
#include <stdlib.h>

#include "engine/active.h"
#include "engine/cells.h"
#include "engine/separate.h"
#include "engine/target_internal.h"

static uint64_t rng = 0x6A09E667F3BCC909ULL;
static double uniform(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return (double)(rng >> 11) / 9007199254740992.0;
}

enum { N = 2000 };

static double worst_overlap(size_t n, const double *x, const double *y, const double *r, double lx,
                            double ly, gj_cells *cells, gj_cell_pairs *pairs)
{
    assert_int_equal(gj_cells_build(cells, n, x, y, 2.4, lx, ly), GJ_OK);
    assert_int_equal(gj_cells_pairs(cells, x, y, r, 0.0, pairs), GJ_OK);
    double worst = 0;
    for (size_t k = 0; k < pairs->count; k++) {
        const gj_cell_pair *p = &pairs->pairs[k];
        double d = sqrt(p->dx * p->dx + p->dy * p->dy);
        worst = fmax(worst, (r[p->i] + r[p->j] - d) / fmin(r[p->i], r[p->j]));
    }
    return worst;
}

static void pack_becomes_overlap_free(void **state)
{
    (void)state;
    static double x[N], y[N], r[N], inv_m[N], x0[N], y0[N];
    gj_cells cells;
    gj_cell_pairs pairs;
    gj_cells_init(&cells);
    gj_cell_pairs_init(&pairs);
    for (int periodic = 0; periodic < 2; periodic++) {
        double area = 0;
        for (int k = 0; k < N; k++) {
            r[k] = 0.8 + 0.4 * uniform();
            area += 3.14159265358979 * r[k] * r[k];
            inv_m[k] = periodic && k % 50 == 0 ? 0.0 : 1.0 / (r[k] * r[k]); /* periodic: every 50th frozen */
        }
        double side = sqrt(area / 0.5); /* phi = 0.5 */
        double lx = periodic ? side : 0.0, ly = periodic ? side : 0.0;
        /* Frozen grains on a coarse lattice (12 radii apart), so that no
         * free grain can be trapped between two of them. */
        int cols = (int)(side / 12.0);
        for (int k = 0; k < N; k++) {
            if (inv_m[k] == 0.0) {
                int f = k / 50;
                x0[k] = x[k] = 6.0 + 12.0 * (f % cols);
                y0[k] = y[k] = 6.0 + 12.0 * (f / cols);
            } else {
                x0[k] = x[k] = side * uniform();
                y0[k] = y[k] = side * uniform();
            }
        }
        double before = worst_overlap(N, x, y, r, lx, ly, &cells, &pairs);
        double mx0 = 0, my0 = 0;
        for (int k = 0; k < N; k++)
            if (inv_m[k] > 0) {
                mx0 += x[k] / inv_m[k];
                my0 += y[k] / inv_m[k];
            }
        /* Repeated rounds: new pairs can come into reach after pushes. */
        gj_separate_stats stats = {0, 0, 0};
        double after = before;
        int rounds = 0;
        for (; rounds < 50 && after > 1e-3; rounds++) {
            assert_int_equal(gj_cells_build(&cells, N, x, y, 2.4 + 0.5, lx, ly), GJ_OK);
            assert_int_equal(gj_cells_pairs(&cells, x, y, r, 0.5, &pairs), GJ_OK);
            assert_int_equal(gj_separate(pairs.pairs, pairs.count, x, y, r, inv_m, lx, ly, 200, 5e-4, &stats), GJ_OK);
            if (periodic)
                for (int k = 0; k < N; k++) {
                    x[k] -= lx * floor(x[k] / lx);
                    y[k] -= ly * floor(y[k] / ly);
                    if (x[k] >= lx) x[k] = 0;
                    if (y[k] >= ly) y[k] = 0;
                }
            after = worst_overlap(N, x, y, r, lx, ly, &cells, &pairs);
        }
        print_message("%s: largest overlap %.3f -> %.2e of the smaller radius in %d rounds\n",
                      periodic ? "periodic" : "open", before, after, rounds);
        assert_true(before > 0.5);
        assert_true(after <= 1e-3);
        if (periodic)
            for (int k = 0; k < N; k += 50) assert_true(x[k] == x0[k] && y[k] == y0[k]);
        if (!periodic) { /* no frozen grains: the centre of mass stays put */
            double mx = 0, my = 0;
            for (int k = 0; k < N; k++)
                if (inv_m[k] > 0) {
                    mx += x[k] / inv_m[k];
                    my += y[k] / inv_m[k];
                }
            gj_assert_close(mx, mx0, 1e-12);
            gj_assert_close(my, my0, 1e-12);
        }
    }
    gj_cell_pairs_free(&pairs);
    gj_cells_free(&cells);
}

static void coincident_and_frozen_pairs(void **state)
{
    (void)state;
    double x[3] = {1, 1, 5}, y[3] = {1, 1, 5}, r[3] = {1, 1, 1}, inv_m[3] = {1, 1, 0};
    gj_cell_pair p = {0, 1, 0, 0};
    gj_separate_stats stats;
    assert_int_equal(gj_separate(&p, 1, x, y, r, inv_m, 0, 0, 10, 0.0, &stats), GJ_OK);
    gj_assert_close(x[1] - x[0], 2.0, 1e-15); /* pushed apart along +x */
    assert_true(y[0] == 1 && y[1] == 1);
    /* Two frozen grains overlapping stay as they are. */
    double fx[2] = {0, 1}, fy[2] = {0, 0}, fr[2] = {1, 1}, fm[2] = {0, 0};
    assert_int_equal(gj_separate(&p, 1, fx, fy, fr, fm, 0, 0, 10, 0.0, &stats), GJ_OK);
    assert_true(fx[0] == 0 && fx[1] == 1);
    gj_assert_close(stats.max_overlap, 1.0, 1e-15);
}

/* The pairs within `margin` of n grains, and their active set. */
static void watch_pairs(size_t n, const double *x, const double *y, const double *r, double margin,
                        gj_cells *cells, gj_cell_pairs *pairs, gj_active *active)
{
    gj_cells_init(cells);
    gj_cell_pairs_init(pairs);
    gj_active_init(active);
    assert_int_equal(gj_cells_build(cells, n, x, y, 2.4 + margin, 0, 0), GJ_OK);
    assert_int_equal(gj_cells_pairs(cells, x, y, r, margin, pairs), GJ_OK);
    assert_int_equal(gj_active_build(active, n, pairs->pairs, sizeof *pairs->pairs, pairs->count, 2),
                     GJ_OK);
}

static void unwatch_pairs(gj_cells *cells, gj_cell_pairs *pairs, gj_active *active)
{
    gj_active_free(active);
    gj_cell_pairs_free(pairs);
    gj_cells_free(cells);
}

/* N polydisperse discs (m = r^2) at random in an open square at packing
 * fraction phi: heavy overlaps for the correction. */
static void random_pack(double phi, double *x, double *y, double *r, double *inv_m)
{
    double area = 0;
    for (int k = 0; k < N; k++) {
        r[k] = 0.8 + 0.4 * uniform();
        inv_m[k] = 1.0 / (r[k] * r[k]);
        area += 3.14159265358979 * r[k] * r[k];
    }
    double side = sqrt(area / phi);
    for (int k = 0; k < N; k++) {
        x[k] = side * uniform();
        y[k] = side * uniform();
    }
}

/* A pile pressed onto a wall: a triangular stack of equal discs, W wide and
 * H rows high, every contact (and the bottom row's with the wall) 4 % of
 * a radius too close. Lifting it is a displacement that grows with the
 * height; Gauss-Seidel passes spread it like a diffusion, so 40 rows need
 * far more than 60 passes, which is what the accelerated stage is for
 * (separate.h). */
enum { PILE_W = 20, PILE_H = 40, PILE_N = PILE_W * PILE_H };

typedef struct {
    double x[PILE_N], y[PILE_N], r[PILE_N], inv_m[PILE_N];
    gj_sep_body scratch[PILE_N];
    size_t wall_grains[PILE_N];
} pile;

static void pile_make(pile *p)
{
    const double gap = 2.0 * 0.98; /* centre distance: overlap 0.04 r */
    for (int row = 0; row < PILE_H; row++)
        for (int col = 0; col < PILE_W; col++) {
            int k = row * PILE_W + col;
            p->x[k] = gap * (col + 0.5 * (row & 1));
            p->y[k] = 0.98 + row * gap * 0.8660254037844386; /* the wall's top at y = 0 */
            p->r[k] = 1.0;
            p->inv_m[k] = 1.0;
        }
}

/* Largest overlap over the pairs and the wall; nonzero `accel_after` runs
 * the accelerated stage after that many passes. */
static double pile_correct(pile *p, size_t passes, size_t accel_after, gj_separate_accel *acc,
                           gj_separate_stats *stats)
{
    gj_cells cells;
    gj_cell_pairs pairs;
    gj_active active;
    watch_pairs(PILE_N, p->x, p->y, p->r, 0.2, &cells, &pairs, &active);
    gj_target *t;
    assert_int_equal(gj_target_create(&t), GJ_OK);
    assert_int_equal(gj_target_set(t, "width", 200.0), GJ_OK);
    assert_int_equal(gj_target_set(t, "cx", 20.0), GJ_OK);
    assert_int_equal(gj_target_set(t, "cy", -100.0), GJ_OK); /* top face at y = 0 */
    gj_target_geom geom;
    gj_target_geom_of(t, &geom);
    size_t nw = 0;
    for (size_t k = 0; k < PILE_W; k++) p->wall_grains[nw++] = k; /* the bottom row */
    gj_separate_wall wall = {&geom, p->wall_grains, nw};
    if (acc != NULL) {
        acc->after = accel_after;
        acc->iterations = 1000;
        assert_int_equal(gj_separate_accel_reserve(acc, PILE_N, pairs.count, nw), GJ_OK);
    }
    const gj_separate_args args = {.pairs = pairs.pairs, .npairs = pairs.count, .n = PILE_N,
                                   .x = p->x, .y = p->y, .r = p->r, .inv_m = p->inv_m,
                                   .max_passes = passes, .slop = 5e-3, .wall = &wall,
                                   .active = &active, .scratch = p->scratch, .accel = acc};
    gj_separate_active(&args, stats);
    gj_target_destroy(t);
    unwatch_pairs(&cells, &pairs, &active);
    return stats->max_overlap;
}

static void deep_pile_needs_the_accelerated_stage(void **state)
{
    (void)state;
    static pile plain, fast, again;
    gj_separate_stats stats;
    pile_make(&plain);
    double gs = pile_correct(&plain, 60, 0, NULL, &stats);
    assert_int_equal(stats.passes, 60);
    gj_separate_accel acc;
    gj_separate_accel_init(&acc);
    pile_make(&fast);
    double accelerated = pile_correct(&fast, 60, 10, &acc, &stats);
    print_message("pile %dx%d, overlap 0.04: 60 passes leave %.4f; 10 passes, the accelerated "
                  "stage (%zu rows, %zu steps) and %zu passes in all leave %.4f\n",
                  PILE_W, PILE_H, gs, acc.rows, acc.steps, stats.passes, accelerated);
    assert_true(gs > 0.01);           /* the passes alone: far from the slop */
    assert_true(accelerated <= 5e-3 * (1.0 + 1e-3)); /* within the slop, as the passes' rule */
    assert_true(stats.passes < 60);   /* and it converged before the budget */
    assert_true(acc.rows >= (size_t)PILE_N && acc.steps > 0 && acc.steps < 1000); /* converged */
    /* Movable grains only (two frozen neighbours on top: a pair the stage
     * leaves out), and the same bits again. */
    pile_make(&again);
    again.inv_m[PILE_N - 1] = again.inv_m[PILE_N - 2] = 0.0;
    const double fx = again.x[PILE_N - 1], fy = again.y[PILE_N - 1];
    pile_correct(&again, 60, 10, &acc, &stats);
    assert_true(again.x[PILE_N - 1] == fx && again.y[PILE_N - 1] == fy);
    for (size_t k = 0; k < acc.cap_pairs; k++) assert_true(acc.in[k] == 0);
    pile_make(&again);
    pile_correct(&again, 60, 10, &acc, &stats);
    assert_memory_equal(again.x, fast.x, sizeof fast.x);
    assert_memory_equal(again.y, fast.y, sizeof fast.y);
    /* Between calls the scratch marks nothing (a later call starts clean). */
    for (size_t k = 0; k < PILE_N; k++) assert_true(acc.local[k] == SIZE_MAX);
    for (size_t k = 0; k < acc.cap_pairs; k++) assert_true(acc.in[k] == 0);
    gj_separate_accel_free(&acc);
}

/* Without a wall every push of the stage is between two grains, in inverse
 * proportion to their masses: the centre of mass stays put. */
static void accelerated_stage_keeps_the_centre_of_mass(void **state)
{
    (void)state;
    static double x[N], y[N], r[N], inv_m[N];
    static gj_sep_body scratch[N];
    random_pack(0.75, x, y, r, inv_m); /* dense: a correction that needs the stage */
    gj_cells cells;
    gj_cell_pairs pairs;
    gj_active active;
    watch_pairs(N, x, y, r, 0.2, &cells, &pairs, &active);
    double mx0 = 0, my0 = 0, m = 0;
    for (int k = 0; k < N; k++) {
        mx0 += x[k] / inv_m[k];
        my0 += y[k] / inv_m[k];
        m += 1.0 / inv_m[k];
    }
    gj_separate_accel acc;
    gj_separate_accel_init(&acc);
    acc.after = 3;
    acc.iterations = 200;
    assert_int_equal(gj_separate_accel_reserve(&acc, N, pairs.count, 0), GJ_OK);
    gj_separate_stats stats;
    const gj_separate_args args = {.pairs = pairs.pairs, .npairs = pairs.count, .n = N, .x = x,
                                   .y = y, .r = r, .inv_m = inv_m, .max_passes = 10, .slop = 5e-3,
                                   .active = &active, .scratch = scratch, .accel = &acc};
    gj_separate_active(&args, &stats);
    assert_true(acc.rows > 0 && acc.steps > 0);
    double mx = 0, my = 0;
    for (int k = 0; k < N; k++) {
        mx += x[k] / inv_m[k];
        my += y[k] / inv_m[k];
    }
    gj_assert_close(mx / m, mx0 / m, 1e-12);
    gj_assert_close(my / m, my0 / m, 1e-12);
    gj_separate_accel_free(&acc);
    unwatch_pairs(&cells, &pairs, &active);
}

/* With a bound, no grain ends farther than its reach from its origin, the
 * pushes that would have crossed it are counted, and a grain that started
 * outside it (moved there before) only comes back towards it. */
static void bound_keeps_grains_within_reach(void **state)
{
    (void)state;
    static double x[N], y[N], r[N], inv_m[N], origin[2 * N];
    static gj_sep_body scratch[N];
    random_pack(0.7, x, y, r, inv_m);
    for (int k = 0; k < N; k++) {
        origin[2 * k] = x[k];
        origin[2 * k + 1] = y[k];
    }
    x[0] = origin[0] + 0.3; /* outside its reach already */
    gj_cells cells;
    gj_cell_pairs pairs;
    gj_active active;
    watch_pairs(N, x, y, r, 0.5, &cells, &pairs, &active);
    const double reach = 0.05;
    const gj_separate_bound bound = {origin, 2, reach};
    gj_separate_stats stats;
    const gj_separate_args args = {.pairs = pairs.pairs, .npairs = pairs.count, .n = N, .x = x,
                                   .y = y, .r = r, .inv_m = inv_m, .max_passes = 50, .slop = 5e-3,
                                   .scratch = scratch, .bound = &bound};
    gj_separate_active(&args, &stats);
    double farthest = 0;
    for (int k = 1; k < N; k++)
        farthest = fmax(farthest, hypot(x[k] - origin[2 * k], y[k] - origin[2 * k + 1]));
    print_message("phi 0.7 random, reach %.2f: farthest %.6f, %zu pushes shortened, overlap left %.3f\n",
                  reach, farthest, stats.bounded, stats.max_overlap);
    assert_true(farthest <= reach * (1.0 + 1e-12));
    assert_true(hypot(x[0] - origin[0], y[0] - origin[1]) <= 0.3 * (1.0 + 1e-12));
    assert_true(stats.bounded > 0);
    assert_true(stats.max_overlap > 0.1); /* it could not resolve all: the bound held */
    unwatch_pairs(&cells, &pairs, &active);
}

static const struct CMUnitTest separate_tests[] = {
    cmocka_unit_test(pack_becomes_overlap_free),
    cmocka_unit_test(coincident_and_frozen_pairs),
    cmocka_unit_test(deep_pile_needs_the_accelerated_stage),
    cmocka_unit_test(accelerated_stage_keeps_the_centre_of_mass),
    cmocka_unit_test(bound_keeps_grains_within_reach),
};

GJ_TEST_MAIN(GJ_GROUP("separate", separate_tests))

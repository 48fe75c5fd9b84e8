/* Overlap removal: a random pack at phi = 0.5 (heavy overlaps) comes out
 * overlap-free within the slop, the centre of mass stays put, frozen grains
 * do not move, velocities are not read or written, periodic seams work. */
#include "gj_test.h"
#include <stdlib.h>

#include "cells.h"
#include "separate.h"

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
        gj_separate_stats stats = {0, 0};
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

static const struct CMUnitTest separate_tests[] = {
    cmocka_unit_test(pack_becomes_overlap_free),
    cmocka_unit_test(coincident_and_frozen_pairs),
};

GJ_TEST_MAIN(GJ_GROUP("separate", separate_tests))

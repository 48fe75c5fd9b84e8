/* The cell grid's pair search against brute force: open and periodic boxes,
 * dense and dilute, polydisperse, grains on cell boundaries, tiny counts. */
#include "gj_test.h"
#include <stdlib.h>

#include "engine/cells.h"

static uint64_t rng = 0x243F6A8885A308D3ULL;
static double uniform(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return (double)(rng >> 11) / 9007199254740992.0;
}

static double wrap(double d, double period)
{
    if (period <= 0.0) return d;
    if (d > 0.5 * period) return d - period;
    if (d < -0.5 * period) return d + period;
    return d;
}

static int cmp_pair(const void *a, const void *b)
{
    const gj_cell_pair *p = a, *q = b;
    if (p->i != q->i) return p->i < q->i ? -1 : 1;
    if (p->j != q->j) return p->j < q->j ? -1 : 1;
    return 0;
}

/* Runs the grid search and brute force on the same grains; both must give
 * the same set of pairs with the same separations. Returns the pair count. */
static size_t compare(size_t n, const double *x, const double *y, const double *r, double margin,
                      double lx, double ly, gj_cells *cells, gj_cell_pairs *found)
{
    double rmax = 0;
    for (size_t k = 0; k < n; k++) rmax = fmax(rmax, r[k]);
    assert_int_equal(gj_cells_build(cells, n, x, y, 2.0 * rmax + margin, lx, ly), GJ_OK);
    assert_int_equal(gj_cells_pairs(cells, x, y, r, margin, found), GJ_OK);
    size_t expect = 0;
    gj_cell_pair *brute = malloc((n * (n - (n > 0)) / 2 + 1) * sizeof *brute);
    assert_non_null(brute);
    for (size_t i = 0; i < n; i++)
        for (size_t j = i + 1; j < n; j++) {
            double dx = wrap(x[j] - x[i], lx), dy = wrap(y[j] - y[i], ly);
            double reach = r[i] + r[j] + margin;
            if (dx * dx + dy * dy < reach * reach) brute[expect++] = (gj_cell_pair){i, j, dx, dy};
        }
    assert_int_equal(found->count, expect);
    if (found->count > 0) qsort(found->pairs, found->count, sizeof *found->pairs, cmp_pair);
    for (size_t k = 0; k < expect; k++) {
        assert_int_equal(found->pairs[k].i, brute[k].i);
        assert_int_equal(found->pairs[k].j, brute[k].j);
        assert_true(found->pairs[k].dx == brute[k].dx && found->pairs[k].dy == brute[k].dy);
    }
    free(brute);
    return expect;
}

static void open_and_periodic_match_brute_force(void **state)
{
    (void)state;
    gj_cells cells;
    gj_cell_pairs found;
    gj_cells_init(&cells);
    gj_cell_pairs_init(&found);
    enum { N = 1500 };
    static double x[N], y[N], r[N];
    const double boxes[][2] = {{60, 60}, {200, 30}, {12.5, 12.5}, {7.3, 40}};
    size_t total = 0;
    for (int trial = 0; trial < 24; trial++) {
        const double *box = boxes[trial % 4];
        int periodic = trial % 2;
        size_t n = trial < 4 ? (size_t)trial : (size_t)(N * uniform()) + 1;
        double p = 0.4 * (trial % 3);
        for (size_t k = 0; k < n; k++) {
            x[k] = box[0] * uniform();
            y[k] = box[1] * uniform();
            r[k] = 1.0 - p / 2 + p * uniform();
        }
        /* Some grains exactly on cell boundaries and on the box edge. */
        if (n > 4) {
            x[0] = 0.0;
            y[1] = 0.0;
            x[2] = 2.4 * 3;
            y[3] = 2.4 * 2;
        }
        double lx = periodic ? box[0] : 0.0, ly = periodic ? box[1] : 0.0;
        if (periodic && (floor(lx / (2.0 * (1.0 + p / 2) + 0.1)) < 3.0 ||
                         floor(ly / (2.0 * (1.0 + p / 2) + 0.1)) < 3.0))
            lx = ly = 0.0; /* too small to be periodic with these grains */
        total += compare(n, x, y, r, 0.1, lx, ly, &cells, &found);
    }
    print_message("%zu pairs checked against brute force\n", total);
    assert_true(total > 10000);
    gj_cell_pairs_free(&found);
    gj_cells_free(&cells);
}

static void far_grain_does_not_explode_the_grid(void **state)
{
    (void)state;
    gj_cells cells;
    gj_cell_pairs found;
    gj_cells_init(&cells);
    gj_cell_pairs_init(&found);
    double x[5] = {0, 1.5, 3, 1e12, 1e12 + 1}, y[5] = {0, 0, 0, -1e12, -1e12}, r[5] = {1, 1, 1, 1, 1};
    assert_int_equal(compare(5, x, y, r, 0.0, 0.0, 0.0, &cells, &found), 3);
    assert_true(cells.nx * cells.ny <= GJ_CELLS_MAX_PER_GRAIN * 256);
    /* A period below three cell sides is refused. */
    assert_int_equal(gj_cells_build(&cells, 5, x, y, 2.0, 5.0, 0.0), GJ_ERR_INVALID);
    gj_cell_pairs_free(&found);
    gj_cells_free(&cells);
}

static void periodic_pairs_across_the_seam(void **state)
{
    (void)state;
    gj_cells cells;
    gj_cell_pairs found;
    gj_cells_init(&cells);
    gj_cell_pairs_init(&found);
    /* Two grains touching across the x seam and two across the y seam. */
    double x[4] = {0.2, 9.9, 5.0, 5.0}, y[4] = {5.0, 5.0, 0.3, 9.8}, r[4] = {0.2, 0.2, 0.3, 0.3};
    assert_int_equal(compare(4, x, y, r, 0.0, 10.0, 10.0, &cells, &found), 2);
    gj_cell_pairs_free(&found);
    gj_cells_free(&cells);
}

/* Finite coordinates at the ends of the double range: the cell counts
 * computed from such extents once overflowed size_t (a grid of no cells,
 * then writes outside it), found by the checkpoint tests' corruptions
 * (a grain with vx = -5e303 stepped once). */
static void extreme_extents(void **state)
{
    (void)state;
    gj_cells cells;
    gj_cell_pairs found;
    gj_cells_init(&cells);
    gj_cell_pairs_init(&found);
    /* An extent near DBL_MAX (cells coarsened), and one that overflows to
     * inf (one column). */
    double x1[4] = {-1.1e302, 0.0, 1.5, 3.0}, y1[4] = {0.0, 0.0, 0.0, 0.0};
    double x2[4] = {-1.7e308, 1.7e308, 0.0, 1.5}, y2[4] = {5.0, 5.0, 0.0, 0.0};
    double r[4] = {1.0, 1.0, 1.0, 1.0};
    assert_int_equal(compare(4, x1, y1, r, 0.0, 0.0, 0.0, &cells, &found), 2);
    assert_int_equal(compare(4, x2, y2, r, 0.0, 0.0, 0.0, &cells, &found), 1);
    assert_int_equal(compare(4, y2, x2, r, 0.0, 0.0, 0.0, &cells, &found), 1);
    /* A period near DBL_MAX: coarsened, or refused when the other period
     * allows too few cells to coarsen with it. */
    double x3[3] = {0.0, 1.5, 1e300}, y3[3] = {1.0, 1.0, 1.0};
    assert_int_equal(compare(3, x3, y3, r, 0.0, 1.5e300, 0.0, &cells, &found), 1);
    assert_int_equal(gj_cells_build(&cells, 3, x3, y3, 2.0, 1.5e300, 10.0), GJ_ERR_INVALID);
    gj_cell_pairs_free(&found);
    gj_cells_free(&cells);
}

static const struct CMUnitTest pair_tests[] = {
    cmocka_unit_test(extreme_extents),
    cmocka_unit_test(open_and_periodic_match_brute_force),
    cmocka_unit_test(far_grain_does_not_explode_the_grid),
    cmocka_unit_test(periodic_pairs_across_the_seam),
};

GJ_TEST_MAIN(GJ_GROUP("pairs", pair_tests))

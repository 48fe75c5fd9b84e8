/* The pair list kept across steps (lib/engine/pairlist.h) against a fresh cell
 * search: while every grain stays within half the skin of where it was at
 * the list's search, the filtered list holds exactly the pairs a search
 * finds, in open and periodic boxes, after renumbering too; moving a grain
 * further, changing a radius, the grain set, the margin or the skin makes
 * it stop holding. */
#include "gj_test.h"
#include <granjet/granjet.h>
#include <math.h>
#include <stdlib.h>

#include "engine/cells.h"
#include "gj_rng.h"
#include "engine/grains_internal.h"
#include "engine/pairlist.h"

enum { SIDE = 24, N = SIDE * SIDE };
static const double MARGIN = 0.08, SKIN = 0.4, RMAX = 1.1;

typedef struct {
    uint64_t a, b; /* ids, a < b */
    double dx, dy; /* from a to b */
} id_pair;

static int cmp_id_pair(const void *p, const void *q)
{
    const id_pair *u = p, *v = q;
    if (u->a != v->a) return u->a < v->a ? -1 : 1;
    if (u->b != v->b) return u->b < v->b ? -1 : 1;
    return 0;
}

/* Pairs by id, sorted; `slot` maps a pair's indices to grains (NULL: they
 * are grain indices already). */
static id_pair *by_id(const gj_cell_pairs *p, const size_t *slot, const gj_grains *g)
{
    id_pair *out = malloc((p->count + 1) * sizeof *out);
    assert_non_null(out);
    for (size_t k = 0; k < p->count; k++) {
        size_t i = slot ? slot[p->pairs[k].i] : p->pairs[k].i;
        size_t j = slot ? slot[p->pairs[k].j] : p->pairs[k].j;
        uint64_t a = g->id[i], b = g->id[j];
        double s = a < b ? 1.0 : -1.0;
        out[k] = (id_pair){a < b ? a : b, a < b ? b : a, s * p->pairs[k].dx, s * p->pairs[k].dy};
    }
    qsort(out, p->count, sizeof *out, cmp_id_pair);
    return out;
}

/* The filtered list equals a fresh search with the margin, pair for pair
 * (the separations too). */
static void assert_same_as_search(gj_pairlist *L, gj_grains *g, double lx, double ly)
{
    gj_cells cells;
    gj_cell_pairs search, got;
    gj_cells_init(&cells);
    gj_cell_pairs_init(&search);
    gj_cell_pairs_init(&got);
    double rmax = 0.0;
    for (size_t k = 0; k < g->count; k++) rmax = g->r[k] > rmax ? g->r[k] : rmax;
    assert_int_equal(gj_cells_build(&cells, g->count, g->x, g->y, 2.0 * rmax + MARGIN, lx, ly), GJ_OK);
    assert_int_equal(gj_cells_pairs(&cells, g->x, g->y, g->r, MARGIN, &search), GJ_OK);
    assert_int_equal(gj_pairlist_filter(L, MARGIN, lx, ly, &got), GJ_OK);
    assert_int_equal(got.count, search.count);
    assert_true(search.count > g->count / 2); /* dense: the test means something */
    id_pair *a = by_id(&search, NULL, g), *b = by_id(&got, L->grain, g);
    for (size_t k = 0; k < search.count; k++) {
        assert_true(a[k].a == b[k].a && a[k].b == b[k].b);
        assert_true(fabs(a[k].dx - b[k].dx) <= 1e-12);
        assert_true(fabs(a[k].dy - b[k].dy) <= 1e-12);
    }
    free(a);
    free(b);
    gj_cell_pairs_free(&got);
    gj_cell_pairs_free(&search);
    gj_cells_free(&cells);
}

static double wrap_into(double v, double period)
{
    if (period <= 0.0) return v;
    v -= period * floor(v / period);
    return v >= period ? 0.0 : v;
}

/* A jittered square lattice of spacing 1.98, radii on [0.9, 1.1]. */
static gj_grains *lattice(rng *q, double lx, double ly)
{
    gj_grains *g;
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    static double x[N], y[N], r[N];
    for (int k = 0; k < N; k++) {
        x[k] = wrap_into(1.98 * (k % SIDE) + between(q, -0.05, 0.05), lx);
        y[k] = wrap_into(1.98 * (k / SIDE) + between(q, -0.05, 0.05), ly);
        r[k] = between(q, 0.9, RMAX);
    }
    assert_int_equal(gj_grains_add(g, N, x, y, NULL, NULL, NULL, r, NULL), GJ_OK);
    return g;
}

/* Every grain to a random place within `reach` of where the list saw it. */
static void jiggle(rng *q, gj_pairlist *L, gj_grains *g, double reach, double lx, double ly)
{
    for (size_t s = 0; s < L->n; s++) {
        size_t k = L->grain[s];
        double a = between(q, 0.0, 6.283185307179586), d = reach * between(q, 0.0, 1.0);
        g->x[k] = wrap_into(L->x0[s] + d * cos(a), lx);
        g->y[k] = wrap_into(L->y0[s] + d * sin(a), ly);
    }
}

static void scratch_init(gj_pairlist *L, gj_cells *cells, gj_cell_pairs *pairs)
{
    gj_pairlist_init(L);
    gj_cells_init(cells);
    gj_cell_pairs_init(pairs);
}

static void scratch_free(gj_pairlist *L, gj_cells *cells, gj_cell_pairs *pairs)
{
    gj_cell_pairs_free(pairs);
    gj_cells_free(cells);
    gj_pairlist_free(L);
}

static void reuse_in(double lx, double ly)
{
    rng q = {lx > 0.0 ? 17 : 3};
    gj_grains *g = lattice(&q, lx, ly);
    gj_pairlist L;
    gj_cells cells;
    gj_cell_pairs scratch;
    scratch_init(&L, &cells, &scratch);
    assert_false(gj_pairlist_holds(&L, g, MARGIN, SKIN, lx, ly)); /* nothing built */
    assert_int_equal(gj_pairlist_stage(&L, &cells, g, MARGIN, SKIN, RMAX, lx, ly, &scratch), GJ_OK);
    assert_false(L.valid); /* staged only */
    gj_pairlist_commit(&L, &cells, g, MARGIN, SKIN, lx, ly);
    assert_true(L.valid);
    assert_true(gj_pairlist_holds(&L, g, MARGIN, SKIN, lx, ly));
    assert_same_as_search(&L, g, lx, ly);

    /* Moves just under half the skin: the list holds and is exact. */
    for (int round = 0; round < 20; round++) {
        jiggle(&q, &L, g, 0.4999 * SKIN, lx, ly);
        assert_true(gj_pairlist_holds(&L, g, MARGIN, SKIN, lx, ly));
        assert_same_as_search(&L, g, lx, ly);
    }
    /* Renumbered: found again by id, the same pairs. */
    assert_int_equal(gj_grains_sort_spatial(g, 7.0), GJ_OK);
    assert_true(gj_pairlist_holds(&L, g, MARGIN, SKIN, lx, ly));
    assert_same_as_search(&L, g, lx, ly);

    /* One grain just over half the skin away: no longer. */
    size_t k = L.grain[N / 2];
    double x_was = g->x[k];
    g->x[k] = wrap_into(L.x0[N / 2] + 0.5001 * SKIN, lx);
    g->y[k] = L.y0[N / 2];
    assert_false(gj_pairlist_holds(&L, g, MARGIN, SKIN, lx, ly));
    g->x[k] = x_was;
    /* A different margin, skin or box. */
    g->x[k] = L.x0[N / 2];
    assert_true(gj_pairlist_holds(&L, g, MARGIN, SKIN, lx, ly));
    assert_false(gj_pairlist_holds(&L, g, 0.5 * MARGIN, SKIN, lx, ly));
    assert_false(gj_pairlist_holds(&L, g, MARGIN, 0.5 * SKIN, lx, ly));
    assert_false(gj_pairlist_holds(&L, g, MARGIN, SKIN, lx + 1.0, ly));
    assert_false(gj_pairlist_holds(&L, g, MARGIN, 0.0, lx, ly)); /* no skin: never */
    /* A radius changed. */
    double r_was = g->r[k];
    g->r[k] *= 1.001;
    assert_false(gj_pairlist_holds(&L, g, MARGIN, SKIN, lx, ly));
    g->r[k] = r_was;
    assert_true(gj_pairlist_holds(&L, g, MARGIN, SKIN, lx, ly));
    /* A grain gone, then one new. */
    assert_int_equal(gj_grains_remove(g, g->id[k]), GJ_OK);
    assert_false(gj_pairlist_holds(&L, g, MARGIN, SKIN, lx, ly));
    double nx = 1.0, ny = 1.0, nr = 0.9;
    assert_int_equal(gj_grains_add(g, 1, &nx, &ny, NULL, NULL, NULL, &nr, NULL), GJ_OK);
    assert_false(gj_pairlist_holds(&L, g, MARGIN, SKIN, lx, ly));
    /* Forgotten: no longer. */
    assert_int_equal(gj_pairlist_stage(&L, &cells, g, MARGIN, SKIN, RMAX, lx, ly, &scratch), GJ_OK);
    gj_pairlist_commit(&L, &cells, g, MARGIN, SKIN, lx, ly);
    assert_true(gj_pairlist_holds(&L, g, MARGIN, SKIN, lx, ly));
    gj_pairlist_forget(&L);
    assert_false(gj_pairlist_holds(&L, g, MARGIN, SKIN, lx, ly));

    scratch_free(&L, &cells, &scratch);
    gj_grains_destroy(g);
}

static void reuse_open(void **state)
{
    (void)state;
    reuse_in(0.0, 0.0);
}

static void reuse_periodic(void **state)
{
    (void)state;
    reuse_in(1.98 * SIDE, 1.98 * SIDE);
}

/* A staged build that is not committed (its step failed) changes nothing,
 * and the next check voids it. */
static void staged_build_is_void_until_commit(void **state)
{
    (void)state;
    rng q = {9};
    gj_grains *g = lattice(&q, 0.0, 0.0);
    gj_pairlist L;
    gj_cells cells;
    gj_cell_pairs scratch;
    scratch_init(&L, &cells, &scratch);
    assert_int_equal(gj_pairlist_stage(&L, &cells, g, MARGIN, SKIN, RMAX, 0.0, 0.0, &scratch), GJ_OK);
    gj_pairlist_commit(&L, &cells, g, MARGIN, SKIN, 0.0, 0.0);
    size_t count = L.cand.count;
    double x0 = L.x0[0];
    jiggle(&q, &L, g, 0.3 * SKIN, 0.0, 0.0);
    assert_int_equal(gj_pairlist_stage(&L, &cells, g, MARGIN, SKIN, RMAX, 0.0, 0.0, &scratch), GJ_OK);
    assert_true(L.staged);
    assert_true(L.x0[0] == x0 && L.cand.count == count); /* the list itself is untouched */
    assert_true(gj_pairlist_holds(&L, g, MARGIN, SKIN, 0.0, 0.0));
    assert_false(L.staged);
    assert_same_as_search(&L, g, 0.0, 0.0);
    scratch_free(&L, &cells, &scratch);
    gj_grains_destroy(g);
}

static const struct CMUnitTest reuse_tests[] = {
    cmocka_unit_test(reuse_open),
    cmocka_unit_test(reuse_periodic),
    cmocka_unit_test(staged_build_is_void_until_commit),
};

GJ_TEST_MAIN(GJ_GROUP("reuse", reuse_tests))

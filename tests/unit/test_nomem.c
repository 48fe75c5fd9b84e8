/* Allocation failure: the library's objects are linked statically with
 * -Wl,--wrap=malloc,--wrap=realloc (the wrap cannot reach calls made inside
 * a shared library), so a test can make the k-th allocation fail. */
#include "gj_test.h"
#include <granjet/granjet.h>
#include <stdlib.h>
#include <unistd.h>

#include <dirent.h>
#include <stdlib.h>
#include <unistd.h>

#include "engine/active.h"
#include "engine/cells.h"
#include "engine/pairlist.h"
#include "engine/separate.h"
#include "io/checkpoint_internal.h"
#include "ckpt_scene.h"

void *__real_malloc(size_t size);
void *__real_realloc(void *p, size_t size);
void *__real_calloc(size_t n, size_t size);
void *__real_aligned_alloc(size_t align, size_t size);
void *__wrap_malloc(size_t size);
void *__wrap_realloc(void *p, size_t size);
void *__wrap_calloc(size_t n, size_t size);
void *__wrap_aligned_alloc(size_t align, size_t size);

/* Allocations still allowed before the next one fails; < 0: never fail.
 * malloc, calloc and aligned_alloc share one budget. `injected` counts the
 * failures made. */
static int malloc_budget = -1, realloc_budget = -1, injected = 0;

static int allocation_fails(int *budget)
{
    if (*budget == 0) {
        injected++;
        return 1;
    }
    if (*budget > 0) (*budget)--;
    return 0;
}

void *__wrap_calloc(size_t n, size_t size)
{
    return allocation_fails(&malloc_budget) ? NULL : __real_calloc(n, size);
}

void *__wrap_malloc(size_t size)
{
    return allocation_fails(&malloc_budget) ? NULL : __real_malloc(size);
}

void *__wrap_aligned_alloc(size_t align, size_t size)
{
    return allocation_fails(&malloc_budget) ? NULL : __real_aligned_alloc(align, size);
}

void *__wrap_realloc(void *p, size_t size)
{
    return allocation_fails(&realloc_budget) ? NULL : __real_realloc(p, size);
}

/* The engine's calls that can fail, other than allocations, as the step
 * (timestep.c) makes them after the drift: -Wl,--wrap sends its calls into
 * other objects of the library here, and `engine_budget` (as above: calls
 * still allowed, < 0 never fail) makes the next one fail with GJ_ERR_NOMEM
 * before it does anything, as each does when out of memory. */
static int engine_budget = -1;

gj_status __real_gj_pairlist_stage(gj_pairlist *L, gj_cells *cells, const gj_grains *g,
                                   double margin, double skin, double rmax, double lx, double ly,
                                   gj_cell_pairs *out);
gj_status __real_gj_pairlist_filter(const gj_pairlist *L, double margin, double lx, double ly,
                                    gj_cell_pairs *out);
gj_status __real_gj_active_reserve(gj_active *a, size_t ngrains, size_t nitems);
gj_status __real_gj_active_build(gj_active *a, size_t ngrains, const void *base, size_t stride,
                                 size_t nitems, uint32_t first);
gj_status __real_gj_separate_accel_reserve(gj_separate_accel *a, size_t n, size_t npairs,
                                           size_t nwall);
gj_status __wrap_gj_pairlist_stage(gj_pairlist *L, gj_cells *cells, const gj_grains *g,
                                   double margin, double skin, double rmax, double lx, double ly,
                                   gj_cell_pairs *out);
gj_status __wrap_gj_pairlist_filter(const gj_pairlist *L, double margin, double lx, double ly,
                                    gj_cell_pairs *out);
gj_status __wrap_gj_active_reserve(gj_active *a, size_t ngrains, size_t nitems);
gj_status __wrap_gj_active_build(gj_active *a, size_t ngrains, const void *base, size_t stride,
                                 size_t nitems, uint32_t first);
gj_status __wrap_gj_separate_accel_reserve(gj_separate_accel *a, size_t n, size_t npairs,
                                           size_t nwall);

gj_status __wrap_gj_pairlist_stage(gj_pairlist *L, gj_cells *cells, const gj_grains *g,
                                   double margin, double skin, double rmax, double lx, double ly,
                                   gj_cell_pairs *out)
{
    if (allocation_fails(&engine_budget)) return GJ_ERR_NOMEM;
    return __real_gj_pairlist_stage(L, cells, g, margin, skin, rmax, lx, ly, out);
}

gj_status __wrap_gj_pairlist_filter(const gj_pairlist *L, double margin, double lx, double ly,
                                    gj_cell_pairs *out)
{
    if (allocation_fails(&engine_budget)) return GJ_ERR_NOMEM;
    return __real_gj_pairlist_filter(L, margin, lx, ly, out);
}

gj_status __wrap_gj_active_reserve(gj_active *a, size_t ngrains, size_t nitems)
{
    if (allocation_fails(&engine_budget)) return GJ_ERR_NOMEM;
    return __real_gj_active_reserve(a, ngrains, nitems);
}

gj_status __wrap_gj_active_build(gj_active *a, size_t ngrains, const void *base, size_t stride,
                                 size_t nitems, uint32_t first)
{
    if (allocation_fails(&engine_budget)) return GJ_ERR_NOMEM;
    return __real_gj_active_build(a, ngrains, base, stride, nitems, first);
}

gj_status __wrap_gj_separate_accel_reserve(gj_separate_accel *a, size_t n, size_t npairs,
                                           size_t nwall)
{
    if (allocation_fails(&engine_budget)) return GJ_ERR_NOMEM;
    return __real_gj_separate_accel_reserve(a, n, npairs, nwall);
}

static void cone_create_fails(void **state)
{
    (void)state;
    /* The handle, then its window storage: either failing gives NOMEM and
     * no handle (LeakSanitizer checks the first is freed). */
    for (int budget = 0; budget < 2; budget++) {
        gj_cone *h = (gj_cone *)&budget;
        malloc_budget = budget;
        assert_int_equal(gj_cone_create(&h), GJ_ERR_NOMEM);
        malloc_budget = -1;
        assert_null(h);
    }
    gj_euler *e = (gj_euler *)&e;
    malloc_budget = 0;
    assert_int_equal(gj_euler_create(&e), GJ_ERR_NOMEM);
    malloc_budget = -1;
    assert_null(e);
}

/* Every other handle: creation fails cleanly, and the Monte Carlo sampler's
 * random stream (two allocations) fails with NOMEM, a message, and the
 * caller's counts untouched. */
static void theory_allocations_fail(void **state)
{
    (void)state;
    gj_pb *pb = (gj_pb *)&pb;
    gj_dissipation *d = (gj_dissipation *)&d;
    gj_fit *f = (gj_fit *)&f;
    malloc_budget = 0;
    assert_int_equal(gj_pb_create(&pb), GJ_ERR_NOMEM);
    malloc_budget = 0;
    assert_int_equal(gj_dissipation_create(&d), GJ_ERR_NOMEM);
    malloc_budget = 0;
    assert_int_equal(gj_fit_create(&f), GJ_ERR_NOMEM);
    malloc_budget = -1;
    assert_null(pb);
    assert_null(d);
    assert_null(f);

    assert_int_equal(gj_pb_create(&pb), GJ_OK);
    uint64_t counts[4] = {7, 7, 7, 7}, fresh[4];
    for (int budget = 0; budget < 2; budget++) {
        malloc_budget = budget;
        gj_assert_fails(gj_pb_sample(pb, 1, 1000, 4, counts), GJ_ERR_NOMEM, gj_pb_errmsg(pb),
                        "out of memory");
        malloc_budget = -1;
        for (int i = 0; i < 4; i++) assert_int_equal(counts[i], 7);
    }
    /* Memory back: the handle works and gives the stream of a fresh run. */
    assert_int_equal(gj_pb_sample(pb, 1, 1000, 4, counts), GJ_OK);
    gj_pb_destroy(pb);
    assert_int_equal(gj_pb_create(&pb), GJ_OK);
    assert_int_equal(gj_pb_sample(pb, 1, 1000, 4, fresh), GJ_OK);
    assert_memory_equal(counts, fresh, sizeof counts);
    gj_pb_destroy(pb);
}

static void add_window(gj_cone *h, double psi)
{
    double x[] = {5.0, -5.0}, y[] = {-300.0, -300.0};
    double vx[] = {sin(psi), -sin(psi)}, vy[] = {-cos(psi), -cos(psi)};
    assert_int_equal(gj_cone_accumulate_array(h, 2, x, y, vx, vy, NULL), GJ_OK);
}

static void cone_window_growth_fails(void **state)
{
    (void)state;
    gj_cone *h = NULL;
    assert_int_equal(gj_cone_create(&h), GJ_OK);
    /* The first 8 windows need no allocation at all. */
    realloc_budget = 0;
    malloc_budget = 0;
    for (int w = 0; w < 8; w++) {
        add_window(h, 0.1 * (w + 1));
        assert_int_equal(gj_cone_close_window(h), GJ_OK);
    }
    malloc_budget = -1;
    /* The 9th must grow the storage: refused, and nothing changes. */
    add_window(h, 1.2);
    gj_assert_fails(gj_cone_close_window(h), GJ_ERR_NOMEM, gj_cone_errmsg(h),
                    "out of memory growing window storage past 8 windows");
    size_t count = 0, open = 0;
    assert_int_equal(gj_cone_window_count(h, &count), GJ_OK);
    assert_int_equal(count, 8);
    assert_int_equal(gj_cone_open_count(h, &open), GJ_OK);
    assert_int_equal(open, 2);
    for (size_t w = 0; w < 8; w++) {
        double psi0, ab;
        assert_int_equal(gj_cone_window(h, w, &psi0, &ab), GJ_OK);
        gj_assert_close(psi0, 0.1 * (double)(w + 1), 1e-15);
    }
    /* Once memory is back, the same open window closes with its angle. */
    realloc_budget = -1;
    assert_int_equal(gj_cone_close_window(h), GJ_OK);
    assert_int_equal(gj_cone_window_count(h, &count), GJ_OK);
    assert_int_equal(count, 9);
    double psi0, ab;
    assert_int_equal(gj_cone_window(h, 8, &psi0, &ab), GJ_OK);
    gj_assert_close(psi0, 1.2, 1e-15);
    gj_cone_destroy(h);
}

/* ---- grains and target -------------------------------------------------- */

static void grains_snapshot(gj_grains *g, double *fields, uint64_t *ids, uint32_t *flags, size_t n)
{
    for (int f = GJ_COLUMN_X; f <= GJ_COLUMN_I; f++)
        assert_int_equal(gj_grains_get_column(g, f, n, fields + (size_t)f * n), GJ_OK);
    assert_int_equal(gj_grains_get_ids(g, n, ids), GJ_OK);
    assert_int_equal(gj_grains_get_flags(g, n, flags), GJ_OK);
}

static void grains_create_fails(void **state)
{
    (void)state;
    gj_grains *g = (gj_grains *)&g;
    malloc_budget = 0;
    assert_int_equal(gj_grains_create(&g), GJ_ERR_NOMEM);
    malloc_budget = -1;
    assert_null(g);
    gj_target *t = (gj_target *)&t;
    malloc_budget = 0;
    assert_int_equal(gj_target_create(&t), GJ_ERR_NOMEM);
    malloc_budget = -1;
    assert_null(t);
    /* Creating allocates the handle only: the block comes with the first
     * grain or reserve. */
    malloc_budget = 1;
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    gj_assert_fails(gj_grains_reserve(g, 10), GJ_ERR_NOMEM, gj_grains_errmsg(g), "out of memory");
    malloc_budget = -1;
    size_t cap = 99;
    assert_int_equal(gj_grains_capacity(g, &cap), GJ_OK);
    assert_int_equal(cap, 0);
    gj_grains_destroy(g);
}

/* A failed growth leaves every grain, id, flag and the id counter as they
 * were, and the handle works once memory is back. */
static void grains_growth_fails(void **state)
{
    (void)state;
    enum { N = 16 };
    gj_grains *g = NULL;
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    double x[N + 1], y[N + 1], vx[N + 1], r[N + 1];
    for (int i = 0; i <= N; i++) {
        x[i] = i;
        y[i] = -i;
        vx[i] = 0.5 * i;
        r[i] = 0.8 + 0.01 * i;
    }
    assert_int_equal(gj_grains_add(g, N, x, y, vx, NULL, NULL, r, NULL), GJ_OK);
    assert_int_equal(gj_grains_freeze(g, 3), GJ_OK);
    assert_int_equal(gj_grains_remove(g, 5), GJ_OK);
    assert_int_equal(gj_grains_add(g, 1, x, y, vx, NULL, NULL, r, NULL), GJ_OK); /* id 16: full */
    size_t cap = 0, n = 0;
    assert_int_equal(gj_grains_capacity(g, &cap), GJ_OK);
    assert_int_equal(cap, N);
    double before[8 * N], after[8 * N];
    uint64_t ids0[N], ids1[N];
    uint32_t fl0[N], fl1[N];
    grains_snapshot(g, before, ids0, fl0, N);

    uint64_t out[2] = {77, 77};
    for (int k = 0; k < 2; k++) {
        malloc_budget = 0;
        if (k == 0)
            gj_assert_fails(gj_grains_add(g, 2, x, y, vx, NULL, NULL, r, out), GJ_ERR_NOMEM,
                            gj_grains_errmsg(g), "out of memory growing to 32 grains");
        else
            gj_assert_fails(gj_grains_reserve(g, 1000), GJ_ERR_NOMEM, gj_grains_errmsg(g),
                            "out of memory growing to 1000 grains");
        malloc_budget = -1;
        assert_int_equal(gj_grains_count(g, &n), GJ_OK);
        assert_int_equal(n, N);
        assert_int_equal(gj_grains_capacity(g, &cap), GJ_OK);
        assert_int_equal(cap, N);
        assert_true(out[0] == 77 && out[1] == 77);
        grains_snapshot(g, after, ids1, fl1, N);
        assert_memory_equal(before, after, sizeof before);
        assert_memory_equal(ids0, ids1, sizeof ids0);
        assert_memory_equal(fl0, fl1, sizeof fl0);
    }
    /* Still usable in place, and growth works with memory back; no id was
     * consumed by the failures. */
    assert_int_equal(gj_grains_sort_spatial(g, 2.0), GJ_OK);
    assert_int_equal(gj_grains_remove(g, 16), GJ_OK);
    assert_int_equal(gj_grains_add(g, 2, x, y, vx, NULL, NULL, r, out), GJ_OK);
    assert_int_equal(out[0], 17);
    assert_int_equal(out[1], 18);
    assert_int_equal(gj_grains_capacity(g, &cap), GJ_OK);
    assert_int_equal(cap, 2 * N);
    size_t index;
    assert_int_equal(gj_grains_index_of(g, 3, &index), GJ_OK);
    double m[2 * N];
    assert_int_equal(gj_grains_get_column(g, GJ_COLUMN_M, 2 * N, m), GJ_OK);
    gj_assert_close(m[index], r[3] * r[3], 1e-15);
    gj_grains_destroy(g);
}

/* Within the reserved capacity nothing allocates: every operation works
 * with allocation forbidden (the stepper's steady state relies on it). */
static void grains_steady_state_allocates_nothing(void **state)
{
    (void)state;
    enum { CAP = 1000 };
    gj_grains *g = NULL;
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    assert_int_equal(gj_grains_reserve(g, CAP), GJ_OK);
    static double x[CAP], y[CAP], r[CAP], v[CAP];
    static uint32_t fl[CAP];
    static uint64_t ids[CAP];
    for (int i = 0; i < CAP; i++) {
        x[i] = (i * 37) % 101;
        y[i] = (i * 53) % 97;
        r[i] = 1.0;
    }
    malloc_budget = 0;
    realloc_budget = 0;
    for (int round = 0; round < 5; round++) {
        size_t n = 0;
        assert_int_equal(gj_grains_add(g, CAP / 2, x, y, NULL, NULL, NULL, r, ids), GJ_OK);
        assert_int_equal(gj_grains_add(g, CAP / 2, x, y, NULL, NULL, NULL, r, NULL), GJ_OK);
        assert_int_equal(gj_grains_count(g, &n), GJ_OK);
        assert_int_equal(n, CAP);
        assert_int_equal(gj_grains_sort_spatial(g, 2.0), GJ_OK);
        for (size_t i = 0; i < n; i++) v[i] = 0.25;
        assert_int_equal(gj_grains_set_column(g, GJ_COLUMN_VX, n, v), GJ_OK);
        for (size_t i = 0; i < n; i++) fl[i] = i % 5 == 0 ? GJ_GRAIN_FROZEN : 0;
        assert_int_equal(gj_grains_set_flags(g, n, fl), GJ_OK);
        assert_int_equal(gj_grains_set_column(g, GJ_COLUMN_R, n, r), GJ_OK);
        assert_int_equal(gj_grains_remove_many(g, 100, ids), GJ_OK);
        assert_int_equal(gj_grains_remove(g, ids[200]), GJ_OK);
        assert_int_equal(gj_grains_freeze(g, ids[300]), GJ_OK);
        assert_int_equal(gj_grains_unfreeze(g, ids[300]), GJ_OK);
        double e[2], p[3];
        assert_int_equal(gj_grains_kinetic_energy(g, &e[0], &e[1]), GJ_OK);
        assert_int_equal(gj_grains_momentum(g, &p[0], &p[1], &p[2]), GJ_OK);
        assert_true(e[0] > 0.0);
        /* Errors allocate nothing either. */
        assert_int_equal(gj_grains_remove(g, ids[200]), GJ_ERR_INVALID);
        assert_int_equal(gj_grains_clear(g), GJ_OK);
    }
    gj_target *t = NULL;
    malloc_budget = -1;
    assert_int_equal(gj_target_create(&t), GJ_OK);
    malloc_budget = 0;
    double d[CAP];
    assert_int_equal(gj_target_distance_array(t, CAP, x, y, d, NULL, NULL), GJ_OK);
    malloc_budget = -1;
    realloc_budget = -1;
    gj_target_destroy(t);
    gj_grains_destroy(g);
}

/* The jet: creation fails cleanly; a fill (two blocks of packing, the
 * random stream, the entrance check, the grains' growth) that runs out of
 * memory at any allocation fails with NOMEM and a message, adds nothing,
 * moves no clock, and a retry makes bit for bit the jet of a run that
 * never failed (the stream is rewound on failure). */
static void jet_read_y(gj_grains *g, size_t *n, double *y)
{
    assert_int_equal(gj_grains_count(g, n), GJ_OK);
    if (*n > 0) assert_int_equal(gj_grains_get_column(g, GJ_COLUMN_Y, *n, y), GJ_OK);
}

static void jet_allocations_fail(void **state)
{
    (void)state;
    gj_jet *j = (gj_jet *)&j;
    malloc_budget = 0;
    assert_int_equal(gj_jet_create(&j), GJ_ERR_NOMEM);
    malloc_budget = -1;
    assert_null(j);

    static double ref[4096], got[4096];
    size_t nref = 0, ngot = 0;
    {
        gj_grains *g;
        assert_int_equal(gj_jet_create(&j), GJ_OK);
        assert_int_equal(gj_grains_create(&g), GJ_OK);
        assert_int_equal(gj_jet_set(j, "width", 24.0), GJ_OK);
        assert_int_equal(gj_jet_fill(j, g, 340.0), GJ_OK);
        jet_read_y(g, &nref, ref);
        assert_true(nref > 200 && nref < 4096);
        gj_grains_destroy(g);
        gj_jet_destroy(j);
    }
    int failures = 0;
    for (int budget = 0; budget < 200; budget++) {
        gj_grains *g;
        assert_int_equal(gj_jet_create(&j), GJ_OK);
        assert_int_equal(gj_grains_create(&g), GJ_OK);
        assert_int_equal(gj_jet_set(j, "width", 24.0), GJ_OK);
        malloc_budget = budget;
        realloc_budget = budget;
        gj_status st = gj_jet_fill(j, g, 340.0);
        malloc_budget = realloc_budget = -1;
        if (st != GJ_OK) {
            failures++;
            assert_int_equal(st, GJ_ERR_NOMEM);
            assert_non_null(strstr(gj_jet_errmsg(j), "memory"));
            uint64_t injected;
            double t;
            assert_int_equal(gj_jet_injected_count(j, &injected), GJ_OK);
            assert_int_equal(gj_jet_diagnostic(j, "time", &t), GJ_OK);
            assert_true(injected == 0 && t == 0.0);
            assert_int_equal(gj_grains_count(g, &ngot), GJ_OK);
            assert_true(ngot == 0);
            assert_int_equal(gj_jet_fill(j, g, 340.0), GJ_OK); /* the retry */
        }
        jet_read_y(g, &ngot, got);
        assert_true(ngot == nref);
        assert_memory_equal(got, ref, nref * sizeof *ref);
        gj_grains_destroy(g);
        gj_jet_destroy(j);
        if (st == GJ_OK) break;
    }
    assert_true(failures >= 5);
}

static const struct CMUnitTest cone_tests[] = {
    cmocka_unit_test(cone_create_fails),
    cmocka_unit_test(cone_window_growth_fails),
};

static const struct CMUnitTest theory_tests[] = {
    cmocka_unit_test(theory_allocations_fail),
};

static const struct CMUnitTest grains_tests[] = {
    cmocka_unit_test(grains_create_fails),
    cmocka_unit_test(grains_growth_fails),
    cmocka_unit_test(grains_steady_state_allocates_nothing),
};

/* The cell grid: a build or search that cannot grow fails with NOMEM and
 * leaves the previous grid and pair list usable; once grown, rebuilding
 * and searching the same grains allocates nothing. */
static void cells_growth_fails(void **state)
{
    (void)state;
    gj_cells cells;
    gj_cell_pairs pairs;
    gj_cells_init(&cells);
    gj_cell_pairs_init(&pairs);
    enum { N = 400 };
    double x[N], y[N], r[N];
    for (int k = 0; k < N; k++) {
        x[k] = 1.9 * (k % 20);
        y[k] = 1.9 * (k / 20);
        r[k] = 1.0;
    }
    assert_int_equal(gj_cells_build(&cells, 100, x, y, 2.0, 0.0, 0.0), GJ_OK);
    assert_int_equal(gj_cells_pairs(&cells, x, y, r, 0.0, &pairs), GJ_OK);
    size_t small = pairs.count;
    for (int budget = 0; budget < 3; budget++) {
        realloc_budget = budget;
        gj_status st = gj_cells_build(&cells, N, x, y, 2.0, 0.0, 0.0);
        realloc_budget = -1;
        if (st == GJ_OK) break;
        assert_int_equal(st, GJ_ERR_NOMEM);
        assert_int_equal(cells.n, 100); /* the old grid is intact */
        assert_int_equal(gj_cells_pairs(&cells, x, y, r, 0.0, &pairs), GJ_OK);
        assert_int_equal(pairs.count, small);
    }
    assert_int_equal(gj_cells_build(&cells, N, x, y, 2.0, 0.0, 0.0), GJ_OK);
    realloc_budget = 0;
    gj_status st = gj_cells_pairs(&cells, x, y, r, 0.0, &pairs);
    realloc_budget = -1;
    assert_int_equal(st, GJ_ERR_NOMEM); /* the pair list must grow */
    assert_int_equal(gj_cells_pairs(&cells, x, y, r, 0.0, &pairs), GJ_OK);
    size_t full = pairs.count;
    assert_true(full > small);
    /* Steady state: no allocation at all. */
    malloc_budget = realloc_budget = 0;
    assert_int_equal(gj_cells_build(&cells, N, x, y, 2.0, 0.0, 0.0), GJ_OK);
    assert_int_equal(gj_cells_pairs(&cells, x, y, r, 0.0, &pairs), GJ_OK);
    malloc_budget = realloc_budget = -1;
    assert_int_equal(pairs.count, full);
    gj_cell_pairs_free(&pairs);
    gj_cells_free(&cells);
}

static const struct CMUnitTest cells_tests[] = {
    cmocka_unit_test(cells_growth_fails),
};

/* ---- field ------------------------------------------------------------ */

/* A 4 x 4 grid and a grains handle with one grain per cell, moving down. */
static gj_grains *field_grains(void)
{
    double x[16], y[16], vy[16], r[16];
    for (int k = 0; k < 16; k++) {
        x[k] = 1.0 + 2.0 * (k % 4);
        y[k] = 1.0 + 2.0 * (k / 4);
        vy[k] = -0.1 * (1 + k / 4);
        r[k] = 1.0;
    }
    gj_grains *g = NULL;
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    assert_int_equal(gj_grains_add(g, 16, x, y, NULL, vy, NULL, r, NULL), GJ_OK);
    return g;
}

static void field_allocations_fail(void **state)
{
    (void)state;
    gj_field *f = (gj_field *)&f;
    malloc_budget = 0;
    assert_int_equal(gj_field_create(&f), GJ_ERR_NOMEM);
    malloc_budget = -1;
    assert_null(f);

    assert_int_equal(gj_field_create(&f), GJ_OK);
    const char *geometry[] = {"x_min", "x_max", "y_min", "y_max", "nx", "ny"};
    const double values[] = {0.0, 8.0, 0.0, 8.0, 4.0, 4.0};
    for (int i = 0; i < 6; i++) assert_int_equal(gj_field_set(f, geometry[i], values[i]), GJ_OK);
    assert_int_equal(gj_field_set(f, "centre_x", 4.0), GJ_OK);
    assert_int_equal(gj_field_set(f, "target_top_y", 0.0), GJ_OK);
    gj_grains *g = field_grains();
    /* The first frame allocates the grid: refused, nothing counted. */
    size_t frames = 7;
    malloc_budget = 0;
    gj_assert_fails(gj_field_accumulate(f, g), GJ_ERR_NOMEM, gj_field_errmsg(f),
                    "out of memory allocating the grid of 4 x 4 cells");
    malloc_budget = -1;
    assert_int_equal(gj_field_frame_count(f, &frames), GJ_OK);
    assert_int_equal(frames, 0);
    /* Memory back: the same handle works, and from then on nothing
     * allocates: more frames, every reading, a reset on the same grid. */
    assert_int_equal(gj_field_accumulate(f, g), GJ_OK);
    malloc_budget = realloc_budget = 0;
    assert_int_equal(gj_field_accumulate(f, g), GJ_OK);
    double out[16], coord[4], h;
    assert_int_equal(gj_field_result(f, "vy", 16, out), GJ_OK);
    assert_true(out[15] == -0.4);
    assert_int_equal(gj_field_profile(f, "longitudinal", 4, coord, out, NULL), GJ_OK);
    assert_int_equal(gj_field_deadzone(f, "height", &h), GJ_OK);
    assert_int_equal(gj_field_deadzone(f, "slope", &h), GJ_OK);
    assert_int_equal(gj_field_reset(f), GJ_OK);
    assert_int_equal(gj_field_accumulate(f, g), GJ_OK);
    /* A new cell count needs a new grid: refused, the handle keeps its old
     * grid and stays usable. */
    assert_int_equal(gj_field_reset(f), GJ_OK);
    assert_int_equal(gj_field_set(f, "nx", 2.0), GJ_OK);
    gj_assert_fails(gj_field_accumulate(f, g), GJ_ERR_NOMEM, gj_field_errmsg(f), "2 x 4 cells");
    malloc_budget = realloc_budget = -1;
    assert_int_equal(gj_field_frame_count(f, &frames), GJ_OK);
    assert_int_equal(frames, 0);
    assert_int_equal(gj_field_accumulate(f, g), GJ_OK);
    assert_int_equal(gj_field_result(f, "samples", 8, out), GJ_OK);
    for (int k = 0; k < 8; k++) assert_true(out[k] == 2.0);
    gj_field_destroy(f);
    gj_grains_destroy(g);
}

static const struct CMUnitTest field_tests[] = {
    cmocka_unit_test(field_allocations_fail),
};

/* ---- analysis: corr and bhist ------------------------------------------- */

/* A 40 x 40 square grid of spacing 2 in a region with room for r_max = 10. */
static void corr_frame(double *x, double *y)
{
    for (int k = 0; k < 1600; k++) {
        x[k] = 2.0 * (k % 40);
        y[k] = 2.0 * (k / 40);
    }
}

static gj_corr *corr_handle(void)
{
    gj_corr *c = NULL;
    assert_int_equal(gj_corr_create(&c), GJ_OK);
    assert_int_equal(gj_corr_set(c, "r_max", 10.0), GJ_OK);
    assert_int_equal(gj_corr_set(c, "bins", 50.0), GJ_OK);
    assert_int_equal(gj_corr_set(c, "x_min", 0.0), GJ_OK);
    assert_int_equal(gj_corr_set(c, "x_max", 78.0), GJ_OK);
    assert_int_equal(gj_corr_set(c, "y_min", 0.0), GJ_OK);
    assert_int_equal(gj_corr_set(c, "y_max", 78.0), GJ_OK);
    return c;
}

/* Every allocation of a frame (histogram, point scratch, the three arrays
 * of the cell grid) can fail: NOMEM with a message and nothing added; with
 * memory back the handle gives a fresh handle's counts, and a second frame
 * of the same size allocates nothing. */
static void corr_allocations_fail(void **state)
{
    (void)state;
    gj_corr *c = (gj_corr *)&c;
    malloc_budget = 0;
    assert_int_equal(gj_corr_create(&c), GJ_ERR_NOMEM);
    malloc_budget = -1;
    assert_null(c);

    static double x[1600], y[1600], want[50], got[50];
    corr_frame(x, y);
    gj_corr *ref = corr_handle();
    assert_int_equal(gj_corr_accumulate_array(ref, 1600, x, y), GJ_OK);
    assert_int_equal(gj_corr_result(ref, "count", 50, want), GJ_OK);
    gj_corr_destroy(ref);

    c = corr_handle();
    size_t frames = 9;
    for (int budget = 0; budget < 2; budget++) {
        malloc_budget = budget;
        gj_assert_fails(gj_corr_accumulate_array(c, 1600, x, y), GJ_ERR_NOMEM, gj_corr_errmsg(c),
                        "out of memory");
        malloc_budget = -1;
        assert_int_equal(gj_corr_frame_count(c, &frames, NULL), GJ_OK);
        assert_int_equal(frames, 0);
    }
    /* The grid keeps what it grew before a failure (cells.h), so each retry
     * needs fewer reallocations; the first always fails. */
    gj_status st = GJ_ERR_NOMEM;
    for (int budget = 0; budget < 3 && st != GJ_OK; budget++) {
        realloc_budget = budget;
        st = gj_corr_accumulate_array(c, 1600, x, y);
        realloc_budget = -1;
        assert_int_equal(gj_corr_frame_count(c, &frames, NULL), GJ_OK);
        if (st == GJ_OK) break;
        assert_int_equal(st, GJ_ERR_NOMEM);
        assert_non_null(strstr(gj_corr_errmsg(c), "out of memory for the cell grid of 1600"));
        assert_int_equal(frames, 0);
    }
    if (st != GJ_OK) assert_int_equal(gj_corr_accumulate_array(c, 1600, x, y), GJ_OK);
    assert_int_equal(gj_corr_result(c, "count", 50, got), GJ_OK);
    assert_memory_equal(got, want, sizeof want);
    /* Steady state: results, peaks, fits and further frames allocate nothing. */
    malloc_budget = realloc_budget = 0;
    assert_int_equal(gj_corr_accumulate_array(c, 1600, x, y), GJ_OK);
    size_t np;
    assert_int_equal(gj_corr_peaks(c, 0, NULL, NULL, &np), GJ_OK);
    assert_int_equal(gj_corr_result(c, "g", 50, got), GJ_OK);
    malloc_budget = realloc_budget = -1;
    assert_int_equal(gj_corr_result(c, "count", 50, got), GJ_OK);
    for (int k = 0; k < 50; k++) assert_true(got[k] == 2.0 * want[k]);
    gj_corr_destroy(c);
}

static void bhist_allocations_fail(void **state)
{
    (void)state;
    gj_bhist *h = (gj_bhist *)&h;
    malloc_budget = 0;
    assert_int_equal(gj_bhist_create(&h), GJ_ERR_NOMEM);
    malloc_budget = -1;
    assert_null(h);
    assert_int_equal(gj_bhist_create(&h), GJ_OK);
    double b[3] = {0.1, 0.5, 0.9}, count[20];
    uint64_t total = 7;
    malloc_budget = 0;
    gj_assert_fails(gj_bhist_accumulate(h, 3, b), GJ_ERR_NOMEM, gj_bhist_errmsg(h),
                    "out of memory for 20 bins");
    malloc_budget = -1;
    assert_int_equal(gj_bhist_sample_count(h, &total), GJ_OK);
    assert_int_equal(total, 0);
    assert_int_equal(gj_bhist_accumulate(h, 3, b), GJ_OK);
    /* Counts, results and tests allocate nothing once the bins exist. */
    malloc_budget = realloc_budget = 0;
    assert_int_equal(gj_bhist_accumulate(h, 3, b), GJ_OK);
    assert_int_equal(gj_bhist_result(h, "count", 20, count), GJ_OK);
    malloc_budget = realloc_budget = -1;
    assert_true(count[2] == 2.0 && count[10] == 2.0 && count[18] == 2.0);
    gj_bhist_destroy(h);
}

static const struct CMUnitTest corr_tests[] = {
    cmocka_unit_test(corr_allocations_fail),
};
static const struct CMUnitTest bhist_tests[] = {
    cmocka_unit_test(bhist_allocations_fail),
};

static const struct CMUnitTest jet_tests[] = {cmocka_unit_test(jet_allocations_fail)};

/* ---- vtk --------------------------------------------------------------- */

/* The file's bytes into buf (no allocation); its length, or -1 if absent. */
static long read_small(const char *path, char *buf, size_t size)
{
    FILE *f = fopen(path, "rb");
    if (f == NULL) return -1;
    size_t n = fread(buf, 1, size - 1, f);
    fclose(f);
    buf[n] = '\0';
    return (long)n;
}

/* Creation fails cleanly; every write that cannot allocate fails with
 * NOMEM and a message, writes no file and changes nothing (the collection
 * keeps its path and entries); a snapshot allocates exactly one block (the
 * temporary name) and a field write two, in every encoding. */
static void vtk_allocations_fail(void **state)
{
    (void)state;
    gj_vtk *w = (gj_vtk *)&w;
    gj_pvd *p = (gj_pvd *)&p;
    malloc_budget = 0;
    assert_int_equal(gj_vtk_create(&w), GJ_ERR_NOMEM);
    malloc_budget = 0;
    assert_int_equal(gj_pvd_create(&p), GJ_ERR_NOMEM);
    malloc_budget = -1;
    assert_null(w);
    assert_null(p);
    assert_int_equal(gj_vtk_create(&w), GJ_OK);
    assert_int_equal(gj_pvd_create(&p), GJ_OK);
    const char *base = getenv("TMPDIR");
    char dir[512], vtp[600], vti[600], pvd[600], pvd2[600], text[4096];
    snprintf(dir, sizeof dir, "%s/gj-nomem-vtk-XXXXXX", base && *base ? base : "/tmp");
    assert_non_null(mkdtemp(dir));
    snprintf(vtp, sizeof vtp, "%s/g.vtp", dir);
    snprintf(vti, sizeof vti, "%s/f.vti", dir);
    snprintf(pvd, sizeof pvd, "%s/s.pvd", dir);
    snprintf(pvd2, sizeof pvd2, "%s/t.pvd", dir);
    gj_grains *g = field_grains();
    gj_field *f = NULL;
    assert_int_equal(gj_field_create(&f), GJ_OK);
    const char *geometry[] = {"x_min", "x_max", "nx", "y_min", "y_max", "ny"};
    const double values[] = {0.0, 8.0, 4.0, 0.0, 8.0, 4.0};
    for (int i = 0; i < 6; i++) assert_int_equal(gj_field_set(f, geometry[i], values[i]), GJ_OK);
    assert_int_equal(gj_field_accumulate(f, g), GJ_OK);

    /* every encoding: base64 encodes through the handle's own buffer, so it
     * allocates no more than binary */
    const char *encodings[] = {"binary", "ascii", "base64"};
    for (int e = 0; e < 3; e++) {
        assert_int_equal(gj_vtk_set_text(w, "encoding", encodings[e]), GJ_OK);
        malloc_budget = realloc_budget = 0;
        gj_assert_fails(gj_vtk_write_grains(w, g, vtp), GJ_ERR_NOMEM, gj_vtk_errmsg(w),
                        "out of memory for the temporary name");
        for (int budget = 0; budget < 2; budget++) {
            malloc_budget = budget;
            gj_assert_fails(gj_vtk_write_field(w, f, vti), GJ_ERR_NOMEM, gj_vtk_errmsg(w),
                            "out of memory");
        }
        malloc_budget = realloc_budget = -1;
        if (e == 0) {
            assert_int_equal(read_small(vtp, text, sizeof text), -1);
            assert_int_equal(read_small(vti, text, sizeof text), -1);
        }
        malloc_budget = 1;
        realloc_budget = 0;
        assert_int_equal(gj_vtk_write_grains(w, g, vtp), GJ_OK);
        malloc_budget = 2;
        assert_int_equal(gj_vtk_write_field(w, f, vti), GJ_OK);
        malloc_budget = realloc_budget = -1;
        assert_true(read_small(vtp, text, sizeof text) > 0);
        const char *tags[] = {"encoding=\"raw\"", "format=\"ascii\"", "format=\"binary\""};
        assert_true(read_small(vti, text, sizeof text) > 0);
        assert_non_null(strstr(text, tags[e])); /* the field of this encoding was written */
    }

    size_t n = 9;
    for (int budget = 0; budget < 2; budget++) { /* the path's copy, the temporary name */
        malloc_budget = budget;
        gj_assert_fails(gj_pvd_open(p, pvd), GJ_ERR_NOMEM, gj_pvd_errmsg(p), "out of memory");
        malloc_budget = -1;
        assert_int_equal(read_small(pvd, text, sizeof text), -1);
        gj_assert_fails(gj_pvd_add(p, 1.0, "g.vtp"), GJ_ERR_STATE, gj_pvd_errmsg(p), "no collection");
    }
    assert_int_equal(gj_pvd_open(p, pvd), GJ_OK);
    long empty = read_small(pvd, text, sizeof text);
    assert_true(empty > 0);
    realloc_budget = 0; /* the entries' first block */
    gj_assert_fails(gj_pvd_add(p, 1.0, "g.vtp"), GJ_ERR_NOMEM, gj_pvd_errmsg(p),
                    "out of memory growing the collection's entries");
    realloc_budget = -1;
    malloc_budget = 0; /* the temporary name */
    gj_assert_fails(gj_pvd_add(p, 1.0, "g.vtp"), GJ_ERR_NOMEM, gj_pvd_errmsg(p), "out of memory");
    malloc_budget = -1;
    assert_int_equal(gj_pvd_count(p, &n), GJ_OK);
    assert_int_equal(n, 0);
    assert_int_equal(read_small(pvd, text, sizeof text), empty);
    assert_int_equal(gj_pvd_add(p, 1.0, "g.vtp"), GJ_OK);
    malloc_budget = 1; /* room for more entries: only the temporary name */
    realloc_budget = 0;
    assert_int_equal(gj_pvd_add(p, 2.0, "g.vtp"), GJ_OK);
    /* A new collection that cannot be made leaves the old one open. */
    malloc_budget = 1;
    gj_assert_fails(gj_pvd_open(p, pvd2), GJ_ERR_NOMEM, gj_pvd_errmsg(p), "out of memory");
    malloc_budget = realloc_budget = -1;
    assert_int_equal(read_small(pvd2, text, sizeof text), -1);
    assert_int_equal(gj_pvd_add(p, 3.0, "g.vtp"), GJ_OK);
    assert_int_equal(gj_pvd_count(p, &n), GJ_OK);
    assert_int_equal(n, 3);
    assert_true(read_small(pvd, text, sizeof text) > empty);
    assert_non_null(strstr(text, "timestep=\"3\""));

    gj_pvd_destroy(p);
    gj_vtk_destroy(w);
    gj_field_destroy(f);
    gj_grains_destroy(g);
    assert_int_equal(unlink(vtp), 0);
    assert_int_equal(unlink(vti), 0);
    assert_int_equal(unlink(pvd), 0);
    assert_int_equal(rmdir(dir), 0);
}

static const struct CMUnitTest vtk_tests[] = {cmocka_unit_test(vtk_allocations_fail)};

/* ---- checkpoint --------------------------------------------------------- */

static unsigned char *slurp(const char *path, size_t *size)
{
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    assert_int_equal(fseek(f, 0, SEEK_END), 0);
    long n = ftell(f);
    assert_int_equal(fseek(f, 0, SEEK_SET), 0);
    unsigned char *b = malloc(n > 0 ? (size_t)n : 1);
    assert_non_null(b);
    assert_int_equal(fread(b, 1, (size_t)n, f), (size_t)n);
    fclose(f);
    *size = (size_t)n;
    return b;
}

static size_t entries_in(const char *dir)
{
    DIR *d = opendir(dir);
    assert_non_null(d);
    size_t n = 0;
    struct dirent *e;
    while ((e = readdir(d)) != NULL) n += e->d_name[0] != '.';
    closedir(d);
    return n;
}

/* What a checkpoint of the handles registered in ck holds now. */
static unsigned char *state_of(gj_checkpoint *ck, size_t *size)
{
    gj_ckw w;
    assert_int_equal(gj_checkpoint_build(ck, &w), GJ_OK);
    *size = w.len;
    return w.buf;
}

static void assert_bytes(const unsigned char *a, size_t na, const unsigned char *b, size_t nb)
{
    assert_int_equal(na, nb);
    assert_memory_equal(a, b, na);
}

/* Every allocation of a save and of a load fails in turn: GJ_ERR_NOMEM
 * with a message, the file on disc and the registered handles unchanged,
 * nothing leaked (LeakSanitizer in the sanitized run); then the call
 * succeeds. */
static void checkpoint_allocations_fail(void **state)
{
    (void)state;
    char dir[] = "/tmp/gj-nomem-ckpt-XXXXXX", path[64];
    assert_non_null(mkdtemp(dir));
    snprintf(path, sizeof path, "%s/ck.gjk", dir);
    scene sc;
    assert_int_equal(scene_create(&sc, SCENE_TINY, 1), GJ_OK);
    assert_int_equal(scene_start(&sc), GJ_OK);
    assert_int_equal(scene_run(&sc, 45), GJ_OK);
    gj_checkpoint *ck;
    assert_int_equal(gj_checkpoint_create(&ck), GJ_OK);
    assert_int_equal(scene_register(ck, &sc), GJ_OK);
    assert_int_equal(scene_put_step(ck, &sc), GJ_OK);
    assert_int_equal(gj_checkpoint_save(ck, path), GJ_OK);
    size_t n_old;
    unsigned char *old = slurp(path, &n_old);
    assert_int_equal(scene_run(&sc, 5), GJ_OK);
    assert_int_equal(scene_put_step(ck, &sc), GJ_OK);

    /* Saving: each malloc, then each realloc (the buffer's growth). */
    int faults = 0;
    int *budget[2] = {&malloc_budget, &realloc_budget};
    for (int which = 0; which < 2; which++) {
        for (int k = 0;; k++) {
            *budget[which] = k;
            gj_status st = gj_checkpoint_save(ck, path);
            *budget[which] = -1;
            if (st == GJ_OK) break;
            faults++;
            gj_assert_fails(st, GJ_ERR_NOMEM, gj_checkpoint_errmsg(ck), "out of memory");
            size_t n;
            unsigned char *now = slurp(path, &n);
            assert_bytes(old, n_old, now, n);
            free(now);
            assert_int_equal(entries_in(dir), 1); /* no temporary file left */
            assert_true(k < 100);
        }
        /* The save went through: the old file back for the next pass. */
        FILE *f = fopen(path, "wb");
        assert_non_null(f);
        assert_int_equal(fwrite(old, 1, n_old, f), n_old);
        fclose(f);
    }
    size_t n_new;
    unsigned char *newer = state_of(ck, &n_new);

    /* Loading into a blank scene: each malloc/calloc, then each realloc. */
    scene blank;
    assert_int_equal(scene_create(&blank, SCENE_TINY, 0), GJ_OK);
    gj_checkpoint *ck2;
    assert_int_equal(gj_checkpoint_create(&ck2), GJ_OK);
    assert_int_equal(scene_register(ck2, &blank), GJ_OK);
    size_t n_before;
    unsigned char *before = state_of(ck2, &n_before);
    for (int which = 0; which < 2; which++) {
        for (int k = 0;; k++) {
            *budget[which] = k;
            gj_status st = gj_checkpoint_load(ck2, path);
            *budget[which] = -1;
            if (st == GJ_OK) break;
            faults++;
            gj_assert_fails(st, GJ_ERR_NOMEM, gj_checkpoint_errmsg(ck2), "out of memory");
            size_t n;
            unsigned char *now = state_of(ck2, &n);
            assert_bytes(before, n_before, now, n);
            free(now);
            size_t us = 1;
            assert_int_equal(gj_checkpoint_user_size(ck2, &us), GJ_OK);
            assert_int_equal(us, 0);
            assert_true(k < 200);
        }
        /* Loaded: the state of the file (user bytes included). */
        size_t n;
        unsigned char *now = state_of(ck2, &n);
        assert_bytes(old, n_old, now, n);
        free(now);
        /* Reset to blank for the realloc pass: a fresh scene. */
        gj_checkpoint_destroy(ck2);
        scene_free(&blank);
        assert_int_equal(scene_create(&blank, SCENE_TINY, 0), GJ_OK);
        assert_int_equal(gj_checkpoint_create(&ck2), GJ_OK);
        assert_int_equal(scene_register(ck2, &blank), GJ_OK);
    }
    print_message("checkpoint: %d allocation failures injected into save and load\n", faults);
    free(before);
    free(newer);
    free(old);
    gj_checkpoint_destroy(ck2);
    gj_checkpoint_destroy(ck);
    scene_free(&blank);
    scene_free(&sc);
    unlink(path);
    rmdir(dir);
}

static const struct CMUnitTest checkpoint_tests[] = {cmocka_unit_test(checkpoint_allocations_fail)};

/* ---- impact --------------------------------------------------------------- */

/* The experiment: its creation, its start (the scene set up and the jet
 * filled), its results and files, and a load, each with each allocation
 * failing in turn: GJ_ERR_NOMEM with a message and nothing leaked; a start
 * that fails before it fills the jet leaves the experiment startable, one
 * that fails in the fill leaves it failed (GJ_ERR_STATE afterwards); a
 * failed write leaves no file. */
static void impact_allocations_fail(void **state)
{
    (void)state;
    int faults = 0;
    gj_impact *imp = NULL;
    for (int k = 0;; k++) {
        malloc_budget = k;
        gj_status st = gj_impact_create(&imp);
        malloc_budget = -1;
        if (st == GJ_OK) break;
        faults++;
        assert_int_equal(st, GJ_ERR_NOMEM);
        assert_null(imp);
        assert_true(k < 100);
    }
    gj_impact_destroy(imp);
    int *budget[2] = {&malloc_budget, &realloc_budget};
    for (int which = 0; which < 2; which++)
        for (int k = 0;; k++) {
            assert_int_equal(gj_impact_create(&imp), GJ_OK);
            assert_int_equal(gj_impact_set(imp, "dj", 8), GJ_OK);
            *budget[which] = k;
            gj_status st = gj_impact_start(imp);
            *budget[which] = -1;
            if (st == GJ_OK) {
                int done;
                assert_int_equal(gj_impact_advance(imp, 20, &done), GJ_OK);
                gj_impact_destroy(imp);
                break;
            }
            faults++;
            gj_assert_fails(st, GJ_ERR_NOMEM, gj_impact_errmsg(imp), "memory");
            st = gj_impact_start(imp); /* startable again, or failed for good */
            if (st != GJ_OK) gj_assert_fails(st, GJ_ERR_STATE, gj_impact_errmsg(imp), "failed");
            gj_impact_destroy(imp);
            assert_true(k < 2000);
        }
    /* results and files of a run under way */
    char dir[] = "/tmp/gj-nomem-impact-XXXXXX", path[64];
    assert_non_null(mkdtemp(dir));
    assert_int_equal(gj_impact_create(&imp), GJ_OK);
    assert_int_equal(gj_impact_set(imp, "dj", 8), GJ_OK);
    int done;
    assert_int_equal(gj_impact_advance(imp, 50, &done), GJ_OK);
    for (int k = 0;; k++) {
        size_t n;
        malloc_budget = k;
        gj_status st = gj_impact_results_json(imp, NULL, 0, &n);
        if (st == GJ_OK) st = gj_impact_write_results(imp, dir);
        malloc_budget = -1;
        if (st == GJ_OK) break;
        faults++;
        gj_assert_fails(st, GJ_ERR_NOMEM, gj_impact_errmsg(imp), "memory");
        assert_true(k < 200);
    }
    for (int k = 0;; k++) { /* the JSON's text grows by realloc */
        realloc_budget = k;
        gj_status st = gj_impact_write_results(imp, dir);
        realloc_budget = -1;
        if (st == GJ_OK) break;
        faults++;
        gj_assert_fails(st, GJ_ERR_NOMEM, gj_impact_errmsg(imp), "memory");
        assert_true(k < 200);
    }
    assert_int_equal(entries_in(dir), 3); /* results.json, cone_windows.csv, steady.csv */
    /* a checkpoint, loaded with each allocation failing */
    snprintf(path, sizeof path, "%s/ck.gjk", dir);
    gj_checkpoint *ck;
    assert_int_equal(gj_checkpoint_create(&ck), GJ_OK);
    assert_int_equal(gj_checkpoint_add_impact(ck, imp, NULL), GJ_OK);
    assert_int_equal(gj_checkpoint_save(ck, path), GJ_OK);
    gj_checkpoint_destroy(ck);
    gj_impact_destroy(imp);
    for (int k = 0;; k++) {
        assert_int_equal(gj_impact_create(&imp), GJ_OK);
        assert_int_equal(gj_checkpoint_create(&ck), GJ_OK);
        assert_int_equal(gj_checkpoint_add_impact(ck, imp, NULL), GJ_OK);
        malloc_budget = k;
        gj_status st = gj_checkpoint_load(ck, path);
        malloc_budget = -1;
        double steps = -1;
        assert_int_equal(gj_impact_result(imp, "steps", &steps), GJ_OK);
        gj_checkpoint_destroy(ck);
        gj_impact_destroy(imp);
        if (st == GJ_OK) {
            assert_true(steps == 50);
            break;
        }
        faults++;
        assert_int_equal(st, GJ_ERR_NOMEM);
        assert_true(steps == 0); /* unchanged */
        assert_true(k < 400);
    }
    print_message("impact: %d allocation failures injected\n", faults);
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    assert_int_equal(system(cmd), 0);
}

static const struct CMUnitTest impact_tests[] = {cmocka_unit_test(impact_allocations_fail)};

/* ---- step --------------------------------------------------------------- */

/* A closed box: grains bouncing off reflecting walls (whose reflections
 * change velocities before the step's allocations), with friction. */
static void walled_box(scene *sc)
{
    memset(sc, 0, sizeof *sc);
    sc->kind = -1;
    assert_int_equal(gj_grains_create(&sc->g), GJ_OK);
    assert_int_equal(gj_stepper_create(&sc->s), GJ_OK);
    assert_int_equal(gj_boundary_create(&sc->b), GJ_OK);
    const char *wall[4] = {"wall_xmin", "wall_xmax", "wall_ymin", "wall_ymax"};
    const double at[4] = {0.0, 24.0, 0.0, 24.0};
    for (int k = 0; k < 4; k++) assert_int_equal(gj_boundary_set(sc->b, wall[k], at[k]), GJ_OK);
    assert_int_equal(gj_stepper_attach(sc->s, NULL, sc->b), GJ_OK);
    assert_int_equal(gj_stepper_set(sc->s, "mu", 0.4), GJ_OK);
    assert_int_equal(gj_stepper_set(sc->s, "dt", 0.02), GJ_OK);
    enum { SIDE = 10 };
    double x[SIDE * SIDE], y[SIDE * SIDE], vx[SIDE * SIDE], vy[SIDE * SIDE], r[SIDE * SIDE];
    rng q = {5};
    for (int i = 0; i < SIDE * SIDE; i++) {
        x[i] = 1.2 + 2.16 * (i % SIDE);
        y[i] = 1.2 + 2.16 * (i / SIDE);
        vx[i] = between(&q, -2.0, 2.0);
        vy[i] = between(&q, -2.0, 2.0);
        r[i] = between(&q, 0.8, 1.05);
    }
    assert_int_equal(gj_grains_add(sc->g, SIDE * SIDE, x, y, vx, vy, NULL, r, NULL), GJ_OK);
}

static void step_scene(scene *sc, int kind)
{
    if (kind < 0) {
        walled_box(sc);
        return;
    }
    assert_int_equal(scene_create(sc, kind, 1), GJ_OK);
    assert_int_equal(scene_start(sc), GJ_OK);
}

static gj_checkpoint *step_state(scene *sc)
{
    gj_checkpoint *ck;
    assert_int_equal(gj_checkpoint_create(&ck), GJ_OK);
    assert_int_equal(gj_checkpoint_add_grains(ck, sc->g, NULL), GJ_OK);
    assert_int_equal(gj_checkpoint_add_stepper(ck, sc->s, NULL), GJ_OK);
    if (sc->j != NULL) assert_int_equal(gj_checkpoint_add_jet(ck, sc->j, NULL), GJ_OK);
    return ck;
}

/* Every step of a run, every allocation in it fails in turn (malloc and
 * realloc): the advance returns GJ_ERR_NOMEM with a message and leaves the
 * grains and the stepper (contact memory, diagnostics, counters) as they
 * were, bit for bit; the retry then gives the run that never failed. The
 * scenes cover the stick rule (it freezes grains), outflow deletion, a
 * displacement-bound dt, a periodic frictional gas and reflecting walls. */
static void step_allocations_fail(void **state)
{
    (void)state;
    const int kinds[4] = {SCENE_STICK, SCENE_SLIP, SCENE_GAS, -1};
    enum { STEPS = 60 };
    int faults = 0;
    for (int c = 0; c < 4; c++) {
        scene ref, sc;
        step_scene(&ref, kinds[c]);
        for (int k = 0; k < STEPS; k++) {
            assert_int_equal(gj_stepper_advance(ref.s, ref.g, 1), GJ_OK);
            if (kinds[c] >= 0) assert_int_equal(scene_after_advance(&ref), GJ_OK);
        }
        gj_checkpoint *ck_ref = step_state(&ref);
        size_t n_ref;
        unsigned char *want = state_of(ck_ref, &n_ref);

        step_scene(&sc, kinds[c]);
        gj_checkpoint *ck = step_state(&sc);
        int scene_faults = 0;
        for (int k = 0; k < STEPS; k++) {
            for (int budget = 0;; budget++) {
                size_t n_before;
                unsigned char *before = state_of(ck, &n_before);
                malloc_budget = realloc_budget = budget;
                gj_status st = gj_stepper_advance(sc.s, sc.g, 1);
                malloc_budget = realloc_budget = -1;
                if (st != GJ_OK) {
                    scene_faults++;
                    gj_assert_fails(st, GJ_ERR_NOMEM, gj_stepper_errmsg(sc.s), "out of memory");
                    size_t n_now;
                    unsigned char *now = state_of(ck, &n_now);
                    assert_bytes(before, n_before, now, n_now);
                    free(now);
                    assert_true(budget < 100);
                }
                free(before);
                if (st == GJ_OK) break;
            }
            if (kinds[c] >= 0) assert_int_equal(scene_after_advance(&sc), GJ_OK);
        }
        size_t n_got;
        unsigned char *got = state_of(ck, &n_got);
        assert_bytes(want, n_ref, got, n_got);
        /* Growth happens in the first steps and when the jet brings more
         * grains and contacts: every scene meets several failures. */
        assert_true(scene_faults >= 5);
        faults += scene_faults;
        free(got);
        free(want);
        gj_checkpoint_destroy(ck);
        gj_checkpoint_destroy(ck_ref);
        scene_free(&sc);
        scene_free(&ref);
    }
    print_message("step: %d allocation failures injected into steps of 4 scenes\n", faults);
}

/* What a failed step must leave as it was: the grains' count, and for
 * each its position, velocity, spin, radius, mass, inertia, id and flags. */
typedef struct {
    size_t n;
    double *fields; /* GJ_COLUMN_X .. GJ_COLUMN_I, n each */
    uint64_t *ids;
    uint32_t *flags;
} grains_copy;

static void grains_copy_take(gj_grains *g, grains_copy *c)
{
    assert_int_equal(gj_grains_count(g, &c->n), GJ_OK);
    const size_t n = c->n > 0 ? c->n : 1;
    c->fields = malloc(8 * n * sizeof *c->fields);
    c->ids = malloc(n * sizeof *c->ids);
    c->flags = malloc(n * sizeof *c->flags);
    assert_true(c->fields != NULL && c->ids != NULL && c->flags != NULL);
    grains_snapshot(g, c->fields, c->ids, c->flags, c->n);
}

static void grains_copy_free(grains_copy *c)
{
    free(c->fields);
    free(c->ids);
    free(c->flags);
}

/* The grains are those of `c`, bit for bit. */
static void grains_copy_check(gj_grains *g, const grains_copy *c)
{
    grains_copy now;
    grains_copy_take(g, &now);
    assert_int_equal(now.n, c->n);
    assert_memory_equal(now.fields, c->fields, 8 * c->n * sizeof *c->fields);
    assert_memory_equal(now.ids, c->ids, c->n * sizeof *c->ids);
    assert_memory_equal(now.flags, c->flags, c->n * sizeof *c->flags);
    grains_copy_free(&now);
}

/* What a step_failures_change_nothing() run fails in turn. */
enum { FAIL_ENGINE, FAIL_MALLOC, FAIL_REALLOC, FAIL_KINDS };

static void fail_after(int what, int budget)
{
    injected = 0;
    engine_budget = what == FAIL_ENGINE ? budget : -1;
    malloc_budget = what == FAIL_MALLOC ? budget : -1;
    realloc_budget = what == FAIL_REALLOC ? budget : -1;
}

/* One scene stepped `steps` times, the k-th fallible call of each step
 * failing in turn (k = 0, 1, ... until a step makes fewer): returns the
 * failures made. */
static int step_with_failures(scene *sc, int kind, int what, int steps)
{
    gj_checkpoint *ck = step_state(sc);
    int faults = 0;
    for (int k = 0; k < steps; k++) {
        for (int budget = 0;; budget++) {
            grains_copy before;
            grains_copy_take(sc->g, &before);
            size_t n_before;
            unsigned char *state_before = state_of(ck, &n_before);
            fail_after(what, budget);
            gj_status st = gj_stepper_advance(sc->s, sc->g, 1);
            const int made = injected;
            fail_after(-1, -1);
            if (made == 0) { /* the step made fewer fallible calls: done */
                assert_int_equal(st, GJ_OK);
                grains_copy_free(&before);
                free(state_before);
                break;
            }
            /* A failure in the step: never swallowed, nothing changed. */
            faults++;
            gj_assert_fails(st, GJ_ERR_NOMEM, gj_stepper_errmsg(sc->s), "out of memory");
            grains_copy_check(sc->g, &before);
            size_t n_now;
            unsigned char *state_now = state_of(ck, &n_now);
            assert_bytes(state_before, n_before, state_now, n_now);
            free(state_now);
            free(state_before);
            grains_copy_free(&before);
            assert_true(budget < 1000);
        }
        if (kind >= 0) assert_int_equal(scene_after_advance(sc), GJ_OK);
    }
    gj_checkpoint_destroy(ck);
    return faults;
}

/* Each fallible call of every step fails in turn, one at a time: the
 * engine calls the step makes after the drift (the pair list's stage and
 * filter, the active sets' reserve and build, the accelerated stage's
 * reserve), then each malloc (calloc, aligned_alloc) and then each realloc.
 * Every failure gives GJ_ERR_NOMEM with a message and leaves the grains
 * (count, positions, velocities, spins, ids, flags) and the stepper bit for
 * bit as before the step, and is never swallowed; after each the stepper
 * goes on, and the run ends where a run that never failed does. The first
 * steps of each scene grow every buffer from nothing, the jets' later ones
 * grow them for more grains and contacts. */
static void step_failures_change_nothing(void **state)
{
    (void)state;
    const int kinds[4] = {SCENE_STICK, SCENE_SLIP, SCENE_GAS, -1};
    enum { STEPS = 40 };
    int faults[FAIL_KINDS] = {0, 0, 0};
    for (int c = 0; c < 4; c++) {
        scene ref;
        step_scene(&ref, kinds[c]);
        for (int k = 0; k < STEPS; k++) {
            assert_int_equal(gj_stepper_advance(ref.s, ref.g, 1), GJ_OK);
            if (kinds[c] >= 0) assert_int_equal(scene_after_advance(&ref), GJ_OK);
        }
        gj_checkpoint *ck_ref = step_state(&ref);
        size_t n_ref;
        unsigned char *want = state_of(ck_ref, &n_ref);
        for (int what = 0; what < FAIL_KINDS; what++) {
            scene sc;
            step_scene(&sc, kinds[c]);
            const int made = step_with_failures(&sc, kinds[c], what, STEPS);
            /* Every step filters the pairs and reserves both active sets;
             * the first grows every buffer from nothing. */
            assert_true(what == FAIL_ENGINE ? made >= 3 * STEPS : made >= 1);
            faults[what] += made;
            gj_checkpoint *ck = step_state(&sc);
            size_t n_got;
            unsigned char *got = state_of(ck, &n_got);
            assert_bytes(want, n_ref, got, n_got);
            free(got);
            gj_checkpoint_destroy(ck);
            scene_free(&sc);
        }
        free(want);
        gj_checkpoint_destroy(ck_ref);
        scene_free(&ref);
    }
    print_message("step: %d engine-call, %d malloc and %d realloc failures injected one at a "
                  "time into %d steps of 4 scenes\n",
                  faults[FAIL_ENGINE], faults[FAIL_MALLOC], faults[FAIL_REALLOC], STEPS);
}

/* The engine's handles themselves: a failed create returns GJ_ERR_NOMEM
 * and leaves *out NULL. */
static void engine_create_fails(void **state)
{
    (void)state;
    gj_stepper *s = (gj_stepper *)&s;
    gj_boundary *b = (gj_boundary *)&b;
    gj_target *t = (gj_target *)&t;
    malloc_budget = 0;
    gj_status ss = gj_stepper_create(&s), sb = gj_boundary_create(&b), st = gj_target_create(&t);
    malloc_budget = -1;
    assert_int_equal(ss, GJ_ERR_NOMEM);
    assert_int_equal(sb, GJ_ERR_NOMEM);
    assert_int_equal(st, GJ_ERR_NOMEM);
    assert_null(s);
    assert_null(b);
    assert_null(t);
}

static const struct CMUnitTest step_tests[] = {cmocka_unit_test(engine_create_fails),
                                               cmocka_unit_test(step_allocations_fail),
                                               cmocka_unit_test(step_failures_change_nothing)};


GJ_TEST_MAIN(GJ_GROUP("cone", cone_tests), GJ_GROUP("theory", theory_tests),
             GJ_GROUP("grains", grains_tests), GJ_GROUP("cells", cells_tests),
             GJ_GROUP("field", field_tests), GJ_GROUP("corr", corr_tests),
             GJ_GROUP("bhist", bhist_tests), GJ_GROUP("jet", jet_tests),
             GJ_GROUP("vtk", vtk_tests),
             GJ_GROUP("checkpoint", checkpoint_tests), GJ_GROUP("impact", impact_tests), GJ_GROUP("step", step_tests))

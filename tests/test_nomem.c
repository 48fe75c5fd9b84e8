/* Allocation failure: the library's objects are linked statically with
 * -Wl,--wrap=malloc,--wrap=realloc (a .so would not see the wrap, see
 * TOOLCHAIN.md), so a test can make the k-th allocation fail. */
#include "gj_test.h"
#include <granjet/granjet.h>

void *__real_malloc(size_t size);
void *__real_realloc(void *p, size_t size);
void *__real_calloc(size_t n, size_t size);
void *__wrap_malloc(size_t size);
void *__wrap_realloc(void *p, size_t size);
void *__wrap_calloc(size_t n, size_t size);

/* Allocations still allowed before the next one fails; < 0: never fail.
 * malloc and calloc share one budget. */
static int malloc_budget = -1, realloc_budget = -1;

void *__wrap_calloc(size_t n, size_t size)
{
    if (malloc_budget == 0) return NULL;
    if (malloc_budget > 0) malloc_budget--;
    return __real_calloc(n, size);
}

void *__wrap_malloc(size_t size)
{
    if (malloc_budget == 0) return NULL;
    if (malloc_budget > 0) malloc_budget--;
    return __real_malloc(size);
}

void *__wrap_realloc(void *p, size_t size)
{
    if (realloc_budget == 0) return NULL;
    if (realloc_budget > 0) realloc_budget--;
    return __real_realloc(p, size);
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
    assert_int_equal(gj_cone_accumulate(h, 2, x, y, vx, vy, NULL), GJ_OK);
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
                    "out of memory growing window storage to 16 windows");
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

static const struct CMUnitTest cone_tests[] = {
    cmocka_unit_test(cone_create_fails),
    cmocka_unit_test(cone_window_growth_fails),
};

static const struct CMUnitTest theory_tests[] = {
    cmocka_unit_test(theory_allocations_fail),
};

GJ_TEST_MAIN(GJ_GROUP("cone", cone_tests), GJ_GROUP("theory", theory_tests))

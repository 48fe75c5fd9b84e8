/* Grain state through the public API (shared library): adding, ids,
 * removal, bulk access, freezing, spatial sort, kinetic diagnostics, bad
 * input. The layout-level checks (pointer stability, the invariant checker
 * under random operation sequences) are in test_engine_internal.c. */
#include "gj_test.h"
#include "gj_gas.h"
#include "gj_rng.h"
#include <stdlib.h>
#include <granjet/granjet.h>

static gj_grains *new_grains(void)
{
    gj_grains *g = NULL;
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    assert_non_null(g);
    return g;
}

static size_t count_of(gj_grains *g)
{
    size_t n = 12345;
    assert_int_equal(gj_grains_count(g, &n), GJ_OK);
    return n;
}

/* One quantity of every grain, in index order (caller frees). */
static double *field_of(gj_grains *g, int field)
{
    size_t n = count_of(g);
    double *a = malloc((n + 1) * sizeof *a);
    assert_non_null(a);
    assert_int_equal(gj_grains_get_column(g, field, n, a), GJ_OK);
    return a;
}

static double field_at(gj_grains *g, int field, size_t index)
{
    double *a = field_of(g, field);
    double v = a[index];
    free(a);
    return v;
}

/* Everything about one grain, read through the public API. */
typedef struct {
    double v[8]; /* by gj_grains_column */
    uint32_t flags;
} grain_rec;

static grain_rec grain_by_id(gj_grains *g, uint64_t id)
{
    grain_rec rec;
    size_t index = 0, n = count_of(g);
    assert_int_equal(gj_grains_index_of(g, id, &index), GJ_OK);
    assert_true(index < n);
    for (int f = GJ_COLUMN_X; f <= GJ_COLUMN_I; f++) rec.v[f] = field_at(g, f, index);
    uint32_t *flags = malloc((n + 1) * sizeof *flags);
    assert_non_null(flags);
    assert_int_equal(gj_grains_get_flags(g, n, flags), GJ_OK);
    rec.flags = flags[index];
    free(flags);
    return rec;
}

static void assert_same_grain(const grain_rec *a, const grain_rec *b)
{
    assert_memory_equal(a->v, b->v, sizeof a->v);
    assert_int_equal(a->flags, b->flags);
}

/* ---- Adding --------------------------------------------------------------- */

static void add_assigns_ids_and_defaults(void **state)
{
    (void)state;
    gj_grains *g = new_grains();
    size_t cap = 99;
    assert_int_equal(gj_grains_capacity(g, &cap), GJ_OK);
    assert_int_equal(cap, 0);
    assert_int_equal(count_of(g), 0);

    double x[] = {1, 2, 3}, y[] = {-1, -2, -3}, r[] = {0.8, 1.0, 1.2};
    uint64_t ids[3] = {7, 7, 7};
    assert_int_equal(gj_grains_add(g, 3, x, y, NULL, NULL, NULL, r, ids), GJ_OK);
    assert_int_equal(count_of(g), 3);
    for (uint64_t k = 0; k < 3; k++) {
        assert_int_equal(ids[k], k);
        uint64_t id = 99;
        size_t index = 99;
        assert_int_equal(gj_grains_id_at(g, (size_t)k, &id), GJ_OK);
        assert_int_equal(id, k);
        assert_int_equal(gj_grains_index_of(g, k, &index), GJ_OK);
        assert_int_equal(index, k);
        /* doc/method.md, "Layout": m = r^2, I = m r^2 / 2 by default; no velocity given:
         * at rest; flags clear. */
        grain_rec rec = grain_by_id(g, k);
        double rr = r[k];
        assert_true(rec.v[GJ_COLUMN_X] == x[k] && rec.v[GJ_COLUMN_Y] == y[k]);
        assert_true(rec.v[GJ_COLUMN_VX] == 0.0 && rec.v[GJ_COLUMN_VY] == 0.0);
        assert_true(rec.v[GJ_COLUMN_W] == 0.0);
        assert_true(rec.v[GJ_COLUMN_R] == rr);
        gj_assert_close(rec.v[GJ_COLUMN_M], rr * rr, 1e-15);
        gj_assert_close(rec.v[GJ_COLUMN_I], 0.5 * rr * rr * rr * rr, 1e-15);
        assert_int_equal(rec.flags, 0);
    }
    /* Velocities and spins given; ids_out may be NULL; ids continue. */
    double x2[] = {5}, y2[] = {6}, vx[] = {0.5}, vy[] = {-1.5}, w[] = {2.5}, r2[] = {1.1};
    assert_int_equal(gj_grains_add(g, 1, x2, y2, vx, vy, w, r2, NULL), GJ_OK);
    grain_rec rec = grain_by_id(g, 3);
    assert_true(rec.v[GJ_COLUMN_VX] == 0.5 && rec.v[GJ_COLUMN_VY] == -1.5);
    assert_true(rec.v[GJ_COLUMN_W] == 2.5);
    /* n = 0 adds nothing and consumes no id. */
    assert_int_equal(gj_grains_add(g, 0, x2, y2, NULL, NULL, NULL, r2, NULL), GJ_OK);
    assert_int_equal(count_of(g), 4);
    uint64_t id = 0;
    assert_int_equal(gj_grains_add(g, 1, x2, y2, NULL, NULL, NULL, r2, &id), GJ_OK);
    assert_int_equal(id, 4);
    assert_int_equal(gj_grains_capacity(g, &cap), GJ_OK);
    assert_true(cap >= 5);
    gj_grains_destroy(g);
}

static void parameters_apply_to_later_grains(void **state)
{
    (void)state;
    gj_grains *g = new_grains();
    double x[] = {0}, y[] = {0}, r[] = {2.0};
    assert_int_equal(gj_grains_add(g, 1, x, y, NULL, NULL, NULL, r, NULL), GJ_OK);
    assert_int_equal(gj_grains_set(g, "mass_per_r2", 3.0), GJ_OK);
    assert_int_equal(gj_grains_set(g, "inertia_factor", 0.25), GJ_OK);
    assert_int_equal(gj_grains_add(g, 1, x, y, NULL, NULL, NULL, r, NULL), GJ_OK);
    grain_rec old = grain_by_id(g, 0), young = grain_by_id(g, 1);
    assert_true(old.v[GJ_COLUMN_M] == 4.0 && old.v[GJ_COLUMN_I] == 8.0);     /* 1 r^2, r^2 / 2 */
    assert_true(young.v[GJ_COLUMN_M] == 12.0 && young.v[GJ_COLUMN_I] == 12.0); /* 3 r^2, m r^2 / 4 */
    /* Bounds: mass_per_r2 in (0, inf), inertia_factor in (0, 1]. */
    gj_assert_fails(gj_grains_set(g, "mass_per_r2", 0.0), GJ_ERR_INVALID, gj_grains_errmsg(g),
                    "mass_per_r2 must be in (0, inf)");
    gj_assert_fails(gj_grains_set(g, "inertia_factor", 1.5), GJ_ERR_INVALID, gj_grains_errmsg(g),
                    "inertia_factor must be in (0, 1]");
    assert_int_equal(gj_grains_set(g, "inertia_factor", 1.0), GJ_OK); /* a ring */
    double v = 0;
    assert_int_equal(gj_grains_get(g, "mass_per_r2", &v), GJ_OK);
    assert_true(v == 3.0);
    gj_grains_destroy(g);
}

static void add_is_all_or_nothing(void **state)
{
    (void)state;
    gj_grains *g = new_grains();
    double x[] = {0, 1, 2, 3}, y[] = {0, 0, 0, 0}, r[] = {1, 1, 1, 1};
    double vx[] = {0, 0, 0, 0}, vy[] = {0, 0, 0, 0}, w[] = {0, 0, 0, 0};
    assert_int_equal(gj_grains_add(g, 2, x, y, NULL, NULL, NULL, r, NULL), GJ_OK);
    uint64_t ids[4] = {42, 42, 42, 42};

    /* One bad entry at index 3 of each array in turn: refused, named. */
    struct {
        double *array, bad;
        const char *needle;
    } cases[] = {
        {x, NAN, "x[3] must be finite"},         {y, INFINITY, "y[3] must be finite, got inf"},
        {vx, -INFINITY, "vx[3] must be finite"}, {vy, NAN, "vy[3] must be finite"},
        {w, INFINITY, "w[3] must be finite"},    {r, 0.0, "r[3] must be finite and > 0, got 0"},
        {r, -1.0, "r[3] must be finite and > 0, got -1"},
        {r, INFINITY, "r[3] must be finite and > 0, got inf"},
        {r, 1e-170, "r[3] = 1e-170 gives mass 0"}, /* r^2 underflows */
        {r, 1e200, "r[3] = 1e+200 gives mass inf"}, /* r^2 overflows */
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        double keep = cases[c].array[3];
        cases[c].array[3] = cases[c].bad;
        gj_assert_fails(gj_grains_add(g, 4, x, y, vx, vy, w, r, ids), GJ_ERR_INVALID,
                        gj_grains_errmsg(g), cases[c].needle);
        cases[c].array[3] = keep;
        assert_int_equal(count_of(g), 2);
        for (int k = 0; k < 4; k++) assert_int_equal(ids[k], 42);
    }
    /* A radius whose mass is fine but whose inertia underflows:
     * m = 1e-150^2 * 1e100... use mass_per_r2 so m is normal, I is not. */
    assert_int_equal(gj_grains_set(g, "mass_per_r2", 1e300), GJ_OK);
    r[3] = 1e-155; /* m = 1e-10, I = 0.5e-320: subnormal, 1 / I overflows */
    gj_assert_fails(gj_grains_add(g, 4, x, y, vx, vy, w, r, ids), GJ_ERR_INVALID,
                    gj_grains_errmsg(g), "finite inverses");
    r[3] = 1;
    assert_int_equal(gj_grains_set(g, "mass_per_r2", 1.0), GJ_OK);
    /* No id was consumed by the failures. */
    assert_int_equal(gj_grains_add(g, 4, x, y, vx, vy, w, r, ids), GJ_OK);
    for (uint64_t k = 0; k < 4; k++) assert_int_equal(ids[k], 2 + k);
    gj_grains_destroy(g);
}

/* ---- Removing ----------------------------------------------------------------- */

/* n grains at x = id, y = 10 id, r = 1 + id / 100. */
static gj_grains *numbered(size_t n)
{
    gj_grains *g = new_grains();
    for (size_t k = 0; k < n; k++) {
        double x = (double)k, y = 10.0 * (double)k, r = 1.0 + (double)k / 100.0, vx = -(double)k;
        assert_int_equal(gj_grains_add(g, 1, &x, &y, &vx, NULL, NULL, &r, NULL), GJ_OK);
    }
    return g;
}

static void remove_moves_the_last_grain(void **state)
{
    (void)state;
    gj_grains *g = numbered(5);
    assert_int_equal(gj_grains_remove(g, 1), GJ_OK);
    assert_int_equal(count_of(g), 4);
    size_t index = 99;
    /* id 4 (the last) took index 1; 0, 2, 3 did not move. */
    assert_int_equal(gj_grains_index_of(g, 4, &index), GJ_OK);
    assert_int_equal(index, 1);
    for (uint64_t id = 0; id < 4; id += (id == 0 ? 2 : 1)) {
        assert_int_equal(gj_grains_index_of(g, id, &index), GJ_OK);
        assert_int_equal(index, id);
    }
    assert_true(field_at(g, GJ_COLUMN_X, 1) == 4.0);
    assert_true(field_at(g, GJ_COLUMN_VX, 1) == -4.0);
    gj_assert_fails(gj_grains_index_of(g, 1, &index), GJ_ERR_INVALID, gj_grains_errmsg(g),
                    "no grain has id 1");
    gj_assert_fails(gj_grains_remove(g, 1), GJ_ERR_INVALID, gj_grains_errmsg(g), "id 1");
    gj_assert_fails(gj_grains_remove(g, 77), GJ_ERR_INVALID, gj_grains_errmsg(g), "id 77");
    assert_int_equal(count_of(g), 4);
    /* Removing the grain at the last index moves nobody. */
    assert_int_equal(gj_grains_remove(g, 3), GJ_OK);
    uint64_t ids[3];
    assert_int_equal(gj_grains_get_ids(g, 3, ids), GJ_OK);
    assert_int_equal(ids[0], 0);
    assert_int_equal(ids[1], 4);
    assert_int_equal(ids[2], 2);
    /* Down to empty and back: ids are never reused. */
    for (uint64_t id = 0; id < 5; id++) (void)gj_grains_remove(g, id);
    assert_int_equal(count_of(g), 0);
    double x = 0, y = 0, r = 1;
    uint64_t fresh = 0;
    assert_int_equal(gj_grains_add(g, 1, &x, &y, NULL, NULL, NULL, &r, &fresh), GJ_OK);
    assert_int_equal(fresh, 5);
    gj_grains_destroy(g);
}

static void remove_many_checks_all_first(void **state)
{
    (void)state;
    gj_grains *g = numbered(6);
    const uint64_t unknown[] = {0, 2, 9}, twice[] = {3, 1, 3}, too_many[7] = {0};
    gj_assert_fails(gj_grains_remove_many(g, 3, unknown), GJ_ERR_INVALID, gj_grains_errmsg(g),
                    "ids[2]: no grain has id 9");
    gj_assert_fails(gj_grains_remove_many(g, 3, twice), GJ_ERR_INVALID, gj_grains_errmsg(g),
                    "ids[2]: id 3 is listed twice");
    gj_assert_fails(gj_grains_remove_many(g, 7, too_many), GJ_ERR_SIZE, gj_grains_errmsg(g),
                    "only 6");
    gj_assert_fails(gj_grains_remove_many(g, 1, NULL), GJ_ERR_NULL, gj_grains_errmsg(g), "ids");
    assert_int_equal(count_of(g), 6);
    uint64_t ids[6];
    assert_int_equal(gj_grains_get_ids(g, 6, ids), GJ_OK);
    for (uint64_t k = 0; k < 6; k++) assert_int_equal(ids[k], k);
    /* The same ids without the repeat now go (the failed checks left no
     * trace), in list order: remove 3 (5 -> index 3), then 1 (4 -> index 1). */
    const uint64_t ok[] = {3, 1};
    assert_int_equal(gj_grains_remove_many(g, 2, ok), GJ_OK);
    assert_int_equal(count_of(g), 4);
    assert_int_equal(gj_grains_get_ids(g, 4, ids), GJ_OK);
    const uint64_t expect[] = {0, 4, 2, 5};
    for (int k = 0; k < 4; k++) assert_int_equal(ids[k], expect[k]);
    for (int k = 0; k < 4; k++) assert_true(field_at(g, GJ_COLUMN_X, (size_t)k) == (double)expect[k]);
    assert_int_equal(gj_grains_remove_many(g, 0, ok), GJ_OK);
    /* Everything at once. */
    assert_int_equal(gj_grains_remove_many(g, 4, expect), GJ_OK);
    assert_int_equal(count_of(g), 0);
    gj_grains_destroy(g);
}

static void clear_keeps_capacity_and_ids(void **state)
{
    (void)state;
    gj_grains *g = numbered(20);
    size_t cap = 0, cap2 = 0;
    assert_int_equal(gj_grains_capacity(g, &cap), GJ_OK);
    assert_int_equal(gj_grains_freeze(g, 3), GJ_OK);
    assert_int_equal(gj_grains_clear(g), GJ_OK);
    assert_int_equal(count_of(g), 0);
    assert_int_equal(gj_grains_capacity(g, &cap2), GJ_OK);
    assert_int_equal(cap2, cap);
    size_t index;
    gj_assert_fails(gj_grains_index_of(g, 3, &index), GJ_ERR_INVALID, gj_grains_errmsg(g), "id 3");
    double x = 0, y = 0, r = 1;
    uint64_t id = 0;
    assert_int_equal(gj_grains_add(g, 1, &x, &y, NULL, NULL, NULL, &r, &id), GJ_OK);
    assert_int_equal(id, 20);
    assert_int_equal(gj_grains_index_of(g, 20, &index), GJ_OK);
    assert_int_equal(index, 0);
    uint32_t flags = 9;
    assert_int_equal(gj_grains_get_flags(g, 1, &flags), GJ_OK);
    assert_int_equal(flags, 0);
    gj_grains_destroy(g);
}

static void reserve_and_growth(void **state)
{
    (void)state;
    gj_grains *g = new_grains();
    size_t cap = 0;
    assert_int_equal(gj_grains_reserve(g, 1000), GJ_OK);
    assert_int_equal(gj_grains_capacity(g, &cap), GJ_OK);
    assert_int_equal(cap, 1000);
    assert_int_equal(gj_grains_reserve(g, 10), GJ_OK); /* never shrinks */
    assert_int_equal(gj_grains_capacity(g, &cap), GJ_OK);
    assert_int_equal(cap, 1000);
    /* Adding one at a time past the capacity at least doubles it. */
    double x = 0, y = 0, r = 1;
    for (int k = 0; k < 1001; k++)
        assert_int_equal(gj_grains_add(g, 1, &x, &y, NULL, NULL, NULL, &r, NULL), GJ_OK);
    assert_int_equal(gj_grains_capacity(g, &cap), GJ_OK);
    assert_int_equal(cap, 2000);
    /* Impossible capacities are refused before any allocation. */
    gj_assert_fails(gj_grains_reserve(g, SIZE_MAX), GJ_ERR_SIZE, gj_grains_errmsg(g),
                    "exceeds the largest supported");
    gj_assert_fails(gj_grains_reserve(g, SIZE_MAX / 1024 + 1), GJ_ERR_SIZE, gj_grains_errmsg(g),
                    "capacity");
    /* An n whose bytes overflow, or past the largest capacity: refused
     * without reading the arrays (which hold one value here). */
    gj_assert_fails(gj_grains_add(g, SIZE_MAX, &x, &y, NULL, NULL, NULL, &r, NULL), GJ_ERR_SIZE,
                    gj_grains_errmsg(g), "overflow");
    gj_assert_fails(gj_grains_add(g, SIZE_MAX / 1024, &x, &y, NULL, NULL, NULL, &r, NULL),
                    GJ_ERR_SIZE, gj_grains_errmsg(g), "largest supported capacity");
    assert_int_equal(count_of(g), 1001);
    assert_int_equal(gj_grains_capacity(g, &cap), GJ_OK);
    assert_int_equal(cap, 2000);
    gj_grains_destroy(g);
}

/* ---- Bulk access -------------------------------------------------------------- */

static void bulk_round_trips(void **state)
{
    (void)state;
    rng R = {11};
    gj_grains *g = numbered(50);
    const size_t n = 50;
    double in[51], out[51];
    for (int f = GJ_COLUMN_X; f <= GJ_COLUMN_I; f++) {
        for (size_t i = 0; i < n; i++) in[i] = f >= GJ_COLUMN_R ? between(&R, 0.5, 2) : between(&R, -9, 9);
        assert_int_equal(gj_grains_set_column(g, f, n, in), GJ_OK);
        out[n] = 12345.0; /* room for more than count: only count written */
        assert_int_equal(gj_grains_get_column(g, f, n + 1, out), GJ_OK);
        assert_memory_equal(in, out, n * sizeof *in);
        assert_true(out[n] == 12345.0);
    }
    /* Ids and flags. */
    uint64_t ids[51];
    ids[50] = 777;
    assert_int_equal(gj_grains_get_ids(g, 51, ids), GJ_OK);
    for (uint64_t k = 0; k < 50; k++) assert_int_equal(ids[k], k);
    assert_int_equal(ids[50], 777);
    uint32_t flags[50], back[50];
    for (size_t i = 0; i < n; i++) flags[i] = (i % 3 == 0) ? GJ_GRAIN_FROZEN : 0;
    assert_int_equal(gj_grains_set_flags(g, n, flags), GJ_OK);
    assert_int_equal(gj_grains_get_flags(g, n, back), GJ_OK);
    assert_memory_equal(flags, back, sizeof flags);
    gj_grains_destroy(g);
}

static void set_radius_recomputes_mass(void **state)
{
    (void)state;
    gj_grains *g = numbered(3);
    double m[] = {5, 6, 7}, I[] = {0.1, 0.2, 0.3}, r[] = {2, 3, 0.5};
    /* M and I alone: only themselves change. */
    assert_int_equal(gj_grains_set_column(g, GJ_COLUMN_M, 3, m), GJ_OK);
    double r_before = field_at(g, GJ_COLUMN_R, 1), I_before = field_at(g, GJ_COLUMN_I, 1);
    assert_true(field_at(g, GJ_COLUMN_M, 1) == 6.0);
    assert_true(field_at(g, GJ_COLUMN_I, 1) == I_before && field_at(g, GJ_COLUMN_R, 1) == r_before);
    assert_int_equal(gj_grains_set_column(g, GJ_COLUMN_I, 3, I), GJ_OK);
    assert_true(field_at(g, GJ_COLUMN_I, 2) == 0.3 && field_at(g, GJ_COLUMN_M, 2) == 7.0);
    /* R: as if added anew under the current parameters. */
    assert_int_equal(gj_grains_set(g, "mass_per_r2", 2.0), GJ_OK);
    assert_int_equal(gj_grains_set_column(g, GJ_COLUMN_R, 3, r), GJ_OK);
    for (size_t i = 0; i < 3; i++) {
        assert_true(field_at(g, GJ_COLUMN_R, i) == r[i]);
        assert_true(field_at(g, GJ_COLUMN_M, i) == 2.0 * r[i] * r[i]);
        assert_true(field_at(g, GJ_COLUMN_I, i) == 0.5 * (2.0 * r[i] * r[i]) * r[i] * r[i]);
    }
    /* The new mass is the one the diagnostics use. */
    double v[] = {1, 1, 1}, et, er;
    assert_int_equal(gj_grains_set_column(g, GJ_COLUMN_VX, 3, v), GJ_OK);
    assert_int_equal(gj_grains_kinetic_energy(g, &et, &er), GJ_OK);
    gj_assert_close(et, 0.5 * (8.0 + 18.0 + 0.5), 1e-15);
    gj_grains_destroy(g);
}

static void bulk_bad_input_changes_nothing(void **state)
{
    (void)state;
    gj_grains *g = numbered(4);
    double good[4] = {1, 2, 3, 4}, out[4];
    double *x0 = field_of(g, GJ_COLUMN_X);
    gj_assert_fails(gj_grains_set_column(g, GJ_COLUMN_X, 3, good), GJ_ERR_SIZE, gj_grains_errmsg(g),
                    "n = 3 must equal the grain count 4");
    gj_assert_fails(gj_grains_set_column(g, GJ_COLUMN_X, 5, good), GJ_ERR_SIZE, gj_grains_errmsg(g),
                    "n = 5");
    gj_assert_fails(gj_grains_get_column(g, GJ_COLUMN_X, 3, out), GJ_ERR_SIZE, gj_grains_errmsg(g),
                    "n = 3 is less than the grain count 4");
    gj_assert_fails(gj_grains_get_column(g, 8, 4, out), GJ_ERR_INVALID, gj_grains_errmsg(g),
                    "column 8");
    gj_assert_fails(gj_grains_set_column(g, -1, 4, good), GJ_ERR_INVALID, gj_grains_errmsg(g),
                    "column -1");
    gj_assert_fails(gj_grains_get_column(g, GJ_COLUMN_X, 4, NULL), GJ_ERR_NULL, gj_grains_errmsg(g),
                    "out");
    gj_assert_fails(gj_grains_set_column(g, GJ_COLUMN_X, 4, NULL), GJ_ERR_NULL, gj_grains_errmsg(g),
                    "in");
    /* A bad last entry: nothing written (checked before writing). */
    const struct {
        int field;
        double bad;
        const char *needle;
    } cases[] = {
        {GJ_COLUMN_X, NAN, "x[3] must be finite"},
        {GJ_COLUMN_W, INFINITY, "w[3] must be finite, got inf"},
        {GJ_COLUMN_R, 0.0, "r[3] must be finite and > 0, got 0"},
        {GJ_COLUMN_R, 1e200, "r[3] = 1e+200 gives mass inf"},
        {GJ_COLUMN_M, -2.0, "m[3] must be finite and > 0 with a finite inverse, got -2"},
        {GJ_COLUMN_M, 1e-320, "m[3] must be finite and > 0 with a finite inverse, got 1e-320"},
        {GJ_COLUMN_I, 0.0, "I[3] must be finite and > 0"},
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        double *before = field_of(g, cases[c].field);
        double in[4] = {1.5, 1.5, 1.5, cases[c].bad};
        gj_assert_fails(gj_grains_set_column(g, cases[c].field, 4, in), GJ_ERR_INVALID,
                        gj_grains_errmsg(g), cases[c].needle);
        double *after = field_of(g, cases[c].field);
        assert_memory_equal(before, after, 4 * sizeof *before);
        free(before);
        free(after);
    }
    double *x1 = field_of(g, GJ_COLUMN_X);
    assert_memory_equal(x0, x1, 4 * sizeof *x0);
    free(x0);
    free(x1);
    /* Flags: reserved bits refused, nothing frozen. */
    uint32_t flags[4] = {GJ_GRAIN_FROZEN, 0, 0, 0x80000000u}, back[4];
    gj_assert_fails(gj_grains_set_flags(g, 4, flags), GJ_ERR_INVALID, gj_grains_errmsg(g),
                    "flags[3] = 0x80000000 sets reserved bits");
    assert_int_equal(gj_grains_get_flags(g, 4, back), GJ_OK);
    for (int i = 0; i < 4; i++) assert_int_equal(back[i], 0);
    gj_assert_fails(gj_grains_set_flags(g, 2, flags), GJ_ERR_SIZE, gj_grains_errmsg(g), "n = 2");
    gj_assert_fails(gj_grains_get_flags(g, 3, back), GJ_ERR_SIZE, gj_grains_errmsg(g), "n = 3");
    uint64_t ids[4];
    gj_assert_fails(gj_grains_get_ids(g, 3, ids), GJ_ERR_SIZE, gj_grains_errmsg(g), "n = 3");
    gj_assert_fails(gj_grains_get_ids(g, 4, NULL), GJ_ERR_NULL, gj_grains_errmsg(g), "out");
    uint64_t id;
    gj_assert_fails(gj_grains_id_at(g, 4, &id), GJ_ERR_RANGE, gj_grains_errmsg(g),
                    "index 4 is past the last grain (4 grains)");
    gj_grains_destroy(g);
}

/* ---- Freezing -------------------------------------------------------------------- */

static void freezing_semantics(void **state)
{
    (void)state;
    gj_grains *g = new_grains();
    double x[] = {1, 2}, y[] = {0, 3}, vx[] = {1, 2}, vy[] = {-1, 0.5}, w[] = {3, -2}, r[] = {1, 2};
    assert_int_equal(gj_grains_add(g, 2, x, y, vx, vy, w, r, NULL), GJ_OK);
    assert_int_equal(gj_grains_freeze(g, 1), GJ_OK);
    grain_rec f = grain_by_id(g, 1);
    assert_int_equal(f.flags, GJ_GRAIN_FROZEN);
    /* At rest, but keeps its own mass and inertia (and position, radius). */
    assert_true(f.v[GJ_COLUMN_VX] == 0.0 && f.v[GJ_COLUMN_VY] == 0.0 && f.v[GJ_COLUMN_W] == 0.0);
    assert_true(f.v[GJ_COLUMN_M] == 4.0 && f.v[GJ_COLUMN_I] == 8.0);
    assert_true(f.v[GJ_COLUMN_X] == 2.0 && f.v[GJ_COLUMN_Y] == 3.0 && f.v[GJ_COLUMN_R] == 2.0);
    assert_int_equal(gj_grains_freeze(g, 1), GJ_OK); /* idempotent */
    /* Left out of the diagnostics: only grain 0 counts. */
    double et, er, px, py, L;
    assert_int_equal(gj_grains_kinetic_energy(g, &et, &er), GJ_OK);
    assert_true(et == 0.5 * 1.0 * (1.0 + 1.0) && er == 0.5 * 0.5 * 9.0);
    assert_int_equal(gj_grains_momentum(g, &px, &py, &L), GJ_OK);
    assert_true(px == 1.0 && py == -1.0);
    gj_assert_close(L, 1.0 * (1.0 * -1.0 - 0.0 * 1.0) + 0.5 * 3.0, 1e-15);
    /* A frozen grain takes only zero velocities or spins. */
    double v[] = {5, 0};
    gj_assert_fails(gj_grains_set_column(g, GJ_COLUMN_VX, 2, (double[]){5, 1}), GJ_ERR_STATE,
                    gj_grains_errmsg(g), "vx[1] = 1: grain 1 (id 1) is frozen");
    gj_assert_fails(gj_grains_set_column(g, GJ_COLUMN_W, 2, (double[]){0, -0.5}), GJ_ERR_STATE,
                    gj_grains_errmsg(g), "frozen");
    assert_true(field_at(g, GJ_COLUMN_VX, 0) == 1.0); /* unchanged by the failure */
    assert_int_equal(gj_grains_set_column(g, GJ_COLUMN_VX, 2, v), GJ_OK);
    assert_true(field_at(g, GJ_COLUMN_VX, 0) == 5.0);
    /* R, M and I of a frozen grain: accepted, and what it gets back. */
    assert_int_equal(gj_grains_set_column(g, GJ_COLUMN_M, 2, (double[]){1, 10}), GJ_OK);
    assert_int_equal(gj_grains_set_column(g, GJ_COLUMN_I, 2, (double[]){0.5, 20}), GJ_OK);
    assert_int_equal(gj_grains_unfreeze(g, 1), GJ_OK);
    assert_int_equal(gj_grains_unfreeze(g, 1), GJ_OK); /* idempotent */
    f = grain_by_id(g, 1);
    assert_int_equal(f.flags, 0);
    assert_true(f.v[GJ_COLUMN_M] == 10.0 && f.v[GJ_COLUMN_I] == 20.0);
    assert_true(f.v[GJ_COLUMN_VX] == 0.0 && f.v[GJ_COLUMN_W] == 0.0); /* still at rest */
    /* Moving again, it counts again, with the restored mass. */
    assert_int_equal(gj_grains_set_column(g, GJ_COLUMN_VY, 2, (double[]){0, 1}), GJ_OK);
    assert_int_equal(gj_grains_momentum(g, &px, &py, &L), GJ_OK);
    assert_true(py == 10.0);
    /* Bulk flags freeze and unfreeze the same way. */
    uint32_t fl[] = {GJ_GRAIN_FROZEN, GJ_GRAIN_FROZEN};
    assert_int_equal(gj_grains_set_flags(g, 2, fl), GJ_OK);
    assert_int_equal(gj_grains_kinetic_energy(g, &et, &er), GJ_OK);
    assert_true(et == 0.0 && er == 0.0);
    assert_true(field_at(g, GJ_COLUMN_VY, 1) == 0.0);
    fl[0] = 0;
    assert_int_equal(gj_grains_set_flags(g, 2, fl), GJ_OK);
    assert_true(grain_by_id(g, 0).flags == 0 && grain_by_id(g, 1).flags == GJ_GRAIN_FROZEN);
    gj_assert_fails(gj_grains_freeze(g, 2), GJ_ERR_INVALID, gj_grains_errmsg(g), "id 2");
    gj_assert_fails(gj_grains_unfreeze(g, 99), GJ_ERR_INVALID, gj_grains_errmsg(g), "id 99");
    /* Removing a frozen grain, then the other: fine. */
    assert_int_equal(gj_grains_remove(g, 1), GJ_OK);
    assert_int_equal(gj_grains_remove(g, 0), GJ_OK);
    gj_grains_destroy(g);
}

/* ---- Spatial sort --------------------------------------------------------------- */

static uint64_t spread(uint64_t v)
{
    uint64_t out = 0;
    for (int b = 0; b < 32; b++) out |= ((v >> b) & 1u) << (2 * b);
    return out;
}

/* Morton key of each grain's cell, counted from the lowest cell (the test's
 * own bit-by-bit version of the documented order). */
static void morton_keys(gj_grains *g, double cell, uint64_t *keys)
{
    size_t n = count_of(g);
    double *x = field_of(g, GJ_COLUMN_X), *y = field_of(g, GJ_COLUMN_Y);
    double lx = INFINITY, ly = INFINITY;
    for (size_t i = 0; i < n; i++) {
        lx = fmin(lx, floor(x[i] / cell));
        ly = fmin(ly, floor(y[i] / cell));
    }
    for (size_t i = 0; i < n; i++) {
        uint64_t cx = (uint64_t)(floor(x[i] / cell) - lx), cy = (uint64_t)(floor(y[i] / cell) - ly);
        keys[i] = spread(cx) | (spread(cy) << 1);
    }
    free(x);
    free(y);
}

/* A square lattice of side k (spacing 2, jittered by 0.2), added in a
 * shuffled order, with every quantity distinct so that identity can be
 * checked. */
static gj_grains *shuffled_lattice(size_t k, rng *R)
{
    const gj_gas_options o = {.n = k * k, .cols = k, .spacing = 2.0, .centred = 1, .jitter = 0.2,
                              .r_min = 0.8, .r_max = 1.0, .velocities = GJ_GAS_UNIFORM,
                              .speed = 1.0, .spin = 1.0};
    gj_gas gas;
    assert_int_equal(gj_gas_fill(&gas, &o, R), GJ_OK);
    double *f[6] = {gas.x, gas.y, gas.vx, gas.vy, gas.w, gas.r};
    for (size_t i = gas.n - 1; i > 0; i--) {
        size_t j = below(R, i + 1);
        for (int c = 0; c < 6; c++) {
            double t = f[c][i];
            f[c][i] = f[c][j];
            f[c][j] = t;
        }
    }
    gj_grains *g = new_grains();
    assert_int_equal(gj_gas_add(&gas, &o, g), GJ_OK);
    gj_gas_free(&gas);
    return g;
}

/* Mean |index difference| over pairs of lattice neighbours (centres closer
 * than 1.5 lattice spacings along x or y). */
static double neighbour_index_gap(gj_grains *g)
{
    size_t n = count_of(g), pairs = 0;
    double *x = field_of(g, GJ_COLUMN_X), *y = field_of(g, GJ_COLUMN_Y), sum = 0;
    for (size_t i = 0; i < n; i++)
        for (size_t j = i + 1; j < n; j++) {
            double dx = x[i] - x[j], dy = y[i] - y[j];
            if (dx * dx + dy * dy < 2.8 * 2.8 && (fabs(dx) < 0.5 || fabs(dy) < 0.5)) {
                sum += (double)(j - i);
                pairs++;
            }
        }
    free(x);
    free(y);
    assert_true(pairs > n); /* about 2 per grain */
    return sum / (double)pairs;
}

static void sort_keeps_identity(void **state)
{
    (void)state;
    rng R = {5};
    const size_t k = 40, n = k * k;
    gj_grains *g = shuffled_lattice(k, &R);
    /* Some grains removed (ids no longer consecutive) and some frozen. */
    for (uint64_t id = 0; id < n; id += 7) assert_int_equal(gj_grains_remove(g, id), GJ_OK);
    for (uint64_t id = 3; id < n; id += 11)
        if (id % 7 != 0) assert_int_equal(gj_grains_freeze(g, id), GJ_OK);
    size_t m = count_of(g);
    uint64_t *ids = malloc(m * sizeof *ids);
    grain_rec *before = malloc(m * sizeof *before);
    assert_true(ids && before);
    assert_int_equal(gj_grains_get_ids(g, m, ids), GJ_OK);
    for (size_t i = 0; i < m; i++) before[i] = grain_by_id(g, ids[i]);
    double e0[2], p0[3], e1[2], p1[3];
    assert_int_equal(gj_grains_kinetic_energy(g, &e0[0], &e0[1]), GJ_OK);
    assert_int_equal(gj_grains_momentum(g, &p0[0], &p0[1], &p0[2]), GJ_OK);
    double gap_before = neighbour_index_gap(g);

    assert_int_equal(gj_grains_sort_spatial(g, 2.0), GJ_OK);
    assert_int_equal(count_of(g), m);
    /* Every id still names the same grain, in every quantity. */
    for (size_t i = 0; i < m; i++) {
        grain_rec after = grain_by_id(g, ids[i]);
        assert_same_grain(&before[i], &after);
    }
    /* The order moved (the input was shuffled) and is the documented one:
     * Morton keys non-decreasing. */
    uint64_t *now = malloc(m * sizeof *now), *keys = malloc(m * sizeof *keys);
    assert_true(now && keys);
    assert_int_equal(gj_grains_get_ids(g, m, now), GJ_OK);
    assert_memory_not_equal(now, ids, m * sizeof *ids);
    morton_keys(g, 2.0, keys);
    for (size_t i = 1; i < m; i++) assert_true(keys[i - 1] <= keys[i]);
    /* Neighbours in space are close in index: a shuffled lattice has them
     * ~n/3 apart; Z-order keeps the mean gap within a few rows' worth of a
     * 40 x 40 lattice (measured 20 against 451 shuffled; bound 10% of n). */
    double gap_after = neighbour_index_gap(g);
    print_message("mean neighbour index gap: %.1f shuffled, %.1f sorted (n = %zu)\n", gap_before,
                  gap_after, m);
    assert_true(gap_before > 0.25 * (double)m);
    assert_true(gap_after < 0.1 * (double)m);
    /* The sums are sums over the same grains (reordered: to rounding). */
    assert_int_equal(gj_grains_kinetic_energy(g, &e1[0], &e1[1]), GJ_OK);
    assert_int_equal(gj_grains_momentum(g, &p1[0], &p1[1], &p1[2]), GJ_OK);
    for (int c = 0; c < 2; c++) gj_assert_close(e1[c], e0[c], 1e-12);
    for (int c = 0; c < 3; c++) gj_assert_close(p1[c], p0[c], 1e-11);
    /* Sorting again changes nothing (stable and deterministic). */
    assert_int_equal(gj_grains_sort_spatial(g, 2.0), GJ_OK);
    uint64_t *again = malloc(m * sizeof *again);
    assert_non_null(again);
    assert_int_equal(gj_grains_get_ids(g, m, again), GJ_OK);
    assert_memory_equal(again, now, m * sizeof *now);
    /* Removal and adding still work on the sorted handle. */
    assert_int_equal(gj_grains_remove(g, now[0]), GJ_OK);
    size_t index;
    assert_int_equal(gj_grains_index_of(g, now[m - 1], &index), GJ_OK);
    assert_int_equal(index, 0);
    free(again);
    free(now);
    free(keys);
    free(ids);
    free(before);
    gj_grains_destroy(g);
}

static void sort_is_stable_within_a_cell(void **state)
{
    (void)state;
    /* Cells of side 10: ids 0, 2, 4 share cell (1, 0); 1, 3 share (0, 0);
     * 5 is in (0, 1). Expected: cell (0,0) key 0, (1,0) key 1, (0,1) key 2. */
    double x[] = {15, 5, 12, 1, 19.9, 3}, y[] = {1, 2, 9, 3, 0, 11}, r[] = {1, 1, 1, 1, 1, 1};
    gj_grains *g = new_grains();
    assert_int_equal(gj_grains_add(g, 6, x, y, NULL, NULL, NULL, r, NULL), GJ_OK);
    assert_int_equal(gj_grains_sort_spatial(g, 10.0), GJ_OK);
    uint64_t ids[6];
    const uint64_t expect[] = {1, 3, 0, 2, 4, 5};
    assert_int_equal(gj_grains_get_ids(g, 6, ids), GJ_OK);
    for (int i = 0; i < 6; i++) assert_int_equal(ids[i], expect[i]);
    /* Negative coordinates and far-away grains: cells count from the
     * lowest; a grain more than 2^32 cells away lands in the last one, and
     * identity holds. */
    double x2[] = {-1e300, 1e300, -25}, y2[] = {0, -1e300, -25}, r2[] = {1, 2, 3};
    assert_int_equal(gj_grains_add(g, 3, x2, y2, NULL, NULL, NULL, r2, NULL), GJ_OK);
    assert_int_equal(gj_grains_sort_spatial(g, 1e-300), GJ_OK);
    assert_int_equal(gj_grains_sort_spatial(g, 1.0), GJ_OK);
    for (uint64_t id = 6; id < 9; id++) {
        grain_rec rec = grain_by_id(g, id);
        assert_true(rec.v[GJ_COLUMN_X] == x2[id - 6] && rec.v[GJ_COLUMN_R] == r2[id - 6]);
    }
    gj_assert_fails(gj_grains_sort_spatial(g, 0.0), GJ_ERR_INVALID, gj_grains_errmsg(g),
                    "cell_size must be finite and > 0, got 0");
    gj_assert_fails(gj_grains_sort_spatial(g, -1.0), GJ_ERR_INVALID, gj_grains_errmsg(g), "-1");
    gj_assert_fails(gj_grains_sort_spatial(g, NAN), GJ_ERR_INVALID, gj_grains_errmsg(g), "nan");
    gj_assert_fails(gj_grains_sort_spatial(g, INFINITY), GJ_ERR_INVALID, gj_grains_errmsg(g),
                    "inf");
    /* Fewer than two grains: nothing to do. */
    gj_grains *h = new_grains();
    assert_int_equal(gj_grains_sort_spatial(h, 1.0), GJ_OK);
    gj_grains_destroy(h);
    gj_grains_destroy(g);
}

/* ---- Diagnostics -------------------------------------------------------------------- */

static void energy_and_momentum_by_hand(void **state)
{
    (void)state;
    gj_grains *g = new_grains();
    double et = -1, er = -1, px = -1, py = -1, L = -1;
    assert_int_equal(gj_grains_kinetic_energy(g, &et, &er), GJ_OK);
    assert_int_equal(gj_grains_momentum(g, &px, &py, &L), GJ_OK);
    assert_true(et == 0 && er == 0 && px == 0 && py == 0 && L == 0);
    /* r = 1: m = 1, I = 1/2. r = 2: m = 4, I = 8. */
    double x[] = {1, -2}, y[] = {2, 0.5}, vx[] = {3, -1}, vy[] = {4, 0.25}, w[] = {2, -1};
    double r[] = {1, 2};
    assert_int_equal(gj_grains_add(g, 2, x, y, vx, vy, w, r, NULL), GJ_OK);
    assert_int_equal(gj_grains_kinetic_energy(g, &et, &er), GJ_OK);
    /* E_tr = 1 (9 + 16) / 2 + 4 (1 + 1/16) / 2 = 12.5 + 2.125;
     * E_rot = 0.5 * 4 / 2 + 8 * 1 / 2 = 1 + 4. */
    gj_assert_close(et, 14.625, 1e-15);
    gj_assert_close(er, 5.0, 1e-15);
    assert_int_equal(gj_grains_momentum(g, &px, &py, &L), GJ_OK);
    /* p = (3 - 4, 4 + 1) ; L = 1 (1*4 - 2*3) + 0.5*2 + 4 (-2*0.25 - 0.5*(-1)) + 8*(-1)
     *   = -2 + 1 + 0 - 8 = -9. */
    gj_assert_close(px, -1.0, 1e-15);
    gj_assert_close(py, 5.0, 1e-15);
    gj_assert_close(L, -9.0, 1e-15);
    /* Moving the origin's view: a uniform shift of every position by (a, b)
     * changes L by a py - b px (checked through set_column). */
    double xs[] = {1 + 10, -2 + 10}, ys[] = {2 - 3, 0.5 - 3};
    assert_int_equal(gj_grains_set_column(g, GJ_COLUMN_X, 2, xs), GJ_OK);
    assert_int_equal(gj_grains_set_column(g, GJ_COLUMN_Y, 2, ys), GJ_OK);
    double L2;
    assert_int_equal(gj_grains_momentum(g, &px, &py, &L2), GJ_OK);
    gj_assert_close(L2, -9.0 + 10 * 5.0 - (-3) * (-1.0), 1e-14);
    gj_assert_fails(gj_grains_kinetic_energy(g, NULL, &er), GJ_ERR_NULL, gj_grains_errmsg(g),
                    "translational");
    gj_assert_fails(gj_grains_kinetic_energy(g, &et, NULL), GJ_ERR_NULL, gj_grains_errmsg(g),
                    "rotational");
    gj_assert_fails(gj_grains_momentum(g, &px, &py, NULL), GJ_ERR_NULL, gj_grains_errmsg(g),
                    "angular");
    gj_assert_fails(gj_grains_momentum(g, NULL, &py, &L), GJ_ERR_NULL, gj_grains_errmsg(g), "px");
    gj_grains_destroy(g);
}

/* ---- Bad input everywhere ------------------------------------------------------------ */

static void null_handles_and_pointers(void **state)
{
    (void)state;
    double d = 0, x = 0, y = 0, r = 1;
    size_t n = 0;
    uint64_t id = 0, ids[1] = {0};
    uint32_t fl[1] = {0};
    assert_int_equal(gj_grains_create(NULL), GJ_ERR_NULL);
    gj_grains_destroy(NULL);
    assert_int_equal(gj_grains_count(NULL, &n), GJ_ERR_NULL);
    assert_int_equal(gj_grains_capacity(NULL, &n), GJ_ERR_NULL);
    assert_int_equal(gj_grains_reserve(NULL, 10), GJ_ERR_NULL);
    assert_int_equal(gj_grains_add(NULL, 1, &x, &y, NULL, NULL, NULL, &r, NULL), GJ_ERR_NULL);
    assert_int_equal(gj_grains_remove(NULL, 0), GJ_ERR_NULL);
    assert_int_equal(gj_grains_remove_many(NULL, 1, ids), GJ_ERR_NULL);
    assert_int_equal(gj_grains_clear(NULL), GJ_ERR_NULL);
    assert_int_equal(gj_grains_index_of(NULL, 0, &n), GJ_ERR_NULL);
    assert_int_equal(gj_grains_id_at(NULL, 0, &id), GJ_ERR_NULL);
    assert_int_equal(gj_grains_get_ids(NULL, 1, ids), GJ_ERR_NULL);
    assert_int_equal(gj_grains_get_column(NULL, GJ_COLUMN_X, 1, &d), GJ_ERR_NULL);
    assert_int_equal(gj_grains_set_column(NULL, GJ_COLUMN_X, 1, &d), GJ_ERR_NULL);
    assert_int_equal(gj_grains_get_flags(NULL, 1, fl), GJ_ERR_NULL);
    assert_int_equal(gj_grains_set_flags(NULL, 1, fl), GJ_ERR_NULL);
    assert_int_equal(gj_grains_freeze(NULL, 0), GJ_ERR_NULL);
    assert_int_equal(gj_grains_unfreeze(NULL, 0), GJ_ERR_NULL);
    assert_int_equal(gj_grains_sort_spatial(NULL, 1.0), GJ_ERR_NULL);
    assert_int_equal(gj_grains_kinetic_energy(NULL, &d, &d), GJ_ERR_NULL);
    assert_int_equal(gj_grains_momentum(NULL, &d, &d, &d), GJ_ERR_NULL);

    gj_grains *g = new_grains();
    gj_assert_fails(gj_grains_count(g, NULL), GJ_ERR_NULL, gj_grains_errmsg(g), "n must not be NULL");
    gj_assert_fails(gj_grains_capacity(g, NULL), GJ_ERR_NULL, gj_grains_errmsg(g), "capacity");
    gj_assert_fails(gj_grains_add(g, 1, NULL, &y, NULL, NULL, NULL, &r, NULL), GJ_ERR_NULL,
                    gj_grains_errmsg(g), "x must not be NULL");
    gj_assert_fails(gj_grains_add(g, 1, &x, NULL, NULL, NULL, NULL, &r, NULL), GJ_ERR_NULL,
                    gj_grains_errmsg(g), "y must not be NULL");
    gj_assert_fails(gj_grains_add(g, 0, &x, &y, NULL, NULL, NULL, NULL, NULL), GJ_ERR_NULL,
                    gj_grains_errmsg(g), "r must not be NULL");
    assert_int_equal(count_of(g), 0);
    assert_int_equal(gj_grains_add(g, 1, &x, &y, NULL, NULL, NULL, &r, NULL), GJ_OK);
    gj_assert_fails(gj_grains_index_of(g, 0, NULL), GJ_ERR_NULL, gj_grains_errmsg(g), "index");
    gj_assert_fails(gj_grains_id_at(g, 0, NULL), GJ_ERR_NULL, gj_grains_errmsg(g), "id");
    gj_assert_fails(gj_grains_get_flags(g, 1, NULL), GJ_ERR_NULL, gj_grains_errmsg(g), "out");
    gj_assert_fails(gj_grains_set_flags(g, 1, NULL), GJ_ERR_NULL, gj_grains_errmsg(g), "in");
    /* An empty handle answers lookups with errors, not crashes. */
    gj_grains *e = new_grains();
    gj_assert_fails(gj_grains_index_of(e, 0, &n), GJ_ERR_INVALID, gj_grains_errmsg(e), "id 0");
    gj_assert_fails(gj_grains_remove(e, 0), GJ_ERR_INVALID, gj_grains_errmsg(e), "id 0");
    gj_assert_fails(gj_grains_freeze(e, 0), GJ_ERR_INVALID, gj_grains_errmsg(e), "id 0");
    gj_assert_fails(gj_grains_id_at(e, 0, &id), GJ_ERR_RANGE, gj_grains_errmsg(e), "index 0");
    assert_int_equal(gj_grains_clear(e), GJ_OK);
    assert_int_equal(gj_grains_get_column(e, GJ_COLUMN_X, 0, &d), GJ_OK);
    assert_int_equal(gj_grains_set_column(e, GJ_COLUMN_X, 0, &d), GJ_OK);
    assert_int_equal(gj_grains_remove_many(e, 0, ids), GJ_OK);
    gj_grains_destroy(e);
    gj_grains_destroy(g);
}

static const struct CMUnitTest add_tests[] = {
    cmocka_unit_test(add_assigns_ids_and_defaults),
    cmocka_unit_test(parameters_apply_to_later_grains),
    cmocka_unit_test(add_is_all_or_nothing),
    cmocka_unit_test(reserve_and_growth),
};
static const struct CMUnitTest remove_tests[] = {
    cmocka_unit_test(remove_moves_the_last_grain),
    cmocka_unit_test(remove_many_checks_all_first),
    cmocka_unit_test(clear_keeps_capacity_and_ids),
};
static const struct CMUnitTest bulk_tests[] = {
    cmocka_unit_test(bulk_round_trips),
    cmocka_unit_test(set_radius_recomputes_mass),
    cmocka_unit_test(bulk_bad_input_changes_nothing),
};
static const struct CMUnitTest frozen_tests[] = {
    cmocka_unit_test(freezing_semantics),
};
static const struct CMUnitTest sort_tests[] = {
    cmocka_unit_test(sort_keeps_identity),
    cmocka_unit_test(sort_is_stable_within_a_cell),
};
static const struct CMUnitTest kinetic_tests[] = {
    cmocka_unit_test(energy_and_momentum_by_hand),
};
static const struct CMUnitTest errors_tests[] = {
    cmocka_unit_test(null_handles_and_pointers),
};

GJ_TEST_MAIN(GJ_GROUP("add", add_tests), GJ_GROUP("remove", remove_tests),
             GJ_GROUP("bulk", bulk_tests), GJ_GROUP("frozen", frozen_tests),
             GJ_GROUP("sort", sort_tests), GJ_GROUP("kinetic", kinetic_tests),
             GJ_GROUP("errors", errors_tests))

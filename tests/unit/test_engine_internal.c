/* The engine handles seen from inside the library (linked statically with
 * the private headers): grains' block layout and pointer stability, random
 * operation sequences checked against a brute-force model and the
 * invariant checker after every step, and the target's hot-loop kernels
 * against the public queries. */
#include "gj_test.h"
#include "gj_rng.h"
#include <stdlib.h>

#include "engine/grains_internal.h"
#include "engine/target_internal.h"

static void assert_checked(gj_grains *g)
{
    gj_status st = gj_grains_check(g);
    if (st != GJ_OK) print_error("invariant broken: %s\n", gj_grains_errmsg(g));
    assert_int_equal(st, GJ_OK);
}

/* ---- Layout ---------------------------------------------------------------- */

typedef struct {
    void *p[16];
} pointers;

static pointers pointers_of(const gj_grains *g)
{
    pointers P = {{g->x, g->y, g->vx, g->vy, g->w, g->r, g->m, g->inv_m, g->I, g->inv_I, g->flags,
                   g->id, g->map, g->sort_a, g->sort_b, g->block}};
    return P;
}

static void reserve_keeps_pointers(void **state)
{
    (void)state;
    rng R = {3};
    gj_grains *g = NULL;
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    assert_null(g->x);
    assert_null(g->map);
    assert_checked(g);
    assert_int_equal(gj_grains_reserve(g, 1000), GJ_OK);
    assert_int_equal(g->capacity, 1000);
    assert_checked(g);
    const pointers P = pointers_of(g);
    /* Every array starts on a 64-byte boundary; the map is at most half full. */
    for (int k = 0; k < 15; k++) assert_int_equal((uintptr_t)P.p[k] % 64, 0);
    assert_true(g->map_mask + 1 >= 2000);

    /* Fill to exactly the capacity with every kind of operation in
     * between: nothing moves. */
    double x[50], y[50], r[50], v[1000];
    for (int round = 0; g->count < 1000; round++) {
        size_t n = 50;
        if (g->count + n > 1000) n = 1000 - g->count;
        for (size_t i = 0; i < n; i++) {
            x[i] = between(&R, -100, 100);
            y[i] = between(&R, -100, 100);
            r[i] = between(&R, 0.8, 1.2);
        }
        assert_int_equal(gj_grains_add(g, n, x, y, NULL, NULL, NULL, r, NULL), GJ_OK);
        if (round % 3 == 0) assert_int_equal(gj_grains_remove(g, g->id[below(&R, g->count)]), GJ_OK);
        if (round % 5 == 0) assert_int_equal(gj_grains_sort_spatial(g, 2.4), GJ_OK);
        if (round % 4 == 0) gj_grains_freeze_at(g, below(&R, g->count));
        for (size_t i = 0; i < g->count; i++) v[i] = (g->flags[i] & GJ_GRAIN_FROZEN) ? 0.0 : 1.0;
        assert_int_equal(gj_grains_set_column(g, GJ_COLUMN_VX, g->count, v), GJ_OK);
        if (round == 20) assert_int_equal(gj_grains_clear(g), GJ_OK);
        assert_checked(g);
        pointers Q = pointers_of(g);
        assert_memory_equal(&P, &Q, sizeof P);
    }
    assert_int_equal(g->count, 1000);
    assert_int_equal(g->capacity, 1000);
    /* One more grain: the block grows (doubling) and moves, the state
     * comes along. */
    uint64_t first = g->id[0];
    double x0 = g->x[0];
    assert_int_equal(gj_grains_add(g, 1, x, y, NULL, NULL, NULL, r, NULL), GJ_OK);
    assert_int_equal(g->capacity, 2000);
    assert_true(g->x != P.p[0]);
    assert_true(g->id[0] == first && g->x[0] == x0);
    assert_checked(g);
    gj_grains_destroy(g);
}

/* ---- Random operation sequences against a model ------------------------------ */

typedef struct {
    uint64_t id;
    double x, y, vx, vy, w, r, m, I;
    uint32_t flags;
} model_grain;

typedef struct {
    model_grain *a;
    size_t n, cap;
    uint64_t next_id;
    double mass_per_r2, inertia_factor;
    uint64_t *gone; /* removed ids, to check that they stay unknown */
    size_t ngone, gone_cap;
} model;

static void model_forget(model *M, size_t k)
{
    if (M->ngone == M->gone_cap) {
        M->gone_cap = M->gone_cap ? 2 * M->gone_cap : 64;
        M->gone = realloc(M->gone, M->gone_cap * sizeof *M->gone);
        assert_non_null(M->gone);
    }
    M->gone[M->ngone++] = M->a[k].id;
    M->a[k] = M->a[--M->n];
}

static size_t model_find(const model *M, uint64_t id)
{
    for (size_t k = 0; k < M->n; k++)
        if (M->a[k].id == id) return k;
    return SIZE_MAX;
}

/* The handle holds exactly the model's grains (any order), each intact. */
static void compare(gj_grains *g, const model *M)
{
    assert_checked(g);
    assert_int_equal(g->count, M->n);
    assert_int_equal(g->next_id, M->next_id);
    size_t frozen = 0;
    for (size_t k = 0; k < M->n; k++) {
        const model_grain *e = &M->a[k];
        size_t i = SIZE_MAX;
        assert_int_equal(gj_grains_index_of(g, e->id, &i), GJ_OK);
        uint64_t back = UINT64_MAX;
        assert_int_equal(gj_grains_id_at(g, i, &back), GJ_OK);
        assert_int_equal(back, e->id);
        assert_true(g->x[i] == e->x && g->y[i] == e->y);
        assert_true(g->vx[i] == e->vx && g->vy[i] == e->vy && g->w[i] == e->w);
        assert_true(g->r[i] == e->r && g->m[i] == e->m && g->I[i] == e->I);
        assert_int_equal(g->flags[i], e->flags);
        frozen += (e->flags & GJ_GRAIN_FROZEN) != 0;
    }
    assert_int_equal(g->nfrozen, frozen);
    size_t idx;
    /* The most recently removed ids (older ones were checked when recent). */
    for (size_t k = M->ngone > 64 ? M->ngone - 64 : 0; k < M->ngone; k++)
        assert_int_equal(gj_grains_index_of(g, M->gone[k], &idx), GJ_ERR_INVALID);
    assert_int_equal(gj_grains_index_of(g, M->next_id, &idx), GJ_ERR_INVALID);
}

static void op_add(gj_grains *g, model *M, rng *R)
{
    size_t n = below(R, 7);
    double x[6], y[6], vx[6], vy[6], w[6], r[6];
    uint64_t ids[6];
    int with_v = below(R, 2) == 0;
    for (size_t i = 0; i < n; i++) {
        x[i] = between(R, -50, 50);
        y[i] = between(R, -50, 50);
        vx[i] = between(R, -1, 1);
        vy[i] = between(R, -1, 1);
        w[i] = between(R, -1, 1);
        r[i] = between(R, 0.8, 1.2);
    }
    /* Now and then a bad batch: nothing may change. */
    if (n > 0 && below(R, 8) == 0) {
        double keep = r[n - 1];
        r[n - 1] = -keep;
        assert_int_equal(gj_grains_add(g, n, x, y, vx, vy, w, r, ids), GJ_ERR_INVALID);
        r[n - 1] = keep;
        return;
    }
    assert_int_equal(gj_grains_add(g, n, x, y, with_v ? vx : NULL, with_v ? vy : NULL,
                                   with_v ? w : NULL, r, ids),
                     GJ_OK);
    for (size_t i = 0; i < n; i++) {
        if (M->n == M->cap) {
            M->cap = M->cap ? 2 * M->cap : 64;
            M->a = realloc(M->a, M->cap * sizeof *M->a);
            assert_non_null(M->a);
        }
        double m = M->mass_per_r2 * r[i] * r[i];
        model_grain e = {M->next_id++, x[i], y[i], with_v ? vx[i] : 0, with_v ? vy[i] : 0,
                         with_v ? w[i] : 0, r[i], m, M->inertia_factor * m * r[i] * r[i], 0};
        assert_int_equal(ids[i], e.id);
        M->a[M->n++] = e;
    }
}

static void op_remove(gj_grains *g, model *M, rng *R)
{
    if (M->n == 0 || below(R, 10) == 0) {
        assert_int_equal(gj_grains_remove(g, M->next_id + below(R, 5)), GJ_ERR_INVALID);
        return;
    }
    size_t k = below(R, M->n);
    assert_int_equal(gj_grains_remove(g, M->a[k].id), GJ_OK);
    model_forget(M, k);
}

static void op_remove_many(gj_grains *g, model *M, rng *R)
{
    size_t n = M->n ? below(R, M->n < 8 ? M->n + 1 : 9) : 0;
    uint64_t ids[9];
    /* Distinct model entries. */
    size_t picked = 0;
    while (picked < n) {
        uint64_t id = M->a[below(R, M->n)].id;
        int dup = 0;
        for (size_t j = 0; j < picked; j++) dup |= ids[j] == id;
        if (!dup) ids[picked++] = id;
    }
    if (n > 0 && below(R, 4) == 0) {
        /* A repeat or an unknown id at the end: refused, nothing removed. */
        uint64_t keep = ids[n - 1];
        ids[n - 1] = below(R, 2) ? ids[0] : M->next_id + 3;
        if (n == 1 && ids[0] == keep) ids[0] = M->next_id + 3;
        assert_int_equal(gj_grains_remove_many(g, n, ids), GJ_ERR_INVALID);
        return;
    }
    assert_int_equal(gj_grains_remove_many(g, n, ids), GJ_OK);
    for (size_t j = 0; j < n; j++) model_forget(M, model_find(M, ids[j]));
}

static void op_freeze(gj_grains *g, model *M, rng *R)
{
    if (M->n == 0) return;
    model_grain *e = &M->a[below(R, M->n)];
    if (below(R, 2)) {
        assert_int_equal(gj_grains_freeze(g, e->id), GJ_OK);
        e->flags = GJ_GRAIN_FROZEN;
        e->vx = e->vy = e->w = 0.0;
    } else {
        assert_int_equal(gj_grains_unfreeze(g, e->id), GJ_OK);
        e->flags = 0;
    }
}

static void op_set_flags(gj_grains *g, model *M, rng *R)
{
    uint32_t *f = malloc((g->count + 1) * sizeof *f);
    assert_non_null(f);
    for (size_t i = 0; i < g->count; i++) f[i] = below(R, 3) == 0 ? GJ_GRAIN_FROZEN : 0;
    assert_int_equal(gj_grains_set_flags(g, g->count, f), GJ_OK);
    for (size_t i = 0; i < g->count; i++) {
        model_grain *e = &M->a[model_find(M, g->id[i])];
        if (f[i] && !e->flags) e->vx = e->vy = e->w = 0.0;
        e->flags = f[i];
    }
    free(f);
}

static void op_set_column(gj_grains *g, model *M, rng *R)
{
    int field = (int)below(R, 8);
    double *in = malloc((g->count + 1) * sizeof *in);
    assert_non_null(in);
    for (size_t i = 0; i < g->count; i++) {
        int frozen = (g->flags[i] & GJ_GRAIN_FROZEN) != 0;
        if (field >= GJ_COLUMN_VX && field <= GJ_COLUMN_W)
            in[i] = frozen ? 0.0 : between(R, -2, 2);
        else if (field >= GJ_COLUMN_R)
            in[i] = between(R, 0.5, 1.5);
        else
            in[i] = between(R, -60, 60);
    }
    assert_int_equal(gj_grains_set_column(g, field, g->count, in), GJ_OK);
    for (size_t i = 0; i < g->count; i++) {
        model_grain *e = &M->a[model_find(M, g->id[i])];
        double v = in[i];
        switch (field) {
        case GJ_COLUMN_X: e->x = v; break;
        case GJ_COLUMN_Y: e->y = v; break;
        case GJ_COLUMN_VX: e->vx = v; break;
        case GJ_COLUMN_VY: e->vy = v; break;
        case GJ_COLUMN_W: e->w = v; break;
        case GJ_COLUMN_R:
            e->r = v;
            e->m = M->mass_per_r2 * v * v;
            e->I = M->inertia_factor * e->m * v * v;
            break;
        case GJ_COLUMN_M: e->m = v; break;
        default: e->I = v; break;
        }
    }
    free(in);
}

static void op_params(gj_grains *g, model *M, rng *R)
{
    M->mass_per_r2 = between(R, 0.5, 3);
    M->inertia_factor = between(R, 0.1, 1);
    assert_int_equal(gj_grains_set(g, "mass_per_r2", M->mass_per_r2), GJ_OK);
    assert_int_equal(gj_grains_set(g, "inertia_factor", M->inertia_factor), GJ_OK);
}

static void random_operations(void **state)
{
    (void)state;
    for (uint64_t seed = 1; seed <= 6; seed++) {
        rng R = {seed};
        gj_grains *g = NULL;
        assert_int_equal(gj_grains_create(&g), GJ_OK);
        model M = {NULL, 0, 0, 0, 1.0, 0.5, NULL, 0, 0};
        for (int step = 0; step < 3000; step++) {
            size_t op = below(&R, 100);
            if (op < 30)
                op_add(g, &M, &R);
            else if (op < 50)
                op_remove(g, &M, &R);
            else if (op < 58)
                op_remove_many(g, &M, &R);
            else if (op < 70)
                op_freeze(g, &M, &R);
            else if (op < 74)
                op_set_flags(g, &M, &R);
            else if (op < 86)
                op_set_column(g, &M, &R);
            else if (op < 94)
                assert_int_equal(gj_grains_sort_spatial(g, between(&R, 0.5, 20)), GJ_OK);
            else if (op < 96)
                op_params(g, &M, &R);
            else if (op < 98)
                assert_int_equal(gj_grains_reserve(g, below(&R, 400)), GJ_OK);
            else if (below(&R, 5) == 0) {
                assert_int_equal(gj_grains_clear(g), GJ_OK);
                while (M.n > 0) model_forget(&M, 0);
            }
            compare(g, &M);
        }
        print_message("seed %llu: %zu grains, next id %llu, capacity %zu\n",
                      (unsigned long long)seed, g->count, (unsigned long long)g->next_id,
                      g->capacity);
        free(M.a);
        free(M.gone);
        gj_grains_destroy(g);
    }
}

/* Heavy churn at a steady count: the map's backward-shift deletion must
 * keep every lookup right and never need a rebuild or an allocation. */
static void map_survives_churn(void **state)
{
    (void)state;
    rng R = {77};
    gj_grains *g = NULL;
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    assert_int_equal(gj_grains_reserve(g, 512), GJ_OK);
    const pointers P = pointers_of(g);
    double x = 0, y = 0, r = 1;
    for (int i = 0; i < 512; i++)
        assert_int_equal(gj_grains_add(g, 1, &x, &y, NULL, NULL, NULL, &r, NULL), GJ_OK);
    for (int step = 0; step < 100000; step++) {
        gj_grains_remove_at(g, below(&R, g->count));
        assert_int_equal(gj_grains_add(g, 1, &x, &y, NULL, NULL, NULL, &r, NULL), GJ_OK);
        if (step % 10007 == 0) assert_checked(g);
    }
    assert_checked(g);
    pointers Q = pointers_of(g);
    assert_memory_equal(&P, &Q, sizeof P);
    /* The longest probe run stays short (a clustered table would show it). */
    size_t longest = 0, run = 0;
    for (size_t s = 0; s <= 2 * (g->map_mask + 1); s++) {
        run = g->map[s & g->map_mask].index == GJ_GRAINS_EMPTY ? 0 : run + 1;
        if (run > longest) longest = run;
    }
    print_message("longest occupied run: %zu of %zu slots\n", longest, g->map_mask + 1);
    assert_true(longest < 64);
    gj_grains_destroy(g);
}

/* Sequential ids barely collide under Fibonacci hashing, so force the
 * worst case: every id is picked to have its home among the last two and
 * first two slots of the table, so the probe runs are long and wrap round
 * the end. Random removals and re-adds then exercise every case of the
 * backward-shift deletion. */
static uint64_t colliding_id(const gj_grains *g, uint64_t from)
{
    const size_t slots = g->map_mask + 1;
    for (uint64_t id = from;; id++) {
        size_t home = gj_grains_home(g, id);
        if (home < 2 || home >= slots - 2) return id;
    }
}

static void map_handles_collisions(void **state)
{
    (void)state;
    rng R = {99};
    gj_grains *g = NULL;
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    assert_int_equal(gj_grains_reserve(g, 48), GJ_OK); /* 128 slots */
    assert_int_equal(g->map_mask + 1, 128);
    uint64_t live[48], gone[4096];
    size_t nlive = 0, ngone = 0;
    double x = 0, y = 0, r = 1;
    for (int step = 0; step < 4000; step++) {
        if (nlive < 48 && (nlive < 24 || below(&R, 2))) {
            g->next_id = colliding_id(g, g->next_id); /* the next add gets it */
            uint64_t id;
            assert_int_equal(gj_grains_add(g, 1, &x, &y, NULL, NULL, NULL, &r, &id), GJ_OK);
            live[nlive++] = id;
        } else {
            size_t k = below(&R, nlive);
            if (below(&R, 2))
                assert_int_equal(gj_grains_remove(g, live[k]), GJ_OK);
            else
                assert_int_equal(gj_grains_remove_many(g, 1, &live[k]), GJ_OK);
            if (ngone < 4096) gone[ngone++] = live[k];
            live[k] = live[--nlive];
        }
        assert_checked(g);
        for (size_t k = 0; k < nlive; k++) {
            size_t i;
            assert_int_equal(gj_grains_index_of(g, live[k], &i), GJ_OK);
            assert_int_equal(g->id[i], live[k]);
        }
        size_t i;
        for (size_t k = ngone > 32 ? ngone - 32 : 0; k < ngone; k++)
            assert_int_equal(gj_grains_index_of(g, gone[k], &i), GJ_ERR_INVALID);
    }
    /* The runs really were long and wrapped. */
    assert_true(g->map[0].index != GJ_GRAINS_EMPTY && g->map[127].index != GJ_GRAINS_EMPTY);
    gj_grains_destroy(g);
}

/* The checker itself catches broken states (so that its silence means
 * something). */
static void checker_catches_breakage(void **state)
{
    (void)state;
    gj_grains *g = NULL;
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    double x[] = {0, 1, 2}, y[] = {0, 0, 0}, r[] = {1, 1, 1};
    assert_int_equal(gj_grains_add(g, 3, x, y, NULL, NULL, NULL, r, NULL), GJ_OK);
    assert_checked(g);
    g->inv_m[1] = 0.0;
    gj_assert_fails(gj_grains_check(g), GJ_ERR_STATE, gj_grains_errmsg(g), "grain 1");
    g->inv_m[1] = 1.0;
    gj_grains_freeze_at(g, 2);
    g->vx[2] = 1e-300;
    gj_assert_fails(gj_grains_check(g), GJ_ERR_STATE, gj_grains_errmsg(g), "frozen but moving");
    g->vx[2] = 0.0;
    g->nfrozen = 0;
    gj_assert_fails(gj_grains_check(g), GJ_ERR_STATE, gj_grains_errmsg(g), "nfrozen");
    g->nfrozen = 1;
    g->id[0] = 2; /* two grains say 2 */
    gj_assert_fails(gj_grains_check(g), GJ_ERR_STATE, gj_grains_errmsg(g), "does not map back");
    g->id[0] = 0;
    g->flags[0] = 4;
    gj_assert_fails(gj_grains_check(g), GJ_ERR_STATE, gj_grains_errmsg(g), "reserved");
    g->flags[0] = 0;
    assert_checked(g);
    gj_grains_destroy(g);
}

/* ---- Target kernels -------------------------------------------------------------- */

static void kernels_match_public_queries(void **state)
{
    (void)state;
    rng R = {21};
    gj_target *t = NULL;
    assert_int_equal(gj_target_create(&t), GJ_OK);
    const char *shapes[] = {"square", "rectangle", "disc"};
    for (int s = 0; s < 3; s++) {
        assert_int_equal(gj_target_set_text(t, "shape", shapes[s]), GJ_OK);
        assert_int_equal(gj_target_set(t, "cx", between(&R, -5, 5)), GJ_OK);
        assert_int_equal(gj_target_set(t, "cy", between(&R, -5, 5)), GJ_OK);
        assert_int_equal(gj_target_set(t, "width", between(&R, 2, 20)), GJ_OK);
        assert_int_equal(gj_target_set(t, "height", between(&R, 2, 20)), GJ_OK);
        assert_int_equal(gj_target_set(t, "radius", between(&R, 1, 10)), GJ_OK);
        gj_target_geom geom;
        gj_target_geom_of(t, &geom);
        assert_int_equal(geom.disc, s == 2);
        if (s == 0) assert_true(geom.hx == geom.hy && geom.hx == 0.5 * t->width);
        if (s == 1) assert_true(geom.hy == 0.5 * t->height);
        for (int k = 0; k < 2000; k++) {
            double x = between(&R, -30, 30), y = between(&R, -30, 30);
            double d, nx, ny, d2, nx2, ny2, d3, nx3, ny3;
            assert_int_equal(gj_target_distance(t, x, y, &d, &nx, &ny), GJ_OK);
            d2 = gj_target_geom_distance(&geom, x, y, &nx2, &ny2);
            /* The hoisted kernels on centre-relative coordinates. */
            double u = x - geom.cx, v = y - geom.cy;
            d3 = geom.disc ? gj_target_disc_distance(geom.radius, u, v, &nx3, &ny3)
                           : gj_target_box_distance(geom.hx, geom.hy, u, v, &nx3, &ny3);
            assert_true(d == d2 && nx == nx2 && ny == ny2);
            assert_true(d == d3 && nx == nx3 && ny == ny3);
        }
    }
    /* The norm helper keeps its precision at the ends of the range. */
    gj_assert_close(gj_target_norm(3e200, 4e200) / 1e200, 5.0, 1e-15);
    gj_assert_close(gj_target_norm(3e-200, 4e-200) / 1e-200, 5.0, 1e-15);
    assert_true(gj_target_norm(0.0, 0.0) == 0.0);
    gj_target_destroy(t);
}

static const struct CMUnitTest layout_tests[] = {
    cmocka_unit_test(reserve_keeps_pointers),
    cmocka_unit_test(checker_catches_breakage),
};
static const struct CMUnitTest random_tests[] = {
    cmocka_unit_test(random_operations),
    cmocka_unit_test(map_survives_churn),
    cmocka_unit_test(map_handles_collisions),
};
static const struct CMUnitTest target_tests[] = {
    cmocka_unit_test(kernels_match_public_queries),
};

GJ_TEST_MAIN(GJ_GROUP("grains_layout", layout_tests), GJ_GROUP("grains_random", random_tests),
             GJ_GROUP("target_kernels", target_tests))

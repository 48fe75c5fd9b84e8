/* Benchmarks of the engine's first two handles (meson test --benchmark, or
 * run directly: build/tests/bench_engine [N ...]): what the grains and
 * target operations cost per grain at the scene sizes, so that
 * doc/method.md can say what the stepper may call every step. Prints CSV. */
#include <granjet/granjet.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "bench_util.h"
#include "gj_rng.h"

static rng R = {1};

#define now bench_now

#define CHECK(call)                                                         \
    do {                                                                    \
        if ((call) != GJ_OK) {                                              \
            fprintf(stderr, "%s failed at line %d\n", #call, __LINE__);     \
            return 1;                                                       \
        }                                                                   \
    } while (0)

/* Repeats `body` until at least `min_s` seconds have passed; gives seconds
 * per repetition in `out`. */
#define TIME(out, min_s, body)                                              \
    do {                                                                    \
        int reps_ = 0;                                                      \
        double t0_ = now();                                                 \
        do {                                                                \
            body;                                                           \
            reps_++;                                                        \
        } while (now() - t0_ < (min_s));                                    \
        (out) = (now() - t0_) / reps_;                                      \
    } while (0)

static int bench(size_t n)
{
    /* The column: 200 wide at phi = 0.82, radii uniform on
     * [0.8, 1.2] (mean area ~ pi), random order as an inflow makes it. */
    const double width = 200.0, height = (double)n * 3.1733 / (0.82 * width);
    double *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y), *r = malloc(n * sizeof *r);
    double *vy = malloc(n * sizeof *vy), *d = malloc(n * sizeof *d), *nx = malloc(n * sizeof *nx);
    double *ny = malloc(n * sizeof *ny);
    uint64_t *ids = malloc(n * sizeof *ids);
    if (!x || !y || !r || !vy || !d || !nx || !ny || !ids) return 1;
    for (size_t i = 0; i < n; i++) {
        x[i] = width * (uniform(&R) - 0.5);
        y[i] = 60.0 + height * uniform(&R);
        r[i] = 0.8 + 0.4 * uniform(&R);
        vy[i] = -1.0 + 0.1 * (uniform(&R) - 0.5);
    }
    gj_grains *g;
    CHECK(gj_grains_create(&g));
    CHECK(gj_grains_reserve(g, n + n / 8));
    double t_add0 = now();
    CHECK(gj_grains_add(g, n, x, y, NULL, vy, NULL, r, ids));
    double t_add = now() - t_add0;

    double t_sort_random, t_sort_sorted, t_churn, t_lookup, t_diag, t_get, t_target;
    /* Sorting a random order (restore it each time: the gather is what
     * costs), then re-sorting a sorted one (keys and radix passes only). */
    double t_add_warm;
    {
        int reps = 0;
        double total = 0, total_add = 0;
        do {
            CHECK(gj_grains_clear(g));
            double t0 = now();
            CHECK(gj_grains_add(g, n, x, y, NULL, vy, NULL, r, ids));
            double t1 = now();
            CHECK(gj_grains_sort_spatial(g, 2.4));
            total += now() - t1;
            total_add += t1 - t0;
            reps++;
        } while (total < 1.0);
        t_sort_random = total / reps;
        t_add_warm = total_add / reps;
    }
    TIME(t_sort_sorted, 1.0, CHECK(gj_grains_sort_spatial(g, 2.4)));
    /* The periodic re-sort of a flow: the column moved 0.7 radii down
     * since the last sort (about a third of the grains changed cell). */
    double t_sort_moved;
    {
        int reps = 0;
        double total = 0;
        do {
            CHECK(gj_grains_get_column(g, GJ_COLUMN_Y, n, d));
            for (size_t i = 0; i < n; i++) d[i] -= 0.7;
            CHECK(gj_grains_set_column(g, GJ_COLUMN_Y, n, d));
            double t0 = now();
            CHECK(gj_grains_sort_spatial(g, 2.4));
            total += now() - t0;
            reps++;
        } while (total < 1.0);
        t_sort_moved = total / reps;
    }
    /* Outflow deletion + inflow insertion at a steady count. */
    {
        size_t k = 0;
        TIME(t_churn, 1.0, {
            for (int j = 0; j < 1000; j++, k++) {
                CHECK(gj_grains_remove(g, ids[k % n]));
                CHECK(gj_grains_add(g, 1, &x[k % n], &y[k % n], NULL, NULL, NULL, &r[k % n],
                                    &ids[k % n]));
            }
        });
        t_churn /= 1000;
    }
    {
        size_t k = 0, sink = 0;
        TIME(t_lookup, 1.0, {
            for (int j = 0; j < 1000; j++, k += 7919) {
                size_t index;
                CHECK(gj_grains_index_of(g, ids[k % n], &index));
                sink += index;
            }
        });
        t_lookup /= 1000;
        if (sink == 1) printf("#\n");
    }
    {
        double e[2], p[3];
        TIME(t_diag, 1.0, {
            CHECK(gj_grains_kinetic_energy(g, &e[0], &e[1]));
            CHECK(gj_grains_momentum(g, &p[0], &p[1], &p[2]));
        });
    }
    TIME(t_get, 1.0, CHECK(gj_grains_get_column(g, GJ_COLUMN_X, n, d)));
    gj_target *t;
    CHECK(gj_target_create(&t));
    TIME(t_target, 1.0, CHECK(gj_target_distance_array(t, n, x, y, d, nx, ny)));

    const double per = 1e9 / (double)n;
    printf("grains_add_bulk_first_touch_n%zu,%.2f,ns/grain\n", n, t_add * per);
    printf("grains_add_bulk_n%zu,%.2f,ns/grain\n", n, t_add_warm * per);
    printf("grains_sort_spatial_random_order_n%zu,%.2f,ms\n", n, 1e3 * t_sort_random);
    printf("grains_sort_spatial_random_order_n%zu_per_grain,%.1f,ns/grain\n", n, t_sort_random * per);
    printf("grains_sort_spatial_already_sorted_n%zu,%.2f,ms\n", n, 1e3 * t_sort_sorted);
    printf("grains_sort_spatial_after_moving_0.7_n%zu,%.2f,ms\n", n, 1e3 * t_sort_moved);
    printf("grains_remove_plus_add_one_n%zu,%.1f,ns\n", n, 1e9 * t_churn);
    printf("grains_index_of_n%zu,%.1f,ns\n", n, 1e9 * t_lookup);
    printf("grains_energy_plus_momentum_n%zu,%.2f,ns/grain\n", n, t_diag * per);
    printf("grains_get_column_n%zu,%.2f,ns/grain\n", n, t_get * per);
    printf("target_distance_array_square_n%zu,%.2f,ns/point\n", n, t_target * per);
    gj_target_destroy(t);
    gj_grains_destroy(g);
    free(x);
    free(y);
    free(r);
    free(vy);
    free(d);
    free(nx);
    free(ny);
    free(ids);
    return 0;
}

int main(int argc, char **argv)
{
    printf("benchmark,value,unit\n");
    if (argc > 1) {
        for (int a = 1; a < argc; a++)
            if (bench((size_t)strtoull(argv[a], NULL, 10)) != 0) return 1;
        return 0;
    }
    return bench(20000) || bench(140000);
}

/* Benchmark of the VTK output (meson test --benchmark, or run directly:
 * bench_vtk [DIR] [GRAINS]): a snapshot of 140,000 grains (the paper's
 * developed jet) in the three encodings, binary also with fsync, the fields
 * of a 200 x 200 grid (binary and base64), and a collection of 1000 entries;
 * sizes and the median
 * wall time of several writes. Files go to DIR (default $TMPDIR or /tmp)
 * and are removed. Prints a table for doc/output.md. */
#include <granjet/granjet.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "bench_util.h"
#include "gj_rng.h"

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static long long file_size(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 ? (long long)st.st_size : -1;
}

/* Median seconds of reps writes of the grains, or -1 on failure. */
static double time_grains(gj_vtk *w, gj_grains *g, const char *path, int reps)
{
    double t[16];
    for (int k = 0; k < reps; k++) {
        double t0 = bench_now();
        if (gj_vtk_write_grains(w, g, path) != GJ_OK) {
            fprintf(stderr, "bench_vtk: %s\n", gj_vtk_errmsg(w));
            return -1;
        }
        t[k] = bench_now() - t0;
    }
    qsort(t, (size_t)reps, sizeof t[0], cmp);
    return t[reps / 2];
}

/* The grains in one encoding: prints its bytes and median seconds (the
 * rows vtp_<encoding>_<n>_grains_...); returns the seconds, -1 on failure. */
static double grains_row(gj_vtk *w, gj_grains *g, const char *path, const char *encoding,
                         int reps, size_t n, long long *bytes)
{
    if (gj_vtk_set_text(w, "encoding", encoding) != GJ_OK) return -1;
    double t = time_grains(w, g, path, reps);
    if (t < 0) return -1;
    *bytes = file_size(path);
    printf("vtp_%s_%zu_grains_bytes,%lld,B\n", encoding, n, *bytes);
    printf("vtp_%s_%zu_grains_seconds,%.4f,s\n", encoding, n, t);
    return t;
}

int main(int argc, char **argv)
{
    const char *env = getenv("TMPDIR");
    const char *dir = argc > 1 ? argv[1] : env && *env ? env : "/tmp";
    const size_t n = argc > 2 ? (size_t)strtoull(argv[2], NULL, 10) : 140000;
    char path[4096];
    gj_grains *g;
    gj_vtk *w;
    gj_pvd *p;
    gj_field *f;
    if (gj_grains_create(&g) || gj_vtk_create(&w) || gj_pvd_create(&p) || gj_field_create(&f))
        return 1;
    /* A dense jet's worth of grains: radii on [0.8, 1.2], positions on a
     * 600 x 600 square, velocities of order 1, every 50th grain frozen. */
    double *a = malloc(6 * n * sizeof *a);
    if (a == NULL) return 1;
    rng s = {1};
    for (size_t i = 0; i < n; i++) {
        a[i] = 600.0 * uniform(&s) - 300.0;
        a[n + i] = 600.0 * uniform(&s);
        a[2 * n + i] = uniform(&s) - 0.5;
        a[3 * n + i] = -uniform(&s);
        a[4 * n + i] = 0.1 * (uniform(&s) - 0.5);
        a[5 * n + i] = 0.8 + 0.4 * uniform(&s);
    }
    if (gj_grains_add(g, n, a, a + n, a + 2 * n, a + 3 * n, a + 4 * n, a + 5 * n, NULL)) return 1;
    free(a);
    for (uint64_t id = 0; id < n; id += 50) gj_grains_freeze(g, id);

    printf("benchmark,value,unit\n");
    snprintf(path, sizeof path, "%s/bench_vtk_%ld.vtp", dir, (long)getpid());
    /* Each encoding set explicitly: the default (base64) is not the
     * reference the ratios are taken against. */
    long long sb, sa, s64;
    double tb = grains_row(w, g, path, "binary", 7, n, &sb);
    if (tb < 0) return 1;
    printf("vtp_binary_%zu_grains_bytes_per_grain,%.1f,B\n", n, (double)sb / (double)n);
    printf("vtp_binary_rate,%.0f,MB/s\n", (double)sb / tb / 1e6);
    gj_vtk_set(w, "fsync", 1);
    double tf = time_grains(w, g, path, 3);
    if (tf < 0) return 1;
    printf("vtp_binary_fsync_%zu_grains_seconds,%.4f,s\n", n, tf);
    gj_vtk_set(w, "fsync", 0);
    if (grains_row(w, g, path, "ascii", 3, n, &sa) < 0) return 1;
    printf("vtp_ascii_over_binary_size,%.2f,\n", (double)sa / (double)sb);
    double t64 = grains_row(w, g, path, "base64", 7, n, &s64);
    if (t64 < 0) return 1;
    printf("vtp_base64_rate,%.0f,MB/s\n", (double)s64 / t64 / 1e6);
    printf("vtp_base64_over_binary_size,%.3f,\n", (double)s64 / (double)sb);
    printf("vtp_base64_over_binary_time,%.1f,\n", t64 / tb);
    remove(path);

    /* Fields: a 200 x 200 grid (the default jet's is 100 x 70 or so). */
    const char *names[] = {"x_min", "x_max", "nx", "y_min", "y_max", "ny"};
    const double vals[] = {-300.0, 300.0, 200.0, 0.0, 600.0, 200.0};
    for (int k = 0; k < 6; k++)
        if (gj_field_set(f, names[k], vals[k])) return 1;
    if (gj_field_accumulate(f, g)) return 1;
    snprintf(path, sizeof path, "%s/bench_vtk_%ld.vti", dir, (long)getpid());
    for (int e = 0; e < 2; e++) {
        const char *enc = e ? "base64" : "binary";
        gj_vtk_set_text(w, "encoding", enc);
        double tv[7];
        for (int k = 0; k < 7; k++) {
            double t0 = bench_now();
            if (gj_vtk_write_field(w, f, path)) {
                fprintf(stderr, "bench_vtk: %s\n", gj_vtk_errmsg(w));
                return 1;
            }
            tv[k] = bench_now() - t0;
        }
        qsort(tv, 7, sizeof tv[0], cmp);
        printf("vti_%s_200x200_bytes,%lld,B\n", enc, file_size(path));
        printf("vti_%s_200x200_seconds,%.4f,s\n", enc, tv[3]);
    }
    remove(path);

    /* A collection of 1000 snapshots: each add rewrites the whole file. */
    snprintf(path, sizeof path, "%s/bench_vtk_%ld.pvd", dir, (long)getpid());
    if (gj_pvd_open(p, path)) return 1;
    double t0 = bench_now(), last = 0;
    for (int k = 0; k < 1000; k++) {
        char name[64];
        snprintf(name, sizeof name, "snapshot_%06d.vtp", 100 * k);
        double t1 = bench_now();
        if (gj_pvd_add(p, 4.0 * k, name)) {
            fprintf(stderr, "bench_vtk: %s\n", gj_pvd_errmsg(p));
            return 1;
        }
        last = bench_now() - t1;
    }
    printf("pvd_1000_adds_seconds,%.4f,s\n", bench_now() - t0);
    printf("pvd_add_at_1000_entries_seconds,%.6f,s\n", last);
    printf("pvd_1000_entries_bytes,%lld,B\n", file_size(path));
    remove(path);

    gj_field_destroy(f);
    gj_pvd_destroy(p);
    gj_vtk_destroy(w);
    gj_grains_destroy(g);
    return 0;
}

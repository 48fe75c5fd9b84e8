/* Benchmark of the public stepper on a periodic polydisperse gas started on
 * a triangular lattice (radii 0.8-1.2, T = 1, eps 0.9, mu 0.5, dt 0.02):
 * ms per step, grain-steps per second, simulated time per wall second.
 * usage: bench_stepper [N [phi [steps]]] (default: 20000 and 140000 at phi
 * 0.5 and 0.6, 200 steps)
 *        bench_stepper --scaling: N = 1e4, 1e5 and 1e6 at phi 0.6 (50 steps),
 *        with the cost per grain-step and the memory the run holds per grain
 *        (resident set after the run less before the grains were made) and
 *        the process's peak resident set. */
#include <granjet/granjet.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include "bench_util.h"
#include "gj_gas.h"

#define now bench_now

static int scaling = 0;

/* The resident set now, in bytes (Linux: /proc/self/statm). */
static double resident_bytes(void)
{
    FILE *f = fopen("/proc/self/statm", "r");
    if (f == NULL) return NAN;
    long size = 0, resident = 0;
    int ok = fscanf(f, "%ld %ld", &size, &resident) == 2;
    fclose(f);
    return ok ? (double)resident * (double)sysconf(_SC_PAGESIZE) : NAN;
}

static int run(size_t n, double phi, int steps)
{
    const double rss0 = resident_bytes();
    /* |v| = sqrt 2: T = 1. */
    const gj_gas_options opts = {.n = n, .lattice = GJ_GAS_TRIANGULAR, .phi = phi, .r_min = 0.8,
                                 .r_max = 1.2, .velocities = GJ_GAS_FIXED_SPEED,
                                 .speed = 1.4142};
    rng R = {1};
    gj_gas shape;
    gj_grains *g;
    if (gj_gas_make(&opts, &R, &g, &shape)) return 1;
    if (shape.spacing < 2.4) {
        fprintf(stderr, "phi %g too high for the lattice\n", phi);
        gj_grains_destroy(g);
        return 1;
    }
    gj_stepper *s;
    if (gj_stepper_create(&s)) return 1;
    gj_stepper_set(s, "box_x", shape.box_x);
    gj_stepper_set(s, "box_y", shape.box_y);
    gj_stepper_set(s, "dt", 0.02);
    gj_stepper_set(s, "eps", 0.9);
    gj_stepper_set(s, "mu", 0.5);
    if (gj_stepper_advance(s, g, 20)) return 1; /* warm up: scratch grown, contacts formed */
    double collisions = 0, c, maxo = 0, o;
    double t0 = now();
    for (int k = 0; k < steps; k++) {
        if (gj_stepper_advance(s, g, 1)) return 1;
        gj_stepper_diagnostic(s, "collisions", &c);
        gj_stepper_diagnostic(s, "max_overlap", &o);
        collisions += c;
        maxo = fmax(maxo, o);
    }
    double t = now() - t0;
    printf("%zu,%.2f,%.3f,%.3g,%.3g,%.2f,%.4f", n, phi, 1e3 * t / steps, (double)n * steps / t,
           0.02 * steps / t, 2.0 * collisions / (double)n / (0.02 * steps), maxo);
    if (scaling) {
        struct rusage u;
        getrusage(RUSAGE_SELF, &u);
        printf(",%.1f,%.0f,%.1f", 1e9 * t / ((double)n * steps),
               (resident_bytes() - rss0) / (double)n, (double)u.ru_maxrss / 1024.0);
    }
    putchar('\n');
    gj_stepper_destroy(s);
    gj_grains_destroy(g);
    return 0;
}

int main(int argc, char **argv)
{
    scaling = argc > 1 && strcmp(argv[1], "--scaling") == 0;
    printf("N,phi,ms_per_step,grain_steps_per_s,sim_time_per_wall_s,collisions_per_grain_per_time,"
           "max_overlap%s\n", scaling ? ",ns_per_grain_step,bytes_per_grain,peak_rss_mib" : "");
    if (scaling) {
        const size_t ns[] = {10000, 100000, 1000000};
        for (int i = 0; i < 3; i++)
            if (run(ns[i], 0.6, 50)) return 1;
        return 0;
    }
    if (argc > 1)
        return run((size_t)atof(argv[1]), argc > 2 ? atof(argv[2]) : 0.5, argc > 3 ? atoi(argv[3]) : 200);
    const size_t ns[] = {20000, 140000};
    const double phis[] = {0.5, 0.6};
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++)
            if (run(ns[i], phis[j], 200)) return 1;
    return 0;
}

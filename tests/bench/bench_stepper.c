/* Benchmark of the public stepper on a periodic polydisperse gas started on
 * a triangular lattice (radii 0.8-1.2, T = 1, eps 0.9, mu 0.5, dt 0.02):
 * ms per step, grain-steps per second, simulated time per wall second.
 * usage: bench_stepper [N [phi [steps]]] (default: 20000 and 140000 at phi
 * 0.5 and 0.6, 200 steps). */
#include <granjet/granjet.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "bench_util.h"
#include "gj_rng.h"

static rng R = {1};

#define now bench_now

static int run(size_t n, double phi, int steps)
{
    double *x = malloc(n * sizeof *x), *y = malloc(n * sizeof *y), *vx = malloc(n * sizeof *vx),
           *vy = malloc(n * sizeof *vy), *r = malloc(n * sizeof *r);
    double area = 0;
    for (size_t k = 0; k < n; k++) {
        r[k] = 0.8 + 0.4 * uniform(&R);
        area += 3.141592653589793 * r[k] * r[k];
    }
    size_t rows = 2 * (size_t)ceil(sqrt((double)n / 3.4641016)), cols = (n + rows - 1) / rows;
    double a = sqrt(area / (phi * (double)cols * (double)rows * 0.8660254));
    if (a < 2.4) {
        fprintf(stderr, "phi %g too high for the lattice\n", phi);
        return 1;
    }
    for (size_t k = 0; k < n; k++) {
        size_t row = k / cols, col = k % cols;
        x[k] = a * ((double)col + (row % 2 ? 0.5 : 0.0));
        y[k] = a * 0.8660254037844386 * (double)row;
        double ang = 6.283185307179586 * uniform(&R);
        vx[k] = 1.4142 * cos(ang);
        vy[k] = 1.4142 * sin(ang);
    }
    gj_grains *g;
    gj_stepper *s;
    if (gj_grains_create(&g) || gj_stepper_create(&s)) return 1;
    if (gj_grains_add(g, n, x, y, vx, vy, NULL, r, NULL)) return 1;
    gj_stepper_set(s, "box_x", (double)cols * a);
    gj_stepper_set(s, "box_y", (double)rows * a * 0.8660254037844386);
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
    printf("%zu,%.2f,%.3f,%.3g,%.3g,%.2f,%.4f\n", n, phi, 1e3 * t / steps, (double)n * steps / t,
           0.02 * steps / t, 2.0 * collisions / (double)n / (0.02 * steps), maxo);
    gj_stepper_destroy(s);
    gj_grains_destroy(g);
    free(x);
    free(y);
    free(vx);
    free(vy);
    free(r);
    return 0;
}

int main(int argc, char **argv)
{
    puts("N,phi,ms_per_step,grain_steps_per_s,sim_time_per_wall_s,collisions_per_grain_per_time,max_overlap");
    if (argc > 1)
        return run((size_t)atof(argv[1]), argc > 2 ? atof(argv[2]) : 0.5, argc > 3 ? atoi(argv[3]) : 200);
    const size_t ns[] = {20000, 140000};
    const double phis[] = {0.5, 0.6};
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++)
            if (run(ns[i], phis[j], 200)) return 1;
    return 0;
}

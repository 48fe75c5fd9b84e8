/* Benchmarks of the theory modules (meson test --benchmark, or run directly):
 * P(b) Monte Carlo throughput at the paper's 5e7 samples, and D(mu)
 * evaluations per second with their accuracy. Prints a table for
 * doc/performance.md. */
#include <granjet/granjet.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int main(int argc, char **argv)
{
    unsigned long long samples = argc > 1 ? strtoull(argv[1], NULL, 10) : 50000000ULL;
    gj_pb *pb;
    gj_dissipation *d;
    if (gj_pb_create(&pb) != GJ_OK || gj_dissipation_create(&d) != GJ_OK) return 1;

    uint64_t counts[100];
    double t0 = now();
    if (gj_pb_sample(pb, 1, samples, 100, counts) != GJ_OK) return 1;
    double t_mc = now() - t0;
    printf("benchmark,value,unit\n");
    printf("pb_sample_%llu_seconds,%.3f,s\n", samples, t_mc);
    printf("pb_sample_rate,%.4g,samples/s\n", (double)samples / t_mc);

    enum { NMU = 1000 };
    double mu[NMU], D[NMU], err[NMU];
    for (int i = 0; i < NMU; i++) mu[i] = pow(10.0, -4.0 + 8.0 * i / (NMU - 1));
    const double lambdas[] = {2.0, 2.1};
    for (int l = 0; l < 2; l++) {
        if (gj_dissipation_set(d, "lambda", lambdas[l]) != GJ_OK) return 1;
        int reps = 0;
        t0 = now();
        do {
            if (gj_dissipation_integral_array(d, NMU, mu, D, err, NULL) != GJ_OK) return 1;
            reps++;
        } while (now() - t0 < 1.0);
        double t = (now() - t0) / (reps * (double)NMU);
        double worst = 0;
        for (int i = 0; i < NMU; i++) worst = fmax(worst, err[i] / D[i]);
        printf("dissipation_integral_lambda_%g_us_per_mu,%.3f,us\n", lambdas[l], 1e6 * t);
        printf("dissipation_integral_lambda_%g_max_rel_error_estimate,%.2e,1\n", lambdas[l], worst);
    }
    gj_pb_destroy(pb);
    gj_dissipation_destroy(d);
    return 0;
}

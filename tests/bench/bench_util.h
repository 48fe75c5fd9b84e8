/* What the benchmark programs share: a monotonic clock and a small seeded
 * generator (splitmix64), so that every run draws the same scene. */
#ifndef GJ_TESTS_BENCH_UTIL_H
#define GJ_TESTS_BENCH_UTIL_H

#include <stdint.h>
#include <stdlib.h>
#include <time.h>

/* Wall time; with GJ_BENCH_CPU_TIME set in the environment, the thread's
 * CPU time instead, which other processes on a shared machine disturb
 * much less (for A/B comparisons; the tables report wall time). */
static inline double bench_now(void)
{
    static int cpu = -1;
    if (cpu < 0) cpu = getenv("GJ_BENCH_CPU_TIME") != NULL;
    struct timespec t;
    clock_gettime(cpu ? CLOCK_THREAD_CPUTIME_ID : CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static inline uint64_t bench_splitmix(uint64_t *state)
{
    uint64_t z = (*state += UINT64_C(0x9E3779B97F4A7C15));
    z = (z ^ (z >> 30)) * UINT64_C(0xBF58476D1CE4E5B9);
    z = (z ^ (z >> 27)) * UINT64_C(0x94D049BB133111EB);
    return z ^ (z >> 31);
}

/* Uniform on [0, 1). */
static inline double bench_uniform(uint64_t *state)
{
    return (double)(bench_splitmix(state) >> 11) * 0x1p-53;
}

/* Uniform on (0, 1): safe for log(). */
static inline double bench_uniform_open(uint64_t *state)
{
    return ((double)(bench_splitmix(state) >> 11) + 0.5) * 0x1p-53;
}

#endif

/* What the benchmark programs share: a monotonic clock (their seeded
 * stream is the tests' one, gj_rng.h). */
#ifndef GJ_TESTS_BENCH_UTIL_H
#define GJ_TESTS_BENCH_UTIL_H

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

#endif

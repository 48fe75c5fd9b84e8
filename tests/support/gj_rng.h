/* The tests' and benchmarks' seeded stream: splitmix64, identical on
 * every platform, so that a fixed seed gives the same scene everywhere. */
#ifndef GJ_TESTS_RNG_H
#define GJ_TESTS_RNG_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>

typedef struct {
    uint64_t s;
} rng;

static inline uint64_t next_u64(rng *r)
{
    uint64_t z = (r->s += 0x9E3779B97F4A7C15u);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9u;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBu;
    return z ^ (z >> 31);
}

/* Uniform on [0, 1). */
static inline double uniform(rng *r)
{
    return (double)(next_u64(r) >> 11) * 0x1p-53;
}

/* Uniform on (0, 1): safe for log(). */
static inline double uniform_open(rng *r)
{
    return ((double)(next_u64(r) >> 11) + 0.5) * 0x1p-53;
}

/* Standard normal (Box-Muller, its cosine): the radius from a first
 * uniform_open() draw, the angle from a second. */
static inline double normal(rng *r)
{
    const double u = uniform_open(r), v = uniform_open(r);
    return sqrt(-2.0 * log(u)) * cos(6.283185307179586 * v);
}

static inline double between(rng *r, double lo, double hi)
{
    return lo + (hi - lo) * uniform(r);
}

/* An integer in [0, n). */
static inline size_t below(rng *r, size_t n)
{
    return (size_t)(next_u64(r) % n);
}

#endif

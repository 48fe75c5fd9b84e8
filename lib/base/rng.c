#include "base/rng.h"

#include <stdlib.h>

uint32_t gj_seed_mix32(uint64_t seed)
{
    /* splitmix64 finaliser: every input bit affects every output bit. */
    uint64_t z = seed + UINT64_C(0x9E3779B97F4A7C15);
    z = (z ^ (z >> 30)) * UINT64_C(0xBF58476D1CE4E5B9);
    z = (z ^ (z >> 27)) * UINT64_C(0x94D049BB133111EB);
    z ^= z >> 31;
    return (uint32_t)(z ^ (z >> 32));
}

gsl_rng *gj_rng_new(uint64_t seed)
{
    const gsl_rng_type *type = gsl_rng_mt19937;
    gsl_rng *r = malloc(sizeof *r);
    if (r == NULL) return NULL;
    r->type = type;
    r->state = calloc(1, type->size);
    if (r->state == NULL) {
        free(r);
        return NULL;
    }
    gsl_rng_set(r, gj_seed_mix32(seed));
    return r;
}

void gj_rng_free(gsl_rng *r)
{
    if (r == NULL) return;
    free(r->state);
    free(r);
}

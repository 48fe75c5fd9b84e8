/* Private: GSL random streams created without gsl_rng_alloc, whose
 * out-of-memory path calls the GSL error handler (abort by default). */
#ifndef GJ_LIB_RNG_H
#define GJ_LIB_RNG_H

#include <stdint.h>
#include <gsl/gsl_rng.h>

/* Returns NULL when out of memory. The stream is MT19937 seeded from the
 * 64-bit seed folded to 32 bits by a splitmix64 mix (GSL seeds are 32-bit;
 * a plain truncation would map seeds s and s + 2^32 to one stream). */
gsl_rng *gj_rng_new(uint64_t seed);
void gj_rng_free(gsl_rng *r);
uint32_t gj_seed_mix32(uint64_t seed);

#endif

/* Private: growth of every buffer the library keeps between calls (the
 * engine's scratch, the analyses' sums, the jet's blocks, the writers'
 * text): one doubling rule. */
#ifndef GJ_LIB_GROW_H
#define GJ_LIB_GROW_H

#include <stdint.h>
#include <stdlib.h>

/* The library's one growth rule: the capacity for `need` elements of
 * `size` bytes, doubling from max(cap, 64) so that a steady state stops
 * allocating, into *out. 0, or -1 when the byte count would overflow. */
static inline int gj_grow_capacity(size_t cap, size_t need, size_t size, size_t *out)
{
    size_t c = cap > 64 ? cap : 64;
    while (c < need) {
        if (c > SIZE_MAX / 2 / size) return -1;
        c *= 2;
    }
    if (c > SIZE_MAX / size) return -1;
    *out = c;
    return 0;
}

/* Makes *buf hold at least `need` elements of `size` bytes (capacity by
 * gj_grow_capacity()); the contents are kept. 0, or -1 (nothing changed)
 * when out of memory or when the byte count would overflow. */
static inline int gj_grow(void **buf, size_t *cap, size_t need, size_t size)
{
    if (need <= *cap && *buf != NULL) return 0;
    size_t c;
    if (gj_grow_capacity(*cap, need, size, &c) != 0) return -1;
    void *q = realloc(*buf, c * size);
    if (q == NULL) return -1;
    *buf = q;
    *cap = c;
    return 0;
}

/* gj_grow() for `count` arrays that share one capacity *cap (arrays[k] of
 * element size sizes[k]): each grows from the same *cap to the same new
 * one; 0, or -1 with *cap unchanged (the arrays that grew keep their
 * contents, which is harmless). */
typedef struct {
    void **buf;
    size_t size;
} gj_grow_array;

static inline int gj_grow_together(const gj_grow_array *arrays, size_t count, size_t *cap,
                                   size_t need)
{
    size_t c = *cap;
    for (size_t k = 0; k < count; k++) {
        c = *cap;
        if (gj_grow(arrays[k].buf, &c, need, arrays[k].size) != 0) return -1;
    }
    *cap = c;
    return 0;
}

#endif

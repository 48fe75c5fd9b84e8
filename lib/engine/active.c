/* Active sets of the Gauss-Seidel loops; see active.h. */
#include "engine/active.h"

#include "base/grow.h"

#include <stdlib.h>
#include <string.h>

void gj_active_init(gj_active *a)
{
    memset(a, 0, sizeof *a);
}

void gj_active_free(gj_active *a)
{
    free(a->start);
    free(a->items);
    free(a->stamp);
    free(a->block);
    gj_active_init(a);
}

static inline void ends(const void *base, size_t stride, size_t k, size_t *i, size_t *j)
{
    const size_t *e = (const size_t *)(const void *)((const char *)base + k * stride);
    *i = e[0];
    *j = e[1];
}

gj_status gj_active_reserve(gj_active *a, size_t ngrains, size_t nitems)
{
    if (nitems > SIZE_MAX / 2 || ngrains == SIZE_MAX) return GJ_ERR_SIZE;
    if (gj_grow((void **)&a->start, &a->cap_grains, ngrains + 1, sizeof *a->start) ||
        gj_grow((void **)&a->items, &a->cap_entries, 2 * nitems, sizeof *a->items) ||
        gj_grow((void **)&a->stamp, &a->cap_items, nitems, sizeof *a->stamp) ||
        gj_grow((void **)&a->block, &a->cap_blocks, nitems / GJ_ACTIVE_BLOCK + 1, sizeof *a->block))
        return GJ_ERR_NOMEM;
    return GJ_OK;
}

gj_status gj_active_build(gj_active *a, size_t ngrains, const void *base, size_t stride,
                          size_t nitems, uint32_t first)
{
    gj_status st = gj_active_reserve(a, ngrains, nitems);
    if (st != GJ_OK) return st;
    gj_active_fill(a, ngrains, base, stride, nitems);
    gj_active_reset(a, first);
    return GJ_OK;
}

void gj_active_fill(gj_active *a, size_t ngrains, const void *base, size_t stride, size_t nitems)
{
    a->ngrains = ngrains;
    a->nitems = nitems;
    /* Counting sort of the item ends by grain. */
    memset(a->start, 0, (ngrains + 1) * sizeof *a->start);
    for (size_t k = 0; k < nitems; k++) {
        size_t i, j;
        ends(base, stride, k, &i, &j);
        a->start[i + 1]++;
        if (j != SIZE_MAX) a->start[j + 1]++;
    }
    for (size_t g = 0; g < ngrains; g++) a->start[g + 1] += a->start[g];
    for (size_t k = 0; k < nitems; k++) {
        size_t i, j;
        ends(base, stride, k, &i, &j);
        a->items[a->start[i]++] = k;
        if (j != SIZE_MAX) a->items[a->start[j]++] = k;
    }
    /* The fill advanced each start to the next grain's: shift back. */
    for (size_t g = ngrains; g > 0; g--) a->start[g] = a->start[g - 1];
    a->start[0] = 0;
}

void gj_active_reset(gj_active *a, uint32_t first)
{
    for (size_t k = 0; k < a->nitems; k++) a->stamp[k] = first;
    for (size_t b = 0; b * GJ_ACTIVE_BLOCK < a->nitems; b++) a->block[b] = first;
}

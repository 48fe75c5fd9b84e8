/* Private: active sets for the Gauss-Seidel loops of the step (the
 * collision solve and the position correction; doc/method.md, steps 5 and 7).
 *
 * Both loops visit a list of items (contacts, pairs) that each join two
 * grains. After a first full pass, an item needs a visit only when one of
 * its grains was moved (velocity or position) in this pass or the
 * previous one: otherwise it would find itself as it left. Scanning the
 * items to test their grains would read every item's cache lines in every
 * pass; instead each item has a 4-byte stamp (the last pass in which one of
 * its grains moved), and a grain that moves stamps its items through the
 * grain -> items adjacency built once per step. A pass then reads the
 * compact stamp array and only the items it visits.
 *
 * Items are read from a caller's array of structs whose first two members
 * are `size_t i, j` (j = SIZE_MAX: no second grain, e.g. a wall). */
#ifndef GJ_LIB_ACTIVE_H
#define GJ_LIB_ACTIVE_H

#include <stddef.h>
#include <stdint.h>

#include "granjet/common.h"

/* Items per block: a block's stamp is the latest of its items', so a pass
 * skips a quiet block of items with one test. */
#define GJ_ACTIVE_BLOCK 64

typedef struct {
    size_t *start;     /* ngrains + 1: each grain's first entry in `items` */
    size_t *items;     /* item indices grouped by grain */
    uint32_t *stamp;   /* per item */
    uint32_t *block;   /* per block of GJ_ACTIVE_BLOCK items: the latest stamp in it */
    size_t ngrains, nitems;
    size_t cap_grains, cap_entries, cap_items, cap_blocks;
} gj_active;

void gj_active_init(gj_active *a);
void gj_active_free(gj_active *a);

/* Builds the adjacency of nitems items (array `base`, `stride` bytes apart)
 * over ngrains grains, and stamps every item with `first` (the stamp of the
 * first pass). GJ_ERR_NOMEM leaves the previous content unusable but the
 * handle freeable. */
gj_status gj_active_build(gj_active *a, size_t ngrains, const void *base, size_t stride,
                          size_t nitems, uint32_t first);

/* Makes room for a build of up to nitems items over ngrains grains, so
 * that such a build cannot fail: a caller that must not fail half-way
 * reserves first. GJ_ERR_NOMEM keeps what was there. */
gj_status gj_active_reserve(gj_active *a, size_t ngrains, size_t nitems);

/* The adjacency of gj_active_build(), without the stamps, in room that
 * gj_active_reserve() made for at least ngrains grains and nitems items: it
 * cannot fail (a step's phases that must not fail build their sets with
 * it). The stamps are left for gj_active_reset(), which the solve and the
 * correction call before their first pass. */
void gj_active_fill(gj_active *a, size_t ngrains, const void *base, size_t stride, size_t nitems);

/* Stamps every item of every grain again (a new phase's first pass). */
void gj_active_reset(gj_active *a, uint32_t first);

/* Grain g moved in pass `stamp`: its items are due in this pass and the next. */
static inline void gj_active_touch(gj_active *a, size_t g, uint32_t stamp)
{
    for (size_t e = a->start[g], end = a->start[g + 1]; e < end; e++) {
        a->stamp[a->items[e]] = stamp;
        a->block[a->items[e] / GJ_ACTIVE_BLOCK] = stamp; /* stamps only grow within a phase */
    }
}

/* Whether any item of block b (items b * GJ_ACTIVE_BLOCK ...) may be due in
 * pass `stamp`: when not, a pass skips them all. */
static inline int gj_active_block_due(const gj_active *a, size_t b, uint32_t stamp)
{
    return a->block[b] + 1 >= stamp;
}

/* Blocks in a pass over n items. */
static inline size_t gj_active_blocks(size_t n)
{
    return (n + GJ_ACTIVE_BLOCK - 1) / GJ_ACTIVE_BLOCK;
}

/* The qb-th block that a pass over n items meets, forward or backward
 * (nblocks = gj_active_blocks(n)): its index, and its items lo .. hi - 1. */
static inline size_t gj_active_block_at(size_t n, size_t nblocks, size_t qb, int backward,
                                        size_t *lo, size_t *hi)
{
    size_t blk = backward ? nblocks - 1 - qb : qb;
    *lo = blk * GJ_ACTIVE_BLOCK;
    *hi = n - *lo < GJ_ACTIVE_BLOCK ? n : *lo + GJ_ACTIVE_BLOCK;
    return blk;
}

/* Whether item k is due in pass `stamp`. */
static inline int gj_active_due(const gj_active *a, size_t k, uint32_t stamp)
{
    return a->stamp[k] + 1 >= stamp;
}

#endif

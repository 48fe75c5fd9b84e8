/* Private: the layout of gj_grains, for the stepper and the boundary rules.
 *
 * Code inside the library may read and write the arrays directly, in hot
 * loops, as long as it keeps the invariants below (gj_grains_check() tests
 * them all; the unit tests call it after every operation). Everything that
 * changes which grains exist or their order goes through the functions at
 * the end of this file, which keep the id map right.
 *
 * Layout: one block, allocated by growth only (gj_grains_reserve() or an add
 * past the capacity), holds every array, each starting on a 64-byte
 * boundary. The array pointers therefore change only when the capacity
 * grows; nothing in this file allocates except gj_grains_grow(). With
 * capacity 0 every pointer is NULL.
 *
 * Invariants (for every index i < count):
 * - x, y, vx, vy, w, r, m, I, inv_m, inv_I are finite; r > 0, m > 0, I > 0,
 *   and 1/m, 1/I are finite.
 * - flags[i] has no bit but GJ_GRAIN_FROZEN set.
 * - frozen (flags[i] & GJ_GRAIN_FROZEN)  <=>  inv_m[i] == 0  <=>  inv_I[i] == 0;
 *   a frozen grain has vx = vy = w = 0 exactly. The hot loops may therefore
 *   use inv_m as the frozen test and must never give a frozen grain a
 *   velocity (its impulses are multiplied by inv_m = 0, so they cannot).
 * - not frozen: inv_m[i] == 1.0 / m[i] and inv_I[i] == 1.0 / I[i] exactly
 *   (computed by that division, so they compare equal bit for bit).
 * - nfrozen is the number of frozen grains (0: the stepper can skip every
 *   frozen test).
 * - id[i] < next_id, the ids are pairwise distinct, and the map holds
 *   exactly the pairs (id[i], i): map_find(g, id[i]) gives a slot with
 *   index i; no other id is in the map.
 * - count <= capacity; entries at count .. capacity - 1 are unspecified.
 *
 * The map is an open-addressing hash table with linear probing and
 * backward-shift deletion (no tombstones, so it never degrades under
 * churn), of map_mask + 1 slots (a power of two, at least twice the
 * capacity: at most half full). An empty slot has index GJ_GRAINS_EMPTY.
 *
 * Scratch: sort_a and sort_b (capacity entries each) belong to
 * gj_grains_sort_spatial() between calls they hold nothing of value, so the
 * stepper may borrow them as 2 * 16 * capacity bytes of temporary storage
 * provided it calls nothing on the handle while it uses them. */
#ifndef GJ_LIB_GRAINS_INTERNAL_H
#define GJ_LIB_GRAINS_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "granjet/grains.h"
#include "base/object.h"

/* An empty map slot. */
#define GJ_GRAINS_EMPTY SIZE_MAX

/* The largest capacity a handle supports: keeps every byte count of the
 * block (about 190 bytes per grain) far from overflowing size_t. */
#define GJ_GRAINS_MAX_CAPACITY (SIZE_MAX / 1024)

typedef struct {
    uint64_t id;
    size_t index; /* GJ_GRAINS_EMPTY for an empty slot */
} gj_grains_slot;

typedef struct {
    uint64_t key;
    uint64_t index;
} gj_grains_sort_pair;

struct gj_grains {
    gj_object base;
    /* parameters (by name) */
    double mass_per_r2, inertia_factor;

    size_t count, capacity, nfrozen;
    uint64_t next_id; /* the id the next added grain gets */

    /* state, structure of arrays, capacity entries each */
    double *x, *y, *vx, *vy, *w;
    double *r, *m, *inv_m, *I, *inv_I;
    uint32_t *flags;
    uint64_t *id;

    /* id -> index map */
    gj_grains_slot *map;
    size_t map_mask;   /* slots - 1 */
    unsigned map_shift; /* 64 - log2(slots), for the multiplicative hash */

    /* scratch of the spatial sort, capacity entries each */
    gj_grains_sort_pair *sort_a, *sort_b;

    void *block; /* the one allocation holding everything above */
};

/* Home slot of an id: Fibonacci hashing spreads consecutive ids evenly. */
static inline size_t gj_grains_home(const gj_grains *g, uint64_t id)
{
    return (size_t)((id * UINT64_C(0x9E3779B97F4A7C15)) >> g->map_shift);
}

/* The slot holding id, or GJ_GRAINS_EMPTY if no grain has it. */
static inline size_t gj_grains_map_find(const gj_grains *g, uint64_t id)
{
    if (g->map == NULL) return GJ_GRAINS_EMPTY;
    for (size_t s = gj_grains_home(g, id);; s = (s + 1) & g->map_mask) {
        if (g->map[s].index == GJ_GRAINS_EMPTY) return GJ_GRAINS_EMPTY;
        if (g->map[s].id == id) return s;
    }
}

/* Grows the block to hold at least `capacity` grains (exactly that many:
 * callers choose the doubling). All or nothing: on failure the handle is
 * unchanged. Records a message on failure. */
gj_status gj_grains_grow(gj_grains *g, size_t capacity);

/* Removes the grain at index i < count in O(1): the last grain moves to i.
 * A loop that removes while scanning should walk the indices downwards (or
 * revisit i after a removal). */
void gj_grains_remove_at(gj_grains *g, size_t i);

/* Freezes / unfreezes the grain at index i < count (no-op if already so). */
void gj_grains_freeze_at(gj_grains *g, size_t i);
void gj_grains_unfreeze_at(gj_grains *g, size_t i);

/* Checks every invariant above in O(count + map size). Returns GJ_OK, or
 * GJ_ERR_STATE with a message on g describing the first violation. For
 * tests and debugging; never called by the library itself. */
gj_status gj_grains_check(gj_grains *g);

#endif

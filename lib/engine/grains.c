/* Grain state: structure of arrays in one block, a hash map from stable ids
 * to indices, O(1) removal, spatial sort by Morton cell order. Layout and
 * invariants: grains_internal.h. Plain C and libm only (no GSL). */
#include "engine/grains_internal.h"
#include "engine/ckpt_sections.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static const gj_param_desc grains_params[] = {
    {"mass_per_r2", "mass of a grain over its radius squared (m = mass_per_r2 r^2), for grains added later",
     GJ_PARAM_REAL, 0.0, INFINITY, 1, 1, 1.0, offsetof(gj_grains, mass_per_r2), NULL},
    {"inertia_factor", "moment of inertia over m r^2 (1/2 for a uniform disc), for grains added later",
     GJ_PARAM_REAL, 0.0, 1.0, 1, 0, 0.5, offsetof(gj_grains, inertia_factor), NULL},
};
static const gj_param_table grains_table = {grains_params,
                                            sizeof grains_params / sizeof grains_params[0]};

/* Marks a map slot during gj_grains_remove_many()'s checks (indices are
 * below GJ_GRAINS_MAX_CAPACITY, so the top bit is free). */
#define SLOT_MARK (((size_t)-1 >> 1) + 1)

GJ_API gj_status gj_grains_create(gj_grains **out)
{
    if (out == NULL) return GJ_ERR_NULL;
    *out = NULL;
    gj_grains *g = malloc(sizeof *g);
    if (g == NULL) return GJ_ERR_NOMEM;
    memset(g, 0, sizeof *g);
    gj_object_init(&g->base, &grains_table);
    *out = g;
    return GJ_OK;
}

GJ_API void gj_grains_destroy(gj_grains *g)
{
    if (g == NULL) return;
    free(g->block);
    free(g);
}

GJ_DEFINE_OBJECT_API(gj_grains, gj_grains)

/* ---- Block layout and growth ------------------------------------------ */

#define ALIGN 64u

static size_t round_up(size_t n)
{
    return (n + (ALIGN - 1)) & ~(size_t)(ALIGN - 1);
}

/* Smallest power of two >= 2 * capacity (at least 16) and its log2. */
static size_t map_slots_for(size_t capacity, unsigned *log2_out)
{
    size_t slots = 16;
    unsigned lg = 4;
    while (slots < 2 * capacity) {
        slots *= 2;
        lg++;
    }
    *log2_out = lg;
    return slots;
}

/* Byte offsets of the arrays inside a block for `capacity` grains; the
 * caller guarantees capacity <= GJ_GRAINS_MAX_CAPACITY, so nothing
 * overflows (at most 188 bytes per grain plus padding). */
typedef struct {
    size_t dbl[10], flags, id, map, sort_a, sort_b, total;
    size_t slots;
    unsigned lg;
} block_layout;

static block_layout layout_for(size_t capacity)
{
    block_layout L;
    size_t off = 0;
    for (int k = 0; k < 10; k++) {
        L.dbl[k] = off;
        off += round_up(capacity * sizeof(double));
    }
    L.flags = off;
    off += round_up(capacity * sizeof(uint32_t));
    L.id = off;
    off += round_up(capacity * sizeof(uint64_t));
    L.slots = map_slots_for(capacity, &L.lg);
    L.map = off;
    off += round_up(L.slots * sizeof(gj_grains_slot));
    L.sort_a = off;
    off += round_up(capacity * sizeof(gj_grains_sort_pair));
    L.sort_b = off;
    off += round_up(capacity * sizeof(gj_grains_sort_pair));
    L.total = off;
    return L;
}

static void map_insert(gj_grains_slot *map, size_t mask, unsigned shift, uint64_t id, size_t index)
{
    size_t s = (size_t)((id * UINT64_C(0x9E3779B97F4A7C15)) >> shift);
    while (map[s].index != GJ_GRAINS_EMPTY) s = (s + 1) & mask;
    map[s].id = id;
    map[s].index = index;
}

/* Backward-shift deletion: empties slot s and moves later entries of the
 * same probe run back, so that every lookup still finds its id. */
static void map_erase(gj_grains *g, size_t s)
{
    gj_grains_slot *map = g->map;
    const size_t mask = g->map_mask;
    size_t hole = s;
    for (size_t j = (hole + 1) & mask; map[j].index != GJ_GRAINS_EMPTY; j = (j + 1) & mask) {
        size_t home = gj_grains_home(g, map[j].id);
        /* The entry at j may fill the hole iff its home is not in (hole, j]
         * cyclically. */
        int stays = hole <= j ? (home > hole && home <= j) : (home > hole || home <= j);
        if (stays) continue;
        map[hole] = map[j];
        hole = j;
    }
    map[hole].index = GJ_GRAINS_EMPTY;
}

gj_status gj_grains_grow(gj_grains *g, size_t capacity)
{
    if (capacity <= g->capacity) return GJ_OK;
    if (capacity > GJ_GRAINS_MAX_CAPACITY)
        return gj_fail(&g->base, GJ_ERR_SIZE, "capacity %zu exceeds the largest supported (%zu grains)",
                       capacity, (size_t)GJ_GRAINS_MAX_CAPACITY);
    block_layout L = layout_for(capacity);
    unsigned char *raw = malloc(L.total + ALIGN);
    if (raw == NULL)
        return gj_fail(&g->base, GJ_ERR_NOMEM, "out of memory growing to %zu grains (%zu bytes)",
                       capacity, L.total + ALIGN);
    unsigned char *base = raw + ((ALIGN - (uintptr_t)raw % ALIGN) % ALIGN);

    double **dbl[10] = {&g->x, &g->y, &g->vx, &g->vy, &g->w,
                        &g->r, &g->m, &g->inv_m, &g->I, &g->inv_I};
    const size_t n = g->count;
    for (int k = 0; k < 10; k++) {
        double *a = (double *)(void *)(base + L.dbl[k]);
        if (n > 0) memcpy(a, *dbl[k], n * sizeof *a);
        *dbl[k] = a;
    }
    uint32_t *flags = (uint32_t *)(void *)(base + L.flags);
    uint64_t *id = (uint64_t *)(void *)(base + L.id);
    if (n > 0) {
        memcpy(flags, g->flags, n * sizeof *flags);
        memcpy(id, g->id, n * sizeof *id);
    }
    g->flags = flags;
    g->id = id;

    g->map = (gj_grains_slot *)(void *)(base + L.map);
    g->map_mask = L.slots - 1;
    g->map_shift = 64u - L.lg;
    for (size_t s = 0; s < L.slots; s++) g->map[s].index = GJ_GRAINS_EMPTY;
    for (size_t i = 0; i < n; i++) map_insert(g->map, g->map_mask, g->map_shift, id[i], i);

    g->sort_a = (gj_grains_sort_pair *)(void *)(base + L.sort_a);
    g->sort_b = (gj_grains_sort_pair *)(void *)(base + L.sort_b);

    free(g->block);
    g->block = raw;
    g->capacity = capacity;
    return GJ_OK;
}

/* Room for `extra` more grains (count + extra <= GJ_GRAINS_MAX_CAPACITY,
 * checked by the caller): doubles the capacity (at least), so that a run of
 * adds costs amortised O(1) per grain. */
static gj_status make_room(gj_grains *g, size_t extra)
{
    size_t need = g->count + extra;
    if (need <= g->capacity) return GJ_OK;
    size_t cap = g->capacity < GJ_GRAINS_MAX_CAPACITY / 2 ? 2 * g->capacity : GJ_GRAINS_MAX_CAPACITY;
    if (cap < 16) cap = 16;
    if (cap < need) cap = need;
    return gj_grains_grow(g, cap);
}

GJ_API gj_status gj_grains_count(const gj_grains *g, size_t *n)
{
    GJ_OUT_ZERO(n);
    GJ_CHECK_HANDLE(g);
    GJ_CHECK_PTR(&g->base, n);
    *n = g->count;
    return GJ_OK;
}

GJ_API gj_status gj_grains_capacity(const gj_grains *g, size_t *capacity)
{
    GJ_OUT_ZERO(capacity);
    GJ_CHECK_HANDLE(g);
    GJ_CHECK_PTR(&g->base, capacity);
    *capacity = g->capacity;
    return GJ_OK;
}

GJ_API gj_status gj_grains_reserve(gj_grains *g, size_t capacity)
{
    GJ_CHECK_HANDLE(g);
    return gj_grains_grow(g, capacity);
}

/* ---- Mass and inertia --------------------------------------------------- */

static int positive_with_inverse(double v)
{
    return v > 0.0 && v < INFINITY && 1.0 / v < INFINITY;
}

/* m and I of a grain of radius r under the handle's parameters; nonzero if
 * both are usable (finite, positive, finite inverses). */
static int mass_of(const gj_grains *g, double r, double *m, double *I)
{
    *m = g->mass_per_r2 * r * r;
    *I = g->inertia_factor * *m * r * r;
    return positive_with_inverse(*m) && positive_with_inverse(*I);
}

static gj_status check_radius(gj_grains *g, const char *what, size_t i, double r)
{
    if (!(r > 0.0 && r < INFINITY))
        return gj_fail(&g->base, GJ_ERR_INVALID, "%s[%zu] must be finite and > 0, got %s", what, i,
                       GJ_NUM(r));
    double m, I;
    if (!mass_of(g, r, &m, &I))
        return gj_fail(&g->base, GJ_ERR_INVALID,
                       "%s[%zu] = %s gives mass %s and inertia %s: both must be finite and > 0 "
                       "with finite inverses",
                       what, i, GJ_NUM(r), GJ_NUM(m), GJ_NUM(I));
    return GJ_OK;
}

static gj_status check_finite(gj_grains *g, const char *what, size_t n, const double *a)
{
    for (size_t i = 0; i < n; i++)
        if (!isfinite(a[i]))
            return gj_fail(&g->base, GJ_ERR_INVALID, "%s[%zu] must be finite, got %s", what, i,
                           GJ_NUM(a[i]));
    return GJ_OK;
}

/* A count of caller values whose byte size overflows size_t cannot describe
 * a real array. */
static gj_status check_count(gj_grains *g, const char *what, size_t n, size_t elsize)
{
    if (n > SIZE_MAX / elsize)
        return gj_fail(&g->base, GJ_ERR_SIZE, "%s = %zu values of %zu bytes overflow size_t", what, n,
                       elsize);
    return GJ_OK;
}

/* ---- Adding and removing ------------------------------------------------ */

GJ_API gj_status gj_grains_add(gj_grains *g, size_t n, const double *x, const double *y,
                               const double *vx, const double *vy, const double *w,
                               const double *r, uint64_t *ids_out)
{
    GJ_CHECK_HANDLE(g);
    GJ_CHECK_PTR(&g->base, x);
    GJ_CHECK_PTR(&g->base, y);
    GJ_CHECK_PTR(&g->base, r);
    /* Counts first: an impossible n must not make us read the arrays. */
    gj_status st = check_count(g, "n", n, sizeof(double));
    if (st != GJ_OK) return st;
    if (n > GJ_GRAINS_MAX_CAPACITY - g->count)
        return gj_fail(&g->base, GJ_ERR_SIZE,
                       "%zu grains plus %zu exceed the largest supported capacity (%zu grains)",
                       g->count, n, (size_t)GJ_GRAINS_MAX_CAPACITY);
    if (n > UINT64_MAX - g->next_id)
        return gj_fail(&g->base, GJ_ERR_SIZE, "adding %zu grains would run out of ids (next id %llu)",
                       n, (unsigned long long)g->next_id);
    const double *arrays[] = {x, y, vx, vy, w};
    const char *names[] = {"x", "y", "vx", "vy", "w"};
    for (int a = 0; a < 5 && st == GJ_OK; a++)
        if (arrays[a] != NULL) st = check_finite(g, names[a], n, arrays[a]);
    for (size_t i = 0; i < n && st == GJ_OK; i++) st = check_radius(g, "r", i, r[i]);
    if (st != GJ_OK) return st;
    if (n == 0) return GJ_OK;
    st = make_room(g, n);
    if (st != GJ_OK) return st;

    for (size_t k = 0; k < n; k++) {
        size_t i = g->count + k;
        double m, I;
        (void)mass_of(g, r[k], &m, &I);
        g->x[i] = x[k];
        g->y[i] = y[k];
        g->vx[i] = vx ? vx[k] : 0.0;
        g->vy[i] = vy ? vy[k] : 0.0;
        g->w[i] = w ? w[k] : 0.0;
        g->r[i] = r[k];
        g->m[i] = m;
        g->inv_m[i] = 1.0 / m;
        g->I[i] = I;
        g->inv_I[i] = 1.0 / I;
        g->flags[i] = 0;
        g->id[i] = g->next_id + k;
        map_insert(g->map, g->map_mask, g->map_shift, g->id[i], i);
        if (ids_out != NULL) ids_out[k] = g->id[i];
    }
    g->count += n;
    g->next_id += n;
    return GJ_OK;
}

void gj_grains_remove_at(gj_grains *g, size_t i)
{
    size_t last = g->count - 1;
    if (g->flags[i] & GJ_GRAIN_FROZEN) g->nfrozen--;
    map_erase(g, gj_grains_map_find(g, g->id[i]));
    if (i != last) {
        g->x[i] = g->x[last];
        g->y[i] = g->y[last];
        g->vx[i] = g->vx[last];
        g->vy[i] = g->vy[last];
        g->w[i] = g->w[last];
        g->r[i] = g->r[last];
        g->m[i] = g->m[last];
        g->inv_m[i] = g->inv_m[last];
        g->I[i] = g->I[last];
        g->inv_I[i] = g->inv_I[last];
        g->flags[i] = g->flags[last];
        g->id[i] = g->id[last];
        g->map[gj_grains_map_find(g, g->id[i])].index = i;
    }
    g->count = last;
}

static gj_status no_such_id(const gj_grains *g, uint64_t id)
{
    return gj_fail(&g->base, GJ_ERR_INVALID, "no grain has id %llu", (unsigned long long)id);
}

GJ_API gj_status gj_grains_remove(gj_grains *g, uint64_t id)
{
    GJ_CHECK_HANDLE(g);
    size_t s = gj_grains_map_find(g, id);
    if (s == GJ_GRAINS_EMPTY) return no_such_id(g, id);
    gj_grains_remove_at(g, g->map[s].index);
    return GJ_OK;
}

GJ_API gj_status gj_grains_remove_many(gj_grains *g, size_t n, const uint64_t *ids)
{
    GJ_CHECK_HANDLE(g);
    GJ_CHECK_COUNT(&g->base, n, sizeof(uint64_t));
    GJ_CHECK_PTR(&g->base, ids);
    if (n > g->count)
        return gj_fail(&g->base, GJ_ERR_SIZE, "cannot remove %zu grains: only %zu are held", n,
                       g->count);
    gj_status st = GJ_OK;
    /* Check every id first, marking its slot to catch repeats; unmark
     * before returning either way. */
    size_t checked = 0;
    for (; checked < n; checked++) {
        size_t s = gj_grains_map_find(g, ids[checked]);
        if (s == GJ_GRAINS_EMPTY) {
            st = gj_fail(&g->base, GJ_ERR_INVALID, "ids[%zu]: no grain has id %llu", checked,
                         (unsigned long long)ids[checked]);
            break;
        }
        if (g->map[s].index & SLOT_MARK) {
            st = gj_fail(&g->base, GJ_ERR_INVALID, "ids[%zu]: id %llu is listed twice", checked,
                         (unsigned long long)ids[checked]);
            break;
        }
        g->map[s].index |= SLOT_MARK;
    }
    /* A repeat stopped the loop at its second occurrence: the first is
     * among ids[0 .. checked - 1], marked once. */
    for (size_t k = 0; k < checked; k++) g->map[gj_grains_map_find(g, ids[k])].index &= ~SLOT_MARK;
    if (st != GJ_OK) return st;
    for (size_t k = 0; k < n; k++) gj_grains_remove_at(g, g->map[gj_grains_map_find(g, ids[k])].index);
    return GJ_OK;
}

GJ_API gj_status gj_grains_clear(gj_grains *g)
{
    GJ_CHECK_HANDLE(g);
    if (g->map != NULL)
        for (size_t s = 0; s <= g->map_mask; s++) g->map[s].index = GJ_GRAINS_EMPTY;
    g->count = 0;
    g->nfrozen = 0;
    return GJ_OK;
}

/* ---- Ids and indices ---------------------------------------------------- */

GJ_API gj_status gj_grains_index_of(const gj_grains *g, uint64_t id, size_t *index)
{
    GJ_OUT_ZERO(index);
    GJ_CHECK_HANDLE(g);
    GJ_CHECK_PTR(&g->base, index);
    size_t s = gj_grains_map_find(g, id);
    if (s == GJ_GRAINS_EMPTY) return no_such_id(g, id);
    *index = g->map[s].index;
    return GJ_OK;
}

static gj_status check_index(const gj_grains *g, size_t index)
{
    if (index >= g->count)
        return gj_fail(&g->base, GJ_ERR_RANGE, "index %zu is past the last grain (%zu grains)", index,
                       g->count);
    return GJ_OK;
}

GJ_API gj_status gj_grains_id_at(const gj_grains *g, size_t index, uint64_t *id)
{
    GJ_OUT_ZERO(id);
    GJ_CHECK_HANDLE(g);
    GJ_CHECK_PTR(&g->base, id);
    gj_status st = check_index(g, index);
    if (st != GJ_OK) return st;
    *id = g->id[index];
    return GJ_OK;
}

/* Output room n must hold count values. */
static gj_status check_room(const gj_grains *g, size_t n)
{
    if (n < g->count)
        return gj_fail(&g->base, GJ_ERR_SIZE, "n = %zu is less than the grain count %zu", n, g->count);
    return GJ_OK;
}

/* Input count n must equal count. */
static gj_status check_exact(gj_grains *g, size_t n)
{
    if (n != g->count)
        return gj_fail(&g->base, GJ_ERR_SIZE, "n = %zu must equal the grain count %zu", n, g->count);
    return GJ_OK;
}

GJ_API gj_status gj_grains_get_ids(const gj_grains *g, size_t n, uint64_t *out)
{
    GJ_CHECK_HANDLE(g);
    GJ_CHECK_PTR(&g->base, out);
    gj_status st = check_room(g, n);
    if (st != GJ_OK) return st;
    if (g->count > 0) memcpy(out, g->id, g->count * sizeof *out);
    return GJ_OK;
}

/* ---- Bulk access by column ----------------------------------------------- */

static const char *const column_names[] = {"x", "y", "vx", "vy", "w", "r", "m", "I"};

static double *column_array(const gj_grains *g, int column)
{
    switch (column) {
    case GJ_COLUMN_X: return g->x;
    case GJ_COLUMN_Y: return g->y;
    case GJ_COLUMN_VX: return g->vx;
    case GJ_COLUMN_VY: return g->vy;
    case GJ_COLUMN_W: return g->w;
    case GJ_COLUMN_R: return g->r;
    case GJ_COLUMN_M: return g->m;
    case GJ_COLUMN_I: return g->I;
    default: return NULL;
    }
}

static gj_status check_column(const gj_grains *g, int column)
{
    if (column < GJ_COLUMN_X || column > GJ_COLUMN_I)
        return gj_fail(&g->base, GJ_ERR_INVALID,
                       "column %d is not a gj_grains_column (GJ_COLUMN_X = 0 .. GJ_COLUMN_I = 7)", column);
    return GJ_OK;
}

GJ_API gj_status gj_grains_get_column(const gj_grains *g, int column, size_t n, double *out)
{
    GJ_CHECK_HANDLE(g);
    GJ_CHECK_PTR(&g->base, out);
    gj_status st = check_column(g, column);
    if (st == GJ_OK) st = check_room(g, n);
    if (st != GJ_OK) return st;
    if (g->count > 0) memcpy(out, column_array(g, column), g->count * sizeof *out);
    return GJ_OK;
}

/* Checks every entry of a bulk write to `column` before anything changes. */
static gj_status check_column_values(gj_grains *g, int column, const double *in)
{
    const char *name = column_names[column];
    const size_t n = g->count;
    gj_status st = check_finite(g, name, n, in);
    if (st != GJ_OK) return st;
    switch (column) {
    case GJ_COLUMN_VX:
    case GJ_COLUMN_VY:
    case GJ_COLUMN_W:
        for (size_t i = 0; i < n; i++)
            if ((g->flags[i] & GJ_GRAIN_FROZEN) && in[i] != 0.0)
                return gj_fail(&g->base, GJ_ERR_STATE,
                               "%s[%zu] = %s: grain %zu (id %llu) is frozen, so it must be 0 "
                               "(unfreeze it first)",
                               name, i, GJ_NUM(in[i]), i, (unsigned long long)g->id[i]);
        break;
    case GJ_COLUMN_R:
        for (size_t i = 0; i < n; i++) {
            st = check_radius(g, name, i, in[i]);
            if (st != GJ_OK) return st;
        }
        break;
    case GJ_COLUMN_M:
    case GJ_COLUMN_I:
        for (size_t i = 0; i < n; i++)
            if (!positive_with_inverse(in[i]))
                return gj_fail(&g->base, GJ_ERR_INVALID,
                               "%s[%zu] must be finite and > 0 with a finite inverse, got %s", name,
                               i, GJ_NUM(in[i]));
        break;
    default:
        break;
    }
    return GJ_OK;
}

GJ_API gj_status gj_grains_set_column(gj_grains *g, int column, size_t n, const double *in)
{
    GJ_CHECK_HANDLE(g);
    GJ_CHECK_PTR(&g->base, in);
    gj_status st = check_column(g, column);
    if (st == GJ_OK) st = check_exact(g, n);
    if (st == GJ_OK) st = check_column_values(g, column, in);
    if (st != GJ_OK) return st;
    const size_t count = g->count;
    switch (column) {
    case GJ_COLUMN_VX:
    case GJ_COLUMN_VY:
    case GJ_COLUMN_W: {
        /* Frozen grains were checked to receive 0; store +0 exactly. */
        double *a = column_array(g, column);
        for (size_t i = 0; i < count; i++) a[i] = (g->flags[i] & GJ_GRAIN_FROZEN) ? 0.0 : in[i];
        break;
    }
    case GJ_COLUMN_R:
        for (size_t i = 0; i < count; i++) {
            double m, I;
            (void)mass_of(g, in[i], &m, &I);
            int frozen = (g->flags[i] & GJ_GRAIN_FROZEN) != 0;
            g->r[i] = in[i];
            g->m[i] = m;
            g->I[i] = I;
            g->inv_m[i] = frozen ? 0.0 : 1.0 / m;
            g->inv_I[i] = frozen ? 0.0 : 1.0 / I;
        }
        break;
    case GJ_COLUMN_M:
        for (size_t i = 0; i < count; i++) {
            g->m[i] = in[i];
            g->inv_m[i] = (g->flags[i] & GJ_GRAIN_FROZEN) ? 0.0 : 1.0 / in[i];
        }
        break;
    case GJ_COLUMN_I:
        for (size_t i = 0; i < count; i++) {
            g->I[i] = in[i];
            g->inv_I[i] = (g->flags[i] & GJ_GRAIN_FROZEN) ? 0.0 : 1.0 / in[i];
        }
        break;
    default:
        if (count > 0) memcpy(column_array(g, column), in, count * sizeof *in);
        break;
    }
    return GJ_OK;
}

/* ---- Flags and freezing -------------------------------------------------- */

void gj_grains_freeze_at(gj_grains *g, size_t i)
{
    if (g->flags[i] & GJ_GRAIN_FROZEN) return;
    g->flags[i] |= GJ_GRAIN_FROZEN;
    g->vx[i] = g->vy[i] = g->w[i] = 0.0;
    g->inv_m[i] = g->inv_I[i] = 0.0;
    g->nfrozen++;
}

void gj_grains_unfreeze_at(gj_grains *g, size_t i)
{
    if (!(g->flags[i] & GJ_GRAIN_FROZEN)) return;
    g->flags[i] &= ~GJ_GRAIN_FROZEN;
    g->inv_m[i] = 1.0 / g->m[i];
    g->inv_I[i] = 1.0 / g->I[i];
    g->nfrozen--;
}

GJ_API gj_status gj_grains_get_flags(const gj_grains *g, size_t n, uint32_t *out)
{
    GJ_CHECK_HANDLE(g);
    GJ_CHECK_PTR(&g->base, out);
    gj_status st = check_room(g, n);
    if (st != GJ_OK) return st;
    if (g->count > 0) memcpy(out, g->flags, g->count * sizeof *out);
    return GJ_OK;
}

GJ_API gj_status gj_grains_set_flags(gj_grains *g, size_t n, const uint32_t *in)
{
    GJ_CHECK_HANDLE(g);
    GJ_CHECK_PTR(&g->base, in);
    gj_status st = check_exact(g, n);
    if (st != GJ_OK) return st;
    for (size_t i = 0; i < n; i++)
        if (in[i] & ~GJ_GRAIN_FROZEN)
            return gj_fail(&g->base, GJ_ERR_INVALID,
                           "flags[%zu] = 0x%x sets reserved bits 0x%x (only GJ_GRAIN_FROZEN = 0x1 "
                           "is defined)",
                           i, (unsigned)in[i], (unsigned)(in[i] & ~GJ_GRAIN_FROZEN));
    for (size_t i = 0; i < n; i++) {
        if (in[i] & GJ_GRAIN_FROZEN)
            gj_grains_freeze_at(g, i);
        else
            gj_grains_unfreeze_at(g, i);
    }
    return GJ_OK;
}

static gj_status freeze_id(gj_grains *g, uint64_t id, int freeze)
{
    GJ_CHECK_HANDLE(g);
    size_t s = gj_grains_map_find(g, id);
    if (s == GJ_GRAINS_EMPTY) return no_such_id(g, id);
    if (freeze)
        gj_grains_freeze_at(g, g->map[s].index);
    else
        gj_grains_unfreeze_at(g, g->map[s].index);
    return GJ_OK;
}

GJ_API gj_status gj_grains_freeze(gj_grains *g, uint64_t id)
{
    return freeze_id(g, id, 1);
}

GJ_API gj_status gj_grains_unfreeze(gj_grains *g, uint64_t id)
{
    return freeze_id(g, id, 0);
}

/* ---- Spatial sort ---------------------------------------------------------- */

/* Spreads the 32 bits of v over the even bits of a 64-bit word. */
static uint64_t spread_bits(uint64_t v)
{
    v &= UINT64_C(0xFFFFFFFF);
    v = (v | (v << 16)) & UINT64_C(0x0000FFFF0000FFFF);
    v = (v | (v << 8)) & UINT64_C(0x00FF00FF00FF00FF);
    v = (v | (v << 4)) & UINT64_C(0x0F0F0F0F0F0F0F0F);
    v = (v | (v << 2)) & UINT64_C(0x3333333333333333);
    v = (v | (v << 1)) & UINT64_C(0x5555555555555555);
    return v;
}

/* Cell coordinate relative to the lowest, clamped to [0, 2^32 - 1] (NaN,
 * which finite coordinates cannot give unless x / cell overflows, goes to the
 * top as well). */
static uint64_t cell_offset(double c, double lowest)
{
    double d = c - lowest;
    if (!(d < 4294967295.0)) return UINT64_C(4294967295);
    return d > 0.0 ? (uint64_t)d : 0;
}

GJ_API gj_status gj_grains_sort_spatial(gj_grains *g, double cell_size)
{
    GJ_CHECK_HANDLE(g);
    if (!(cell_size > 0.0 && cell_size < INFINITY))
        return gj_fail(&g->base, GJ_ERR_INVALID, "cell_size must be finite and > 0, got %s",
                       GJ_NUM(cell_size));
    const size_t n = g->count;
    if (n < 2) return GJ_OK;
    gj_grains_sort_pair *a = g->sort_a, *b = g->sort_b;

    /* Pass 1: the cells floor(x / cell_size), floor(y / cell_size), kept
     * as doubles in b (16 bytes per grain), and the lowest of each. */
    double *cell = (double *)(void *)b;
    double lo_x = INFINITY, lo_y = INFINITY;
    for (size_t i = 0; i < n; i++) {
        double cx = floor(g->x[i] / cell_size), cy = floor(g->y[i] / cell_size);
        cell[2 * i] = cx;
        cell[2 * i + 1] = cy;
        if (cx < lo_x) lo_x = cx;
        if (cy < lo_y) lo_y = cy;
    }
    /* Pass 2: Morton keys counted from the lowest cell, whether they are
     * already in order (then the stable sort is the identity: nothing to
     * do, the common case of a periodic re-sort), and which bits occur. */
    int sorted = 1;
    uint64_t prev = 0, bits = 0;
    for (size_t i = 0; i < n; i++) {
        uint64_t key = spread_bits(cell_offset(cell[2 * i], lo_x)) |
                       (spread_bits(cell_offset(cell[2 * i + 1], lo_y)) << 1);
        a[i].key = key;
        a[i].index = i;
        sorted &= key >= prev;
        prev = key;
        bits |= key;
    }
    if (sorted) return GJ_OK;

    /* LSD radix sort, 8 bits per pass (stable), over the bytes in use; a
     * pass in which every key has the same digit is skipped. */
    int digits = 0;
    while (digits < 8 && (bits >> (8 * digits)) != 0) digits++;
    size_t hist[8][256];
    memset(hist, 0, (size_t)digits * sizeof hist[0]);
    for (size_t i = 0; i < n; i++)
        for (int d = 0; d < digits; d++) hist[d][(a[i].key >> (8 * d)) & 0xFF]++;
    for (int d = 0; d < digits; d++) {
        size_t *h = hist[d];
        if (h[(a[0].key >> (8 * d)) & 0xFF] == n) continue;
        size_t sum = 0;
        for (int v = 0; v < 256; v++) {
            size_t c = h[v];
            h[v] = sum;
            sum += c;
        }
        for (size_t i = 0; i < n; i++) b[h[(a[i].key >> (8 * d)) & 0xFF]++] = a[i];
        gj_grains_sort_pair *t = a;
        a = b;
        b = t;
    }

    /* a[k].index is the old index of the grain that goes to k. */
    size_t k = 0;
    while (k < n && a[k].index == k) k++;
    if (k == n) return GJ_OK; /* already in order */

    /* Gather each array through the free pair buffer b (16 bytes per
     * grain, room for any one array). */
    double *tmp = (double *)(void *)b;
    double *dbl[10] = {g->x, g->y, g->vx, g->vy, g->w, g->r, g->m, g->inv_m, g->I, g->inv_I};
    for (int f = 0; f < 10; f++) {
        const double *src = dbl[f];
        for (size_t i = 0; i < n; i++) tmp[i] = src[a[i].index];
        memcpy(dbl[f], tmp, n * sizeof *tmp);
    }
    uint32_t *tmp32 = (uint32_t *)(void *)b;
    for (size_t i = 0; i < n; i++) tmp32[i] = g->flags[a[i].index];
    memcpy(g->flags, tmp32, n * sizeof *tmp32);
    uint64_t *tmp64 = (uint64_t *)(void *)b;
    for (size_t i = 0; i < n; i++) tmp64[i] = g->id[a[i].index];
    memcpy(g->id, tmp64, n * sizeof *tmp64);

    /* The map: one sequential sweep through the slots with the inverse
     * permutation (new index of each old one, in b, now free), instead of
     * a lookup per grain at a random slot. */
    size_t *moved_to = (size_t *)(void *)b;
    for (size_t i = 0; i < n; i++) moved_to[a[i].index] = i;
    for (size_t s = 0; s <= g->map_mask; s++)
        if (g->map[s].index != GJ_GRAINS_EMPTY) g->map[s].index = moved_to[g->map[s].index];
    return GJ_OK;
}

/* ---- Diagnostics ------------------------------------------------------------ */

GJ_API gj_status gj_grains_kinetic_energy(const gj_grains *g, double *translational, double *rotational)
{
    GJ_OUT_NAN(translational);
    GJ_OUT_NAN(rotational);
    GJ_CHECK_HANDLE(g);
    GJ_CHECK_PTR(&g->base, translational);
    GJ_CHECK_PTR(&g->base, rotational);
    double et = 0.0, er = 0.0;
    for (size_t i = 0; i < g->count; i++) {
        if (g->flags[i] & GJ_GRAIN_FROZEN) continue;
        et += g->m[i] * (g->vx[i] * g->vx[i] + g->vy[i] * g->vy[i]);
        er += g->I[i] * g->w[i] * g->w[i];
    }
    *translational = 0.5 * et;
    *rotational = 0.5 * er;
    return GJ_OK;
}

GJ_API gj_status gj_grains_momentum(const gj_grains *g, double *px, double *py,
                                    double *angular_momentum_about_origin)
{
    GJ_OUT_NAN(px);
    GJ_OUT_NAN(py);
    GJ_OUT_NAN(angular_momentum_about_origin);
    GJ_CHECK_HANDLE(g);
    GJ_CHECK_PTR(&g->base, px);
    GJ_CHECK_PTR(&g->base, py);
    GJ_CHECK_PTR(&g->base, angular_momentum_about_origin);
    double sx = 0.0, sy = 0.0, sl = 0.0;
    for (size_t i = 0; i < g->count; i++) {
        if (g->flags[i] & GJ_GRAIN_FROZEN) continue;
        double mx = g->m[i] * g->vx[i], my = g->m[i] * g->vy[i];
        sx += mx;
        sy += my;
        sl += g->x[i] * my - g->y[i] * mx + g->I[i] * g->w[i];
    }
    *px = sx;
    *py = sy;
    *angular_momentum_about_origin = sl;
    return GJ_OK;
}

/* ---- Invariant check (tests and debugging) -------------------------------- */

#define BROKEN(...) gj_fail(&g->base, GJ_ERR_STATE, __VA_ARGS__)

gj_status gj_grains_check(gj_grains *g)
{
    if (g->count > g->capacity) return BROKEN("count %zu > capacity %zu", g->count, g->capacity);
    if (g->capacity == 0) {
        if (g->block || g->x || g->map) return BROKEN("capacity 0 but a block is allocated");
        return g->nfrozen == 0 ? GJ_OK : BROKEN("no grains but nfrozen = %zu", g->nfrozen);
    }
    size_t frozen = 0;
    for (size_t i = 0; i < g->count; i++) {
        const double v[] = {g->x[i], g->y[i], g->vx[i], g->vy[i], g->w[i],
                            g->r[i], g->m[i], g->inv_m[i], g->I[i], g->inv_I[i]};
        for (int k = 0; k < 10; k++)
            if (!isfinite(v[k])) return BROKEN("grain %zu: quantity %d is %s", i, k, GJ_NUM(v[k]));
        if (!(g->r[i] > 0.0)) return BROKEN("grain %zu: r = %s", i, GJ_NUM(g->r[i]));
        if (!positive_with_inverse(g->m[i]) || !positive_with_inverse(g->I[i]))
            return BROKEN("grain %zu: m = %s, I = %s", i, GJ_NUM(g->m[i]), GJ_NUM(g->I[i]));
        if (g->flags[i] & ~GJ_GRAIN_FROZEN)
            return BROKEN("grain %zu: reserved flag bits 0x%x", i, (unsigned)g->flags[i]);
        if (g->flags[i] & GJ_GRAIN_FROZEN) {
            frozen++;
            if (g->inv_m[i] != 0.0 || g->inv_I[i] != 0.0)
                return BROKEN("grain %zu: frozen with nonzero inverse mass or inertia", i);
            if (g->vx[i] != 0.0 || g->vy[i] != 0.0 || g->w[i] != 0.0)
                return BROKEN("grain %zu: frozen but moving", i);
        } else if (g->inv_m[i] != 1.0 / g->m[i] || g->inv_I[i] != 1.0 / g->I[i]) {
            return BROKEN("grain %zu: inverse mass or inertia is not 1 / m or 1 / I", i);
        }
        if (g->id[i] >= g->next_id)
            return BROKEN("grain %zu: id %llu not below next_id %llu", i,
                          (unsigned long long)g->id[i], (unsigned long long)g->next_id);
        size_t s = gj_grains_map_find(g, g->id[i]);
        if (s == GJ_GRAINS_EMPTY || g->map[s].index != i)
            return BROKEN("grain %zu: id %llu does not map back to it", i,
                          (unsigned long long)g->id[i]);
    }
    if (frozen != g->nfrozen) return BROKEN("nfrozen = %zu but %zu grains are frozen", g->nfrozen, frozen);
    /* The map holds exactly count entries (so no stale ids), each within a
     * run from its home slot. Together with the lookups above this also
     * proves the ids distinct. */
    size_t used = 0;
    for (size_t s = 0; s <= g->map_mask; s++) {
        if (g->map[s].index == GJ_GRAINS_EMPTY) continue;
        used++;
        if (g->map[s].index >= g->count)
            return BROKEN("map slot %zu holds index %zu past the count", s, g->map[s].index);
        if (g->id[g->map[s].index] != g->map[s].id)
            return BROKEN("map slot %zu: id %llu points at grain %zu of another id", s,
                          (unsigned long long)g->map[s].id, g->map[s].index);
    }
    if (used != g->count) return BROKEN("map holds %zu entries for %zu grains", used, g->count);
    if (2 * g->capacity > g->map_mask + 1) return BROKEN("map more than half full at capacity");
    return GJ_OK;
}

/* ---- Checkpoint (base/ckpt_format.h) ------------------------------------------------- */

/* Bytes per grain in the file: eight doubles, the flags and the id. */
#define GRAINS_CKPT_BYTES (8 * 8 + 4 + 8)

void gj_grains_ckpt_save(const gj_grains *g, gj_ckw *w)
{
    gj_ckw_params(w, &g->base);
    gj_ckw_u64(w, g->count);
    gj_ckw_u64(w, g->next_id);
    /* inv_m and inv_I are not written: the invariants make them 1 / m and
     * 1 / I, or 0 for a frozen grain, exactly. */
    const double *dbl[8] = {g->x, g->y, g->vx, g->vy, g->w, g->r, g->m, g->I};
    for (int k = 0; k < 8; k++) gj_ckw_f64s(w, dbl[k], g->count);
    for (size_t i = 0; i < g->count; i++) gj_ckw_u32(w, g->flags[i]);
    for (size_t i = 0; i < g->count; i++) gj_ckw_u64(w, g->id[i]);
}

/* Every invariant of grains_internal.h, for grain i of a loaded handle
 * whose arrays, flags and ids are in place (inverses and map not yet). */
static gj_status check_loaded_grain(gj_ckr *r, const gj_grains *g, size_t i)
{
    if (!(g->r[i] > 0.0))
        return gj_ckr_fail(r, GJ_ERR_PARSE, "grain %zu: r must be > 0, got %s", i, GJ_NUM(g->r[i]));
    if (!positive_with_inverse(g->m[i]) || !positive_with_inverse(g->I[i]))
        return gj_ckr_fail(r, GJ_ERR_PARSE,
                           "grain %zu: m = %s and I = %s must be > 0 with finite inverses", i,
                           GJ_NUM(g->m[i]), GJ_NUM(g->I[i]));
    if (g->flags[i] & ~GJ_GRAIN_FROZEN)
        return gj_ckr_fail(r, GJ_ERR_PARSE, "grain %zu: flags 0x%x use reserved bits", i,
                           (unsigned)g->flags[i]);
    if ((g->flags[i] & GJ_GRAIN_FROZEN) && (g->vx[i] != 0.0 || g->vy[i] != 0.0 || g->w[i] != 0.0))
        return gj_ckr_fail(r, GJ_ERR_PARSE, "grain %zu: frozen but moving (vx %s, vy %s, w %s)", i,
                           GJ_NUM(g->vx[i]), GJ_NUM(g->vy[i]), GJ_NUM(g->w[i]));
    if (g->id[i] >= g->next_id)
        return gj_ckr_fail(r, GJ_ERR_PARSE, "grain %zu: id %llu is not below next_id %llu", i,
                           (unsigned long long)g->id[i], (unsigned long long)g->next_id);
    return GJ_OK;
}

gj_status gj_grains_ckpt_load(gj_ckr *r, gj_grains **out)
{
    *out = NULL;
    gj_grains *g;
    if (gj_grains_create(&g) != GJ_OK) return gj_ckr_nomem(r, "a grains handle");
    size_t n = 0;
    uint64_t next_id = 0;
    gj_status st = gj_ckr_params(r, &g->base);
    if (st == GJ_OK) st = gj_ckr_count(r, "count", GRAINS_CKPT_BYTES, &n);
    if (st == GJ_OK) st = gj_ckr_u64(r, "next_id", &next_id);
    if (st == GJ_OK && n > GJ_GRAINS_MAX_CAPACITY)
        st = gj_ckr_fail(r, GJ_ERR_PARSE, "count %zu exceeds the largest supported (%zu grains)",
                         n, (size_t)GJ_GRAINS_MAX_CAPACITY);
    /* The capacity is not restored (it would let a file ask for any amount
     * of memory): the loaded handle holds exactly the grains. */
    if (st == GJ_OK && n > 0 && gj_grains_grow(g, n) != GJ_OK) st = gj_ckr_nomem(r, "the grains");
    if (st != GJ_OK) {
        gj_grains_destroy(g);
        return st;
    }
    g->next_id = next_id;
    static const char *const names[8] = {"x", "y", "vx", "vy", "w", "r", "m", "I"};
    double *dbl[8] = {g->x, g->y, g->vx, g->vy, g->w, g->r, g->m, g->I};
    for (int k = 0; k < 8 && st == GJ_OK; k++) st = gj_ckr_f64s(r, names[k], dbl[k], n, 1);
    for (size_t i = 0; i < n && st == GJ_OK; i++) st = gj_ckr_u32(r, "flags", &g->flags[i]);
    for (size_t i = 0; i < n && st == GJ_OK; i++) st = gj_ckr_u64(r, "id", &g->id[i]);
    if (st == GJ_OK) st = gj_ckr_end(r);
    for (size_t i = 0; i < n && st == GJ_OK; i++) {
        st = check_loaded_grain(r, g, i);
        if (st != GJ_OK) break;
        if (gj_grains_map_find(g, g->id[i]) != GJ_GRAINS_EMPTY) {
            st = gj_ckr_fail(r, GJ_ERR_PARSE, "grain %zu: id %llu is also grain %zu's", i,
                             (unsigned long long)g->id[i],
                             g->map[gj_grains_map_find(g, g->id[i])].index);
            break;
        }
        map_insert(g->map, g->map_mask, g->map_shift, g->id[i], i);
        if (g->flags[i] & GJ_GRAIN_FROZEN) {
            g->inv_m[i] = g->inv_I[i] = 0.0;
            g->nfrozen++;
        } else {
            g->inv_m[i] = 1.0 / g->m[i];
            g->inv_I[i] = 1.0 / g->I[i];
        }
        g->count = i + 1;
    }
    if (st != GJ_OK) {
        gj_grains_destroy(g);
        return st;
    }
    *out = g;
    return GJ_OK;
}

void gj_grains_ckpt_swap(gj_grains *live, gj_grains *staged)
{
    gj_grains t = *live;
    *live = *staged;
    *staged = t;
}

/* Reuse of the pair search across steps; see pairlist.h. */
#include "engine/pairlist.h"

#include "base/grow.h"

#include <stdlib.h>
#include <string.h>

void gj_pairlist_init(gj_pairlist *L)
{
    memset(L, 0, sizeof *L);
    gj_cell_pairs_init(&L->cand);
    gj_cell_pairs_init(&L->spare);
}

void gj_pairlist_free(gj_pairlist *L)
{
    free(L->grain);
    free(L->id);
    free(L->x0);
    free(L->y0);
    free(L->r);
    free(L->pos);
    gj_cell_pairs_free(&L->cand);
    gj_cell_pairs_free(&L->spare);
    gj_pairlist_init(L);
}

void gj_pairlist_forget(gj_pairlist *L)
{
    L->valid = 0;
    L->staged = 0;
}

/* Room for n slots in every per-slot array (they share one capacity); the
 * contents are kept, so a failure leaves a valid list valid. */
static int reserve_slots(gj_pairlist *L, size_t n)
{
    const gj_grow_array arrays[] = {
        {(void **)&L->grain, sizeof *L->grain}, {(void **)&L->id, sizeof *L->id},
        {(void **)&L->x0, sizeof *L->x0},       {(void **)&L->y0, sizeof *L->y0},
        {(void **)&L->r, sizeof *L->r},         {(void **)&L->pos, sizeof *L->pos}};
    return gj_grow_together(arrays, sizeof arrays / sizeof arrays[0], &L->cap, n);
}

static int reserve_pairs(gj_cell_pairs *p, size_t n)
{
    return gj_grow((void **)&p->pairs, &p->capacity, n, sizeof *p->pairs);
}

int gj_pairlist_holds(gj_pairlist *L, const gj_grains *g, double margin, double skin, double lx,
                      double ly)
{
    const size_t n = g->count;
    L->staged = 0; /* a build staged by a step that failed is void */
    if (!L->valid || !(skin > 0.0) || L->n != n || L->margin != margin || L->skin != skin ||
        L->lx != lx || L->ly != ly)
        return 0;
    /* Moved by skin / 2 or more: a pair outside the list may have closed in. */
    const double limit2 = 0.25 * skin * skin;
    for (size_t s = 0; s < n; s++) {
        size_t k = L->grain[s];
        if (k >= n || g->id[k] != L->id[s]) { /* renumbered, or gone */
            size_t at = gj_grains_map_find(g, L->id[s]);
            if (at == GJ_GRAINS_EMPTY) return 0;
            k = L->grain[s] = g->map[at].index;
        }
        if (g->r[k] != L->r[s]) return 0;
        double x = g->x[k], y = g->y[k];
        double dx = gj_min_image(x - L->x0[s], lx), dy = gj_min_image(y - L->y0[s], ly);
        if (dx * dx + dy * dy >= limit2) return 0;
        L->pos[s] = (gj_pairlist_pos){x, y, L->r[s]};
    }
    return 1;
}

gj_status gj_pairlist_stage(gj_pairlist *L, gj_cells *cells, const gj_grains *g, double margin,
                            double skin, double rmax, double lx, double ly, gj_cell_pairs *out)
{
    const size_t n = g->count;
    L->staged = 0;
    if (reserve_slots(L, n) != 0) return GJ_ERR_NOMEM;
    gj_status st = gj_cells_build(cells, n, g->x, g->y, 2.0 * rmax + margin + skin, lx, ly);
    /* Without a skin nothing is kept: the search writes the step's pairs
     * straight into out, and the filter has nothing to do. */
    const int direct = !(skin > 0.0);
    if (st == GJ_OK)
        st = gj_cells_pairs_by_slot(cells, g->x, g->y, g->r, margin + skin, direct ? out : &L->spare);
    if (st != GJ_OK) return st;
    if (!direct && reserve_pairs(out, L->spare.count) != 0) return GJ_ERR_NOMEM;
    for (size_t s = 0; s < n; s++) {
        size_t k = cells->order[s];
        L->pos[s] = (gj_pairlist_pos){g->x[k], g->y[k], g->r[k]};
    }
    L->staged = direct ? 2 : 1;
    return GJ_OK;
}

/* The list now holds n slots found with this margin, skin and period. */
static void hold(gj_pairlist *L, size_t n, double margin, double skin, double lx, double ly)
{
    L->n = n;
    L->margin = margin;
    L->skin = skin;
    L->lx = lx;
    L->ly = ly;
    L->valid = 1;
}

void gj_pairlist_commit(gj_pairlist *L, const gj_cells *cells, const gj_grains *g, double margin,
                        double skin, double lx, double ly)
{
    if (!L->staged) return;
    const size_t n = g->count;
    if (L->staged == 2) {
        /* Without a skin nothing is kept: the step needs only the slot map,
         * and the list holds for no later step. */
        memcpy(L->grain, cells->order, n * sizeof *L->grain);
        L->n = n;
        L->valid = 0;
        L->staged = 0;
        return;
    }
    gj_cell_pairs t = L->cand; /* the staged candidates become the list's */
    L->cand = L->spare;
    L->spare = t;
    for (size_t s = 0; s < n; s++) {
        size_t k = cells->order[s];
        L->grain[s] = k;
        L->id[s] = g->id[k];
        L->x0[s] = g->x[k];
        L->y0[s] = g->y[k];
        L->r[s] = g->r[k];
    }
    hold(L, n, margin, skin, lx, ly);
    L->staged = 0;
}

gj_status gj_pairlist_filter(const gj_pairlist *L, double margin, double lx, double ly,
                             gj_cell_pairs *out)
{
    if (L->staged == 2) return GJ_OK; /* staged without a skin: out holds the pairs */
    if (reserve_pairs(out, gj_pairlist_candidates(L)) != 0) return GJ_ERR_NOMEM;
    gj_pairlist_refilter(L, margin, lx, ly, out);
    return GJ_OK;
}

void gj_pairlist_refilter(const gj_pairlist *L, double margin, double lx, double ly,
                          gj_cell_pairs *out)
{
    if (L->staged == 2) return; /* staged without a skin: out holds the pairs */
    const gj_cell_pairs *cand = L->staged ? &L->spare : &L->cand;
    const gj_cell_pair *c = cand->pairs;
    const gj_pairlist_pos *pos = L->pos;
    gj_cell_pair *dst = out->pairs;
    size_t count = 0;
    /* Written always, kept by the test: no branch to mispredict. */
    for (size_t k = 0; k < cand->count; k++) {
        const gj_pairlist_pos *a = &pos[c[k].i], *b = &pos[c[k].j];
        double dx = gj_min_image(b->x - a->x, lx), dy = gj_min_image(b->y - a->y, ly);
        double reach = a->r + b->r + margin;
        dst[count] = (gj_cell_pair){c[k].i, c[k].j, dx, dy};
        count += dx * dx + dy * dy < reach * reach;
    }
    out->count = count;
}

/* ---- Checkpoint ---------------------------------------------------------- */

/* The list's part of the stepper's checkpoint section (version 2 on):
 * whether it is kept, its geometry, its slots by id and its candidates by
 * slot; the next steps filter it in its order, so a run that goes on from
 * a load sees the pairs in the order it would have. */
void gj_pairlist_ckpt_save(const gj_pairlist *L, gj_ckw *w)
{
    /* Without a skin nothing is kept (valid stays 0): not saved. */
    const int keep = L->valid;
    gj_ckw_u64(w, keep ? 1 : 0);
    if (!keep) return;
    gj_ckw_f64(w, L->margin);
    gj_ckw_f64(w, L->skin);
    gj_ckw_f64(w, L->lx);
    gj_ckw_f64(w, L->ly);
    gj_ckw_u64(w, L->n);
    for (size_t k = 0; k < L->n; k++) {
        gj_ckw_u64(w, L->id[k]);
        gj_ckw_f64(w, L->x0[k]);
        gj_ckw_f64(w, L->y0[k]);
        gj_ckw_f64(w, L->r[k]);
    }
    gj_ckw_u64(w, L->cand.count);
    for (size_t k = 0; k < L->cand.count; k++) {
        gj_ckw_u64(w, L->cand.pairs[k].i);
        gj_ckw_u64(w, L->cand.pairs[k].j);
    }
}

static int compare_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return (x > y) - (x < y);
}

/* The list of a stepper section saved by gj_pairlist_ckpt_save() into an
 * empty L. Slots get no grain index (SIZE_MAX):
 * the next step finds each by id, or builds if one is missing. Ids must be
 * distinct, candidates a < b < n. */
gj_status gj_pairlist_ckpt_load(gj_ckr *r, gj_pairlist *L)
{
    uint64_t valid;
    gj_status st = gj_ckr_u64(r, "pair list flag", &valid);
    if (st != GJ_OK) return st;
    if (valid > 1) return gj_ckr_fail(r, GJ_ERR_PARSE, "pair list flag is %llu, not 0 or 1",
                                      (unsigned long long)valid);
    if (valid == 0) return GJ_OK;
    double margin, skin, lx, ly;
    st = gj_ckr_nonneg(r, "pair list margin", &margin);
    if (st == GJ_OK) st = gj_ckr_nonneg(r, "pair list skin", &skin);
    if (st == GJ_OK) st = gj_ckr_nonneg(r, "pair list period x", &lx);
    if (st == GJ_OK) st = gj_ckr_nonneg(r, "pair list period y", &ly);
    size_t n, m;
    if (st == GJ_OK) st = gj_ckr_count(r, "pair list slots", 32, &n);
    if (st != GJ_OK) return st;
    size_t cap = n > 0 ? n : 1;
    L->grain = malloc(cap * sizeof *L->grain);
    L->id = malloc(cap * sizeof *L->id);
    L->x0 = malloc(cap * sizeof *L->x0);
    L->y0 = malloc(cap * sizeof *L->y0);
    L->r = malloc(cap * sizeof *L->r);
    L->pos = malloc(cap * sizeof *L->pos);
    uint64_t *sorted = malloc(cap * sizeof *sorted);
    if (!L->grain || !L->id || !L->x0 || !L->y0 || !L->r || !L->pos || !sorted) {
        free(sorted);
        return gj_ckr_nomem(r, "the pair list");
    }
    L->cap = cap;
    for (size_t k = 0; k < n && st == GJ_OK; k++) {
        L->grain[k] = SIZE_MAX;
        st = gj_ckr_u64(r, "pair list id", &L->id[k]);
        if (st == GJ_OK) st = gj_ckr_finite(r, "pair list x", &L->x0[k]);
        if (st == GJ_OK) st = gj_ckr_finite(r, "pair list y", &L->y0[k]);
        if (st == GJ_OK) st = gj_ckr_finite(r, "pair list radius", &L->r[k]);
        sorted[k] = L->id[k];
    }
    if (st == GJ_OK && n > 1) {
        qsort(sorted, n, sizeof *sorted, compare_u64);
        for (size_t k = 1; k < n && st == GJ_OK; k++)
            if (sorted[k] == sorted[k - 1])
                st = gj_ckr_fail(r, GJ_ERR_PARSE, "pair list: id %llu is in two slots",
                                 (unsigned long long)sorted[k]);
    }
    free(sorted);
    if (st == GJ_OK) st = gj_ckr_count(r, "pair list candidates", 16, &m);
    if (st != GJ_OK) return st;
    L->cand.pairs = malloc((m > 0 ? m : 1) * sizeof *L->cand.pairs);
    if (L->cand.pairs == NULL) return gj_ckr_nomem(r, "the pair list");
    L->cand.capacity = m > 0 ? m : 1;
    for (size_t k = 0; k < m; k++) {
        size_t a, b;
        st = gj_ckr_size(r, "pair list candidate a", &a);
        if (st == GJ_OK) st = gj_ckr_size(r, "pair list candidate b", &b);
        if (st != GJ_OK) return st;
        if (!(a < b && b < n))
            return gj_ckr_fail(r, GJ_ERR_PARSE,
                               "pair list candidate %zu: slots %zu, %zu are not a < b < %zu", k, a,
                               b, n);
        L->cand.pairs[k] = (gj_cell_pair){a, b, 0.0, 0.0};
        L->cand.count = k + 1;
    }
    hold(L, n, margin, skin, lx, ly);
    return GJ_OK;
}

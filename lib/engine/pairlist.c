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
    L->n = n;
    L->margin = margin;
    L->skin = skin;
    L->lx = lx;
    L->ly = ly;
    L->valid = 1;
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

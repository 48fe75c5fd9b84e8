/* Dense packings by radius growth; see pack.h. */
#include "pack.h"

#include <math.h>
#include <stdlib.h>

#include "cells.h"
#include "separate.h"

static void wrap(size_t n, double *c, double period)
{
    if (period <= 0.0) return;
    for (size_t k = 0; k < n; k++) {
        c[k] -= period * floor(c[k] / period);
        if (c[k] >= period) c[k] = 0.0;
    }
}

/* Drops the pairs of two fixed grains (w = 0 both): nothing can move them,
 * and their overlap is not this packing's to judge. */
static void drop_fixed_pairs(gj_cell_pairs *pairs, const double *w)
{
    size_t kept = 0;
    for (size_t k = 0; k < pairs->count; k++) {
        const gj_cell_pair *p = &pairs->pairs[k];
        if (w[p->i] == 0.0 && w[p->j] == 0.0) continue;
        pairs->pairs[kept++] = *p;
    }
    pairs->count = kept;
}

/* Relaxes the discs of radii rs until the largest overlap is below tol or
 * max_rounds rounds are spent; returns the largest overlap found by the
 * last full pair search. */
static gj_status relax(size_t n, double *x, double *y, const double *rs, const double *w,
                       int any_fixed, double lx, double ly, double tol, size_t max_rounds,
                       gj_cells *cells, gj_cell_pairs *pairs, gj_pack_stats *st, double *worst)
{
    double rmax = 0.0;
    for (size_t k = 0; k < n; k++) rmax = fmax(rmax, rs[k]);
    /* A margin catches pairs that a round of pushes brings into contact. */
    const double margin = 0.2 * rmax;
    *worst = INFINITY;
    for (size_t round = 0; round < max_rounds; round++) {
        wrap(n, x, lx);
        wrap(n, y, ly);
        gj_status s = gj_cells_build(cells, n, x, y, 2.0 * rmax + margin, lx, ly);
        if (s == GJ_OK) s = gj_cells_pairs(cells, x, y, rs, margin, pairs);
        if (s != GJ_OK) return s;
        if (any_fixed) drop_fixed_pairs(pairs, w);
        st->rounds++;
        gj_separate_stats sep;
        /* Zero slop: remove every overlap; the pass count bounds a round. */
        s = gj_separate(pairs->pairs, pairs->count, x, y, rs, w, lx, ly, 8, 0.0, &sep);
        if (s != GJ_OK) return s;
        st->passes += sep.passes;
        *worst = sep.max_overlap;
        if (sep.max_overlap <= tol) {
            /* Confirm with a fresh search: pushes may have created pairs
             * beyond the margin. */
            wrap(n, x, lx);
            wrap(n, y, ly);
            s = gj_cells_build(cells, n, x, y, 2.0 * rmax, lx, ly);
            if (s == GJ_OK) s = gj_cells_pairs(cells, x, y, rs, 0.0, pairs);
            if (s != GJ_OK) return s;
            if (any_fixed) drop_fixed_pairs(pairs, w);
            double found = 0.0;
            for (size_t k = 0; k < pairs->count; k++) {
                const gj_cell_pair *p = &pairs->pairs[k];
                double d = sqrt(p->dx * p->dx + p->dy * p->dy);
                found = fmax(found, (rs[p->i] + rs[p->j] - d) / fmin(rs[p->i], rs[p->j]));
            }
            *worst = found;
            if (found <= tol) return GJ_OK;
        }
    }
    return GJ_OK;
}

gj_status gj_pack_grow(size_t n, double *x, double *y, const double *r, double lx, double ly,
                       double s0, size_t stages, double tol, size_t max_rounds,
                       gj_pack_stats *stats)
{
    return gj_pack_grow_kinds(n, x, y, r, NULL, lx, ly, s0, stages, tol, max_rounds, stats);
}

gj_status gj_pack_grow_kinds(size_t n, double *x, double *y, const double *r,
                             const unsigned char *kind, double lx, double ly, double s0,
                             size_t stages, double tol, size_t max_rounds, gj_pack_stats *stats)
{
    gj_pack_stats st = {0, 0, 0.0};
    if (stats) *stats = st;
    if (n == 0) return GJ_OK;
    if (!(s0 > 0.0 && s0 <= 1.0) || stages == 0 || !(tol >= 0.0)) return GJ_ERR_INVALID;
    if (n > SIZE_MAX / 2 / sizeof(double)) return GJ_ERR_SIZE;
    double *rs = malloc(2 * n * sizeof *rs);
    if (rs == NULL) return GJ_ERR_NOMEM;
    double *w = rs + n;
    int any_fixed = 0;
    for (size_t k = 0; k < n; k++) { /* equal shares; a fixed grain takes none */
        w[k] = kind != NULL && kind[k] == GJ_PACK_FIXED ? 0.0 : 1.0;
        any_fixed |= w[k] == 0.0;
    }
    gj_cells cells;
    gj_cell_pairs pairs;
    gj_cells_init(&cells);
    gj_cell_pairs_init(&pairs);
    gj_status s = GJ_OK;
    double worst = 0.0;
    for (size_t stage = 1; stage <= stages && s == GJ_OK; stage++) {
        double scale = s0 + (1.0 - s0) * (double)stage / (double)stages;
        /* Only growing grains are scaled: shrunk, fixed ones would open gaps
         * that a growing grain could enter and then be caged in. */
        for (size_t k = 0; k < n; k++)
            rs[k] = kind != NULL && kind[k] != GJ_PACK_GROW ? r[k] : scale * r[k];
        int last = stage == stages;
        /* Intermediate stages only need to be roughly overlap-free. */
        s = relax(n, x, y, rs, w, any_fixed, lx, ly, last ? tol : fmax(tol, 0.02), last ? max_rounds : 50,
                  &cells, &pairs, &st, &worst);
    }
    wrap(n, x, lx);
    wrap(n, y, ly);
    st.max_overlap = worst;
    if (s == GJ_OK && worst > tol) s = GJ_ERR_NUMERIC;
    gj_cells_free(&cells);
    gj_cell_pairs_free(&pairs);
    free(rs);
    if (stats) *stats = st;
    return s;
}

/* Overlap removal at the position level; see separate.h. */
#include "separate.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>

/* A push smaller than this fraction of the slop is not made. */
#define GJ_SEPARATE_NEGLIGIBLE 1e-3

/* Pushes grain i out of the wall to within slop; returns its overlap
 * before the push, over its radius. */
static double wall_push(const gj_target_geom *t, gj_sep_body *b, double slop)
{
    double nx, ny, d = gj_target_geom_distance(t, b->x, b->y, &nx, &ny);
    double excess = b->r * (1.0 - slop) - d;
    if (excess > 0.0) {
        b->x += excess * nx;
        b->y += excess * ny;
    }
    return (b->r - d) / b->r;
}

/* The grain count the pairs refer to. */
static size_t grains_referenced(const gj_cell_pair *pairs, size_t npairs)
{
    size_t n = 0;
    for (size_t k = 0; k < npairs; k++) {
        if (pairs[k].i >= n) n = pairs[k].i + 1;
        if (pairs[k].j >= n) n = pairs[k].j + 1;
    }
    return n;
}

gj_status gj_separate(const gj_cell_pair *pairs, size_t npairs, double *x, double *y,
                      const double *r, const double *inv_m, double lx, double ly,
                      size_t max_passes, double slop, gj_separate_stats *stats)
{
    size_t n = grains_referenced(pairs, npairs);
    return gj_separate_active(pairs, npairs, n, x, y, r, inv_m, NULL, lx, ly, max_passes, slop,
                              NULL, NULL, NULL, stats);
}

/* Wall pushes of one pass; marks the grains moved. */
static double wall_pass(const gj_separate_wall *wall, gj_sep_body *b, double slop,
                        gj_active *active, uint32_t stamp)
{
    double worst = 0.0;
    for (size_t k = 0; k < wall->count; k++) {
        size_t i = wall->grains[k];
        double before_x = b[i].x, before_y = b[i].y;
        worst = fmax(worst, wall_push(wall->geom, &b[i], slop));
        if (active != NULL && (b[i].x != before_x || b[i].y != before_y))
            gj_active_touch(active, i, stamp);
    }
    return worst;
}

/* One pair of a pass: pushed apart to within the slop, each grain by its
 * share of the inverse mass. Returns its overlap over the smaller radius
 * before the push (0 when within the slop, which needs no sqrt: most
 * watched pairs). */
static inline double push_pair(const gj_cell_pair *p, gj_sep_body *b, double lx, double ly,
                               double slop, gj_active *active, uint32_t stamp)
{
    gj_sep_body *bi = &b[p->i], *bj = &b[p->j];
    double dx = gj_min_image(bj->x - bi->x, lx), dy = gj_min_image(bj->y - bi->y, ly);
    const double rmin = bi->r < bj->r ? bi->r : bj->r, sum = bi->r + bj->r;
    const double reach = sum - slop * rmin;
    if (dx * dx + dy * dy >= reach * reach) return 0.0;
    double wi = bi->w, wj = bj->w, wsum = wi + wj;
    double d = sqrt(dx * dx + dy * dy), ux = 1.0, uy = 0.0;
    if (d > 0.0) { /* else coincident centres: a fixed, documented direction */
        ux = dx / d;
        uy = dy / d;
    }
    double excess = (sum - d) - slop * rmin;
    /* Pushes far below the slop only chase rounding between neighbours;
     * they would keep the whole pack active. */
    if (excess <= GJ_SEPARATE_NEGLIGIBLE * slop * rmin || wsum == 0.0) return (sum - d) / rmin;
    double si = excess * wi / wsum, sj = excess * wj / wsum;
    bi->x -= si * ux;
    bi->y -= si * uy;
    bj->x += sj * ux;
    bj->y += sj * uy;
    if (active != NULL) {
        gj_active_touch(active, p->i, stamp);
        gj_active_touch(active, p->j, stamp);
    }
    return (sum - d) / rmin;
}

gj_status gj_separate_active(const gj_cell_pair *pairs, size_t npairs, size_t n, double *x,
                             double *y, const double *r, const double *inv_m, const size_t *map,
                             double lx, double ly, size_t max_passes, double slop,
                             const gj_separate_wall *wall, gj_active *active,
                             gj_sep_body *scratch, gj_separate_stats *stats)
{
    /* The passes work on a compact copy: one cache line per grain holds
     * what a push reads and writes. */
    gj_sep_body *b = scratch;
    if (b == NULL && n > 0) {
        if (n > SIZE_MAX / sizeof *b) return GJ_ERR_SIZE;
        b = malloc(n * sizeof *b);
        if (b == NULL) return GJ_ERR_NOMEM;
    }
    for (size_t k = 0; k < n; k++) {
        size_t src = map != NULL ? map[k] : k;
        b[k] = (gj_sep_body){x[src], y[src], r[src], inv_m[src]};
    }
    size_t pass = 0;
    double worst = 0.0;
    /* Pass p has stamp p + 2; every pair is due in the first. */
    if (active != NULL) gj_active_reset(active, 2);
    for (; pass < max_passes; pass++) {
        worst = 0.0;
        const uint32_t stamp = (uint32_t)pass + 2;
        const int backward = (int)(pass & 1);
        if (wall != NULL && backward) /* the wall ends a backward pass's chain */
            worst = fmax(worst, wall_pass(wall, b, slop, active, stamp));
        /* By blocks of items, so that the quiet ones cost one test each
         * (the visits and their order are those of a pass over all). */
        const size_t nblocks = gj_active_blocks(npairs);
        for (size_t qb = 0; qb < nblocks; qb++) {
            size_t lo, hi;
            const size_t blk = gj_active_block_at(npairs, nblocks, qb, backward, &lo, &hi);
            if (active != NULL && !gj_active_block_due(active, blk, stamp)) continue;
            for (size_t q = 0; q < hi - lo; q++) {
                const size_t k = backward ? hi - 1 - q : lo + q;
                if (active != NULL && !gj_active_due(active, k, stamp)) continue;
                /* ?: rather than fmax, which gcc calls out of line */
                const double o = push_pair(&pairs[k], b, lx, ly, slop, active, stamp);
                worst = o > worst ? o : worst;
            }
        }
        if (wall != NULL && !backward) worst = fmax(worst, wall_pass(wall, b, slop, active, stamp));
        if (worst <= slop) break;
    }
    if (stats != NULL) {
        /* Only overlapping pairs can raise it above 0: no sqrt for the
         * others, most of the watched pairs. */
        double after = 0.0;
        for (size_t k = 0; k < npairs; k++) {
            const gj_sep_body *bi = &b[pairs[k].i], *bj = &b[pairs[k].j];
            double dx = gj_min_image(bj->x - bi->x, lx), dy = gj_min_image(bj->y - bi->y, ly);
            double sum = bi->r + bj->r, d2 = dx * dx + dy * dy;
            if (d2 >= sum * sum) continue;
            after = fmax(after, (sum - sqrt(d2)) / fmin(bi->r, bj->r));
        }
        if (wall != NULL)
            for (size_t k = 0; k < wall->count; k++) {
                const gj_sep_body *bg = &b[wall->grains[k]];
                double nx, ny, d = gj_target_geom_distance(wall->geom, bg->x, bg->y, &nx, &ny);
                after = fmax(after, (bg->r - d) / bg->r);
            }
        stats->passes = pass;
        stats->max_overlap = after;
    }
    for (size_t k = 0; k < n; k++) {
        size_t dst = map != NULL ? map[k] : k;
        x[dst] = b[k].x;
        y[dst] = b[k].y;
    }
    if (scratch == NULL) free(b);
    return GJ_OK;
}

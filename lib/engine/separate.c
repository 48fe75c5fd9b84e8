/* Overlap removal at the position level; see separate.h. */
#include "engine/separate.h"

#include <math.h>
#include <string.h>
#include <stdint.h>
#include <stdlib.h>

#include "base/grow.h"

/* A push smaller than this fraction of the slop is not made. */
#define GJ_SEPARATE_NEGLIGIBLE 1e-3

/* The fraction of the move (vx, vy) of slot k that its bound allows. */
static inline double bounded(const gj_separate_bound *bound, const gj_sep_body *b, size_t k,
                             double vx, double vy)
{
    if (bound == NULL) return 1.0;
    const double *o = bound->origin + k * bound->stride;
    return gj_separate_within(b->x - o[0], b->y - o[1], vx, vy, bound->reach);
}

/* Pushes slot k out of the wall to within slop (as far as its bound
 * allows); returns its overlap before the push, over its radius. */
static double wall_push(const gj_target_geom *t, gj_sep_body *b, size_t k, double slop,
                        const gj_separate_bound *bound, size_t *cut)
{
    double nx, ny, d = gj_target_geom_distance(t, b->x, b->y, &nx, &ny);
    double excess = b->r * (1.0 - slop) - d;
    if (excess > 0.0) {
        const double f = bounded(bound, b, k, excess * nx, excess * ny);
        if (f < 1.0) (*cut)++;
        excess *= f;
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
    const size_t n = grains_referenced(pairs, npairs);
    if (n > SIZE_MAX / sizeof(gj_sep_body)) return GJ_ERR_SIZE;
    gj_sep_body *scratch = NULL;
    if (n > 0 && (scratch = malloc(n * sizeof *scratch)) == NULL) return GJ_ERR_NOMEM;
    const gj_separate_args a = {.pairs = pairs, .npairs = npairs, .n = n, .x = x, .y = y, .r = r,
                                .inv_m = inv_m, .lx = lx, .ly = ly, .max_passes = max_passes,
                                .slop = slop, .scratch = scratch};
    gj_separate_active(&a, stats);
    free(scratch);
    return GJ_OK;
}

/* Wall pushes of one pass; marks the grains moved. */
static double wall_pass(const gj_separate_wall *wall, gj_sep_body *b, double slop,
                        gj_active *active, uint32_t stamp, const gj_separate_bound *bound,
                        size_t *cut)
{
    double worst = 0.0;
    for (size_t k = 0; k < wall->count; k++) {
        size_t i = wall->grains[k];
        double before_x = b[i].x, before_y = b[i].y;
        worst = fmax(worst, wall_push(wall->geom, &b[i], i, slop, bound, cut));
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
                               double slop, gj_active *active, uint32_t stamp,
                               const gj_separate_bound *bound, size_t *cut)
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
    if (bound != NULL) { /* both shortened alike: the centre of mass stays */
        double f = bounded(bound, bi, p->i, -si * ux, -si * uy);
        double fj = bounded(bound, bj, p->j, sj * ux, sj * uy);
        f = fj < f ? fj : f;
        if (f < 1.0) (*cut)++;
        if (f == 0.0) return (sum - d) / rmin;
        si *= f;
        sj *= f;
    }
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

/* ---- The accelerated stage (separate.h) ----------------------------------- */

void gj_separate_accel_init(gj_separate_accel *a)
{
    memset(a, 0, sizeof *a);
}

void gj_separate_accel_free(gj_separate_accel *a)
{
    free(a->local);
    free(a->slot);
    free(a->grain);
    free(a->in);
    free(a->row);
    free(a->pair);
    free(a->tol);
    gj_separate_accel_init(a);
}

gj_status gj_separate_accel_reserve(gj_separate_accel *a, size_t n, size_t npairs, size_t nwall)
{
    /* Working-set grains are 32-bit indices in the rows. */
    if (npairs > SIZE_MAX - nwall || n >= GJ_SEP_WALL) return GJ_ERR_SIZE;
    size_t had = a->cap_slots;
    const gj_grow_array slots[] = {{(void **)&a->local, sizeof *a->local},
                                   {(void **)&a->slot, sizeof *a->slot},
                                   {(void **)&a->grain, sizeof *a->grain}};
    if (gj_grow_together(slots, sizeof slots / sizeof slots[0], &a->cap_slots, n) != 0)
        return GJ_ERR_NOMEM;
    /* Between calls every slot is outside the working set. */
    for (size_t k = had; k < a->cap_slots; k++) a->local[k] = SIZE_MAX;
    had = a->cap_pairs;
    if (gj_grow((void **)&a->in, &a->cap_pairs, npairs, sizeof *a->in) != 0) return GJ_ERR_NOMEM;
    memset(a->in + had, 0, a->cap_pairs - had);
    const gj_grow_array rows[] = {{(void **)&a->row, sizeof *a->row},
                                  {(void **)&a->pair, sizeof *a->pair},
                                  {(void **)&a->tol, sizeof *a->tol}};
    if (gj_grow_together(rows, sizeof rows / sizeof rows[0], &a->cap_rows, npairs + nwall) != 0)
        return GJ_ERR_NOMEM;
    return GJ_OK;
}

/* The working-set index of a slot, adding it if new. */
static uint32_t accel_local(gj_separate_accel *a, const gj_sep_body *b, size_t slot, size_t *count)
{
    if (a->local[slot] == SIZE_MAX) {
        a->slot[*count] = slot;
        a->grain[*count] = (gj_sep_local){0.0, 0.0, b[slot].w, 0.0};
        a->local[slot] = (*count)++;
    }
    return (uint32_t)a->local[slot];
}

/* Adds pair k as a row (unless both grains are immovable or coincide). */
static void accel_add_pair(gj_separate_accel *a, const gj_cell_pair *pairs, size_t k,
                           const gj_sep_body *b, double lx, double ly, double slop, size_t *nl,
                           size_t *nr)
{
    const gj_sep_body *bi = &b[pairs[k].i], *bj = &b[pairs[k].j];
    double dx = gj_min_image(bj->x - bi->x, lx), dy = gj_min_image(bj->y - bi->y, ly);
    double d = sqrt(dx * dx + dy * dy);
    if (d == 0.0 || bi->w + bj->w == 0.0) return; /* unmarked: the marks are the rows' */
    a->in[k] = 1;
    const double rmin = bi->r < bj->r ? bi->r : bj->r;
    const size_t q = (*nr)++;
    a->row[q] = (gj_sep_row){.ux = dx / d, .uy = dy / d,
                             .c = (bi->r + bj->r - GJ_SEPARATE_ACCEL_AIM * slop * rmin) - d};
    a->row[q].i = accel_local(a, b, pairs[k].i, nl);
    a->row[q].j = accel_local(a, b, pairs[k].j, nl);
    a->pair[q] = k;
    a->tol[q] = 0.1 * slop * rmin;
}

/* The extrapolated point of a row: l itself after a restart, else l plus
 * beta times its last change. */
static inline double accel_point(const gj_sep_row *q, int restart, double beta)
{
    return restart ? q->l : q->l + beta * (q->l - q->l_prev);
}

/* The displacements M^-1 J^T v of the working set, v being each row's
 * extrapolated point (restart: its l). */
static void accel_displace(gj_separate_accel *a, size_t nl, size_t nr, int restart, double beta)
{
    const gj_sep_row *row = a->row;
    gj_sep_local *g = a->grain;
    for (size_t k = 0; k < nl; k++) g[k].dx = g[k].dy = 0.0;
    for (size_t k = 0; k < nr; k++) {
        const gj_sep_row *q = &row[k];
        const double v = accel_point(q, restart, beta);
        if (v == 0.0) continue;
        gj_sep_local *gi = &g[q->i];
        gi->dx -= gi->w * v * q->ux;
        gi->dy -= gi->w * v * q->uy;
        if (q->j != GJ_SEP_WALL) {
            gj_sep_local *gj = &g[q->j];
            gj->dx += gj->w * v * q->ux;
            gj->dy += gj->w * v * q->uy;
        }
    }
}

/* A row's distance change under the working set's displacements. */
static inline double accel_gain(const gj_sep_row *q, const gj_sep_local *g)
{
    double ex = -g[q->i].dx, ey = -g[q->i].dy;
    if (q->j != GJ_SEP_WALL) {
        ex += g[q->j].dx;
        ey += g[q->j].dy;
    }
    return q->ux * ex + q->uy * ey;
}

/* The accelerated stage over the pairs due in pass `next` (separate.h);
 * moves the grains and stamps the moved ones due in that pass. */
static void accelerate(const gj_cell_pair *pairs, size_t npairs, gj_sep_body *b, double lx,
                       double ly, double slop, const gj_separate_wall *wall, gj_active *active,
                       uint32_t next, gj_separate_accel *a, const gj_separate_bound *bound)
{
    size_t nl = 0, nr = 0;
    a->rows = a->steps = 0;
    /* The pairs still due, then every other pair of their grains: a push
     * must see the neighbours it would push into. */
    const size_t nblocks = gj_active_blocks(npairs);
    for (size_t qb = 0; qb < nblocks; qb++) {
        size_t lo, hi;
        const size_t blk = gj_active_block_at(npairs, nblocks, qb, 0, &lo, &hi);
        if (!gj_active_block_due(active, blk, next)) continue;
        for (size_t k = lo; k < hi; k++)
            if (gj_active_due(active, k, next)) accel_add_pair(a, pairs, k, b, lx, ly, slop, &nl, &nr);
    }
    const size_t core = nl;
    for (size_t g = 0; g < core; g++) {
        const size_t slot = a->slot[g];
        for (size_t e = active->start[slot]; e < active->start[slot + 1]; e++) {
            const size_t k = active->items[e];
            if (!a->in[k]) accel_add_pair(a, pairs, k, b, lx, ly, slop, &nl, &nr);
        }
    }
    if (wall != NULL)
        for (size_t q = 0; q < wall->count; q++) {
            const size_t slot = wall->grains[q];
            if (a->local[slot] == SIZE_MAX) continue;
            double nx, ny, d = gj_target_geom_distance(wall->geom, b[slot].x, b[slot].y, &nx, &ny);
            /* The wall as a partner that does not move: "i" moves along -u. */
            a->row[nr] = (gj_sep_row){.i = (uint32_t)a->local[slot], .j = GJ_SEP_WALL,
                                      .ux = -nx, .uy = -ny,
                                      .c = b[slot].r * (1.0 - GJ_SEPARATE_ACCEL_AIM * slop) - d};
            a->pair[nr] = SIZE_MAX;
            a->tol[nr++] = 0.1 * slop * b[slot].r;
        }
    gj_sep_local *lg = a->grain;
    gj_sep_row *row = a->row;
    /* Step 1 / L with L >= the largest eigenvalue of W: a row's absolute
     * sum is at most w_i deg_i + w_j deg_j (|u_k . u_l| <= 1). */
    for (size_t k = 0; k < nr; k++) {
        lg[row[k].i].deg += 1.0;
        if (row[k].j != GJ_SEP_WALL) lg[row[k].j].deg += 1.0;
    }
    double lipschitz = 0.0;
    for (size_t k = 0; k < nr; k++) {
        const gj_sep_row *q = &row[k];
        double v = lg[q->i].w * lg[q->i].deg + (q->j != GJ_SEP_WALL ? lg[q->j].w * lg[q->j].deg : 0.0);
        lipschitz = v > lipschitz ? v : lipschitz;
    }
    size_t steps = 0;
    if (lipschitz > 0.0) {
        const double t = 1.0 / lipschitz;
        double theta = 1.0, beta = 0.0;
        int restart = 1; /* the start: the point is l (= 0) */
        while (steps < a->iterations) {
            /* One gradient step from the extrapolated point: the rows'
             * displacements, then each row's projected step, in one pass. */
            accel_displace(a, nl, nr, restart, beta);
            double dot = 0.0;
            for (size_t k = 0; k < nr; k++) {
                gj_sep_row *q = &row[k];
                const double y = accel_point(q, restart, beta);
                double grad = accel_gain(q, lg) - q->c, l = y - t * grad;
                q->l_prev = q->l;
                q->l = l > 0.0 ? l : 0.0;
                dot += grad * (q->l - q->l_prev);
            }
            steps++;
            if (dot > 0.0) { /* going uphill: restart the momentum */
                theta = 1.0;
                restart = 1;
            } else {
                double t2 = theta * theta, next_theta = 0.5 * (sqrt(t2 * t2 + 4.0 * t2) - t2);
                beta = theta * (1.0 - theta) / (t2 + next_theta);
                theta = next_theta;
                restart = 0;
            }
            if (steps % 10 != 0) continue;
            /* Converged when every row is within its tolerance of the aim. */
            accel_displace(a, nl, nr, 1, 0.0); /* of l */
            size_t k = 0;
            while (k < nr && row[k].c - accel_gain(&row[k], lg) <= a->tol[k]) k++;
            if (k == nr) break;
        }
        accel_displace(a, nl, nr, 1, 0.0);
    } else
        for (size_t g = 0; g < nl; g++) lg[g].dx = lg[g].dy = 0.0;
    for (size_t g = 0; g < nl; g++) {
        const size_t slot = a->slot[g];
        a->local[slot] = SIZE_MAX;
        if (lg[g].dx == 0.0 && lg[g].dy == 0.0) continue;
        const double f = bounded(bound, &b[slot], slot, lg[g].dx, lg[g].dy);
        if (f == 0.0) continue;
        b[slot].x += f * lg[g].dx;
        b[slot].y += f * lg[g].dy;
        gj_active_touch(active, slot, next);
    }
    for (size_t k = 0; k < nr; k++)
        if (a->pair[k] != SIZE_MAX) a->in[a->pair[k]] = 0;
    a->rows = nr;
    a->steps = steps;
}

void gj_separate_active(const gj_separate_args *a, gj_separate_stats *stats)
{
    const gj_cell_pair *pairs = a->pairs;
    const size_t npairs = a->npairs, n = a->n, max_passes = a->max_passes;
    const size_t *map = a->map;
    double *x = a->x, *y = a->y;
    const double *r = a->r, *inv_m = a->inv_m;
    const double lx = a->lx, ly = a->ly, slop = a->slop;
    const gj_separate_wall *wall = a->wall;
    gj_active *active = a->active;
    gj_separate_accel *accel = a->accel;
    const gj_separate_bound *bound = a->bound;
    /* The passes work on a compact copy: one cache line per grain holds
     * what a push reads and writes. */
    gj_sep_body *b = a->scratch;
    for (size_t k = 0; k < n; k++) {
        size_t src = map != NULL ? map[k] : k;
        b[k] = (gj_sep_body){x[src], y[src], r[src], inv_m[src]};
    }
    size_t pass = 0, cut = 0;
    double worst = 0.0;
    if (accel != NULL) accel->rows = accel->steps = 0;
    /* Pass p has stamp p + 2. Every pair is due in the first; in the
     * second only those whose grains the first moved (the others found
     * their overlap within the slop and nothing changed it). */
    if (active != NULL) gj_active_reset(active, 1);
    for (; pass < max_passes; pass++) {
        worst = 0.0;
        const uint32_t stamp = (uint32_t)pass + 2;
        const int backward = (int)(pass & 1);
        if (wall != NULL && backward) /* the wall ends a backward pass's chain */
            worst = fmax(worst, wall_pass(wall, b, slop, active, stamp, bound, &cut));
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
                const double o = push_pair(&pairs[k], b, lx, ly, slop, active, stamp, bound, &cut);
                worst = o > worst ? o : worst;
            }
        }
        if (wall != NULL && !backward)
            worst = fmax(worst, wall_pass(wall, b, slop, active, stamp, bound, &cut));
        /* Within the slop, or above it by less than a push is made for. */
        if (worst <= slop * (1.0 + GJ_SEPARATE_NEGLIGIBLE)) {
            pass++; /* counted: it was done */
            break;
        }
        if (accel != NULL && active != NULL && pass + 1 == accel->after && pass + 1 < max_passes)
            accelerate(pairs, npairs, b, lx, ly, slop, wall, active, stamp + 1, accel, bound);
    }
    /* A pass that ended with the pairs may have pushed grains into the
     * wall: the wall has the last word (within the bound). */
    if (wall != NULL && pass > 0 && (pass & 1) == 0) wall_pass(wall, b, slop, NULL, 0, bound, &cut);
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
        stats->bounded = cut;
    }
    for (size_t k = 0; k < n; k++) {
        size_t dst = map != NULL ? map[k] : k;
        x[dst] = b[k].x;
        y[dst] = b[k].y;
    }
}

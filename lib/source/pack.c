/* Dense random packings: radius growth, relaxation by conjugate gradients,
 * random insertion; see pack.h. */
#include "source/pack.h"

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "base/grow.h"
#include "engine/cells.h"
#include "engine/separate.h"

static void wrap(size_t n, double *c, double period)
{
    if (period <= 0.0) return;
    for (size_t k = 0; k < n; k++) {
        c[k] -= period * floor(c[k] / period);
        if (c[k] >= period) c[k] = 0.0;
    }
}

/* Relaxes the discs of radii rs until the largest overlap is below tol or
 * max_rounds rounds are spent; returns the largest overlap found by the
 * last full pair search. */
static gj_status relax(size_t n, double *x, double *y, const double *rs, const double *w,
                       double lx, double ly, double tol, size_t max_rounds,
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
    gj_pack_stats st = {0, 0, 0.0, 0};
    if (stats) *stats = st;
    if (n == 0) return GJ_OK;
    if (!(s0 > 0.0 && s0 <= 1.0) || stages == 0 || !(tol >= 0.0)) return GJ_ERR_INVALID;
    if (n > SIZE_MAX / 2 / sizeof(double)) return GJ_ERR_SIZE;
    double *rs = malloc(2 * n * sizeof *rs);
    if (rs == NULL) return GJ_ERR_NOMEM;
    double *w = rs + n;
    for (size_t k = 0; k < n; k++) w[k] = 1.0; /* equal shares */
    gj_cells cells;
    gj_cell_pairs pairs;
    gj_cells_init(&cells);
    gj_cell_pairs_init(&pairs);
    gj_status s = GJ_OK;
    double worst = 0.0;
    for (size_t stage = 1; stage <= stages && s == GJ_OK; stage++) {
        double scale = s0 + (1.0 - s0) * (double)stage / (double)stages;
        for (size_t k = 0; k < n; k++) rs[k] = scale * r[k];
        int last = stage == stages;
        /* Intermediate stages only need to be roughly overlap-free. */
        s = relax(n, x, y, rs, w, lx, ly, last ? tol : fmax(tol, 0.02), last ? max_rounds : 50,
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

/* ---- Relaxation by energy minimisation (gj_pack_relax) ------------------- */

/* The cell of coordinate c in [0, period) cut into `cells` cells. */
static size_t cell_of(double c, double period, size_t cells)
{
    size_t k = (size_t)(c / period * (double)cells);
    return k < cells ? k : cells - 1;
}


/* Verlet margin and the largest move of one step, in units of the largest
 * radius: a list found within the margin stays complete while no grain has
 * moved half of it from where the list was found. In the first
 * PACK_RELAX_EARLY steps the grains move far at every step (the steps are
 * capped), and a list found then takes the wider margin: fewer lists, each
 * longer (measured: 11 % fewer instructions a block than 0.3 throughout). */
#define PACK_RELAX_MARGIN 0.3
#define PACK_RELAX_MARGIN_EARLY 0.6
#define PACK_RELAX_EARLY 30
#define PACK_RELAX_STEP_CAP 0.3
/* Stagnation: checked every PACK_RELAX_WINDOW steps from the fourth window
 * on; the energy must have fallen below PACK_RELAX_FALL times its value two
 * windows before. A jammed pack's energy settles to a constant, so this
 * stops it after some hundreds of steps; a slow pack that still converges
 * loses at least a third of its energy per two windows. */
#define PACK_RELAX_WINDOW 100
#define PACK_RELAX_FALL 0.85

/* A listed pair: grains i, j and the periodic shift to add to x_j - x_i
 * (the minimum image when the list was found, kept while nothing wraps). */
typedef struct {
    uint32_t i, j;
    double sx, sy;
} relax_pair;

/* An overlapping pair of the last gradient: its unit vector from i to j. */
typedef struct {
    uint32_t i, j;
    double ux, uy;
} relax_contact;

typedef struct {
    size_t n;
    double *x, *y;      /* the caller's, moved in place */
    const double *r;
    double *move;       /* 1 for a grain that moves, 0 for a fixed one */
    double *gx, *gy;    /* gradient */
    double *hx, *hy;    /* search direction */
    double *qx, *qy;    /* previous gradient */
    double *ox, *oy;    /* positions when the list was found */
    relax_pair *pair;
    relax_contact *contact;
    size_t npairs, cap_pairs;
    size_t *start, *order; /* the cells: grains order[start[c] .. start[c + 1]) in cell c */
    size_t *cell;          /* each grain's cell */
    size_t cap_cells;      /* elements of the block start, order and cell share */
} relax_work;

static void relax_work_free(relax_work *w)
{
    free(w->move);
    free(w->pair);
    free(w->contact);
    free(w->start);
}

/* Pair k of the list, reallocated as it grows. */
static int relax_push(relax_work *w, uint32_t i, uint32_t j, double sx, double sy)
{
    if (w->npairs == w->cap_pairs) {
        const gj_grow_array both[] = {{(void **)&w->pair, sizeof *w->pair},
                                      {(void **)&w->contact, sizeof *w->contact}};
        if (gj_grow_together(both, 2, &w->cap_pairs, w->npairs + 1) != 0) return -1;
    }
    w->pair[w->npairs++] = (relax_pair){i, j, sx, sy};
    return 0;
}

/* The pairs within `margin` of contact, less those of two fixed grains,
 * from cells at least 2 rmax + margin wide (at least three across, so that
 * no cell meets another twice): each cell against itself and its four
 * forward neighbours, whose periodic shift is that of the whole cell. The
 * centres are wrapped into the box first. */
static gj_status relax_list(relax_work *w, double lx, double ly, double rmax, double margin)
{
    const size_t n = w->n;
    double *x = w->x, *y = w->y;
    wrap(n, x, lx);
    wrap(n, y, ly);
    const double side = 2.0 * rmax + margin;
    if (!(lx >= 3.0 * side) || !(ly >= 3.0 * side)) return GJ_ERR_INVALID;
    const size_t nx = (size_t)fmin(floor(lx / side), 4096.0), ny = (size_t)fmin(floor(ly / side), 4096.0);
    const size_t ncells = nx * ny;
    /* One block: the cell starts, then the order and the cell of each grain. */
    if (gj_grow((void **)&w->start, &w->cap_cells, ncells + 1 + 2 * n, sizeof *w->start) != 0)
        return GJ_ERR_NOMEM;
    w->order = w->start + ncells + 1;
    w->cell = w->order + n;
    size_t *start = w->start, *order = w->order, *cell = w->cell;
    /* Counting sort by cell. */
    memset(start, 0, (ncells + 1) * sizeof *start);
    for (size_t k = 0; k < n; k++) {
        cell[k] = cell_of(x[k], lx, nx) + nx * cell_of(y[k], ly, ny);
        start[cell[k] + 1]++;
    }
    for (size_t c = 0; c < ncells; c++) start[c + 1] += start[c];
    for (size_t k = 0; k < n; k++) order[start[cell[k]]++] = k;
    for (size_t c = ncells; c > 0; c--) start[c] = start[c - 1];
    start[0] = 0;
    static const int stencil[5][2] = {{0, 0}, {1, 0}, {-1, 1}, {0, 1}, {1, 1}};
    w->npairs = 0;
    for (size_t cy = 0; cy < ny; cy++)
        for (size_t cx = 0; cx < nx; cx++) {
            const size_t home = cx + nx * cy;
            for (int t = 0; t < 5; t++) {
                /* The neighbour and the shift that brings it next to home. */
                const long ox = (long)cx + stencil[t][0], oy = (long)cy + stencil[t][1];
                const double sx = ox < 0 ? -lx : ox >= (long)nx ? lx : 0.0;
                const double sy = oy >= (long)ny ? ly : 0.0;
                const size_t other = (size_t)(ox < 0 ? ox + (long)nx : ox % (long)nx) +
                                     nx * (size_t)(oy % (long)ny);
                for (size_t a = start[home]; a < start[home + 1]; a++) {
                    const size_t i = order[a];
                    for (size_t b = t == 0 ? a + 1 : start[other]; b < start[other + 1]; b++) {
                        const size_t j = order[b];
                        if (w->move[i] == 0.0 && w->move[j] == 0.0) continue;
                        const double dx = x[j] + sx - x[i], dy = y[j] + sy - y[i];
                        const double reach = w->r[i] + w->r[j] + margin;
                        if (dx * dx + dy * dy < reach * reach &&
                            relax_push(w, (uint32_t)i, (uint32_t)j, sx, sy) != 0)
                            return GJ_ERR_NOMEM;
                    }
                }
            }
        }
    memcpy(w->ox, x, n * sizeof *w->ox);
    memcpy(w->oy, y, n * sizeof *w->oy);
    return GJ_OK;
}

/* The gradient of E = 1/2 sum (r_i + r_j - d)^2 over the overlapping listed
 * pairs into g (fixed grains' included), their unit vectors into the
 * contacts (*ncontacts of them); returns the largest overlap less tol times
 * the pair's smaller radius (<= 0: all within tol). */
static double relax_gradient(relax_work *w, double tol, size_t *ncontacts)
{
    const double *x = w->x, *y = w->y, *r = w->r;
    double *gx = w->gx, *gy = w->gy, worst = -INFINITY;
    relax_contact *contact = w->contact;
    size_t nc = 0;
    /* g is 0 on entry (the step zeroes it). Without branches on the overlap (about half the listed pairs
     * overlap, at random): a pair apart has e = 0 and adds nothing, and
     * its contact is overwritten by the next. */
    for (size_t k = 0; k < w->npairs; k++) {
        const relax_pair p = w->pair[k];
        const double dx = x[p.j] - x[p.i] + p.sx, dy = y[p.j] - y[p.i] + p.sy;
        const double ri = r[p.i], rj = r[p.j], d = sqrt(dx * dx + dy * dy);
        /* max(over, 0) exactly, which gcc compiles to no branch */
        const double over = ri + rj - d, e = 0.5 * (over + fabs(over));
        /* DBL_MIN: the same as 1 / d for any d > 0, no direction (and no
         * push: the pack stagnates) for coincident centres. */
        const double inv = 1.0 / (d + DBL_MIN), ux = dx * inv, uy = dy * inv;
        const double ex = over - tol * (ri < rj ? ri : rj);
        worst = ex > worst ? ex : worst;
        gx[p.i] += e * ux;
        gy[p.i] += e * uy;
        gx[p.j] -= e * ux;
        gy[p.j] -= e * uy;
        contact[nc] = (relax_contact){p.i, p.j, ux, uy};
        nc += e > 0.0;
    }
    *ncontacts = nc;
    return worst;
}

/* E over the listed pairs (for the stagnation test, now and then). */
static double relax_energy(const relax_work *w)
{
    double energy = 0.0;
    for (size_t k = 0; k < w->npairs; k++) {
        const relax_pair *p = &w->pair[k];
        const double dx = w->x[p->j] - w->x[p->i] + p->sx, dy = w->y[p->j] - w->y[p->i] + p->sy;
        const double over = w->r[p->i] + w->r[p->j] - sqrt(dx * dx + dy * dy);
        if (over > 0.0) energy += over * over;
    }
    return 0.5 * energy;
}

/* The largest overlap over the smaller radius among all pairs with a
 * moving grain, from a fresh search. */
static gj_status relax_worst(relax_work *w, double lx, double ly, double rmax, double *worst)
{
    gj_status s = relax_list(w, lx, ly, rmax, 0.0);
    if (s != GJ_OK) return s;
    double found = 0.0;
    for (size_t k = 0; k < w->npairs; k++) {
        const relax_pair *p = &w->pair[k];
        const double dx = w->x[p->j] - w->x[p->i] + p->sx, dy = w->y[p->j] - w->y[p->i] + p->sy;
        const double d = sqrt(dx * dx + dy * dy);
        found = fmax(found, (w->r[p->i] + w->r[p->j] - d) / fmin(w->r[p->i], w->r[p->j]));
    }
    *worst = found;
    return GJ_OK;
}

/* Nonlinear conjugate gradients (Polak-Ribiere+) on E, each step the
 * minimum of E's Gauss-Newton model along the direction (exact while the
 * contacts stay the same), capped so that no grain moves more than
 * PACK_RELAX_STEP_CAP rmax. Returns GJ_OK with *done = 1 when no listed pair
 * overlaps by more than tol, *done = 0 when stagnant or out of steps. */
static gj_status relax_cg(relax_work *w, double lx, double ly, double rmax, double tol,
                          size_t max_steps, gj_pack_stats *st, int *done)
{
    const size_t n = w->n;
    const double cap = PACK_RELAX_STEP_CAP * rmax;
    double margin = 0.0, gg_prev = 0.0, history[3] = {0.0, 0.0, 0.0};
    int stale = 1;
    *done = 0;
    for (size_t step = 0;; step++) {
        if (stale) {
            /* (no wider than three cells across the box allow) */
            margin = (step < PACK_RELAX_EARLY ? PACK_RELAX_MARGIN_EARLY : PACK_RELAX_MARGIN) * rmax;
            margin = fmax(0.0, fmin(margin, fmin(lx, ly) / 3.0 - 2.0 * rmax));
            gj_status s = relax_list(w, lx, ly, rmax, margin);
            if (s != GJ_OK) return s;
            st->rounds++;
            stale = 0;
        }
        size_t nc;
        const double excess = relax_gradient(w, tol, &nc);
        st->iterations++;
        if (excess <= 0.0) {
            *done = 1;
            return GJ_OK;
        }
        if (step % PACK_RELAX_WINDOW == 0) {
            const size_t window = step / PACK_RELAX_WINDOW;
            const double energy = relax_energy(w);
            if (window >= 4 && energy > PACK_RELAX_FALL * history[(window - 2) % 3]) return GJ_OK;
            history[window % 3] = energy;
        }
        if (step == max_steps) return GJ_OK;
        double *gx = w->gx, *gy = w->gy, *hx = w->hx, *hy = w->hy, *qx = w->qx, *qy = w->qy;
        double gg = 0.0, gq = 0.0;
        for (size_t k = 0; k < n; k++) {
            gx[k] *= w->move[k];
            gy[k] *= w->move[k];
            gg += gx[k] * gx[k] + gy[k] * gy[k];
            gq += gx[k] * qx[k] + gy[k] * qy[k];
        }
        const double beta = gg_prev > 0.0 && gg > gq ? (gg - gq) / gg_prev : 0.0;
        double hg = 0.0, hmax = 0.0;
        for (size_t k = 0; k < n; k++) {
            hx[k] = beta * hx[k] - gx[k];
            hy[k] = beta * hy[k] - gy[k];
            hg += hx[k] * gx[k] + hy[k] * gy[k];
            const double m = hx[k] * hx[k] + hy[k] * hy[k];
            hmax = m > hmax ? m : hmax;
        }
        if (!(hg < 0.0)) { /* not a descent direction: steepest descent */
            hmax = 0.0;
            for (size_t k = 0; k < n; k++) {
                hx[k] = -gx[k];
                hy[k] = -gy[k];
                const double m = hx[k] * hx[k] + hy[k] * hy[k];
                hmax = m > hmax ? m : hmax;
            }
            hg = -gg;
        }
        gg_prev = gg;
        /* This gradient is the next step's previous one, and the previous
         * one's arrays take the next gradient (zeroed with the move). */
        w->qx = gx;
        w->qy = gy;
        w->gx = gx = qx;
        w->gy = gy = qy;
        double curvature = 0.0;
        for (size_t c = 0; c < nc; c++) {
            const relax_contact *q = &w->contact[c];
            const double t = q->ux * (hx[q->j] - hx[q->i]) + q->uy * (hy[q->j] - hy[q->i]);
            curvature += t * t;
        }
        hmax = sqrt(hmax);
        if (!(curvature > 0.0) || !(hmax > 0.0)) return GJ_OK; /* nothing can move */
        double alpha = -hg / curvature;
        if (alpha * hmax > cap) alpha = cap / hmax;
        double moved = 0.0;
        for (size_t k = 0; k < n; k++) {
            w->x[k] += alpha * hx[k];
            w->y[k] += alpha * hy[k];
            const double ex = w->x[k] - w->ox[k], ey = w->y[k] - w->oy[k], m = ex * ex + ey * ey;
            moved = m > moved ? m : moved;
            gx[k] = gy[k] = 0.0;
        }
        stale = moved > 0.25 * margin * margin;
    }
}

gj_status gj_pack_relax(size_t n, double *x, double *y, const double *r,
                        const unsigned char *kind, double lx, double ly, double tol,
                        size_t max_steps, gj_pack_stats *stats)
{
    gj_pack_stats st = {0, 0, 0.0, 0};
    if (stats) *stats = st;
    if (n == 0) return GJ_OK;
    if (!(lx > 0.0) || !(ly > 0.0) || !(tol >= 0.0)) return GJ_ERR_INVALID;
    if (n >= UINT32_MAX || n > SIZE_MAX / 9 / sizeof(double)) return GJ_ERR_SIZE;
    relax_work w = {.n = n, .x = x, .y = y, .r = r};
    w.move = malloc(9 * n * sizeof *w.move); /* move, g, h, q, o: x and y each */
    if (w.move == NULL) return GJ_ERR_NOMEM;
    w.gx = w.move + n;
    w.gy = w.gx + n;
    w.hx = w.gy + n;
    w.hy = w.hx + n;
    w.qx = w.hy + n;
    w.qy = w.qx + n;
    w.ox = w.qy + n;
    w.oy = w.ox + n;
    double rmax = 0.0;
    for (size_t k = 0; k < n; k++) {
        w.move[k] = kind != NULL && kind[k] == GJ_PACK_FIXED ? 0.0 : 1.0;
        rmax = fmax(rmax, r[k]);
    }
    /* The first direction is the steepest descent: h and q start at 0, as
     * does g (zeroed after each use). */
    memset(w.gx, 0, 6 * n * sizeof *w.gx);
    int done = 0;
    gj_status s = relax_cg(&w, lx, ly, rmax, tol, max_steps, &st, &done);
    /* The list was complete, but the reported overlap (and the caller's
     * entrance check) come from a fresh search over every pair. */
    if (s == GJ_OK) s = relax_worst(&w, lx, ly, rmax, &st.max_overlap);
    relax_work_free(&w);
    if (s == GJ_OK && (!done || st.max_overlap > tol)) s = GJ_ERR_NUMERIC;
    if (stats) *stats = st;
    return s;
}

/* ---- Random insertion (gj_pack_insert) ------------------------------------ */

/* The clearance that grain k needs from grain q placed before it. */
static double insert_reach(size_t k, size_t q, size_t nold, const double *r, const double *fit_old,
                           double fit_new)
{
    return q < nold ? fit_old[q] * r[k] + r[q] : fit_new * (r[k] + r[q]);
}

gj_status gj_pack_insert(size_t n, size_t nold, double *x, double *y, const double *r,
                         const double *fit_old, double fit_new, double lx, double ly, double y0,
                         size_t max_tries, gj_pack_uniform uniform, void *state)
{
    if (n <= nold) return GJ_OK;
    if (!(lx > 0.0) || !(ly > y0) || !(y0 >= 0.0) || max_tries == 0) return GJ_ERR_INVALID;
    double rmax = 0.0;
    for (size_t k = 0; k < n; k++) rmax = fmax(rmax, r[k]);
    /* Cells at least as wide as the largest clearance, 2 rmax. */
    const size_t cx = (size_t)fmax(1.0, fmin(floor(lx / (2.0 * rmax)), 4096.0));
    const size_t cy = (size_t)fmax(1.0, fmin(floor(ly / (2.0 * rmax)), 4096.0));
    if (n > SIZE_MAX / sizeof(size_t) - cx * cy) return GJ_ERR_SIZE;
    size_t *head = malloc((cx * cy + n) * sizeof *head);
    if (head == NULL) return GJ_ERR_NOMEM;
    size_t *next = head + cx * cy;
    for (size_t c = 0; c < cx * cy; c++) head[c] = SIZE_MAX;
    gj_status s = GJ_OK;
    for (size_t k = 0; k < n && s == GJ_OK; k++) {
        /* A grain that finds no room clear of the new ones by fit_new is
         * drawn again clear of the old ones only. */
        for (double fit = fit_new; k >= nold;) {
            size_t t = 0;
            for (; t < max_tries; t++) {
                const double px = lx * uniform(state), py = y0 + (ly - y0) * uniform(state);
                const size_t ix = cell_of(px, lx, cx), iy = cell_of(py, ly, cy);
                int clear = 1;
                for (size_t a = 0; a < 9 && clear; a++) {
                    const size_t c = (ix + cx + a % 3 - 1) % cx + cx * ((iy + cy + a / 3 - 1) % cy);
                    for (size_t q = head[c]; q != SIZE_MAX && clear; q = next[q]) {
                        const double dx = gj_min_image(px - x[q], lx), dy = gj_min_image(py - y[q], ly);
                        const double reach = insert_reach(k, q, nold, r, fit_old, fit);
                        clear = dx * dx + dy * dy >= reach * reach;
                    }
                }
                if (clear) {
                    x[k] = px;
                    y[k] = py;
                    break;
                }
            }
            if (t < max_tries) break;
            if (fit == 0.0) {
                s = GJ_ERR_NUMERIC;
                break;
            }
            fit = 0.0;
        }
        if (s != GJ_OK) break;
        const size_t c = cell_of(x[k], lx, cx) + cx * cell_of(y[k], ly, cy);
        next[k] = head[c];
        head[c] = k;
    }
    free(head);
    return s;
}

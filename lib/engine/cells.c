/* Uniform cell grid and neighbour-pair search; see cells.h. */
#include "engine/cells.h"

#include "base/grow.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void gj_cells_init(gj_cells *c)
{
    memset(c, 0, sizeof *c);
}

void gj_cells_free(gj_cells *c)
{
    free(c->start);
    free(c->order);
    free(c->cell_of);
    free(c->packed);
    gj_cells_init(c);
}

void gj_cell_pairs_init(gj_cell_pairs *p)
{
    memset(p, 0, sizeof *p);
}

void gj_cell_pairs_free(gj_cell_pairs *p)
{
    free(p->pairs);
    gj_cell_pairs_init(p);
}

/* The grid's arrays and the pair lists grow with gj_grow() (base/grow.h):
 * doubling, contents kept, nothing changed on failure; so a steady state
 * stops allocating. */

/* A cell count from a double: converting a double of 2^64 or more to
 * size_t is undefined (x86 gives 0, which made a grid of no cells), so
 * anything beyond 2^62, which no budget allows, comes back as 2^62 and the
 * caller coarsens the cells. */
#define CELLS_COUNT_CAP 0x1p62
#define CELLS_MAX_TOTAL 0x1p40

static size_t cell_count(double n)
{
    if (!(n < CELLS_COUNT_CAP)) return (size_t)1 << 62;
    return n < 1.0 ? 0 : (size_t)n;
}

/* Cells of side `cell` that cover an open extent. An extent that overflows
 * a double (finite coordinates near +-DBL_MAX) gets one column: every pair
 * is then found within it, slowly but correctly, and no cell side could
 * do better. */
static size_t cells_along(double extent, double cell)
{
    if (!isfinite(extent)) return 1;
    size_t n = cell_count(floor(extent / cell) + 1.0);
    return n < 1 ? 1 : n;
}

gj_status gj_cells_build(gj_cells *c, size_t n, const double *x, const double *y,
                         double min_cell, double lx, double ly)
{
    c->periodic_x = lx > 0.0;
    c->periodic_y = ly > 0.0;
    double xmin = 0.0, xmax = 0.0, ymin = 0.0, ymax = 0.0;
    if (n > 0) {
        xmin = xmax = x[0];
        ymin = ymax = y[0];
        for (size_t k = 1; k < n; k++) {
            /* ?: rather than fmin/fmax, which gcc calls out of line; the
             * coordinates are finite (checked by the callers). */
            xmin = x[k] < xmin ? x[k] : xmin;
            xmax = x[k] > xmax ? x[k] : xmax;
            ymin = y[k] < ymin ? y[k] : ymin;
            ymax = y[k] > ymax ? y[k] : ymax;
        }
    }
    /* A periodic direction divides its period into floor(L / min_cell)
     * cells, which must be at least 3 so that the stencil meets no cell
     * twice. */
    if ((c->periodic_x && floor(lx / min_cell) < 3.0) || (c->periodic_y && floor(ly / min_cell) < 3.0))
        return GJ_ERR_INVALID;
    double cell = min_cell;
    size_t budget = GJ_CELLS_MAX_PER_GRAIN * (n > 256 ? n : 256);
    size_t nx, ny;
    for (;;) {
        nx = c->periodic_x ? cell_count(floor(lx / cell)) : cells_along(xmax - xmin, cell);
        ny = c->periodic_y ? cell_count(floor(ly / cell)) : cells_along(ymax - ymin, cell);
        int periodic_too_coarse = (c->periodic_x && nx < 3) || (c->periodic_y && ny < 3);
        if ((double)nx * (double)ny <= (double)budget || periodic_too_coarse) {
            if (periodic_too_coarse) { /* back off to the last valid side */
                cell *= 0.5;
                nx = c->periodic_x ? cell_count(floor(lx / cell)) : cells_along(xmax - xmin, cell);
                ny = c->periodic_y ? cell_count(floor(ly / cell)) : cells_along(ymax - ymin, cell);
            }
            c->cell = cell;
            c->x0 = c->periodic_x ? 0.0 : xmin;
            c->y0 = c->periodic_y ? 0.0 : ymin;
            c->lx = lx;
            c->ly = ly;
            break;
        }
        cell *= 2.0;
    }
    /* Only a periodic direction backed off above can leave more cells than
     * the budget, and only a period absurdly long next to the other
     * direction's can make that too many to count. */
    if ((double)nx * (double)ny > CELLS_MAX_TOTAL) return GJ_ERR_INVALID;
    size_t ncells = nx * ny;
    size_t cap_cells = c->cap_cells, cap_grains = c->cap_grains;
    void *start = c->start, *order = c->order, *cell_of = c->cell_of;
    if (gj_grow(&start, &cap_cells, ncells + 1, sizeof(size_t)) != 0) return GJ_ERR_NOMEM;
    c->start = start;
    c->cap_cells = cap_cells;
    size_t cap2 = cap_grains;
    if (gj_grow(&order, &cap2, n, sizeof(size_t)) != 0) return GJ_ERR_NOMEM;
    c->order = order;
    size_t cap3 = cap_grains;
    if (gj_grow(&cell_of, &cap3, n, sizeof(size_t)) != 0) {
        c->cap_grains = cap2 < cap3 ? cap2 : cap3;
        return GJ_ERR_NOMEM;
    }
    c->cell_of = cell_of;
    c->cap_grains = cap2 < cap3 ? cap2 : cap3;
    c->nx = nx;
    c->ny = ny;
    c->n = n;

    /* Counting sort by cell. Periodic cells use the period's own division
     * (lx / nx); open cells use the common side. */
    double sx = c->periodic_x ? lx / (double)nx : c->cell;
    double sy = c->periodic_y ? ly / (double)ny : c->cell;
    memset(c->start, 0, (ncells + 1) * sizeof(size_t));
    for (size_t k = 0; k < n; k++) {
        double fx = floor((x[k] - c->x0) / sx), fy = floor((y[k] - c->y0) / sy);
        size_t ix = fx < 0.0 ? 0 : (fx >= (double)nx ? nx - 1 : (size_t)fx);
        size_t iy = fy < 0.0 ? 0 : (fy >= (double)ny ? ny - 1 : (size_t)fy);
        size_t cidx = iy * nx + ix;
        c->cell_of[k] = cidx;
        c->start[cidx + 1]++;
    }
    for (size_t k = 0; k < ncells; k++) c->start[k + 1] += c->start[k];
    /* Place grains in ascending index order within each cell, using start[]
     * as the running cursor. */
    for (size_t k = 0; k < n; k++) c->order[c->start[c->cell_of[k]]++] = k;
    /* start[cell] now points one past the cell's last grain: shift back. */
    for (size_t k = ncells; k > 0; k--) c->start[k] = c->start[k - 1];
    c->start[0] = 0;
    return GJ_OK;
}

/* The pair (i, j) as reported: the lower index first, the separation from
 * it to the other. Each field selected on its own, which compiles to
 * conditional moves rather than a branch (scan_range's loop). */
static inline gj_cell_pair ordered_pair(size_t i, size_t j, double dx, double dy)
{
    int swap = i > j;
    return (gj_cell_pair){swap ? j : i, swap ? i : j, swap ? -dx : dx, swap ? -dy : dy};
}

/* Appends one pair; -1 when out of memory. */
static int push(gj_cell_pairs *out, size_t i, size_t j, double dx, double dy)
{
    if (gj_grow((void **)&out->pairs, &out->capacity, out->count + 1, sizeof(gj_cell_pair)) != 0)
        return -1;
    out->pairs[out->count++] = ordered_pair(i, j, dx, dy);
    return 0;
}

/* Pairs of the grain at position a of the cell order with the grains at
 * positions b0 .. b1 - 1; -1 when out of memory. Room for every candidate
 * first, then each is written and kept or not by its test: about half the
 * candidates pass, a branch the processor cannot predict. (By slot, a < b
 * always: b is later in the cell order.) */
static int scan_range(const gj_cell_grain *packed, size_t a, size_t b0, size_t b1, double margin,
                      int by_slot, gj_cell_pairs *out)
{
    if (b1 <= b0) return 0;
    if (gj_grow((void **)&out->pairs, &out->capacity, out->count + (b1 - b0),
                sizeof(gj_cell_pair)) != 0)
        return -1;
    const gj_cell_grain *gi = &packed[a];
    gj_cell_pair *dst = out->pairs;
    size_t count = out->count;
    for (size_t b = b0; b < b1; b++) {
        const gj_cell_grain *gj = &packed[b];
        double dx = gj->x - gi->x, dy = gj->y - gi->y, reach = gi->r + gj->r + margin;
        dst[count] = ordered_pair(by_slot ? a : gi->i, by_slot ? b : gj->i, dx, dy);
        count += dx * dx + dy * dy < reach * reach;
    }
    out->count = count;
    return 0;
}

/* Open domains: each grain against the rest of its cell and the cell to
 * the right (contiguous in the cell order), then against the three cells
 * above (contiguous too), from a packed copy. */
static gj_status open_pairs(gj_cells *c, const double *x, const double *y, const double *r,
                            double margin, int by_slot, gj_cell_pairs *out)
{
    void *buf = c->packed;
    if (gj_grow(&buf, &c->cap_packed, c->n, sizeof(gj_cell_grain)) != 0) return GJ_ERR_NOMEM;
    c->packed = buf;
    gj_cell_grain *packed = c->packed;
    for (size_t a = 0; a < c->n; a++) {
        size_t k = c->order[a];
        packed[a] = (gj_cell_grain){x[k], y[k], r[k], k};
    }
    const size_t nx = c->nx, ny = c->ny;
    const size_t *start = c->start;
    for (size_t cy = 0; cy < ny; cy++)
        for (size_t cx = 0; cx < nx; cx++) {
            size_t home = cy * nx + cx;
            size_t a1 = start[home + 1];
            if (start[home] == a1) continue;
            size_t same_end = start[home + (cx + 1 < nx ? 2 : 1)];
            size_t up_lo = 0, up_hi = 0;
            if (cy + 1 < ny) {
                size_t up = home + nx;
                up_lo = start[up - (cx > 0 ? 1 : 0)];
                up_hi = start[up + (cx + 1 < nx ? 2 : 1)];
            }
            for (size_t a = start[home]; a < a1; a++)
                if (scan_range(packed, a, a + 1, same_end, margin, by_slot, out) != 0 ||
                    scan_range(packed, a, up_lo, up_hi, margin, by_slot, out) != 0)
                    return GJ_ERR_NOMEM;
        }
    return GJ_OK;
}

static gj_status find_pairs(gj_cells *c, const double *x, const double *y, const double *r,
                            double margin, int by_slot, gj_cell_pairs *out)
{
    out->count = 0;
    if (!c->periodic_x && !c->periodic_y) return open_pairs(c, x, y, r, margin, by_slot, out);
    const size_t nx = c->nx, ny = c->ny;
    const double lx = c->periodic_x ? c->lx : 0.0, ly = c->periodic_y ? c->ly : 0.0;
    /* The half stencil: the cell itself, then right, up-left, up, up-right. */
    static const int stencil[5][2] = {{0, 0}, {1, 0}, {-1, 1}, {0, 1}, {1, 1}};
    for (size_t cy = 0; cy < ny; cy++)
        for (size_t cx = 0; cx < nx; cx++) {
            size_t home = cy * nx + cx;
            for (int s = 0; s < 5; s++) {
                long ox = (long)cx + stencil[s][0], oy = (long)cy + stencil[s][1];
                if (ox < 0 || ox >= (long)nx) {
                    if (!c->periodic_x) continue;
                    ox = (ox + (long)nx) % (long)nx;
                }
                if (oy >= (long)ny) {
                    if (!c->periodic_y) continue;
                    oy -= (long)ny;
                }
                size_t other = (size_t)oy * nx + (size_t)ox;
                for (size_t a = c->start[home]; a < c->start[home + 1]; a++) {
                    size_t i = c->order[a];
                    /* Within the home cell, each pair once: b after a. */
                    size_t b0 = s == 0 ? a + 1 : c->start[other];
                    for (size_t b = b0; b < c->start[other + 1]; b++) {
                        size_t j = c->order[b];
                        double dx = gj_min_image(x[j] - x[i], lx), dy = gj_min_image(y[j] - y[i], ly);
                        double reach = r[i] + r[j] + margin;
                        if (dx * dx + dy * dy < reach * reach &&
                            push(out, by_slot ? a : i, by_slot ? b : j, dx, dy) != 0)
                            return GJ_ERR_NOMEM;
                    }
                }
            }
        }
    return GJ_OK;
}

gj_status gj_cells_pairs(gj_cells *c, const double *x, const double *y, const double *r,
                         double margin, gj_cell_pairs *out)
{
    return find_pairs(c, x, y, r, margin, 0, out);
}

gj_status gj_cells_pairs_by_slot(gj_cells *c, const double *x, const double *y, const double *r,
                                 double margin, gj_cell_pairs *out)
{
    return find_pairs(c, x, y, r, margin, 1, out);
}

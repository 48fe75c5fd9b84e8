/* Private: the uniform cell grid of the stepper and its neighbour-pair
 * search (doc/method.md, "Cell grid and neighbour pairs"). Works on plain
 * coordinate arrays, so it serves the stepper, the boundary code and the
 * analysis modules alike.
 *
 * Build: a counting sort of the grains by cell gives `order` (grain indices
 * grouped by cell, ascending index within a cell) and `start` (the first
 * position of each cell in `order`, plus one past the end), in O(N + cells).
 * Pairs: every pair whose centre distance is below r_i + r_j + margin, each
 * reported once with i < j, found by scanning each cell against itself and
 * its four "forward" neighbours (the half stencil); correct whenever the
 * cell side is at least the largest r_i + r_j + margin, which the build
 * ensures. The output order is deterministic: by cell, then by position in
 * the cell (then, in open domains, the rest of the cell and the one to its
 * right, then the three above, as one range each), whatever the thread
 * count later. Open domains read the grains from a packed copy in cell
 * order, so the scan is sequential in memory.
 *
 * Open domains take the bounding box of the grains; a box so large that it
 * would need more than GJ_CELLS_MAX_PER_GRAIN cells per grain is covered by
 * coarser cells instead (still correct, only slower), so a stray grain far
 * away cannot exhaust memory. Periodic directions take the box [0, L) with
 * at least three cells across (so the stencil never meets a cell twice) and
 * the minimum-image separation; coordinates are wrapped into the box by the
 * caller. A period shorter than three minimum cell sides is refused
 * (GJ_ERR_INVALID): such a box needs a brute-force search; so is a grid
 * that would need more than 2^40 cells (a period near 1e300 next to a
 * short one). Extents that overflow a double (finite coordinates near
 * +-DBL_MAX) get one column or row: slow, never wrong.
 *
 * Memory: grows on demand, never shrinks; a build or search within the
 * capacity reached allocates nothing. */
#ifndef GJ_LIB_CELLS_H
#define GJ_LIB_CELLS_H

#include <stddef.h>
#include <stdint.h>

#include "granjet/common.h"

#define GJ_CELLS_MAX_PER_GRAIN 4

/* A grain as the pair search reads it, in cell order. */
typedef struct gj_cell_grain {
    double x, y, r;
    size_t i;
} gj_cell_grain;

typedef struct {
    /* geometry of the last build */
    double x0, y0, cell;
    size_t nx, ny;
    int periodic_x, periodic_y;
    double lx, ly;
    /* cell lists */
    size_t *start;  /* nx * ny + 1 entries */
    size_t *order;  /* n entries */
    size_t *cell_of; /* n entries: the cell of each grain */
    size_t n, cap_cells, cap_grains;
    /* scratch of the pair search: the grains in `order`, packed */
    struct gj_cell_grain *packed;
    size_t cap_packed;
} gj_cells;

/* A found pair: indices i < j and the separation (x_j - x_i, y_j - y_i),
 * minimum image in periodic directions. */
typedef struct {
    size_t i, j;
    double dx, dy;
} gj_cell_pair;

typedef struct {
    gj_cell_pair *pairs;
    size_t count, capacity;
} gj_cell_pairs;

/* Minimum-image separation along a periodic direction (period <= 0: open). */
static inline double gj_min_image(double d, double period)
{
    if (period <= 0.0) return d;
    if (d > 0.5 * period) return d - period;
    if (d < -0.5 * period) return d + period;
    return d;
}

void gj_cells_init(gj_cells *c);
void gj_cells_free(gj_cells *c);
void gj_cell_pairs_init(gj_cell_pairs *p);
void gj_cell_pairs_free(gj_cell_pairs *p);

/* Builds the grid for n grains at (x, y) with cells of side at least
 * min_cell (> 0). lx, ly > 0 make that direction periodic with period lx
 * (ly); 0 means open. Coordinates must be finite, and inside [0, L) in a
 * periodic direction. GJ_ERR_NOMEM leaves the previous grid usable. */
gj_status gj_cells_build(gj_cells *c, size_t n, const double *x, const double *y,
                         double min_cell, double lx, double ly);

/* Appends to `out` (after clearing it) every pair with distance below
 * r_i + r_j + margin. The grid must have been built from the same
 * coordinates with min_cell >= 2 max(r) + margin. */
gj_status gj_cells_pairs(gj_cells *c, const double *x, const double *y, const double *r,
                         double margin, gj_cell_pairs *out);

/* The same pairs in the same order, as positions in `order` (slots:
 * order[i] is the grain) instead of grain indices, i < j as slots. Code
 * that works on copies of the grains gathered in slot order (the stepper's
 * solve and correction) then reads them sequentially along the cells. */
gj_status gj_cells_pairs_by_slot(gj_cells *c, const double *x, const double *y, const double *r,
                                 double margin, gj_cell_pairs *out);

#endif

/* Private: dense random packings of discs by radius growth, for the jet's
 * inflow (issue 4) and the benchmarks (issue 3).
 *
 * The grains start at given centres (for example uniform at random); their
 * radii are scaled by s, which grows from s0 to 1 in stages; at each stage
 * the overlapping pairs are pushed apart at the position level (separate.h,
 * equal shares: the result is a packing, not a dynamics), with the pair
 * list rebuilt every round so that pairs that come into contact during a
 * round are found. A stage ends when the largest overlap is below its
 * tolerance (loose for the intermediate stages, `tol` for the last).
 * Periodic directions (L > 0) wrap the centres into [0, L). Deterministic. */
#ifndef GJ_LIB_PACK_H
#define GJ_LIB_PACK_H

#include <stddef.h>

#include "granjet/common.h"

typedef struct {
    size_t rounds;      /* pair-list rebuilds over all stages */
    size_t passes;      /* Gauss-Seidel passes over all stages */
    double max_overlap; /* largest overlap at the end, over the smaller radius */
} gj_pack_stats;

/* Grows the n discs of radii r at (x, y) from scale s0 in (0, 1] to 1 in
 * `stages` stages until no overlap exceeds tol (over the smaller radius), or
 * max_rounds rounds have been spent in the last stage (then *stats says how
 * far it got and the call returns GJ_ERR_NUMERIC). */
gj_status gj_pack_grow(size_t n, double *x, double *y, const double *r, double lx, double ly,
                       double s0, size_t stages, double tol, size_t max_rounds,
                       gj_pack_stats *stats);

/* Kinds of grain for gj_pack_grow_kinds(). */
enum {
    GJ_PACK_GROW = 0,  /* grows from s0 and is pushed: gj_pack_grow()'s grains */
    GJ_PACK_FIXED = 1, /* full size from the first stage, never pushed */
    GJ_PACK_FULL = 2   /* full size from the first stage, pushed like the others */
};

/* gj_pack_grow() with a kind per grain (kind NULL: all GJ_PACK_GROW, which
 * is gj_pack_grow()). A fixed grain in a periodic direction must already lie
 * in [0, L), so the wrap leaves it alone. Pairs of two fixed grains are left
 * out altogether, neither pushed nor counted in the overlap: a fixed set
 * that was overlap-free to tol stays acceptable whatever rounding shifted it
 * by. Start growing grains where their full size clears the fixed discs:
 * one placed inside a hole between them too small for it stays caged. The
 * jet re-packs the top of its column (GJ_PACK_FULL) with fresh grains
 * (GJ_PACK_GROW) over a fixed layer below (GJ_PACK_FIXED). */
gj_status gj_pack_grow_kinds(size_t n, double *x, double *y, const double *r,
                             const unsigned char *kind, double lx, double ly, double s0,
                             size_t stages, double tol, size_t max_rounds, gj_pack_stats *stats);

#endif

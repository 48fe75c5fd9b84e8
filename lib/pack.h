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

#endif

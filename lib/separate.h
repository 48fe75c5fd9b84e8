/* Private: overlap removal at the position level for the stepper
 * (issue 3). Overlapping pairs are pushed apart along their centre line,
 * each grain by its share of the inverse mass, in Gauss-Seidel passes that
 * recompute the distance of every pair. Velocities are not touched, so the
 * kinetic energy cannot change, and every push keeps the centre of mass
 * (m_i dx_i = -m_j dx_j); frozen grains (inv_m = 0) never move. Angular
 * momentum sum m x cross v changes by the push times the pair's relative
 * tangential velocity: the price of positional correction, bounded by the
 * overlap left by one step. */
#ifndef GJ_LIB_SEPARATE_H
#define GJ_LIB_SEPARATE_H

#include <stddef.h>

#include "active.h"
#include "cells.h"
#include "target_internal.h"

typedef struct {
    size_t passes;      /* passes done */
    double max_overlap; /* largest remaining overlap over the smaller radius */
} gj_separate_stats;

/* A grain as the passes see it (gathered from the grains' arrays). */
typedef struct {
    double x, y, r, w; /* w: inverse mass */
} gj_sep_body;

/* Pushes the pairs apart until no overlap exceeds slop times the smaller
 * radius of its pair, or max_passes passes (a pair whose overlap exceeds
 * the slop by less than 1e-3 of the slop is left as it is). Each pass
 * removes the overlap beyond slop of each pair in turn. lx, ly > 0:
 * periodic (the caller wraps positions afterwards). The pairs' separations
 * are recomputed from x, y. Allocates a scratch copy of the grains:
 * GJ_ERR_NOMEM leaves x, y unchanged. */
gj_status gj_separate(const gj_cell_pair *pairs, size_t npairs, double *x, double *y,
                      const double *r, const double *inv_m, double lx, double ly,
                      size_t max_passes, double slop, gj_separate_stats *stats);

/* A fixed surface in the same passes: the grains listed in `grains` (those
 * that can reach it) are pushed out of the target to within slop of their
 * radius at each pass, so that a pile pressed onto the target is relaxed
 * against it rather than into it. */
typedef struct {
    const gj_target_geom *geom;
    const size_t *grains;
    size_t count;
} gj_separate_wall;

/* gj_separate() for n grains, with a wall (NULL: none) and an active set
 * (active.h, built over these pairs; NULL: none). Passes alternate between
 * forward and backward order over the pairs, so that a push crosses a
 * chain of contacts listed in either direction in one pass. A pass skips
 * the pairs neither of whose grains moved in this pass or the previous one,
 * which cannot have changed; the result is the same as without it.
 * scratch: n entries (NULL: allocated here). map (NULL: the identity):
 * the pairs, the wall's grains and the active set refer to slots, slot k
 * being the grain map[k] of x, y, r, inv_m (the stepper passes the cell
 * order, so that the passes read the grains sequentially). */
gj_status gj_separate_active(const gj_cell_pair *pairs, size_t npairs, size_t n, double *x,
                             double *y, const double *r, const double *inv_m, const size_t *map,
                             double lx, double ly, size_t max_passes, double slop,
                             const gj_separate_wall *wall, gj_active *active,
                             gj_sep_body *scratch, gj_separate_stats *stats);

#endif

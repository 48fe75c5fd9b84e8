/* Private: dense random packings of discs, for the jet's inflow (random
 * insertion, gj_pack_insert, and relaxation at full size, gj_pack_relax)
 * and the benchmarks (radius growth, gj_pack_grow).
 *
 * Radius growth:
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
    size_t rounds;      /* pair lists found (over all stages) */
    size_t passes;      /* Gauss-Seidel passes over all stages (gj_pack_grow) */
    double max_overlap; /* largest overlap at the end, over the smaller radius */
    size_t iterations;  /* gradient steps (gj_pack_relax) */
} gj_pack_stats;

/* Grows the n discs of radii r at (x, y) from scale s0 in (0, 1] to 1 in
 * `stages` stages until no overlap exceeds tol (over the smaller radius), or
 * max_rounds rounds have been spent in the last stage (then *stats says how
 * far it got and the call returns GJ_ERR_NUMERIC). */
gj_status gj_pack_grow(size_t n, double *x, double *y, const double *r, double lx, double ly,
                       double s0, size_t stages, double tol, size_t max_rounds,
                       gj_pack_stats *stats);

/* Kinds of grain for gj_pack_relax(). */
enum {
    GJ_PACK_MOVES = 0, /* moved by the relaxation */
    GJ_PACK_FIXED = 1  /* never moved; pairs of two fixed grains are left out */
};

/* Relaxes the n discs of radii r at (x, y) in the box [0, lx) x [0, ly),
 * periodic both ways, by minimising the overlap energy
 * E = 1/2 sum (r_i + r_j - d_ij)^2 over the pairs with a moving grain:
 * nonlinear conjugate gradients (Polak-Ribiere+), each step the minimum of
 * E's Gauss-Newton model along the direction (exact while the contacts
 * stay the same), no grain moved by more than 0.3 of the largest radius at
 * once. The pair list is found within a margin of the largest radius (0.6
 * of it in the first 30 steps, 0.3 later) and found again once a grain has
 * moved half the margin. Fixed grains (kind GJ_PACK_FIXED; kind NULL: none)
 * never move and pairs of two are left out; every other grain moves at full
 * size. Stops when no pair overlaps by more than tol of its smaller radius
 * (GJ_OK), or when the energy has stagnated (a jammed pack: less than 15 %
 * down over 200 steps, tested every 100 from step 400) or max_steps steps
 * are done (GJ_ERR_NUMERIC; the discs are left where they got to).
 * stats: iterations (gradient steps), rounds (pair lists found) and the
 * largest overlap over all pairs from a fresh search at the end. The box
 * must be at least three times 2 max(r) across. Centres come back wrapped
 * into the box. Deterministic. */
gj_status gj_pack_relax(size_t n, double *x, double *y, const double *r,
                        const unsigned char *kind, double lx, double ly, double tol,
                        size_t max_steps, gj_pack_stats *stats);

/* A uniform draw on [0, 1) from the caller's stream. */
typedef double (*gj_pack_uniform)(void *state);

/* Draws centres for grains nold .. n-1, in order, uniform over
 * [0, lx) x [y0, ly) (periodic both ways) until each lands clear of the
 * grains before it: an old one q < nold by fit_old[q] r_k + r_q, a new one
 * by fit_new (r_k + r_q). A grain that finds no room in max_tries draws is
 * drawn again (up to max_tries more) clear of the old grains only;
 * GJ_ERR_NUMERIC if that fails too. Old centres must lie in the box. */
gj_status gj_pack_insert(size_t n, size_t nold, double *x, double *y, const double *r,
                         const double *fit_old, double fit_new, double lx, double ly, double y0,
                         size_t max_tries, gj_pack_uniform uniform, void *state);

#endif

/* Private: overlap removal at the position level for the stepper
 * (doc/method.md, step 7). Overlapping pairs are pushed apart along their centre line,
 * each grain by its share of the inverse mass, in Gauss-Seidel passes that
 * recompute the distance of every pair. Velocities are not touched, so the
 * kinetic energy cannot change, and every push keeps the centre of mass
 * (m_i dx_i = -m_j dx_j); frozen grains (inv_m = 0) never move. Angular
 * momentum sum m x cross v changes by the push times the pair's relative
 * tangential velocity: the price of positional correction, bounded by the
 * overlap left by one step. */
#ifndef GJ_LIB_SEPARATE_H
#define GJ_LIB_SEPARATE_H

#include <math.h>
#include <stddef.h>

#include "engine/active.h"
#include "engine/cells.h"
#include "engine/target_internal.h"

typedef struct {
    size_t passes;      /* passes done */
    double max_overlap; /* largest remaining overlap over the smaller radius */
    size_t bounded;     /* pushes shortened by the bound (gj_separate_bound) */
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

/* How far the correction may move grains: none farther than `reach` from
 * its origin (slot k's at origin[k * stride], origin[k * stride + 1]). The
 * pairs it watches are those found within a margin of 2 x reach at the
 * origins, so a grain it moves cannot come to overlap a grain of a pair it
 * does not watch (each closes such a gap by at most reach). A push that
 * would cross the bound is shortened, for both grains alike. */
typedef struct {
    const double *origin;
    size_t stride; /* in doubles */
    double reach;
} gj_separate_bound;

/* The largest fraction in [0, 1] of the move (vx, vy) that keeps a point
 * now at offset (ex, ey) from its origin within `reach` of it, or, if it is
 * farther already (moved there before the correction), no farther than it
 * is. */
static inline double gj_separate_within(double ex, double ey, double vx, double vy, double reach)
{
    double a = vx * vx + vy * vy, b = ex * vx + ey * vy, c = ex * ex + ey * ey - reach * reach;
    if (a == 0.0) return 1.0;
    double f;
    if (c >= 0.0) /* outside: |e + f v| <= |e| */
        f = b < 0.0 ? -2.0 * b / a : 0.0;
    else /* the root on the move's side of |e + f v| = reach */
        f = (sqrt(b * b - a * c) - b) / a;
    return f < 1.0 ? f : 1.0;
}

/* The accelerated stage of the correction (doc/method.md, step 7). Where a
 * pile is compressed, Gauss-Seidel pushes spread a displacement like a
 * diffusion, so a pile L grains deep needs of order L^2 passes. After
 * `after` passes that did not converge, the pairs still due (with every
 * other pair of their grains, and their grains' wall contacts) are solved
 * together: the correction linearised about the current positions is the
 * quadratic programme min 1/2 l.W.l - c.l over push magnitudes l >= 0
 * (W = J M^-1 J^T), which an accelerated projected gradient (Nesterov, with
 * gradient restart, step 1 / (a Gershgorin bound on W)) solves in of order
 * L iterations. Its pushes aim at GJ_SEPARATE_ACCEL_AIM x slop, inside the
 * slop, so that the linearisation's error stays within it; the passes then
 * go on from the result. The caller owns the scratch and reserves it before
 * a step that must not fail (gj_separate_accel_reserve()). */
#define GJ_SEPARATE_ACCEL_AIM 0.8

/* One row as a gradient step streams it: 48 bytes, so that the rows of a
 * large pile stay in cache across the steps (the pair index and the
 * tolerance, read once, are kept apart). */
typedef struct {
    uint32_t i, j;    /* working-set grains (j = GJ_SEP_WALL: the wall) */
    double ux, uy;    /* unit vector from i to j (wall: from the wall into i, negated) */
    double c;         /* distance increase that brings the pair to the aim */
    double l, l_prev; /* push magnitude now and at the previous step */
} gj_sep_row;

_Static_assert(sizeof(gj_sep_row) == 48, "a row is 48 bytes");

#define GJ_SEP_WALL UINT32_MAX

/* Per working-set grain: its displacement M^-1 J^T v, inverse mass and
 * number of rows (for the step's bound). */
typedef struct {
    double dx, dy, w, deg;
} gj_sep_local;

typedef struct {
    size_t after;      /* passes before the accelerated stage (0: never) */
    size_t iterations; /* at most this many gradient steps */
    /* scratch, kept between calls */
    size_t *local;      /* per slot: its index in the working set, or SIZE_MAX */
    size_t *slot;       /* per working-set grain: its slot */
    gj_sep_local *grain; /* per working-set grain */
    unsigned char *in;  /* per pair: in the working set */
    gj_sep_row *row;
    size_t *pair;       /* per row: the pair's index (SIZE_MAX: a wall contact) */
    double *tol;        /* per row: what the linearised solution may leave of c */
    size_t cap_slots, cap_pairs, cap_rows;
    /* what the last call did */
    size_t rows;       /* rows solved (0: the stage did not run) */
    size_t steps;      /* gradient steps taken */
} gj_separate_accel;

void gj_separate_accel_init(gj_separate_accel *a);
void gj_separate_accel_free(gj_separate_accel *a);

/* Room for a call over n slots, npairs pairs and nwall wall grains, so
 * that it cannot fail. GJ_ERR_NOMEM keeps what was there. */
gj_status gj_separate_accel_reserve(gj_separate_accel *a, size_t n, size_t npairs, size_t nwall);

/* What gj_separate_active() works on: n slots (slot k is the grain map[k]
 * of x, y, r, inv_m; map NULL: the identity), the pairs over them, and
 * what the passes may also use (each NULL: none). */
typedef struct {
    const gj_cell_pair *pairs; /* by slot */
    size_t npairs;
    size_t n;                  /* slots */
    double *x, *y;             /* by grain: read, and the result written back */
    const double *r, *inv_m;   /* by grain */
    const size_t *map;         /* slot -> grain (NULL: the identity) */
    double lx, ly;             /* periods (0: open) */
    size_t max_passes;
    double slop;
    const gj_separate_wall *wall;   /* the target, over slots */
    gj_active *active;              /* the active set, built over these pairs */
    gj_sep_body *scratch;           /* n entries (required when n > 0) */
    gj_separate_accel *accel;       /* the accelerated stage (needs the active set) */
    const gj_separate_bound *bound; /* each slot's origin and reach */
} gj_separate_args;

/* gj_separate() for the grains and pairs of `a`, with a wall and an active
 * set (active.h). Passes alternate between forward and backward order over
 * the pairs, so that a push crosses a chain of contacts listed in either
 * direction in one pass. A pass skips the pairs neither of whose grains
 * moved in this pass or the previous one, which cannot have changed; the
 * result is the same as without it. The pairs, the wall's grains and the
 * active set refer to slots (the stepper passes the cell order as the map,
 * so that the passes read the grains sequentially). The accelerated stage
 * above runs in room reserved for these n slots, pairs and wall grains; the
 * bound keeps every grain within its reach of its origin. Works in the
 * caller's scratch and allocates nothing, so it cannot fail. stats: NULL,
 * or what the passes did. */
void gj_separate_active(const gj_separate_args *a, gj_separate_stats *stats);

#endif

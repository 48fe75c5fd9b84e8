/* Private: the collision solve of the stepper (doc/method.md, step 5):
 * impulses at a set of contacts under the rule of doc/theory.md, section 2,
 * with restitution applied once per collision (Poisson's hypothesis) and
 * Coulomb friction.
 *
 * The solve has two phases over the same contacts:
 *  1. compression: sequential impulses (projected Gauss-Seidel) drive every
 *     contact's normal approach speed to zero (P_n >= 0 accumulated) and its
 *     tangential slip to zero within |P_t| <= mu P_n;
 *  2. restitution: each new collision receives eps times its compression
 *     impulse along the normal, once; then normal and tangential sweeps
 *     continue, the normal impulses only growing (so that no contact
 *     approaches again) and the tangential ones towards the sticking target
 *     -beta0 g_t0 within the bound mu P_n of the total normal impulse.
 * For an isolated pair this reproduces the analytic rule exactly
 * (J_n = (1 + eps) m_n g_n, J_t = clamp((1 + beta0) m_t g_t, mu J_n)); for
 * many contacts it is the standard rigid-body LCP with Poisson restitution.
 * Energy: the solve keeps the kinetic energy change of every impulse change
 * (exact per impulse: normal and tangential directions do not couple).
 * Normal updates are line minimisations from a feasible point (work <= 0).
 * A tangential move that would add energy (towards a restitution target
 * -beta0 g_t0 that neighbours keep undoing, or onto a friction bound that
 * shrank with P_n) and a restitution kick are cut to the energy the sweeps
 * have removed so far (not counting the warm start's work, which the
 * sweeps take back as they converge). The kicks are cut only when clamp_kicks is set: a compression
 * stopped early lets the kicks of a cluster return more than it removed,
 * but cutting them costs an elastic gas energy (2-3x the loss at 10
 * sweeps), so the stepper sets it only for a last-resort solve. With it, a
 * solve started cold never adds kinetic energy for eps <= 1, beta0 in
 * [-1, 1] and any mu; an isolated pair always fits, so its impulses stay
 * the analytic ones. Restitution (normal and tangential) applies to
 * new collisions only: a lasting contact aims at zero approach and slip.
 * A contact that a neighbour's bounce makes approach again within the same
 * step is held inelastically, so even for eps = 1 a cluster of simultaneous
 * contacts loses energy; binary collisions keep it exactly.
 * Warm starting (enduring contacts start from last step's impulses, which
 * a dense pile under steady load needs: pressure crosses tens of grains)
 * keeps the solution of a converged solve, but the warm impulses can add
 * energy that a solve stopped early does not take back: stats->work says
 * so (> 0), and the stepper then solves the step again from cold, and if
 * that still adds energy, once more from cold with clamp_kicks.
 *
 * Linear momentum is conserved exactly by every impulse; angular momentum
 * about any point too, because each impulse acts at the contact point:
 * lever arms li, lj with li + lj equal to the centre distance.
 *
 * Known limits, measured by tests/unit/test_collide.c on 60-disc clusters with
 * overlaps (344 contacts): projected Gauss-Seidel converges slowly there
 * (frictionless: residual approach 5e-3 after 100 sweeps, 1e-4 after 1000,
 * 6e-11 after 10000); phase 2 sweeps only the friction, so its impulses can
 * leave some neighbours approaching again (reported as the residual); with
 * mu = inf a rigid cluster's redundant contacts keep the residual near 0.1.
 * The stepper that uses this solve must budget its sweeps or warm-start.
 *
 * A contact's partner j may be GJ_CONTACT_WALL: a fixed surface with
 * infinite mass (the target); then inv_m_j = inv_I_j = 0 and lj = 0. */
#ifndef GJ_LIB_COLLIDE_H
#define GJ_LIB_COLLIDE_H

#include <stddef.h>
#include <stdint.h>

#include "engine/active.h"

#define GJ_CONTACT_WALL SIZE_MAX

typedef struct {
    /* What a sweep reads, in the first two cache lines (the array is
     * 64-byte aligned and a contact is three lines long): a sweep streams
     * the contacts, so every byte it does not need costs bandwidth. */
    size_t i, j;      /* grain indices; j may be GJ_CONTACT_WALL */
    double nx, ny;    /* unit normal from i towards j (into the wall) */
    double li, lj;    /* lever arms: centre to contact point */
    double pn, pt;    /* accumulated impulses */
    /* filled by gj_collide_prepare */
    double mn, mt;         /* m_n and m_t (0 where the inverse is 0): no division in a sweep */
    double inv_mn, inv_mt; /* 1/m_n and 1/m_t (0: both sides immovable) */
    double pn_floor;       /* restitution phase: P_n may grow from here, never shrink */
    double mu;
    double slip_target;    /* restitution phase: the slip speed friction aims at, -beta0 g_t0 */
    double spare_;         /* keeps the cold fields on the third line */
    /* read once per step */
    double eps, beta0;
    double gn0, gt0;       /* approach and slip speeds before the solve */
    double pn_compression; /* the compression part of pn */
    /* set by the caller: the impulses this contact ended the previous step
     * with (warm start; 0 for a new contact) */
    double pn_warm, pt_warm;
    int fresh;        /* 1: a new collision (restitution applies), 0: an enduring contact */
} gj_contact;

/* The stepper allocates its contacts on this boundary. */
#define GJ_CONTACT_ALIGN 64
_Static_assert(sizeof(gj_contact) == 3 * GJ_CONTACT_ALIGN, "a contact is three cache lines");

/* What the solve reads and changes of each grain, together in one place
 * (one cache line holds a grain's, where the grains' own arrays would need
 * five): gathered from the grains before the solve, scattered back after. */
typedef struct {
    double vx, vy, w, inv_m, inv_I;
} gj_body;

typedef struct {
    gj_body *b;      /* indexed by grain index */
    double work;     /* kinetic energy change of the impulses so far (prepare and solve) */
    double moved;    /* sum of |work| of those impulses: the scale of `work`'s rounding */
    double warm_work; /* the part of `work` done by the warm start (prepare) */
    int clamp_kicks; /* nonzero: restitution kicks are cut to the budget too */
} gj_collide_state;

/* Copies n grains' velocities, spins and inverse masses into b: b[a] is
 * grain map[a] (map NULL: grain a), so the solve can work in another order
 * than the grains' own (the stepper's: the cells'). */
void gj_collide_gather(gj_body *b, size_t n, const size_t *map, const double *vx, const double *vy,
                       const double *w, const double *inv_m, const double *inv_I);
/* Copies the velocities and spins back. */
void gj_collide_scatter(const gj_body *b, size_t n, double *vx, double *vy, double *w);

typedef struct {
    size_t iterations;  /* Gauss-Seidel sweeps done (both phases) */
    double residual;    /* largest remaining approach speed at an active contact */
    double work;        /* kinetic energy change of the whole solve, warm start included */
    double moved;       /* sum of |work| of its impulses */
} gj_collide_stats;

/* Computes the effective masses and the initial speeds (before any
 * impulse), then applies each contact's warm-start impulses (pn_warm >= 0,
 * |pt_warm| clamped to mu pn_warm) as the starting point of the solve.
 * Returns nonzero when some contact has friction (mu > 0 and a finite
 * tangential mass): without it the solve skips all tangential work. */
int gj_collide_prepare(gj_contact *c, size_t n, gj_collide_state *s);

/* Runs both phases with at most max_iterations sweeps each, stopping a
 * phase early when no impulse changes by more than tol times the largest
 * accumulated impulse. Sweeps alternate between forward and backward
 * order (symmetric Gauss-Seidel), so that an impulse crosses a chain of
 * contacts listed in either direction in one sweep. `friction` is what
 * gj_collide_prepare() returned. `active` (NULL, or built over these n
 * contacts with gj_active_build()) enables the active set: after the first
 * sweep of a phase, a contact is revisited only while one of its grains
 * receives impulse changes above tol times the largest impulse; the others
 * are converged to that tolerance already. */
void gj_collide_solve(gj_contact *c, size_t n, gj_collide_state *s, size_t max_iterations,
                      double tol, int friction, gj_active *active, gj_collide_stats *stats);

#endif

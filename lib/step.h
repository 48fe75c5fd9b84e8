/* Private: one timestep of the hard-disc engine (issue 3), assembled from
 * the cell grid (cells.h), the collision solve (collide.h) and the overlap
 * removal (separate.h), on a grains handle. The public stepper handle, the
 * target and the boundary rules are built on this next; for now it serves
 * periodic and open boxes without a target.
 *
 * One step of length dt:
 *  1. drift: every grain moves ballistically, x += v dt (frozen grains have
 *     v = 0); periodic coordinates are wrapped into [0, L);
 *  2. contacts: the pairs that now overlap (cell grid); a pair that did not
 *     overlap at the end of the previous step is a new collision;
 *  3. for a new collision the touching instant is found by backtracking the
 *     straight relative motion (time tau before the end of the step), and
 *     its normal and lever arms are taken there, so that an isolated binary
 *     collision gets exactly the analytic impulse;
 *  4. the collision solve (restitution once per collision, Coulomb
 *     friction);
 *  5. for new collisions, each grain moves by its velocity change times
 *     tau (summed over its new contacts): an isolated pair ends exactly
 *     where the continuous-time trajectory puts it;
 *  6. what overlap remains (enduring contacts, many-body clusters) is
 *     pushed out at the position level, which never changes velocities.
 * Deterministic: the same input gives the same bits. Allocates only to grow
 * its scratch. */
#ifndef GJ_LIB_STEP_H
#define GJ_LIB_STEP_H

#include <stddef.h>
#include <stdint.h>

#include "active.h"
#include "cells.h"
#include "collide.h"
#include "separate.h"
#include "grains_internal.h"
#include "target_internal.h"

typedef struct {
    uint64_t a, b;  /* the two grains' ids, a < b (b = UINT64_MAX: the target) */
    double pn, pt;  /* the impulses the contact ended its step with (warm start) */
} gj_step_key;

/* The contact memory: keys sorted by (a, b). */
typedef struct {
    gj_step_key *slot;
    size_t count, capacity;
} gj_step_memory;

/* One resolved collision, for the optional record: the pair (ids; b of a
 * wall contact is UINT64_MAX), the collision parameter at contact (offset
 * of the centres perpendicular to their relative velocity, over r_i + r_j)
 * and the normal and tangential impulses. */
typedef struct {
    uint64_t id_a, id_b;
    double b, pn, pt;
} gj_step_collision;

typedef struct {
    size_t contacts;      /* overlapping pairs after the drift */
    size_t collisions;    /* new collisions that were approaching */
    double max_overlap;   /* largest overlap after the drift, over the smaller radius */
    double mean_overlap;  /* mean over the contacts */
    double residual;      /* largest approach speed left by the solve */
    double virial;        /* sum over contacts of (centre distance) x (normal impulse) */
    size_t sweeps;        /* collision-solve sweeps */
    double dissipated;    /* kinetic energy (translational + rotational) lost in the solve */
    size_t frozen;        /* grains frozen on the target in this step (stick rule) */
    double overlap_after; /* largest overlap left by the position correction */
} gj_step_diag;

/* Rules at the target, as in boundary.h. */
enum { GJ_STEP_SLIP = 0, GJ_STEP_STICK = 1, GJ_STEP_FRICTIONAL = 2 };

typedef struct {
    double dt, eps, mu, beta0;
    double lx, ly;        /* periodic box (0: open) */
    double slop;          /* overlap tolerated by the position correction, over the smaller radius */
    double margin;        /* gap (over the smallest radius) of the pairs the correction watches */
    const gj_target *target; /* NULL: none */
    int rule;             /* GJ_STEP_SLIP / STICK / FRICTIONAL */
    double eps_t, mu_t;   /* frictional rule */
    double wall[4];       /* reflecting walls xmin, xmax, ymin, ymax (+-inf: none) */
    int walls;            /* nonzero: some wall is finite */
    double tol;           /* relative tolerance of the collision solve */
    size_t sweeps, passes;
    /* scratch, grown on demand */
    gj_cells cells;
    gj_cell_pairs pairs;
    gj_contact *contacts;
    double *tau;
    double *bcol; /* collision parameter of each contact at its creation */
    size_t cap_contacts;
    gj_step_memory prev, next; /* contacts at the end of the last step, and the one being written */
    size_t nprev;
    size_t *near;         /* movable grains that can reach the target */
    size_t *wall_of;      /* per grain: its target contact (end of step) */
    gj_body *body;        /* the solve's compact copy of the grains */
    gj_sep_body *sep_body; /* the correction's */
    gj_active solve_set, correct_set; /* active sets of the solve and the correction */
    int record;           /* nonzero: append each new collision to `log` */
    int warm;             /* nonzero: enduring contacts start from last step's impulses */
    gj_step_collision *log;
    size_t nlog, cap_log;
    size_t cap_grains;
    gj_step_diag diag;
} gj_step;

void gj_step_init(gj_step *s);
void gj_step_free(gj_step *s);

/* Advances g by s->dt. GJ_ERR_NOMEM leaves the grains as they were at the
 * failing stage (drifted, possibly) and the scratch usable. */
gj_status gj_step_run(gj_step *s, gj_grains *g);

#endif

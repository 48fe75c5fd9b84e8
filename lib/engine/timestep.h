/* Private: one timestep of the hard-disc engine (doc/method.md), assembled from
 * the cell grid (cells.h), the pair list (pairlist.h), the collision solve
 * (collide.h) and the overlap removal (separate.h), on a grains handle. The
 * public stepper (stepper.c) runs it with its parameters, its target and its
 * boundary: periodic or open boxes, reflecting walls, and a target with the
 * slip, stick or frictional rule.
 *
 * One step of length dt, in the eight steps of doc/method.md ("The
 * timestep, step by step"), each a phase of timestep.c:
 *  1. drift: every grain moves ballistically, x += v dt (frozen grains have
 *     v = 0), a grain that crossed a reflecting wall is mirrored back with
 *     its normal velocity reversed; periodic coordinates are wrapped into
 *     [0, L);
 *  2. pair search: the pairs within the margin (cell grid or pair list);
 *  3. new or lasting: a pair that did not overlap at the end of the
 *     previous step is a new collision, whose touching instant is found by
 *     backtracking the straight relative motion (time tau before the end of
 *     the step), with its normal and lever arms taken there, so that an
 *     isolated binary collision gets exactly the analytic impulse;
 *  4. target: the grains touching the target, under its rule;
 *  5. the collision solve (restitution once per collision, Coulomb
 *     friction);
 *  6. collision shift: each grain of a new collision moves by its velocity
 *     change times tau (summed over its new contacts): an isolated pair
 *     ends exactly where the continuous-time trajectory puts it;
 *  7. position correction: what overlap remains (enduring contacts,
 *     many-body clusters) is pushed out at the position level, which never
 *     changes velocities;
 *  8. the contact memory for the next step, and the diagnostics.
 * Everything that can fail (growing the scratch) happens in the preparation,
 * which undoes the drift on a failure; the phases after it cannot fail.
 * Deterministic: the same input gives the same bits. Allocates only to grow
 * its scratch. */
#ifndef GJ_LIB_TIMESTEP_H
#define GJ_LIB_TIMESTEP_H

#include <stddef.h>
#include <stdint.h>

#include "engine/active.h"
#include "granjet/boundary.h"
#include "engine/cells.h"
#include "engine/pairlist.h"
#include "engine/collide.h"
#include "engine/separate.h"
#include "engine/grains_internal.h"
#include "engine/target_internal.h"

/* Marks a remembered contact with the target (its `hi`). */
#define GJ_STEP_AT_TARGET SIZE_MAX

/* One remembered contact: the pair as indices at the end of its step
 * (lo < hi; hi = GJ_STEP_AT_TARGET for the target) and as ids, which tell
 * whether the indices still hold when the grains were reordered or removed
 * since (ids are unique, so an index whose id matches is right). */
typedef struct {
    size_t lo, hi;
    uint64_t id_lo, id_hi; /* id_hi = UINT64_MAX for the target */
    double pn, pt;         /* the impulses the contact ended its step with (warm start) */
} gj_step_entry;

/* The contact memory: the contacts that ended the last step, in rows by
 * their lower index (a counting sort: O(grains + contacts), no comparison
 * sort), so that looking a pair up scans the few entries of one row. */
typedef struct {
    gj_step_entry *entry; /* by row */
    gj_step_entry *raw;   /* scratch: entries in any order, before the sort */
    size_t count, capacity; /* entries; both arrays hold capacity */
    size_t *row;          /* row i: entry[row[i]] .. entry[row[i + 1] - 1] */
    size_t rows, cap_rows; /* grains the rows cover (entries of lo >= rows: none) */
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
    size_t cold_restarts; /* solves redone because one added energy (0, 1 or 2) */
    size_t list_built;    /* 1: this step built the pair list (pairlist.h), 0: reused it */
    size_t passes;        /* position-correction passes, all rounds */
    size_t rounds;        /* correction rounds (GJ_STEP_ROUNDS at most) */
    size_t accel_rows;    /* rows of its accelerated stage (0: it did not run) */
    size_t accel_steps;   /* gradient steps of that stage */
} gj_step_diag;

/* Correction rounds per step at most (timestep.c). */
#define GJ_STEP_ROUNDS 4

/* The parts of a step timed when `profile` is on (wall seconds, summed over
 * the steps since the stepper's creation, reset or load; never in a checkpoint,
 * never read by the step). */
enum {
    GJ_PHASE_DRIFT,      /* step 1 */
    GJ_PHASE_PAIRS,      /* step 2: the cell grid or the pair list, its filter */
    GJ_PHASE_ROOM,       /* growth of the scratch (nothing once steady) */
    GJ_PHASE_ADOPT,      /* the pairs' slots, the memory and the solve's copy follow the grains */
    GJ_PHASE_CONTACTS,   /* steps 3 and 4 */
    GJ_PHASE_ACTIVE,     /* the active sets of the solve and the correction */
    GJ_PHASE_SOLVE,      /* step 5 */
    GJ_PHASE_SHIFTS,     /* step 6 */
    GJ_PHASE_CORRECTION, /* step 7 */
    GJ_PHASE_MEMORY,     /* step 8 */
    GJ_PHASE_COUNT
};
extern const char *const gj_step_phase_names[GJ_PHASE_COUNT];

typedef struct {
    double dt, eps, mu, beta0;
    double lx, ly;        /* periodic box (0: open) */
    double slop;          /* overlap tolerated by the position correction, over the smaller radius */
    double margin;        /* gap (over the smallest radius) of the pairs the correction watches */
    double skin;          /* extra gap (over the smallest radius) of the reused pair list; 0: none */
    const gj_target *target; /* NULL: none */
    int rule;             /* GJ_RULE_SLIP / STICK / FRICTIONAL (boundary.h) */
    double eps_t, mu_t;   /* frictional rule */
    double wall[4];       /* reflecting walls xmin, xmax, ymin, ymax (+-inf: none) */
    int walls;            /* nonzero: some wall is finite */
    double tol;           /* relative tolerance of the collision solve */
    size_t sweeps, passes;
    /* scratch, grown on demand */
    gj_cells cells;
    gj_cell_pairs pairs;  /* this step's watched pairs, by slot */
    gj_pairlist list;     /* the candidates they are filtered from */
    gj_contact *contacts;
    double *tau;
    double *bcol; /* collision parameter of each contact at its creation */
    size_t cap_contacts;
    gj_step_memory memory; /* the contacts that ended the last step */
    size_t *near;         /* slots of the movable grains that can reach the target */
    size_t *slot;         /* grain -> its slot in the cells' order (the solve's index) */
    size_t *wall_of;      /* per grain: its target contact (end of step) */
    gj_body *body;        /* the solve's compact copy of the grains */
    gj_sep_body *sep_body; /* the correction's */
    gj_active solve_set, correct_set; /* active sets of the solve and the correction */
    gj_separate_accel accel; /* the correction's accelerated stage; accel.after = 0: none */
    int record;           /* nonzero: append each new collision to `log` */
    int warm;             /* nonzero: enduring contacts start from last step's impulses */
    int profile;          /* nonzero: time the phases into `seconds` */
    double seconds[GJ_PHASE_COUNT];
    gj_step_collision *log;
    size_t nlog, cap_log;
    size_t cap_grains;
    gj_step_diag diag;
    const char *why;      /* a failed step's reason beyond its status (static text), or NULL */
} gj_step;

void gj_step_init(gj_step *s);
void gj_step_free(gj_step *s);

/* Advances g by s->dt, in two parts (timestep.c). A preparation does
 * everything that can fail: the drift, the pair search that needs it, and
 * every allocation (the scratch, the contact memory, the collision record,
 * the active sets, the accelerated stage); on any failure it undoes the
 * drift. Then the phases (contacts, collision solve, shifts, position
 * correction, contact memory) run in that room; each returns void. So
 * GJ_ERR_NOMEM (or GJ_ERR_NUMERIC, GJ_ERR_INVALID from the cell grid)
 * leaves the grains, the contact memory and the diagnostics as they were
 * before the step, bit for bit, and the scratch usable: retrying gives the
 * step that would have been. Uses the grains' sort scratch during the call. */
gj_status gj_step_run(gj_step *s, gj_grains *g);

/* Forgets every contact: the next step treats every overlap as new. */
void gj_step_forget(gj_step *s);

#endif

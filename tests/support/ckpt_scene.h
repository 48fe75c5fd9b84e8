/* Scenes for the checkpoint tests, the allocation-failure test and the fuzz
 * corpus generator: a small jet on a stick or slip target with friction, a
 * tiny one (for files small enough to corrupt byte by byte), and a periodic
 * gas; each with every analysis accumulator, stepped by one loop whose
 * counter travels in the checkpoint's user bytes.
 *
 * The caller checks every status: the helpers return the first failure
 * (and never assert, so the fuzzer's generator can use them too). */
#ifndef GJ_TESTS_CKPT_SCENE_H
#define GJ_TESTS_CKPT_SCENE_H

#include <granjet/granjet.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "gj_rng.h"

enum { SCENE_STICK, SCENE_SLIP, SCENE_TINY, SCENE_GAS };

#define GAS_BOX 34.0

typedef struct {
    int kind;
    gj_grains *g;
    gj_stepper *s;
    gj_target *t;     /* NULL for the gas */
    gj_boundary *b;   /* NULL for the gas */
    gj_jet *j;        /* NULL for the gas */
    gj_field *f;
    gj_corr *c;
    gj_bhist *h;
    gj_cone *cone, *probe; /* NULL for the gas */
    uint64_t step;    /* the loop's own counter (user bytes of the checkpoint) */
} scene;

#define SCENE_TRY(call)                                                       \
    do {                                                                      \
        gj_status scene_st_ = (call);                                         \
        if (scene_st_ != GJ_OK) return scene_st_;                             \
    } while (0)

static inline int scene_has_jet(int kind)
{
    return kind != SCENE_GAS;
}

/* Every handle of the kind, created; configured (parameters set) only when
 * `configure` is nonzero: a load must bring the parameters itself. The
 * stepper is attached to the target and boundary either way (attachments
 * are the caller's business). */
static inline gj_status scene_create(scene *sc, int kind, int configure)
{
    memset(sc, 0, sizeof *sc);
    sc->kind = kind;
    SCENE_TRY(gj_grains_create(&sc->g));
    SCENE_TRY(gj_stepper_create(&sc->s));
    SCENE_TRY(gj_field_create(&sc->f));
    SCENE_TRY(gj_corr_create(&sc->c));
    SCENE_TRY(gj_bhist_create(&sc->h));
    if (scene_has_jet(kind)) {
        SCENE_TRY(gj_target_create(&sc->t));
        SCENE_TRY(gj_boundary_create(&sc->b));
        SCENE_TRY(gj_jet_create(&sc->j));
        SCENE_TRY(gj_cone_create(&sc->cone));
        SCENE_TRY(gj_cone_create(&sc->probe));
        SCENE_TRY(gj_stepper_attach(sc->s, sc->t, sc->b));
    }
    SCENE_TRY(gj_stepper_set(sc->s, "record_collisions", 1)); /* feeds bhist */
    if (!configure) {
        /* record_collisions is restored by a load like any parameter; it is
         * set here only so that a blank scene steps like a configured one
         * when no load happens. */
        return GJ_OK;
    }
    const int tiny = kind == SCENE_TINY;
    if (kind == SCENE_GAS) {
        /* Dense and dissipative (phi 0.71, eps 0.5): clusters form, so
         * the contact memory holds lasting contacts at the splits. */
        SCENE_TRY(gj_stepper_set(sc->s, "box_x", GAS_BOX));
        SCENE_TRY(gj_stepper_set(sc->s, "box_y", GAS_BOX));
        SCENE_TRY(gj_stepper_set(sc->s, "dt", 0.01));
        SCENE_TRY(gj_stepper_set(sc->s, "mu", 0.3));
        SCENE_TRY(gj_stepper_set(sc->s, "eps", 0.5));
        /* A pair list kept across steps: a load must restore it. */
        SCENE_TRY(gj_stepper_set(sc->s, "skin", 0.4));
        SCENE_TRY(gj_field_set(sc->f, "x_min", 0.0));
        SCENE_TRY(gj_field_set(sc->f, "x_max", GAS_BOX));
        SCENE_TRY(gj_field_set(sc->f, "y_min", 0.0));
        SCENE_TRY(gj_field_set(sc->f, "y_max", GAS_BOX));
        SCENE_TRY(gj_field_set(sc->f, "nx", 8));
        SCENE_TRY(gj_field_set(sc->f, "ny", 8));
        SCENE_TRY(gj_corr_set(sc->c, "r_max", 6.0));
        SCENE_TRY(gj_corr_set(sc->c, "bins", 60));
        SCENE_TRY(gj_corr_set(sc->c, "x_min", 0.0));
        SCENE_TRY(gj_corr_set(sc->c, "x_max", GAS_BOX));
        SCENE_TRY(gj_corr_set(sc->c, "y_min", 0.0));
        SCENE_TRY(gj_corr_set(sc->c, "y_max", GAS_BOX));
        SCENE_TRY(gj_bhist_set(sc->h, "bins", 10));
        return GJ_OK;
    }
    const double width = tiny ? 16.0 : 20.0, y_inject = tiny ? 22.0 : 60.0;
    SCENE_TRY(gj_jet_set(sc->j, "width", width));
    SCENE_TRY(gj_jet_set(sc->j, "y_inject", y_inject));
    SCENE_TRY(gj_jet_set(sc->j, "seed", kind == SCENE_SLIP ? 7.0 : 3.0));
    SCENE_TRY(gj_jet_set(sc->j, "block_length", tiny ? 24.0 : 40.0));
    /* A looser jet than the paper's 0.82: without granjet-jet's nozzle a
     * dense column carries the target's impulses through its contacts up
     * to the entrance within a few steps, and the jet refuses to inject
     * into a disturbed column. */
    SCENE_TRY(gj_jet_set(sc->j, "phi", tiny ? 0.45 : 0.6));
    SCENE_TRY(gj_target_set(sc->t, "width", tiny ? 6.0 : 10.0));
    SCENE_TRY(gj_boundary_set_text(sc->b, "rule", kind == SCENE_SLIP ? "slip" : "stick"));
    /* Exits close by, so that grains leave (and the contact memory follows
     * removals) within a short run. */
    SCENE_TRY(gj_boundary_set(sc->b, "ymin", tiny ? 0.0 : 2.0));
    SCENE_TRY(gj_boundary_set(sc->b, "xmin", tiny ? -9.0 : -12.0));
    SCENE_TRY(gj_boundary_set(sc->b, "xmax", tiny ? 9.0 : 12.0));
    SCENE_TRY(gj_boundary_set(sc->b, "ymax", y_inject + 5.0));
    SCENE_TRY(gj_stepper_set(sc->s, "dt", 0.02));
    SCENE_TRY(gj_stepper_set(sc->s, "mu", 0.5));
    if (kind == SCENE_SLIP) SCENE_TRY(gj_stepper_set(sc->s, "max_displacement", 0.04));
    /* The stick jets keep a pair list across steps (removals and the jet's
     * additions rebuild it), which a load must restore. */
    if (kind != SCENE_SLIP) SCENE_TRY(gj_stepper_set(sc->s, "skin", 0.5));
    SCENE_TRY(gj_field_set(sc->f, "x_min", -20.0));
    SCENE_TRY(gj_field_set(sc->f, "x_max", 20.0));
    SCENE_TRY(gj_field_set(sc->f, "y_min", -20.0));
    SCENE_TRY(gj_field_set(sc->f, "y_max", y_inject));
    SCENE_TRY(gj_field_set(sc->f, "nx", tiny ? 4 : 16));
    SCENE_TRY(gj_field_set(sc->f, "ny", tiny ? 4 : 16));
    SCENE_TRY(gj_field_set(sc->f, "target_half_width", tiny ? 3.0 : 5.0));
    SCENE_TRY(gj_field_set(sc->f, "target_top_y", tiny ? 3.0 : 5.0));
    SCENE_TRY(gj_corr_set(sc->c, "r_max", 4.0));
    SCENE_TRY(gj_corr_set(sc->c, "bins", tiny ? 8 : 40));
    SCENE_TRY(gj_corr_set(sc->c, "x_min", -10.0));
    SCENE_TRY(gj_corr_set(sc->c, "x_max", 10.0));
    SCENE_TRY(gj_corr_set(sc->c, "y_min", 5.0));
    SCENE_TRY(gj_corr_set(sc->c, "y_max", y_inject));
    SCENE_TRY(gj_bhist_set(sc->h, "bins", tiny ? 5 : 20));
    SCENE_TRY(gj_cone_set(sc->cone, "cut_y", 100.0)); /* every grain: a busy accumulator */
    SCENE_TRY(gj_cone_set_text(sc->cone, "mode", "downstream"));
    SCENE_TRY(gj_cone_set(sc->probe, "cut_dx", 2.0));
    SCENE_TRY(gj_cone_set_text(sc->probe, "mode", "lateral"));
    return GJ_OK;
}

/* The initial grains: the jet filled down to just above the target, or a
 * lattice of slightly polydisperse discs with random velocities. */
static inline gj_status scene_start(scene *sc)
{
    /* The jet's front just above the target: collisions from the first steps. */
    if (scene_has_jet(sc->kind)) return gj_jet_fill(sc->j, sc->g, sc->kind == SCENE_TINY ? 3.2 : 5.2);
    enum { SIDE = 17 };
    double x[SIDE * SIDE], y[SIDE * SIDE], vx[SIDE * SIDE], vy[SIDE * SIDE], w[SIDE * SIDE],
        r[SIDE * SIDE];
    rng q = {42};
    for (int i = 0; i < SIDE * SIDE; i++) {
        x[i] = (i % SIDE + 0.5) * (GAS_BOX / SIDE);
        y[i] = (i / SIDE + 0.5) * (GAS_BOX / SIDE);
        vx[i] = between(&q, -1.0, 1.0);
        vy[i] = between(&q, -1.0, 1.0);
        w[i] = between(&q, -0.5, 0.5);
        r[i] = between(&q, 0.9, 1.0); /* the lattice spacing is 2 */
    }
    return gj_grains_add(sc->g, SIDE * SIDE, x, y, vx, vy, w, r, NULL);
}

/* A frame for the cones: the grains themselves (the lateral probe may
 * select nothing yet: an empty frame is no error). */
static inline gj_status scene_cones(scene *sc)
{
    SCENE_TRY(gj_cone_accumulate(sc->cone, sc->g));
    return gj_cone_accumulate(sc->probe, sc->g);
}

/* The grain-grain collisions of the last advance call into bhist. */
static inline gj_status scene_collisions(scene *sc)
{
    size_t n;
    SCENE_TRY(gj_stepper_collision_count(sc->s, &n));
    if (n == 0) return GJ_OK;
    uint64_t *idb = malloc(n * sizeof *idb);
    double *b = malloc(n * sizeof *b);
    gj_status st = idb && b ? gj_stepper_collisions(sc->s, n, NULL, idb, b, NULL, NULL) : GJ_ERR_NOMEM;
    size_t m = 0;
    for (size_t k = 0; k < n && st == GJ_OK; k++)
        if (idb[k] != UINT64_MAX) b[m++] = b[k] > 1.0 ? 1.0 : b[k];
    if (st == GJ_OK && m > 0) st = gj_bhist_accumulate(sc->h, m, b);
    free(idb);
    free(b);
    return st;
}

/* The loop's work after the advance: feed, a spatial sort every 10 steps,
 * the accumulators every 5, a cone window closed every 40. */
static inline gj_status scene_after_advance(scene *sc)
{
    if (sc->j != NULL) {
        double dt;
        SCENE_TRY(gj_stepper_diagnostic(sc->s, "dt", &dt));
        SCENE_TRY(gj_jet_feed(sc->j, sc->g, dt));
    }
    const uint64_t k = sc->step++;
    if (k % 10 == 9) SCENE_TRY(gj_grains_sort_spatial(sc->g, 2.4));
    if (k % 5 == 4) {
        SCENE_TRY(gj_field_accumulate(sc->f, sc->g));
        SCENE_TRY(gj_corr_accumulate(sc->c, sc->g));
        SCENE_TRY(scene_collisions(sc));
        if (sc->cone != NULL) SCENE_TRY(scene_cones(sc));
    }
    if (sc->cone != NULL && k % 40 == 39) SCENE_TRY(gj_cone_close_window(sc->cone));
    return GJ_OK;
}

/* One step of the loop: advance one timestep, then the rest. */
static inline gj_status scene_step(scene *sc)
{
    SCENE_TRY(gj_stepper_advance(sc->s, sc->g, 1));
    return scene_after_advance(sc);
}

static inline gj_status scene_run(scene *sc, uint64_t steps)
{
    for (uint64_t k = 0; k < steps; k++) SCENE_TRY(scene_step(sc));
    return GJ_OK;
}

/* Registers every handle of the scene (the cones under two names). */
static inline gj_status scene_register(gj_checkpoint *ck, scene *sc)
{
    SCENE_TRY(gj_checkpoint_add_grains(ck, sc->g, NULL));
    SCENE_TRY(gj_checkpoint_add_stepper(ck, sc->s, NULL));
    SCENE_TRY(gj_checkpoint_add_field(ck, sc->f, NULL));
    SCENE_TRY(gj_checkpoint_add_corr(ck, sc->c, NULL));
    SCENE_TRY(gj_checkpoint_add_bhist(ck, sc->h, NULL));
    if (sc->j != NULL) {
        SCENE_TRY(gj_checkpoint_add_target(ck, sc->t, NULL));
        SCENE_TRY(gj_checkpoint_add_boundary(ck, sc->b, NULL));
        SCENE_TRY(gj_checkpoint_add_jet(ck, sc->j, NULL));
        SCENE_TRY(gj_checkpoint_add_cone(ck, sc->cone, "measure"));
        SCENE_TRY(gj_checkpoint_add_cone(ck, sc->probe, "probe"));
    }
    return GJ_OK;
}

/* The loop counter as user bytes, little-endian. */
static inline gj_status scene_put_step(gj_checkpoint *ck, const scene *sc)
{
    unsigned char b[8];
    for (int k = 0; k < 8; k++) b[k] = (unsigned char)(sc->step >> (8 * k));
    return gj_checkpoint_set_user_data(ck, b, 8);
}

static inline gj_status scene_get_step(gj_checkpoint *ck, scene *sc)
{
    unsigned char b[8];
    size_t n;
    SCENE_TRY(gj_checkpoint_user_size(ck, &n));
    if (n != 8) return GJ_ERR_SIZE;
    SCENE_TRY(gj_checkpoint_user_data(ck, b, 8));
    sc->step = 0;
    for (int k = 0; k < 8; k++) sc->step |= (uint64_t)b[k] << (8 * k);
    return GJ_OK;
}

static inline void scene_free(scene *sc)
{
    gj_grains_destroy(sc->g);
    gj_stepper_destroy(sc->s);
    gj_target_destroy(sc->t);
    gj_boundary_destroy(sc->b);
    gj_jet_destroy(sc->j);
    gj_field_destroy(sc->f);
    gj_corr_destroy(sc->c);
    gj_bhist_destroy(sc->h);
    gj_cone_destroy(sc->cone);
    gj_cone_destroy(sc->probe);
    memset(sc, 0, sizeof *sc);
}

#endif

/* libFuzzer target: the checkpoint loader (tools/fuzz.sh builds and runs it).
 *
 * Input: one mode byte, then the bytes of a file. Mode bit 0 set: the
 * header's payload length and the trailing CRC-64 are made consistent
 * before loading, so that mutations reach the section parser and the
 * modules' validation instead of stopping at the checksum (mode 0 tests
 * the framing and the checksum themselves).
 *
 * Each input loads into fresh blank handles of the tiny scene
 * (tests/support/ckpt_scene.h; the seeds in tests/fuzz/corpus/checkpoint hold that
 * set). A load may fail in any documented way, but:
 * - a failure must be GJ_ERR_PARSE, GJ_ERR_STATE or GJ_ERR_NOMEM, leave the
 *   handles as they were, and say something;
 * - a success must give grains that pass gj_grains_check(), a state that
 *   saves to bytes that load again and save to the same bytes, and handles
 *   that the library can use: a step, a feed of the jet, the accumulators
 *   and their results (only bounded work: the fuzzer must stay fast).
 * Anything else aborts, which libFuzzer reports as a crash. */
#include <math.h>

#include "ckpt_scene.h"
#include "fuzz_load.h"
#include "engine/grains_internal.h"

static double param(gj_status (*get)(void *, const char *, double *), void *h, const char *name)
{
    double v = 0.0;
    FUZZ_CHECK(get(h, name, &v) == GJ_OK, "no parameter %s", name);
    return v;
}

static gj_status get_field(void *h, const char *n, double *v) { return gj_field_get(h, n, v); }
static gj_status get_corr(void *h, const char *n, double *v) { return gj_corr_get(h, n, v); }
static gj_status get_bhist(void *h, const char *n, double *v) { return gj_bhist_get(h, n, v); }
static gj_status get_jet(void *h, const char *n, double *v) { return gj_jet_get(h, n, v); }

static int within(double v, double lo, double hi)
{
    return fabs(v) >= lo && fabs(v) <= hi;
}

/* Whether a state is of a scale the engine is meant for: lengths, speeds,
 * masses and parameters far from the ends of the double range. The
 * invariants the loader checks allow any finite values, as gj_grains_add()
 * and the setters do; stepping grains of radius 1e303, or masses 1e300
 * apart, overflows the products of the collision solve (a NaN, found by
 * this fuzzer and reported in doc/reliability.md, whose sections 1 and 3
 * deal with the engine's range). Such states are stepped too, for crashes
 * and undefined behaviour, but only sane ones must stay finite. */
static int sane(const scene *sc)
{
    const gj_grains *g = sc->g;
    for (size_t i = 0; i < g->count; i++) {
        if (!within(g->x[i], 0, 1e6) || !within(g->y[i], 0, 1e6) || !within(g->r[i], 1e-3, 1e3) ||
            !within(g->vx[i], 0, 1e6) || !within(g->vy[i], 0, 1e6) || !within(g->w[i], 0, 1e6) ||
            !within(g->m[i], 1e-9, 1e9) || !within(g->I[i], 1e-9, 1e9))
            return 0;
    }
    double v;
    static const char *const sp[] = {"dt", "box_x", "box_y", "max_displacement"};
    for (size_t k = 0; k < 4; k++)
        if (gj_stepper_get(sc->s, sp[k], &v) != GJ_OK || !within(v, 0, 1e3)) return 0;
    static const char *const tp[] = {"cx", "cy", "width", "height", "radius"};
    for (size_t k = 0; k < 5; k++)
        if (gj_target_get(sc->t, tp[k], &v) != GJ_OK || !within(v, 0, 1e6)) return 0;
    static const char *const bp[] = {"wall_xmin", "wall_xmax", "wall_ymin", "wall_ymax"};
    for (size_t k = 0; k < 4; k++)
        if (gj_boundary_get(sc->b, bp[k], &v) != GJ_OK || !(isinf(v) || within(v, 0, 1e6)))
            return 0;
    return 1;
}

/* Uses a loaded state, within bounds that keep one input in milliseconds. */
static void exercise(scene *sc)
{
    size_t n;
    FUZZ_CHECK(gj_grains_count(sc->g, &n) == GJ_OK, "count");
    double buf[64];
    if (n <= 2000) {
        double sweeps, passes;
        gj_stepper_get(sc->s, "sweeps", &sweeps);
        gj_stepper_get(sc->s, "passes", &passes);
        const int must_stay_finite = sane(sc);
        if (sweeps <= 1000 && passes <= 1000) (void)gj_stepper_advance(sc->s, sc->g, 1);
        if (must_stay_finite)
            FUZZ_CHECK(gj_grains_check(sc->g) == GJ_OK, "the step broke the grains: %s",
                       gj_grains_errmsg(sc->g));
        /* Grains the step made non-finite are outside every other call's
         * contract: nothing more to try on them. */
        if (gj_grains_check(sc->g) != GJ_OK) return;
    }
    /* A feed makes a block only when the column runs short (the loader
     * checks that it is made up to the clock): a block is quick for a
     * narrow jet of grains not too small, well below jamming, at a loose
     * tolerance. Packing near jamming (phi 0.9) or with radii down to 0.05
     * (p = 1.9) is valid but takes seconds under the sanitizers. */
    if (param(get_jet, sc->j, "width") <= 64 && param(get_jet, sc->j, "block_length") <= 64 &&
        param(get_jet, sc->j, "relax_tol") >= 1e-4 && param(get_jet, sc->j, "phi") <= 0.7 &&
        param(get_jet, sc->j, "p") <= 1.0 && n <= 2000) {
        /* A feed only adds grains made by the jet, which the grains
         * handle checks: whatever the step did, the feed cannot make
         * things worse, so it is not asserted on. */
        (void)gj_jet_feed(sc->j, sc->g, 0.5);
    }
    double v;
    const double cells = param(get_field, sc->f, "nx") * param(get_field, sc->f, "ny");
    if (cells <= 4096) {
        (void)gj_field_accumulate(sc->f, sc->g);
        static double fbuf[4096];
        (void)gj_field_result(sc->f, "speed_l1", 4096, fbuf);
        (void)gj_field_deadzone(sc->f, "height", &v);
    }
    if (param(get_corr, sc->c, "bins") <= 64 && n <= 2000) {
        (void)gj_corr_accumulate(sc->c, sc->g);
        (void)gj_corr_result(sc->c, "g", 64, buf);
        (void)gj_corr_decay(sc->c, &v, &v, &v, NULL);
    }
    if (param(get_bhist, sc->h, "bins") <= 63) {
        (void)gj_bhist_result(sc->h, "density", 64, buf);
        (void)gj_bhist_compare(sc->h, 2.5, &v, &v, &v);
    }
    (void)gj_cone_close_window(sc->cone);
    (void)gj_cone_result(sc->cone, &v, &v, &v, &v);
    size_t w;
    if (gj_cone_window_count(sc->probe, &w) == GJ_OK && w > 0)
        (void)gj_cone_window(sc->probe, w - 1, &v, &v);
    (void)gj_jet_diagnostic(sc->j, "made_to", &v);
    (void)gj_stepper_diagnostic(sc->s, "dt", &v);
}

int LLVMFuzzerTestOneInput(const unsigned char *data, size_t size);

int LLVMFuzzerTestOneInput(const unsigned char *data, size_t size)
{
    unsigned char *file = fuzz_file(data, &size);
    if (file == NULL) return 0;
    scene sc;
    gj_checkpoint *ck = NULL;
    FUZZ_CHECK(scene_create(&sc, SCENE_TINY, 0) == GJ_OK, "scene");
    FUZZ_CHECK(gj_checkpoint_create(&ck) == GJ_OK && scene_register(ck, &sc) == GJ_OK, "register");
    if (fuzz_load(ck, file, size)) {
        FUZZ_CHECK(gj_grains_check(sc.g) == GJ_OK, "loaded grains break an invariant: %s",
                   gj_grains_errmsg(sc.g));
        exercise(&sc);
    }
    gj_checkpoint_destroy(ck);
    scene_free(&sc);
    free(file);
    return 0;
}

/* The jet impact experiment (granjet/impact.h): bad input and wrong states
 * refused with their codes and messages; the run to a steady state; the
 * same bits whatever the advance calls and checkpoints in between; the
 * owned handles' guard; the atomic file handle (granjet/file.h). */
#include "gj_test.h"
#include <granjet/granjet.h>

#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

static char tmpdir[256];

static int make_tmpdir(void **state)
{
    (void)state;
    const char *base = getenv("TMPDIR");
    snprintf(tmpdir, sizeof tmpdir, "%s/gj-test-impact-XXXXXX", base && *base ? base : "/tmp");
    return mkdtemp(tmpdir) ? 0 : -1;
}

static int remove_tmpdir(void **state)
{
    (void)state;
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmpdir);
    return system(cmd) == 0 ? 0 : -1;
}

/* A small scene: D_j = 10 grain diameters (about 4,700 steps). */
static gj_impact *small(void)
{
    gj_impact *imp;
    assert_int_equal(gj_impact_create(&imp), GJ_OK);
    assert_int_equal(gj_impact_set(imp, "dj", 10), GJ_OK);
    return imp;
}

/* results.json without its timing (this process's) */
static char *json_of(gj_impact *imp)
{
    size_t n;
    assert_int_equal(gj_impact_results_json(imp, NULL, 0, &n), GJ_OK);
    char *buf = malloc(n + 1);
    assert_non_null(buf);
    assert_int_equal(gj_impact_results_json(imp, buf, n + 1, &n), GJ_OK);
    assert_int_equal(strlen(buf), n);
    char *timing = strstr(buf, "  \"timing\":");
    assert_non_null(timing);
    *timing = '\0';
    return buf;
}

static void fails_with(gj_status got, gj_status want, const char *msg, const char *needle)
{
    if (got != want || strstr(msg, needle) == NULL)
        fail_msg("status %d (want %d), message '%s' (want '%s')", got, want, msg, needle);
}

/* ---- api ------------------------------------------------------------------- */

static void null_handles(void **state)
{
    (void)state;
    gj_impact *imp = NULL;
    double v = 0;
    int done = 7;
    size_t n;
    gj_grains *g;
    assert_int_equal(gj_impact_create(NULL), GJ_ERR_NULL);
    gj_impact_destroy(NULL);
    assert_string_equal(gj_impact_errmsg(NULL), "handle is NULL");
    assert_int_equal(gj_impact_set(NULL, "dj", 10), GJ_ERR_NULL);
    assert_int_equal(gj_impact_start(NULL), GJ_ERR_NULL);
    assert_int_equal(gj_impact_advance(NULL, 1, &done), GJ_ERR_NULL);
    assert_int_equal(gj_impact_run(NULL, NULL, NULL), GJ_ERR_NULL);
    assert_int_equal(gj_impact_result(NULL, "steps", &v), GJ_ERR_NULL);
    assert_true(isnan(v));
    assert_int_equal(gj_impact_results_json(NULL, NULL, 0, &n), GJ_ERR_NULL);
    assert_int_equal(gj_impact_write_results(NULL, tmpdir), GJ_ERR_NULL);
    assert_int_equal(gj_impact_grains(NULL, &g), GJ_ERR_NULL);
    assert_int_equal(gj_checkpoint_add_impact(NULL, NULL, NULL), GJ_ERR_NULL);
    assert_int_equal(gj_impact_create(&imp), GJ_OK);
    fails_with(gj_impact_result(imp, NULL, &v), GJ_ERR_NULL, gj_impact_errmsg(imp), "name");
    assert_int_equal(gj_impact_result(imp, "steps", NULL), GJ_ERR_NULL);
    fails_with(gj_impact_results_json(imp, NULL, 0, NULL), GJ_ERR_NULL, gj_impact_errmsg(imp),
               "length");
    fails_with(gj_impact_write_results(imp, NULL), GJ_ERR_NULL, gj_impact_errmsg(imp), "dir");
    fails_with(gj_impact_grains(imp, NULL), GJ_ERR_NULL, gj_impact_errmsg(imp), "out");
    gj_jet *j;
    gj_target *t;
    gj_boundary *b;
    gj_stepper *s;
    gj_cone *c;
    gj_field *f;
    gj_corr *r;
    gj_bhist *h;
    assert_int_equal(gj_impact_grains(imp, &g), GJ_OK);
    assert_int_equal(gj_impact_jet(imp, &j), GJ_OK);
    assert_int_equal(gj_impact_target(imp, &t), GJ_OK);
    assert_int_equal(gj_impact_boundary(imp, &b), GJ_OK);
    assert_int_equal(gj_impact_stepper(imp, &s), GJ_OK);
    assert_int_equal(gj_impact_cone(imp, &c), GJ_OK);
    assert_int_equal(gj_impact_field(imp, &f), GJ_OK);
    assert_int_equal(gj_impact_corr(imp, &r), GJ_OK);
    assert_int_equal(gj_impact_bhist(imp, &h), GJ_OK);
    assert_true(g && j && t && b && s && c && f && r && h);
    gj_checkpoint *ck;
    assert_int_equal(gj_checkpoint_create(&ck), GJ_OK);
    assert_int_equal(gj_checkpoint_add_impact(ck, NULL, NULL), GJ_ERR_NULL);
    assert_int_equal(gj_checkpoint_add_impact(ck, imp, NULL), GJ_OK);
    fails_with(gj_checkpoint_add_impact(ck, imp, "again"), GJ_ERR_STATE, gj_checkpoint_errmsg(ck),
               "already registered");
    gj_checkpoint_destroy(ck);
    gj_impact_destroy(imp);
}

static void parameters(void **state)
{
    (void)state;
    gj_impact *imp;
    assert_int_equal(gj_impact_create(&imp), GJ_OK);
    size_t n;
    assert_int_equal(gj_impact_param_count(imp, &n), GJ_OK);
    assert_int_equal(n, 26);
    /* the defaults of granjet-jet's options */
    const char *names[] = {"dj", "chi", "target", "rule", "mu", "eps", "p", "phi", "windows"};
    const double defaults[] = {40, 0.5, 0, 1, 0.5, 0.9, 0.4, 0.82, 4};
    for (size_t k = 0; k < sizeof names / sizeof names[0]; k++) {
        double v;
        assert_int_equal(gj_impact_get(imp, names[k], &v), GJ_OK);
        assert_true(v == defaults[k]);
    }
    char text[32];
    assert_int_equal(gj_impact_get_text(imp, "rule", text, sizeof text), GJ_OK);
    assert_string_equal(text, "stick");
    fails_with(gj_impact_set(imp, "dj", 7), GJ_ERR_INVALID, gj_impact_errmsg(imp), "dj must be in [8");
    fails_with(gj_impact_set(imp, "chi", NAN), GJ_ERR_INVALID, gj_impact_errmsg(imp), "nan");
    fails_with(gj_impact_set(imp, "chi", 0), GJ_ERR_INVALID, gj_impact_errmsg(imp), "(0, 10]");
    fails_with(gj_impact_set(imp, "windows", 2.5), GJ_ERR_INVALID, gj_impact_errmsg(imp), "integer");
    fails_with(gj_impact_set(imp, "threads", 2), GJ_ERR_INVALID, gj_impact_errmsg(imp), "[1, 1]");
    fails_with(gj_impact_set(imp, "seed", 9007199254740992.0), GJ_ERR_INVALID,
               gj_impact_errmsg(imp), "seed must be in");
    fails_with(gj_impact_set(imp, "bogus", 1), GJ_ERR_UNKNOWN_PARAM, gj_impact_errmsg(imp), "bogus");
    fails_with(gj_impact_set_text(imp, "rule", "sideways"), GJ_ERR_PARSE, gj_impact_errmsg(imp),
               "slip, stick, frictional");
    fails_with(gj_impact_set_text(imp, "mu", "1e999"), GJ_ERR_PARSE, gj_impact_errmsg(imp), "mu");
    assert_int_equal(gj_impact_set_text(imp, "mu", "inf"), GJ_OK);
    const char *choice;
    assert_int_equal(gj_impact_param_choice(imp, "target", 2, &choice), GJ_OK);
    assert_string_equal(choice, "disc");
    assert_int_equal(gj_impact_param_choice(imp, "target", 3, &choice), GJ_ERR_RANGE);
    assert_int_equal(gj_impact_param_choice(imp, "dj", 0, &choice), GJ_ERR_STATE);
    /* together: checked at the start, nothing run, the parameters correctable */
    assert_int_equal(gj_impact_set(imp, "mu_t", 0.1), GJ_OK);
    fails_with(gj_impact_start(imp), GJ_ERR_INVALID, gj_impact_errmsg(imp),
               "eps_t and mu_t only apply to rule frictional");
    assert_int_equal(gj_impact_set(imp, "mu_t", 0.5), GJ_OK);
    assert_int_equal(gj_impact_set(imp, "aspect", 0.5), GJ_OK);
    fails_with(gj_impact_start(imp), GJ_ERR_INVALID, gj_impact_errmsg(imp),
               "aspect only applies to target rectangle");
    assert_int_equal(gj_impact_set(imp, "aspect", 0.25), GJ_OK);
    assert_int_equal(gj_impact_set(imp, "u0", 1e-6), GJ_OK);
    assert_int_equal(gj_impact_set(imp, "dt", 5e-20), GJ_OK);
    fails_with(gj_impact_start(imp), GJ_ERR_INVALID, gj_impact_errmsg(imp), "more than 1e9 steps");
    assert_int_equal(gj_impact_set(imp, "u0", 1), GJ_OK);
    assert_int_equal(gj_impact_set(imp, "dt", 0), GJ_OK);
    assert_int_equal(gj_impact_set(imp, "window", 1e-3), GJ_OK);
    fails_with(gj_impact_start(imp), GJ_ERR_INVALID, gj_impact_errmsg(imp), "shorter than 4 frames");
    assert_int_equal(gj_impact_set(imp, "window", 0.5), GJ_OK);
    /* scenes whose field grid the field cannot hold: refused at the start */
    assert_int_equal(gj_impact_set(imp, "dj", 150), GJ_OK);
    assert_int_equal(gj_impact_set(imp, "chi", 10), GJ_OK);
    fails_with(gj_impact_start(imp), GJ_ERR_INVALID, gj_impact_errmsg(imp), "field grid");
    assert_int_equal(gj_impact_set(imp, "dj", 1e5), GJ_OK);
    assert_int_equal(gj_impact_set(imp, "chi", 0.5), GJ_OK);
    fails_with(gj_impact_start(imp), GJ_ERR_INVALID, gj_impact_errmsg(imp), "lower dj or chi");
    double steps;
    assert_int_equal(gj_impact_result(imp, "steps", &steps), GJ_OK);
    assert_true(steps == 0);
    gj_impact_destroy(imp);
}

static void states(void **state)
{
    (void)state;
    gj_impact *imp = small();
    double v = 1;
    int done = 7;
    char path[400];
    snprintf(path, sizeof path, "%s/states", tmpdir);
    assert_int_equal(mkdir(path, 0755), 0);
    fails_with(gj_impact_write_results(imp, path), GJ_ERR_STATE, gj_impact_errmsg(imp),
               "has not started");
    fails_with(gj_impact_write_results(imp, ""), GJ_ERR_INVALID, gj_impact_errmsg(imp), "empty");
    fails_with(gj_impact_result(imp, "psi0_deg_mean", &v), GJ_ERR_STATE, gj_impact_errmsg(imp),
               "not steady yet");
    assert_true(isnan(v));
    fails_with(gj_impact_result(imp, "Psi0", &v), GJ_ERR_UNKNOWN_PARAM, gj_impact_errmsg(imp),
               "psi0_deg_mean");
    assert_int_equal(gj_impact_advance(imp, 0, &done), GJ_OK); /* starts */
    assert_int_equal(done, 0);
    fails_with(gj_impact_set(imp, "dj", 12), GJ_ERR_STATE, gj_impact_errmsg(imp),
               "cannot change once the run has started");
    fails_with(gj_impact_set_text(imp, "rule", "slip"), GJ_ERR_STATE, gj_impact_errmsg(imp),
               "cannot change");
    assert_int_equal(gj_impact_set(imp, "dj", 10), GJ_OK); /* the same value is fine */
    assert_int_equal(gj_impact_result(imp, "grains_injected", &v), GJ_OK);
    assert_true(v > 0); /* filled down to the target */
    assert_int_equal(gj_impact_advance(imp, 100, &done), GJ_OK);
    assert_int_equal(gj_impact_result(imp, "steps", &v), GJ_OK);
    assert_true(v == 100);
    fails_with(gj_impact_result(imp, "steady_time", &v), GJ_ERR_STATE, gj_impact_errmsg(imp),
               "not steady yet");
    /* results so far, written */
    char missing[420];
    snprintf(missing, sizeof missing, "%s/nowhere", path);
    fails_with(gj_impact_write_results(imp, missing), GJ_ERR_IO, gj_impact_errmsg(imp), "nowhere");
    assert_int_equal(gj_impact_write_results(imp, path), GJ_OK);
    size_t n;
    char small_buf[8];
    fails_with(gj_impact_results_json(imp, small_buf, sizeof small_buf, &n), GJ_ERR_SIZE,
               gj_impact_errmsg(imp), "too small");
    assert_true(n > 1000);
    /* the results of the step that found the steady state, before any
     * measured frame */
    double steady = 0;
    while (!steady) {
        assert_int_equal(gj_impact_advance(imp, 1, &done), GJ_OK);
        assert_int_equal(gj_impact_result(imp, "steady_reached", &steady), GJ_OK);
    }
    assert_int_equal(gj_impact_write_results(imp, path), GJ_OK);
    /* to the end */
    while (!done) assert_int_equal(gj_impact_advance(imp, 1000, &done), GJ_OK);
    assert_int_equal(gj_impact_result(imp, "steady_reached", &v), GJ_OK);
    assert_true(v == 1);
    fails_with(gj_impact_advance(imp, 1, &done), GJ_ERR_STATE, gj_impact_errmsg(imp),
               "the run is finished");
    assert_int_equal(done, 1);
    fails_with(gj_impact_run(imp, NULL, NULL), GJ_ERR_STATE, gj_impact_errmsg(imp), "finished");
    double psi, sd, ab, dz;
    assert_int_equal(gj_impact_result(imp, "psi0_deg_mean", &psi), GJ_OK);
    assert_int_equal(gj_impact_result(imp, "psi0_deg_std", &sd), GJ_OK);
    assert_int_equal(gj_impact_result(imp, "a_minus_b_mean", &ab), GJ_OK);
    assert_int_equal(gj_impact_result(imp, "deadzone_height", &dz), GJ_OK);
    /* a cone between the ideal fluid's 38.3 degrees and none; A - B as the
     * cone's relation gives it (cos Psi0 = 1 - (A - B) chi) */
    assert_true(psi > 15 && psi < 45 && sd >= 0 && sd < 5);
    gj_assert_close(ab, (1 - cos(psi * 3.14159265358979323846 / 180)) / 0.5, 0.02);
    assert_true(dz > 0);
    assert_int_equal(gj_impact_result(imp, "bookkeeping_exact", &v), GJ_OK);
    assert_true(v == 1);
    assert_int_equal(gj_impact_write_results(imp, path), GJ_OK);
    gj_impact_destroy(imp);
}

/* A run given up: no steady state before max_time. */
static void not_steady(void **state)
{
    (void)state;
    gj_impact *imp = small();
    assert_int_equal(gj_impact_set(imp, "max_time", 1), GJ_OK);
    assert_int_equal(gj_impact_run(imp, NULL, NULL), GJ_OK);
    double v;
    assert_int_equal(gj_impact_result(imp, "finished", &v), GJ_OK);
    assert_true(v == 1);
    assert_int_equal(gj_impact_result(imp, "steady_reached", &v), GJ_OK);
    assert_true(v == 0);
    fails_with(gj_impact_result(imp, "psi0_deg_mean", &v), GJ_ERR_STATE, gj_impact_errmsg(imp),
               "ended without a steady state");
    char *json = json_of(imp);
    assert_non_null(strstr(json, "\"reached\": false"));
    assert_non_null(strstr(json, "\"psi0_deg_mean\": null"));
    free(json);
    gj_impact_destroy(imp);
}

/* ---- guard ----------------------------------------------------------------- */

static void owned_handles_guarded(void **state)
{
    (void)state;
    gj_impact *imp = small();
    int done;
    assert_int_equal(gj_impact_advance(imp, 10, &done), GJ_OK);
    gj_stepper *s;
    gj_cone *c;
    assert_int_equal(gj_impact_stepper(imp, &s), GJ_OK);
    assert_int_equal(gj_impact_cone(imp, &c), GJ_OK);
    /* reading is fine */
    double v;
    assert_int_equal(gj_stepper_diagnostic(s, "steps", &v), GJ_OK);
    assert_true(v == 10);
    /* a change makes the next advance refuse, naming it; undone, it goes on */
    assert_int_equal(gj_stepper_set(s, "slop", 0.01), GJ_OK);
    fails_with(gj_impact_advance(imp, 1, &done), GJ_ERR_STATE, gj_impact_errmsg(imp),
               "the stepper's slop is 0.01");
    assert_int_equal(gj_stepper_set(s, "slop", 5e-3), GJ_OK); /* its default again */
    assert_int_equal(gj_impact_advance(imp, 1, &done), GJ_OK);
    assert_int_equal(gj_cone_set(c, "cut_y", 1), GJ_OK);
    fails_with(gj_impact_run(imp, NULL, NULL), GJ_ERR_STATE, gj_impact_errmsg(imp), "cone's cut_y");
    /* a checkpoint of it is refused too (it could not be loaded) */
    char path[400];
    snprintf(path, sizeof path, "%s/changed.gjk", tmpdir);
    gj_checkpoint *ck;
    assert_int_equal(gj_checkpoint_create(&ck), GJ_OK);
    assert_int_equal(gj_checkpoint_add_impact(ck, imp, NULL), GJ_OK);
    fails_with(gj_checkpoint_save(ck, path), GJ_ERR_STATE, gj_checkpoint_errmsg(ck),
               "an owned handle of the experiment was changed");
    assert_int_equal(access(path, F_OK), -1);
    gj_checkpoint_destroy(ck);
    gj_impact_destroy(imp);
}

/* A progress callback that loads a checkpoint of an experiment not started
 * into the running one: the run stops with GJ_ERR_STATE. */
typedef struct {
    gj_checkpoint *ck;
    const char *path;
} loader;

static int load_at_step_3(void *user, uint64_t done, uint64_t total)
{
    (void)total;
    const loader *l = user;
    if (done == 3) assert_int_equal(gj_checkpoint_load(l->ck, l->path), GJ_OK);
    return done >= 10;
}

static void replaced_while_running(void **state)
{
    (void)state;
    char path[400];
    snprintf(path, sizeof path, "%s/unstarted.gjk", tmpdir);
    gj_impact *fresh = small(), *imp = small();
    gj_checkpoint *ck;
    assert_int_equal(gj_checkpoint_create(&ck), GJ_OK);
    assert_int_equal(gj_checkpoint_add_impact(ck, fresh, NULL), GJ_OK);
    assert_int_equal(gj_checkpoint_save(ck, path), GJ_OK);
    gj_checkpoint_destroy(ck);
    assert_int_equal(gj_checkpoint_create(&ck), GJ_OK);
    assert_int_equal(gj_checkpoint_add_impact(ck, imp, NULL), GJ_OK);
    loader l = {ck, path};
    fails_with(gj_impact_run(imp, load_at_step_3, &l), GJ_ERR_STATE, gj_impact_errmsg(imp),
               "replaced by one not started");
    gj_checkpoint_destroy(ck);
    gj_impact_destroy(imp);
    gj_impact_destroy(fresh);
}

static int stop_at(void *user, uint64_t done, uint64_t total)
{
    assert_true(done <= total);
    return done >= *(uint64_t *)user;
}

/* ---- restart: the same bits ------------------------------------------------- */

static void same_bits_through_checkpoints(void **state)
{
    (void)state;
    gj_impact *ref = small();
    assert_int_equal(gj_impact_run(ref, NULL, NULL), GJ_OK);
    char *want = json_of(ref);
    double total, steady;
    assert_int_equal(gj_impact_result(ref, "steps", &total), GJ_OK);
    assert_int_equal(gj_impact_result(ref, "steady_time", &steady), GJ_OK);
    gj_impact_destroy(ref);
    /* stopped by the callback while settling and while measuring, saved,
     * loaded into a new experiment (a new process's), run on */
    const uint64_t stops[] = {0, 470, (uint64_t)(steady / 0.04) + 123, (uint64_t)total - 7};
    for (size_t k = 0; k < sizeof stops / sizeof stops[0]; k++) {
        char path[400];
        snprintf(path, sizeof path, "%s/run%zu.gjk", tmpdir, k);
        gj_impact *a = small();
        uint64_t stop = stops[k];
        if (stop > 0) assert_int_equal(gj_impact_run(a, stop_at, &stop), GJ_OK);
        double v;
        assert_int_equal(gj_impact_result(a, "steps", &v), GJ_OK);
        assert_true(v == (double)stop);
        gj_checkpoint *ck;
        assert_int_equal(gj_checkpoint_create(&ck), GJ_OK);
        assert_int_equal(gj_checkpoint_add_impact(ck, a, "jet"), GJ_OK);
        assert_int_equal(gj_checkpoint_save(ck, path), GJ_OK);
        gj_checkpoint_destroy(ck);
        gj_impact_destroy(a);
        gj_impact *b;
        assert_int_equal(gj_impact_create(&b), GJ_OK);
        gj_grains *before, *after;
        assert_int_equal(gj_impact_grains(b, &before), GJ_OK);
        assert_int_equal(gj_checkpoint_create(&ck), GJ_OK);
        assert_int_equal(gj_checkpoint_add_impact(ck, b, "jet"), GJ_OK);
        assert_int_equal(gj_checkpoint_load(ck, path), GJ_OK);
        gj_checkpoint_destroy(ck);
        assert_int_equal(gj_impact_grains(b, &after), GJ_OK);
        assert_ptr_equal(before, after); /* the lent handles keep their addresses */
        assert_int_equal(gj_impact_get(b, "dj", &v), GJ_OK);
        assert_true(v == 10); /* the parameters come from the file */
        int done = 0;
        while (!done) assert_int_equal(gj_impact_advance(b, 777, &done), GJ_OK);
        char *got = json_of(b);
        if (strcmp(want, got) != 0) fail_msg("stopped at step %llu: other results", (unsigned long long)stop);
        free(got);
        gj_impact_destroy(b);
    }
    free(want);
}

/* A checkpoint of other handles, or of another experiment's name: refused,
 * the experiment unchanged. */
static void load_mismatch(void **state)
{
    (void)state;
    char path[400];
    snprintf(path, sizeof path, "%s/grains.gjk", tmpdir);
    gj_grains *g;
    gj_checkpoint *ck;
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    assert_int_equal(gj_checkpoint_create(&ck), GJ_OK);
    assert_int_equal(gj_checkpoint_add_grains(ck, g, NULL), GJ_OK);
    assert_int_equal(gj_checkpoint_save(ck, path), GJ_OK);
    gj_checkpoint_destroy(ck);
    gj_grains_destroy(g);
    gj_impact *imp = small();
    assert_int_equal(gj_checkpoint_create(&ck), GJ_OK);
    assert_int_equal(gj_checkpoint_add_impact(ck, imp, NULL), GJ_OK);
    fails_with(gj_checkpoint_load(ck, path), GJ_ERR_STATE, gj_checkpoint_errmsg(ck), "grains");
    double v;
    assert_int_equal(gj_impact_get(imp, "dj", &v), GJ_OK);
    assert_true(v == 10);
    /* an experiment's file into a checkpoint without one */
    snprintf(path, sizeof path, "%s/impact.gjk", tmpdir);
    assert_int_equal(gj_checkpoint_save(ck, path), GJ_OK);
    gj_checkpoint_destroy(ck);
    assert_int_equal(gj_checkpoint_create(&ck), GJ_OK);
    fails_with(gj_checkpoint_load(ck, path), GJ_ERR_STATE, gj_checkpoint_errmsg(ck),
               "holds an impact named ''");
    gj_checkpoint_destroy(ck);
    gj_impact_destroy(imp);
}

/* ---- file -------------------------------------------------------------------- */

static void atomic_file(void **state)
{
    (void)state;
    gj_file *f;
    char path[400], text[64];
    snprintf(path, sizeof path, "%s/file.txt", tmpdir);
    assert_int_equal(gj_file_create(NULL), GJ_ERR_NULL);
    gj_file_destroy(NULL);
    assert_int_equal(gj_file_open(NULL, path), GJ_ERR_NULL);
    assert_int_equal(gj_file_create(&f), GJ_OK);
    fails_with(gj_file_write(f, "x", 1), GJ_ERR_STATE, gj_file_errmsg(f), "no file is open");
    fails_with(gj_file_commit(f), GJ_ERR_STATE, gj_file_errmsg(f), "no file is open");
    assert_int_equal(gj_file_abort(f), GJ_OK);
    fails_with(gj_file_open(f, ""), GJ_ERR_INVALID, gj_file_errmsg(f), "empty");
    fails_with(gj_file_open(f, NULL), GJ_ERR_NULL, gj_file_errmsg(f), "path");
    assert_int_equal(gj_file_open(f, path), GJ_OK);
    fails_with(gj_file_open(f, path), GJ_ERR_STATE, gj_file_errmsg(f), "still open");
    fails_with(gj_file_write(f, NULL, 3), GJ_ERR_NULL, gj_file_errmsg(f), "data");
    assert_int_equal(gj_file_write(f, NULL, 0), GJ_OK);
    assert_int_equal(gj_file_write(f, "first", 5), GJ_OK);
    assert_int_equal(access(path, F_OK), -1); /* nothing under the name yet */
    assert_int_equal(gj_file_commit(f), GJ_OK);
    FILE *in = fopen(path, "r");
    assert_non_null(in);
    assert_non_null(fgets(text, sizeof text, in));
    fclose(in);
    assert_string_equal(text, "first");
    /* aborted, and destroyed while open: the old file stays */
    assert_int_equal(gj_file_open(f, path), GJ_OK);
    assert_int_equal(gj_file_write(f, "second", 6), GJ_OK);
    assert_int_equal(gj_file_abort(f), GJ_OK);
    assert_int_equal(gj_file_open(f, path), GJ_OK);
    gj_file_destroy(f);
    in = fopen(path, "r");
    assert_non_null(fgets(text, sizeof text, in));
    fclose(in);
    assert_string_equal(text, "first");
    /* a directory that does not exist */
    assert_int_equal(gj_file_create(&f), GJ_OK);
    assert_int_equal(gj_file_set(f, "fsync", 2), GJ_ERR_INVALID);
    char nodir[420];
    snprintf(nodir, sizeof nodir, "%s/none/x", tmpdir);
    fails_with(gj_file_open(f, nodir), GJ_ERR_IO, gj_file_errmsg(f), "No such file or directory");
    gj_file_destroy(f);
}

static const struct CMUnitTest api_tests[] = {
    cmocka_unit_test(null_handles), cmocka_unit_test(parameters), cmocka_unit_test(states),
    cmocka_unit_test(not_steady),   cmocka_unit_test(atomic_file),
};
static const struct CMUnitTest guard_tests[] = {cmocka_unit_test(owned_handles_guarded),
                                                cmocka_unit_test(load_mismatch),
                                                cmocka_unit_test(replaced_while_running)};
static const struct CMUnitTest restart_tests[] = {
    cmocka_unit_test(same_bits_through_checkpoints)};

static int run_group(const char *name, const struct CMUnitTest *t, size_t n)
{
    return _cmocka_run_group_tests(name, t, n, make_tmpdir, remove_tmpdir);
}

int main(int argc, char **argv)
{
    const char *g = argc > 1 ? argv[1] : "";
    if (strcmp(g, "api") == 0) return run_group("api", api_tests, sizeof api_tests / sizeof api_tests[0]);
    if (strcmp(g, "guard") == 0)
        return run_group("guard", guard_tests, sizeof guard_tests / sizeof guard_tests[0]);
    if (strcmp(g, "restart") == 0)
        return run_group("restart", restart_tests, sizeof restart_tests / sizeof restart_tests[0]);
    fprintf(stderr, "usage: %s api|guard|restart\n", argv[0]);
    return 2;
}

/* libFuzzer target: the experiment's checkpoint section (granjet/impact.h;
 * tools/fuzz.sh builds and runs it).
 *
 * Input: one mode byte, then the bytes of a file (the seeds in
 * tests/fuzz/corpus/impact: a small experiment before it starts, while it
 * settles and while it measures). Mode bit 0 set: the header's payload
 * length and the trailing CRC-64 are made consistent before loading, so
 * that mutations reach the experiment's own validation: a crafted file
 * with a valid checksum. Each input loads into a new experiment. A load
 * may fail in any documented way, but:
 * - a failure must be GJ_ERR_PARSE, GJ_ERR_STATE or GJ_ERR_NOMEM, leave the
 *   experiment as it was, and say something;
 * - a success must give a state that saves to bytes that load again and
 *   save to the same bytes, results that can be read and written, and an
 *   experiment that runs on (a few steps, when it is small enough for the
 *   fuzzer to stay fast).
 * Anything else aborts, which libFuzzer reports as a crash. */
#include "fuzz_load.h"
#include "granjet/impact.h"

static void exercise(gj_impact *imp)
{
    static const char *const names[] = {"steps", "time", "grains_frozen", "psi0_deg_mean",
                                        "steady_time", "corr_decay_length", "bhist_p_value",
                                        "deadzone_height", "paper_psi0_deg"};
    double v;
    for (size_t k = 0; k < sizeof names / sizeof names[0]; k++) {
        gj_status st = gj_impact_result(imp, names[k], &v);
        FUZZ_CHECK(st == GJ_OK || st == GJ_ERR_STATE || st == GJ_ERR_NUMERIC, "result %s: %d",
                   names[k], st);
    }
    size_t n;
    FUZZ_CHECK(gj_impact_results_json(imp, NULL, 0, &n) == GJ_OK, "results_json: %s",
               gj_impact_errmsg(imp));
    double dj, grains = 0;
    gj_impact_get(imp, "dj", &dj);
    gj_impact_result(imp, "grains_in_domain", &grains);
    if (dj <= 12 && grains <= 3000) {
        /* An experiment saved before its start holds parameters only, which
         * need not go together until it starts (as a user's need not):
         * GJ_ERR_INVALID is its start's answer then, and only then. */
        double started = 1;
        int done;
        gj_impact_result(imp, "started", &started);
        gj_status st = gj_impact_advance(imp, 3, &done);
        FUZZ_CHECK(st == GJ_OK || st == GJ_ERR_STATE || st == GJ_ERR_NUMERIC || st == GJ_ERR_NOMEM ||
                       (st == GJ_ERR_INVALID && started == 0),
                   "advance returned %d: %s", st, gj_impact_errmsg(imp));
    }
}

int LLVMFuzzerTestOneInput(const unsigned char *data, size_t size);

int LLVMFuzzerTestOneInput(const unsigned char *data, size_t size)
{
    unsigned char *file = fuzz_file(data, &size);
    if (file == NULL) return 0;
    gj_impact *imp = NULL;
    gj_checkpoint *ck = NULL;
    FUZZ_CHECK(gj_impact_create(&imp) == GJ_OK && gj_checkpoint_create(&ck) == GJ_OK &&
                   gj_checkpoint_add_impact(ck, imp, NULL) == GJ_OK,
               "set-up");
    if (fuzz_load(ck, file, size)) exercise(imp);
    gj_checkpoint_destroy(ck);
    gj_impact_destroy(imp);
    free(file);
    return 0;
}

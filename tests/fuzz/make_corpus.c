/* Writes the fuzzers' seed corpus (tests/fuzz/corpus), or checks it.
 *
 *   fuzz_make_corpus write DIR    DIR/checkpoint/NAME.bin, DIR/impact/NAME.bin and
 *                                 DIR/params/NAME.txt
 *   fuzz_make_corpus check DIR    every checkpoint seed loads into the
 *                                 fuzzer's handles (meson test fuzz-seeds)
 *
 * Checkpoint seeds: the tiny scene of tests/support/ckpt_scene.h right after its
 * start, after 12 steps and after 45 (a cone window closed), each behind
 * the fuzzer's mode byte (1: fix the checksum up, 0: as is); experiment
 * seeds: D_j = 8 before it starts, after 300 steps and 40 steps into its
 * measurement (mode 1). Parameter
 * seeds: for each handle type, every parameter with its default as text,
 * and the odd spellings the parser must handle. The seeds change with the
 * engine's bits; regenerate them with a normal build after such a change
 * (the check says when a seed no longer loads). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "io/checkpoint_internal.h"
#include "ckpt_scene.h"
#include "granjet/impact.h"

static int fail(const char *what)
{
    fprintf(stderr, "fuzz_make_corpus: %s\n", what);
    return 1;
}

static int write_bytes(const char *path, const void *data, size_t n)
{
    FILE *f = fopen(path, "wb");
    if (f == NULL) return fail(path);
    int bad = fwrite(data, 1, n, f) != n;
    bad |= fclose(f) != 0;
    return bad ? fail(path) : 0;
}

/* DIR/SUB/NAME: the fuzzer's mode byte, then the checkpoint w (freed). */
static int write_seed(const char *dir, const char *sub, const char *name, unsigned char mode,
                      gj_ckw *w)
{
    unsigned char *b = malloc(w->len + 1);
    int rc = b == NULL ? fail("out of memory") : 0;
    if (b != NULL) {
        b[0] = mode;
        memcpy(b + 1, w->buf, w->len);
        char path[4096];
        snprintf(path, sizeof path, "%s/%s/%s", dir, sub, name);
        rc = write_bytes(path, b, w->len + 1);
        free(b);
    }
    gj_ckw_free(w);
    return rc;
}

static int checkpoint_seed(const char *dir, const char *name, uint64_t steps, unsigned char mode)
{
    scene sc;
    gj_checkpoint *ck = NULL;
    gj_status st = scene_create(&sc, SCENE_TINY, 1);
    if (st == GJ_OK) st = scene_start(&sc);
    if (st == GJ_OK) st = scene_run(&sc, steps);
    if (st == GJ_OK) st = gj_checkpoint_create(&ck);
    if (st == GJ_OK) st = scene_register(ck, &sc);
    if (st == GJ_OK) st = scene_put_step(ck, &sc);
    gj_ckw w;
    if (st == GJ_OK) st = gj_checkpoint_build(ck, &w);
    gj_checkpoint_destroy(ck);
    scene_free(&sc);
    if (st != GJ_OK) return fail("building a checkpoint seed");
    return write_seed(dir, "checkpoint", name, mode, &w);
}

/* A small experiment (D_j = 8 grain diameters) checkpointed: not started
 * (steps < 0), after `steps` steps, or (measuring) that many steps into its
 * measurement. */
static int impact_seed(const char *dir, const char *name, long steps, int measuring)
{
    gj_impact *imp = NULL;
    gj_checkpoint *ck = NULL;
    gj_status st = gj_impact_create(&imp);
    if (st == GJ_OK) st = gj_impact_set(imp, "dj", 8);
    int done = 0;
    double steady = 0;
    if (st == GJ_OK && measuring)
        while (st == GJ_OK && !done && !steady) {
            st = gj_impact_advance(imp, 1, &done);
            if (st == GJ_OK) st = gj_impact_result(imp, "steady_reached", &steady);
        }
    if (st == GJ_OK && steps >= 0) st = gj_impact_advance(imp, (uint64_t)steps, &done);
    if (st == GJ_OK) st = gj_checkpoint_create(&ck);
    if (st == GJ_OK) st = gj_checkpoint_add_impact(ck, imp, NULL);
    gj_ckw w;
    if (st == GJ_OK) st = gj_checkpoint_build(ck, &w);
    gj_checkpoint_destroy(ck);
    gj_impact_destroy(imp);
    if (st != GJ_OK || done) return fail("building an experiment seed");
    return write_seed(dir, "impact", name, 1, &w);
}

/* The parameter names and default texts of one handle type, as pairs. */
#define PARAM_SEED(T, index, started)                                                         \
    static int seed_##T(const char *dir)                                                       \
    {                                                                                          \
        gj_##T *h = NULL;                                                                      \
        if (gj_##T##_create(&h) != GJ_OK) return fail("create " #T);                           \
        static unsigned char buf[8192];                                                        \
        size_t n = 0, count = 0;                                                               \
        buf[n++] = (unsigned char)((index) + 14 * (started));                                  \
        buf[n++] = 7; /* text buffers of 7 bytes: some fit, some do not */                     \
        gj_##T##_param_count(h, &count);                                                       \
        for (size_t i = 0; i < count; i++) {                                                   \
            const char *name;                                                                  \
            char text[64];                                                                     \
            if (gj_##T##_param_name(h, i, &name) != GJ_OK) break;                              \
            if (gj_##T##_get_text(h, name, text, sizeof text) != GJ_OK) break;                 \
            n += (size_t)snprintf((char *)buf + n, sizeof buf - n, "%s", name) + 1;            \
            n += (size_t)snprintf((char *)buf + n, sizeof buf - n, "%s", text) + 1;            \
        }                                                                                      \
        gj_##T##_destroy(h);                                                                   \
        char path[4096];                                                                       \
        snprintf(path, sizeof path, "%s/params/%s%s.txt", dir, #T, (started) ? "-started" : ""); \
        return write_bytes(path, buf, n);                                                      \
    }

PARAM_SEED(grains, 0, 0)
PARAM_SEED(target, 1, 0)
PARAM_SEED(boundary, 2, 0)
PARAM_SEED(stepper, 3, 0)
PARAM_SEED(jet, 4, 0)
PARAM_SEED(cone, 5, 0)
PARAM_SEED(field, 6, 0)
PARAM_SEED(corr, 7, 0)
PARAM_SEED(bhist, 8, 0)
PARAM_SEED(pb, 9, 0)
PARAM_SEED(dissipation, 10, 0)
PARAM_SEED(euler, 11, 0)
PARAM_SEED(fit, 12, 0)
PARAM_SEED(checkpoint, 13, 0)

/* The started jet and field, and the spellings of numbers the parser sees. */
static int odd_seeds(const char *dir)
{
    static const unsigned char jet[] = "\x12\x05width\0" "20\0seed\0" "1\0phi\0" "0.5\0";
    static const unsigned char field[] = "\x14\x09nx\0" "50\0x_min\0" "-1e2\0decay_model\0"
                                         "saturating\0";
    static const unsigned char odd[] = "\x03\x10" "dt\0" "inf\0dt\0" "-0\0mu\0" "0x1p-1074\0"
                                       "eps\0" " 0.5 \0sweeps\0" "1e999\0beta0\0" "nan\0tolerance\0"
                                       "4.9e-324\0passes\0" "20.0000000000000001\0";
    char path[4096];
    int rc = 0;
    snprintf(path, sizeof path, "%s/params/jet-started.txt", dir);
    rc |= write_bytes(path, jet, sizeof jet - 1);
    snprintf(path, sizeof path, "%s/params/field-started.txt", dir);
    rc |= write_bytes(path, field, sizeof field - 1);
    snprintf(path, sizeof path, "%s/params/stepper-numbers.txt", dir);
    rc |= write_bytes(path, odd, sizeof odd - 1);
    return rc;
}

static int write_corpus(const char *dir)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/checkpoint", dir);
    mkdir(dir, 0755);
    mkdir(path, 0755);
    snprintf(path, sizeof path, "%s/params", dir);
    mkdir(path, 0755);
    snprintf(path, sizeof path, "%s/impact", dir);
    mkdir(path, 0755);
    int rc = checkpoint_seed(dir, "tiny-start.bin", 0, 1);
    rc |= impact_seed(dir, "new.bin", -1, 0) | impact_seed(dir, "settling.bin", 300, 0);
    rc |= impact_seed(dir, "measuring.bin", 40, 1);
    rc |= checkpoint_seed(dir, "tiny-12.bin", 12, 1);
    rc |= checkpoint_seed(dir, "tiny-45.bin", 45, 0);
    rc |= seed_grains(dir) | seed_target(dir) | seed_boundary(dir) | seed_stepper(dir);
    rc |= seed_jet(dir) | seed_cone(dir) | seed_field(dir) | seed_corr(dir) | seed_bhist(dir);
    rc |= seed_pb(dir) | seed_dissipation(dir) | seed_euler(dir) | seed_fit(dir);
    rc |= seed_checkpoint(dir) | odd_seeds(dir);
    return rc;
}

/* Loaders of one seed: 0, or -1 with the reason on stderr. */
static int load_scene_seed(const unsigned char *data, size_t n, const char *path)
{
    scene sc;
    gj_checkpoint *ck = NULL;
    gj_status st = scene_create(&sc, SCENE_TINY, 0);
    if (st == GJ_OK) st = gj_checkpoint_create(&ck);
    if (st == GJ_OK) st = scene_register(ck, &sc);
    if (st == GJ_OK) st = gj_checkpoint_load_buffer(ck, data, n, path);
    if (st != GJ_OK) fprintf(stderr, "%s: %s\n", path, ck ? gj_checkpoint_errmsg(ck) : "no handle");
    gj_checkpoint_destroy(ck);
    scene_free(&sc);
    return st == GJ_OK ? 0 : -1;
}

static int load_impact_seed(const unsigned char *data, size_t n, const char *path)
{
    gj_impact *imp = NULL;
    gj_checkpoint *ck = NULL;
    gj_status st = gj_impact_create(&imp);
    if (st == GJ_OK) st = gj_checkpoint_create(&ck);
    if (st == GJ_OK) st = gj_checkpoint_add_impact(ck, imp, NULL);
    if (st == GJ_OK) st = gj_checkpoint_load_buffer(ck, data, n, path);
    if (st != GJ_OK) fprintf(stderr, "%s: %s\n", path, ck ? gj_checkpoint_errmsg(ck) : "no handle");
    gj_checkpoint_destroy(ck);
    gj_impact_destroy(imp);
    return st == GJ_OK ? 0 : -1;
}

/* Each seed DIR/SUB/NAME (behind its mode byte) must load. */
static int check_seeds(const char *dir, const char *sub, const char *const *names, size_t count,
                       int (*load)(const unsigned char *, size_t, const char *))
{
    int rc = 0;
    for (size_t k = 0; k < count; k++) {
        char path[4096];
        snprintf(path, sizeof path, "%s/%s/%s", dir, sub, names[k]);
        FILE *f = fopen(path, "rb");
        if (f == NULL) {
            rc |= fail(path);
            continue;
        }
        static unsigned char buf[1 << 21];
        size_t n = fread(buf, 1, sizeof buf, f);
        fclose(f);
        if (n <= 1 || load(buf + 1, n - 1, path) != 0)
            rc = 1;
        else
            printf("%s: %zu bytes, loads\n", path, n);
    }
    return rc;
}

/* Each checkpoint seed must load into blank handles of the tiny scene, each
 * experiment seed into a new experiment. */
static int check_corpus(const char *dir)
{
    static const char *const tiny[] = {"tiny-start.bin", "tiny-12.bin", "tiny-45.bin"};
    static const char *const impact[] = {"new.bin", "settling.bin", "measuring.bin"};
    return check_seeds(dir, "checkpoint", tiny, 3, load_scene_seed) |
           check_seeds(dir, "impact", impact, 3, load_impact_seed);
}

int main(int argc, char **argv)
{
    if (argc == 3 && strcmp(argv[1], "write") == 0) return write_corpus(argv[2]);
    if (argc == 3 && strcmp(argv[1], "check") == 0) return check_corpus(argv[2]);
    fprintf(stderr, "usage: %s write|check DIR\n", argv[0]);
    return 2;
}

/* Checkpoint and restart (doc/reliability.md, section 2).
 *
 * restart: run(2N) and run(N) + save + load into fresh, unconfigured
 *          handles + run(N) give the same bits, for a stick and a slip jet
 *          with friction and a periodic gas, every grains array, id and
 *          flag and every analysis result compared with memcmp, and the
 *          two final checkpoints byte-identical.
 * format:  the CRC, the header's bytes, registration rules, user bytes,
 *          saving twice gives the same bytes, a failed load changes
 *          nothing, the set of handles must match.
 * atomic:  a save that fails (directory missing or unwritable, the disc
 *          "full" halfway, the rename refused) names the path, leaves the
 *          previous file byte-identical and no temporary file behind.
 * corrupt: every prefix of a small checkpoint, every byte flipped (with
 *          and without the checksum fixed), hostile counts and values:
 *          each rejected with a message, or (a flip the invariants allow)
 *          loaded into a state the library can step; never a crash (the
 *          suite runs under ASan + UBSan in CI).
 *
 * Links the library statically for gj_checkpoint_build() and
 * gj_checkpoint_load_buffer() (checkpoint_internal.h), which the corrupt
 * group uses to try tens of thousands of files without the disc. */
#include "gj_test.h"
#include "gj_files.h"
#include <granjet/granjet.h>

#include <dirent.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "io/checkpoint_internal.h"
#include "ckpt_scene.h"
#include "engine/grains_internal.h"

/* ---- helpers ---------------------------------------------------------------- */

/* A scratch directory of this test, removed with its files at the end. */
static char tmpdir[256];

static void make_tmpdir(void)
{
    snprintf(tmpdir, sizeof tmpdir, "/tmp/gj-test-ckpt-XXXXXX");
    assert_non_null(mkdtemp(tmpdir));
}

static void remove_tree(const char *dir)
{
    DIR *d = opendir(dir);
    if (d == NULL) return;
    struct dirent *e;
    char p[512];
    while ((e = readdir(d)) != NULL) {
        if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0) continue;
        snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
        struct stat sb;
        if (lstat(p, &sb) == 0 && S_ISDIR(sb.st_mode)) {
            chmod(p, 0755);
            remove_tree(p);
        } else {
            unlink(p);
        }
    }
    closedir(d);
    rmdir(dir);
}

static unsigned char *read_file(const char *path, size_t *size)
{
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    unsigned char *b = malloc(n > 0 ? (size_t)n : 1);
    assert_non_null(b);
    assert_int_equal(fread(b, 1, (size_t)n, f), (size_t)n);
    fclose(f);
    *size = (size_t)n;
    return b;
}

static void write_file(const char *path, const unsigned char *b, size_t n)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(b, 1, n, f), n);
    assert_int_equal(fclose(f), 0);
}

/* The checkpoint bytes of a scene's handles (and its step counter). */
static unsigned char *scene_bytes(scene *sc, size_t *size)
{
    gj_checkpoint *ck;
    assert_int_equal(gj_checkpoint_create(&ck), GJ_OK);
    assert_int_equal(scene_register(ck, sc), GJ_OK);
    assert_int_equal(scene_put_step(ck, sc), GJ_OK);
    gj_ckw w;
    assert_int_equal(gj_checkpoint_build(ck, &w), GJ_OK);
    gj_checkpoint_destroy(ck);
    *size = w.len;
    return w.buf; /* the caller frees */
}

static void assert_same_bytes(const unsigned char *a, size_t na, const unsigned char *b, size_t nb)
{
    assert_int_equal(na, nb);
    for (size_t i = 0; i < na; i++)
        if (a[i] != b[i]) {
            print_error("the bytes differ first at offset %zu of %zu\n", i, na);
            fail();
        }
}

/* An independent CRC-64/XZ (bitwise), to check the library's table-driven
 * one, which then fixes up the files the corrupt group edits (faster). */
static uint64_t crc64_bitwise(const unsigned char *p, size_t n)
{
    uint64_t crc = ~UINT64_C(0);
    for (size_t i = 0; i < n; i++) {
        crc ^= p[i];
        for (int k = 0; k < 8; k++)
            crc = (crc & 1u) ? (crc >> 1) ^ UINT64_C(0xC96C5795D7870F42) : crc >> 1;
    }
    return ~crc;
}

/* Makes a file of n bytes (header + sections + trailer) consistent again:
 * payload length and CRC. */
static uint64_t crc64(const unsigned char *p, size_t n)
{
    gj_crc64 c;
    gj_crc64_init(&c);
    gj_crc64_update(&c, p, n);
    return gj_crc64_final(&c);
}

static void fix_up(unsigned char *b, size_t n)
{
    gj_put_u64(b + 16, n - 48);
    gj_put_u64(b + n - 8, crc64(b, n - 8));
}

/* Offset of the body of the first section with this tag (and its size). */
static size_t find_section(const unsigned char *b, size_t n, uint32_t tag, size_t *size)
{
    size_t pos = 40;
    while (pos + 24 <= n - 8) {
        uint32_t t = gj_get_u32(b + pos), nlen = gj_get_u32(b + pos + 8);
        uint64_t blen = gj_get_u64(b + pos + 16);
        size_t body = pos + 24 + nlen;
        if (t == tag) {
            if (size) *size = (size_t)blen;
            return body;
        }
        pos = body + (size_t)blen;
    }
    fail_msg("no section of tag %u", (unsigned)tag);
    return 0;
}

/* Offset just past a parameter block at pos. */
static size_t skip_params(const unsigned char *b, size_t pos)
{
    uint32_t n = gj_get_u32(b + pos);
    pos += 4;
    for (uint32_t k = 0; k < n; k++) pos += 4 + gj_get_u32(b + pos) + 8;
    return pos;
}

static void put_double(unsigned char *p, double v)
{
    uint64_t u;
    memcpy(&u, &v, 8);
    gj_put_u64(p, u);
}

/* ---- restart: the same bits ---------------------------------------------- */

static void compare_doubles(const char *what, const double *a, const double *b, size_t n)
{
    if (n > 0 && memcmp(a, b, n * sizeof *a) != 0) {
        for (size_t i = 0; i < n; i++)
            if (memcmp(&a[i], &b[i], sizeof *a) != 0) {
                print_error("%s[%zu]: %.17g vs %.17g\n", what, i, a[i], b[i]);
                break;
            }
        fail();
    }
}

/* Every grains array, id and flag, every diagnostic and every analysis
 * result of two scenes, bit for bit. */
static void assert_same_scene(scene *a, scene *b)
{
    size_t na, nb;
    assert_int_equal(gj_grains_count(a->g, &na), GJ_OK);
    assert_int_equal(gj_grains_count(b->g, &nb), GJ_OK);
    assert_int_equal(na, nb);
    assert_true(na > 0);
    double *da = malloc(na * sizeof *da), *db = malloc(na * sizeof *db);
    uint64_t *ia = malloc(na * sizeof *ia), *ib = malloc(na * sizeof *ib);
    uint32_t *fa = malloc(na * sizeof *fa), *fb = malloc(na * sizeof *fb);
    assert_true(da && db && ia && ib && fa && fb);
    static const char *const fields[] = {"x", "y", "vx", "vy", "w", "r", "m", "I"};
    for (int f = GJ_COLUMN_X; f <= GJ_COLUMN_I; f++) {
        assert_int_equal(gj_grains_get_column(a->g, f, na, da), GJ_OK);
        assert_int_equal(gj_grains_get_column(b->g, f, na, db), GJ_OK);
        compare_doubles(fields[f], da, db, na);
    }
    assert_int_equal(gj_grains_get_ids(a->g, na, ia), GJ_OK);
    assert_int_equal(gj_grains_get_ids(b->g, na, ib), GJ_OK);
    assert_memory_equal(ia, ib, na * sizeof *ia);
    assert_int_equal(gj_grains_get_flags(a->g, na, fa), GJ_OK);
    assert_int_equal(gj_grains_get_flags(b->g, na, fb), GJ_OK);
    assert_memory_equal(fa, fb, na * sizeof *fa);
    free(ia);
    free(ib);
    free(fa);
    free(fb);
    assert_int_equal(gj_grains_check(b->g), GJ_OK);

    static const char *const sdiag[] = {"contacts", "collisions", "max_overlap", "mean_overlap",
                                        "max_overlap_end", "residual", "virial", "sweeps", "time",
                                        "dt", "dissipated", "frozen", "deleted", "deleted_total",
                                        "steps"};
    for (size_t k = 0; k < sizeof sdiag / sizeof sdiag[0]; k++) {
        double u, v;
        assert_int_equal(gj_stepper_diagnostic(a->s, sdiag[k], &u), GJ_OK);
        assert_int_equal(gj_stepper_diagnostic(b->s, sdiag[k], &v), GJ_OK);
        compare_doubles(sdiag[k], &u, &v, 1);
    }
    if (a->j != NULL) {
        static const char *const jdiag[] = {"time", "front_y", "injected", "pending", "made",
                                            "blocks", "made_to", "max_overlap", "rounds"};
        for (size_t k = 0; k < sizeof jdiag / sizeof jdiag[0]; k++) {
            double u, v;
            assert_int_equal(gj_jet_diagnostic(a->j, jdiag[k], &u), GJ_OK);
            assert_int_equal(gj_jet_diagnostic(b->j, jdiag[k], &v), GJ_OK);
            compare_doubles(jdiag[k], &u, &v, 1);
        }
        size_t wa, wb, oa, ob, measured = 0;
        gj_cone *ca[2] = {a->cone, a->probe}, *cb[2] = {b->cone, b->probe};
        for (int c = 0; c < 2; c++) {
            assert_int_equal(gj_cone_window_count(ca[c], &wa), GJ_OK);
            assert_int_equal(gj_cone_window_count(cb[c], &wb), GJ_OK);
            assert_int_equal(wa, wb);
            if (c == 0) measured = wa;
            for (size_t i = 0; i < wa; i++) {
                double p[2], q[2];
                assert_int_equal(gj_cone_window(ca[c], i, &p[0], &p[1]), GJ_OK);
                assert_int_equal(gj_cone_window(cb[c], i, &q[0], &q[1]), GJ_OK);
                compare_doubles("cone window", p, q, 2);
            }
            assert_int_equal(gj_cone_open_count(ca[c], &oa), GJ_OK);
            assert_int_equal(gj_cone_open_count(cb[c], &ob), GJ_OK);
            assert_int_equal(oa, ob);
        }
        if (measured == 0) fail_msg("no cone window closed: the test compares nothing there");
    }
    double nxd, nyd;
    assert_int_equal(gj_field_get(a->f, "nx", &nxd), GJ_OK);
    assert_int_equal(gj_field_get(a->f, "ny", &nyd), GJ_OK);
    const size_t cells = (size_t)(nxd * nyd);
    double *ga = malloc(cells * sizeof *ga), *gb = malloc(cells * sizeof *gb);
    assert_true(ga && gb);
    static const char *const fnames[] = {"vx", "vy", "speed_l1", "grain_speed_l1", "phi",
                                         "samples"};
    for (size_t k = 0; k < 6; k++) {
        assert_int_equal(gj_field_result(a->f, fnames[k], cells, ga), GJ_OK);
        assert_int_equal(gj_field_result(b->f, fnames[k], cells, gb), GJ_OK);
        compare_doubles(fnames[k], ga, gb, cells);
    }
    free(ga);
    free(gb);
    double binsd;
    assert_int_equal(gj_corr_get(a->c, "bins", &binsd), GJ_OK);
    const size_t bins = (size_t)binsd;
    assert_true(bins <= na);
    assert_int_equal(gj_corr_result(a->c, "count", bins, da), GJ_OK);
    assert_int_equal(gj_corr_result(b->c, "count", bins, db), GJ_OK);
    compare_doubles("corr count", da, db, bins);
    assert_int_equal(gj_corr_result(a->c, "g", bins, da), GJ_OK);
    assert_int_equal(gj_corr_result(b->c, "g", bins, db), GJ_OK);
    compare_doubles("corr g", da, db, bins);
    uint64_t ta, tb;
    assert_int_equal(gj_bhist_sample_count(a->h, &ta), GJ_OK);
    assert_int_equal(gj_bhist_sample_count(b->h, &tb), GJ_OK);
    assert_true(ta == tb && ta > 0);
    assert_int_equal(gj_bhist_get(a->h, "bins", &binsd), GJ_OK);
    assert_int_equal(gj_bhist_result(a->h, "count", (size_t)binsd, da), GJ_OK);
    assert_int_equal(gj_bhist_result(b->h, "count", (size_t)binsd, db), GJ_OK);
    compare_doubles("bhist count", da, db, (size_t)binsd);
    free(da);
    free(db);
    assert_int_equal(a->step, b->step);
}

/* run(total) against run(split) + save + load into a blank scene +
 * run(total - split). */
static void restart_matches(int kind, uint64_t split, uint64_t total)
{
    scene ref, run, resumed;
    assert_int_equal(scene_create(&ref, kind, 1), GJ_OK);
    assert_int_equal(scene_start(&ref), GJ_OK);
    assert_int_equal(scene_run(&ref, total), GJ_OK);

    assert_int_equal(scene_create(&run, kind, 1), GJ_OK);
    assert_int_equal(scene_start(&run), GJ_OK);
    assert_int_equal(scene_run(&run, split), GJ_OK);
    /* The state saved must be worth restoring: contacts remembered, grains
     * frozen or deleted, a jet with a queue. */
    double contacts, deleted;
    assert_int_equal(gj_stepper_diagnostic(run.s, "contacts", &contacts), GJ_OK);
    assert_int_equal(gj_stepper_diagnostic(run.s, "deleted_total", &deleted), GJ_OK);
    if (kind != SCENE_GAS) assert_true(contacts > 0); /* the gas may be between collisions */
    uint64_t resolved;
    assert_int_equal(gj_bhist_sample_count(run.h, &resolved), GJ_OK);
    assert_true(resolved > 0);
    char path[300];
    snprintf(path, sizeof path, "%s/run.gjk", tmpdir);
    gj_checkpoint *ck;
    assert_int_equal(gj_checkpoint_create(&ck), GJ_OK);
    assert_int_equal(scene_register(ck, &run), GJ_OK);
    assert_int_equal(scene_put_step(ck, &run), GJ_OK);
    assert_int_equal(gj_checkpoint_set(ck, "fsync", 0), GJ_OK); /* durability is not tested here */
    if (gj_checkpoint_save(ck, path) != GJ_OK) fail_msg("%s", gj_checkpoint_errmsg(ck));
    gj_checkpoint_destroy(ck);
    size_t saved_size;
    unsigned char *saved = scene_bytes(&run, &saved_size);
    scene_free(&run); /* nothing of the first process survives */

    assert_int_equal(scene_create(&resumed, kind, 0), GJ_OK);
    assert_int_equal(gj_checkpoint_create(&ck), GJ_OK);
    assert_int_equal(scene_register(ck, &resumed), GJ_OK);
    if (gj_checkpoint_load(ck, path) != GJ_OK) fail_msg("%s", gj_checkpoint_errmsg(ck));
    assert_int_equal(scene_get_step(ck, &resumed), GJ_OK);
    gj_checkpoint_destroy(ck);
    assert_int_equal(resumed.step, split);
    assert_int_equal(gj_grains_check(resumed.g), GJ_OK);
    /* What was loaded saves to the same bytes. */
    size_t again_size;
    unsigned char *again = scene_bytes(&resumed, &again_size);
    assert_same_bytes(saved, saved_size, again, again_size);
    free(again);
    free(saved);

    assert_int_equal(scene_run(&resumed, total - split), GJ_OK);
    assert_same_scene(&ref, &resumed);
    size_t na, nb;
    unsigned char *a = scene_bytes(&ref, &na), *b = scene_bytes(&resumed, &nb);
    assert_same_bytes(a, na, b, nb);
    print_message("kind %d: %llu + %llu steps: %zu-byte checkpoints identical (%g deleted at the "
                  "split)\n",
                  kind, (unsigned long long)split, (unsigned long long)(total - split), na, deleted);
    free(a);
    free(b);
    scene_free(&ref);
    scene_free(&resumed);
}

static void restart_stick_jet(void **state)
{
    (void)state;
    restart_matches(SCENE_STICK, 200, 400); /* split just after a spatial sort */
    restart_matches(SCENE_STICK, 137, 400); /* and in between */
}

static void restart_slip_jet(void **state)
{
    (void)state;
    restart_matches(SCENE_SLIP, 200, 400);
    restart_matches(SCENE_SLIP, 263, 400);
}

static void restart_periodic_gas(void **state)
{
    (void)state;
    restart_matches(SCENE_GAS, 150, 300);
    restart_matches(SCENE_GAS, 71, 300);
}

/* ---- format --------------------------------------------------------------------- */

static void crc_and_header(void **state)
{
    (void)state;
    /* The check value of CRC-64/XZ. */
    gj_crc64 c;
    gj_crc64_init(&c);
    gj_crc64_update(&c, "123456789", 9);
    assert_true(gj_crc64_final(&c) == UINT64_C(0x995DC9BBDF1939FA));
    assert_true(crc64_bitwise((const unsigned char *)"123456789", 9) ==
                UINT64_C(0x995DC9BBDF1939FA));

    /* An empty checkpoint: header, no section, trailer. */
    gj_checkpoint *ck;
    assert_int_equal(gj_checkpoint_create(&ck), GJ_OK);
    gj_ckw w;
    assert_int_equal(gj_checkpoint_build(ck, &w), GJ_OK);
    assert_int_equal(w.len, 48);
    assert_memory_equal(w.buf, "\x89GJK\r\n\x1a\n", 8);
    assert_int_equal(gj_get_u32(w.buf + 8), 1);  /* format version */
    assert_int_equal(gj_get_u32(w.buf + 12), 0); /* flags */
    assert_int_equal(gj_get_u64(w.buf + 16), 0); /* payload */
    assert_int_equal(gj_get_u64(w.buf + 24), 0); /* sections */
    assert_int_equal(gj_get_u32(w.buf + 32), (uint32_t)gj_version_number());
    assert_true(gj_get_u64(w.buf + 40) == crc64_bitwise(w.buf, 40));
    assert_int_equal(gj_checkpoint_load_buffer(ck, w.buf, w.len, "empty"), GJ_OK);
    gj_ckw_free(&w);

    /* One target: its section by hand. */
    gj_target *t;
    assert_int_equal(gj_target_create(&t), GJ_OK);
    assert_int_equal(gj_target_set(t, "cx", 2.5), GJ_OK);
    assert_int_equal(gj_checkpoint_add_target(ck, t, "plate"), GJ_OK);
    assert_int_equal(gj_checkpoint_build(ck, &w), GJ_OK);
    const unsigned char *s = w.buf + 40;
    assert_int_equal(gj_get_u32(s), 3);      /* tag: target */
    assert_int_equal(gj_get_u32(s + 4), 1);  /* section version */
    assert_int_equal(gj_get_u32(s + 8), 5);  /* name length */
    assert_int_equal(gj_get_u32(s + 12), 0); /* reserved */
    assert_memory_equal(s + 24, "plate", 5);
    const unsigned char *body = s + 29;
    assert_int_equal(gj_get_u32(body), 6); /* six parameters, in the table's order */
    assert_int_equal(gj_get_u32(body + 4), 5);
    assert_memory_equal(body + 8, "shape", 5);
    size_t p = skip_params(body, 0);
    assert_int_equal(gj_get_u64(s + 16), p); /* the body is exactly the parameters */
    assert_int_equal(w.len, 40 + 24 + 5 + p + 8);
    assert_int_equal(gj_get_u64(w.buf + 16), 24 + 5 + p);
    assert_int_equal(gj_get_u64(w.buf + 24), 1);
    /* cx = 2.5 little-endian: 0x4004000000000000. */
    const unsigned char *cx = body + 4 + 4 + 5 + 8 + 4 + 2;
    assert_memory_equal(cx, "\0\0\0\0\0\0\x04\x40", 8);
    gj_ckw_free(&w);
    gj_checkpoint_destroy(ck);
    gj_target_destroy(t);
}

static void registration(void **state)
{
    (void)state;
    gj_checkpoint *ck;
    gj_cone *a, *b;
    assert_int_equal(gj_checkpoint_create(&ck), GJ_OK);
    assert_int_equal(gj_cone_create(&a), GJ_OK);
    assert_int_equal(gj_cone_create(&b), GJ_OK);
    assert_int_equal(gj_checkpoint_add_cone(ck, a, NULL), GJ_OK);
    gj_assert_fails(gj_checkpoint_add_cone(ck, b, ""), GJ_ERR_STATE, gj_checkpoint_errmsg(ck),
                    "a cone named '' is already registered");
    gj_assert_fails(gj_checkpoint_add_cone(ck, a, "other"), GJ_ERR_STATE,
                    gj_checkpoint_errmsg(ck), "already registered as cone ''");
    assert_int_equal(gj_checkpoint_add_cone(ck, b, "probe"), GJ_OK);
    gj_assert_fails(gj_checkpoint_add_grains(ck, NULL, "g"), GJ_ERR_NULL, gj_checkpoint_errmsg(ck),
                    "grains handle must not be NULL");
    char longname[80];
    memset(longname, 'n', 64);
    longname[64] = '\0';
    gj_assert_fails(gj_checkpoint_add_cone(ck, b, longname), GJ_ERR_INVALID,
                    gj_checkpoint_errmsg(ck), "64 bytes, longer than 63");
    size_t n;
    assert_int_equal(gj_checkpoint_count(ck, &n), GJ_OK);
    assert_int_equal(n, 2);
    /* At most 64 handles. */
    gj_target *t[64];
    assert_int_equal(gj_checkpoint_clear(ck), GJ_OK);
    for (int k = 0; k < 64; k++) {
        char name[8];
        snprintf(name, sizeof name, "t%d", k);
        assert_int_equal(gj_target_create(&t[k]), GJ_OK);
        if (k < 64) assert_int_equal(gj_checkpoint_add_target(ck, t[k], name), GJ_OK);
    }
    gj_assert_fails(gj_checkpoint_add_cone(ck, a, NULL), GJ_ERR_SIZE, gj_checkpoint_errmsg(ck),
                    "at most 64");
    for (int k = 0; k < 64; k++) gj_target_destroy(t[k]);
    assert_int_equal(gj_checkpoint_clear(ck), GJ_OK);
    assert_int_equal(gj_checkpoint_count(ck, &n), GJ_OK);
    assert_int_equal(n, 0);
    /* Parameters and NULLs. */
    double v;
    assert_int_equal(gj_checkpoint_get(ck, "fsync", &v), GJ_OK);
    assert_true(v == 1.0);
    gj_assert_fails(gj_checkpoint_set(ck, "fsync", 0.5), GJ_ERR_INVALID, gj_checkpoint_errmsg(ck),
                    "integer");
    gj_assert_fails(gj_checkpoint_save(ck, NULL), GJ_ERR_NULL, gj_checkpoint_errmsg(ck), "path");
    gj_assert_fails(gj_checkpoint_save(ck, ""), GJ_ERR_INVALID, gj_checkpoint_errmsg(ck), "empty");
    gj_assert_fails(gj_checkpoint_load(ck, NULL), GJ_ERR_NULL, gj_checkpoint_errmsg(ck), "path");
    assert_int_equal(gj_checkpoint_add_grains(NULL, NULL, NULL), GJ_ERR_NULL);
    assert_int_equal(gj_checkpoint_save(NULL, "x"), GJ_ERR_NULL);
    assert_int_equal(gj_checkpoint_load(NULL, "x"), GJ_ERR_NULL);
    assert_int_equal(gj_checkpoint_create(NULL), GJ_ERR_NULL);
    assert_string_equal(gj_checkpoint_errmsg(NULL), "handle is NULL");
    gj_checkpoint_destroy(NULL);
    /* User bytes. */
    assert_int_equal(gj_checkpoint_set_user_data(ck, "abc", 3), GJ_OK);
    assert_int_equal(gj_checkpoint_user_size(ck, &n), GJ_OK);
    assert_int_equal(n, 3);
    char buf[4] = {0};
    gj_assert_fails(gj_checkpoint_user_data(ck, buf, 2), GJ_ERR_SIZE, gj_checkpoint_errmsg(ck),
                    "too small for 3");
    assert_int_equal(gj_checkpoint_user_data(ck, buf, 4), GJ_OK);
    assert_string_equal(buf, "abc");
    gj_assert_fails(gj_checkpoint_set_user_data(ck, NULL, 2), GJ_ERR_NULL,
                    gj_checkpoint_errmsg(ck), "data");
    assert_int_equal(gj_checkpoint_set_user_data(ck, NULL, 0), GJ_OK);
    assert_int_equal(gj_checkpoint_user_size(ck, &n), GJ_OK);
    assert_int_equal(n, 0);
    gj_checkpoint_destroy(ck);
    gj_cone_destroy(a);
    gj_cone_destroy(b);
}

/* A failed load (any reason) leaves every registered handle as it was,
 * and the set of handles must be the file's. */
static void load_mismatch_changes_nothing(void **state)
{
    (void)state;
    scene a, b;
    assert_int_equal(scene_create(&a, SCENE_TINY, 1), GJ_OK);
    assert_int_equal(scene_start(&a), GJ_OK);
    assert_int_equal(scene_run(&a, 45), GJ_OK); /* a cone window closed at 40 */
    size_t n;
    unsigned char *file = scene_bytes(&a, &n);
    /* b: another state, the same handles. */
    assert_int_equal(scene_create(&b, SCENE_TINY, 1), GJ_OK);
    assert_int_equal(scene_start(&b), GJ_OK);
    assert_int_equal(scene_run(&b, 12), GJ_OK);
    size_t n0;
    unsigned char *before = scene_bytes(&b, &n0);

    gj_checkpoint *ck;
    assert_int_equal(gj_checkpoint_create(&ck), GJ_OK);
    /* A cone missing from the registration. */
    assert_int_equal(gj_checkpoint_add_grains(ck, b.g, NULL), GJ_OK);
    assert_int_equal(gj_checkpoint_add_stepper(ck, b.s, NULL), GJ_OK);
    gj_assert_fails(gj_checkpoint_load_buffer(ck, file, n, "'f'"), GJ_ERR_STATE,
                    gj_checkpoint_errmsg(ck), "'f' holds a field named '', but no such handle");
    /* A name that differs. */
    assert_int_equal(gj_checkpoint_clear(ck), GJ_OK);
    assert_int_equal(scene_register(ck, &b), GJ_OK);
    gj_cone *extra;
    assert_int_equal(gj_cone_create(&extra), GJ_OK);
    assert_int_equal(gj_checkpoint_add_cone(ck, extra, "third"), GJ_OK);
    gj_assert_fails(gj_checkpoint_load_buffer(ck, file, n, "'f'"), GJ_ERR_STATE,
                    gj_checkpoint_errmsg(ck), "the registered cone 'third' is not in 'f'");
    /* A corrupted body late in the file: every section before it parsed
     * fine, and still nothing is committed. */
    assert_int_equal(gj_checkpoint_clear(ck), GJ_OK);
    assert_int_equal(scene_register(ck, &b), GJ_OK);
    assert_int_equal(scene_put_step(ck, &b), GJ_OK);
    unsigned char *bad = malloc(n);
    assert_non_null(bad);
    memcpy(bad, file, n);
    size_t cs;
    size_t cone = find_section(bad, n, 9, &cs);
    size_t psi = skip_params(bad, cone) + 8 * 3 + 8 + 8; /* first window's psi0 */
    put_double(bad + psi, 7.0);
    fix_up(bad, n);
    gj_assert_fails(gj_checkpoint_load_buffer(ck, bad, n, "'f'"), GJ_ERR_PARSE,
                    gj_checkpoint_errmsg(ck), "psi0 must be in [-pi, pi], got 7");
    size_t n1;
    unsigned char *after = scene_bytes(&b, &n1);
    assert_same_bytes(before, n0, after, n1);
    size_t us;
    assert_int_equal(gj_checkpoint_user_size(ck, &us), GJ_OK);
    assert_int_equal(us, 8); /* the user bytes too */
    free(after);
    /* And the good file loads. */
    assert_int_equal(gj_checkpoint_load_buffer(ck, file, n, "'f'"), GJ_OK);
    assert_int_equal(scene_get_step(ck, &b), GJ_OK);
    after = scene_bytes(&b, &n1);
    assert_same_bytes(file, n, after, n1);
    free(after);
    free(bad);
    free(before);
    free(file);
    gj_cone_destroy(extra);
    gj_checkpoint_destroy(ck);
    scene_free(&a);
    scene_free(&b);
}

/* Stepper sections of earlier versions: version 2 (before the correction's
 * accelerated stage) loads with the stage off, the behaviour of the library
 * that wrote it, and without the correction's diagnostics; a version-3
 * body that lacks them is refused. */
static void older_stepper_sections(void **state)
{
    (void)state;
    scene a, b;
    assert_int_equal(scene_create(&a, SCENE_GAS, 1), GJ_OK);
    assert_int_equal(gj_stepper_set(a.s, "skin", 0.0), GJ_OK); /* no list: the body ends there */
    assert_int_equal(scene_start(&a), GJ_OK);
    assert_int_equal(scene_run(&a, 5), GJ_OK);
    double passes, v;
    assert_int_equal(gj_stepper_diagnostic(a.s, "passes", &passes), GJ_OK);
    assert_true(passes >= 1.0);
    size_t n;
    unsigned char *file = scene_bytes(&a, &n);

    assert_int_equal(scene_create(&b, SCENE_GAS, 0), GJ_OK);
    gj_checkpoint *ck;
    assert_int_equal(gj_checkpoint_create(&ck), GJ_OK);
    assert_int_equal(scene_register(ck, &b), GJ_OK);
    assert_int_equal(gj_checkpoint_load_buffer(ck, file, n, "'v3'"), GJ_OK);
    assert_int_equal(gj_stepper_diagnostic(b.s, "passes", &v), GJ_OK);
    assert_true(v == passes);
    assert_int_equal(gj_stepper_get(b.s, "accelerate_after", &v), GJ_OK);
    assert_true(v == 10.0);

    /* Version 2: the same body without the four counts after list_built. */
    size_t size, body = find_section(file, n, 2, &size);
    const size_t head = body - 24; /* the stepper's name is empty */
    assert_int_equal(gj_get_u32(file + head + 4), 3);
    assert_true(gj_get_u64(file + body + size - 8) == 0); /* no pair list kept */
    unsigned char *old = malloc(n - 32);
    assert_non_null(old);
    memcpy(old, file, body + size - 40);
    memcpy(old + body + size - 40, file + body + size - 8, n - (body + size - 8));
    gj_put_u64(old + head + 16, size - 32);
    gj_put_u32(old + head + 4, 3);
    fix_up(old, n - 32);
    gj_assert_fails(gj_checkpoint_load_buffer(ck, old, n - 32, "'cut'"), GJ_ERR_PARSE,
                    gj_checkpoint_errmsg(ck), "stepper");
    gj_put_u32(old + head + 4, 2);
    fix_up(old, n - 32);
    assert_int_equal(gj_checkpoint_load_buffer(ck, old, n - 32, "'v2'"), GJ_OK);
    assert_int_equal(gj_stepper_get(b.s, "accelerate_after", &v), GJ_OK);
    assert_true(v == 0.0);
    assert_int_equal(gj_stepper_diagnostic(b.s, "passes", &v), GJ_OK);
    assert_true(v == 0.0);
    assert_int_equal(gj_stepper_diagnostic(b.s, "accelerated_rows", &v), GJ_OK);
    assert_true(v == 0.0);
    free(old);
    free(file);
    gj_checkpoint_destroy(ck);
    scene_free(&a);
    scene_free(&b);
}

/* Attachments stay the caller's; parameters arrive with the load. */
static void attachments_and_parameters(void **state)
{
    (void)state;
    gj_stepper *s, *fresh;
    gj_target *t;
    gj_boundary *b;
    gj_checkpoint *ck;
    assert_int_equal(gj_stepper_create(&s), GJ_OK);
    assert_int_equal(gj_stepper_create(&fresh), GJ_OK);
    assert_int_equal(gj_target_create(&t), GJ_OK);
    assert_int_equal(gj_boundary_create(&b), GJ_OK);
    assert_int_equal(gj_stepper_set(s, "mu", INFINITY), GJ_OK);
    assert_int_equal(gj_stepper_set(s, "beta0", -0.25), GJ_OK);
    assert_int_equal(gj_stepper_attach(fresh, t, b), GJ_OK);
    assert_int_equal(gj_checkpoint_create(&ck), GJ_OK);
    assert_int_equal(gj_checkpoint_add_stepper(ck, s, NULL), GJ_OK);
    char path[300];
    snprintf(path, sizeof path, "%s/params.gjk", tmpdir);
    assert_int_equal(gj_checkpoint_save(ck, path), GJ_OK);
    assert_int_equal(gj_checkpoint_clear(ck), GJ_OK);
    assert_int_equal(gj_checkpoint_add_stepper(ck, fresh, NULL), GJ_OK);
    assert_int_equal(gj_checkpoint_load(ck, path), GJ_OK);
    double v;
    assert_int_equal(gj_stepper_get(fresh, "mu", &v), GJ_OK);
    assert_true(isinf(v));
    assert_int_equal(gj_stepper_get(fresh, "beta0", &v), GJ_OK);
    assert_true(v == -0.25);
    /* Still attached: stepping a grain into the target freezes it (stick). */
    gj_grains *g;
    assert_int_equal(gj_grains_create(&g), GJ_OK);
    double x = 0, y = 52, vy = -1, r = 1;
    assert_int_equal(gj_grains_add(g, 1, &x, &y, NULL, &vy, NULL, &r, NULL), GJ_OK);
    assert_int_equal(gj_stepper_advance(fresh, g, 200), GJ_OK);
    uint32_t flags;
    assert_int_equal(gj_grains_get_flags(g, 1, &flags), GJ_OK);
    assert_true(flags & GJ_GRAIN_FROZEN);
    /* A missing file and a file that is not a checkpoint. */
    char missing[320];
    snprintf(missing, sizeof missing, "%s/none.gjk", tmpdir);
    gj_assert_fails(gj_checkpoint_load(ck, missing), GJ_ERR_IO, gj_checkpoint_errmsg(ck),
                    "No such file");
    assert_non_null(strstr(gj_checkpoint_errmsg(ck), missing));
    gj_assert_fails(gj_checkpoint_load(ck, tmpdir), GJ_ERR_IO, gj_checkpoint_errmsg(ck),
                    "not a regular file");
    write_file(missing, (const unsigned char *)"hello, world\n", 13);
    gj_assert_fails(gj_checkpoint_load(ck, missing), GJ_ERR_PARSE, gj_checkpoint_errmsg(ck),
                    "is not a libgranjet checkpoint");
    unlink(missing);
    gj_grains_destroy(g);
    gj_checkpoint_destroy(ck);
    gj_stepper_destroy(s);
    gj_stepper_destroy(fresh);
    gj_target_destroy(t);
    gj_boundary_destroy(b);
}

/* ---- atomic ------------------------------------------------------------------- */

/* A scene's checkpoint at `path` (with fsync on: the real path). */
static gj_checkpoint *tiny_checkpoint(scene *sc, uint64_t steps)
{
    assert_int_equal(scene_create(sc, SCENE_TINY, 1), GJ_OK);
    assert_int_equal(scene_start(sc), GJ_OK);
    assert_int_equal(scene_run(sc, steps), GJ_OK);
    gj_checkpoint *ck;
    assert_int_equal(gj_checkpoint_create(&ck), GJ_OK);
    assert_int_equal(scene_register(ck, sc), GJ_OK);
    return ck;
}

static void failed_saves_keep_the_old_file(void **state)
{
    (void)state;
    scene sc;
    gj_checkpoint *ck = tiny_checkpoint(&sc, 20);
    char dir[300], path[320];
    snprintf(dir, sizeof dir, "%s/atomic", tmpdir);
    assert_int_equal(mkdir(dir, 0755), 0);
    snprintf(path, sizeof path, "%s/ck.gjk", dir);
    assert_int_equal(gj_checkpoint_save(ck, path), GJ_OK);
    size_t n0;
    unsigned char *old = read_file(path, &n0);
    assert_int_equal(scene_run(&sc, 5), GJ_OK); /* a newer state to save */

    /* 1. The directory does not exist. */
    char nodir[340];
    snprintf(nodir, sizeof nodir, "%s/missing/ck.gjk", dir);
    gj_assert_fails(gj_checkpoint_save(ck, nodir), GJ_ERR_IO, gj_checkpoint_errmsg(ck),
                    "creating a temporary file beside it");
    assert_non_null(strstr(gj_checkpoint_errmsg(ck), nodir));
    assert_non_null(strstr(gj_checkpoint_errmsg(ck), "No such file or directory"));

    /* 2. The disc is "full" halfway through the write: the file size limit
     * makes write() fail with EFBIG (SIGXFSZ ignored, as a process that
     * handles it would). */
    struct rlimit old_limit, small = {1024, 1024};
    void (*old_handler)(int) = signal(SIGXFSZ, SIG_IGN);
    assert_int_equal(getrlimit(RLIMIT_FSIZE, &old_limit), 0);
    small.rlim_max = old_limit.rlim_max;
    assert_int_equal(setrlimit(RLIMIT_FSIZE, &small), 0);
    gj_status st = gj_checkpoint_save(ck, path);
    assert_int_equal(setrlimit(RLIMIT_FSIZE, &old_limit), 0);
    signal(SIGXFSZ, old_handler);
    gj_assert_fails(st, GJ_ERR_IO, gj_checkpoint_errmsg(ck), "cannot write");
    assert_non_null(strstr(gj_checkpoint_errmsg(ck), path));
    assert_non_null(strstr(gj_checkpoint_errmsg(ck), "File too large"));
    size_t n1;
    unsigned char *now = read_file(path, &n1);
    assert_same_bytes(old, n0, now, n1);
    free(now);
    assert_int_equal(count_files(dir), 1); /* no temporary file left */

    /* 3. The rename is refused: a directory stands at the path. */
    char isdir[340];
    snprintf(isdir, sizeof isdir, "%s/sub", dir);
    assert_int_equal(mkdir(isdir, 0755), 0);
    char inner[360];
    snprintf(inner, sizeof inner, "%s/keep", isdir);
    write_file(inner, (const unsigned char *)"x", 1);
    gj_assert_fails(gj_checkpoint_save(ck, isdir), GJ_ERR_IO, gj_checkpoint_errmsg(ck),
                    "renaming the complete temporary file into place");
    assert_non_null(strstr(gj_checkpoint_errmsg(ck), isdir));
    assert_int_equal(count_files(dir), 2); /* ck.gjk and sub: the temporary is gone */

    /* 4. The directory is not writable, for a process that is not root
     * (root writes anywhere: the save runs in a child that gives up root). */
    assert_int_equal(chmod(dir, 0555), 0);
    assert_int_equal(chmod(tmpdir, 0755), 0); /* the child may enter */
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        if (geteuid() == 0 && (setgid(65534) != 0 || setuid(65534) != 0)) _exit(3);
        st = gj_checkpoint_save(ck, path);
        const char *m = gj_checkpoint_errmsg(ck);
        int ok = st == GJ_ERR_IO && strstr(m, path) != NULL && strstr(m, "Permission denied");
        if (!ok) fprintf(stderr, "child: status %d, message '%s'\n", st, m);
        _exit(ok ? 0 : 1);
    }
    int status;
    assert_int_equal(waitpid(pid, &status, 0), pid);
    assert_int_equal(chmod(dir, 0755), 0);
    assert_true(WIFEXITED(status));
    assert_int_equal(WEXITSTATUS(status), 0);
    now = read_file(path, &n1);
    assert_same_bytes(old, n0, now, n1);
    free(now);
    assert_int_equal(count_files(dir), 2);

    /* And with room again the new state replaces the old. */
    assert_int_equal(gj_checkpoint_save(ck, path), GJ_OK);
    now = read_file(path, &n1);
    assert_true(n1 != n0 || memcmp(now, old, n0) != 0);
    free(now);
    assert_int_equal(count_files(dir), 2);
    free(old);
    gj_checkpoint_destroy(ck);
    scene_free(&sc);
}

/* ---- corrupt ------------------------------------------------------------------ */

/* A blank tiny scene registered in ck, for loading into. */
typedef struct {
    scene sc;
    gj_checkpoint *ck;
    unsigned char *before;
    size_t before_size;
} target_scene;

static void target_open(target_scene *ts)
{
    assert_int_equal(scene_create(&ts->sc, SCENE_TINY, 1), GJ_OK);
    assert_int_equal(scene_start(&ts->sc), GJ_OK);
    assert_int_equal(scene_run(&ts->sc, 3), GJ_OK);
    assert_int_equal(gj_checkpoint_create(&ts->ck), GJ_OK);
    assert_int_equal(scene_register(ts->ck, &ts->sc), GJ_OK);
    ts->before = scene_bytes(&ts->sc, &ts->before_size);
}

static void target_close(target_scene *ts)
{
    free(ts->before);
    gj_checkpoint_destroy(ts->ck);
    scene_free(&ts->sc);
}

/* A failed load must leave the scene exactly as it was. */
static void target_unchanged(target_scene *ts)
{
    size_t n;
    unsigned char *now = scene_bytes(&ts->sc, &n);
    /* The user bytes are not part of the scene's handles: compare without
     * them by rebuilding with the same counter. */
    assert_same_bytes(ts->before, ts->before_size, now, n);
    free(now);
}

/* After a successful load of a mutated file: the state is usable. */
static void target_exercise(target_scene *ts)
{
    assert_int_equal(gj_grains_check(ts->sc.g), GJ_OK);
    size_t n;
    assert_int_equal(gj_grains_count(ts->sc.g, &n), GJ_OK);
    /* A step may legitimately fail (a mutated parameter the stepper refuses,
     * say); it must not crash. */
    (void)gj_stepper_advance(ts->sc.s, ts->sc.g, 1);
    double v;
    (void)gj_field_deadzone(ts->sc.f, "height", &v);
    (void)gj_corr_decay(ts->sc.c, &v, &v, &v, NULL);
    (void)gj_bhist_compare(ts->sc.h, 2.5, &v, &v, &v);
    (void)gj_cone_result(ts->sc.cone, &v, &v, &v, &v);
    assert_int_equal(gj_grains_check(ts->sc.g), GJ_OK);
    /* Back to the reference state for the next try. */
    assert_int_equal(gj_checkpoint_load_buffer(ts->ck, ts->before, ts->before_size, "ref"), GJ_OK);
}

static void every_prefix_and_flip(void **state)
{
    (void)state;
    scene src;
    assert_int_equal(scene_create(&src, SCENE_TINY, 1), GJ_OK);
    assert_int_equal(scene_start(&src), GJ_OK);
    assert_int_equal(scene_run(&src, 60), GJ_OK);
    size_t n;
    unsigned char *file = scene_bytes(&src, &n);
    scene_free(&src);
    target_scene ts;
    target_open(&ts);
    /* The user bytes travel too: keep the target's counter equal to the
     * file's so that the reference reload restores it. */
    unsigned char *buf = malloc(n);
    assert_non_null(buf);

    /* Every prefix as it is (a file cut short by a crash). */
    size_t rejected = 0;
    for (size_t len = 0; len < n; len++) {
        gj_status st = gj_checkpoint_load_buffer(ts.ck, file, len, "'cut'");
        assert_int_equal(st, GJ_ERR_PARSE);
        rejected++;
    }
    target_unchanged(&ts);
    /* Every prefix with its header and checksum made consistent: the
     * sections themselves are cut at every byte. */
    for (size_t len = 48; len < n; len++) {
        memcpy(buf, file, len - 8);
        fix_up(buf, len);
        /* The header still counts every section, so a cut even between two
         * sections is refused. */
        gj_status st = gj_checkpoint_load_buffer(ts.ck, buf, len, "'cut'");
        if (st != GJ_ERR_PARSE)
            fail_msg("prefix %zu: status %d: %s", len, st, gj_checkpoint_errmsg(ts.ck));
        rejected++;
    }
    target_unchanged(&ts);
    /* Every byte flipped: the checksum catches each. */
    for (size_t i = 0; i < n; i++) {
        memcpy(buf, file, n);
        buf[i] ^= 0xFF;
        gj_status st = gj_checkpoint_load_buffer(ts.ck, buf, n, "'flip'");
        assert_int_equal(st, GJ_ERR_PARSE);
        rejected++;
    }
    target_unchanged(&ts);
    /* Every byte flipped three ways with the checksum fixed: the parser and
     * the invariants see every corruption. */
    size_t accepted = 0;
    static const unsigned char masks[3] = {0x01, 0x80, 0xFF};
    for (int m = 0; m < 3; m++)
        for (size_t i = 0; i < n - 8; i++) {
            memcpy(buf, file, n);
            buf[i] ^= masks[m];
            gj_put_u64(buf + n - 8, crc64(buf, n - 8));
            gj_status st = gj_checkpoint_load_buffer(ts.ck, buf, n, "'flip'");
            if (st == GJ_OK) {
                accepted++;
                target_exercise(&ts);
                continue;
            }
            if (st != GJ_ERR_PARSE && st != GJ_ERR_STATE)
                fail_msg("flip 0x%02x at %zu: status %d: %s", masks[m], i, st,
                         gj_checkpoint_errmsg(ts.ck));
            rejected++;
        }
    target_unchanged(&ts);
    print_message("%zu-byte checkpoint: %zu prefixes (raw and fixed up), %zu flips (raw and "
                  "fixed up x3): %zu rejected, %zu fixed-up flips accepted and stepped\n",
                  n, 2 * n - 48, 4 * n - 24, rejected, accepted);
    free(buf);
    free(file);
    target_close(&ts);
}

/* Loads buf (n bytes, fixed up) and expects a parse error naming needle. */
static void expect_rejected(target_scene *ts, unsigned char *buf, size_t n, gj_status code,
                            const char *needle)
{
    fix_up(buf, n);
    gj_assert_fails(gj_checkpoint_load_buffer(ts->ck, buf, n, "'h'"), code,
                    gj_checkpoint_errmsg(ts->ck), needle);
    target_unchanged(ts);
}

static void hostile_files(void **state)
{
    (void)state;
    scene src;
    assert_int_equal(scene_create(&src, SCENE_TINY, 1), GJ_OK);
    assert_int_equal(scene_start(&src), GJ_OK);
    assert_int_equal(scene_run(&src, 40), GJ_OK);
    size_t n;
    unsigned char *file = scene_bytes(&src, &n);
    scene_free(&src);
    target_scene ts;
    target_open(&ts);
    unsigned char *b = malloc(n + 64);
    assert_non_null(b);
#define FRESH() memcpy(b, file, n)

    /* Header. */
    FRESH();
    b[0] = 'G';
    gj_assert_fails(gj_checkpoint_load_buffer(ts.ck, b, n, "'h'"), GJ_ERR_PARSE,
                    gj_checkpoint_errmsg(ts.ck), "not a libgranjet checkpoint");
    FRESH();
    gj_put_u32(b + 8, 2);
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "format version 2; this library reads version 1 "
                                             "(written by a newer library?)");
    FRESH();
    gj_put_u32(b + 8, 0);
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "format version 0");
    FRESH();
    gj_put_u32(b + 12, 4);
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "unknown header flags 0x4");
    FRESH();
    gj_put_u64(b + 24, UINT64_C(1) << 62); /* sections: absurd */
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "sections cannot fit in");
    FRESH();
    gj_put_u64(b + 24, gj_get_u64(file + 24) + 1);
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "its header needs 24 bytes");
    FRESH();
    gj_put_u64(b + n - 8, gj_get_u64(b + n - 8) ^ 1);
    gj_assert_fails(gj_checkpoint_load_buffer(ts.ck, b, n, "'h'"), GJ_ERR_PARSE,
                    gj_checkpoint_errmsg(ts.ck), "'h' is corrupted: its CRC-64 is 0x");
    FRESH();
    gj_assert_fails(gj_checkpoint_load_buffer(ts.ck, b, n - 1, "'h'"), GJ_ERR_PARSE,
                    gj_checkpoint_errmsg(ts.ck), "is truncated: the header says");
    /* Extra bytes after the last section. */
    FRESH();
    memmove(b + n - 8 + 3, b + n - 8, 8);
    memset(b + n - 8, 0, 3);
    expect_rejected(&ts, b, n + 3, GJ_ERR_PARSE, "3 bytes after the last of its");

    /* Sections. */
    size_t gs, grains = find_section(file, n, 1, &gs);
    size_t ghead = grains - 24 - gj_get_u32(file + grains - 24 + 8); /* "" has length 0 */
    FRESH();
    gj_put_u32(b + ghead, 77);
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "has unknown type 77");
    FRESH();
    gj_put_u32(b + ghead + 4, 9);
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "(grains '') has version 9; this library reads "
                                             "version 1");
    FRESH();
    gj_put_u64(b + ghead + 16, UINT64_C(1) << 40);
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "body of 1099511627776 bytes");
    FRESH();
    gj_put_u32(b + ghead + 8, 200);
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "name length 200 is over 63");

    /* The grains body: count, next_id, then the eight arrays. */
    const size_t gp = skip_params(file, grains);
    const size_t count = (size_t)gj_get_u64(file + gp), arr = gp + 16;
    assert_true(count >= 20);
#define GRAIN(field, i) (arr + ((size_t)(field) * count + (i)) * 8)
    FRESH();
    gj_put_u64(b + gp, UINT64_C(1) << 61);
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "count = 2305843009213693952 entries of 76 bytes "
                                             "cannot fit");
    FRESH();
    gj_put_u64(b + gp, count + 1);
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "grains '':");
    FRESH();
    put_double(b + GRAIN(GJ_COLUMN_X, 3), NAN);
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "x[3] must be finite, got nan");
    FRESH();
    put_double(b + GRAIN(GJ_COLUMN_VY, 5), -INFINITY);
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "vy[5] must be finite, got -inf");
    FRESH();
    put_double(b + GRAIN(GJ_COLUMN_R, 7), -1.0);
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "grain 7: r must be > 0, got -1");
    FRESH();
    put_double(b + GRAIN(GJ_COLUMN_M, 2), 0.0);
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "grain 2: m = 0");
    FRESH();
    put_double(b + GRAIN(GJ_COLUMN_I, 2), 1e-320); /* 1 / I overflows */
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "with finite inverses");
    const size_t flags = arr + 8 * 8 * count, ids = flags + 4 * count;
    FRESH();
    gj_put_u32(b + flags + 4 * 4, 2);
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "grain 4: flags 0x2 use reserved bits");
    size_t moving = 0; /* a grain that is not frozen and moves */
    while (gj_get_u32(file + flags + 4 * moving) != 0 || gj_get_u64(file + GRAIN(GJ_COLUMN_VY, moving)) == 0)
        moving++;
    assert_true(moving < count);
    FRESH();
    gj_put_u32(b + flags + 4 * moving, 1);
    char needle[64];
    snprintf(needle, sizeof needle, "grain %zu: frozen but moving", moving);
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, needle);
    FRESH();
    memcpy(b + ids + 8 * 9, b + ids + 8 * 2, 8);
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "grain 9: id");
    assert_non_null(strstr(gj_checkpoint_errmsg(ts.ck), "is also grain 2's"));
    FRESH();
    gj_put_u64(b + gp + 8, 0); /* next_id 0: every id is past it */
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "is not below next_id 0");
    /* A parameter out of its bounds, an unknown one. */
    FRESH();
    put_double(b + grains + 4 + 4 + 11, -2.0); /* mass_per_r2 */
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "grains '': parameter mass_per_r2 must be in (0, "
                                             "inf), got -2");
    FRESH();
    b[grains + 4 + 4] = 'M';
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "unknown parameter 'Mass_per_r2'");

    /* The stepper's contact memory and record. */
    size_t ss, stepper = find_section(file, n, 2, &ss);
    size_t mem = skip_params(file, stepper) + 5 * 8 + 10 * 8;
    assert_true(gj_get_u64(file + mem) > 0); /* the tiny jet has contacts after 40 steps */
    FRESH();
    gj_put_u64(b + mem, UINT64_C(1) << 59);
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "contact memory count = 576460752303423488 "
                                             "entries of 32 bytes cannot fit");
    FRESH();
    memcpy(b + mem + 16, b + mem + 8, 8); /* id_hi = id_lo */
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "contact 0: ids");
    FRESH();
    put_double(b + mem + 8 + 24, NAN);
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "contact pt must be finite, got nan");
    FRESH();
    put_double(b + skip_params(file, stepper), -1.0); /* time */
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "time must be >= 0, got -1");

    /* The jet. */
    size_t js, jet = find_section(file, n, 5, &js);
    size_t jq = skip_params(file, jet) + 8 * 8; /* the queue's count */
    size_t pending = (size_t)gj_get_u64(file + jq);
    assert_true(pending > 2);
    const size_t jp = skip_params(file, jet); /* time, injected, blocks, made, made_to, area */
    FRESH();
    put_double(b + jp + 32, 1e9); /* made_to: thousands of blocks that were never made */
    expect_rejected(&ts, b, n, GJ_ERR_PARSE,
                    "made_to = 1000000000, but 2 blocks of block_length 24 make 48");
    FRESH();
    put_double(b + jp + 40, 0.5); /* area_made: the next block would hold the whole column */
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "area_made = 0.5, but phi * width * made_to");
    FRESH();
    put_double(b + jp, 1e6); /* time: far past the grains made */
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "the jet's travel u0 * time = 1000000 is past");
    FRESH();
    gj_put_u64(b + jq, pending + 1);
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "grains queued, but made - injected");
    FRESH();
    put_double(b + jq + 8, 1e300); /* first queued grain's s: out of order */
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "queued grains 0 and 1 are out of order");
    FRESH();
    put_double(b + jq + 8 + 16, 0.0); /* its radius */
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "queued grain 0: radius must be > 0, got 0");
    size_t slab = jq + 8 + 32 * pending, nslab = (size_t)gj_get_u64(file + slab);
    size_t noz = slab + 8 + 32 * nslab, nnoz = (size_t)gj_get_u64(file + noz);
    size_t rng = noz + 8 + 24 * nnoz;
    /* the nozzle's record (version 2): grains in the top quarter jet width */
    assert_true(nnoz >= 2);
    FRESH();
    put_double(b + noz + 8 + 8, NAN); /* entry 0's x */
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "nozzle grain x must be finite, got nan");
    FRESH();
    gj_put_u64(b + noz + 8 + 24, gj_get_u64(file + noz + 8)); /* entry 1's id: entry 0's */
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "nozzle grain 1: id");
    assert_int_equal(gj_get_u32(file + rng), 1);
    FRESH();
    gj_put_u32(b + rng + 4, 625);
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "random stream position 625 is past 624");
    FRESH();
    gj_put_u32(b + rng, 2);
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "random stream flag must be 0 or 1, got 2");

    /* Field, corr, bhist: counts that do not add up or cannot fit. */
    size_t fs, field = find_section(file, n, 6, &fs);
    size_t fp = skip_params(file, field);
    FRESH();
    gj_put_u64(b + fp + 8, 17); /* cells: the grid is 4 x 4 */
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "sums of 17 cells in 4 rows, but nx * ny = 4 * 4");
    FRESH();
    put_double(b + fp + 24 + 8 * 16 * 5 + 8 * 3, -1.0); /* a sample count */
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "sample count of cell 3 must be >= 0, got -1");
    size_t bs, bh = find_section(file, n, 8, &bs);
    size_t bp = skip_params(file, bh);
    FRESH();
    gj_put_u64(b + bp, gj_get_u64(file + bp) + 1);
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "the counts add up to");
    FRESH();
    gj_put_u64(b + bp + 8, 2000000);
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "bins of the counts = 2000000 entries of 8 bytes "
                                             "cannot fit");
    size_t cs, corr = find_section(file, n, 7, &cs);
    size_t cp = skip_params(file, corr);
    FRESH();
    gj_put_u64(b + cp + 8, 0);
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "bins of the counts must be in [1, 1e6], got 0");
    FRESH();
    put_double(b + cp + 16, -4.0);
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "r_max of the counts must be > 0, got -4");

    /* The user section. */
    size_t us, user = find_section(file, n, 10, &us);
    FRESH();
    gj_put_u64(b + user, 9);
    expect_rejected(&ts, b, n, GJ_ERR_PARSE, "the user section: user bytes = 9 entries");
#undef GRAIN
#undef FRESH
    free(b);
    free(file);
    target_close(&ts);
}

/* A pid that no process has: a child that has exited and been reaped. */
static long dead_pid(void)
{
    pid_t c = fork();
    assert_true(c >= 0);
    if (c == 0) _exit(0);
    assert_int_equal(waitpid(c, NULL, 0), c);
    return (long)c;
}

static void touch(const char *dir, const char *name)
{
    char p[600];
    snprintf(p, sizeof p, "%s/%s", dir, name);
    FILE *f = fopen(p, "w");
    assert_non_null(f);
    fputs("a temporary left by a crash", f);
    fclose(f);
}

static int exists(const char *dir, const char *name)
{
    char p[600];
    snprintf(p, sizeof p, "%s/%s", dir, name);
    return access(p, F_OK) == 0;
}

/* A save removes its file's temporaries that a dead process left, and
 * nothing else; a VTK collection removes those of its whole directory when
 * it starts. Temporaries of a living process (pid 1) stay. */
static void saves_remove_stale_temporaries(void **state)
{
    (void)state;
    scene sc;
    gj_checkpoint *ck = tiny_checkpoint(&sc, 5);
    char dir[300], path[320], dead_ck[80], live_ck[80], dead_vtp[80], dead_old[80], pvd_path[320];
    snprintf(dir, sizeof dir, "%s/stale", tmpdir);
    assert_int_equal(mkdir(dir, 0755), 0);
    const long dead = dead_pid();
    snprintf(dead_ck, sizeof dead_ck, "ck.gjk.%ld-3.tmp", dead);
    snprintf(live_ck, sizeof live_ck, "ck.gjk.1-0.tmp");
    snprintf(dead_vtp, sizeof dead_vtp, "grains_1.vtp.%ld-0.tmp", dead);
    snprintf(dead_old, sizeof dead_old, "ck.gjk.old.%ld-0.tmp", dead); /* ck.gjk.old's */
    touch(dir, dead_old);
    touch(dir, dead_ck);
    touch(dir, live_ck);
    touch(dir, dead_vtp);
    snprintf(path, sizeof path, "%s/ck.gjk", dir);
    assert_int_equal(gj_checkpoint_save(ck, path), GJ_OK);
    assert_false(exists(dir, dead_ck));
    assert_true(exists(dir, live_ck));
    assert_true(exists(dir, dead_vtp)); /* another file's: not the checkpoint's to judge */
    assert_true(exists(dir, dead_old));
    gj_pvd *pvd;
    assert_int_equal(gj_pvd_create(&pvd), GJ_OK);
    snprintf(pvd_path, sizeof pvd_path, "%s/series.pvd", dir);
    assert_int_equal(gj_pvd_open(pvd, pvd_path), GJ_OK);
    assert_false(exists(dir, dead_vtp));
    assert_false(exists(dir, dead_old));
    assert_true(exists(dir, live_ck));
    gj_pvd_destroy(pvd);
    gj_checkpoint_destroy(ck);
    scene_free(&sc);
}

static int setup(void **state)
{
    (void)state;
    make_tmpdir();
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    remove_tree(tmpdir);
    return 0;
}

static const struct CMUnitTest restart_tests[] = {
    cmocka_unit_test_setup_teardown(restart_stick_jet, setup, teardown),
    cmocka_unit_test_setup_teardown(restart_slip_jet, setup, teardown),
    cmocka_unit_test_setup_teardown(restart_periodic_gas, setup, teardown),
};
static const struct CMUnitTest format_tests[] = {
    cmocka_unit_test(crc_and_header),
    cmocka_unit_test(registration),
    cmocka_unit_test(load_mismatch_changes_nothing),
    cmocka_unit_test(older_stepper_sections),
    cmocka_unit_test_setup_teardown(attachments_and_parameters, setup, teardown),
};
static const struct CMUnitTest atomic_tests[] = {
    cmocka_unit_test_setup_teardown(failed_saves_keep_the_old_file, setup, teardown),
    cmocka_unit_test_setup_teardown(saves_remove_stale_temporaries, setup, teardown),
};
static const struct CMUnitTest corrupt_tests[] = {
    cmocka_unit_test(every_prefix_and_flip),
    cmocka_unit_test(hostile_files),
};

GJ_TEST_MAIN(GJ_GROUP("restart", restart_tests), GJ_GROUP("format", format_tests),
             GJ_GROUP("atomic", atomic_tests), GJ_GROUP("corrupt", corrupt_tests))

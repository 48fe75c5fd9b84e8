/* The glue the checkpoint fuzz targets share (fuzz_checkpoint.c,
 * fuzz_impact.c): the input's mode byte, the fix-up of the checksum, and the
 * checks every load must pass. */
#ifndef GJ_FUZZ_LOAD_H
#define GJ_FUZZ_LOAD_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/checkpoint_internal.h"

#define FUZZ_CHECK(cond, ...)                                                 \
    do {                                                                      \
        if (!(cond)) {                                                        \
            fprintf(stderr, "fuzz: " __VA_ARGS__);                            \
            fprintf(stderr, "\n");                                            \
            abort();                                                          \
        }                                                                     \
    } while (0)

static inline unsigned char *fuzz_state_bytes(gj_checkpoint *ck, size_t *size)
{
    gj_ckw w;
    gj_status st = gj_checkpoint_build(ck, &w);
    FUZZ_CHECK(st == GJ_OK, "build failed: %s", gj_checkpoint_errmsg(ck));
    *size = w.len;
    return w.buf;
}

/* The file of an input (malloc'ed, *size bytes): the bytes after the mode
 * byte, with the header's payload length and the trailing CRC-64 made
 * consistent when the mode's bit 0 is set (so that mutations reach the
 * sections' validation: a crafted file with a valid checksum). NULL for an
 * empty input. */
static inline unsigned char *fuzz_file(const unsigned char *data, size_t *size)
{
    if (*size == 0) return NULL;
    const int fix = data[0] & 1;
    size_t n = *size - 1;
    unsigned char *file = malloc(n ? n : 1);
    FUZZ_CHECK(file != NULL, "out of memory");
    if (n > 0) memcpy(file, data + 1, n);
    if (fix && n >= GJ_CKPT_HEADER_SIZE + GJ_CKPT_TRAILER_SIZE) {
        gj_put_u64(file + 16, n - GJ_CKPT_HEADER_SIZE - GJ_CKPT_TRAILER_SIZE);
        gj_crc64 c;
        gj_crc64_init(&c);
        gj_crc64_update(&c, file, n - GJ_CKPT_TRAILER_SIZE);
        gj_put_u64(file + n - GJ_CKPT_TRAILER_SIZE, gj_crc64_final(&c));
    }
    *size = n;
    return file;
}

/* Loads the file into the handles registered with ck. A failure must be
 * GJ_ERR_PARSE, GJ_ERR_STATE or GJ_ERR_NOMEM, say something and change
 * nothing; a success must save to bytes that load again and save to the
 * same bytes. Returns whether it loaded. */
static inline int fuzz_load(gj_checkpoint *ck, const unsigned char *file, size_t size)
{
    size_t n0;
    unsigned char *before = fuzz_state_bytes(ck, &n0);
    gj_status st = gj_checkpoint_load_buffer(ck, file, size, "'fuzz'");
    if (st != GJ_OK) {
        FUZZ_CHECK(st == GJ_ERR_PARSE || st == GJ_ERR_STATE || st == GJ_ERR_NOMEM,
                   "load returned %d: %s", st, gj_checkpoint_errmsg(ck));
        FUZZ_CHECK(gj_checkpoint_errmsg(ck)[0] != '\0', "a failure without a message");
        size_t n1;
        unsigned char *after = fuzz_state_bytes(ck, &n1);
        FUZZ_CHECK(n0 == n1 && memcmp(before, after, n0) == 0, "a failed load changed a handle");
        free(after);
    } else {
        /* save(load(x)) is a fixed point of load-then-save. */
        size_t n1, n2;
        unsigned char *saved = fuzz_state_bytes(ck, &n1);
        st = gj_checkpoint_load_buffer(ck, saved, n1, "'resaved'");
        FUZZ_CHECK(st == GJ_OK, "a saved state does not load: %s", gj_checkpoint_errmsg(ck));
        unsigned char *again = fuzz_state_bytes(ck, &n2);
        FUZZ_CHECK(n1 == n2 && memcmp(saved, again, n1) == 0, "save(load(save(x))) != save(x)");
        free(saved);
        free(again);
    }
    free(before);
    return st == GJ_OK;
}

#endif

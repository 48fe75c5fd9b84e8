/* Private: the byte-level pieces of the checkpoint format (doc/reliability.md)
 * and the per-module entry points that checkpoint.c calls.
 *
 * Every number goes through these functions, which write and read it
 * little-endian byte by byte whatever the host's order, so a file means the
 * same on every machine; doubles travel as their IEEE-754 binary64 bits.
 *
 * Writer: an in-memory buffer that grows by doubling. A failed growth sets
 * `nomem` and turns every later write into a no-op, so a module's save is a
 * straight sequence of writes with one check at the end.
 *
 * Reader: a bounds-checked cursor over one section's body. Every read says
 * what it reads, so that a failure (GJ_ERR_PARSE, or GJ_ERR_NOMEM from a
 * module) leaves a message like "grains 'main': truncated reading x[12]
 * (8 bytes at body offset 1234, 3 left)" in the caller's buffer. A count is
 * read with gj_ckr_count(), which refuses any count whose elements could
 * not fit in the bytes left: nothing is allocated for data the file does
 * not hold. */
#ifndef GJ_LIB_CKPT_FORMAT_H
#define GJ_LIB_CKPT_FORMAT_H

#include <stddef.h>
#include <stdint.h>

#include "granjet/common.h"
#include "base/object.h"

/* Header: magic, format version, flags, payload bytes, section count,
 * writer's library version, reserved. */
#define GJ_CKPT_MAGIC "\x89GJK\r\n\x1a\n"
#define GJ_CKPT_MAGIC_SIZE 8
#define GJ_CKPT_VERSION 1u
#define GJ_CKPT_HEADER_SIZE 40
/* Section header: tag, section version, name length, reserved, body bytes. */
#define GJ_CKPT_SECTION_HEADER_SIZE 24
#define GJ_CKPT_TRAILER_SIZE 8
#define GJ_CKPT_NAME_MAX 63

/* Section tags (frozen: part of the file format). */
enum {
    GJ_CKPT_GRAINS = 1,
    GJ_CKPT_STEPPER = 2,
    GJ_CKPT_TARGET = 3,
    GJ_CKPT_BOUNDARY = 4,
    GJ_CKPT_JET = 5,
    GJ_CKPT_FIELD = 6,
    GJ_CKPT_CORR = 7,
    GJ_CKPT_BHIST = 8,
    GJ_CKPT_CONE = 9,
    GJ_CKPT_USER = 10,
    GJ_CKPT_IMPACT = 11,
    GJ_CKPT_PVD = 12
};

/* The name of section tag `tag` in messages ("grains", ..., "user",
 * "impact", "pvd"), whichever layer reads it; NULL for a tag this library
 * does not know (a newer library's). */
const char *gj_ckpt_tag_name(uint32_t tag);

/* CRC-64/XZ (ECMA-182 polynomial, reflected, init and final xor ~0): the
 * table lives in the caller's state, so there is no global to initialise. */
typedef struct {
    uint64_t table[256];
    uint64_t crc;
} gj_crc64;

void gj_crc64_init(gj_crc64 *c);
void gj_crc64_update(gj_crc64 *c, const void *data, size_t size);
uint64_t gj_crc64_final(const gj_crc64 *c);

/* Little-endian stores and loads. */
void gj_put_u32(unsigned char *p, uint32_t v);
void gj_put_u64(unsigned char *p, uint64_t v);
uint32_t gj_get_u32(const unsigned char *p);
uint64_t gj_get_u64(const unsigned char *p);

/* ---- Writer -------------------------------------------------------------- */

typedef struct {
    unsigned char *buf;
    size_t len, cap;
    int nomem;
    const char *error; /* static text; NULL: none */
} gj_ckw;

void gj_ckw_init(gj_ckw *w);
void gj_ckw_free(gj_ckw *w);
/* Room for `extra` more bytes at the end; returns the start, or NULL (and
 * sets nomem) when out of memory. */
unsigned char *gj_ckw_reserve(gj_ckw *w, size_t extra);
void gj_ckw_bytes(gj_ckw *w, const void *data, size_t size);
void gj_ckw_u32(gj_ckw *w, uint32_t v);
void gj_ckw_u64(gj_ckw *w, uint64_t v);
void gj_ckw_f64(gj_ckw *w, double v);
void gj_ckw_f64s(gj_ckw *w, const double *v, size_t n);
/* Every by-name parameter of obj: u32 count, then (u32 name length, name,
 * f64 value) in the table's order. */
void gj_ckw_params(gj_ckw *w, const gj_object *obj);

/* ---- Reader -------------------------------------------------------------- */

typedef struct {
    const unsigned char *p; /* the section body */
    size_t size, pos;
    const char *where;      /* "grains 'main'": starts every message */
    char *msg;              /* the caller's message buffer */
    size_t msg_size;
    uint32_t version;       /* the section's version (what its body holds) */
} gj_ckr;

/* Records "<where>: <message>" and returns status. */
gj_status gj_ckr_fail(gj_ckr *r, gj_status status, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
gj_status gj_ckr_nomem(gj_ckr *r, const char *what);

gj_status gj_ckr_u32(gj_ckr *r, const char *what, uint32_t *v);
gj_status gj_ckr_u64(gj_ckr *r, const char *what, uint64_t *v);
gj_status gj_ckr_size(gj_ckr *r, const char *what, size_t *v); /* a u64 that must fit size_t */
gj_status gj_ckr_f64(gj_ckr *r, const char *what, double *v);  /* any bits, NaN included */
gj_status gj_ckr_finite(gj_ckr *r, const char *what, double *v);
gj_status gj_ckr_nonneg(gj_ckr *r, const char *what, double *v); /* finite and >= 0 */
/* A u64 count of elements of elem_bytes bytes each that must all fit in the
 * body's remaining bytes, and in size_t; refused before anyone allocates. */
gj_status gj_ckr_count(gj_ckr *r, const char *what, size_t elem_bytes, size_t *n);
/* n doubles into out (index in messages); finite ones only when `finite`. */
gj_status gj_ckr_f64s(gj_ckr *r, const char *what, double *out, size_t n, int finite);
/* The parameter block of gj_ckw_params into obj, each value checked by the
 * handle's own rules (gj_object_set). Unknown or repeated names are refused;
 * parameters the file does not name keep the handle's defaults (a newer
 * parameter's default is the behaviour of the library that wrote the file). */
gj_status gj_ckr_params(gj_ckr *r, gj_object *obj);
/* The body must be used up exactly. */
gj_status gj_ckr_end(gj_ckr *r);

/* ---- Per-module entry points --------------------------------------------
 * Each layer declares its modules' entry points with this macro in its own
 * ckpt_sections.h (engine, source, analysis, io; the experiment's in
 * experiment/impact_internal.h), so that the format knows only the section
 * tags above, never a module's type or code.
 * save: appends the handle's body (its version is the kind's, below).
 * load: a new handle holding the body's state, validated against every
 *       invariant of the module; nothing is changed anywhere on failure.
 * swap: exchanges the states of two handles (no allocation, cannot fail);
 *       the caller then destroys the second, which holds the old state. */
#define GJ_DECLARE_CKPT(prefix, type, version)                                 \
    enum { prefix##_CKPT_VERSION = version };                                   \
    void prefix##_ckpt_save(const type *h, gj_ckw *w);                          \
    gj_status prefix##_ckpt_load(gj_ckr *r, type **out);                        \
    void prefix##_ckpt_swap(type *live, type *staged);

#endif

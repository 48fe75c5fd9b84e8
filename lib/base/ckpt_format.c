/* The checkpoint format's bytes: CRC-64, little-endian numbers, the
 * growing writer and the bounds-checked reader (base/ckpt_format.h). */
#include "base/ckpt_format.h"
#include "base/grow.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- CRC-64/XZ ------------------------------------------------------------ */

#define CRC64_POLY UINT64_C(0xC96C5795D7870F42) /* ECMA-182, bit-reversed */

void gj_crc64_init(gj_crc64 *c)
{
    for (unsigned n = 0; n < 256; n++) {
        uint64_t v = n;
        for (int k = 0; k < 8; k++) v = (v & 1u) ? (v >> 1) ^ CRC64_POLY : v >> 1;
        c->table[n] = v;
    }
    c->crc = ~UINT64_C(0);
}

void gj_crc64_update(gj_crc64 *c, const void *data, size_t size)
{
    const unsigned char *p = data;
    uint64_t crc = c->crc;
    for (size_t i = 0; i < size; i++) crc = c->table[(crc ^ p[i]) & 0xFFu] ^ (crc >> 8);
    c->crc = crc;
}

uint64_t gj_crc64_final(const gj_crc64 *c)
{
    return ~c->crc;
}

/* ---- Little-endian numbers ----------------------------------------------- */

void gj_put_u32(unsigned char *p, uint32_t v)
{
    for (int k = 0; k < 4; k++) p[k] = (unsigned char)(v >> (8 * k));
}

void gj_put_u64(unsigned char *p, uint64_t v)
{
    for (int k = 0; k < 8; k++) p[k] = (unsigned char)(v >> (8 * k));
}

uint32_t gj_get_u32(const unsigned char *p)
{
    uint32_t v = 0;
    for (int k = 0; k < 4; k++) v |= (uint32_t)p[k] << (8 * k);
    return v;
}

uint64_t gj_get_u64(const unsigned char *p)
{
    uint64_t v = 0;
    for (int k = 0; k < 8; k++) v |= (uint64_t)p[k] << (8 * k);
    return v;
}

static uint64_t bits_of(double v)
{
    uint64_t u;
    memcpy(&u, &v, sizeof u);
    return u;
}

static double double_of(uint64_t u)
{
    double v;
    memcpy(&v, &u, sizeof v);
    return v;
}

/* ---- Writer -------------------------------------------------------------- */

void gj_ckw_init(gj_ckw *w)
{
    w->buf = NULL;
    w->len = w->cap = 0;
    w->nomem = 0;
    w->error = NULL;
}

void gj_ckw_free(gj_ckw *w)
{
    free(w->buf);
    gj_ckw_init(w);
}

unsigned char *gj_ckw_reserve(gj_ckw *w, size_t extra)
{
    if (w->nomem || w->error != NULL) return NULL;
    if (extra > SIZE_MAX - w->len) {
        w->nomem = 1;
        return NULL;
    }
    size_t need = w->len + extra;
    if (gj_grow((void **)&w->buf, &w->cap, need, 1) != 0) {
        w->nomem = 1;
        return NULL;
    }
    unsigned char *at = w->buf + w->len;
    w->len = need;
    return at;
}

void gj_ckw_bytes(gj_ckw *w, const void *data, size_t size)
{
    unsigned char *p = gj_ckw_reserve(w, size);
    if (p != NULL && size > 0) memcpy(p, data, size);
}

void gj_ckw_u32(gj_ckw *w, uint32_t v)
{
    unsigned char *p = gj_ckw_reserve(w, 4);
    if (p != NULL) gj_put_u32(p, v);
}

void gj_ckw_u64(gj_ckw *w, uint64_t v)
{
    unsigned char *p = gj_ckw_reserve(w, 8);
    if (p != NULL) gj_put_u64(p, v);
}

void gj_ckw_f64(gj_ckw *w, double v)
{
    gj_ckw_u64(w, bits_of(v));
}

void gj_ckw_f64s(gj_ckw *w, const double *v, size_t n)
{
    /* One reservation for the whole array: n * 8 cannot overflow for an
     * array that exists in memory. */
    unsigned char *p = gj_ckw_reserve(w, n * 8);
    if (p == NULL) return;
    for (size_t i = 0; i < n; i++) gj_put_u64(p + 8 * i, bits_of(v[i]));
}

void gj_ckw_params(gj_ckw *w, const gj_object *obj)
{
    const gj_param_table *t = obj->table;
    size_t n = t != NULL ? t->count : 0;
    gj_ckw_u32(w, (uint32_t)n);
    for (size_t i = 0; i < n; i++) {
        const gj_param_desc *d = &t->params[i];
        size_t len = strlen(d->name);
        gj_ckw_u32(w, (uint32_t)len);
        gj_ckw_bytes(w, d->name, len);
        gj_ckw_f64(w, *(const double *)((const char *)obj + d->offset));
    }
}

/* ---- Reader -------------------------------------------------------------- */

const char *gj_ckpt_tag_name(uint32_t tag)
{
    static const char *const names[] = {NULL,    "grains", "stepper", "target", "boundary",
                                        "jet",   "field",  "corr",    "bhist",  "cone",
                                        "user",  "impact", "pvd"};
    return tag < sizeof names / sizeof names[0] ? names[tag] : NULL;
}

gj_status gj_ckr_fail(gj_ckr *r, gj_status status, const char *fmt, ...)
{
    if (r->msg == NULL || r->msg_size == 0) return status;
    int n = snprintf(r->msg, r->msg_size, "%s: ", r->where);
    if (n < 0) n = 0;
    if ((size_t)n < r->msg_size) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(r->msg + n, r->msg_size - (size_t)n, fmt, ap);
        va_end(ap);
    }
    return status;
}

gj_status gj_ckr_nomem(gj_ckr *r, const char *what)
{
    return gj_ckr_fail(r, GJ_ERR_NOMEM, "out of memory for %s", what);
}

static gj_status need(gj_ckr *r, const char *what, size_t bytes)
{
    if (r->size - r->pos >= bytes) return GJ_OK;
    return gj_ckr_fail(r, GJ_ERR_PARSE,
                       "truncated: %s needs %zu bytes at body offset %zu, %zu left", what, bytes,
                       r->pos, r->size - r->pos);
}

gj_status gj_ckr_u32(gj_ckr *r, const char *what, uint32_t *v)
{
    gj_status st = need(r, what, 4);
    if (st != GJ_OK) return st;
    *v = gj_get_u32(r->p + r->pos);
    r->pos += 4;
    return GJ_OK;
}

gj_status gj_ckr_u64(gj_ckr *r, const char *what, uint64_t *v)
{
    gj_status st = need(r, what, 8);
    if (st != GJ_OK) return st;
    *v = gj_get_u64(r->p + r->pos);
    r->pos += 8;
    return GJ_OK;
}

gj_status gj_ckr_size(gj_ckr *r, const char *what, size_t *v)
{
    uint64_t u;
    gj_status st = gj_ckr_u64(r, what, &u);
    if (st != GJ_OK) return st;
    if (u > SIZE_MAX)
        return gj_ckr_fail(r, GJ_ERR_PARSE, "%s = %llu does not fit this machine's size_t", what,
                           (unsigned long long)u);
    *v = (size_t)u;
    return GJ_OK;
}

gj_status gj_ckr_f64(gj_ckr *r, const char *what, double *v)
{
    uint64_t u;
    gj_status st = gj_ckr_u64(r, what, &u);
    if (st == GJ_OK) *v = double_of(u);
    return st;
}

gj_status gj_ckr_finite(gj_ckr *r, const char *what, double *v)
{
    gj_status st = gj_ckr_f64(r, what, v);
    if (st == GJ_OK && !isfinite(*v))
        return gj_ckr_fail(r, GJ_ERR_PARSE, "%s must be finite, got %s", what, GJ_NUM(*v));
    return st;
}

gj_status gj_ckr_nonneg(gj_ckr *r, const char *what, double *v)
{
    gj_status st = gj_ckr_finite(r, what, v);
    if (st == GJ_OK && !(*v >= 0.0))
        return gj_ckr_fail(r, GJ_ERR_PARSE, "%s must be >= 0, got %s", what, GJ_NUM(*v));
    return st;
}

gj_status gj_ckr_count(gj_ckr *r, const char *what, size_t elem_bytes, size_t *n)
{
    uint64_t u;
    gj_status st = gj_ckr_u64(r, what, &u);
    if (st != GJ_OK) return st;
    const size_t left = r->size - r->pos;
    if (elem_bytes > 0 && u > left / elem_bytes)
        return gj_ckr_fail(r, GJ_ERR_PARSE,
                           "%s = %llu entries of %zu bytes cannot fit in the %zu bytes left of "
                           "the section",
                           what, (unsigned long long)u, elem_bytes, left);
    if (u > SIZE_MAX)
        return gj_ckr_fail(r, GJ_ERR_PARSE, "%s = %llu does not fit this machine's size_t", what,
                           (unsigned long long)u);
    *n = (size_t)u;
    return GJ_OK;
}

gj_status gj_ckr_f64s(gj_ckr *r, const char *what, double *out, size_t n, int finite)
{
    if (n > (r->size - r->pos) / 8)
        return gj_ckr_fail(r, GJ_ERR_PARSE,
                           "truncated: %s needs %zu values of 8 bytes at body offset %zu, %zu "
                           "bytes left",
                           what, n, r->pos, r->size - r->pos);
    for (size_t i = 0; i < n; i++) {
        double v = double_of(gj_get_u64(r->p + r->pos + 8 * i));
        if (finite && !isfinite(v)) {
            r->pos += 8 * i;
            return gj_ckr_fail(r, GJ_ERR_PARSE, "%s[%zu] must be finite, got %s", what, i,
                               GJ_NUM(v));
        }
        out[i] = v;
    }
    r->pos += 8 * n;
    return GJ_OK;
}

gj_status gj_ckr_params(gj_ckr *r, gj_object *obj)
{
    uint32_t n;
    gj_status st = gj_ckr_u32(r, "parameter count", &n);
    if (st != GJ_OK) return st;
    const gj_param_table *t = obj->table;
    const size_t known = t != NULL ? t->count : 0;
    /* A name may appear once: one bit per known parameter (tables are small). */
    unsigned char seen[64] = {0};
    if (known > sizeof seen)
        return gj_ckr_fail(r, GJ_ERR_STATE, "internal: %zu parameters exceed the reader's table",
                           known);
    for (uint32_t k = 0; k < n; k++) {
        uint32_t len;
        st = gj_ckr_u32(r, "parameter name length", &len);
        if (st != GJ_OK) return st;
        if (len == 0 || len > GJ_CKPT_NAME_MAX)
            return gj_ckr_fail(r, GJ_ERR_PARSE, "parameter %u: name length %u is not in [1, %d]",
                               (unsigned)k, (unsigned)len, GJ_CKPT_NAME_MAX);
        st = need(r, "parameter name", len);
        if (st != GJ_OK) return st;
        char name[GJ_CKPT_NAME_MAX + 1];
        memcpy(name, r->p + r->pos, len);
        name[len] = '\0';
        r->pos += len;
        if (strlen(name) != len)
            return gj_ckr_fail(r, GJ_ERR_PARSE, "parameter %u: the name holds a NUL byte",
                               (unsigned)k);
        double value;
        st = gj_ckr_f64(r, "parameter value", &value);
        if (st != GJ_OK) return st;
        size_t i = 0;
        while (i < known && strcmp(t->params[i].name, name) != 0) i++;
        if (i == known)
            return gj_ckr_fail(r, GJ_ERR_PARSE,
                               "unknown parameter '%s' (written by a newer library?)", name);
        if (seen[i])
            return gj_ckr_fail(r, GJ_ERR_PARSE, "parameter '%s' appears twice", name);
        seen[i] = 1;
        st = gj_object_set(obj, name, value);
        if (st != GJ_OK)
            return gj_ckr_fail(r, GJ_ERR_PARSE, "parameter %s", gj_object_errmsg(obj));
    }
    return GJ_OK;
}

gj_status gj_ckr_end(gj_ckr *r)
{
    if (r->pos == r->size) return GJ_OK;
    return gj_ckr_fail(r, GJ_ERR_PARSE, "%zu unread bytes at the end of the section",
                       r->size - r->pos);
}

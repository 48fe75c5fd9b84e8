/* Private: the base every handle embeds (error message + parameter table),
 * and the by-name parameter machinery shared by all handles. */
#ifndef GJ_LIB_OBJECT_H
#define GJ_LIB_OBJECT_H

#include <locale.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include "granjet/common.h"

typedef enum {
    GJ_PARAM_REAL,   /* any double in [lo, hi] (inf allowed if hi is inf) */
    GJ_PARAM_INT,    /* an integral value in [lo, hi] */
    GJ_PARAM_CHOICE  /* an index into choices[], set by index or by name */
} gj_param_kind;

typedef struct {
    const char *name;
    const char *doc;
    gj_param_kind kind;
    double lo, hi;          /* inclusive bounds */
    int lo_open, hi_open;   /* nonzero: the bound itself is excluded */
    double default_value;
    size_t offset;          /* offset of the double in the owning struct */
    const char *const *choices; /* GJ_PARAM_CHOICE: NULL-terminated names */
} gj_param_desc;

typedef struct {
    const gj_param_desc *params;
    size_t count;
} gj_param_table;

/* Embedded as the first member of every handle. */
typedef struct {
    char errmsg[GJ_ERRMSG_SIZE];
    const gj_param_table *table;
} gj_object;

/* Records a printf-style message on obj (may be NULL) and returns status;
 * also from a const call: the message is the handle's one mutable field. */
gj_status gj_fail(const gj_object *obj, gj_status status, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

void gj_object_init(gj_object *obj, const gj_param_table *table);
const char *gj_object_errmsg(const gj_object *obj);

gj_status gj_object_set(gj_object *obj, const char *name, double value);
gj_status gj_object_get(const gj_object *obj, const char *name, double *value);
gj_status gj_object_set_text(gj_object *obj, const char *name, const char *text);
gj_status gj_object_get_text(const gj_object *obj, const char *name, char *buf, size_t size);
gj_status gj_object_param_count(const gj_object *obj, size_t *count);
gj_status gj_object_param_name(const gj_object *obj, size_t index, const char **name);
gj_status gj_object_param_bounds(const gj_object *obj, const char *name, double *lo, double *hi);
gj_status gj_object_param_doc(const gj_object *obj, const char *name, const char **doc);
gj_status gj_object_param_info(const gj_object *obj, const char *name, int *kind, int *lo_open,
                               int *hi_open);
gj_status gj_object_param_choice(const gj_object *obj, const char *name, size_t index,
                                 const char **choice);

/* For handles whose parameters freeze once a run has started. The value
 * that set_text(name, text) would store, into *value (a choice by name, a
 * number); the parse's status and message otherwise. */
gj_status gj_object_text_value(gj_object *obj, const char *name, const char *text, double *value);
/* GJ_ERR_STATE when `frozen` and parameter name would change to value
 * ("<name> cannot change once <state> (<name> = <now>): <remedy> <value>");
 * GJ_OK otherwise, also for names and values the setter itself refuses (its
 * messages are the ones to give). */
gj_status gj_object_check_frozen(gj_object *obj, const char *name, double value, int frozen,
                                 const char *state, const char *remedy);

/* Writes the shortest decimal form of v that reads back to the same double
 * ("0.6", not "0.59999999999999998"), or inf/-inf/nan, into buf[32] and
 * returns buf. GJ_NUM(v) gives a temporary buffer valid for the enclosing
 * full expression, for use in gj_fail() arguments with "%s". */
const char *gj_fmt(char *buf, double v);

/* Numbers cross the API and go into files as text in the C locale whatever
 * the host process chose (a host in a comma-decimal locale must still read
 * and write "0.5"): the library's one switch of this thread to the C numeric
 * locale, for the duration of a conversion. enter returns 0, or -1 out of
 * memory with nothing switched; leave undoes a successful enter and does
 * nothing after a failed one. */
typedef struct {
    locale_t c, previous;
} gj_c_numeric;
int gj_c_numeric_enter(gj_c_numeric *s);
void gj_c_numeric_leave(gj_c_numeric *s);
#define GJ_NUM(v) gj_fmt((char[32]){0}, (v))

/* Parses a real number: decimal/hex floats, "inf", "-inf" ("nan" is refused).
 * Returns 0 on success. Used by set_text. */
int gj_parse_real(const char *text, double *out);

/* Argument checks that record a message naming the value. */
/* A NULL handle has nowhere to keep a message: the code says it all. */
#define GJ_CHECK_HANDLE(h)                                              \
    do {                                                                      \
        if ((h) == NULL) return GJ_ERR_NULL;                                  \
    } while (0)

/* An input array of n elements of `size` bytes must be a possible object
 * (at most PTRDIFF_MAX bytes): a larger n is a caller's mistake, such as
 * a negative count converted to size_t, that would read past the array. */
#define GJ_CHECK_COUNT(obj, n, size)                                                   \
    do {                                                                               \
        if ((n) > (size_t)PTRDIFF_MAX / (size))                                        \
            return gj_fail((obj), GJ_ERR_SIZE,                                         \
                           "%s = %zu is not a possible array length (more than %zu " \
                           "bytes)", #n, (size_t)(n), (size_t)PTRDIFF_MAX);            \
    } while (0)

#define GJ_CHECK_PTR(obj, p)                                                  \
    do {                                                                      \
        if ((p) == NULL)                                                      \
            return gj_fail((obj), GJ_ERR_NULL, "%s must not be NULL", #p);    \
    } while (0)

/* Outputs defined on every failure (include/granjet/common.h, "Outputs"):
 * each public function first sets its scalar outputs to NaN (doubles) or 0
 * (counts, ids, flags), text outputs to "", and fixed-size outputs to NaN,
 * so that a caller who skips a status check reads no garbage. */
#define GJ_OUT_NAN(p)                                                         \
    do {                                                                      \
        if ((p) != NULL) *(p) = NAN;                                          \
    } while (0)
#define GJ_OUT_ZERO(p)                                                        \
    do {                                                                      \
        if ((p) != NULL) *(p) = 0;                                            \
    } while (0)
#define GJ_OUT_NAN_N(p, n)                                                    \
    do {                                                                      \
        if ((p) != NULL)                                                      \
            for (size_t k_ = 0; k_ < (n); k_++) (p)[k_] = NAN;               \
    } while (0)
#define GJ_OUT_TEXT(buf, size)                                                \
    do {                                                                      \
        if ((buf) != NULL && (size) > 0) (buf)[0] = '\0';                     \
    } while (0)

/* Defines the by-name parameter functions of one public handle type:
 * gj_<obj>_errmsg, _set, _get, _set_text, _get_text, _param_count,
 * _param_name, _param_bounds, _param_doc, _param_info, _param_choice (eleven
 * in all). The handle struct must begin with
 * a gj_object named `base`. */
/* The by-name functions other than the two setters: for a handle whose
 * setters guard some parameters (e.g. frozen once a run has started). */
#define GJ_DEFINE_OBJECT_QUERIES(prefix, type)                                \
    GJ_API const char *prefix##_errmsg(const type *h)                         \
    { return h ? gj_object_errmsg(&h->base) : "handle is NULL"; }             \
    GJ_API gj_status prefix##_get(const type *h, const char *name, double *value)   \
    { GJ_OUT_NAN(value); GJ_CHECK_HANDLE(h); return gj_object_get(&h->base, name, value); } \
    GJ_API gj_status prefix##_get_text(const type *h, const char *name, char *buf, size_t size) \
    {                                                                         \
        GJ_OUT_TEXT(buf, size);                                               \
        GJ_CHECK_HANDLE(h);                                                   \
        return gj_object_get_text(&h->base, name, buf, size);                 \
    }                                                                         \
    GJ_API gj_status prefix##_param_count(const type *h, size_t *count)             \
    { GJ_OUT_ZERO(count); GJ_CHECK_HANDLE(h); return gj_object_param_count(&h->base, count); } \
    GJ_API gj_status prefix##_param_name(const type *h, size_t index, const char **name) \
    {                                                                         \
        if (name != NULL) *name = NULL;                                       \
        GJ_CHECK_HANDLE(h);                                                   \
        return gj_object_param_name(&h->base, index, name);                   \
    }                                                                         \
    GJ_API gj_status prefix##_param_bounds(const type *h, const char *name, double *lo, double *hi) \
    {                                                                         \
        GJ_OUT_NAN(lo);                                                       \
        GJ_OUT_NAN(hi);                                                       \
        GJ_CHECK_HANDLE(h);                                                   \
        return gj_object_param_bounds(&h->base, name, lo, hi);                \
    }                                                                         \
    GJ_API gj_status prefix##_param_doc(const type *h, const char *name, const char **doc) \
    {                                                                         \
        if (doc != NULL) *doc = NULL;                                         \
        GJ_CHECK_HANDLE(h);                                                   \
        return gj_object_param_doc(&h->base, name, doc);                      \
    }                                                                         \
    GJ_API gj_status prefix##_param_info(const type *h, const char *name, int *kind,   \
                                         int *lo_open, int *hi_open)             \
    {                                                                         \
        if (kind != NULL) *kind = -1;                                         \
        GJ_OUT_ZERO(lo_open);                                                 \
        GJ_OUT_ZERO(hi_open);                                                 \
        GJ_CHECK_HANDLE(h);                                                   \
        return gj_object_param_info(&h->base, name, kind, lo_open, hi_open);  \
    }                                                                         \
    GJ_API gj_status prefix##_param_choice(const type *h, const char *name, size_t index, \
                                           const char **choice)                  \
    {                                                                         \
        if (choice != NULL) *choice = NULL;                                   \
        GJ_CHECK_HANDLE(h);                                                   \
        return gj_object_param_choice(&h->base, name, index, choice);         \
    }

#define GJ_DEFINE_OBJECT_API(prefix, type)                                    \
    GJ_DEFINE_OBJECT_QUERIES(prefix, type)                                    \
    GJ_API gj_status prefix##_set(type *h, const char *name, double value)    \
    { GJ_CHECK_HANDLE(h); return gj_object_set(&h->base, name, value); } \
    GJ_API gj_status prefix##_set_text(type *h, const char *name, const char *text) \
    { GJ_CHECK_HANDLE(h); return gj_object_set_text(&h->base, name, text); }

/* The two setters of a handle whose parameters freeze once it has started:
 * check(h, name, value) says whether the change is allowed (gj_object_check_frozen()). */
#define GJ_DEFINE_FROZEN_SETTERS(prefix, type, check)                         \
    GJ_API gj_status prefix##_set(type *h, const char *name, double value)    \
    {                                                                         \
        GJ_CHECK_HANDLE(h);                                                   \
        gj_status st_ = check(h, name, value);                                \
        return st_ != GJ_OK ? st_ : gj_object_set(&h->base, name, value);     \
    }                                                                         \
    GJ_API gj_status prefix##_set_text(type *h, const char *name, const char *text) \
    {                                                                         \
        GJ_CHECK_HANDLE(h);                                                   \
        double v_;                                                            \
        gj_status st_ = gj_object_text_value(&h->base, name, text, &v_);      \
        if (st_ == GJ_OK) st_ = check(h, name, v_);                           \
        return st_ != GJ_OK ? st_ : gj_object_set_text(&h->base, name, text); \
    }

/* Shorthand for the parameter value stored at desc->offset in obj. */
#define GJ_PARAM_SLOT(obj, desc) ((double *)((char *)(obj) + (desc)->offset))

#endif

/* The base of every handle: last-error message and by-name parameters. */
#include "base/object.h"

#include <errno.h>
#include <locale.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int gj_c_numeric_enter(gj_c_numeric *s)
{
    s->c = newlocale(LC_NUMERIC_MASK, "C", (locale_t)0);
    if (s->c == (locale_t)0) return -1;
    s->previous = uselocale(s->c);
    return 0;
}

void gj_c_numeric_leave(gj_c_numeric *s)
{
    if (s->c == (locale_t)0) return;
    uselocale(s->previous);
    freelocale(s->c);
    s->c = (locale_t)0;
}

const char *gj_fmt(char *buf, double v)
{
    if (isnan(v)) { /* one spelling, whatever the sign bit */
        memcpy(buf, "nan", 4);
        return buf;
    }
    gj_c_numeric loc;
    gj_c_numeric_enter(&loc);
    int prec = 1;
    for (; prec < 17; prec++) {
        snprintf(buf, 32, "%.*g", prec, v);
        if (isnan(v) || strtod(buf, NULL) == v) break;
    }
    /* Whole numbers below 1e17 keep all their integer digits: "-200", not
     * "-2e+02". */
    double mag = fabs(v);
    if (mag >= 10.0 && mag < 1e17) {
        int int_digits = (int)floor(log10(mag)) + 1;
        if (int_digits > prec) prec = int_digits;
    }
    snprintf(buf, 32, "%.*g", prec, v);
    gj_c_numeric_leave(&loc);
    return buf;
}

gj_status gj_fail(const gj_object *obj, gj_status status, const char *fmt, ...)
{
    if (obj != NULL) {
        /* The message is what a failing const call (a reader) may write:
         * every handle is allocated by its _create, never a const object,
         * so the cast is defined. */
        gj_object *o = (gj_object *)obj;
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(o->errmsg, sizeof o->errmsg, fmt, ap);
        va_end(ap);
    }
    return status;
}

void gj_object_init(gj_object *obj, const gj_param_table *table)
{
    obj->errmsg[0] = '\0';
    obj->table = table;
    if (table == NULL) return;
    for (size_t i = 0; i < table->count; i++)
        *GJ_PARAM_SLOT(obj, &table->params[i]) = table->params[i].default_value;
}

const char *gj_object_errmsg(const gj_object *obj)
{
    return obj->errmsg;
}

static const gj_param_desc *find_param(const gj_object *obj, const char *name)
{
    if (obj->table == NULL) return NULL;
    for (size_t i = 0; i < obj->table->count; i++)
        if (strcmp(obj->table->params[i].name, name) == 0)
            return &obj->table->params[i];
    return NULL;
}

static gj_status lookup(const gj_object *obj, const char *name, const gj_param_desc **out)
{
    GJ_CHECK_PTR(obj, name);
    *out = find_param(obj, name);
    if (*out == NULL)
        return gj_fail(obj, GJ_ERR_UNKNOWN_PARAM, "no parameter named '%.64s'", name);
    return GJ_OK;
}

static size_t choice_count(const gj_param_desc *d)
{
    size_t n = 0;
    while (d->choices[n] != NULL) n++;
    return n;
}

/* Formats a bound as a mathematician writes the interval. */
static void describe_interval(const gj_param_desc *d, char *buf, size_t size)
{
    snprintf(buf, size, "%c%s, %s%c", d->lo_open ? '(' : '[', GJ_NUM(d->lo), GJ_NUM(d->hi),
             d->hi_open ? ')' : ']');
}

static gj_status check_value(gj_object *obj, const gj_param_desc *d, double value)
{
    char interval[96];
    if (isnan(value))
        return gj_fail(obj, GJ_ERR_INVALID, "%s must be a number, got nan", d->name);
    if (d->kind == GJ_PARAM_CHOICE) {
        size_t n = choice_count(d);
        if (value < 0 || value >= (double)n || value != floor(value))
            return gj_fail(obj, GJ_ERR_INVALID, "%s must be a choice index in [0, %zu], got %s",
                           d->name, n - 1, GJ_NUM(value));
        return GJ_OK;
    }
    int below = d->lo_open ? !(value > d->lo) : !(value >= d->lo);
    int above = d->hi_open ? !(value < d->hi) : !(value <= d->hi);
    if (below || above) {
        describe_interval(d, interval, sizeof interval);
        return gj_fail(obj, GJ_ERR_INVALID, "%s must be in %s, got %s", d->name, interval, GJ_NUM(value));
    }
    if (d->kind == GJ_PARAM_INT && value != floor(value))
        return gj_fail(obj, GJ_ERR_INVALID, "%s must be an integer, got %s", d->name, GJ_NUM(value));
    return GJ_OK;
}

gj_status gj_object_set(gj_object *obj, const char *name, double value)
{
    const gj_param_desc *d;
    gj_status st = lookup(obj, name, &d);
    if (st != GJ_OK) return st;
    st = check_value(obj, d, value);
    if (st != GJ_OK) return st;
    *GJ_PARAM_SLOT(obj, d) = value;
    return GJ_OK;
}

gj_status gj_object_get(const gj_object *obj, const char *name, double *value)
{
    const gj_param_desc *d;
    gj_status st = lookup(obj, name, &d);
    if (st != GJ_OK) return st;
    GJ_CHECK_PTR(obj, value);
    *value = *GJ_PARAM_SLOT(obj, d);
    return GJ_OK;
}

int gj_parse_real(const char *text, double *out)
{
    char *end;
    while (*text == ' ' || *text == '\t') text++;
    if (*text == '\0') return -1;
    gj_c_numeric loc;
    if (gj_c_numeric_enter(&loc) != 0) return -1;
    errno = 0;
    double v = strtod(text, &end);
    int overflow = errno == ERANGE && isinf(v);
    gj_c_numeric_leave(&loc);
    if (end == text) return -1;
    while (*end == ' ' || *end == '\t') end++;
    if (*end != '\0' || isnan(v)) return -1;
    /* strtod reports overflow with ERANGE and +-HUGE_VAL; a literal "inf" is
     * fine, "1e999" is not what the caller meant. Underflow to a subnormal or
     * zero is accepted. */
    if (overflow) return -1;
    *out = v;
    return 0;
}

gj_status gj_object_set_text(gj_object *obj, const char *name, const char *text)
{
    const gj_param_desc *d;
    gj_status st = lookup(obj, name, &d);
    if (st != GJ_OK) return st;
    GJ_CHECK_PTR(obj, text);
    double value;
    if (d->kind == GJ_PARAM_CHOICE) {
        for (size_t i = 0; d->choices[i] != NULL; i++)
            if (strcmp(d->choices[i], text) == 0)
                return gj_object_set(obj, name, (double)i);
        char names[160] = "";
        size_t used = 0;
        for (size_t i = 0; d->choices[i] != NULL && used < sizeof names; i++)
            used += (size_t)snprintf(names + used, sizeof names - used, "%s%s", i ? ", " : "",
                                     d->choices[i]);
        return gj_fail(obj, GJ_ERR_PARSE, "%s must be one of %s, got '%.64s'", d->name, names, text);
    }
    if (gj_parse_real(text, &value) != 0)
        return gj_fail(obj, GJ_ERR_PARSE, "%s: cannot read '%.64s' as a number", d->name, text);
    return gj_object_set(obj, name, value);
}

gj_status gj_object_get_text(const gj_object *obj, const char *name, char *buf, size_t size)
{
    const gj_param_desc *d;
    gj_status st = lookup(obj, name, &d);
    if (st != GJ_OK) return st;
    GJ_CHECK_PTR(obj, buf);
    double v = *GJ_PARAM_SLOT(obj, d);
    char tmp[64];
    if (d->kind == GJ_PARAM_CHOICE)
        snprintf(tmp, sizeof tmp, "%s", d->choices[(size_t)v]);
    else
        gj_fmt(tmp, v);
    size_t need = strlen(tmp) + 1;
    if (size < need)
        return gj_fail(obj, GJ_ERR_SIZE, "buffer of %zu bytes is too small for %s (needs %zu)",
                       size, d->name, need);
    memcpy(buf, tmp, need);
    return GJ_OK;
}

gj_status gj_object_param_count(const gj_object *obj, size_t *count)
{
    GJ_CHECK_PTR(obj, count);
    *count = obj->table ? obj->table->count : 0;
    return GJ_OK;
}

gj_status gj_object_param_name(const gj_object *obj, size_t index, const char **name)
{
    GJ_CHECK_PTR(obj, name);
    size_t n = obj->table ? obj->table->count : 0;
    if (index >= n)
        return gj_fail(obj, GJ_ERR_RANGE, "parameter index %zu is past the last (%zu parameters)",
                       index, n);
    *name = obj->table->params[index].name;
    return GJ_OK;
}

gj_status gj_object_param_bounds(const gj_object *obj, const char *name, double *lo, double *hi)
{
    const gj_param_desc *d;
    gj_status st = lookup(obj, name, &d);
    if (st != GJ_OK) return st;
    GJ_CHECK_PTR(obj, lo);
    GJ_CHECK_PTR(obj, hi);
    if (d->kind == GJ_PARAM_CHOICE) {
        *lo = 0;
        *hi = (double)(choice_count(d) - 1);
    } else {
        *lo = d->lo;
        *hi = d->hi;
    }
    return GJ_OK;
}

gj_status gj_object_param_doc(const gj_object *obj, const char *name, const char **doc)
{
    const gj_param_desc *d;
    gj_status st = lookup(obj, name, &d);
    if (st != GJ_OK) return st;
    GJ_CHECK_PTR(obj, doc);
    *doc = d->doc;
    return GJ_OK;
}

gj_status gj_object_param_info(const gj_object *obj, const char *name, int *kind, int *lo_open,
                               int *hi_open)
{
    const gj_param_desc *d;
    gj_status st = lookup(obj, name, &d);
    if (st != GJ_OK) return st;
    GJ_CHECK_PTR(obj, kind);
    *kind = d->kind == GJ_PARAM_REAL    ? GJ_PARAM_KIND_REAL
            : d->kind == GJ_PARAM_INT ? GJ_PARAM_KIND_INTEGER
                                      : GJ_PARAM_KIND_CHOICE;
    /* Choice indices are a closed range; lo_open/hi_open may be NULL. */
    int choice = d->kind == GJ_PARAM_CHOICE;
    if (lo_open != NULL) *lo_open = choice ? 0 : d->lo_open;
    if (hi_open != NULL) *hi_open = choice ? 0 : d->hi_open;
    return GJ_OK;
}

gj_status gj_object_param_choice(const gj_object *obj, const char *name, size_t index,
                                 const char **choice)
{
    const gj_param_desc *d;
    gj_status st = lookup(obj, name, &d);
    if (st != GJ_OK) return st;
    GJ_CHECK_PTR(obj, choice);
    if (d->kind != GJ_PARAM_CHOICE)
        return gj_fail(obj, GJ_ERR_STATE, "%s is not a choice parameter", d->name);
    size_t n = choice_count(d);
    if (index >= n)
        return gj_fail(obj, GJ_ERR_RANGE, "%s: choice index %zu is past the last (%zu choices)",
                       d->name, index, n);
    *choice = d->choices[index];
    return GJ_OK;
}

gj_status gj_object_text_value(gj_object *obj, const char *name, const char *text, double *value)
{
    const gj_param_desc *d;
    gj_status st = lookup(obj, name, &d);
    if (st != GJ_OK) return st;
    GJ_CHECK_PTR(obj, text);
    if (d->kind == GJ_PARAM_CHOICE) {
        for (size_t i = 0; d->choices[i] != NULL; i++)
            if (strcmp(d->choices[i], text) == 0) {
                *value = (double)i;
                return GJ_OK;
            }
        return gj_object_set_text(obj, name, text); /* its message for an unknown choice */
    }
    if (gj_parse_real(text, value) != 0) return gj_object_set_text(obj, name, text);
    return GJ_OK;
}

gj_status gj_object_check_frozen(gj_object *obj, const char *name, double value, int frozen,
                                 const char *state, const char *remedy)
{
    double current = 0.0;
    if (!frozen || name == NULL || isnan(value) || find_param(obj, name) == NULL) return GJ_OK;
    gj_object_get(obj, name, &current);
    if (value == current) return GJ_OK;
    return gj_fail(obj, GJ_ERR_STATE, "%s cannot change once %s (%s = %s): %s %s", name, state,
                   name, GJ_NUM(current), remedy, GJ_NUM(value));
}

/* Base API: status strings, versions, the by-name parameter machinery. */
#include "gj_test.h"
#include <granjet/granjet.h>
#include <locale.h>
#include <stdlib.h>

static void strerror_covers_codes(void **state)
{
    (void)state;
    const int codes[] = {GJ_OK, GJ_ERR_NULL, GJ_ERR_INVALID, GJ_ERR_NOMEM, GJ_ERR_SIZE,
                         GJ_ERR_UNKNOWN_PARAM, GJ_ERR_STATE, GJ_ERR_NUMERIC, GJ_ERR_RANGE,
                         GJ_ERR_PARSE, GJ_ERR_IO};
    for (size_t i = 0; i < sizeof codes / sizeof codes[0]; i++) {
        const char *s = gj_strerror(codes[i]);
        assert_non_null(s);
        assert_string_not_equal(s, "unknown status code");
        for (size_t j = 0; j < i; j++) assert_string_not_equal(s, gj_strerror(codes[j]));
    }
    assert_string_equal(gj_strerror(-9999), "unknown status code");
    assert_string_equal(gj_status_name(GJ_OK), "GJ_OK");
    assert_string_equal(gj_status_name(GJ_ERR_INVALID), "GJ_ERR_INVALID");
    assert_string_equal(gj_status_name(GJ_ERR_PARSE), "GJ_ERR_PARSE");
    assert_string_equal(gj_status_name(GJ_ERR_IO), "GJ_ERR_IO");
    assert_int_equal(GJ_ERR_IO, -10); /* frozen */
    for (size_t i = 0; i < sizeof codes / sizeof codes[0]; i++)
        assert_non_null(gj_status_name(codes[i]));
    assert_null(gj_status_name(-9999));
    assert_string_equal(gj_strerror(42), "unknown status code");
}

static void version_matches_headers(void **state)
{
    (void)state;
    char expect[32];
    snprintf(expect, sizeof expect, "%d.%d.%d", GJ_VERSION_MAJOR, GJ_VERSION_MINOR,
             GJ_VERSION_PATCH);
    assert_string_equal(gj_version_string(), expect);
    assert_string_equal(gj_version_string(), GJ_VERSION_STRING);
    assert_string_equal(gj_version_string(), GJ_TEST_PROJECT_VERSION);
    assert_int_equal(gj_version_number(), GJ_VERSION_NUMBER);
    assert_int_equal(gj_version_number(),
                     GJ_VERSION_MAJOR * 10000 + GJ_VERSION_MINOR * 100 + GJ_VERSION_PATCH);
}

static void params_by_name(void **state)
{
    (void)state;
    gj_pb *pb = NULL;
    assert_int_equal(gj_pb_create(&pb), GJ_OK);
    double v = 0;
    assert_int_equal(gj_pb_get(pb, "lambda", &v), GJ_OK);
    assert_true(v == 2.1);
    assert_int_equal(gj_pb_set(pb, "lambda", 3.5), GJ_OK);
    assert_int_equal(gj_pb_get(pb, "lambda", &v), GJ_OK);
    assert_true(v == 3.5);

    /* Out of bounds: refused, value unchanged, message names value and bound. */
    gj_assert_fails(gj_pb_set(pb, "lambda", 1.5), GJ_ERR_INVALID, gj_pb_errmsg(pb), "1.5");
    assert_non_null(strstr(gj_pb_errmsg(pb), "lambda must be in [2, inf]"));
    assert_int_equal(gj_pb_get(pb, "lambda", &v), GJ_OK);
    assert_true(v == 3.5);
    gj_assert_fails(gj_pb_set(pb, "lambda", NAN), GJ_ERR_INVALID, gj_pb_errmsg(pb), "got nan");
    gj_assert_fails(gj_pb_set(pb, "lambda", -NAN), GJ_ERR_INVALID, gj_pb_errmsg(pb), "got nan");
    gj_assert_fails(gj_pb_set(pb, "r_min", 0.0), GJ_ERR_INVALID, gj_pb_errmsg(pb), "(0, inf)");
    gj_assert_fails(gj_pb_set(pb, "lamda", 2.0), GJ_ERR_UNKNOWN_PARAM, gj_pb_errmsg(pb), "lamda");
    gj_assert_fails(gj_pb_get(pb, "nope", &v), GJ_ERR_UNKNOWN_PARAM, gj_pb_errmsg(pb), "nope");
    gj_assert_fails(gj_pb_set(pb, NULL, 2.0), GJ_ERR_NULL, gj_pb_errmsg(pb), "name");
    gj_assert_fails(gj_pb_get(pb, "lambda", NULL), GJ_ERR_NULL, gj_pb_errmsg(pb), "value");

    /* Text values: numbers, inf; junk refused. */
    assert_int_equal(gj_pb_set_text(pb, "lambda", "inf"), GJ_OK);
    assert_int_equal(gj_pb_get(pb, "lambda", &v), GJ_OK);
    assert_true(isinf(v));
    assert_int_equal(gj_pb_set_text(pb, "lambda", " 2.25 "), GJ_OK);
    char buf[64];
    assert_int_equal(gj_pb_get_text(pb, "lambda", buf, sizeof buf), GJ_OK);
    assert_string_equal(buf, "2.25");
    gj_assert_fails(gj_pb_get_text(pb, "lambda", buf, 3), GJ_ERR_SIZE, gj_pb_errmsg(pb), "small");
    gj_assert_fails(gj_pb_set_text(pb, "lambda", "2.1x"), GJ_ERR_PARSE, gj_pb_errmsg(pb), "2.1x");
    gj_assert_fails(gj_pb_set_text(pb, "lambda", ""), GJ_ERR_PARSE, gj_pb_errmsg(pb), "lambda");
    gj_assert_fails(gj_pb_set_text(pb, "lambda", "nan"), GJ_ERR_PARSE, gj_pb_errmsg(pb), "nan");
    gj_assert_fails(gj_pb_set_text(pb, "lambda", "1e999"), GJ_ERR_PARSE, gj_pb_errmsg(pb), "1e999");
    gj_assert_fails(gj_pb_set_text(pb, "lambda", "1.0"), GJ_ERR_INVALID, gj_pb_errmsg(pb), "1");

    /* Enumeration and metadata. */
    size_t n = 0;
    assert_int_equal(gj_pb_param_count(pb, &n), GJ_OK);
    assert_int_equal(n, 4);
    for (size_t i = 0; i < n; i++) {
        const char *name = NULL, *doc = NULL;
        double lo, hi;
        assert_int_equal(gj_pb_param_name(pb, i, &name), GJ_OK);
        assert_int_equal(gj_pb_param_bounds(pb, name, &lo, &hi), GJ_OK);
        assert_true(lo <= hi);
        assert_int_equal(gj_pb_param_doc(pb, name, &doc), GJ_OK);
        assert_true(strlen(doc) > 10);
    }
    const char *name;
    gj_assert_fails(gj_pb_param_name(pb, n, &name), GJ_ERR_RANGE, gj_pb_errmsg(pb), "index 4");
    double lo, hi;
    assert_int_equal(gj_pb_param_bounds(pb, "lambda", &lo, &hi), GJ_OK);
    assert_true(lo == 2.0 && isinf(hi));

    /* NULL handles: error code, never a crash. */
    assert_int_equal(gj_pb_set(NULL, "lambda", 2.0), GJ_ERR_NULL);
    assert_int_equal(gj_pb_get(NULL, "lambda", &v), GJ_ERR_NULL);
    assert_int_equal(gj_pb_param_count(NULL, &n), GJ_ERR_NULL);
    assert_string_equal(gj_pb_errmsg(NULL), "handle is NULL");
    assert_int_equal(gj_pb_create(NULL), GJ_ERR_NULL);
    gj_pb_destroy(NULL);
    gj_pb_destroy(pb);
}

/* Every handle type offers the same by-name functions; drive all of them
 * through one table so that a new handle cannot skip a check. */
typedef struct {
    const char *type;
    gj_status (*create)(void **);
    void (*destroy)(void *);
    const char *(*errmsg)(const void *);
    gj_status (*set)(void *, const char *, double);
    gj_status (*get)(void *, const char *, double *);
    gj_status (*set_text)(void *, const char *, const char *);
    gj_status (*get_text)(void *, const char *, char *, size_t);
    gj_status (*count)(void *, size_t *);
    gj_status (*name)(void *, size_t, const char **);
    gj_status (*bounds)(void *, const char *, double *, double *);
    gj_status (*doc)(void *, const char *, const char **);
    gj_status (*info)(void *, const char *, int *, int *, int *);
    gj_status (*choice)(void *, const char *, size_t, const char **);
} handle_api;

/* Typed wrappers (no calls through mismatched function pointer types). */
#define HANDLE_WRAPPERS(t)                                                                      \
    static gj_status t##_w_create(void **h) { return gj_##t##_create((gj_##t **)h); }           \
    static void t##_w_destroy(void *h) { gj_##t##_destroy(h); }                                 \
    static const char *t##_w_errmsg(const void *h) { return gj_##t##_errmsg(h); }               \
    static gj_status t##_w_set(void *h, const char *n, double v) { return gj_##t##_set(h, n, v); } \
    static gj_status t##_w_get(void *h, const char *n, double *v) { return gj_##t##_get(h, n, v); } \
    static gj_status t##_w_set_text(void *h, const char *n, const char *v)                      \
    { return gj_##t##_set_text(h, n, v); }                                                      \
    static gj_status t##_w_get_text(void *h, const char *n, char *b, size_t s)                  \
    { return gj_##t##_get_text(h, n, b, s); }                                                   \
    static gj_status t##_w_count(void *h, size_t *c) { return gj_##t##_param_count(h, c); }     \
    static gj_status t##_w_name(void *h, size_t i, const char **n)                              \
    { return gj_##t##_param_name(h, i, n); }                                                    \
    static gj_status t##_w_bounds(void *h, const char *n, double *lo, double *hi)               \
    { return gj_##t##_param_bounds(h, n, lo, hi); }                                             \
    static gj_status t##_w_doc(void *h, const char *n, const char **d)                          \
    { return gj_##t##_param_doc(h, n, d); }                                                     \
    static gj_status t##_w_info(void *h, const char *n, int *k, int *lo, int *hi)               \
    { return gj_##t##_param_info(h, n, k, lo, hi); }                                            \
    static gj_status t##_w_choice(void *h, const char *n, size_t i, const char **c)             \
    { return gj_##t##_param_choice(h, n, i, c); }

HANDLE_WRAPPERS(pb)
HANDLE_WRAPPERS(dissipation)
HANDLE_WRAPPERS(euler)
HANDLE_WRAPPERS(cone)
HANDLE_WRAPPERS(field)
HANDLE_WRAPPERS(fit)
HANDLE_WRAPPERS(grains)
HANDLE_WRAPPERS(target)
HANDLE_WRAPPERS(stepper)
HANDLE_WRAPPERS(boundary)
HANDLE_WRAPPERS(jet)
HANDLE_WRAPPERS(vtk)
HANDLE_WRAPPERS(pvd)

#define HANDLE_API(t)                                                                           \
    {#t, t##_w_create, t##_w_destroy, t##_w_errmsg, t##_w_set, t##_w_get, t##_w_set_text,      \
     t##_w_get_text, t##_w_count, t##_w_name, t##_w_bounds, t##_w_doc, t##_w_info,          \
     t##_w_choice}

static void every_handle_by_name(void **state)
{
    (void)state;
    const handle_api apis[] = {HANDLE_API(pb), HANDLE_API(dissipation), HANDLE_API(euler),
                               HANDLE_API(cone), HANDLE_API(field), HANDLE_API(fit),
                               HANDLE_API(grains), HANDLE_API(target), HANDLE_API(stepper), HANDLE_API(boundary),
                               HANDLE_API(jet), HANDLE_API(vtk), HANDLE_API(pvd)};
    for (size_t a = 0; a < sizeof apis / sizeof apis[0]; a++) {
        const handle_api *api = &apis[a];
        void *h = NULL;
        double v, lo, hi;
        char buf[64];
        const char *text;
        size_t n = 0;
        print_message("handle %s\n", api->type);
        assert_int_equal(api->create(&h), GJ_OK);
        assert_non_null(h);
        assert_int_equal(api->create(NULL), GJ_ERR_NULL);
        /* NULL handle: an error code from every function, never a crash. */
        assert_int_equal(api->set(NULL, "x", 1.0), GJ_ERR_NULL);
        assert_int_equal(api->get(NULL, "x", &v), GJ_ERR_NULL);
        assert_int_equal(api->set_text(NULL, "x", "1"), GJ_ERR_NULL);
        assert_int_equal(api->get_text(NULL, "x", buf, sizeof buf), GJ_ERR_NULL);
        assert_int_equal(api->count(NULL, &n), GJ_ERR_NULL);
        assert_int_equal(api->name(NULL, 0, &text), GJ_ERR_NULL);
        assert_int_equal(api->bounds(NULL, "x", &lo, &hi), GJ_ERR_NULL);
        assert_int_equal(api->doc(NULL, "x", &text), GJ_ERR_NULL);
        assert_int_equal(api->info(NULL, "x", NULL, NULL, NULL), GJ_ERR_NULL);
        assert_int_equal(api->choice(NULL, "x", 0, &text), GJ_ERR_NULL);
        assert_string_equal(api->errmsg(NULL), "handle is NULL");
        /* Unknown names and NULL arguments. */
        gj_assert_fails(api->set(h, "no_such", 1.0), GJ_ERR_UNKNOWN_PARAM, api->errmsg(h), "no_such");
        gj_assert_fails(api->get(h, "no_such", &v), GJ_ERR_UNKNOWN_PARAM, api->errmsg(h), "no_such");
        gj_assert_fails(api->set_text(h, "no_such", "1"), GJ_ERR_UNKNOWN_PARAM, api->errmsg(h), "no_such");
        gj_assert_fails(api->bounds(h, "no_such", &lo, &hi), GJ_ERR_UNKNOWN_PARAM, api->errmsg(h), "no_such");
        gj_assert_fails(api->doc(h, "no_such", &text), GJ_ERR_UNKNOWN_PARAM, api->errmsg(h), "no_such");
        gj_assert_fails(api->set(h, NULL, 1.0), GJ_ERR_NULL, api->errmsg(h), "name");
        gj_assert_fails(api->count(h, NULL), GJ_ERR_NULL, api->errmsg(h), "count");
        /* Every parameter: described, default within its bounds, round trips
         * through text bit for bit, refuses NaN and values past its bounds. */
        assert_int_equal(api->count(h, &n), GJ_OK);
        assert_true(n >= 1);
        for (size_t i = 0; i < n; i++) {
            const char *name, *doc;
            assert_int_equal(api->name(h, i, &name), GJ_OK);
            assert_int_equal(api->doc(h, name, &doc), GJ_OK);
            assert_true(strlen(doc) >= 10);
            assert_int_equal(api->bounds(h, name, &lo, &hi), GJ_OK);
            assert_true(lo <= hi);
            double def, back;
            assert_int_equal(api->get(h, name, &def), GJ_OK);
            assert_true(def >= lo && def <= hi);
            assert_int_equal(api->set(h, name, def), GJ_OK);
            assert_int_equal(api->get_text(h, name, buf, sizeof buf), GJ_OK);
            assert_int_equal(api->set_text(h, name, buf), GJ_OK);
            assert_int_equal(api->get(h, name, &back), GJ_OK);
            assert_memory_equal(&def, &back, sizeof def);
            gj_assert_fails(api->set(h, name, NAN), GJ_ERR_INVALID, api->errmsg(h), name);
            if (isfinite(hi)) gj_assert_fails(api->set(h, name, hi + 1.0), GJ_ERR_INVALID, api->errmsg(h), name);
            if (isfinite(lo)) gj_assert_fails(api->set(h, name, lo - 1.0), GJ_ERR_INVALID, api->errmsg(h), name);
            assert_int_equal(api->get(h, name, &back), GJ_OK);
            assert_memory_equal(&def, &back, sizeof def); /* unchanged by the failures */
            /* Kind and open ends agree with what set() accepts. */
            int kind = -1, lo_open = -1, hi_open = -1;
            assert_int_equal(api->info(h, name, &kind, &lo_open, &hi_open), GJ_OK);
            assert_true(kind >= GJ_PARAM_KIND_REAL && kind <= GJ_PARAM_KIND_CHOICE);
            if (isfinite(lo)) assert_int_equal(api->set(h, name, lo) == GJ_OK, !lo_open);
            if (isfinite(hi)) assert_int_equal(api->set(h, name, hi) == GJ_OK, !hi_open);
            if (kind == GJ_PARAM_KIND_INTEGER || kind == GJ_PARAM_KIND_CHOICE)
                gj_assert_fails(api->set(h, name, lo + 0.5), GJ_ERR_INVALID, api->errmsg(h), name);
            if (kind == GJ_PARAM_KIND_CHOICE) {
                /* Every choice name sets its index; the list ends at hi. */
                for (size_t c = 0; c <= (size_t)hi; c++) {
                    const char *choice;
                    assert_int_equal(api->choice(h, name, c, &choice), GJ_OK);
                    assert_int_equal(api->set_text(h, name, choice), GJ_OK);
                    assert_int_equal(api->get(h, name, &back), GJ_OK);
                    assert_true(back == (double)c);
                }
                gj_assert_fails(api->choice(h, name, (size_t)hi + 1, &text), GJ_ERR_RANGE, api->errmsg(h), "past the last");
            } else {
                gj_assert_fails(api->choice(h, name, 0, &text), GJ_ERR_STATE, api->errmsg(h), "not a choice");
            }
            assert_int_equal(api->set(h, name, def), GJ_OK);
        }
        gj_assert_fails(api->name(h, n, &text), GJ_ERR_RANGE, api->errmsg(h), "past the last");
        api->destroy(h);
        api->destroy(NULL);
    }
}

/* A host process in a comma-decimal locale: text values still use '.'. */
static void numbers_ignore_host_locale(void **state)
{
    (void)state;
    const char *name = getenv("GJ_TEST_LOCALE");
    assert_non_null(name); /* run through with_comma_locale.sh */
    assert_non_null(setlocale(LC_ALL, name));
    char probe[16];
    snprintf(probe, sizeof probe, "%.1f", 0.5);
    assert_string_equal(probe, "0,5"); /* the locale really is active */
    gj_pb *pb = NULL;
    assert_int_equal(gj_pb_create(&pb), GJ_OK);
    assert_int_equal(gj_pb_set_text(pb, "lambda", "2.5"), GJ_OK);
    char buf[32];
    assert_int_equal(gj_pb_get_text(pb, "lambda", buf, sizeof buf), GJ_OK);
    assert_string_equal(buf, "2.5");
    gj_assert_fails(gj_pb_set_text(pb, "lambda", "2,5"), GJ_ERR_PARSE, gj_pb_errmsg(pb), "2,5");
    gj_assert_fails(gj_pb_set(pb, "lambda", 1.25), GJ_ERR_INVALID, gj_pb_errmsg(pb), "got 1.25");
    gj_pb_destroy(pb);
    setlocale(LC_ALL, "C");
}

static const struct CMUnitTest locale_tests[] = {
    cmocka_unit_test(numbers_ignore_host_locale),
};

static const struct CMUnitTest status_tests[] = {
    cmocka_unit_test(strerror_covers_codes),
    cmocka_unit_test(version_matches_headers),
};
static const struct CMUnitTest params_tests[] = {
    cmocka_unit_test(params_by_name),
    cmocka_unit_test(every_handle_by_name),
};

GJ_TEST_MAIN(GJ_GROUP("status", status_tests), GJ_GROUP("params", params_tests),
             GJ_GROUP("locale", locale_tests))

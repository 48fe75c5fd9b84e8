/* libFuzzer target: the by-name parameter parser of every handle type
 * (tools/fuzz.sh builds and runs it).
 *
 * Input: a selector byte (the handle type, and whether the jet and the
 * field have started, which freezes some of their parameters), a size byte
 * for the text buffers, then NUL-separated name/text pairs. Each pair goes
 * through gj_<type>_set_text(), and the queries run on the name. Properties
 * checked (abort on violation):
 * - nothing crashes or reads out of bounds, whatever the bytes;
 * - every failure leaves a message and the parameter's value unchanged;
 * - after a successful set_text, get_text gives text that set_text takes
 *   back to the same value (bit for bit), and get agrees;
 * - get_text into a buffer too small fails with GJ_ERR_SIZE, never writes
 *   past it (ASan sees the buffer's exact size). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <granjet/granjet.h>

#define FUZZ_CHECK(cond, ...)                                                 \
    do {                                                                      \
        if (!(cond)) {                                                        \
            fprintf(stderr, "fuzz_params: " __VA_ARGS__);                     \
            fprintf(stderr, "\n");                                            \
            abort();                                                          \
        }                                                                     \
    } while (0)

/* The by-name functions of one handle type, on void * (one adapter per
 * type: calling a function through another function type is undefined). */
typedef struct {
    const char *type;
    void *(*create)(void);
    void (*destroy)(void *);
    gj_status (*set_text)(void *, const char *, const char *);
    gj_status (*get_text)(void *, const char *, char *, size_t);
    gj_status (*get)(void *, const char *, double *);
    gj_status (*param_bounds)(void *, const char *, double *, double *);
    gj_status (*param_doc)(void *, const char *, const char **);
    gj_status (*param_info)(void *, const char *, int *, int *, int *);
    gj_status (*param_choice)(void *, const char *, size_t, const char **);
    const char *(*errmsg)(const void *);
} api;

#define ADAPT(T)                                                                               \
    static void *T##_new(void)                                                                 \
    {                                                                                          \
        gj_##T *h = NULL;                                                                      \
        FUZZ_CHECK(gj_##T##_create(&h) == GJ_OK, "create " #T);                                \
        return h;                                                                              \
    }                                                                                          \
    static void T##_free(void *h) { gj_##T##_destroy(h); }                                     \
    static gj_status T##_set_text(void *h, const char *n, const char *t)                       \
    { return gj_##T##_set_text(h, n, t); }                                                     \
    static gj_status T##_get_text(void *h, const char *n, char *b, size_t s)                   \
    { return gj_##T##_get_text(h, n, b, s); }                                                  \
    static gj_status T##_get(void *h, const char *n, double *v) { return gj_##T##_get(h, n, v); } \
    static gj_status T##_bounds(void *h, const char *n, double *lo, double *hi)                \
    { return gj_##T##_param_bounds(h, n, lo, hi); }                                            \
    static gj_status T##_doc(void *h, const char *n, const char **d)                           \
    { return gj_##T##_param_doc(h, n, d); }                                                    \
    static gj_status T##_info(void *h, const char *n, int *k, int *lo, int *hi)                \
    { return gj_##T##_param_info(h, n, k, lo, hi); }                                           \
    static gj_status T##_choice(void *h, const char *n, size_t i, const char **c)              \
    { return gj_##T##_param_choice(h, n, i, c); }                                              \
    static const char *T##_errmsg(const void *h) { return gj_##T##_errmsg(h); }

#define API(T)                                                                                 \
    {#T, T##_new, T##_free, T##_set_text, T##_get_text, T##_get, T##_bounds, T##_doc,          \
     T##_info, T##_choice, T##_errmsg}

ADAPT(grains)
ADAPT(target)
ADAPT(boundary)
ADAPT(stepper)
ADAPT(jet)
ADAPT(cone)
ADAPT(field)
ADAPT(corr)
ADAPT(bhist)
ADAPT(pb)
ADAPT(dissipation)
ADAPT(euler)
ADAPT(fit)
ADAPT(checkpoint)

static const api apis[] = {API(grains), API(target), API(boundary), API(stepper), API(jet),
                           API(cone), API(field), API(corr), API(bhist), API(pb),
                           API(dissipation), API(euler), API(fit), API(checkpoint)};
enum { NAPIS = sizeof apis / sizeof apis[0], JET = 4, FIELD = 6 };

/* A started jet (a block made) and a field holding a frame: their setters
 * refuse some changes, a path of its own. */
static void start(int which, void *h)
{
    gj_grains *g = NULL;
    FUZZ_CHECK(gj_grains_create(&g) == GJ_OK, "grains");
    if (which == JET) {
        /* The smallest, loosest block there is: packing one at phi 0.82
         * takes seconds under the sanitizers. */
        FUZZ_CHECK(gj_jet_set(h, "width", 16) == GJ_OK, "width");
        FUZZ_CHECK(gj_jet_set(h, "block_length", 24) == GJ_OK, "block_length");
        FUZZ_CHECK(gj_jet_set(h, "phi", 0.3) == GJ_OK, "phi");
        FUZZ_CHECK(gj_jet_set(h, "relax_tol", 0.01) == GJ_OK, "relax_tol");
        FUZZ_CHECK(gj_jet_fill(h, g, 399.0) == GJ_OK, "fill: %s", gj_jet_errmsg(h));
    } else {
        double x = 0.0, y = 100.0, r = 1.0;
        FUZZ_CHECK(gj_grains_add(g, 1, &x, &y, NULL, NULL, NULL, &r, NULL) == GJ_OK, "add");
        FUZZ_CHECK(gj_field_accumulate(h, g) == GJ_OK, "accumulate: %s", gj_field_errmsg(h));
    }
    gj_grains_destroy(g);
}

static int same_bits(double a, double b)
{
    return memcmp(&a, &b, sizeof a) == 0;
}

static void one_pair(const api *a, void *h, const char *name, const char *text, size_t small)
{
    double lo, hi, before = NAN, after = NAN;
    const char *doc = NULL, *choice = NULL;
    int kind = -1, lo_open, hi_open;
    const int known = a->get(h, name, &before) == GJ_OK;
    (void)a->param_bounds(h, name, &lo, &hi);
    (void)a->param_doc(h, name, &doc);
    (void)a->param_info(h, name, &kind, &lo_open, &hi_open);
    for (size_t i = 0; i < 4; i++)
        if (a->param_choice(h, name, i, &choice) == GJ_OK)
            FUZZ_CHECK(choice != NULL && choice[0] != '\0', "%s %s: empty choice", a->type, name);
    gj_status st = a->set_text(h, name, text);
    if (st != GJ_OK) {
        FUZZ_CHECK(a->errmsg(h)[0] != '\0', "%s: set_text(%s) failed silently", a->type, name);
        if (known) {
            FUZZ_CHECK(a->get(h, name, &after) == GJ_OK && same_bits(before, after),
                       "%s: a failed set_text changed %s", a->type, name);
        }
        return;
    }
    FUZZ_CHECK(known, "%s: set_text of the unknown %s succeeded", a->type, name);
    double v;
    FUZZ_CHECK(a->get(h, name, &v) == GJ_OK, "%s: get %s", a->type, name);
    char buf[64];
    st = a->get_text(h, name, buf, sizeof buf);
    FUZZ_CHECK(st == GJ_OK, "%s: get_text %s: %s", a->type, name, a->errmsg(h));
    /* The text form reads back to the same value. */
    st = a->set_text(h, name, buf);
    FUZZ_CHECK(st == GJ_OK, "%s: set_text(%s, '%s') of its own get_text: %s", a->type, name, buf,
               a->errmsg(h));
    FUZZ_CHECK(a->get(h, name, &after) == GJ_OK && same_bits(v, after),
               "%s: %s = %.17g reads back as %.17g from '%s'", a->type, name, v, after, buf);
    /* A buffer of exactly `small` bytes: never overrun. */
    char *tiny = malloc(small ? small : 1);
    FUZZ_CHECK(tiny != NULL, "out of memory");
    st = a->get_text(h, name, tiny, small);
    FUZZ_CHECK(st == GJ_OK ? small > strlen(buf) && strcmp(tiny, buf) == 0
                           : st == GJ_ERR_SIZE && small <= strlen(buf),
               "%s: get_text(%s) into %zu bytes gave %d", a->type, name, small, st);
    free(tiny);
}

int LLVMFuzzerTestOneInput(const unsigned char *data, size_t size);

int LLVMFuzzerTestOneInput(const unsigned char *data, size_t size)
{
    if (size < 2) return 0;
    const int which = data[0] % NAPIS, started = (data[0] / NAPIS) & 1;
    const size_t small = data[1] % 40;
    /* The rest as C strings: a copy with a NUL at the end. */
    char *text = malloc(size - 1);
    FUZZ_CHECK(text != NULL, "out of memory");
    memcpy(text, data + 2, size - 2);
    text[size - 2] = '\0';
    const api *a = &apis[which];
    void *h = a->create();
    if (started && (which == JET || which == FIELD)) start(which, h);
    const char *end = text + (size - 2);
    for (const char *p = text; p < end;) {
        const char *name = p;
        p += strlen(p) + 1;
        const char *value = p < end ? p : "";
        if (p < end) p += strlen(p) + 1;
        one_pair(a, h, name, value, small);
    }
    a->destroy(h);
    free(text);
    return 0;
}

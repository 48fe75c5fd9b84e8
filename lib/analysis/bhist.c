/* Histogram of resolved collision parameters b and its chi-square test
 * against the mean-field P(b); see include/granjet/bhist.h and
 * doc/analysis.md. The theory's bin probabilities are those of pb.c
 * (pb_math.h); the p-value is base/stats.c's (no GSL error handler). */
#include "granjet/bhist.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "base/stats.h"
#include "base/mathconst.h"
#include "analysis/ckpt_sections.h"
#include "base/object.h"
#include "theory/pb_math.h"

/* The usual rule of thumb for the chi-squared approximation. */
#define BHIST_MIN_EXPECTED 5.0

struct gj_bhist {
    gj_object base;
    double bins;
    size_t acc_bins; /* bins of the held counts (valid when total > 0) */
    uint64_t total;
    uint64_t *count;
    size_t cap;
};

static const gj_param_desc bhist_params[] = {
    {"bins", "number of equal bins of the collision parameter b on [0, 1]", GJ_PARAM_INT, 1.0,
     1e6, 0, 0, 20.0, offsetof(gj_bhist, bins), NULL},
};
static const gj_param_table bhist_table = {bhist_params,
                                           sizeof bhist_params / sizeof bhist_params[0]};

GJ_API gj_status gj_bhist_create(gj_bhist **out)
{
    if (out == NULL) return GJ_ERR_NULL;
    *out = NULL;
    gj_bhist *h = calloc(1, sizeof *h);
    if (h == NULL) return GJ_ERR_NOMEM;
    gj_object_init(&h->base, &bhist_table);
    *out = h;
    return GJ_OK;
}

GJ_API void gj_bhist_destroy(gj_bhist *h)
{
    if (h == NULL) return;
    free(h->count);
    free(h);
}

GJ_DEFINE_OBJECT_API(gj_bhist, gj_bhist)

/* bins may not change under held counts. */
static gj_status check_geometry(const gj_bhist *h)
{
    if (h->total > 0 && (size_t)h->bins != h->acc_bins)
        return gj_fail(&h->base, GJ_ERR_STATE,
                       "bins changed (now %zu) while %llu values are held in %zu bins: call "
                       "gj_bhist_reset() first",
                       (size_t)h->bins, (unsigned long long)h->total, h->acc_bins);
    return GJ_OK;
}

static size_t nbins(const gj_bhist *h)
{
    return h->total > 0 ? h->acc_bins : (size_t)h->bins;
}

GJ_API gj_status gj_bhist_accumulate(gj_bhist *h, size_t n, const double *b)
{
    GJ_CHECK_HANDLE(h);
    GJ_CHECK_COUNT(&h->base, n, sizeof(double));
    GJ_CHECK_PTR(&h->base, b);
    gj_status st = check_geometry(h);
    if (st != GJ_OK) return st;
    for (size_t i = 0; i < n; i++)
        if (!(b[i] >= 0.0 && b[i] <= 1.0))
            return gj_fail(&h->base, GJ_ERR_INVALID, "b[%zu] must be in [0, 1], got %s", i,
                           GJ_NUM(b[i]));
    if (n == 0) return GJ_OK;
    const size_t bins = (size_t)h->bins;
    if (h->total == 0) {
        if (bins > h->cap) {
            uint64_t *c = malloc(bins * sizeof *c);
            if (c == NULL)
                return gj_fail(&h->base, GJ_ERR_NOMEM, "out of memory for %zu bins", bins);
            free(h->count);
            h->count = c;
            h->cap = bins;
        }
        memset(h->count, 0, bins * sizeof *h->count);
        h->acc_bins = bins;
    }
    for (size_t i = 0; i < n; i++) {
        size_t k = (size_t)(b[i] * (double)bins);
        h->count[k < bins ? k : bins - 1]++; /* b = 1 goes to the last bin */
    }
    h->total += n;
    return GJ_OK;
}

GJ_API gj_status gj_bhist_sample_count(const gj_bhist *h, uint64_t *total)
{
    GJ_OUT_ZERO(total);
    GJ_CHECK_HANDLE(h);
    GJ_CHECK_PTR(&h->base, total);
    *total = h->total;
    return GJ_OK;
}

GJ_API gj_status gj_bhist_reset(gj_bhist *h)
{
    GJ_CHECK_HANDLE(h);
    h->total = 0;
    return GJ_OK;
}

GJ_API gj_status gj_bhist_result(const gj_bhist *h, const char *name, size_t n, double *out)
{
    GJ_CHECK_HANDLE(h);
    GJ_CHECK_PTR(&h->base, name);
    GJ_CHECK_PTR(&h->base, out);
    enum { EDGES, CENTRES, COUNT, DENSITY } what;
    if (strcmp(name, "edges") == 0) what = EDGES;
    else if (strcmp(name, "centres") == 0) what = CENTRES;
    else if (strcmp(name, "count") == 0) what = COUNT;
    else if (strcmp(name, "density") == 0) what = DENSITY;
    else
        return gj_fail(&h->base, GJ_ERR_UNKNOWN_PARAM,
                       "no result named '%.64s' (edges, centres, count, density)", name);
    gj_status st = check_geometry(h);
    if (st != GJ_OK) return st;
    if (what == DENSITY && h->total == 0)
        return gj_fail(&h->base, GJ_ERR_STATE, "density needs at least one value, have none");
    const size_t bins = nbins(h), need = what == EDGES ? bins + 1 : bins;
    if (n < need)
        return gj_fail(&h->base, GJ_ERR_SIZE, "n must be >= %zu for '%s' (bins = %zu), got %zu",
                       need, name, bins, n);
    const double nb = (double)bins;
    for (size_t k = 0; k < need; k++) {
        double c = h->total > 0 && k < bins ? (double)h->count[k] : 0.0;
        switch (what) {
        case EDGES: out[k] = (double)k / nb; break;
        case CENTRES: out[k] = ((double)k + 0.5) / nb; break;
        case COUNT: out[k] = c; break;
        case DENSITY: out[k] = c * nb / (double)h->total; break;
        }
    }
    return GJ_OK;
}

/* ---- Chi-square test ----------------------------------------------------- */

/* Bin probabilities: the caller's array, or the monodisperse P(b) at L. */
typedef struct {
    const double *prob;
    double L;
} model;

static double model_bin(const model *m, size_t k, size_t bins)
{
    if (m->prob != NULL) return m->prob[k];
    double lo = (double)k / (double)bins, hi = k + 1 == bins ? 1.0 : (double)(k + 1) / (double)bins;
    return gj_pb_mono_bin(m->L, lo, hi);
}

static gj_status chi_square(const gj_bhist *h, const model *m, double *chi2, double *dof,
                            double *p_value)
{
    const size_t bins = h->acc_bins;
    const double total = (double)h->total;
    /* Groups close once they expect BHIST_MIN_EXPECTED; a short tail joins
     * the last closed group, so every group meets the rule. */
    double stat = 0.0, o = 0.0, e = 0.0, last_o = 0.0, last_e = 0.0;
    size_t groups = 0;
    for (size_t k = 0; k < bins; k++) {
        o += (double)h->count[k];
        e += total * model_bin(m, k, bins);
        if (e >= BHIST_MIN_EXPECTED) {
            if (groups > 0) stat += (last_o - last_e) * (last_o - last_e) / last_e;
            last_o = o;
            last_e = e;
            groups++;
            o = e = 0.0;
        }
    }
    if (groups > 0) {
        last_o += o;
        last_e += e;
        stat += (last_o - last_e) * (last_o - last_e) / last_e;
    }
    if (groups < 2)
        return gj_fail(&h->base, GJ_ERR_STATE,
                       "%llu values leave %zu group(s) expecting >= %g after merging the %zu "
                       "bins; the test needs at least 2",
                       (unsigned long long)h->total, groups, BHIST_MIN_EXPECTED, bins);
    double d = (double)(groups - 1), q;
    if (gj_stat_chi2_q(stat, d, &q) != 0)
        return gj_fail(&h->base, GJ_ERR_NUMERIC,
                       "the chi-squared tail did not converge for chi2 = %s, dof = %s",
                       GJ_NUM(stat), GJ_NUM(d));
    *chi2 = stat;
    if (dof != NULL) *dof = d;
    if (p_value != NULL) *p_value = q;
    return GJ_OK;
}

static gj_status check_counts(const gj_bhist *h)
{
    gj_status st = check_geometry(h);
    if (st != GJ_OK) return st;
    if (h->total == 0)
        return gj_fail(&h->base, GJ_ERR_STATE, "no values to compare: add some first");
    return GJ_OK;
}

GJ_API gj_status gj_bhist_compare(const gj_bhist *h, double lambda, double *chi2, double *dof,
                                  double *p_value)
{
    GJ_OUT_NAN(chi2);
    GJ_OUT_NAN(dof);
    GJ_OUT_NAN(p_value);
    GJ_CHECK_HANDLE(h);
    GJ_CHECK_PTR(&h->base, chi2);
    if (!(lambda >= 2.0))
        return gj_fail(&h->base, GJ_ERR_INVALID,
                       "lambda must be >= 2 (mean radii; 2 is the dense limit), got %s",
                       GJ_NUM(lambda));
    gj_status st = check_counts(h);
    if (st != GJ_OK) return st;
    model m = {NULL, 0.5 * lambda};
    return chi_square(h, &m, chi2, dof, p_value);
}

GJ_API gj_status gj_bhist_compare_probs(const gj_bhist *h, size_t n, const double *prob,
                                        double *chi2, double *dof, double *p_value)
{
    GJ_OUT_NAN(chi2);
    GJ_OUT_NAN(dof);
    GJ_OUT_NAN(p_value);
    GJ_CHECK_HANDLE(h);
    GJ_CHECK_COUNT(&h->base, n, sizeof(double));
    GJ_CHECK_PTR(&h->base, prob);
    GJ_CHECK_PTR(&h->base, chi2);
    gj_status st = check_counts(h);
    if (st != GJ_OK) return st;
    if (n != h->acc_bins)
        return gj_fail(&h->base, GJ_ERR_SIZE, "n must equal bins = %zu, got %zu", h->acc_bins, n);
    double sum = 0.0;
    for (size_t k = 0; k < n; k++) {
        if (!(prob[k] >= 0.0 && prob[k] < INFINITY))
            return gj_fail(&h->base, GJ_ERR_INVALID, "prob[%zu] must be finite and >= 0, got %s",
                           k, GJ_NUM(prob[k]));
        sum += prob[k];
    }
    if (!(fabs(sum - 1.0) <= 1e-9))
        return gj_fail(&h->base, GJ_ERR_INVALID, "prob must sum to 1 within 1e-9, sums to %s",
                       GJ_NUM(sum));
    model m = {prob, 0.0};
    return chi_square(h, &m, chi2, dof, p_value);
}

/* ---- lambda from phi ------------------------------------------------------ */

GJ_API gj_status gj_bhist_lambda_from_phi(const gj_bhist *h, double phi, double p, double *lambda)
{
    GJ_OUT_NAN(lambda);
    GJ_CHECK_HANDLE(h);
    GJ_CHECK_PTR(&h->base, lambda);
    if (!(phi > 0.0 && phi < 1.0))
        return gj_fail(&h->base, GJ_ERR_INVALID, "phi must be in (0, 1), got %s", GJ_NUM(phi));
    if (!(p >= 0.0 && p < 2.0))
        return gj_fail(&h->base, GJ_ERR_INVALID, "p must be in [0, 2), got %s", GJ_NUM(p));
    /* A triangular arrangement of spacing a has n = 2 / (sqrt 3 a^2) centres
     * per area, so phi = n pi <r^2> gives a = 2 sqrt(<r^2> phi_hex / phi). */
    const double phi_hex = GJ_PI / (2.0 * sqrt(3.0)), r2 = 1.0 + p * p / 12.0;
    double l = 2.0 * sqrt(r2 * phi_hex / phi);
    if (!(l >= 2.0))
        return gj_fail(&h->base, GJ_ERR_INVALID,
                       "phi = %s is denser than the triangular packing allows at p = %s "
                       "(lambda = %s < 2; phi must be <= %s)",
                       GJ_NUM(phi), GJ_NUM(p), GJ_NUM(l), GJ_NUM(phi_hex * r2));
    *lambda = l;
    return GJ_OK;
}

/* ---- Checkpoint (base/ckpt_format.h) ------------------------------------------------- */

void gj_bhist_ckpt_save(const gj_bhist *h, gj_ckw *w)
{
    gj_ckw_params(w, &h->base);
    gj_ckw_u64(w, h->total);
    if (h->total == 0) return; /* no counts held */
    gj_ckw_u64(w, h->acc_bins);
    for (size_t k = 0; k < h->acc_bins; k++) gj_ckw_u64(w, h->count[k]);
}

static gj_status load_counts(gj_ckr *r, gj_bhist *h)
{
    size_t bins;
    gj_status st = gj_ckr_count(r, "bins of the counts", 8, &bins);
    if (st != GJ_OK) return st;
    if (bins < 1 || bins > 1000000) /* the bounds of the "bins" parameter */
        return gj_ckr_fail(r, GJ_ERR_PARSE, "bins of the counts must be in [1, 1e6], got %zu",
                           bins);
    h->count = malloc(bins * sizeof *h->count);
    if (h->count == NULL) return gj_ckr_nomem(r, "the histogram");
    h->cap = bins;
    h->acc_bins = bins;
    uint64_t sum = 0;
    for (size_t k = 0; k < bins; k++) {
        st = gj_ckr_u64(r, "count", &h->count[k]);
        if (st != GJ_OK) return st;
        if (h->count[k] > UINT64_MAX - sum)
            return gj_ckr_fail(r, GJ_ERR_PARSE, "the counts overflow 64 bits at bin %zu", k);
        sum += h->count[k];
    }
    if (sum != h->total)
        return gj_ckr_fail(r, GJ_ERR_PARSE, "the counts add up to %llu, but the total is %llu",
                           (unsigned long long)sum, (unsigned long long)h->total);
    return GJ_OK;
}

gj_status gj_bhist_ckpt_load(gj_ckr *r, gj_bhist **out)
{
    *out = NULL;
    gj_bhist *h;
    if (gj_bhist_create(&h) != GJ_OK) return gj_ckr_nomem(r, "a bhist handle");
    gj_status st = gj_ckr_params(r, &h->base);
    if (st == GJ_OK) st = gj_ckr_u64(r, "total", &h->total);
    if (st == GJ_OK && h->total > 0) st = load_counts(r, h);
    if (st == GJ_OK) st = gj_ckr_end(r);
    if (st != GJ_OK) {
        gj_bhist_destroy(h);
        return st;
    }
    *out = h;
    return GJ_OK;
}

void gj_bhist_ckpt_swap(gj_bhist *live, gj_bhist *staged)
{
    gj_bhist t = *live;
    *live = *staged;
    *staged = t;
}

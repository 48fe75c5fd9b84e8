/* P(b): analytic monodisperse distribution, the polydisperse expectation and
 * its Monte Carlo sampler. Formulas: include/granjet/pb.h, doc/theory.md. */
#include "granjet/pb.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/object.h"
#include "theory/pb_math.h"
#include "base/quad.h"
#include "base/rng.h"

struct gj_pb {
    gj_object base;
    double lambda, gap, r_min, r_max;
};

static const gj_param_desc pb_params[] = {
    {"lambda", "centre spacing in mean radii for the monodisperse P(b); 2 = dense limit",
     GJ_PARAM_REAL, 2.0, INFINITY, 0, 0, 2.1, offsetof(gj_pb, lambda), NULL},
    {"gap", "surface gap in mean radii for the polydisperse model",
     GJ_PARAM_REAL, 0.0, INFINITY, 0, 0, 0.1, offsetof(gj_pb, gap), NULL},
    {"r_min", "smallest grain radius in mean radii (polydisperse model)",
     GJ_PARAM_REAL, 0.0, INFINITY, 1, 1, 0.8, offsetof(gj_pb, r_min), NULL},
    {"r_max", "largest grain radius in mean radii (polydisperse model)",
     GJ_PARAM_REAL, 0.0, INFINITY, 1, 1, 1.2, offsetof(gj_pb, r_max), NULL},
};
static const gj_param_table pb_table = {pb_params, sizeof pb_params / sizeof pb_params[0]};

GJ_API gj_status gj_pb_create(gj_pb **out)
{
    if (out == NULL) return GJ_ERR_NULL;
    *out = NULL;
    gj_pb *pb = malloc(sizeof *pb);
    if (pb == NULL) return GJ_ERR_NOMEM;
    gj_object_init(&pb->base, &pb_table);
    *out = pb;
    return GJ_OK;
}

GJ_API void gj_pb_destroy(gj_pb *pb)
{
    free(pb);
}

GJ_DEFINE_OBJECT_API(gj_pb, gj_pb)

static gj_status check_b(const gj_pb *pb, const char *what, double b)
{
    if (!(b >= 0.0 && b <= 1.0))
        return gj_fail(&pb->base, GJ_ERR_INVALID, "%s must be in [0, 1], got %s", what, GJ_NUM(b));
    return GJ_OK;
}

static gj_status check_bin(const gj_pb *pb, double b_lo, double b_hi)
{
    gj_status st = check_b(pb, "b_lo", b_lo);
    if (st == GJ_OK) st = check_b(pb, "b_hi", b_hi);
    if (st == GJ_OK && b_lo > b_hi)
        st = gj_fail(&pb->base, GJ_ERR_INVALID, "b_lo (%s) must not exceed b_hi (%s)", GJ_NUM(b_lo),
                     GJ_NUM(b_hi));
    return st;
}

/* Histograms are caller arrays indexed by floor(b * nbins); past 2^32 bins
 * the double arithmetic of the index and the byte count of the array would
 * no longer be exact. */
#define GJ_PB_MAX_BINS (UINT64_C(1) << 32)

static gj_status check_nbins(const gj_pb *pb, size_t nbins)
{
    if (nbins == 0) return gj_fail(&pb->base, GJ_ERR_SIZE, "nbins must be >= 1, got 0");
    if ((uint64_t)nbins > GJ_PB_MAX_BINS)
        return gj_fail(&pb->base, GJ_ERR_SIZE, "nbins must be <= 2^32, got %zu", nbins);
    return GJ_OK;
}

static gj_status check_radii(const gj_pb *pb)
{
    if (pb->r_min > pb->r_max)
        return gj_fail(&pb->base, GJ_ERR_INVALID, "r_min (%s) must not exceed r_max (%s)",
                       GJ_NUM(pb->r_min), GJ_NUM(pb->r_max));
    return GJ_OK;
}

GJ_API gj_status gj_pb_density(const gj_pb *pb, double b, double *density)
{
    GJ_OUT_NAN(density);
    GJ_CHECK_HANDLE(pb);
    GJ_CHECK_PTR(&pb->base, density);
    gj_status st = check_b(pb, "b", b);
    if (st != GJ_OK) return st;
    *density = gj_pb_mono_density(0.5 * pb->lambda, b);
    return GJ_OK;
}

GJ_API gj_status gj_pb_bin(const gj_pb *pb, double b_lo, double b_hi, double *probability)
{
    GJ_OUT_NAN(probability);
    GJ_CHECK_HANDLE(pb);
    GJ_CHECK_PTR(&pb->base, probability);
    gj_status st = check_bin(pb, b_lo, b_hi);
    if (st != GJ_OK) return st;
    *probability = gj_pb_mono_bin(0.5 * pb->lambda, b_lo, b_hi);
    return GJ_OK;
}

GJ_API gj_status gj_pb_histogram(const gj_pb *pb, size_t nbins, double *density)
{
    GJ_CHECK_HANDLE(pb);
    GJ_CHECK_PTR(&pb->base, density);
    gj_status st = check_nbins(pb, nbins);
    if (st != GJ_OK) return st;
    double L = 0.5 * pb->lambda;
    for (size_t i = 0; i < nbins; i++) {
        double lo = (double)i / (double)nbins;
        double hi = (double)(i + 1) / (double)nbins;
        density[i] = gj_pb_mono_bin(L, lo, hi) * (double)nbins;
    }
    return GJ_OK;
}

/* The pair's L for contact distance s = r_i + r_j at surface gap g; an
 * overflow (huge gap over tiny grains) is the dilute limit it approaches. */
static double pair_L(double s, double gap)
{
    double L = (s + gap) / s;
    return isinf(L) || isnan(L) ? INFINITY : L;
}

/* The integrand over t = (s - s_mid) / half_width in [-1, 1]: the triangular
 * density of s = r_i + r_j (1 - |t|) times the pair's monodisperse bin
 * probability. Written in t, the density needs no division by the width,
 * so nearly monodisperse and huge radii are both fine. */
typedef struct {
    double s_mid, half_width, gap, lo, hi;
} poly_params;

static double poly_integrand(double t, void *vp)
{
    const poly_params *p = vp;
    double s = p->s_mid + p->half_width * t;
    return (1.0 - fabs(t)) * gj_pb_mono_bin(pair_L(s, p->gap), p->lo, p->hi);
}

GJ_API gj_status gj_pb_bin_polydisperse(const gj_pb *pb, double b_lo, double b_hi,
                                        double *probability, double *abserr)
{
    GJ_OUT_NAN(probability);
    GJ_OUT_NAN(abserr);
    GJ_CHECK_HANDLE(pb);
    GJ_CHECK_PTR(&pb->base, probability);
    gj_status st = check_bin(pb, b_lo, b_hi);
    if (st == GJ_OK) st = check_radii(pb);
    if (st != GJ_OK) return st;
    /* r_min + r_max in two halves cannot overflow where the sum would. */
    poly_params p = {0.5 * pb->r_min + 0.5 * pb->r_max, 0.5 * pb->r_max - 0.5 * pb->r_min,
                     pb->gap, b_lo, b_hi};
    p.s_mid *= 2.0;
    p.half_width *= 2.0;
    double value, err = 0;
    if (p.half_width == 0.0) {
        value = gj_pb_mono_bin(pair_L(p.s_mid, p.gap), b_lo, b_hi);
    } else {
        /* Two pieces: the triangle has its kink at t = 0. */
        double v1, e1, v2, e2;
        gj_status s1 = gj_quad(poly_integrand, &p, -1.0, 0.0, 1e-16, 1e-13, &v1, &e1);
        gj_status s2 = gj_quad(poly_integrand, &p, 0.0, 1.0, 1e-16, 1e-13, &v2, &e2);
        value = v1 + v2;
        err = e1 + e2;
        if (s1 != GJ_OK || s2 != GJ_OK)
            return gj_fail(&pb->base, GJ_ERR_NUMERIC,
                           "polydisperse bin [%s, %s]: quadrature error %.3g above tolerance",
                           GJ_NUM(b_lo), GJ_NUM(b_hi), err);
    }
    *probability = value;
    if (abserr != NULL) *abserr = err;
    return GJ_OK;
}

GJ_API gj_status gj_pb_sample(const gj_pb *pb, uint64_t seed, uint64_t nsamples, size_t nbins,
                              uint64_t *counts)
{
    GJ_CHECK_HANDLE(pb);
    GJ_CHECK_PTR(&pb->base, counts);
    gj_status st = check_nbins(pb, nbins);
    if (st != GJ_OK) return st;
    if (nsamples == 0) return gj_fail(&pb->base, GJ_ERR_SIZE, "nsamples must be >= 1, got 0");
    /* About a day on one core: beyond it a call is a mistake, not a run. */
    if (nsamples > UINT64_C(1000000000000))
        return gj_fail(&pb->base, GJ_ERR_SIZE, "nsamples must be at most 1e12, got %llu",
                       (unsigned long long)nsamples);
    st = check_radii(pb);
    if (st != GJ_OK) return st;
    gsl_rng *rng = gj_rng_new(seed);
    if (rng == NULL) return gj_fail(&pb->base, GJ_ERR_NOMEM, "out of memory for the random stream");

    memset(counts, 0, nbins * sizeof *counts);
    const double r_min = pb->r_min, r_span = pb->r_max - pb->r_min, gap = pb->gap;
    const double scale = (double)nbins;
    for (uint64_t k = 0; k < nsamples; k++) {
        double s = 2.0 * r_min + r_span * (gsl_rng_uniform(rng) + gsl_rng_uniform(rng));
        double theta_u = gsl_rng_uniform(rng);
        double L = pair_L(s, gap);
        /* Dilute limit: the impact parameter is uniform. */
        double b = isinf(L) ? theta_u : L * sin(theta_u * gj_pb_band(L));
        size_t bin = (size_t)(b * scale);
        counts[bin < nbins ? bin : nbins - 1]++;
    }
    gj_rng_free(rng);
    return GJ_OK;
}

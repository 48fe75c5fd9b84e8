/* gamma(b) and D(mu): formulas in include/granjet/dissipation.h, derivation
 * in doc/theory.md. */
#include "granjet/dissipation.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>

#include "base/object.h"
#include "theory/pb_math.h"
#include "base/quad.h"

/* Requested relative accuracy of D, and the accuracy below which a result
 * is refused (GJ_ERR_NUMERIC). */
#define GJ_D_EPSREL 1e-13
#define GJ_D_EPSFAIL 1e-10

struct gj_dissipation {
    gj_object base;
    double eps, lambda, q, beta0, energy;
};

static const char *const energy_choices[] = {"translational", "total", NULL};

static const gj_param_desc dissipation_params[] = {
    {"eps", "normal coefficient of restitution", GJ_PARAM_REAL, 0.0, 1.0, 0, 0, 0.9,
     offsetof(gj_dissipation, eps), NULL},
    {"lambda", "centre spacing in mean radii for P(b); 2 = dense limit", GJ_PARAM_REAL, 2.0,
     INFINITY, 0, 0, 2.0, offsetof(gj_dissipation, lambda), NULL},
    {"q", "inertia factor 1/(1 + m r^2/I): 1/3 discs, 2/7 spheres, 1/2 rings", GJ_PARAM_REAL, 0.0,
     1.0, 0, 0, 1.0 / 3.0, offsetof(gj_dissipation, q), NULL},
    {"beta0", "tangential restitution of a sticking contact (0: contact point stops)",
     GJ_PARAM_REAL, -1.0, 1.0, 0, 0, 0.0, offsetof(gj_dissipation, beta0), NULL},
    {"energy", "energy counted: translational (paper) or total (spin kept)", GJ_PARAM_CHOICE, 0, 0,
     0, 0, GJ_ENERGY_TRANSLATIONAL, offsetof(gj_dissipation, energy), energy_choices},
};
static const gj_param_table dissipation_table = {
    dissipation_params, sizeof dissipation_params / sizeof dissipation_params[0]};

GJ_API gj_status gj_dissipation_create(gj_dissipation **out)
{
    if (out == NULL) return GJ_ERR_NULL;
    *out = NULL;
    gj_dissipation *d = malloc(sizeof *d);
    if (d == NULL) return GJ_ERR_NOMEM;
    gj_object_init(&d->base, &dissipation_table);
    *out = d;
    return GJ_OK;
}

GJ_API void gj_dissipation_destroy(gj_dissipation *d)
{
    free(d);
}

GJ_DEFINE_OBJECT_API(gj_dissipation, gj_dissipation)

/* The coefficients of gamma's two branches for one mu, in terms of
 * s = |b| and c = sqrt(1 - b^2):
 *   stick: e c^2 + stick_b2 s^2
 *   slip:  e c^2 + 2 a s c - (a c)^2 / slip_div
 * The slip term is written (a c)^2 so that it cannot overflow: on the slip
 * side a c < k s <= 2. */
typedef struct {
    double e;        /* 1 - eps^2 */
    double a;        /* mu (1 + eps) */
    double k;        /* (1 + beta0) q */
    double stick_b2; /* 2k - k^2, or (1 - beta0^2) q */
    double slip_div; /* 1, or q */
    double u_star;   /* switch in u = pi/2 - phi = acos|b|: slip for u < u_star */
} branches;

static branches make_branches(const gj_dissipation *d, double mu)
{
    branches br;
    br.e = (1.0 - d->eps) * (1.0 + d->eps);
    br.a = mu * (1.0 + d->eps);
    br.k = (1.0 + d->beta0) * d->q;
    int total = d->energy == GJ_ENERGY_TOTAL;
    br.stick_b2 = total ? (1.0 - d->beta0) * (1.0 + d->beta0) * d->q : br.k * (2.0 - br.k);
    br.slip_div = total ? d->q : 1.0;
    /* tan(u*) = k / a. With k = 0 (q = 0 or beta0 = -1) no tangential
     * impulse exists and u* = 0: "stick" (J_t = 0) everywhere; mu = inf
     * gives u* = 0 too, mu = 0 gives u* = pi/2. atan2 is exact at the ends
     * and keeps u* accurate when it is tiny (large mu), where pi/2 - phi*
     * would not be. */
    br.u_star = atan2(br.k, br.a);
    return br;
}

/* b* = sin(phi*) = a / sqrt(a^2 + k^2), exactly 0 for mu = 0 and 1 when the
 * contact always sticks. */
static double bstar_of(const branches *br)
{
    if (isinf(br->a) || br->k == 0.0) return 1.0;
    return br->a / hypot(br->a, br->k);
}

static double stick_gamma(const branches *br, double s, double c)
{
    return br->e * c * c + br->stick_b2 * s * s;
}

static double slip_gamma(const branches *br, double s, double c)
{
    double ac = br->a * c;
    return br->e * c * c + 2.0 * br->a * s * c - ac * ac / br->slip_div;
}

static gj_status check_mu(const gj_dissipation *d, double mu)
{
    if (!(mu >= 0.0))
        return gj_fail(&d->base, GJ_ERR_INVALID, "mu must be >= 0 (inf allowed), got %s", GJ_NUM(mu));
    return GJ_OK;
}

GJ_API gj_status gj_dissipation_bstar(const gj_dissipation *d, double mu, double *bstar)
{
    GJ_OUT_NAN(bstar);
    GJ_CHECK_HANDLE(d);
    GJ_CHECK_PTR(&d->base, bstar);
    gj_status st = check_mu(d, mu);
    if (st != GJ_OK) return st;
    branches br = make_branches(d, mu);
    *bstar = bstar_of(&br);
    return GJ_OK;
}

static double gamma_of(const branches *br, double b)
{
    double s = fabs(b);
    double c = sqrt((1.0 - s) * (1.0 + s));
    /* Compare k|b| <= a sqrt(1 - b^2) directly rather than through b*, so
     * that the branch choice is exact at the switch. */
    int sticks = isinf(br->a) || br->k * s <= br->a * c;
    return sticks ? stick_gamma(br, s, c) : slip_gamma(br, s, c);
}

GJ_API gj_status gj_dissipation_gamma(const gj_dissipation *d, double mu, double b, double *gamma)
{
    GJ_OUT_NAN(gamma);
    return gj_dissipation_gamma_array(d, mu, 1, &b, gamma);
}

GJ_API gj_status gj_dissipation_gamma_array(const gj_dissipation *d, double mu, size_t n,
                                            const double *b, double *gamma)
{
    GJ_CHECK_HANDLE(d);
    GJ_CHECK_COUNT(&d->base, n, sizeof(double));
    GJ_CHECK_PTR(&d->base, b);
    GJ_CHECK_PTR(&d->base, gamma);
    if (n == 0) return gj_fail(&d->base, GJ_ERR_SIZE, "n must be >= 1, got 0");
    gj_status st = check_mu(d, mu);
    if (st != GJ_OK) return st;
    for (size_t i = 0; i < n; i++)
        if (!(b[i] >= -1.0 && b[i] <= 1.0))
            return gj_fail(&d->base, GJ_ERR_INVALID, "b[%zu] must be in [-1, 1], got %s", i,
                           GJ_NUM(b[i]));
    branches br = make_branches(d, mu);
    for (size_t i = 0; i < n; i++) gamma[i] = gamma_of(&br, b[i]);
    return GJ_OK;
}

/* The integrand in u = acos|b| (|b| = cos u, sqrt(1 - b^2) = sin u), which
 * removes the square-root singularities of P (dense limit) and of gamma's
 * slip branch at |b| = 1 (u = 0): gamma times P(b) |db/du|. */
typedef struct {
    const branches *br;
    int slip;
    double L, band, c2; /* L = lambda/2, band = asin(1/L), c2 = L^2 - 1 */
} integrand_params;

static double weight(const integrand_params *p, double s, double c)
{
    if (isinf(p->L)) return c;              /* P(b) = 1 */
    if (p->c2 == 0.0) return 1.0 / p->band; /* dense: P db = du / (pi/2) */
    /* sqrt(L^2 - b^2): near the dense limit as sqrt(L^2 - 1 + sin^2 u), which
     * keeps its relative precision at small u where L - cos u would not. */
    if (p->L < 2.0) return c / (p->band * sqrt(p->c2 + c * c));
    return c / (p->band * gj_pb_cos_scaled(p->L, s));
}

static double integrand(double u, void *vp)
{
    const integrand_params *p = vp;
    double s = cos(u), c = sin(u);
    double g = p->slip ? slip_gamma(p->br, s, c) : stick_gamma(p->br, s, c);
    return g * weight(p, s, c);
}

/* Breakpoints of [lo, hi]: near the dense limit P(b) |db/du| changes from
 * 0 to 1/band across a layer of width sqrt(L^2 - 1) at u = 0, too thin for
 * a single rule to see; geometric breakpoints resolve it. */
static size_t breakpoints(const integrand_params *p, double lo, double hi, double *pts,
                          size_t max)
{
    size_t n = 0;
    pts[n++] = lo;
    if (p->c2 > 0.0 && p->c2 < 1e-2) {
        double layer = sqrt(p->c2);
        for (double m = 0.25; n < max - 1; m *= 8.0) {
            double u = m * layer;
            if (u >= hi) break;
            if (u > lo) pts[n++] = u;
        }
    }
    pts[n++] = hi;
    return n;
}

/* Integrates one branch over [lo, hi] to an absolute tolerance; returns
 * the summed estimate and error, and whether every sub-piece converged. */
static int integrate_piece(integrand_params *p, int slip, double lo, double hi, double epsabs,
                           double *value, double *err)
{
    *value = 0.0;
    *err = 0.0;
    if (!(hi > lo)) return 1;
    p->slip = slip;
    double pts[24];
    size_t n = breakpoints(p, lo, hi, pts, sizeof pts / sizeof pts[0]);
    int converged = 1;
    for (size_t i = 0; i + 1 < n; i++) {
        double v, e;
        if (gj_quad(integrand, p, pts[i], pts[i + 1], epsabs / (double)(n - 1), GJ_D_EPSREL, &v,
                    &e) != GJ_OK)
            converged = 0;
        *value += v;
        *err += e;
    }
    return converged;
}

/* A cheap first look at the size of D, to turn the relative tolerance into
 * an absolute one shared by both pieces: a piece that is a tiny part of D
 * (the slip sliver at huge mu) then need not reach 1e-13 of itself. */
static double rough_scale(integrand_params *p, const branches *br)
{
    double v1, e1, v2, e2;
    p->slip = 1;
    gj_quad(integrand, p, 0.0, br->u_star, INFINITY, 0.0, &v1, &e1);
    p->slip = 0;
    gj_quad(integrand, p, br->u_star, GJ_PI_2, INFINITY, 0.0, &v2, &e2);
    return fabs(v1) + fabs(v2);
}

static gj_status integral_one(const gj_dissipation *d, double mu, double *value, double *abserr,
                              double *bstar)
{
    branches br = make_branches(d, mu);
    double L = 0.5 * d->lambda;
    integrand_params p = {&br, 0, L, gj_pb_band(L), isinf(L) ? INFINITY : (L - 1.0) * (L + 1.0)};
    double epsabs = GJ_D_EPSREL * rough_scale(&p, &br);
    double v_slip, e_slip, v_stick, e_stick;
    int ok = integrate_piece(&p, 1, 0.0, br.u_star, epsabs, &v_slip, &e_slip);
    ok &= integrate_piece(&p, 0, br.u_star, GJ_PI_2, epsabs, &v_stick, &e_stick);
    double v = v_slip + v_stick;
    /* Quadrature estimate plus the rounding of the integrand (a few ulps per
     * evaluation, relative) and of the final sum. */
    double err = e_slip + e_stick + 16.0 * DBL_EPSILON * (fabs(v_slip) + fabs(v_stick));
    *value = v;
    if (abserr != NULL) *abserr = err;
    if (bstar != NULL) *bstar = bstar_of(&br);
    if (!(err <= GJ_D_EPSFAIL * fabs(v)) && !(ok && err <= DBL_MIN))
        return gj_fail(&d->base, GJ_ERR_NUMERIC,
                       "D(mu = %s): estimated error %.3g exceeds %.0e of D = %.17g", GJ_NUM(mu), err,
                       GJ_D_EPSFAIL, v);
    return GJ_OK;
}

GJ_API gj_status gj_dissipation_integral(const gj_dissipation *d, double mu, double *value,
                                         double *abserr, double *bstar)
{
    GJ_OUT_NAN(value);
    GJ_OUT_NAN(abserr);
    GJ_OUT_NAN(bstar);
    GJ_CHECK_HANDLE(d);
    GJ_CHECK_PTR(&d->base, value);
    gj_status st = check_mu(d, mu);
    if (st != GJ_OK) return st;
    return integral_one(d, mu, value, abserr, bstar);
}

GJ_API gj_status gj_dissipation_integral_array(const gj_dissipation *d, size_t n, const double *mu,
                                               double *value, double *abserr, double *bstar)
{
    GJ_CHECK_HANDLE(d);
    GJ_CHECK_COUNT(&d->base, n, sizeof(double));
    GJ_CHECK_PTR(&d->base, mu);
    GJ_CHECK_PTR(&d->base, value);
    if (n == 0) return gj_fail(&d->base, GJ_ERR_SIZE, "n must be >= 1, got 0");
    for (size_t i = 0; i < n; i++)
        if (!(mu[i] >= 0.0))
            return gj_fail(&d->base, GJ_ERR_INVALID, "mu[%zu] must be >= 0 (inf allowed), got %s",
                           i, GJ_NUM(mu[i]));
    for (size_t i = 0; i < n; i++) {
        gj_status st = integral_one(d, mu[i], &value[i], abserr ? &abserr[i] : NULL,
                                    bstar ? &bstar[i] : NULL);
        if (st != GJ_OK) return st;
    }
    return GJ_OK;
}

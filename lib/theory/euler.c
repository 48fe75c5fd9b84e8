/* The 2D Euler free-streamline jet on a flat plate: chi(theta), its inverse
 * and A_Euler. Formulas and accuracy: include/granjet/euler.h,
 * doc/theory.md, sections 4-5. Plain libm only (no GSL, so no error handler). */
#include "granjet/euler.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>

#include "base/object.h"
#include "base/mathconst.h"

struct gj_euler {
    gj_object base;
    double tolerance;
};

static const gj_param_desc euler_params[] = {
    {"tolerance",
     "Newton stops when its step on theta is below tolerance * min(1, theta) (radians)",
     GJ_PARAM_REAL, 1e-16, 1e-6, 0, 0, 1e-15, offsetof(gj_euler, tolerance), NULL},
};
static const gj_param_table euler_table = {euler_params,
                                           sizeof euler_params / sizeof euler_params[0]};

/* 1/2 + 2/pi: chi ~ EULER_C2 theta^2 for small theta. */
#define EULER_C2 (0.5 + 2.0 / GJ_PI)
/* Newton from the starting guesses below converges in <= 6 steps over the
 * whole range (doc/theory.md, sections 4-5); the cap only guards the loop. */
#define EULER_MAX_ITER 100

GJ_API gj_status gj_euler_create(gj_euler **out)
{
    if (out == NULL) return GJ_ERR_NULL;
    *out = NULL;
    gj_euler *h = malloc(sizeof *h);
    if (h == NULL) return GJ_ERR_NOMEM;
    gj_object_init(&h->base, &euler_table);
    *out = h;
    return GJ_OK;
}

GJ_API void gj_euler_destroy(gj_euler *euler)
{
    free(euler);
}

GJ_DEFINE_OBJECT_API(gj_euler, gj_euler)

/* chi(t) for 0 <= t <= GJ_PI_2 taken at face value (finite at GJ_PI_2, whose
 * tan is 1.6e16), and its derivative. 1 - cos t = 2 sin^2(t/2) and
 * (1/2) ln((1 + s)/(1 - s)) = atanh(sin t) = asinh(tan t) avoid the
 * cancellations of 1 - cos near 0 and of 1 - sin near pi/2: every term is
 * positive, so the sum has a small relative error everywhere. */
static double euler_chi_of(double t, double *dchi)
{
    double s = sin(t), c = cos(t), half = sin(0.5 * t), tn = tan(t);
    double g = asinh(tn);
    if (dchi != NULL) *dchi = s + (2.0 / GJ_PI) * (c * g + tn);
    return 2.0 * half * half + (2.0 / GJ_PI) * s * g;
}

/* A starting point within a few percent: small theta, chi = C2 t^2 - t^4/24
 * + ..., inverted to second order; near pi/2, chi ~ 1 + (2/pi) ln(2/delta)
 * with delta = pi/2 - theta. */
static double euler_guess(double chi)
{
    if (chi < 1.75) return sqrt(chi / EULER_C2 + chi * chi / (24.0 * EULER_C2 * EULER_C2 * EULER_C2));
    return GJ_PI_2 - 2.0 * exp(-0.5 * GJ_PI * (chi - 1.0));
}

/* theta(chi) for finite chi > 0 by Newton inside a bracket [lo, hi] kept by
 * the sign of chi(t) - chi (chi(t) is increasing and convex); a step that
 * would leave the bracket is replaced by bisection. */
static gj_status euler_solve(const gj_euler *h, double chi, double *theta)
{
    double chi_top = euler_chi_of(GJ_PI_2, NULL);
    if (chi >= chi_top) {
        /* The root lies within half an ulp of GJ_PI_2. */
        *theta = GJ_PI_2;
        return GJ_OK;
    }
    double lo = 0.0, hi = GJ_PI_2, g_lo = -chi, g_hi = chi_top - chi;
    double t = euler_guess(chi);
    if (!(t > lo && t <= hi)) t = 0.5 * (lo + hi); /* t = hi is allowed: chi_top is finite */
    for (int it = 0; it < EULER_MAX_ITER; it++) {
        double d, g = euler_chi_of(t, &d) - chi;
        if (g == 0.0) {
            *theta = t;
            return GJ_OK;
        }
        if (g < 0.0) {
            lo = t;
            g_lo = g;
        } else {
            hi = t;
            g_hi = g;
        }
        double next = t - g / d;
        if (next == t) {
            /* The correction is below half an ulp of t. */
            *theta = t;
            return GJ_OK;
        }
        int newton = next > lo && next < hi;
        if (!newton) {
            next = lo + 0.5 * (hi - lo);
            if (!(next > lo && next < hi)) {
                /* lo and hi are adjacent doubles: take the closer one. */
                *theta = -g_lo <= g_hi ? lo : hi;
                return GJ_OK;
            }
        }
        double step = fabs(next - t);
        t = next;
        /* Below 2 ulps the step is rounding noise; tolerance * min(1, t) is
         * absolute for t >= 1 and relative below, so that tiny chi keep their
         * relative precision. */
        if (newton && step <= fmax(h->tolerance * fmin(1.0, t), 2.0 * DBL_EPSILON * t)) {
            *theta = t;
            return GJ_OK;
        }
    }
    return gj_fail(&h->base, GJ_ERR_NUMERIC,
                   "theta(chi = %s): no convergence in %d iterations (bracket [%s, %s])",
                   GJ_NUM(chi), EULER_MAX_ITER, GJ_NUM(lo), GJ_NUM(hi));
}

/* chi in [0, +inf]; the caller has checked it. */
static gj_status euler_theta_of(const gj_euler *h, double chi, double *theta)
{
    if (chi == 0.0) {
        *theta = 0.0;
        return GJ_OK;
    }
    if (isinf(chi)) {
        *theta = GJ_PI_2;
        return GJ_OK;
    }
    return euler_solve(h, chi, theta);
}

/* A_Euler from chi and its theta. */
static double euler_a_of(double chi, double theta)
{
    if (chi == 0.0) return GJ_PI / (GJ_PI + 4.0); /* (1/2) / (1/2 + 2/pi) */
    if (isinf(chi)) return 0.0;
    double half = sin(0.5 * theta);
    return 2.0 * half * half / chi;
}

static gj_status check_chi(const gj_euler *h, double chi)
{
    if (!(chi >= 0.0))
        return gj_fail(&h->base, GJ_ERR_INVALID, "chi must be in [0, inf], got %s", GJ_NUM(chi));
    return GJ_OK;
}

GJ_API gj_status gj_euler_theta(const gj_euler *euler, double chi, double *theta)
{
    GJ_OUT_NAN(theta);
    GJ_CHECK_HANDLE(euler);
    GJ_CHECK_PTR(&euler->base, theta);
    gj_status st = check_chi(euler, chi);
    if (st != GJ_OK) return st;
    return euler_theta_of(euler, chi, theta);
}

GJ_API gj_status gj_euler_chi(const gj_euler *euler, double theta, double *chi)
{
    GJ_OUT_NAN(chi);
    GJ_CHECK_HANDLE(euler);
    GJ_CHECK_PTR(&euler->base, chi);
    if (!(theta >= 0.0 && theta <= GJ_PI_2))
        return gj_fail(&euler->base, GJ_ERR_INVALID, "theta must be in [0, pi/2], got %s",
                       GJ_NUM(theta));
    *chi = theta == GJ_PI_2 ? INFINITY : euler_chi_of(theta, NULL);
    return GJ_OK;
}

GJ_API gj_status gj_euler_a(const gj_euler *euler, double chi, double *a_euler)
{
    GJ_OUT_NAN(a_euler);
    GJ_CHECK_HANDLE(euler);
    GJ_CHECK_PTR(&euler->base, a_euler);
    gj_status st = check_chi(euler, chi);
    if (st != GJ_OK) return st;
    double theta;
    st = euler_theta_of(euler, chi, &theta);
    if (st != GJ_OK) return st;
    *a_euler = euler_a_of(chi, theta);
    return GJ_OK;
}

GJ_API gj_status gj_euler_eval(const gj_euler *euler, size_t n, const double *chi, double *theta,
                               double *a_euler)
{
    GJ_CHECK_HANDLE(euler);
    GJ_CHECK_COUNT(&euler->base, n, sizeof(double));
    GJ_CHECK_PTR(&euler->base, chi);
    if (theta == NULL && a_euler == NULL)
        return gj_fail(&euler->base, GJ_ERR_NULL, "theta and a_euler must not both be NULL");
    if (n == 0) return gj_fail(&euler->base, GJ_ERR_SIZE, "n must be >= 1, got 0");
    for (size_t i = 0; i < n; i++)
        if (!(chi[i] >= 0.0))
            return gj_fail(&euler->base, GJ_ERR_INVALID, "chi[%zu] must be in [0, inf], got %s",
                           i, GJ_NUM(chi[i]));
    for (size_t i = 0; i < n; i++) {
        double c = chi[i], t; /* read first: an output may alias chi */
        gj_status st = euler_theta_of(euler, c, &t);
        if (st != GJ_OK) return st;
        if (theta != NULL) theta[i] = t;
        if (a_euler != NULL) a_euler[i] = euler_a_of(c, t);
    }
    return GJ_OK;
}

/* Private: the closed forms of the monodisperse P(b), shared by pb.c and
 * dissipation.c. L = lambda / 2r >= 1; L = +inf is the dilute limit where
 * P(b) = 1. */
#ifndef GJ_LIB_PB_MATH_H
#define GJ_LIB_PB_MATH_H

#include <math.h>

#include "mathconst.h"

/* Width of the colliding band of approach angles, asin(1/L). */
static inline double gj_pb_band(double L)
{
    return isinf(L) ? 0.0 : asin(1.0 / L);
}

/* P(b) = 1 / (asin(1/L) sqrt(L^2 - b^2)); for L -> inf, 1. */
static inline double gj_pb_mono_density(double L, double b)
{
    if (isinf(L)) return 1.0;
    return 1.0 / (gj_pb_band(L) * sqrt((L - b) * (L + b)));
}

/* asin(x) - asin(y) for 0 <= y <= x <= 1 without the cancellation of the
 * naive difference for narrow intervals. */
static inline double gj_asin_diff(double x, double y)
{
    double direct = asin(x) - asin(y);
    if (direct > 0.25 * GJ_PI) return direct;
    double z = x * sqrt((1.0 - y) * (1.0 + y)) - y * sqrt((1.0 - x) * (1.0 + x));
    return asin(z);
}

/* Probability of |b| in [lo, hi] for the monodisperse P(b). */
static inline double gj_pb_mono_bin(double L, double lo, double hi)
{
    if (isinf(L)) return hi - lo;
    return gj_asin_diff(hi / L, lo / L) / gj_pb_band(L);
}

#endif

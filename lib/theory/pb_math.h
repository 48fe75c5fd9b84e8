/* Private: the closed forms of the monodisperse P(b), shared by pb.c and
 * dissipation.c. L = lambda / 2r >= 1; L = +inf is the dilute limit where
 * P(b) = 1. */
#ifndef GJ_LIB_PB_MATH_H
#define GJ_LIB_PB_MATH_H

#include <math.h>

#include "base/mathconst.h"

/* Width of the colliding band of approach angles, asin(1/L). Near L = 1
 * asin is ill-conditioned; atan(1 / sqrt(L^2 - 1)) is not, and L - 1 is
 * exact there. */
static inline double gj_pb_band(double L)
{
    if (isinf(L)) return 0.0;
    if (L < 2.0) return atan2(1.0, sqrt((L - 1.0) * (L + 1.0)));
    return asin(1.0 / L);
}

/* L sqrt(1 - (h/L)^2) = sqrt(L^2 - h^2) for 0 <= h <= 1 <= L, without the
 * cancellation of 1 - h/L near the dense limit and without overflow for
 * huge L. */
static inline double gj_pb_cos_scaled(double L, double h)
{
    if (L < 2.0) return sqrt((L - h) * (L + h));
    return L * sqrt((1.0 - h / L) * (1.0 + h / L));
}

/* P(b) = 1 / (asin(1/L) sqrt(L^2 - b^2)); for L -> inf, 1. */
static inline double gj_pb_mono_density(double L, double b)
{
    if (isinf(L)) return 1.0;
    return 1.0 / (gj_pb_band(L) * gj_pb_cos_scaled(L, b));
}

/* Probability of |b| in [lo, hi] for the monodisperse P(b):
 * (asin(hi/L) - asin(lo/L)) / asin(1/L), each asin as atan2(h, C(h)) with
 * C(h) = sqrt(L^2 - h^2) (well-conditioned up to h = L = 1). For a narrow
 * bin the difference of angles is asin(z) with
 *   z = (hi - lo)(hi + lo) / (hi C(lo) + lo C(hi)),
 * which cancels no more than hi - lo itself (exact for nearby ends). */
static inline double gj_pb_mono_bin(double L, double lo, double hi)
{
    if (isinf(L)) return hi - lo;
    if (hi == lo) return 0.0;
    double c_hi = gj_pb_cos_scaled(L, hi), c_lo = gj_pb_cos_scaled(L, lo);
    double direct = atan2(hi, c_hi) - atan2(lo, c_lo);
    double angle = direct > 0.25 * GJ_PI
                       ? direct
                       : asin((hi - lo) * ((hi + lo) / (hi * c_lo + lo * c_hi)));
    return angle / gj_pb_band(L);
}

#endif

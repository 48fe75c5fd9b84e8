/* Distribution functions; see stats.h. */
#include "base/stats.h"

#include <float.h>
#include <math.h>

/* ln sqrt(2 pi) */
#define GJ_LN_SQRT_2PI 0.918938533204672741780329736406
#define GAMMA_EPS 1e-15
#define GAMMA_MAX_ITER 1000000

/* ln Gamma(x) - [(x - 1/2) ln x - x + ln sqrt(2 pi)] for x >= 10: the
 * Stirling series sum_k B_2k / (2k (2k - 1) x^(2k - 1)), eight terms; the
 * first omitted term is below 2e-18 at x = 10. */
static double lgamma_correction(double x)
{
    static const double c[] = {
        1.0 / 12.0,   -1.0 / 360.0,      1.0 / 1260.0, -1.0 / 1680.0,
        1.0 / 1188.0, -691.0 / 360360.0, 1.0 / 156.0,  -3617.0 / 122400.0,
    };
    const double r = 1.0 / x, r2 = r * r;
    double s = c[7];
    for (int k = 6; k >= 0; k--) s = c[k] + r2 * s;
    return r * s;
}


double gj_stat_lngamma(double a)
{
    /* Shift up to a >= 15, where the series' truncation is below 1e-19. */
    double prod = 1.0;
    while (a < 15.0) {
        prod *= a;
        a += 1.0;
    }
    return (a - 0.5) * log(a) - a + GJ_LN_SQRT_2PI + lgamma_correction(a) - log(prod);
}

/* x^a e^-x / Gamma(a), in logs so that large a and x do not overflow. */
static double front(double a, double x)
{
    return exp(a * log(x) - x - gj_stat_lngamma(a));
}

int gj_stat_gamma_q(double a, double x, double *q)
{
    if (!(a > 0.0 && a < INFINITY) || !(x >= 0.0)) return -1;
    if (x == 0.0) {
        *q = 1.0;
        return 0;
    }
    if (isinf(x)) {
        *q = 0.0;
        return 0;
    }
    if (x < a + 1.0) {
        /* P(a, x) = front / a * sum_n x^n / ((a + 1) ... (a + n)). */
        double term = 1.0 / a, sum = term, ap = a;
        for (int n = 0; n < GAMMA_MAX_ITER; n++) {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if (fabs(term) < fabs(sum) * GAMMA_EPS) {
                double p = sum * front(a, x);
                *q = p >= 1.0 ? 0.0 : 1.0 - p;
                return 0;
            }
        }
        return -1;
    }
    /* Q(a, x) = front * 1 / (x + 1 - a - 1 (1 - a) / (x + 3 - a - ...)). */
    const double tiny = DBL_MIN / DBL_EPSILON;
    double b = x + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, h = d;
    for (int i = 1; i < GAMMA_MAX_ITER; i++) {
        double an = -(double)i * ((double)i - a);
        b += 2.0;
        d = an * d + b;
        if (fabs(d) < tiny) d = tiny;
        c = b + an / c;
        if (fabs(c) < tiny) c = tiny;
        d = 1.0 / d;
        double delta = d * c;
        h *= delta;
        if (fabs(delta - 1.0) < GAMMA_EPS) {
            *q = h * front(a, x);
            return 0;
        }
    }
    return -1;
}

int gj_stat_chi2_q(double chi2, double dof, double *q)
{
    return gj_stat_gamma_q(0.5 * dof, 0.5 * chi2, q);
}


double gj_stat_chi2_1_q(double x)
{
    if (!(x > 0.0)) return 1.0;
    return erfc(sqrt(0.5 * x));
}

double gj_stat_lbeta(double a, double b)
{
    const double p = a < b ? a : b, q = a < b ? b : a;
    if (p >= 10.0) {
        const double corr = lgamma_correction(p) + lgamma_correction(q) - lgamma_correction(p + q);
        return -0.5 * log(q) + GJ_LN_SQRT_2PI + corr + (p - 0.5) * log(p / (p + q)) +
               q * log1p(-p / (p + q));
    }
    if (q >= 10.0) {
        /* tgamma (unlike lgamma) touches no global state. */
        const double corr = lgamma_correction(q) - lgamma_correction(p + q);
        return log(tgamma(p)) + corr + p - p * log(p + q) + (q - 0.5) * log1p(-p / (p + q));
    }
    return log(tgamma(p) * (tgamma(q) / tgamma(p + q)));
}

/* Continued fraction for I_x(a, b) (x^a (1 - x)^b / (a B(a, b)) times it),
 * modified Lentz; converges fast for x < (a + 1) / (a + b + 2).
 *
 * Evaluated in long double, with x passed in long double: for large a and x
 * near 1 the value's relative condition number with respect to x is about
 * a / (1 - x) (1e3..1e4 for F(1, 1e4) tails), so the rounding of x to a
 * double alone would cost that many ulps. The callers form x = 1 - y in long
 * double from the accurate y. Where long double is double this degrades to
 * double accuracy, with a looser stopping tolerance so it still stops. */
static int beta_cf(double a_, double b_, long double x, double *out)
{
    const long double tiny = 1e-300L;
    const long double eps = 4.0L * LDBL_EPSILON > 1e-17L ? 4.0L * LDBL_EPSILON : 1e-17L;
    const long double a = a_, b = b_;
    const int max_iter = 100000;
    const long double qab = a + b, qap = a + 1.0L, qam = a - 1.0L;
    long double c = 1.0L, d = 1.0L - qab * x / qap;
    if (fabsl(d) < tiny) d = tiny;
    d = 1.0L / d;
    long double h = d;
    for (int m = 1; m <= max_iter; m++) {
        const long double dm = (long double)m, m2 = 2.0L * dm;
        long double aa = dm * (b - dm) * x / ((qam + m2) * (a + m2));
        d = 1.0L + aa * d;
        if (fabsl(d) < tiny) d = tiny;
        c = 1.0L + aa / c;
        if (fabsl(c) < tiny) c = tiny;
        d = 1.0L / d;
        h *= d * c;
        aa = -(a + dm) * (qab + dm) * x / ((a + m2) * (qap + m2));
        d = 1.0L + aa * d;
        if (fabsl(d) < tiny) d = tiny;
        c = 1.0L + aa / c;
        if (fabsl(c) < tiny) c = tiny;
        d = 1.0L / d;
        const long double del = d * c;
        h *= del;
        if (fabsl(del - 1.0L) < eps) {
            *out = (double)h;
            return 0;
        }
    }
    return -1;
}

/* x^a y^b / B(a, b), with y = 1 - x given accurately: the logarithm of
 * whichever of x, y is above 1/2 is taken as log1p of minus the other, so
 * that a ln x stays accurate when x is close to 1 and a is large; the
 * exponent (|a ln x| reaches hundreds in deep tails) is summed in long
 * double. */
static double beta_front(double x, double y, double a, double b)
{
    if (x == 0.0 || y == 0.0) return 0.0;
    const long double lx = x > 0.5 ? log1pl(-(long double)y) : logl(x);
    const long double ly = y > 0.5 ? log1pl(-(long double)x) : logl(y);
    return (double)expl(a * lx + b * ly - gj_stat_lbeta(a, b));
}

int gj_stat_beta_reg(double x, double y, double a, double b, double *lower, double *upper)
{
    if (x <= 0.0) {
        *lower = 0.0;
        *upper = 1.0;
        return 0;
    }
    if (y <= 0.0) {
        *lower = 1.0;
        *upper = 0.0;
        return 0;
    }
    double cf;
    if (x < (a + 1.0) / (a + b + 2.0)) {
        if (beta_cf(a, b, x > 0.5 ? 1.0L - (long double)y : (long double)x, &cf) != 0) return -1;
        double lo = beta_front(x, y, a, b) * cf / a;
        if (lo > 1.0) lo = 1.0; /* rounding only */
        *lower = lo;
        *upper = 1.0 - lo;
    } else {
        if (beta_cf(b, a, y > 0.5 ? 1.0L - (long double)x : (long double)y, &cf) != 0) return -1;
        double up = beta_front(y, x, b, a) * cf / b;
        if (up > 1.0) up = 1.0; /* rounding only */
        *lower = 1.0 - up;
        *upper = up;
    }
    return 0;
}

int gj_stat_f1_q(double f, double nu, double *q)
{
    if (!(f > 0.0)) {
        *q = 1.0;
        return 0;
    }
    if (isinf(f)) {
        *q = 0.0;
        return 0;
    }
    /* P(F > f) = I_x(nu/2, 1/2) with x = nu / (nu + f); 1 - x = f / (nu + f)
     * is formed directly, never as 1 - x. */
    const double s = nu + f;
    double lower, upper;
    if (gj_stat_beta_reg(nu / s, f / s, 0.5 * nu, 0.5, &lower, &upper) != 0) return -1;
    (void)upper;
    *q = lower;
    return 0;
}

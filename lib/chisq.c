/* Chi-squared upper tail; see chisq.h. */
#include "chisq.h"

#include <float.h>
#include <math.h>

#include "mathconst.h"

#define CHISQ_EPS 1e-15
#define CHISQ_MAX_ITER 1000000

double gj_stat_lngamma(double a)
{
    /* Shift up to a >= 15, where six Stirling terms leave a truncation of
     * 3617 / (122400 a^15) < 1e-19. */
    double prod = 1.0;
    while (a < 15.0) {
        prod *= a;
        a += 1.0;
    }
    double ia = 1.0 / a, ia2 = ia * ia;
    double series =
        ia * (1.0 / 12.0 -
              ia2 * (1.0 / 360.0 -
                     ia2 * (1.0 / 1260.0 -
                            ia2 * (1.0 / 1680.0 - ia2 * (1.0 / 1188.0 - ia2 * 691.0 / 360360.0)))));
    return (a - 0.5) * log(a) - a + 0.5 * log(2.0 * GJ_PI) + series - log(prod);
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
        for (int n = 0; n < CHISQ_MAX_ITER; n++) {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if (fabs(term) < fabs(sum) * CHISQ_EPS) {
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
    for (int i = 1; i < CHISQ_MAX_ITER; i++) {
        double an = -(double)i * ((double)i - a);
        b += 2.0;
        d = an * d + b;
        if (fabs(d) < tiny) d = tiny;
        c = b + an / c;
        if (fabs(c) < tiny) c = tiny;
        d = 1.0 / d;
        double delta = d * c;
        h *= delta;
        if (fabs(delta - 1.0) < CHISQ_EPS) {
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

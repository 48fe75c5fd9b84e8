#include "base/quad.h"

#include <math.h>
#include <gsl/gsl_integration.h>

#define GJ_QUAD_MAX_INTERVALS 256

typedef struct {
    double a, b, value, err;
} interval;

typedef struct {
    gj_quad_fn f;
    void *params;
} closure;

static double trampoline(double x, void *p)
{
    const closure *c = p;
    return c->f(x, c->params);
}

static void rule(const gsl_function *fn, interval *iv)
{
    double resabs, resasc;
    gsl_integration_qk61(fn, iv->a, iv->b, &iv->value, &iv->err, &resabs, &resasc);
}

gj_status gj_quad(gj_quad_fn f, void *params, double a, double b, double epsabs,
                  double epsrel, double *result, double *abserr)
{
    closure c = {f, params};
    gsl_function fn = {trampoline, &c};
    interval iv[GJ_QUAD_MAX_INTERVALS];
    size_t n = 1;
    iv[0].a = a;
    iv[0].b = b;
    rule(&fn, &iv[0]);
    for (;;) {
        double total = 0, err = 0;
        size_t worst = 0;
        for (size_t i = 0; i < n; i++) {
            total += iv[i].value;
            err += iv[i].err;
            if (iv[i].err > iv[worst].err) worst = i;
        }
        double tol = fmax(epsabs, epsrel * fabs(total));
        if (err <= tol || n == GJ_QUAD_MAX_INTERVALS) {
            *result = total;
            *abserr = err;
            return err <= tol ? GJ_OK : GJ_ERR_NUMERIC;
        }
        /* Bisect the interval with the largest error estimate. */
        double mid = 0.5 * (iv[worst].a + iv[worst].b);
        if (!(mid > iv[worst].a && mid < iv[worst].b)) {
            /* The interval cannot be split further in double precision. */
            *result = total;
            *abserr = err;
            return GJ_ERR_NUMERIC;
        }
        iv[n].a = mid;
        iv[n].b = iv[worst].b;
        iv[worst].b = mid;
        rule(&fn, &iv[worst]);
        rule(&fn, &iv[n]);
        n++;
    }
}

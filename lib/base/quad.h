/* Private: adaptive Gauss-Kronrod quadrature built on GSL's fixed 61-point
 * rule. GSL's own adaptive drivers report failure through the GSL error
 * handler (abort by default); this one returns a status instead and needs no
 * allocation. */
#ifndef GJ_LIB_QUAD_H
#define GJ_LIB_QUAD_H

#include "granjet/common.h"

typedef double (*gj_quad_fn)(double x, void *params);

/* Integrates f over [a, b] until the estimated error is at most
 * max(epsabs, epsrel * |result|). Returns GJ_OK, or GJ_ERR_NUMERIC when the
 * subdivision limit is reached first (result and abserr still hold the best
 * estimate). */
gj_status gj_quad(gj_quad_fn f, void *params, double a, double b, double epsabs,
                  double epsrel, double *result, double *abserr);

#endif

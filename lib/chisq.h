/* Private: the upper tail of the chi-squared distribution, for the
 * goodness-of-fit test of bhist.c, written out so that no GSL routine that
 * can call the (aborting) GSL error handler is used and lgamma (which writes
 * the global signgam) is avoided. Pure functions: no state, safe from any
 * thread. */
#ifndef GJ_LIB_CHISQ_H
#define GJ_LIB_CHISQ_H

/* ln Gamma(a) for a > 0: Stirling series with six correction terms for
 * a >= 15 (truncation below 1e-19 there), the recurrence below; about
 * 1e-15 absolute. */
double gj_stat_lngamma(double a);

/* Regularised upper incomplete gamma function Q(a, x) = Gamma(a, x) /
 * Gamma(a), a > 0, x >= 0 (x = +inf gives 0). The series for P = 1 - Q
 * when x < a + 1, the continued fraction for Q (modified Lentz) otherwise,
 * each to a relative 1e-15. Returns 0, or -1 if the iteration did not
 * converge or the arguments are out of domain (*q unchanged). */
int gj_stat_gamma_q(double a, double x, double *q);

/* Upper tail P(X > chi2) of the chi-squared distribution with dof > 0
 * degrees of freedom: Q(dof / 2, chi2 / 2). Same return convention. */
int gj_stat_chi2_q(double chi2, double dof, double *q);

#endif

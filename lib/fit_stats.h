/* Private: the distribution tails the fit module needs, written out so that
 * no GSL routine that can call the (aborting) GSL error handler is used.
 * Pure functions: no state, safe from any thread. Derivations and accuracy:
 * doc/theory.md, section 6. */
#ifndef GJ_LIB_FIT_STATS_H
#define GJ_LIB_FIT_STATS_H

/* Upper tail P(X > x) of the chi-squared distribution with 1 degree of
 * freedom, erfc(sqrt(x / 2)), for x >= 0 (x = +inf gives 0). */
double gj_stat_chi2_1_q(double x);

/* ln B(a, b) for a, b > 0, without cancellation for large arguments
 * (Stirling series for arguments >= 10, as in R's lbeta). */
double gj_stat_lbeta(double a, double b);

/* Regularised incomplete beta function: *lower = I_x(a, b) and
 * *upper = 1 - I_x(a, b) = I_y(b, a), where the caller passes y = 1 - x
 * computed without cancellation. 0 <= x <= 1, a, b > 0. The continued
 * fraction (modified Lentz, in long double) is evaluated on the side where
 * it converges fast (x < (a + 1) / (a + b + 2) for I_x(a, b), else I_y(b, a))
 * and the other value is its complement. Returns 0, or -1 if the continued
 * fraction did not converge (outputs then unchanged). */
int gj_stat_beta_reg(double x, double y, double a, double b, double *lower, double *upper);

/* Upper tail P(F > f) of the F(1, nu) distribution, f >= 0 (+inf allowed),
 * nu > 0: I_{nu/(nu+f)}(nu/2, 1/2). Returns 0, or -1 if the continued
 * fraction did not converge (*q unchanged). */
int gj_stat_f1_q(double f, double nu, double *q);

#endif

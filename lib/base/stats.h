/* Private: the distribution functions the fits and the histogram tests need
 * (chi-squared, F(1, nu), incomplete gamma and beta), written out so that
 * no GSL routine that can call the (aborting) GSL error handler is used and
 * lgamma (which writes the global signgam) is avoided. One Stirling series
 * serves ln Gamma and ln B. Pure functions: no state, safe from any thread.
 * Derivations and accuracy: doc/theory.md, section 6. */
#ifndef GJ_LIB_STATS_H
#define GJ_LIB_STATS_H

/* ln Gamma(a) for a > 0: the Stirling series for a >= 15 (truncation below
 * 1e-19 there), the recurrence below; about 1e-15 absolute. */
double gj_stat_lngamma(double a);

/* ln B(a, b) for a, b > 0, without cancellation for large arguments
 * (Stirling series for arguments >= 10, as in R's lbeta). */
double gj_stat_lbeta(double a, double b);

/* Regularised upper incomplete gamma function Q(a, x) = Gamma(a, x) /
 * Gamma(a), a > 0, x >= 0 (x = +inf gives 0). The series for P = 1 - Q
 * when x < a + 1, the continued fraction for Q (modified Lentz) otherwise,
 * each to a relative 1e-15. Returns 0, or -1 if the iteration did not
 * converge or the arguments are out of domain (*q unchanged). */
int gj_stat_gamma_q(double a, double x, double *q);

/* Regularised incomplete beta function: *lower = I_x(a, b) and
 * *upper = 1 - I_x(a, b) = I_y(b, a), where the caller passes y = 1 - x
 * computed without cancellation. 0 <= x <= 1, a, b > 0. The continued
 * fraction (modified Lentz, in long double) is evaluated on the side where
 * it converges fast (x < (a + 1) / (a + b + 2) for I_x(a, b), else I_y(b, a))
 * and the other value is its complement. Returns 0, or -1 if the continued
 * fraction did not converge (outputs then unchanged). */
int gj_stat_beta_reg(double x, double y, double a, double b, double *lower, double *upper);

/* Upper tail P(X > chi2) of the chi-squared distribution with dof > 0
 * degrees of freedom: Q(dof / 2, chi2 / 2). Same return convention. */
int gj_stat_chi2_q(double chi2, double dof, double *q);

/* The same tail for 1 degree of freedom, erfc(sqrt(x / 2)), for x >= 0
 * (x = +inf gives 0). */
double gj_stat_chi2_1_q(double x);

/* Upper tail P(F > f) of the F(1, nu) distribution, f >= 0 (+inf allowed),
 * nu > 0: I_{nu/(nu+f)}(nu/2, 1/2). Returns 0, or -1 if the continued
 * fraction did not converge (*q unchanged). */
int gj_stat_f1_q(double f, double nu, double *q);

#endif

/* The stability polynomial and region of an explicit Runge-Kutta method (docs/model.md,
 * "Stability of the time steppers"): R(z) = sum_k coef[k] z^k from its Butcher table, for
 * classic RK4 (integrate/integrator_rk4.h's tableau) and SUNDIALS' ERK tables, and the
 * largest stable step along an eigenvalue's ray. Pure arithmetic. */
#ifndef APFSIM_STABILITY_POLYNOMIAL_H
#define APFSIM_STABILITY_POLYNOMIAL_H

enum { STABILITY_MAX_DEGREE = 16 };

/* The stability polynomial R(z) = sum_k coef[k] z^k of an explicit Butcher table (s
 * stages, A row-major s x s, strictly lower triangular, weights b): coef[k] = b^T A^(k-1) 1.
 * Returns the degree (<= s), or -1 for s outside [1, STABILITY_MAX_DEGREE]. */
int stability_polynomial(int stages, const double *A, const double *b, double *coef);
/* The same with weights over a common denominator (b = weight / denominator, as in
 * integrator_rk4.h): coef[k] = (weight^T A^(k-1) 1) / denominator, one rounding per
 * coefficient (classic RK4's come out exactly 1, 1, 1/2, 1/6, 1/24). */
int stability_polynomial_weighted(int stages, const double *A, const double *weight, double denominator,
                                  double *coef);
/* Classic RK4's, exact, from its tableau (the weighted form above). Returns the degree, 4. */
int stability_polynomial_rk4(double coef[STABILITY_MAX_DEGREE + 1]);
/* The polynomial of "rk4" (its tableau's b = weight / denominator, the b^T A^(k-1) 1 form of
 * every table) or a SUNDIALS ERK table name (ARKodeButcherTable_LoadERKByName). Returns
 * the degree, or -1 for an unknown name. */
int stability_polynomial_of(const char *method, double coef[STABILITY_MAX_DEGREE + 1]);

/* The largest h with |R(t lambda)| <= 1 for all t in (0, h] (lambda = re + i im).
 * A growing mode (re > 0) is taken on the imaginary axis (its ray is never in the
 * region); returns HUGE_VAL for lambda = 0 or a real positive lambda. */
double stability_ray_limit(const double *coef, int degree, double re, double im);

#endif

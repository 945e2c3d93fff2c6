/* Stability polynomials and regions (see stability_polynomial.h). */
#include "analysis/stability_polynomial.h"

#include "integrate/integrator_rk4.h"

#include <arkode/arkode_butcher_erk.h>
#include <complex.h>
#include <math.h>
#include <string.h>

int stability_polynomial_weighted(int stages, const double *A, const double *weight, double denominator,
                                  double *coef)
{
    double w[STABILITY_MAX_DEGREE], next[STABILITY_MAX_DEGREE];
    if (stages < 1 || stages > STABILITY_MAX_DEGREE) return -1;
    for (int k = 0; k < stages; ++k)
        w[k] = 1;
    coef[0] = 1;
    int degree = 0;
    for (int k = 1; k <= stages; ++k) { /* w = A^(k-1) 1 */
        double sum = 0;
        for (int i = 0; i < stages; ++i)
            sum += weight[i] * w[i];
        coef[k] = sum / denominator;
        if (sum != 0) degree = k;
        for (int i = 0; i < stages; ++i) {
            next[i] = 0;
            for (int j = 0; j < stages; ++j)
                next[i] += A[i * stages + j] * w[j];
        }
        memcpy(w, next, sizeof w);
    }
    return degree;
}

int stability_polynomial(int stages, const double *A, const double *b, double *coef)
{
    return stability_polynomial_weighted(stages, A, b, 1, coef);
}

/* RK4's tableau as the row-major A the polynomials take. */
static void rk4_matrix(double A[RK4_STAGE_COUNT * RK4_STAGE_COUNT])
{
    for (int i = 0; i < RK4_STAGE_COUNT; ++i)
        for (int j = 0; j < RK4_STAGE_COUNT; ++j)
            A[i * RK4_STAGE_COUNT + j] = rk4_classic.a[i][j];
}

int stability_polynomial_rk4(double coef[STABILITY_MAX_DEGREE + 1])
{
    double A[RK4_STAGE_COUNT * RK4_STAGE_COUNT];
    rk4_matrix(A);
    memset(coef, 0, (STABILITY_MAX_DEGREE + 1) * sizeof *coef);
    return stability_polynomial_weighted(RK4_STAGE_COUNT, A, rk4_classic.weight, rk4_classic.denominator, coef);
}

int stability_polynomial_of(const char *method, double coef[STABILITY_MAX_DEGREE + 1])
{
    memset(coef, 0, (STABILITY_MAX_DEGREE + 1) * sizeof *coef);
    if (strcmp(method, "rk4") == 0) {
        double A[RK4_STAGE_COUNT * RK4_STAGE_COUNT], b[RK4_STAGE_COUNT];
        rk4_matrix(A);
        for (int i = 0; i < RK4_STAGE_COUNT; ++i)
            b[i] = rk4_classic.weight[i] / rk4_classic.denominator;
        return stability_polynomial(RK4_STAGE_COUNT, A, b, coef);
    }
    if (strncmp(method, "ARKODE_", 7) != 0) return -1;
    ARKodeButcherTable table = ARKodeButcherTable_LoadERKByName(method);
    if (!table) return -1;
    int s = table->stages;
    int degree = -1;
    if (s <= STABILITY_MAX_DEGREE) {
        double A[STABILITY_MAX_DEGREE * STABILITY_MAX_DEGREE], b[STABILITY_MAX_DEGREE];
        for (int i = 0; i < s; ++i) {
            b[i] = table->b[i];
            for (int j = 0; j < s; ++j)
                A[i * s + j] = table->A[i][j];
        }
        degree = stability_polynomial(s, A, b, coef);
    }
    ARKodeButcherTable_Free(table);
    return degree;
}

static double poly_abs2(const double *coef, int degree, double complex z)
{
    double complex value = coef[degree];
    for (int k = degree - 1; k >= 0; --k)
        value = value * z + coef[k];
    return creal(value) * creal(value) + cimag(value) * cimag(value);
}

double stability_ray_limit(const double *coef, int degree, double re, double im)
{
    if (re > 0) re = 0; /* a growing mode: its ray never lies in the region; use its frequency */
    double magnitude = hypot(re, im);
    if (!(magnitude > 0)) return HUGE_VAL;
    double complex u = (re + I * im) / magnitude;
    const double dt = 0.002, t_max = 60, bound = 1 + 1e-12;
    double before = 0;
    for (double t = dt; t <= t_max; t += dt) {
        if (poly_abs2(coef, degree, t * u) > bound) {
            double lo = before, hi = t;
            for (int k = 0; k < 60; ++k) {
                double mid = 0.5 * (lo + hi);
                if (poly_abs2(coef, degree, mid * u) > bound)
                    hi = mid;
                else
                    lo = mid;
            }
            return lo / magnitude;
        }
        before = t;
    }
    return HUGE_VAL;
}

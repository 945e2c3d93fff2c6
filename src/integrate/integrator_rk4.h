/* The hand-written classic RK4 with fixed step, in its two couplings (docs/model.md):
 * stage coupling shares every stage's state (exactly RK4 of the centralized system);
 * step coupling holds u_i - f_i from the step's sample (the 2005 program's scheme).
 * Used through integrator.h. The integrator owns its stages: the right-hand side
 * (dynamics.h) gives derivatives, robot by robot, and the stage loop here combines them
 * with the tableau below, the only copy of RK4's coefficients.
 *
 * States: the integrator's y holds the owned robots (dynamics.h's layout, 4 doubles per
 * robot: x, y, vx, vy); with the energy budget on, the integrals dyn->work (WORK_*) are
 * extra states of the same steps. */
#ifndef APFSIM_INTEGRATOR_RK4_H
#define APFSIM_INTEGRATOR_RK4_H

#include "integrate/integrator.h"

enum { RK4_STAGE_COUNT = 4 };

/* An explicit Runge-Kutta method's Butcher tableau (A, b, c), its weights as small integers
 * over a common denominator: b_i = weight[i] / denominator. A step then adds
 * h / denominator (weight . k), in this order (sum = k1, sum += 2 k2, sum += 2 k3,
 * y += h/6 (sum + k4) for classic RK4): the partial sums need no rounded 1/6 or 1/3, and
 * the stability polynomial's coefficients come out exact (analysis/stability_polynomial.h). */
typedef struct rk4_tableau {
    double a[RK4_STAGE_COUNT][RK4_STAGE_COUNT]; /* A: stage i's state is y + h sum_j a[i][j] k_j */
    double c[RK4_STAGE_COUNT];                  /* the nodes, c_i = sum_j a[i][j] */
    double weight[RK4_STAGE_COUNT];             /* b_i times denominator */
    double denominator;
} rk4_tableau;

/* Classic RK4:   0  |
 *               1/2 | 1/2
 *               1/2 | 0    1/2
 *                1  | 0    0    1
 *               ----+--------------------
 *                   | 1/6  1/3  1/3  1/6    (weights 1 2 2 1, denominator 6)
 * The fused stage loop builds each stage's state from the last derivative alone,
 * y + h a[s][s-1] k_{s-1}: it needs A zero off its subdiagonal, as here. */
extern const rk4_tableau rk4_classic;

/* The integrator of simulation.integrator = "rk4" (see integrator_create). */
integrator *rk4_create(const apf_params *params, dynamics *dyn, double *y, diagnostics *diag);

#endif

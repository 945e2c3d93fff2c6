/* The hand-written classic RK4 with fixed step, in its two couplings (docs/model.md):
 * stage coupling gathers every stage's state (exactly RK4 of the centralized system);
 * step coupling holds u_i - f_i from the step's sample (the 2005 program's scheme). */
#ifndef APFSIM_INTEGRATOR_RK4_H
#define APFSIM_INTEGRATOR_RK4_H

#include "apfsim/dynamics.h"

typedef struct rk4 {
    int n;         /* doubles in the local state */
    double *slope; /* k of the current stage; owned */
    double *sum;   /* k1 + 2 k2 + 2 k3 + k4 so far; owned */
    double *stage; /* the stage state; owned */
} rk4;

int rk4_init(rk4 *rk, int n_values);
void rk4_destroy(rk4 *rk);

/* Advances y_local by one step h. On entry dyn->states must hold every robot's state at
 * the start of the step (dynamics_gather), which gives k1 without another exchange.
 * Stage coupling makes 3 more gathers; step coupling none. */
void rk4_step(rk4 *rk, dynamics *dyn, int coupling, double h, double *y_local);

#endif

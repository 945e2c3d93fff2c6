/* The hand-written classic RK4 with fixed step, in its two couplings (docs/model.md):
 * stage coupling shares every stage's state (exactly RK4 of the centralized system);
 * step coupling holds u_i - f_i from the step's sample (the 2005 program's scheme).
 * Used through integrator.h. */
#ifndef APFSIM_INTEGRATOR_RK4_H
#define APFSIM_INTEGRATOR_RK4_H

#include "integrate/integrator.h"

/* The integrator of simulation.integrator = "rk4" (see integrator_create). */
integrator *rk4_create(const apf_params *params, dynamics *dyn, double *y, diagnostics *diag);

#endif

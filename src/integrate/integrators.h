/* The choice of integrator by simulation.integrator: the one file that names each
 * integrator (integrator.h is the interface they share). */
#ifndef APFSIM_INTEGRATORS_H
#define APFSIM_INTEGRATORS_H

#include "integrate/integrator.h"

/* Checks the chosen integrator's own settings (ARKode's methods and combinations); every
 * problem goes to diag. Returns 0 or -1. Needs no MPI. */
int integrator_check_params(const apf_params *params, diagnostics *diag);
/* Creates the integrator chosen by params at t_start for y (wrapped, not copied) and
 * shares the initial state. Every rank calls it. Returns NULL with the problem in diag
 * (on the ranks where it failed). */
integrator *integrator_create(const apf_params *params, dynamics *dyn, double *y, diagnostics *diag);

#endif

/* The choice of integrator (see integrators.h). */
#include "integrate/integrators.h"

#include "integrate/integrator_arkode.h"
#include "integrate/integrator_rk4.h"

int integrator_check_params(const apf_params *params, diagnostics *diag)
{
    return params->integrator == INTEGRATOR_ARKODE ? arkode_check_params(params, diag) : 0;
}

integrator *integrator_create(const apf_params *params, dynamics *dyn, double *y, diagnostics *diag)
{
    if (params->integrator == INTEGRATOR_ARKODE) return arkode_create(params, dyn, y, diag);
    return rk4_create(params, dyn, y, diag);
}

/* The integrator interface (see integrator.h): creation by kind, then dispatch. */
#include "integrate/integrator.h"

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

int integrator_advance(integrator *it, long to_step, diagnostics *diag)
{
    return it->ops->advance(it, to_step, diag);
}

int integrator_restart(integrator *it, long step, diagnostics *diag) { return it->ops->restart(it, step, diag); }

void integrator_get_stats(const integrator *it, integrator_stats *stats) { it->ops->get_stats(it, stats); }

void integrator_describe(const integrator *it, char *buffer, size_t size)
{
    it->ops->describe(it, buffer, size);
}

const char *integrator_name(const integrator *it) { return it->ops->name; }

void integrator_destroy(integrator *it)
{
    if (it) it->ops->destroy(it);
}

/* Placeholder until the ARKode adapter lands: refuses integrator = "arkode" clearly. */
#include "apfsim/integrator_arkode.h"

#include <stdlib.h>

int arkode_check_params(const apf_params *params, diagnostics *diag)
{
    (void)params;
    diagnostics_add(diag, "%s: simulation.integrator: \"arkode\" is not available in this build yet",
                    params->config_path);
    return -1;
}

arkode_integrator *arkode_create(const apf_params *params, dynamics *dyn, double *y_local, int n_local,
                                 diagnostics *diag)
{
    (void)params, (void)dyn, (void)y_local, (void)n_local;
    diagnostics_add(diag, "ARKode is not available in this build");
    return NULL;
}

int arkode_advance(arkode_integrator *ark, double t_next, diagnostics *diag)
{
    (void)ark, (void)t_next, (void)diag;
    return -1;
}

void arkode_get_stats(const arkode_integrator *ark, arkode_stats *stats)
{
    (void)ark;
    *stats = (arkode_stats){0};
}

void arkode_destroy(arkode_integrator *ark) { (void)ark; }

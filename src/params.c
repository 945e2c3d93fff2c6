/* The resolved parameters (see params.h). */
#include "apfsim/params.h"

#include <stdlib.h>
#include <string.h>

void params_destroy(apf_params *params)
{
    free(params->obstacles);
    free(params->edges);
    free(params->edge_names);
    free(params->robots);
    memset(params, 0, sizeof *params);
}

double params_step(const apf_params *params)
{
    return (params->t_end - params->t_start) / (double)params->steps;
}

double params_time(const apf_params *params, long n)
{
    if (n == params->steps) return params->t_end; /* exactly, whatever the rounding */
    return params->t_start + (double)n * params_step(params);
}

/* The resolved parameters (see params.h). */
#include "base/params.h"

#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char *params_robot_name(const apf_params *params, long k, char buffer[APF_NAME_MAX])
{
    if (params->robots) return params->robots[k].name;
    snprintf(buffer, APF_NAME_MAX, "r%ld", k); /* generated robots are named by index */
    return buffer;
}

double params_robot_mass(const apf_params *params, long k)
{
    return params->robots ? params->robots[k].mass : params->layout.mass;
}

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

bool params_name_is_safe(const char *name)
{
    if (!*name) return false;
    for (const char *p = name; *p; ++p)
        if (!isalnum((unsigned char)*p) && *p != '_' && *p != '-' && *p != '.') return false;
    return true;
}

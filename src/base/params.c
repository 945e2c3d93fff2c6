/* The resolved parameters (see params.h). */
#include "base/params.h"

#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

bool params_names_on_owners(const apf_params *params)
{
    return params->spread && params->layout.head.given && params->layout.kind == LAYOUT_FILE;
}

/* Robot k's place in the owned table, or -1. */
static long owned_at(const apf_owned_robots *owned, apf_index k)
{
    long lo = 0, hi = owned->count - 1;
    while (lo <= hi) {
        long mid = lo + (hi - lo) / 2;
        if (owned->index[mid] == k) return mid;
        if (owned->index[mid] < k)
            lo = mid + 1;
        else
            hi = mid - 1;
    }
    return -1;
}

const char *params_robot_name(const apf_params *params, apf_index k, char buffer[APF_NAME_MAX])
{
    if (params->robots) return params->robots[k].name;
    if (params_names_on_owners(params)) {
        long at = owned_at(&params->owned, k);
        return at >= 0 ? params->owned.name[at] : NULL;
    }
    snprintf(buffer, APF_NAME_MAX, "r%" PRId64, k); /* generated robots are named by index */
    return buffer;
}

double params_robot_radius(const apf_params *params, apf_index k)
{
    return params->robots ? params->robots[k].body_radius : params->layout.body_radius;
}

const apf_model_keys *params_robot_model(const apf_params *params, apf_index k)
{
    return params->robots ? &params->robots[k].model : &params->layout.model;
}

int params_model(const apf_params *params)
{
    return params->robots && params->n_robots > 0 ? params->robots[0].model.model : params->layout.model.model;
}

bool params_uniform_radius(const apf_params *params, double *radius)
{
    *radius = params->layout.body_radius;
    return !params->robots;
}

double params_body_radius_max(const apf_params *params)
{
    if (!params->robots) return params->layout.body_radius;
    double largest = 0;
    for (apf_index k = 0; k < params->n_robots; ++k)
        if (params->robots[k].body_radius > largest) largest = params->robots[k].body_radius;
    return largest;
}

int params_contact_mode(const apf_params *params)
{
    if (params->contact != CONTACT_AUTO) return params->contact;
    return params_body_radius_max(params) > 0 ? CONTACT_STOP : CONTACT_IGNORE;
}

bool params_safety_on(const apf_params *params)
{
    return params->has_safety && params->safety_type == SAFETY_BARRIER;
}

double params_contact_skin(const apf_params *params)
{
    return params->contact_skin > 0 ? params->contact_skin : params_body_radius_max(params);
}

double params_robot_mass(const apf_params *params, apf_index k)
{
    if (params->robots) return params->robots[k].mass;
    if (params_names_on_owners(params)) {
        long at = owned_at(&params->owned, k);
        return at >= 0 ? params->owned.mass[at] : NAN;
    }
    return params->layout.mass;
}

uint64_t params_name_hash(const char *name)
{
    uint64_t h = 1469598103934665603ULL; /* FNV-1a */
    for (const unsigned char *p = (const unsigned char *)name; *p; ++p)
        h = (h ^ *p) * 1099511628211ULL;
    return h;
}

void params_destroy(apf_params *params)
{
    free(params->obstacles);
    free(params->edges);
    free(params->edge_names);
    free(params->robots);
    free(params->robots_z);
    free(params->owned.index);
    free(params->owned.name);
    free(params->owned.mass);
    memset(params, 0, sizeof *params);
}

apf_robot_z params_robot_z(const apf_params *params, apf_index k)
{
    return params->robots_z ? params->robots_z[k] : (apf_robot_z){0, 0, 0};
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

/* ------------------------------------------------------------------------------------ */
/* Per-robot goals                                                                       */
/* ------------------------------------------------------------------------------------ */

bool params_has_goals(const apf_params *params)
{
    if (params->layout.head.given) return params->layout.target_offset;
    for (apf_index k = 0; k < params->n_robots && params->robots; ++k)
        if (params->robots[k].has_target) return true;
    return false;
}

void params_layout_centre(const apf_params *params, double centre[2])
{
    const apf_layout *l = &params->layout;
    if (l->kind == LAYOUT_GRID) {
        centre[0] = l->origin[0] + 0.5 * (double)(l->cols - 1) * l->spacing;
        centre[1] = l->origin[1] + 0.5 * (double)(l->rows - 1) * l->spacing;
    } else {
        centre[0] = l->center[0];
        centre[1] = l->center[1];
    }
    centre[0] += params->start_offset[0];
    centre[1] += params->start_offset[1];
}

void params_robot_goal(const apf_params *params, apf_index k, const double q0[2], double goal[2])
{
    goal[0] = params->target[0];
    goal[1] = params->target[1];
    if (params->layout.head.given) {
        if (!params->layout.target_offset) return;
        double centre[2];
        params_layout_centre(params, centre);
        goal[0] += q0[0] - centre[0];
        goal[1] += q0[1] - centre[1];
    } else if (params->robots && params->robots[k].has_target) {
        goal[0] = params->robots[k].target[0];
        goal[1] = params->robots[k].target[1];
    }
}

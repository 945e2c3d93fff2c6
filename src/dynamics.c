/* The right-hand side (see dynamics.h). */
#include "apfsim/dynamics.h"

#include <stdlib.h>
#include <string.h>

int dynamics_init(dynamics *dyn, const apf_params *params, const potential *pot, const formation *form,
                  exchange *ex)
{
    memset(dyn, 0, sizeof *dyn);
    dyn->pot = pot;
    dyn->form = form;
    dyn->ex = ex;
    dyn->n_global = params->n_robots;
    dyn->first = exchange_first(ex);
    dyn->count = exchange_count(ex);
    dyn->law = params->law;
    dyn->gain = params->gain;
    dyn->damping = params->damping;
    size_t local = dyn->count > 0 ? (size_t)dyn->count : 1;
    dyn->mass = calloc(local, sizeof *dyn->mass);
    dyn->states = calloc(STATE_PER_ROBOT * (size_t)dyn->n_global, sizeof *dyn->states);
    dyn->force = calloc(2 * local, sizeof *dyn->force);
    dyn->held = calloc(2 * local, sizeof *dyn->held);
    dyn->direction = calloc(STATE_PER_ROBOT * (size_t)dyn->n_global, sizeof *dyn->direction);
    if (!dyn->mass || !dyn->states || !dyn->force || !dyn->held || !dyn->direction) {
        dynamics_destroy(dyn);
        return -1;
    }
    for (int l = 0; l < dyn->count; ++l)
        dyn->mass[l] = params->robots[dyn->first + l].mass;
    return 0;
}

void dynamics_destroy(dynamics *dyn)
{
    free(dyn->mass);
    free(dyn->states);
    free(dyn->force);
    free(dyn->held);
    free(dyn->direction);
    memset(dyn, 0, sizeof *dyn);
}

void dynamics_gather(dynamics *dyn, const double *y_local) { exchange_gather(dyn->ex, y_local, dyn->states); }

/* u_i of a robot at q. */
static void control_input(const dynamics *dyn, const double q[2], double u[2])
{
    if (dyn->law == LAW_NORMALIZED) {
        double direction[2];
        potential_descent(dyn->pot, q, direction);
        u[0] = dyn->gain * direction[0];
        u[1] = dyn->gain * direction[1];
    } else {
        double grad[2];
        potential_gradient(dyn->pot, q, grad);
        u[0] = -dyn->gain * grad[0];
        u[1] = -dyn->gain * grad[1];
    }
}

void dynamics_derivative(dynamics *dyn, double *ydot_local)
{
    formation_forces(dyn->form, dyn->states, dyn->first, dyn->count, dyn->force);
    for (int l = 0; l < dyn->count; ++l) {
        const double *s = dyn->states + STATE_PER_ROBOT * (size_t)(dyn->first + l);
        double *d = ydot_local + STATE_PER_ROBOT * (size_t)l;
        double u[2];
        control_input(dyn, s, u);
        d[0] = s[2];
        d[1] = s[3];
        d[2] = (u[0] - dyn->damping * s[2] - dyn->force[2 * l]) / dyn->mass[l];
        d[3] = (u[1] - dyn->damping * s[3] - dyn->force[2 * l + 1]) / dyn->mass[l];
    }
    dyn->evaluations++;
}

void dynamics_rhs(dynamics *dyn, const double *y_local, double *ydot_local)
{
    dynamics_gather(dyn, y_local);
    dynamics_derivative(dyn, ydot_local);
}

/* ------------------------------------------------------------------------------------ */
/* The IMEX split (ARKode imex): the terms of dynamics_derivative in two parts           */
/* ------------------------------------------------------------------------------------ */

void dynamics_rhs_nonstiff(dynamics *dyn, const double *y_local, double *ydot_local)
{
    for (int l = 0; l < dyn->count; ++l) {
        const double *s = y_local + STATE_PER_ROBOT * (size_t)l;
        double *d = ydot_local + STATE_PER_ROBOT * (size_t)l;
        double u[2];
        control_input(dyn, s, u);
        d[0] = 0;
        d[1] = 0;
        d[2] = (u[0] - dyn->damping * s[2]) / dyn->mass[l];
        d[3] = (u[1] - dyn->damping * s[3]) / dyn->mass[l];
    }
}

/* The stiff part's shape, shared by the part itself and its (linear in w) Jacobian
 * product: d(q)/dt = the velocities of x, d(v)/dt = -dyn->force / m. */
static void stiff_assemble(const dynamics *dyn, const double *x_local, double *out_local)
{
    for (int l = 0; l < dyn->count; ++l) {
        const double *x = x_local + STATE_PER_ROBOT * (size_t)l;
        double *d = out_local + STATE_PER_ROBOT * (size_t)l;
        d[0] = x[2];
        d[1] = x[3];
        d[2] = -dyn->force[2 * l] / dyn->mass[l];
        d[3] = -dyn->force[2 * l + 1] / dyn->mass[l];
    }
}

void dynamics_rhs_stiff(dynamics *dyn, const double *y_local, double *ydot_local)
{
    dynamics_gather(dyn, y_local);
    formation_forces(dyn->form, dyn->states, dyn->first, dyn->count, dyn->force);
    stiff_assemble(dyn, y_local, ydot_local);
}

void dynamics_stiff_jacobian_times(dynamics *dyn, const double *y_local, const double *w_local,
                                   double *jw_local)
{
    dynamics_gather(dyn, y_local);
    exchange_gather(dyn->ex, w_local, dyn->direction);
    formation_forces_derivative(dyn->form, dyn->states, dyn->direction, dyn->first, dyn->count, dyn->force);
    stiff_assemble(dyn, w_local, jw_local);
}

/* ------------------------------------------------------------------------------------ */
/* Step coupling                                                                         */
/* ------------------------------------------------------------------------------------ */

void dynamics_hold(dynamics *dyn)
{
    formation_forces(dyn->form, dyn->states, dyn->first, dyn->count, dyn->force);
    for (int l = 0; l < dyn->count; ++l) {
        const double *s = dyn->states + STATE_PER_ROBOT * (size_t)(dyn->first + l);
        double u[2];
        control_input(dyn, s, u);
        dyn->held[2 * l] = u[0] - dyn->force[2 * l];
        dyn->held[2 * l + 1] = u[1] - dyn->force[2 * l + 1];
    }
}

void dynamics_held_derivative(dynamics *dyn, const double *y_local, double *ydot_local)
{
    for (int l = 0; l < dyn->count; ++l) {
        const double *s = y_local + STATE_PER_ROBOT * (size_t)l;
        double *d = ydot_local + STATE_PER_ROBOT * (size_t)l;
        d[0] = s[2];
        d[1] = s[3];
        d[2] = (dyn->held[2 * l] - dyn->damping * s[2]) / dyn->mass[l];
        d[3] = (dyn->held[2 * l + 1] - dyn->damping * s[3]) / dyn->mass[l];
    }
    dyn->evaluations++;
}

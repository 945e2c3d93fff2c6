/* The right-hand side (see dynamics.h). */
#include "integrate/dynamics.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

int dynamics_init(dynamics *dyn, const apf_params *params, const potential *pot, const partition *pt,
                  exchange *ex)
{
    memset(dyn, 0, sizeof *dyn);
    dyn->pot = pot;
    dyn->pt = pt;
    dyn->part = &pt->part;
    dyn->ex = ex;
    dyn->n_owned = pt->n_owned;
    dyn->n_local = pt->n_local;
    dyn->offset = pt->offset;
    dyn->law = params->law;
    dyn->gain = params->gain;
    dyn->damping = params->damping;
    dyn->quadratic_gradient = pot->type == POTENTIAL_QUADRATIC && params->law == LAW_GRADIENT &&
                              pot->gradient == GRADIENT_ANALYTIC;
    dyn->target[0] = pot->target[0];
    dyn->target[1] = pot->target[1];
    size_t owned = dyn->n_owned > 0 ? (size_t)dyn->n_owned : 1;
    size_t local = dyn->n_local > 0 ? (size_t)dyn->n_local : 1;
    dyn->mass = calloc(owned, sizeof *dyn->mass);
    dyn->states = calloc(STATE_PER_ROBOT * local, sizeof *dyn->states);
    dyn->force = calloc(2 * local, sizeof *dyn->force);
    /* only for the schemes that use them: the step coupling's held inputs, ARKode's
     * Jacobian-vector direction (IMEX) */
    bool step = params->coupling == COUPLING_STEP, arkode = params->integrator == INTEGRATOR_ARKODE;
    dyn->held = step ? calloc(2 * owned, sizeof *dyn->held) : NULL;
    dyn->direction = arkode ? calloc(STATE_PER_ROBOT * local, sizeof *dyn->direction) : NULL;
    if (!dyn->mass || !dyn->states || !dyn->force || (step && !dyn->held) || (arkode && !dyn->direction)) {
        dynamics_destroy(dyn);
        return -1;
    }
    for (int l = 0; l < dyn->n_owned; ++l)
        dyn->mass[l] = params_robot_mass(params, pt->global[dyn->offset + l]);
    return 0;
}

void dynamics_destroy(dynamics *dyn)
{
    free(dyn->mass);
    free(dyn->states);
    free(dyn->force);
    free(dyn->held);
    free(dyn->direction);
    free(dyn->held_input);
    memset(dyn, 0, sizeof *dyn);
}

void dynamics_share(dynamics *dyn, const double *y_owned) { exchange_share(dyn->ex, y_owned, dyn->states); }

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

void dynamics_track_edges(dynamics *dyn, double *max_error, int *at)
{
    dyn->track_max = max_error;
    dyn->track_at = at;
}

int dynamics_enable_powers(dynamics *dyn)
{
    if (dyn->held) { /* the step coupling's held inputs, for its powers */
        dyn->held_input = calloc(2 * (size_t)(dyn->n_owned > 0 ? dyn->n_owned : 1), sizeof *dyn->held_input);
        if (!dyn->held_input) return -1;
    }
    dyn->powers = true;
    return 0;
}

/* A robot's share of the powers: |v|^2 (times c later) and, with the normalized law, u . v.
 * One expression for the derivative passes and dynamics_powers, so that they agree bitwise. */
static inline void robot_power(const dynamics *dyn, const double *s, double ux, double uy, double *v2,
                               double *input)
{
    *v2 += s[2] * s[2] + s[3] * s[3];
    if (dyn->law == LAW_NORMALIZED) *input += ux * s[2] + uy * s[3];
}

static inline void set_power(dynamics *dyn, double v2, double damper, double input)
{
    dyn->power[0] = dyn->damping * v2 + damper;
    dyn->power[1] = input;
}

/* The formation forces of the local robots into dyn->force; with the powers on, the
 * dampers' power of the counted edges into *damper. */
static void local_forces_powered(dynamics *dyn, double *damper)
{
    formation_part_forces_powered(dyn->part, dyn->states, dyn->n_local, dyn->force, dyn->track_max,
                                  dyn->track_at, damper);
    dyn->track_max = NULL;
    dyn->track_at = NULL;
}

/* The formation forces of the local robots into dyn->force. */
static void local_forces(dynamics *dyn)
{
    if (dyn->track_max) {
        formation_part_forces_tracked(dyn->part, dyn->states, dyn->n_local, dyn->force, dyn->track_max,
                                      dyn->track_at);
        dyn->track_max = NULL;
        dyn->track_at = NULL;
        return;
    }
    formation_part_forces(dyn->part, dyn->states, dyn->n_local, dyn->force);
}

/* What a stage does with one component k of ydot at index i (see dynamics_derivative_rk4). */
static inline void combine(int stage, double half, double h, double sixth, size_t i, double k,
                           double *restrict y, double *restrict sum, double *restrict out)
{
    switch (stage) {
    case 0: out[i] = k; break;
    case 1: sum[i] = k, out[i] = y[i] + half * k; break;
    case 2: sum[i] += 2 * k, out[i] = y[i] + half * k; break;
    case 3: sum[i] += 2 * k, out[i] = y[i] + h * k; break;
    default: y[i] += sixth * (sum[i] + k); break;
    }
}

/* The derivative pass, with what is done with each robot's ydot (stage: see
 * dynamics_derivative_rk4; 0: stored in out). One pass over the owned robots; quadratic
 * (a constant after inlining) computes u = -k_f grad phi = -k_f (q - target) inline, as
 * potential_gradient does. The parameters are read into locals once: the stores to out
 * could otherwise alias them. */
static inline void derivative_pass(dynamics *dyn, int stage, bool quadratic, bool powers, double h,
                                   double *restrict y, double *restrict sum, double *restrict out)
{
    double damper = 0, v2 = 0, input = 0;
    if (powers)
        local_forces_powered(dyn, &damper);
    else
        local_forces(dyn);
    const double *states = dynamics_owned(dyn);
    const double *force = dyn->force + 2 * (size_t)dyn->offset;
    const double *mass = dyn->mass;
    const double half = 0.5 * h, sixth = h / 6;
    const double gain = dyn->gain, c = dyn->damping, tx = dyn->target[0], ty = dyn->target[1];
    const int n = dyn->n_owned;
    for (int l = 0; l < n; ++l) {
        const size_t at = STATE_PER_ROBOT * (size_t)l;
        const double *st = states + at;
        double ux, uy;
        if (quadratic) {
            ux = -gain * (st[0] - tx);
            uy = -gain * (st[1] - ty);
        } else {
            double u[2];
            control_input(dyn, st, u);
            ux = u[0];
            uy = u[1];
        }
        if (powers) robot_power(dyn, st, ux, uy, &v2, &input);
        double d0 = st[2], d1 = st[3];
        double d2 = (ux - c * st[2] - force[2 * (size_t)l]) / mass[l];
        double d3 = (uy - c * st[3] - force[2 * (size_t)l + 1]) / mass[l];
        combine(stage, half, h, sixth, at, d0, y, sum, out);
        combine(stage, half, h, sixth, at + 1, d1, y, sum, out);
        combine(stage, half, h, sixth, at + 2, d2, y, sum, out);
        combine(stage, half, h, sixth, at + 3, d3, y, sum, out);
    }
    dyn->evaluations++;
    if (powers) {
        set_power(dyn, v2, damper, input);
        if (stage > 0) dynamics_powers_rk4(dyn, stage, h);
    }
}

void dynamics_derivative(dynamics *dyn, double *ydot_owned)
{
    bool q = dyn->quadratic_gradient, p = dyn->powers;
    if (q && p) derivative_pass(dyn, 0, true, true, 0, NULL, NULL, ydot_owned);
    else if (q) derivative_pass(dyn, 0, true, false, 0, NULL, NULL, ydot_owned);
    else if (p) derivative_pass(dyn, 0, false, true, 0, NULL, NULL, ydot_owned);
    else derivative_pass(dyn, 0, false, false, 0, NULL, NULL, ydot_owned);
}

/* one specialized pass per stage, control and powers */
#define RK4_STAGES(quadratic, powers)                                                                        \
    switch (stage) {                                                                                         \
    case 1: derivative_pass(dyn, 1, quadratic, powers, h, y, sum, next); break;                              \
    case 2: derivative_pass(dyn, 2, quadratic, powers, h, y, sum, next); break;                              \
    case 3: derivative_pass(dyn, 3, quadratic, powers, h, y, sum, next); break;                              \
    default: derivative_pass(dyn, 4, quadratic, powers, h, y, sum, next); break;                             \
    }

void dynamics_derivative_rk4(dynamics *dyn, int stage, double h, double *y, double *sum, double *next)
{
    bool q = dyn->quadratic_gradient, p = dyn->powers;
    if (q && p) RK4_STAGES(true, true)
    else if (q) RK4_STAGES(true, false)
    else if (p) RK4_STAGES(false, true)
    else RK4_STAGES(false, false)
}
#undef RK4_STAGES

void dynamics_powers_rk4(dynamics *dyn, int stage, double h)
{
    const double g[WORK_TERMS] = {dyn->power[0], dyn->power[1], dyn->power[0] + fabs(dyn->power[1])};
    if (stage == 1) {
        dyn->start_power[0] = dyn->power[0];
        dyn->start_power[1] = dyn->power[1];
    }
    for (int k = 0; k < WORK_TERMS; ++k) {
        switch (stage) {
        case 1: dyn->work_sum[k] = g[k]; break;
        case 2:
        case 3: dyn->work_sum[k] += 2 * g[k]; break;
        default: dyn->work[k] += h / 6 * (dyn->work_sum[k] + g[k]); break;
        }
    }
}

void dynamics_powers_step(dynamics *dyn, int stages, const double *b, const double (*power)[2], double h)
{
    double sum[WORK_TERMS] = {0};
    for (int i = 0; i < stages; ++i) {
        sum[0] += b[i] * power[i][0];
        sum[1] += b[i] * power[i][1];
        sum[2] += b[i] * (power[i][0] + fabs(power[i][1]));
    }
    for (int k = 0; k < WORK_TERMS; ++k)
        dyn->work[k] += h * sum[k];
}

void dynamics_powers(dynamics *dyn, double power[2])
{
    const double *states = dynamics_owned(dyn);
    double v2 = 0, input = 0;
    for (int l = 0; l < dyn->n_owned; ++l) {
        const double *st = states + STATE_PER_ROBOT * (size_t)l;
        double u[2] = {0, 0};
        if (dyn->law == LAW_NORMALIZED) control_input(dyn, st, u);
        robot_power(dyn, st, u[0], u[1], &v2, &input);
    }
    set_power(dyn, v2, formation_part_damper_power(dyn->part, dyn->states), input);
    power[0] = dyn->power[0];
    power[1] = dyn->power[1];
}

void dynamics_rhs(dynamics *dyn, const double *y_owned, double *ydot_owned)
{
    dynamics_share(dyn, y_owned);
    dynamics_derivative(dyn, ydot_owned);
}

/* ------------------------------------------------------------------------------------ */
/* The IMEX split (ARKode imex): the terms of dynamics_derivative in two parts           */
/* ------------------------------------------------------------------------------------ */

void dynamics_rhs_nonstiff(dynamics *dyn, const double *y_owned, double *ydot_owned)
{
    double v2 = 0, input = 0;
    for (int l = 0; l < dyn->n_owned; ++l) {
        const double *s = y_owned + STATE_PER_ROBOT * (size_t)l;
        double *d = ydot_owned + STATE_PER_ROBOT * (size_t)l;
        double u[2];
        control_input(dyn, s, u);
        d[0] = 0;
        d[1] = 0;
        d[2] = (u[0] - dyn->damping * s[2]) / dyn->mass[l];
        d[3] = (u[1] - dyn->damping * s[3]) / dyn->mass[l];
        if (dyn->powers) robot_power(dyn, s, u[0], u[1], &v2, &input);
    }
    if (!dyn->powers) return;
    /* the dampers' power needs the other ends of the edges: a share of its own (ARKStep
     * calls the explicit part once per stage, at the converged stage state, on every rank) */
    double damper = 0;
    if (dyn->part->damping != 0) {
        dynamics_share(dyn, y_owned);
        damper = formation_part_damper_power(dyn->part, dyn->states);
    }
    set_power(dyn, v2, damper, input);
}

/* The stiff part's shape, shared by the part itself and its (linear in w) Jacobian
 * product: d(q)/dt = the velocities of x, d(v)/dt = -dyn->force / m. */
static void stiff_assemble(const dynamics *dyn, const double *x_owned, double *out_owned)
{
    const double *force = dyn->force + 2 * (size_t)dyn->offset;
    for (int l = 0; l < dyn->n_owned; ++l) {
        const double *x = x_owned + STATE_PER_ROBOT * (size_t)l;
        double *d = out_owned + STATE_PER_ROBOT * (size_t)l;
        d[0] = x[2];
        d[1] = x[3];
        d[2] = -force[2 * l] / dyn->mass[l];
        d[3] = -force[2 * l + 1] / dyn->mass[l];
    }
}

void dynamics_rhs_stiff(dynamics *dyn, const double *y_owned, double *ydot_owned)
{
    dynamics_share(dyn, y_owned);
    local_forces(dyn);
    stiff_assemble(dyn, y_owned, ydot_owned);
}

void dynamics_stiff_jacobian_times(dynamics *dyn, const double *y_owned, const double *w_owned,
                                   double *jw_owned)
{
    dynamics_share(dyn, y_owned);
    exchange_share(dyn->ex, w_owned, dyn->direction);
    formation_part_forces_derivative(dyn->part, dyn->states, dyn->direction, dyn->n_local, dyn->force);
    stiff_assemble(dyn, w_owned, jw_owned);
}

/* ------------------------------------------------------------------------------------ */
/* Step coupling                                                                         */
/* ------------------------------------------------------------------------------------ */

void dynamics_hold(dynamics *dyn)
{
    if (dyn->powers)
        local_forces_powered(dyn, &dyn->held_damper);
    else
        local_forces(dyn);
    const double *states = dynamics_owned(dyn);
    const double *force = dyn->force + 2 * (size_t)dyn->offset;
    for (int l = 0; l < dyn->n_owned; ++l) {
        const double *s = states + STATE_PER_ROBOT * (size_t)l;
        double u[2];
        control_input(dyn, s, u);
        dyn->held[2 * l] = u[0] - force[2 * l];
        dyn->held[2 * l + 1] = u[1] - force[2 * l + 1];
        if (dyn->powers) {
            dyn->held_input[2 * l] = u[0];
            dyn->held_input[2 * l + 1] = u[1];
        }
    }
}

void dynamics_held_derivative(dynamics *dyn, const double *y_owned, double *ydot_owned)
{
    double v2 = 0, input = 0;
    for (int l = 0; l < dyn->n_owned; ++l) {
        const double *s = y_owned + STATE_PER_ROBOT * (size_t)l;
        double *d = ydot_owned + STATE_PER_ROBOT * (size_t)l;
        d[0] = s[2];
        d[1] = s[3];
        d[2] = (dyn->held[2 * l] - dyn->damping * s[2]) / dyn->mass[l];
        d[3] = (dyn->held[2 * l + 1] - dyn->damping * s[3]) / dyn->mass[l];
        if (dyn->powers) robot_power(dyn, s, dyn->held_input[2 * l], dyn->held_input[2 * l + 1], &v2, &input);
    }
    if (dyn->powers) set_power(dyn, v2, dyn->held_damper, input);
    dyn->evaluations++;
}

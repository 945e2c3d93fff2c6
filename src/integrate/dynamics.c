/* The right-hand side (see dynamics.h). */
#include "integrate/dynamics.h"

#include "model/robot_model.h"
#include "swarm/layout.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* dyn->variant from the flags it stands for. */
static void update_variant(dynamics *dyn)
{
    dyn->variant = (dyn->quadratic_gradient ? PASS_QUADRATIC : 0u) | (dyn->powers ? PASS_POWERS : 0u) |
                   (dyn->limited ? PASS_LIMITED : 0u) | (dyn->goal ? PASS_GOALS : 0u) |
                   (dyn->filter ? PASS_SAFETY : 0u) | (dyn->controller || dyn->inputs ? PASS_PLUGIN : 0u);
}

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
    dyn->target[2] = pot->target[2];
    dyn->goal_centroid[0] = pot->target[0];
    dyn->goal_centroid[1] = pot->target[1];
    dyn->goal_centroid[2] = pot->target[2];
    dyn->dimension = params->dimension == 3 ? 3 : 2;
    dyn->stride = 2 * dyn->dimension;
    dyn->limited = !params->unlimited_acceleration;
    dyn->max_acceleration = dyn->limited ? params->max_acceleration : 0;
    size_t owned = dyn->n_owned > 0 ? (size_t)dyn->n_owned : 1;
    size_t local = dyn->n_local > 0 ? (size_t)dyn->n_local : 1;
    dyn->mass = calloc(owned, sizeof *dyn->mass);
    dyn->states = calloc((size_t)dyn->stride * local, sizeof *dyn->states);
    dyn->force = calloc((size_t)dyn->dimension * local, sizeof *dyn->force);
    /* only for the schemes that use them: the step coupling's held inputs, ARKode's
     * Jacobian-vector direction (IMEX) */
    bool step = params->coupling == COUPLING_STEP, arkode = params->integrator == INTEGRATOR_ARKODE;
    dyn->held = step ? calloc((size_t)dyn->dimension * owned, sizeof *dyn->held) : NULL;
    dyn->direction = arkode ? calloc((size_t)dyn->stride * local, sizeof *dyn->direction) : NULL;
    if (!dyn->mass || !dyn->states || !dyn->force || (step && !dyn->held) || (arkode && !dyn->direction)) {
        dynamics_destroy(dyn);
        return -1;
    }
    for (int l = 0; l < dyn->n_owned; ++l)
        dyn->mass[l] = params_robot_mass(params, pt->global[dyn->offset + l]);
    dyn->model = params_model(params);
    dyn->general_pass = dyn->model != MODEL_DOUBLE_INTEGRATOR || dyn->dimension == 3;
    if (dyn->model == MODEL_UNICYCLE) { /* only the unicycle's arrays: the others' memory is unchanged */
        dyn->lookahead = calloc(local, sizeof *dyn->lookahead);
        dyn->point = calloc(STATE_PER_ROBOT * local, sizeof *dyn->point);
        dyn->max_speed = calloc(owned, sizeof *dyn->max_speed);
        dyn->max_turn = calloc(owned, sizeof *dyn->max_turn);
        if (!dyn->lookahead || !dyn->point || !dyn->max_speed || !dyn->max_turn) {
            dynamics_destroy(dyn);
            return -1;
        }
        for (int l = 0; l < dyn->n_local; ++l)
            dyn->lookahead[l] = params_robot_model(params, pt->global[l])->lookahead;
        for (int l = 0; l < dyn->n_owned; ++l) {
            const apf_model_keys *keys = params_robot_model(params, pt->global[dyn->offset + l]);
            dyn->max_speed[l] = keys->unlimited_speed ? INFINITY : keys->max_speed;
            dyn->max_turn[l] = keys->unlimited_turn ? INFINITY : keys->max_turn_rate;
        }
    }
    update_variant(dyn);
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
    free(dyn->goal);
    if (dyn->filter) safety_filter_destroy(dyn->filter);
    free(dyn->filter);
    free(dyn->lookahead);
    free(dyn->point);
    free(dyn->max_speed);
    free(dyn->max_turn);
    controller_destroy(dyn->controller);
    free(dyn->control);
    free(dyn->inputs);
    memset(dyn, 0, sizeof *dyn);
}

int dynamics_set_goals(dynamics *dyn, const apf_params *params, const double *q0_owned)
{
    if (!params_has_goals(params)) return 0;
    size_t d = (size_t)dyn->dimension;
    dyn->goal = calloc(d * (size_t)(dyn->n_owned > 0 ? dyn->n_owned : 1), sizeof *dyn->goal);
    if (!dyn->goal) return -1;
    for (int l = 0; l < dyn->n_owned; ++l) {
        apf_index k = dyn->pt->global[dyn->offset + l];
        params_robot_goal(params, k, q0_owned + (size_t)dyn->stride * (size_t)l, dyn->goal + d * (size_t)l);
        const double *q0 = q0_owned + (size_t)dyn->stride * (size_t)l; /* 3-D: (x, y, z, ...) */
        if (d == 3 && params->layout.head.given) /* a layout's goal offset: target + (q0 - centre) */
            dyn->goal[3 * (size_t)l + 2] = params->target[2] + (q0[2] - layout_centre_z(params));
        else if (d == 3) /* a list robot's goal in 3-D */
            dyn->goal[3 * (size_t)l + 2] = params->robots[k].has_target ? params_robot_z(params, k).target
                                                                        : params->target[2];
    }
    update_variant(dyn);
    return 0;
}

int dynamics_set_controller(dynamics *dyn, const apf_params *params, const apf_controller_plugin *given, int rank,
                            int n_ranks, diagnostics *diag)
{
    if (params->law != LAW_PLUGIN) return 0;
    dyn->control = calloc((size_t)dyn->dimension * (size_t)(dyn->n_owned > 0 ? dyn->n_owned : 1), sizeof *dyn->control);
    if (!dyn->control) {
        diagnostics_add(diag, "out of memory for the controller plugin");
        return -1;
    }
    dyn->time = params->t_start;
    controller_share share = {.pot = dyn->pot,
                              .goal = dyn->goal,
                              .n_owned = dyn->n_owned,
                              .n_local = dyn->n_local,
                              .offset = dyn->offset,
                              .global = dyn->pt->global,
                              .mass = dyn->mass,
                              .part = dyn->part,
                              .dimension = dyn->dimension};
    dyn->controller = controller_open(params, given, &share, rank, n_ranks, diag);
    if (!dyn->controller) return -1;
    update_variant(dyn);
    return 0;
}

/* The plugin's controls at dyn->states (the time loop's finiteness check stops a run whose
 * plugin failed: its u are NaN). */
/* dyn->control at dyn->states: the plugin's u, or the built-in law's, plus the inputs. */
static void plugin_controls(dynamics *dyn)
{
    if (dyn->controller) {
        controller_compute(dyn->controller, dyn->states, dyn->time, dyn->control);
    } else {
        const double *states = dynamics_owned(dyn);
        for (int l = 0; l < dyn->n_owned; ++l)
            dynamics_control(dyn, states + STATE_PER_ROBOT * (size_t)l, dynamics_goal(dyn, l),
                             dyn->control + 2 * (size_t)l);
    }
    if (dyn->inputs)
        for (size_t k = 0; k < 2 * (size_t)dyn->n_owned; ++k)
            dyn->control[k] += dyn->inputs[k];
}

int dynamics_set_inputs(dynamics *dyn, const double *inputs)
{
    /* a robot's input has the space's components (2, or 3 in 3-D: dynamics_space.c) */
    size_t n = (size_t)dyn->dimension * (size_t)(dyn->n_owned > 0 ? dyn->n_owned : 1);
    if (!inputs) {
        free(dyn->inputs);
        dyn->inputs = NULL;
        if (!dyn->controller) {
            free(dyn->control);
            dyn->control = NULL;
        }
    } else {
        if (!dyn->inputs) dyn->inputs = calloc(n, sizeof *dyn->inputs);
        if (!dyn->control) dyn->control = calloc(n, sizeof *dyn->control);
        if (!dyn->inputs || !dyn->control) return -1;
        memcpy(dyn->inputs, inputs, (size_t)dyn->dimension * (size_t)dyn->n_owned * sizeof *inputs);
    }
    update_variant(dyn);
    return 0;
}

void dynamics_share(dynamics *dyn, const double *y_owned) { exchange_share(dyn->ex, y_owned, dyn->states); }

void dynamics_track_edges(dynamics *dyn, double *max_error, int *at)
{
    dyn->track_max = max_error;
    dyn->track_at = at;
}

int dynamics_set_filter(dynamics *dyn, const apf_params *params, const apf_comm *comm)
{
    if (!params_safety_on(params)) return 0;
    dyn->filter = calloc(1, sizeof *dyn->filter);
    if (!dyn->filter) return -1;
    if (safety_filter_init(dyn->filter, params, comm, dyn->n_owned, dyn->pt->global + dyn->offset) != 0) {
        free(dyn->filter);
        dyn->filter = NULL;
        return -1;
    }
    update_variant(dyn);
    return 0;
}

int dynamics_enable_powers(dynamics *dyn)
{
    if (dyn->held) { /* the step coupling's held inputs, for its powers */
        dyn->held_input = calloc((size_t)dyn->dimension * (size_t)(dyn->n_owned > 0 ? dyn->n_owned : 1),
                                 sizeof *dyn->held_input);
        if (!dyn->held_input) return -1;
    }
    dyn->powers = true;
    update_variant(dyn);
    return 0;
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

double dynamics_forces(dynamics *dyn)
{
    if (dyn->control) plugin_controls(dyn);
    double damper = 0;
    if (dyn->powers)
        local_forces_powered(dyn, &damper);
    else
        local_forces(dyn);
    return damper;
}

/* The derivative pass storing ydot (variant: a constant where it is inlined, always:
 * once in each of the functions below). */
static inline __attribute__((always_inline)) void derivative_pass(dynamics *dyn, unsigned variant,
                                                                  double *restrict ydot)
{
    dynamics_pass pass = dynamics_pass_begin(dyn);
    dynamics_pass_prepare(&pass, variant);
    const int n = dyn->n_owned;
    for (int l = 0; l < n; ++l) {
        double d[STATE_PER_ROBOT];
        dynamics_pass_robot(&pass, l, variant, d);
        memcpy(ydot + STATE_PER_ROBOT * (size_t)l, d, sizeof d);
    }
    dynamics_pass_end(dyn, &pass);
}

/* One specialized pass per variant (dynamics_pass_variant). */
typedef void derivative_function(dynamics *dyn, double *restrict ydot);
#define DERIVATIVE(V)                                                                                              \
    static void derivative_##V(dynamics *dyn, double *restrict ydot) { derivative_pass(dyn, V##u, ydot); }
DERIVATIVE(0) DERIVATIVE(1) DERIVATIVE(2) DERIVATIVE(3) DERIVATIVE(4) DERIVATIVE(5) DERIVATIVE(6) DERIVATIVE(7)
DERIVATIVE(8) DERIVATIVE(9) DERIVATIVE(10) DERIVATIVE(11) DERIVATIVE(12) DERIVATIVE(13) DERIVATIVE(14) DERIVATIVE(15)
DERIVATIVE(16) DERIVATIVE(17) DERIVATIVE(18) DERIVATIVE(19) DERIVATIVE(20) DERIVATIVE(21) DERIVATIVE(22) DERIVATIVE(23)
DERIVATIVE(24) DERIVATIVE(25) DERIVATIVE(26) DERIVATIVE(27) DERIVATIVE(28) DERIVATIVE(29) DERIVATIVE(30) DERIVATIVE(31)
DERIVATIVE(32) DERIVATIVE(33) DERIVATIVE(34) DERIVATIVE(35) DERIVATIVE(36) DERIVATIVE(37) DERIVATIVE(38) DERIVATIVE(39)
DERIVATIVE(40) DERIVATIVE(41) DERIVATIVE(42) DERIVATIVE(43) DERIVATIVE(44) DERIVATIVE(45) DERIVATIVE(46) DERIVATIVE(47)
DERIVATIVE(48) DERIVATIVE(49) DERIVATIVE(50) DERIVATIVE(51) DERIVATIVE(52) DERIVATIVE(53) DERIVATIVE(54) DERIVATIVE(55)
DERIVATIVE(56) DERIVATIVE(57) DERIVATIVE(58) DERIVATIVE(59) DERIVATIVE(60) DERIVATIVE(61) DERIVATIVE(62) DERIVATIVE(63)
#undef DERIVATIVE
static derivative_function *const derivative_functions[PASS_VARIANTS] = {
    derivative_0, derivative_1, derivative_2, derivative_3, derivative_4, derivative_5, derivative_6, derivative_7,
    derivative_8, derivative_9, derivative_10, derivative_11, derivative_12, derivative_13, derivative_14, derivative_15,
    derivative_16, derivative_17, derivative_18, derivative_19, derivative_20, derivative_21, derivative_22, derivative_23,
    derivative_24, derivative_25, derivative_26, derivative_27, derivative_28, derivative_29, derivative_30, derivative_31,
    derivative_32, derivative_33, derivative_34, derivative_35, derivative_36, derivative_37, derivative_38, derivative_39,
    derivative_40, derivative_41, derivative_42, derivative_43, derivative_44, derivative_45, derivative_46, derivative_47,
    derivative_48, derivative_49, derivative_50, derivative_51, derivative_52, derivative_53, derivative_54, derivative_55,
    derivative_56, derivative_57, derivative_58, derivative_59, derivative_60, derivative_61, derivative_62, derivative_63};

void dynamics_derivative(dynamics *dyn, double *ydot_owned)
{
    if (dyn->general_pass) {
        dynamics_general_derivative(dyn, ydot_owned);
        return;
    }
    derivative_functions[dyn->variant](dyn, ydot_owned);
}

void dynamics_powers(dynamics *dyn, double power[2])
{
    if (dyn->dimension == 3) {
        dynamics_space_powers(dyn, power);
        return;
    }
    if (dyn->model != MODEL_DOUBLE_INTEGRATOR) { /* a pass's powers: the same bits as a step's first stage */
        double *scratch = dyn->direction; /* not there without ARKode: a pass of its own */
        double *ydot = scratch ? scratch : calloc(STATE_PER_ROBOT * (size_t)(dyn->n_owned > 0 ? dyn->n_owned : 1), sizeof *ydot);
        if (ydot) { /* not an evaluation, and no edge tracking asked of the next one */
            long evaluations = dyn->evaluations;
            double *track_max = dyn->track_max;
            int *track_at = dyn->track_at;
            dyn->track_max = NULL;
            dynamics_model_derivative(dyn, ydot);
            dyn->evaluations = evaluations;
            dyn->track_max = track_max;
            dyn->track_at = track_at;
        }
        if (!scratch) free(ydot);
        power[0] = dyn->power[0];
        power[1] = dyn->power[1];
        return;
    }
    const double *states = dynamics_owned(dyn);
    double v2 = 0, input = 0;
    /* the limit's power needs the forces (the scratch: every pass computes its own) */
    if (dyn->limited) formation_part_forces(dyn->part, dyn->states, dyn->n_local, dyn->force);
    if (dyn->control) plugin_controls(dyn);
    const double *force = dyn->force + 2 * (size_t)dyn->offset;
    /* the filter's power: its QP at these states, as the first stage from them would
     * solve it (collective), its ledger left as it was (no stage) */
    safety_filter *filter = dyn->filter;
    safety_filter kept = {0};
    if (filter) {
        kept = *filter;
        if (safety_filter_begin(filter, states) != 0) dyn->filter_failed = true;
    }
    for (int l = 0; l < dyn->n_owned; ++l) {
        const double *st = states + STATE_PER_ROBOT * (size_t)l;
        double u[2] = {0, 0};
        if (dyn->control) {
            u[0] = dyn->control[2 * (size_t)l];
            u[1] = dyn->control[2 * (size_t)l + 1];
            dynamics_input_power(dyn, dyn->inputs, l, st, &input);
        } else if (dyn->law == LAW_NORMALIZED || dyn->limited) {
            dynamics_control(dyn, st, dynamics_goal(dyn, l), u);
        }
        double ux = dyn->law != LAW_GRADIENT ? u[0] : 0, uy = dyn->law != LAW_GRADIENT ? u[1] : 0;
        dynamics_robot_power(dyn, st, ux, uy, &v2, &input);
        if (filter) { /* as dynamics_pass_robot's filter branch */
            const double m = dyn->mass[l];
            const double a_des[2] = {(u[0] - force[2 * l]) / m, (u[1] - force[2 * l + 1]) / m};
            double a[2];
            safety_filter_robot(filter, l, a_des, dyn->damping / m, a);
            input += dynamics_filter_power(m, a_des, a, st);
        } else if (dyn->limited) { /* as dynamics_pass_robot's limited branch */
            double ax = u[0] - force[2 * l], ay = u[1] - force[2 * l + 1], most = dyn->max_acceleration * dyn->mass[l];
            double norm2 = ax * ax + ay * ay;
            if (norm2 > most * most) input += dynamics_limit_power(most / sqrt(norm2), ax, ay, st);
        }
    }
    if (filter) filter->filtered = kept.filtered, filter->saturated = kept.saturated,
                filter->infeasible = kept.infeasible, filter->h_min = kept.h_min, filter->h_window = kept.h_window;
    dynamics_set_power(dyn, v2, formation_part_damper_power(dyn->part, dyn->states), input);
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
        dynamics_control(dyn, s, dynamics_goal(dyn, l), u);
        d[0] = 0;
        d[1] = 0;
        d[2] = (u[0] - dyn->damping * s[2]) / dyn->mass[l];
        d[3] = (u[1] - dyn->damping * s[3]) / dyn->mass[l];
        if (dyn->powers) dynamics_robot_power(dyn, s, u[0], u[1], &v2, &input);
    }
    if (!dyn->powers) return;
    /* the dampers' power needs the other ends of the edges: a share of its own (ARKStep
     * calls the explicit part once per stage, at the converged stage state, on every rank) */
    double damper = 0;
    if (dyn->part->damping != 0) {
        dynamics_share(dyn, y_owned);
        damper = formation_part_damper_power(dyn->part, dyn->states);
    }
    dynamics_set_power(dyn, v2, damper, input);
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
    if (dyn->dimension == 3) {
        dynamics_space_hold(dyn);
        return;
    }
    dynamics_pass pass = dynamics_pass_begin(dyn);
    dyn->held_damper = pass.damper;
    const double *states = pass.states, *force = pass.force;
    for (int l = 0; l < dyn->n_owned; ++l) {
        const double *s = states + STATE_PER_ROBOT * (size_t)l;
        double u[2];
        dynamics_control(dyn, s, dynamics_goal(dyn, l), u);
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
    if (dyn->dimension == 3) {
        dynamics_space_held_derivative(dyn, y_owned, ydot_owned);
        return;
    }
    double v2 = 0, input = 0;
    if (dyn->model == MODEL_SINGLE_INTEGRATOR) { /* dq/dt = (u - f) / c held over the step */
        for (int l = 0; l < dyn->n_owned; ++l) {
            double *d = ydot_owned + STATE_PER_ROBOT * (size_t)l, w[2];
            robot_model_command(2, dyn->held + 2 * (size_t)l, (const double[2]){0, 0}, dyn->damping, w);
            d[0] = w[0];
            d[1] = w[1];
            d[2] = d[3] = 0;
            if (dyn->powers) {
                v2 += w[0] * w[0] + w[1] * w[1];
                if (dyn->law == LAW_NORMALIZED) input += dyn->held_input[2 * l] * w[0] + dyn->held_input[2 * l + 1] * w[1];
            }
        }
        if (dyn->powers) dynamics_set_power(dyn, v2, dyn->held_damper, input);
        dyn->evaluations++;
        return;
    }
    for (int l = 0; l < dyn->n_owned; ++l) {
        const double *s = y_owned + STATE_PER_ROBOT * (size_t)l;
        double *d = ydot_owned + STATE_PER_ROBOT * (size_t)l;
        d[0] = s[2];
        d[1] = s[3];
        d[2] = (dyn->held[2 * l] - dyn->damping * s[2]) / dyn->mass[l];
        d[3] = (dyn->held[2 * l + 1] - dyn->damping * s[3]) / dyn->mass[l];
        if (dyn->powers) dynamics_robot_power(dyn, s, dyn->held_input[2 * l], dyn->held_input[2 * l + 1], &v2, &input);
    }
    if (dyn->powers) dynamics_set_power(dyn, v2, dyn->held_damper, input);
    dyn->evaluations++;
}

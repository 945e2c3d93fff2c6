/* The 3-D derivative pass (simulation.dimension = 3; docs/model.md, "3-D"): for each owned
 * robot, state (q, v) in R^3 x R^3,
 *     dq_i/dt = v_i,   m_i dv_i/dt = u_i - c v_i - f_i,
 * u_i = -k_f grad phi(q_i) (gradient law), k_f times the unit descent direction
 * (normalized law) or a controller plugin's (3 components), f_i the formation's
 * spring-dampers (formation_part_forces_3d); with control.max_acceleration the commanded
 * a_i = (u_i - f_i) / m_i limited in its norm as in the plane, or with control.safety the
 * safety filter's answer in its place (safety_filter_robot_space: the QP in R^3, as the
 * plane's pass calls safety_filter_robot). The single integrator's
 * state is (q, 0): dq_i/dt = (u_i - f_i) / c. The pass stores its derivatives (RK4's slope,
 * ARKode's ydot); below it, the IMEX split and the 2005 step coupling of the same
 * equations. The plane's fused passes (dynamics.h) are untouched. What is not yet 3-D is
 * refused by config_check. With the energy budget on (dyn->powers) every pass also sums its
 * powers D and P (docs/model.md, "Energy budget"), as the plane's passes do. */
#include "integrate/dynamics.h"
#include "model/energy.h"
#include "model/robot_model.h"
#include "model/space.h"

#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdlib.h>

/* Whether u is the quadratic well's analytic gradient law (space_control's inline case). */
static inline bool space_quadratic_law(const dynamics *dyn)
{
    return dyn->law != LAW_NORMALIZED && dyn->pot->type == POTENTIAL_QUADRATIC && dyn->pot->gradient != GRADIENT_CENTRAL;
}

/* u of a robot at q with goal target (R^3). */
static inline void space_control(const dynamics *dyn, const double *q, const double *target, double *u)
{
    double w[SPACE_D];
    if (space_quadratic_law(dyn)) {
        /* the quadratic well's analytic gradient q - target inline (potential_gradient_3d's
         * operations: the same bits without a call a robot) */
        for (int c = 0; c < SPACE_D; ++c)
            u[c] = -dyn->gain * (q[c] - target[c]);
        return;
    }
    if (dyn->law == LAW_NORMALIZED) {
        potential_descent_3d(dyn->pot, q, target, w);
        for (int c = 0; c < SPACE_D; ++c)
            u[c] = dyn->gain * w[c];
    } else {
        potential_gradient_3d(dyn->pot, q, target, w);
        for (int c = 0; c < SPACE_D; ++c)
            u[c] = -dyn->gain * w[c];
    }
}

/* The library's robot-level inputs (apf_set_inputs) on owned robot l, added to its u. */
static inline void space_add_inputs(const dynamics *dyn, int l, double *u)
{
    if (dyn->inputs)
        for (int c = 0; c < SPACE_D; ++c)
            u[c] += dyn->inputs[SPACE_D * (size_t)l + (size_t)c];
}

/* Owned robot l's u: the plugin's of this pass (dyn->control), or the law's, plus the
 * library's inputs. */
static inline void space_input(const dynamics *dyn, int l, const double *s, double *u)
{
    if (dyn->controller) {
        for (int c = 0; c < SPACE_D; ++c)
            u[c] = dyn->control[SPACE_D * (size_t)l + (size_t)c];
    } else {
        space_control(dyn, s, dynamics_goal_any(dyn, l), u);
    }
    space_add_inputs(dyn, l, u);
}

/* The actuator limit (docs/model.md, "Actuator limits"), as the plane's PASS_LIMITED: where
 * |u - f| > alpha m the velocity's derivative is recomputed with u - f scaled to alpha m
 * along its direction; elsewhere d stays the unlimited one. Returns 1 where it bound. */
static inline int space_limit(const dynamics *dyn, int l, const double *s, const double *u, const double *f, double *d)
{
    double a[SPACE_D], most = dyn->max_acceleration * dyn->mass[l];
    space_sub(u, f, a, SPACE_D);
    double norm2 = space_dot(a, a, SPACE_D);
    if (!(norm2 > most * most)) return 0;
    double scale = most / sqrt(norm2);
    for (int c = 0; c < SPACE_D; ++c)
        d[SPACE_D + c] = (scale * a[c] - dyn->damping * s[SPACE_D + c]) / dyn->mass[l];
    return 1;
}

/* The safety filter (docs/model.md, "Safety filter"): the commanded a = (u - f) / m
 * replaced by the QP's answer, which holds the limit (the plane's PASS_SAFETY branch);
 * with the powers on, the filter's force m (a - a_des) . v added to *input. Returns 1
 * where the limit is active at the answer. */
static inline int space_filter(const dynamics *dyn, safety_filter *filter, int l, const double *s, const double *u,
                               const double *f, double *d, double *input)
{
    const double m = dyn->mass[l];
    double a_des[SPACE_D], a[SPACE_D];
    for (int c = 0; c < SPACE_D; ++c)
        a_des[c] = (u[c] - f[c]) / m;
    int saturated = safety_filter_robot_space(filter, l, a_des, dyn->damping / m, a);
    for (int c = 0; c < SPACE_D; ++c)
        d[SPACE_D + c] = (m * a[c] - dyn->damping * s[SPACE_D + c]) / m;
    if (input) {
        double power = 0;
        for (int c = 0; c < SPACE_D; ++c)
            power += (a[c] - a_des[c]) * s[SPACE_D + c];
        *input += m * power;
    }
    return saturated;
}

/* The budget's input power of robot l at state s with input u (space_input's: the law's or
 * the plugin's, plus the library's inputs), as the plane's dynamics_robot_power and
 * dynamics_input_power: u . v with the normalized law or a plugin; with the gradient law
 * (whose u is in E) the library's inputs' power only. */
static inline double space_input_power(const dynamics *dyn, int l, const double *s, const double *u)
{
    if (dyn->law != LAW_GRADIENT) return space_dot(u, s + SPACE_D, SPACE_D);
    return dyn->inputs ? space_dot(dyn->inputs + SPACE_D * (size_t)l, s + SPACE_D, SPACE_D) : 0;
}

/* The actuator limit's power (scale - 1)(u - f) . v where it binds (0 elsewhere), as the
 * plane's dynamics_limit_power: the budget's input P counts it. */
static inline double space_limit_power(const dynamics *dyn, int l, const double *s, const double *u, const double *f)
{
    double a[SPACE_D], most = dyn->max_acceleration * dyn->mass[l];
    space_sub(u, f, a, SPACE_D);
    double norm2 = space_dot(a, a, SPACE_D);
    if (!(norm2 > most * most)) return 0;
    return (most / sqrt(norm2) - 1) * space_dot(a, s + SPACE_D, SPACE_D);
}

/* The dampers' power (k_d / 2) sum Cd^2 of the counted edges at dyn->states (0 without k_d). */
static inline double space_damper_power(const dynamics *dyn)
{
    return energy_part_damper_power_3d(dyn->part, dyn->states);
}

/* The single integrator (state (q, 0)): dq/dt = w = (u - f) / c, the velocity slots' rates
 * 0; the powers (when on) as the plane's kinematic pass: D = c |w|^2, P = u . w (normalized). */
static void space_single_derivative(dynamics *dyn, const double *states, const double *force, double *ydot_owned)
{
    double v2 = 0, input = 0;
    for (int l = 0; l < dyn->n_owned; ++l) {
        const double *s = states + SPACE_STATE * (size_t)l, *f = force + SPACE_D * (size_t)l;
        double *d = ydot_owned + SPACE_STATE * (size_t)l, u[SPACE_D], w[SPACE_D];
        space_control(dyn, s, dynamics_goal_any(dyn, l), u);
        space_add_inputs(dyn, l, u);
        robot_model_command(SPACE_D, u, f, dyn->damping, w);
        for (int c = 0; c < SPACE_D; ++c) {
            d[c] = w[c];
            d[SPACE_D + c] = 0;
        }
        if (dyn->powers) {
            v2 += space_dot(w, w, SPACE_D);
            if (dyn->law == LAW_NORMALIZED) input += space_dot(u, w, SPACE_D);
        }
    }
    if (dyn->powers) dynamics_set_power(dyn, v2, 0, input);
}

/* Not with the filter: every robot's QP reads its neighbours' states of the pass in place,
 * which a block's caller would have overwritten (RK4 then stores its slope). */
bool dynamics_space_blocks(const dynamics *dyn) { return dyn->model == MODEL_DOUBLE_INTEGRATOR && !dyn->filter; }

void dynamics_space_pass_begin(dynamics *dyn, dynamics_space_pass *pass)
{
    formation_part_forces_3d(dyn->part, dyn->states, dyn->n_local, dyn->force, dyn->track_max, dyn->track_at);
    dyn->track_max = NULL;
    dyn->track_at = NULL;
    if (dyn->controller) controller_compute(dyn->controller, dyn->states, dyn->time, dyn->control);
    *pass = (dynamics_space_pass){0};
    /* the dampers' power reads the other ends of the edges: before any block's caller
     * overwrites an owned state */
    if (dyn->powers) pass->damper = space_damper_power(dyn);
    /* the filter's candidates at the pass's states (collective: every rank begins every
     * pass); its QPs read the states in place, before any is overwritten */
    pass->filter = dyn->filter;
    if (pass->filter && safety_filter_begin(pass->filter, dynamics_owned_any(dyn)) != 0) {
        dyn->filter_failed = true;
        pass->filter = NULL; /* this pass unfiltered; the safety duty stops the run */
    }
}

/* A block's loop; plain (a constant where inlined): the quadratic gradient law alone, no
 * plugin, inputs, limit, filter or powers, so the loop tests none of them (the same
 * operations). */
static inline __attribute__((always_inline)) void pass_block(dynamics *dyn, dynamics_space_pass *pass, int first,
                                                             int count, double *restrict ydot, bool plain)
{
    const double *states = dynamics_owned_any(dyn), *force = dyn->force + SPACE_D * (size_t)dyn->offset;
    const double damping = dyn->damping, gain = dyn->gain, *const mass = dyn->mass; /* ydot aliases none */
    const double *const goal = dyn->goal, *const target = dyn->target;
    const bool limited = dyn->limited, powers = dyn->powers;
    safety_filter *const filter = pass->filter;
    long saturated = 0;
    double v2 = pass->v2, input = pass->input;
    for (int l = first; l < first + count; ++l) {
        const double *s = states + SPACE_STATE * (size_t)l, *f = force + SPACE_D * (size_t)l;
        double *restrict d = ydot + SPACE_STATE * (size_t)(l - first), u[SPACE_D];
        if (plain) {
            const double *to = goal ? goal + SPACE_D * (size_t)l : target;
            for (int c = 0; c < SPACE_D; ++c)
                u[c] = -gain * (s[c] - to[c]);
        } else {
            space_input(dyn, l, s, u);
        }
        for (int c = 0; c < SPACE_D; ++c) {
            d[c] = s[SPACE_D + c];
            d[SPACE_D + c] = (u[c] - damping * s[SPACE_D + c] - f[c]) / mass[l];
        }
        if (plain) continue;
        if (filter) {
            saturated += space_filter(dyn, filter, l, s, u, f, d, powers ? &input : NULL);
        } else if (limited) {
            saturated += space_limit(dyn, l, s, u, f, d);
        }
        if (powers) {
            v2 += space_dot(s + SPACE_D, s + SPACE_D, SPACE_D);
            input += space_input_power(dyn, l, s, u);
            if (limited && !filter) input += space_limit_power(dyn, l, s, u, f);
        }
    }
    pass->saturated += saturated;
    pass->v2 = v2;
    pass->input = input;
}

void dynamics_space_pass_block(dynamics *dyn, dynamics_space_pass *pass, int first, int count, double *restrict ydot)
{
    if (!dyn->controller && !dyn->inputs && !dyn->limited && !pass->filter && !dyn->powers && space_quadratic_law(dyn))
        pass_block(dyn, pass, first, count, ydot, true);
    else
        pass_block(dyn, pass, first, count, ydot, false);
}

void dynamics_space_pass_end(dynamics *dyn, const dynamics_space_pass *pass)
{
    if (dyn->powers) dynamics_set_power(dyn, pass->v2, pass->damper, pass->input);
    dyn->saturated += pass->saturated;
    dyn->evaluations++;
}

void dynamics_space_derivative(dynamics *dyn, double *ydot_owned)
{
    dynamics_space_pass pass;
    dynamics_space_pass_begin(dyn, &pass);
    if (dyn->model == MODEL_SINGLE_INTEGRATOR) {
        space_single_derivative(dyn, dynamics_owned_any(dyn), dyn->force + SPACE_D * (size_t)dyn->offset, ydot_owned);
        dyn->evaluations++;
        return;
    }
    dynamics_space_pass_block(dyn, &pass, 0, dyn->n_owned, ydot_owned);
    dynamics_space_pass_end(dyn, &pass);
}

void dynamics_space_powers(dynamics *dyn, double power[2])
{
    /* a pass of its own into scratch (ARKode's direction, or a buffer): the same bits as a
     * step's first stage from these states; not an evaluation, no edge tracking, no
     * saturation counted */
    double *scratch = dyn->direction;
    double *ydot = scratch ? scratch : calloc(SPACE_STATE * (size_t)(dyn->n_owned > 0 ? dyn->n_owned : 1), sizeof *ydot);
    if (ydot) {
        long evaluations = dyn->evaluations, saturated = dyn->saturated;
        double *track_max = dyn->track_max;
        int *track_at = dyn->track_at;
        dyn->track_max = NULL;
        /* the filter's QPs at these states (collective), its ledger left as it was (no stage) */
        safety_filter *filter = dyn->filter;
        safety_filter kept = filter ? *filter : (safety_filter){0};
        dynamics_space_derivative(dyn, ydot);
        if (filter) filter->filtered = kept.filtered, filter->saturated = kept.saturated,
                    filter->infeasible = kept.infeasible, filter->h_min = kept.h_min, filter->h_window = kept.h_window;
        dyn->evaluations = evaluations;
        dyn->saturated = saturated;
        dyn->track_max = track_max;
        dyn->track_at = track_at;
    }
    if (!scratch) free(ydot);
    power[0] = dyn->power[0];
    power[1] = dyn->power[1];
}

/* ------------------------------------------------------------------------------------ */
/* The IMEX split in 3-D (dynamics.h's, term by term): the stiff part the formation's     */
/* mechanics (springs and dq/dt = v), the rest explicit                                  */
/* ------------------------------------------------------------------------------------ */

void dynamics_space_rhs_nonstiff(dynamics *dyn, const double *y_owned, double *ydot_owned)
{
    double v2 = 0, input = 0;
    for (int l = 0; l < dyn->n_owned; ++l) {
        const double *s = y_owned + SPACE_STATE * (size_t)l;
        double *d = ydot_owned + SPACE_STATE * (size_t)l, u[SPACE_D];
        space_control(dyn, s, dynamics_goal_any(dyn, l), u);
        for (int c = 0; c < SPACE_D; ++c) {
            d[c] = 0;
            d[SPACE_D + c] = (u[c] - dyn->damping * s[SPACE_D + c]) / dyn->mass[l];
        }
        if (dyn->powers) {
            v2 += space_dot(s + SPACE_D, s + SPACE_D, SPACE_D);
            if (dyn->law != LAW_GRADIENT) input += space_dot(u, s + SPACE_D, SPACE_D);
        }
    }
    if (!dyn->powers) return;
    /* the dampers' power needs the other ends of the edges: a share of its own, as the plane's */
    double damper = 0;
    if (dyn->part->damping != 0) {
        dynamics_share(dyn, y_owned);
        damper = space_damper_power(dyn);
    }
    dynamics_set_power(dyn, v2, damper, input);
}

/* d(q)/dt = the velocities of x, d(v)/dt = -dyn->force / m (the stiff part and, linear in
 * x, its Jacobian product). */
static void space_stiff_assemble(const dynamics *dyn, const double *x_owned, double *out_owned)
{
    const double *force = dyn->force + SPACE_D * (size_t)dyn->offset;
    for (int l = 0; l < dyn->n_owned; ++l) {
        const double *x = x_owned + SPACE_STATE * (size_t)l, *f = force + SPACE_D * (size_t)l;
        double *d = out_owned + SPACE_STATE * (size_t)l;
        for (int c = 0; c < SPACE_D; ++c) {
            d[c] = x[SPACE_D + c];
            d[SPACE_D + c] = -f[c] / dyn->mass[l];
        }
    }
}

void dynamics_space_rhs_stiff(dynamics *dyn, const double *y_owned, double *ydot_owned)
{
    dynamics_share(dyn, y_owned);
    formation_part_forces_3d(dyn->part, dyn->states, dyn->n_local, dyn->force, NULL, NULL);
    space_stiff_assemble(dyn, y_owned, ydot_owned);
}

void dynamics_space_stiff_jacobian_times(dynamics *dyn, const double *y_owned, const double *w_owned,
                                         double *jw_owned)
{
    dynamics_share(dyn, y_owned);
    exchange_share(dyn->ex, w_owned, dyn->direction);
    formation_part_forces_derivative_3d(dyn->part, dyn->states, dyn->direction, dyn->n_local, dyn->force);
    space_stiff_assemble(dyn, w_owned, jw_owned);
}

/* ------------------------------------------------------------------------------------ */
/* The 2005 step coupling in 3-D: u_i - f_i sampled at the step's start, held            */
/* ------------------------------------------------------------------------------------ */

void dynamics_space_hold(dynamics *dyn)
{
    formation_part_forces_3d(dyn->part, dyn->states, dyn->n_local, dyn->force, dyn->track_max, dyn->track_at);
    dyn->track_max = NULL;
    dyn->track_at = NULL;
    dyn->held_damper = dyn->powers ? space_damper_power(dyn) : 0; /* held from the sample, like the forces */
    const double *states = dynamics_owned_any(dyn), *force = dyn->force + SPACE_D * (size_t)dyn->offset;
    for (int l = 0; l < dyn->n_owned; ++l) {
        double u[SPACE_D];
        space_control(dyn, states + SPACE_STATE * (size_t)l, dynamics_goal_any(dyn, l), u);
        for (int c = 0; c < SPACE_D; ++c) {
            dyn->held[SPACE_D * (size_t)l + (size_t)c] = u[c] - force[SPACE_D * (size_t)l + (size_t)c];
            if (dyn->powers) dyn->held_input[SPACE_D * (size_t)l + (size_t)c] = u[c];
        }
    }
}

void dynamics_space_held_derivative(dynamics *dyn, const double *y_owned, double *ydot_owned)
{
    const bool single = dyn->model == MODEL_SINGLE_INTEGRATOR;
    double v2 = 0, input = 0;
    for (int l = 0; l < dyn->n_owned; ++l) {
        const double *s = y_owned + SPACE_STATE * (size_t)l, *held = dyn->held + SPACE_D * (size_t)l;
        double *d = ydot_owned + SPACE_STATE * (size_t)l, velocity[SPACE_D];
        for (int c = 0; c < SPACE_D; ++c) {
            if (single) { /* dq/dt = (u - f) / c held over the step: forward Euler */
                d[c] = velocity[c] = held[c] / dyn->damping;
                d[SPACE_D + c] = 0;
            } else {
                d[c] = velocity[c] = s[SPACE_D + c];
                d[SPACE_D + c] = (held[c] - dyn->damping * s[SPACE_D + c]) / dyn->mass[l];
            }
        }
        if (dyn->powers) {
            v2 += space_dot(velocity, velocity, SPACE_D);
            if (dyn->law != LAW_GRADIENT)
                input += space_dot(dyn->held_input + SPACE_D * (size_t)l, velocity, SPACE_D);
        }
    }
    if (dyn->powers) dynamics_set_power(dyn, v2, dyn->held_damper, input);
    dyn->evaluations++;
}

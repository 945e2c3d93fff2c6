/* The one right-hand side of the robots' equations of motion (see docs/model.md):
 *     dq_i/dt = v_i,   m_i dv_i/dt = u_i - c v_i - f_i
 * for this rank's robots, from its local states (owned robots and ghosts, partition.h).
 * Derivatives only: the integrators own their stages (integrator_rk4.c's fused stage loop
 * calls the per-robot pass below; ARKode calls dynamics_rhs and the IMEX parts).
 *
 * State layout, everywhere in apfsim: 4 doubles per robot, (x, y, vx, vy). An integrator's
 * vector holds the rank's owned robots (n_owned, in local order); dyn->states holds every
 * local robot (n_local), the owned ones at robots [offset, offset + n_owned). */
#ifndef APFSIM_DYNAMICS_H
#define APFSIM_DYNAMICS_H

#include "parallel/exchange.h"
#include "model/formation.h"
#include "base/params.h"
#include "swarm/partition.h"
#include "model/potential.h"
#include "integrate/controller.h"
#include "integrate/safety_filter.h"

#include <math.h>
#include <stdbool.h>
#include <stddef.h>

enum { STATE_PER_ROBOT = 4 };

/* The energy budget's extra states (docs/model.md, "Energy budget"): the integrals over the
 * run of the dissipated power D, the input power P (normalized law; 0 with the gradient law,
 * whose input is in E) and D + |P| (the budget's scale), each of this rank's owned robots and
 * counted edges (the sums are linear: the ranks' integrals add up). */
enum { WORK_DISSIPATED, WORK_INPUT, WORK_GROSS, WORK_TERMS };

typedef struct dynamics {
    const potential *pot;
    const partition *pt;
    const formation_part *part; /* the rank's edges */
    exchange *ex;
    int n_owned, n_local, offset; /* as in the partition */
    int law;                      /* law_kind */
    double gain;                  /* k_f */
    double damping;               /* c */
    bool quadratic_gradient;      /* quadratic well, gradient law, analytic gradient: u inline */
    double target[3];             /* potential.target (z: 3-D) */
    /* per-robot goals (params_has_goals; dynamics_set_goals): each owned robot's q_T,i */
    double *goal;            /* D n_owned, or NULL: every goal is target (nothing allocated); owned */
    double goal_centroid[3]; /* the goals' mean over the swarm (target without goals of their own) */
    /* the space (simulation.dimension): 2, the plane's passes below; 3, dynamics_space.c's
     * pass (a state of SPACE_STATE doubles a robot, forces and goals of 3) */
    int dimension;
    int stride;         /* doubles of a robot's state: 4 (STATE_PER_ROBOT), or 6 in 3-D */
    bool general_pass;  /* not the plane's double-integrator pass: a kinematic model or 3-D (one test a pass) */
    double *mass;      /* per owned robot; owned */
    double *states;    /* 4 n_local: the local states after the last share; owned */
    double *force;     /* 2 n_local (3-D: 3): scratch for the formation forces; owned */
    double *held;      /* 2 n_owned (3-D: 3): u_i - f_i at the last sample (step coupling, else NULL); owned */
    double *direction; /* 4 n_local: a shared Jacobian-vector direction (ARKode, else NULL); owned */
    long evaluations;  /* right-hand side evaluations (of the owned robots) */
    /* actuator limits (control.max_acceleration): |(u_i - f_i) / m_i| <= alpha */
    unsigned variant;       /* the pass variant (PASS_*: below), kept by dynamics.c as the flags change */
    bool limited;           /* a limit is configured */
    double max_acceleration; /* alpha (limited) */
    long saturated;         /* robot-stages where the limit bound (this rank's owned robots) */
    /* the safety filter (control.safety; integrate/safety_filter.h), or NULL: none */
    safety_filter *filter;  /* owned */
    bool filter_failed;     /* a pass's filter ran out of memory (on every rank): the run stops */
    double *track_max; /* set: the next force evaluation also tracks the edge metric */
    int *track_at;     /*   (formation_part_forces_tracked), then the request is cleared */
    /* the energy budget (dynamics_enable_powers): every derivative pass also sums D and P
     * at its states, from the terms it computes anyway, and the integrator advances the
     * integrals `work` with the same stages as the states (dynamics_work_rates) */
    bool powers;
    double power[2];            /* D, P at the last pass's states (this rank's part) */
    double start_power[2];      /* D, P at the first stage of the last step: at its start (the integrator sets it) */
    double work[WORK_TERMS];    /* the extra states: integrals from t_start */
    double *held_input;         /* 2 n_owned: u_i held over the step (step coupling with powers); owned */
    double held_damper;         /* the dampers' power held over the step (step coupling) */
    /* the robot model (params_model; docs/model.md, "Robot models"): the double integrator
     * runs the pass below; the kinematic models run dynamics_model.c's pass instead (one
     * test per pass, not per robot). Their state keeps 4 doubles a robot: the single
     * integrator's (x, y, 0, 0), the unicycle's (x, y, theta, 0) */
    int model;          /* robot_model_kind */
    double *lookahead;  /* unicycle: l of every local robot (n_local), else NULL; owned */
    double *point;      /* unicycle: 4 n_local, the look-ahead points (px, py, 0, 0) the formation acts on; owned */
    double *max_speed;  /* unicycle: per owned robot (INFINITY: no limit); owned */
    double *max_turn;   /* unicycle: per owned robot (INFINITY: no limit); owned */
    /* control.law = "plugin" (dynamics_set_controller): u of the owned robots from the plugin,
     * asked once per pass (dynamics_forces) at dyn->time, read by the PASS_PLUGIN variant */
    controller *controller; /* owned, or NULL: a built-in law */
    double *control;        /* 2 n_owned (3-D: 3): the plugin's u (or the law's) plus the inputs at the last pass
                               (a plugin or inputs only); owned */
    /* robot-level inputs (the library's apf_set_inputs): an external force on each owned
     * robot added to its u, held until set again; NULL: none (the pass is the one without) */
    double *inputs; /* dimension x n_owned; owned */
    double time;            /* the time of dyn->states, for the plugin (set by the integrators) */
} dynamics;

int dynamics_init(dynamics *dyn, const apf_params *params, const potential *pot, const partition *pt,
                  exchange *ex);
void dynamics_destroy(dynamics *dyn);
/* Per-robot goals (params_has_goals): allocates dyn->goal and sets owned robot l's goal
 * from its position at t_start, q0 + 4 l (the state layout). Returns 0, or -1 out of
 * memory. Without goals of their own: nothing (dyn->goal stays NULL). */
int dynamics_set_goals(dynamics *dyn, const apf_params *params, const double *q0_owned);
/* control.law = "plugin": loads and initializes the controller (controller_open: the table
 * given, or params' control.plugin) for the owned robots, after dynamics_set_goals (its
 * gradient helper uses the goals). Returns 0, or -1 with the reason in diag. Local. */
int dynamics_set_controller(dynamics *dyn, const apf_params *params, const apf_controller_plugin *given, int rank,
                            int n_ranks, diagnostics *diag);

/* The owned robots' part of dyn->states in the plane (an integrator may build its stage
 * state there: sharing it then needs no copy). */
static inline double *dynamics_owned(dynamics *dyn)
{
    return dyn->states + STATE_PER_ROBOT * (size_t)dyn->offset;
}
/* The same in a run of any dimension (dyn->stride doubles a robot: 6 in 3-D); the plane's
 * passes keep the constant above. */
static inline double *dynamics_owned_any(dynamics *dyn)
{
    return dyn->states + (size_t)dyn->stride * (size_t)dyn->offset;
}

/* Asks the next formation force evaluation to raise *max_error to the largest edge error
 * of the rank's counted edges at the states it uses, *at = the part index where it rose
 * (-1 if not). The time loop asks when the integrator's next advance begins with forces
 * from dyn->states as they are (integrator.h: forces_from_shared), saving a pass. */
void dynamics_track_edges(dynamics *dyn, double *max_error, int *at);

/* dyn->states from the owned states y_owned (one collective call: all ranks). */
void dynamics_share(dynamics *dyn, const double *y_owned);
/* ydot of the owned robots from dyn->states (no communication). */
void dynamics_derivative(dynamics *dyn, double *ydot_owned);
/* The kinematic models' derivative pass (dynamics_model.c; dyn->model is not the double
 * integrator): ydot of the owned robots from dyn->states, with the powers (when on). */
void dynamics_model_derivative(dynamics *dyn, double *ydot_owned);
/* Where the robots' energy lives, in the state layout, at dyn->states: the states
 * themselves, or a unicycle's look-ahead points (px, py, 0, 0) (into dyn->point: the next
 * pass computes its own). For the energy budget's rows. */
const double *dynamics_model_energy_points(dynamics *dyn);
/* The 3-D pass (dynamics_space.c; dyn->dimension = 3): ydot of the owned robots from
 * dyn->states, SPACE_STATE doubles a robot. */
void dynamics_space_derivative(dynamics *dyn, double *ydot_owned);
/* The same pass in blocks of owned robots, for an integrator that combines each block's
 * derivatives at once (RK4: no stored slope, the blocks' derivatives in cache): begin (the
 * forces, a plugin's u, the dampers' power), blocks first .. first + count - 1 in order into
 * ydot (count robots' derivatives), end. A block reads only its own robots' states (and the
 * forces of begin): a caller may overwrite the robots of earlier blocks. The same bits as
 * dynamics_space_derivative. Only where dynamics_space_blocks (the double integrator
 * without the safety filter, whose QPs read the neighbours' stage states in place). */
typedef struct dynamics_space_pass {
    long saturated;
    double v2, input, damper; /* the powers' sums so far (dyn->powers) */
    safety_filter *filter;    /* the pass's filter (dyn->filter begun; NULL: none, or it failed) */
} dynamics_space_pass;
bool dynamics_space_blocks(const dynamics *dyn);
void dynamics_space_pass_begin(dynamics *dyn, dynamics_space_pass *pass);
void dynamics_space_pass_block(dynamics *dyn, dynamics_space_pass *pass, int first, int count, double *restrict ydot);
void dynamics_space_pass_end(dynamics *dyn, const dynamics_space_pass *pass);
/* The IMEX split and the step coupling below, in 3-D (dynamics_space.c; the same contracts). */
void dynamics_space_rhs_nonstiff(dynamics *dyn, const double *y_owned, double *ydot_owned);
void dynamics_space_rhs_stiff(dynamics *dyn, const double *y_owned, double *ydot_owned);
void dynamics_space_stiff_jacobian_times(dynamics *dyn, const double *y_owned, const double *w_owned,
                                         double *jw_owned);
void dynamics_space_hold(dynamics *dyn);
void dynamics_space_held_derivative(dynamics *dyn, const double *y_owned, double *ydot_owned);
/* The 3-D pass's powers D, P at dyn->states alone (dynamics_powers in 3-D): the same bits
 * as its own. No communication. */
void dynamics_space_powers(dynamics *dyn, double power[2]);
/* The pass that is not the plane's double integrator's (dyn->general_pass): 3-D, or a
 * kinematic model. */
static inline void dynamics_general_derivative(dynamics *dyn, double *ydot_owned)
{
    if (dyn->dimension == 3)
        dynamics_space_derivative(dyn, ydot_owned);
    else
        dynamics_model_derivative(dyn, ydot_owned);
}
/* Share, then derivative: the stage-coupled right-hand side. */
void dynamics_rhs(dynamics *dyn, const double *y_owned, double *ydot_owned);

/* The IMEX split (ARKode, arkode.imex = true): dynamics_rhs = nonstiff + stiff, term by
 * term. The stiff part is the formation's mechanics: the springs f_i AND the kinematics
 * dq_i/dt = v_i, because the stiff oscillation runs through both (with dq/dt = v explicit,
 * the implicit stage solve would be explicit in q and the step limit would stay).
 * Neither counts in dyn->evaluations (ARKode counts its own calls). */
/* Non-stiff: dq_i/dt = 0, m_i dv_i/dt = u_i - c v_i. Owned robots only: no communication,
 * but with the powers on and k_d > 0 it shares y_owned for the dampers' power (collective). */
void dynamics_rhs_nonstiff(dynamics *dyn, const double *y_owned, double *ydot_owned);
/* Stiff: dq_i/dt = v_i, m_i dv_i/dt = -f_i. Shares first (one collective call: all ranks). */
void dynamics_rhs_stiff(dynamics *dyn, const double *y_owned, double *ydot_owned);
/* The stiff part's Jacobian at y_owned times w_owned, exact: shares both (two collective
 * calls: all ranks; the direction's ghosts too). For ARKode's Newton-Krylov solve. */
void dynamics_stiff_jacobian_times(dynamics *dyn, const double *y_owned, const double *w_owned,
                                   double *jw_owned);

/* Robot-level inputs (the library's apf_set_inputs): inputs[d l .. d l + d - 1] (d =
 * dyn->dimension) the external force on owned robot l, added to its control u at every pass from now on; NULL:
 * none again (the pass without, bit for bit). Returns 0, or -1 out of memory. Local. */
int dynamics_set_inputs(dynamics *dyn, const double *inputs);

/* The energy budget: from now on every derivative pass (and the step coupling's hold) also
 * sums D and P into dyn->power. Returns 0, or -1 out of memory. */
int dynamics_enable_powers(dynamics *dyn);
/* The safety filter (params_safety_on; integrate/safety_filter.h) on comm, for every pass
 * from now on. Returns 0 (nothing without the filter), or -1 out of memory. */
int dynamics_set_filter(dynamics *dyn, const apf_params *params, const apf_comm *comm);
/* D and P at dyn->states, computed alone: bitwise what the first stage of a step from these
 * states sums (stage or step coupling), for a row that no step follows. No communication. */
void dynamics_powers(dynamics *dyn, double power[2]);

/* Step coupling: samples u_i - f_i from dyn->states and holds them ... */
void dynamics_hold(dynamics *dyn);
/* ... and the held right-hand side: only -c v_i uses the stage velocity. The powers (when
 * on) are the scheme's own: friction c |v|^2 and input u_held . v at the stage velocity, the
 * dampers' power held from the sample, like the forces it comes from. */
void dynamics_held_derivative(dynamics *dyn, const double *y_owned, double *ydot_owned);

/* ------------------------------------------------------------------------------------ */
/* One derivative pass, robot by robot, for an integrator's fused stage loop             */
/* ------------------------------------------------------------------------------------ */

/* Owned robot l's goal q_T,l. */
static inline const double *dynamics_goal(const dynamics *dyn, int l)
{
    return dyn->goal ? dyn->goal + 2 * (size_t)l : dyn->target;
}
/* The same in a run of any dimension (3 per goal in 3-D). */
static inline const double *dynamics_goal_any(const dynamics *dyn, int l)
{
    return dyn->goal ? dyn->goal + (size_t)dyn->dimension * (size_t)l : dyn->target;
}

/* u_i of a robot at q with goal target. */
static inline void dynamics_control(const dynamics *dyn, const double q[2], const double target[2], double u[2])
{
    if (dyn->law == LAW_NORMALIZED) {
        double direction[2];
        potential_descent_to(dyn->pot, q, target, direction);
        u[0] = dyn->gain * direction[0];
        u[1] = dyn->gain * direction[1];
    } else {
        double grad[2];
        potential_gradient_to(dyn->pot, q, target, grad);
        u[0] = -dyn->gain * grad[0];
        u[1] = -dyn->gain * grad[1];
    }
}

/* A robot's share of the powers at its state s: |v|^2 (times c later) and, with the
 * normalized law or a plugin, u . v. One expression for every pass and dynamics_powers, so that they
 * agree bitwise. */
static inline void dynamics_robot_power(const dynamics *dyn, const double *s, double ux, double uy, double *v2,
                                        double *input)
{
    *v2 += s[2] * s[2] + s[3] * s[3];
    if (dyn->law != LAW_GRADIENT) *input += ux * s[2] + uy * s[3]; /* normalized, plugin: u is an input */
}

/* The inputs' power on robot l (with the gradient law: its u is in E, the inputs are not;
 * the other laws count all of u, inputs included, in dynamics_robot_power). */
static inline void dynamics_input_power(const dynamics *dyn, const double *inputs, int l, const double *s,
                                        double *input)
{
    if (inputs && dyn->law == LAW_GRADIENT) *input += inputs[2 * (size_t)l] * s[2] + inputs[2 * (size_t)l + 1] * s[3];
}

/* The power of the actuator limit's force (scale - 1)(u_i - f_i) on a robot it binds
 * (scale < 1): the budget's input P counts it (docs/model.md, "Actuator limits"). */
static inline double dynamics_limit_power(double scale, double ax, double ay, const double *s)
{
    return (scale - 1) * (ax * s[2] + ay * s[3]);
}

/* The power of the safety filter's force m (a - a_des) on a robot (the budget's input P). */
static inline double dynamics_filter_power(double m, const double a_des[2], const double a[2], const double *s)
{
    return m * ((a[0] - a_des[0]) * s[2] + (a[1] - a_des[1]) * s[3]);
}

/* The integrands of the extra states `work` (WORK_*) from the powers D, P at a state. */
static inline void dynamics_work_rates(const double power[2], double rate[WORK_TERMS])
{
    rate[WORK_DISSIPATED] = power[0];
    rate[WORK_INPUT] = power[1];
    rate[WORK_GROSS] = power[0] + fabs(power[1]);
}

/* The variants of a pass, the bits of `variant` (dynamics_pass_variant): a caller
 * specializes its loop on each, so that a feature that is off costs nothing in the loop. */
enum {
    PASS_QUADRATIC = 1, /* dyn->quadratic_gradient: u = -k_f (q - target) inline */
    PASS_POWERS = 2,    /* dyn->powers: the energy budget's sums */
    PASS_LIMITED = 4,   /* dyn->limited: the actuator limit */
    PASS_GOALS = 8,     /* dyn->goal: per-robot goals */
    PASS_SAFETY = 16,   /* dyn->filter: the safety filter (with the limit: its QP holds it) */
    PASS_PLUGIN = 32,   /* dyn->controller or dyn->inputs: u from dyn->control, computed at the pass's start */
    PASS_VARIANTS = 64
};

static inline unsigned dynamics_pass_variant(const dynamics *dyn) { return dyn->variant; }

/* A derivative pass over the owned robots at dyn->states, for a loop that uses each robot's
 * derivative as soon as it is computed (no stored slope):
 *     dynamics_pass pass = dynamics_pass_begin(dyn);   (the formation forces)
 *     dynamics_pass_prepare(&pass, variant);           (the filter's QPs, if on)
 *     for each owned robot l: dynamics_pass_robot(&pass, l, variant, d);
 *     dynamics_pass_end(dyn, &pass);                    (counts it; D, P into dyn->power)
 * variant = dynamics_pass_variant(dyn), passed as a constant by a caller that specializes
 * its loop on it: PASS_QUADRATIC computes u = -k_f (q - target) inline, as
 * potential_gradient does. The parameters are read into the pass once: the caller's stores
 * could otherwise alias the dynamics' fields. */
typedef struct dynamics_pass {
    const dynamics *dyn;
    const double *states; /* the owned robots' part of dyn->states */
    const double *force;  /* their formation forces (2 each) */
    const double *mass;
    const double *goal; /* the owned robots' goals (PASS_GOALS) */
    const double *control; /* the plugin's u of the owned robots (PASS_PLUGIN) */
    const double *inputs;  /* the inputs in it (PASS_PLUGIN with inputs), or NULL */
    double gain, damping, target[2];
    double max_acceleration;  /* alpha (PASS_LIMITED) */
    safety_filter *filter;    /* PASS_SAFETY */
    double damper, v2, input; /* the powers' sums (powers on) */
    long saturated;           /* robots the limit bound in this pass (PASS_LIMITED) */
} dynamics_pass;

/* The formation forces at dyn->states into dyn->force (tracking the edges if asked,
 * dynamics_track_edges), and with a plugin its controls into dyn->control. Returns, with
 * the powers on, the dampers' power of the counted edges, else 0. No communication. */
double dynamics_forces(dynamics *dyn);

/* The start of a pass: the formation forces. */
static inline dynamics_pass dynamics_pass_begin(dynamics *dyn)
{
    dynamics_pass pass = {.dyn = dyn,
                          .states = dynamics_owned(dyn),
                          .force = dyn->force + 2 * (size_t)dyn->offset,
                          .mass = dyn->mass,
                          .goal = dyn->goal,
                          .control = dyn->control,
                          .inputs = dyn->inputs,
                          .gain = dyn->gain,
                          .damping = dyn->damping,
                          .target = {dyn->target[0], dyn->target[1]},
                          .max_acceleration = dyn->max_acceleration,
                          .filter = dyn->filter};
    pass.damper = dynamics_forces(dyn);
    /* the filter's candidates at the pass's states, before the loop overwrites any
     * (collective: every rank begins every pass) */
    if (dyn->filter && safety_filter_begin(dyn->filter, dynamics_owned(dyn)) != 0) dyn->filter_failed = true;
    return pass;
}

/* Owned robot l's derivative d (4 values, the state layout) in the pass, computed. */
static inline __attribute__((always_inline)) void dynamics_pass_robot_computed(dynamics_pass *pass, int l,
                                                                               unsigned variant,
                                                                               double d[STATE_PER_ROBOT])
{
    const bool quadratic = variant & PASS_QUADRATIC, powers = variant & PASS_POWERS;
    const double *st = pass->states + STATE_PER_ROBOT * (size_t)l;
    const double *f = pass->force + 2 * (size_t)l;
    const double *target = (variant & PASS_GOALS) ? pass->goal + 2 * (size_t)l : pass->target;
    double ux, uy;
    if (variant & PASS_PLUGIN) {
        ux = pass->control[2 * (size_t)l];
        uy = pass->control[2 * (size_t)l + 1];
        if (powers) dynamics_input_power(pass->dyn, pass->inputs, l, st, &pass->input);
    } else if (quadratic) {
        ux = -pass->gain * (st[0] - target[0]);
        uy = -pass->gain * (st[1] - target[1]);
    } else {
        double u[2];
        dynamics_control(pass->dyn, st, target, u);
        ux = u[0];
        uy = u[1];
    }
    if (powers) dynamics_robot_power(pass->dyn, st, ux, uy, &pass->v2, &pass->input);
    d[0] = st[2];
    d[1] = st[3];
    d[2] = (ux - pass->damping * st[2] - f[0]) / pass->mass[l];
    d[3] = (uy - pass->damping * st[3] - f[1]) / pass->mass[l];
    if (variant & PASS_SAFETY) {
        /* the QP's answer replaces the commanded a = (u - f) / m; it holds the limit */
        const double m = pass->mass[l];
        const double a_des[2] = {(ux - f[0]) / m, (uy - f[1]) / m};
        double a[2];
        pass->saturated += safety_filter_robot(pass->filter, l, a_des, pass->damping / m, a);
        d[2] = (m * a[0] - pass->damping * st[2]) / m;
        d[3] = (m * a[1] - pass->damping * st[3]) / m;
        if (powers) pass->input += dynamics_filter_power(m, a_des, a, st);
    } else if (variant & PASS_LIMITED) {
        /* m a = u - f, scaled down to |a| = alpha along its direction when |a| > alpha; where
         * the limit does not bind the derivative is the unlimited one, bit for bit */
        double ax = ux - f[0], ay = uy - f[1], most = pass->max_acceleration * pass->mass[l];
        double norm2 = ax * ax + ay * ay;
        if (norm2 > most * most) {
            double scale = most / sqrt(norm2);
            d[2] = (scale * ax - pass->damping * st[2]) / pass->mass[l];
            d[3] = (scale * ay - pass->damping * st[3]) / pass->mass[l];
            pass->saturated++;
            if (powers) pass->input += dynamics_limit_power(scale, ax, ay, st);
        }
    }
}

/* With the filter (PASS_SAFETY), before the pass's loop (dynamics_pass_prepare): every
 * owned robot's derivative computed at once, its velocity part d[2], d[3] kept in its slot
 * of dyn->force (the scratch of the pass, read only by robot l's own derivative, before it
 * is overwritten), the powers summed in the loop's order. The QPs read the neighbours'
 * states of the pass, which the fused RK4 loop overwrites as it goes: computed before it,
 * they read them in place (no copy of the states). */
static inline __attribute__((always_inline)) void dynamics_pass_prepare(dynamics_pass *pass, unsigned variant)
{
    if (!(variant & PASS_SAFETY)) return;
    double *kept = pass->dyn->force + 2 * (size_t)pass->dyn->offset;
    const int n = pass->dyn->n_owned;
    for (int l = 0; l < n; ++l) {
        double d[STATE_PER_ROBOT];
        dynamics_pass_robot_computed(pass, l, variant, d);
        kept[2 * (size_t)l] = d[2];
        kept[2 * (size_t)l + 1] = d[3];
    }
}

/* Owned robot l's derivative d (4 values, the state layout) in the pass (prepared by
 * dynamics_pass_prepare). */
static inline __attribute__((always_inline)) void dynamics_pass_robot(dynamics_pass *pass, int l, unsigned variant,
                                                                      double d[STATE_PER_ROBOT])
{
    if (variant & PASS_SAFETY) { /* computed by dynamics_pass_prepare */
        const double *st = pass->states + STATE_PER_ROBOT * (size_t)l;
        d[0] = st[2];
        d[1] = st[3];
        d[2] = pass->force[2 * (size_t)l];
        d[3] = pass->force[2 * (size_t)l + 1];
        return;
    }
    dynamics_pass_robot_computed(pass, l, variant, d);
}

/* D and P from a pass's sums. */
static inline void dynamics_set_power(dynamics *dyn, double v2, double damper, double input)
{
    dyn->power[0] = dyn->damping * v2 + damper;
    dyn->power[1] = input;
}

/* The end of a pass: one evaluation more; with the powers on, dyn->power = D, P at its
 * states. (The pass is inline throughout: its address never leaves the caller, so that it
 * stays in registers.) */
static inline void dynamics_pass_end(dynamics *dyn, const dynamics_pass *pass)
{
    dyn->evaluations++;
    dyn->saturated += pass->saturated;
    if (dyn->powers) dynamics_set_power(dyn, pass->v2, pass->damper, pass->input);
}

#endif

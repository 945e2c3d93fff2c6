/* The 3-D derivative pass (simulation.dimension = 3; docs/model.md, "3-D"): for each owned
 * robot, state (q, v) in R^3 x R^3,
 *     dq_i/dt = v_i,   m_i dv_i/dt = u_i - c v_i - f_i,
 * u_i = -k_f grad phi(q_i) (gradient law) or k_f times the unit descent direction
 * (normalized law), f_i the formation's spring-dampers (formation_part_forces_3d). The
 * pass stores its derivatives (RK4's slope, ARKode's ydot); the plane's fused passes
 * (dynamics.h) are untouched. What is not yet 3-D is refused by config_check. With the
 * energy budget on (dyn->powers) the pass also sums its powers (space_powers). */
#include "integrate/dynamics.h"
#include "model/energy.h"
#include "model/space.h"

#include <stdbool.h>
#include <stddef.h>

/* u of a robot at q with goal target (R^3). */
static inline void space_control(const dynamics *dyn, const double *q, const double *target, double *u)
{
    double w[SPACE_D];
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

/* The energy budget's powers (docs/model.md, "Energy budget"): D = c sum |v|^2 + (k_d / 2)
 * sum Cd^2 over the counted edges, P = sum u . v (the normalized law; the gradient law's u
 * is in E). A robot's share, one expression for the pass and dynamics_space_powers (the
 * same bits), then the dampers' and the sums into dyn->power. */
static inline void robot_power(const dynamics *dyn, const double *s, const double *u, double *v2, double *input)
{
    *v2 += space_dot(s + SPACE_D, s + SPACE_D, SPACE_D);
    if (dyn->law != LAW_GRADIENT) *input += space_dot(u, s + SPACE_D, SPACE_D);
}

static void set_powers(dynamics *dyn, double v2, double input)
{
    dynamics_set_power(dyn, v2, energy_part_damper_power_3d(dyn->part, dyn->states), input);
}

void dynamics_space_derivative(dynamics *dyn, double *ydot_owned)
{
    formation_part_forces_3d(dyn->part, dyn->states, dyn->n_local, dyn->force, dyn->track_max, dyn->track_at);
    dyn->track_max = NULL;
    dyn->track_at = NULL;
    const double *states = dynamics_owned_any(dyn), *force = dyn->force + SPACE_D * (size_t)dyn->offset;
    const bool powers = dyn->powers;
    double v2 = 0, input = 0;
    for (int l = 0; l < dyn->n_owned; ++l) {
        const double *s = states + SPACE_STATE * (size_t)l, *f = force + SPACE_D * (size_t)l;
        double *d = ydot_owned + SPACE_STATE * (size_t)l, u[SPACE_D];
        space_control(dyn, s, dynamics_goal_any(dyn, l), u);
        if (powers) robot_power(dyn, s, u, &v2, &input);
        for (int c = 0; c < SPACE_D; ++c) {
            d[c] = s[SPACE_D + c];
            d[SPACE_D + c] = (u[c] - dyn->damping * s[SPACE_D + c] - f[c]) / dyn->mass[l];
        }
    }
    if (powers) set_powers(dyn, v2, input);
    dyn->evaluations++;
}

void dynamics_space_powers(dynamics *dyn, double power[2])
{
    const double *states = dynamics_owned_any(dyn);
    double v2 = 0, input = 0;
    for (int l = 0; l < dyn->n_owned; ++l) {
        const double *s = states + SPACE_STATE * (size_t)l;
        double u[SPACE_D] = {0, 0, 0};
        if (dyn->law != LAW_GRADIENT) space_control(dyn, s, dynamics_goal_any(dyn, l), u);
        robot_power(dyn, s, u, &v2, &input);
    }
    set_powers(dyn, v2, input);
    power[0] = dyn->power[0];
    power[1] = dyn->power[1];
}

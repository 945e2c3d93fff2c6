/* The 3-D derivative pass (simulation.dimension = 3; docs/model.md, "3-D"): for each owned
 * robot, state (q, v) in R^3 x R^3,
 *     dq_i/dt = v_i,   m_i dv_i/dt = u_i - c v_i - f_i,
 * u_i = -k_f grad phi(q_i) (gradient law) or k_f times the unit descent direction
 * (normalized law), f_i the formation's spring-dampers (formation_part_forces_3d). The
 * pass stores its derivatives (RK4's slope, ARKode's ydot); the plane's fused passes
 * (dynamics.h) are untouched. What is not yet 3-D is refused by config_check. */
#include "integrate/dynamics.h"
#include "model/space.h"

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

void dynamics_space_derivative(dynamics *dyn, double *ydot_owned)
{
    formation_part_forces_3d(dyn->part, dyn->states, dyn->n_local, dyn->force, dyn->track_max, dyn->track_at);
    dyn->track_max = NULL;
    dyn->track_at = NULL;
    const double *states = dynamics_owned_any(dyn), *force = dyn->force + SPACE_D * (size_t)dyn->offset;
    for (int l = 0; l < dyn->n_owned; ++l) {
        const double *s = states + SPACE_STATE * (size_t)l, *f = force + SPACE_D * (size_t)l;
        double *d = ydot_owned + SPACE_STATE * (size_t)l, u[SPACE_D];
        space_control(dyn, s, dynamics_goal_any(dyn, l), u);
        if (dyn->inputs) /* the library's robot-level inputs (apf_set_inputs), added to u */
            for (int c = 0; c < SPACE_D; ++c)
                u[c] += dyn->inputs[SPACE_D * (size_t)l + (size_t)c];
        for (int c = 0; c < SPACE_D; ++c) {
            d[c] = s[SPACE_D + c];
            d[SPACE_D + c] = (u[c] - dyn->damping * s[SPACE_D + c] - f[c]) / dyn->mass[l];
        }
    }
    dyn->evaluations++;
}

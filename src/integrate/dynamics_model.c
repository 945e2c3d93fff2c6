/* The kinematic robot models' derivative pass (dynamics.h; docs/model.md, "Robot models"):
 * the single integrator, dq_i/dt = (u_i - f_i) / c, and the unicycle, whose formation and
 * potential act on its look-ahead point p_i = q_i + l_i (cos theta_i, sin theta_i) and whose
 * command w_i = (u_i - f_i) / c at p_i is mapped to (v_i, omega_i) (model/robot_model.h).
 * The double integrator is dynamics.c's fused pass, untouched. No communication. */
#include "integrate/dynamics.h"

#include "model/robot_model.h"

#include <string.h>

/* The unicycle's look-ahead points of every local robot (owned and ghosts: their headings
 * came with their states) into dyn->point, in the state layout (px, py, 0, 0), so that the
 * formation's force loop reads them as it reads positions. */
static void lookahead_points(dynamics *dyn)
{
    for (int l = 0; l < dyn->n_local; ++l) {
        const double *s = dyn->states + STATE_PER_ROBOT * (size_t)l;
        double *p = dyn->point + STATE_PER_ROBOT * (size_t)l;
        robot_model_lookahead_point(s, s[2], dyn->lookahead[l], p);
        p[2] = p[3] = 0;
    }
}

/* The formation forces where the model's formation acts: at q (single integrator) or at the
 * look-ahead points (unicycle). An edge metric asked of this pass (dynamics_track_edges) is
 * the formation error at the robots' centres q, as the checks measure it elsewhere. */
static const double *model_forces(dynamics *dyn)
{
    if (dyn->track_max) {
        formation_part_forces_tracked(dyn->part, dyn->states, dyn->n_local, dyn->force, dyn->track_max,
                                      dyn->track_at);
        dyn->track_max = NULL;
        dyn->track_at = NULL;
        if (!dyn->point) return dyn->states; /* the forces at q are the single integrator's */
    }
    if (!dyn->point) {
        formation_part_forces(dyn->part, dyn->states, dyn->n_local, dyn->force);
        return dyn->states;
    }
    lookahead_points(dyn);
    formation_part_forces(dyn->part, dyn->point, dyn->n_local, dyn->force);
    return dyn->point;
}

const double *dynamics_model_energy_points(dynamics *dyn)
{
    if (dyn->model != MODEL_UNICYCLE) return dyn->states;
    lookahead_points(dyn);
    return dyn->point;
}

void dynamics_model_derivative(dynamics *dyn, double *ydot_owned)
{
    const double *at = model_forces(dyn) + STATE_PER_ROBOT * (size_t)dyn->offset; /* where u acts */
    const double *states = dynamics_owned(dyn);
    const double *force = dyn->force + 2 * (size_t)dyn->offset;
    const bool unicycle = dyn->model == MODEL_UNICYCLE;
    double v2 = 0, input = 0;
    for (int l = 0; l < dyn->n_owned; ++l) {
        const double *s = states + STATE_PER_ROBOT * (size_t)l;
        double *d = ydot_owned + STATE_PER_ROBOT * (size_t)l;
        double u[2], w[2], pdot[2];
        dynamics_control(dyn, at + STATE_PER_ROBOT * (size_t)l, dynamics_goal(dyn, l), u);
        if (dyn->inputs) { /* the library's inputs, at the point u acts on; their power is P's */
            const double *in = dyn->inputs + 2 * (size_t)l;
            u[0] += in[0];
            u[1] += in[1];
        }
        robot_model_command(2, u, force + 2 * (size_t)l, dyn->damping, w);
        if (unicycle) {
            double v, omega, rate[3];
            robot_model_unicycle_inputs(s[2], w, dyn->lookahead[dyn->offset + l], dyn->max_speed[l],
                                        dyn->max_turn[l], &v, &omega);
            robot_model_unicycle_rates(s[2], v, omega, rate);
            d[0] = rate[0];
            d[1] = rate[1];
            d[2] = rate[2];
            robot_model_lookahead_velocity(s[2], v, omega, dyn->lookahead[dyn->offset + l], pdot);
        } else {
            d[0] = pdot[0] = w[0];
            d[1] = pdot[1] = w[1];
            d[2] = 0;
        }
        d[3] = 0;
        /* the budget at the point u acts on, moving at pdot (= w but where a unicycle's limit
         * binds): c w = u - f there, so dE/dt = (u - c w) . pdot with E's springs (and the
         * gradient law's potential) at the points: D = c w . pdot, P = u . pdot (normalized
         * law; the gradient law's u is in E, the library's inputs are not) */
        v2 += w[0] * pdot[0] + w[1] * pdot[1];
        if (dyn->law == LAW_NORMALIZED) input += u[0] * pdot[0] + u[1] * pdot[1];
        else if (dyn->inputs)
            input += dyn->inputs[2 * (size_t)l] * pdot[0] + dyn->inputs[2 * (size_t)l + 1] * pdot[1];
    }
    dyn->evaluations++;
    if (dyn->powers) dynamics_set_power(dyn, v2, 0, input);
}

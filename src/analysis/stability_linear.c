/* The control input's linearization (see stability_linear.h). */
#include "analysis/stability_linear.h"

#include <math.h>

int stability_potential_init(potential *pot, const apf_params *params)
{
    apf_params geometry = *params;
    geometry.gradient = GRADIENT_ANALYTIC;
    geometry.probe_directions = 0;
    return potential_init(pot, &geometry);
}

static void control_at(const potential *pot, int law, double gain, const double q[2], const double target[2],
                       double u[2])
{
    if (law == LAW_NORMALIZED) {
        double direction[2];
        potential_descent_to(pot, q, target, direction);
        u[0] = gain * direction[0];
        u[1] = gain * direction[1];
    } else {
        double grad[2];
        potential_gradient_to(pot, q, target, grad);
        u[0] = -gain * grad[0];
        u[1] = -gain * grad[1];
    }
}

/* u of a robot in 3-D (dynamics_space.c's space_control) */
static void control_at_3d(const potential *pot, int law, double gain, const double q[3], const double target[3],
                          double u[3])
{
    double w[3];
    if (law == LAW_NORMALIZED) {
        potential_descent_3d(pot, q, target, w);
        for (int c = 0; c < 3; ++c)
            u[c] = gain * w[c];
    } else {
        potential_gradient_3d(pot, q, target, w);
        for (int c = 0; c < 3; ++c)
            u[c] = -gain * w[c];
    }
}

void stability_control_jacobian_in(int D, const potential *pot, const apf_params *p, const double *q,
                                   const double *target, double *ju)
{
    if (D == 2) {
        stability_control_jacobian(pot, p, q, target, ju);
        return;
    }
    if (p->potential_type == POTENTIAL_QUADRATIC && p->law == LAW_GRADIENT) {
        for (int e = 0; e < 9; ++e)
            ju[e] = e % 4 == 0 ? -p->gain : 0;
        return;
    }
    double delta = 1e-6 * (1 + sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]));
    for (int col = 0; col < 3; ++col) {
        double plus[3] = {q[0], q[1], q[2]}, minus[3] = {q[0], q[1], q[2]}, up[3], um[3];
        plus[col] += delta;
        minus[col] -= delta;
        control_at_3d(pot, p->law, p->gain, plus, target, up);
        control_at_3d(pot, p->law, p->gain, minus, target, um);
        for (int row = 0; row < 3; ++row)
            ju[row * 3 + col] = (up[row] - um[row]) / (2 * delta);
    }
}

int stability_dimension(const apf_params *p) { return p->dimension == 3 ? 3 : 2; }

void stability_robot_state(const apf_params *p, int i, double *q, double *v)
{
    const apf_robot *robot = &p->robots[i];
    q[0] = robot->position[0];
    q[1] = robot->position[1];
    v[0] = robot->velocity[0];
    v[1] = robot->velocity[1];
    if (p->dimension == 3) {
        apf_robot_z z = params_robot_z(p, i);
        q[2] = z.position;
        v[2] = z.velocity;
    }
}

void stability_robot_goal(const apf_params *p, int i, const double *q, double *goal)
{
    params_robot_goal(p, i, q, goal);
    if (p->dimension == 3) /* as dynamics_set_goals: a list robot's own, else potential.target's z */
        goal[2] = p->robots[i].has_target ? params_robot_z(p, i).target : p->target[2];
}

double stability_rest_length(const apf_params *p, int i, int j)
{
    if (!p->rest_initial) return p->rest_length;
    double qi[3], qj[3], vi[3], vj[3];
    stability_robot_state(p, i, qi, vi);
    stability_robot_state(p, j, qj, vj);
    if (p->dimension != 3) return hypot(qi[0] - qj[0], qi[1] - qj[1]);
    double dz = qi[2] - qj[2];
    return sqrt((qi[0] - qj[0]) * (qi[0] - qj[0]) + (qi[1] - qj[1]) * (qi[1] - qj[1]) + dz * dz);
}

void stability_control_jacobian(const potential *pot, const apf_params *p, const double q[2], const double target[2],
                                double ju[4])
{
    if (p->potential_type == POTENTIAL_QUADRATIC && p->law == LAW_GRADIENT) {
        ju[0] = ju[3] = -p->gain;
        ju[1] = ju[2] = 0;
        return;
    }
    double delta = 1e-6 * (1 + hypot(q[0], q[1]));
    for (int col = 0; col < 2; ++col) {
        double plus[2] = {q[0], q[1]}, minus[2] = {q[0], q[1]}, up[2], um[2];
        plus[col] += delta;
        minus[col] -= delta;
        control_at(pot, p->law, p->gain, plus, target, up);
        control_at(pot, p->law, p->gain, minus, target, um);
        ju[0 * 2 + col] = (up[0] - um[0]) / (2 * delta);
        ju[1 * 2 + col] = (up[1] - um[1]) / (2 * delta);
    }
}

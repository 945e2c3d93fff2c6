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

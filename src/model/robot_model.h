/* The robot models' kinematics (docs/model.md, "Robot models"): pure arithmetic, no MPI.
 * The double integrator (m dv/dt = u - c v - f) is the dynamics' own pass; the kinematic
 * models here turn the point controller's command into their state's rates:
 *   single integrator:  dq/dt = w,  w = (u - f) / c
 *   unicycle (2-D):     state (x, y, theta), the command w taken at the look-ahead point
 *                       p = q + l (cos theta, sin theta) and mapped to (v, omega) by the
 *                       near-identity diffeomorphism (Robotarium's create_si_to_uni_mapping):
 *                       v = cos theta w_x + sin theta w_y, omega = (-sin theta w_x + cos theta w_y) / l,
 *                       then |v| <= max_speed, |omega| <= max_turn_rate (each clipped alone);
 *                       dx/dt = v cos theta, dy/dt = v sin theta, dtheta/dt = omega.
 * Units: the user's; theta in radians. */
#ifndef APFSIM_ROBOT_MODEL_H
#define APFSIM_ROBOT_MODEL_H

#include <math.h>

/* The single integrator's velocity command w = (u - f) / c, in dim components. */
static inline void robot_model_command(int dim, const double *u, const double *f, double c, double *w)
{
    for (int k = 0; k < dim; ++k)
        w[k] = (u[k] - f[k]) / c;
}

/* The unicycle's look-ahead point p = q + l (cos theta, sin theta). */
static inline void robot_model_lookahead_point(const double q[2], double theta, double l, double p[2])
{
    p[0] = q[0] + l * cos(theta);
    p[1] = q[1] + l * sin(theta);
}

/* The unicycle's inputs (v, omega) from the command w at its look-ahead point, limited. */
void robot_model_unicycle_inputs(double theta, const double w[2], double l, double max_speed, double max_turn_rate,
                                 double *v, double *omega);

/* The velocity of the unicycle's look-ahead point, dp/dt = v (cos theta, sin theta) +
 * l omega (-sin theta, cos theta): the command w where no limit binds. */
static inline void robot_model_lookahead_velocity(double theta, double v, double omega, double l, double pdot[2])
{
    pdot[0] = v * cos(theta) - l * omega * sin(theta);
    pdot[1] = v * sin(theta) + l * omega * cos(theta);
}

/* The unicycle's rates (dx/dt, dy/dt, dtheta/dt) from its inputs. */
static inline void robot_model_unicycle_rates(double theta, double v, double omega, double rate[3])
{
    rate[0] = v * cos(theta);
    rate[1] = v * sin(theta);
    rate[2] = omega;
}

#endif

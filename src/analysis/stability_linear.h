/* The pieces of the linearization at t_start that the dense and the Lanczos paths share
 * (stability_dense.h, stability_lanczos.h): the control input's Jacobian du_i/dq_i. */
#ifndef APFSIM_STABILITY_LINEAR_H
#define APFSIM_STABILITY_LINEAR_H

#include "base/params.h"
#include "model/potential.h"

/* The potential of params with the analytic gradient whatever the run's method: the
 * probe's direction is piecewise constant, and its linearization is the analytic one's.
 * Returns 0, or -1 (potential_init failed). */
int stability_potential_init(potential *pot, const apf_params *params);

/* du/dq at q for a robot with goal target (per-robot goals; potential.target else), row-major
 * 2 x 2: -k_f I for the quadratic potential with the gradient law, central differences of u
 * otherwise (pot: from stability_potential_init). */
void stability_control_jacobian(const potential *pot, const apf_params *params, const double q[2],
                                const double target[2], double ju[4]);
/* The same in dimension 2 or 3: ju row-major dimension x dimension (2: the function above). */
void stability_control_jacobian_in(int dimension, const potential *pot, const apf_params *params, const double *q,
                                   const double *target, double *ju);

/* Robot i of a whole system in params at t_start, in dimension 2 or 3 (simulation.dimension):
 * its position and velocity (z: params->robots_z), its goal (the dynamics' goal: a list
 * robot's target, potential.target else), an edge's rest length (rest_length "initial": the
 * initial distance in R^D, as the formation's). */
int stability_dimension(const apf_params *params);
void stability_robot_state(const apf_params *params, int i, double *q, double *v);
void stability_robot_goal(const apf_params *params, int i, const double *q, double *goal);
double stability_rest_length(const apf_params *params, int i, int j);

#endif

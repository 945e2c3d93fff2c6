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

#endif

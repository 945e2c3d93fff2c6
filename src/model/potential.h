/* The artificial potential phi and the direction it drives a robot in: quadratic well or
 * Koditschek-Rimon navigation function (see docs/model.md). Pure functions of a position:
 * no MPI, no files. */
#ifndef APFSIM_POTENTIAL_H
#define APFSIM_POTENTIAL_H

#include "base/params.h"

typedef struct potential {
    int type; /* potential_kind */
    double target[3]; /* z: 3-D runs */
    double kappa;
    /* discs[0] is the workspace when has_workspace, then the obstacles: the factors
     * beta_k of the navigation function, in this order */
    bool has_workspace;
    int n_discs;
    apf_disc *discs; /* owned */
    int gradient;    /* gradient_kind */
    double central_step;
    double probe_radius;
    int probe_directions;
    double *probe_unit; /* probe_directions unit vectors (cos, sin); owned */
} potential;

int potential_init(potential *pot, const apf_params *params);
/* The same without the probe's table: the discs and the target only (the checks'). */
int potential_init_geometry(potential *pot, const apf_params *params);
void potential_destroy(potential *pot);

/* phi(q); 1 outside free space for the navigation function. */
double potential_phi(const potential *pot, const double q[2]);

/* grad phi(q) by the configured method (analytic or central; the probe gives no
 * gradient, see potential_descent). Zero outside free space. */
void potential_gradient(const potential *pot, const double q[2], double grad[2]);

/* The unit direction of steepest descent, -grad phi / |grad phi|, or the best probe
 * direction. Returns 0 and a zero vector where there is none (gradient zero, or no probe
 * direction descends). */
int potential_descent(const potential *pot, const double q[2], double direction[2]);

/* The same for a robot with a goal of its own (docs/model.md, "Per-robot goals"):
 * gamma = |q - target|^2 in the navigation function, |q - target|^2 / 2 the quadratic
 * well; the functions above are these with target = pot->target. */
double potential_phi_to(const potential *pot, const double q[2], const double target[2]);
void potential_gradient_to(const potential *pot, const double q[2], const double target[2], double grad[2]);
int potential_descent_to(const potential *pot, const double q[2], const double target[2], double direction[2]);

/* Where q is: -1 in free space; otherwise the first disc q violates (beta_k <= 0),
 * numbered as in the config: 0 the workspace boundary, k >= 1 obstacle k. */
int potential_locate(const potential *pot, const double q[2]);

/* The same for a robot's body, a disc of radius body >= 0 about q: it violates obstacle k
 * when |q - c_k| <= rho_k + body, the workspace when |q - c_0| >= rho_0 - body (body 0:
 * potential_locate itself). */
int potential_locate_body(const potential *pot, const double q[2], double body);

/* The distances from q to the nearest obstacle boundary and to the workspace boundary
 * (negative inside an obstacle, outside the workspace); HUGE_VAL where there is none. */
void potential_clearances(const potential *pot, const double q[2], double *to_obstacles,
                          double *to_workspace);

/* The body's check straight from the parameters (for validating a config). */
int potential_locate_params(const apf_params *params, const double q[2], double body);

/* 3-D (simulation.dimension = 3; potential_space.c): the same functions over balls, q
 * and target in R^3. The probe is not available in 3-D (config_check refuses it). */
int potential_locate_3d(const potential *pot, const double q[3]);
int potential_locate_body_3d(const potential *pot, const double q[3], double body);
void potential_clearances_3d(const potential *pot, const double q[3], double *to_obstacles, double *to_workspace);
double potential_phi_3d(const potential *pot, const double q[3], const double target[3]);
void potential_gradient_3d(const potential *pot, const double q[3], const double target[3], double grad[3]);
int potential_descent_3d(const potential *pot, const double q[3], const double target[3], double direction[3]);
int potential_locate_params_3d(const apf_params *params, const double q[3], double body);

#endif

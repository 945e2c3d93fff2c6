/* The whole swarm's linearization at t_start, dense (the exact path, N <= 64 robots, from
 * the whole system in apf_params): the first-order system's 2DN x 2DN Jacobian (D =
 * simulation.dimension) and its spectrum by LAPACK's dgeev. State order as everywhere
 * (dynamics.h): (x, y, vx, vy) per robot, (x, y, z, vx, vy, vz) in 3-D. See stability_dense.c for J's blocks. Units: 1/time. */
#ifndef APFSIM_STABILITY_DENSE_H
#define APFSIM_STABILITY_DENSE_H

#include "base/params.h"

typedef struct stability_spectrum {
    int dimension;  /* D: 2 or 3 */
    int n_robots;
    int n;          /* 2 D n_robots: the system's size */
    double *J;      /* n x n, column-major; owned */
    double *gamma;  /* c / m_i per robot; owned */
    double *wr, *wi; /* J's eigenvalues, n each (conjugate pairs); owned */
    double rho;     /* the largest |lambda| */
} stability_spectrum;

/* J at t_start from params and its eigenvalues. Returns 0, or -1 (memory, potential,
 * LAPACK; sp is then destroyed). */
int stability_spectrum_init(stability_spectrum *sp, const apf_params *params);
void stability_spectrum_destroy(stability_spectrum *sp);

/* The largest eigenvalue modulus of a dense column-major n x n matrix (destroyed), its
 * eigenvalues into wr, wi. Returns 0, or -1 if dgeev fails. */
int stability_spectral_radius(int n, double *matrix, double *wr, double *wi, double *radius);

#endif

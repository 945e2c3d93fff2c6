/* The formation: undirected edges with rest lengths, and the penalty spring-damper forces
 * f_i = sum over edges (i,j) of (k_s C_ij + k_d Cd_ij) r_ij (see docs/model.md).
 * Pure: works on plain state arrays laid out per robot as (x, y, vx, vy). */
#ifndef APFSIM_FORMATION_H
#define APFSIM_FORMATION_H

#include "apfsim/params.h"

typedef struct formation {
    int n_robots;
    int n_edges;
    int (*edges)[2];     /* robot index pairs, in the config's order; owned */
    double *rest_length; /* d_ij per edge; owned */
    double stiffness;    /* k_s */
    double damping;      /* k_d */
    /* incidence, for summing each robot's edges in one fixed (edge) order:
     * robot i's neighbours are incident_other[incident_start[i] .. incident_start[i+1]) */
    int *incident_start; /* n_robots + 1; owned */
    int *incident_edge;  /* 2 n_edges; owned */
    int *incident_other; /* 2 n_edges; owned */
} formation;

int formation_init(formation *form, const apf_params *params);
void formation_destroy(formation *form);

/* Penalty forces f of robots first .. first + count - 1 from all robots' states
 * (4 doubles per robot), written to force (2 per local robot). Each robot's edges are
 * summed in edge order, so the result does not depend on which robots are local. */
void formation_forces(const formation *form, const double *states, int first, int count, double *force);

/* The derivative of formation_forces along a change dstates of every robot's state (same
 * layout): dforce = (d f / d states) dstates for the local robots, exact (f is a
 * polynomial in the states). For Jacobian-vector products (ARKode IMEX). */
void formation_forces_derivative(const formation *form, const double *states, const double *dstates,
                                 int first, int count, double *dforce);

/* |r_ij| - d_ij of edge e. */
double formation_edge_error(const formation *form, const double *states, int e);

#endif

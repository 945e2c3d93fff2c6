/* The formation: undirected edges with rest lengths, and the penalty spring-damper forces
 * f_i = sum over edges (i,j) of (k_s C_ij + k_d Cd_ij) r_ij (see docs/model.md).
 * Pure: works on plain state arrays laid out per robot as (x, y, vx, vy).
 *
 * Two views: the whole formation (global robot indices, built once from the parameters,
 * with each robot's incident edges for the partition), and a rank's part of it (the edges
 * with an end the rank owns, in global edge order, ends in the rank's local indices: built
 * by partition.c), on which the force loops run. */
#ifndef APFSIM_FORMATION_H
#define APFSIM_FORMATION_H

#include "base/params.h"

typedef struct formation {
    int n_robots;
    int n_edges;
    int (*edges)[2];     /* robot index pairs, in the config's order; owned */
    double *rest_length; /* d_ij per edge; owned */
    double stiffness;    /* k_s */
    double damping;      /* k_d */
    /* incidence: robot i's edges are incident_edge[incident_start[i] .. incident_start[i+1]),
     * in increasing edge order, their other ends in incident_other */
    int *incident_start; /* n_robots + 1; owned */
    int *incident_edge;  /* 2 n_edges; owned */
    int *incident_other; /* 2 n_edges; owned */
} formation;

int formation_init(formation *form, const apf_params *params);
void formation_destroy(formation *form);

/* One edge of a part: its ends as local robot indices, and its rest length. */
typedef struct formation_edge {
    int i, j;    /* local indices of edges[e][0] and edges[e][1] */
    double rest; /* d_ij */
} formation_edge;

typedef struct formation_part {
    int n_edges;
    formation_edge *edge; /* n_edges, in increasing global edge order; owned */
    /* the global numbers of the edges (formation_part_global), one of: */
    apf_index *global; /* n_edges: each edge's (a whole swarm's part); owned, or NULL */
    apf_index *base;   /* per owned robot: the number of its first counted edge less that
                          edge's place in the part (a spread swarm's: its counted edges are
                          numbered consecutively per first end, and lie together in the
                          part); or, with base_runs, per run of owned robots that share
                          it; owned, or NULL */
    int *base_runs;    /* the first owned robot of each run (rising), or NULL: base is per
                          robot. A run of owned robots with consecutive indices and the
                          edges between them shares its base (a grid's row within a rank's
                          chunk): 8 bytes a robot less; owned */
    int n_base_runs;
    int owned_first, owned_end; /* the local indices of the rank's owned robots: [first, end) */
    double stiffness, damping;
} formation_part;

void formation_part_destroy(formation_part *part);

/* Whether the rank counts the part's edge k: it owns the edge's first end. Each edge is
 * counted by exactly one rank (in the metrics, the sums, the tables); derived from the
 * end's local index rather than stored (a byte an edge). */
static inline bool formation_part_counts(const formation_part *part, int k)
{
    int i = part->edge[k].i;
    return i >= part->owned_first && i < part->owned_end;
}

/* The global number of the part's edge k, which the rank counts (formation_part_counts). */
static inline apf_index formation_part_global(const formation_part *part, int k)
{
    if (part->global) return part->global[k];
    int owned = part->edge[k].i - part->owned_first;
    if (!part->base_runs) return part->base[owned] + k;
    int low = 0, high = part->n_base_runs - 1; /* the last run that starts at or before it */
    while (low < high) {
        int mid = low + (high - low + 1) / 2;
        if (part->base_runs[mid] <= owned) low = mid;
        else high = mid - 1;
    }
    return part->base[low] + k;
}

/* The penalty forces of every local robot that an edge of the part touches, from the local
 * states (4 doubles per local robot), into force (2 per local robot, n_local robots; zeroed
 * first). Each edge is evaluated once and added to both ends in global edge order, so each
 * owned robot's force is the same sum, in the same order, whichever robots are local:
 * bitwise the same for any partition. Forces of ghost robots are partial: ignore them. */
void formation_part_forces(const formation_part *part, const double *states, int n_local, double *force);

/* formation_part_forces that also raises *max_error to the largest | |r_ij| - d_ij | over
 * the part's counted edges at these states, *at = the part index where it last rose (-1
 * if it did not): the run's formation metric, taken in the same pass. */
void formation_part_forces_tracked(const formation_part *part, const double *states, int n_local,
                                   double *force, double *max_error, int *at);

/* formation_part_forces that also sets *damper = (k_d/2) sum over the part's counted edges of
 * Cd_ij^2, the power the dampers dissipate (each edge counted by one rank: the ranks' sums
 * add up), from the same pass; with max_error (else NULL) tracked as above. For the energy
 * budget's stage powers (dynamics.h). */
void formation_part_forces_powered(const formation_part *part, const double *states, int n_local,
                                   double *force, double *max_error, int *at, double *damper);
/* That power alone, bitwise the same number as formation_part_forces_powered's. */
double formation_part_damper_power(const formation_part *part, const double *states);

/* The same metric alone (no forces). */
void formation_part_track_errors(const formation_part *part, const double *states, double *max_error,
                                 int *at);

/* The derivative of formation_part_forces along a change dstates of the local states (same
 * layout): dforce = (d f / d states) dstates, exact (f is a polynomial in the states). For
 * Jacobian-vector products (ARKode IMEX). */
void formation_part_forces_derivative(const formation_part *part, const double *states,
                                      const double *dstates, int n_local, double *dforce);

/* |r_ij| - d_ij of the part's edge k. */
double formation_part_edge_error(const formation_part *part, const double *states, int k);

/* 3-D (simulation.dimension = 3; formation_space.c): states of 6 doubles a local robot
 * (x, y, z, vx, vy, vz), forces of 3. With max_error (else NULL) the edge metric as
 * formation_part_forces_tracked's (*at = -1 first). */
void formation_part_forces_3d(const formation_part *part, const double *states, int n_local, double *force,
                              double *max_error, int *at);
/* formation_part_forces_derivative's in 3-D (forces of 3 a robot). */
void formation_part_forces_derivative_3d(const formation_part *part, const double *states, const double *dstates,
                                         int n_local, double *dforce);
void formation_part_track_errors_3d(const formation_part *part, const double *states, double *max_error, int *at);
double formation_part_edge_error_3d(const formation_part *part, const double *states, int k);

#endif

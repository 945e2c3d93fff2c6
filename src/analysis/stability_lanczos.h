/* The fastest mode of a large swarm's linearization at t_start (the advisor's path above
 * STABILITY_EXACT_MAX robots): Lanczos (120 steps, 30 to 120 when N is huge) on the
 * mass-normalized stiffness S = M^-1/2 sym(K - Ju) M^-1/2 with a matrix-free product,
 * linear in the edges, and the mode's damping by Rayleigh quotients. It runs on a rank's
 * share of the swarm, its vectors split over the ranks like the states, with no stored
 * basis (three vectors; a second pass regenerates them for the Ritz vector); its sums are
 * exact, so the result is bitwise the same on any number of ranks. No MPI: the ranks talk
 * through the share's callbacks. Units: 1/time^2 (theta), 1/time (dampings). */
#ifndef APFSIM_STABILITY_LANCZOS_H
#define APFSIM_STABILITY_LANCZOS_H

#include "base/params.h"
#include "model/formation.h"

/* A rank's share of the swarm for the Lanczos path (partition.h's local view): robots
 * [offset, offset + n_owned) of the n_local it holds are its own, the others ghosts. */
typedef struct stability_share {
    apf_index n_global;         /* robots in the run */
    int n_owned, n_local, offset;
    const apf_index *global;    /* n_local: global index of every local robot (NULL: the identity) */
    const double *states;       /* 2D n_local: (x, y, vx, vy) at t_start, ghosts included (3-D: x, y, z, vx, vy, vz;
                                   D = simulation.dimension) */
    const double *mass;         /* n_owned */
    const double *goal;         /* D n_owned: the owned robots' goals (per-robot goals), or NULL: potential.target */
    const formation_part *part; /* the edges with an owned end (local ends, rest lengths, counted) */
    /* memory the caller lends for the pass (NULL / 0: it allocates its own), so that its peak
     * stays within the run's: the ghosts' vector (D n_local doubles) and up to 4 vectors of
     * D n_owned doubles each, one after the other; their contents are overwritten */
    double *lent_local;
    double *lent_owned;
    int lent_owned_vectors;
    /* collectives on every rank, in the same order (NULL: one rank, no ghosts): */
    void *context;
    void (*share)(void *context, double *local); /* D values per local robot: the ghosts' from their owners */
    void (*sum)(void *context, double *values, int n); /* elementwise over the ranks, in place */
    void (*max)(void *context, double *values, int n);
} stability_share;

/* The fastest mode, the same on every rank. */
typedef struct stability_mode {
    double theta;     /* S's largest eigenvalue: omega_max^2 */
    double d_stage;   /* its damping x^T M^-1/2 c M^-1/2 x: the friction (stage-evaluated) */
    double d_held;    /* x^T M^-1/2 D M^-1/2 x: the edge dampers (held with the step coupling) */
    double gamma_max; /* the largest c / m_i */
    int steps;        /* Lanczos iterations */
} stability_mode;

/* The fastest mode from params' scalars (potential, control, stiffness) and the share, on
 * every rank of the run (collective through the share's callbacks). Returns 0, or -1 on
 * every rank if one ran out of memory or LAPACK failed. */
int stability_lanczos_mode(const apf_params *params, const stability_share *share, stability_mode *mode);

#endif

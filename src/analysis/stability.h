/* The stability advisor (docs/model.md, "Stability of the time steppers"): the
 * linearization of the robots' equations at t_start, its largest eigenvalue magnitude,
 * and from it and each scheme's stability region the largest stable fixed step:
 *   - classic RK4 with stage coupling (= RK4 of the whole system): the exact spectrum
 *     against R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24, by bisection along each
 *     eigenvalue's ray;
 *   - the 2005 step coupling (u and f held over the step): the spectral radius of its
 *     one-step amplification matrix, by bisection on h;
 *   - an explicit ARKode table: its stability polynomial from the Butcher table;
 *   - IMEX: not limited by the springs (only the explicit friction's -c/m is).
 * Exact (LAPACK dgeev on the 4N x 4N Jacobian) for N <= STABILITY_EXACT_MAX robots, from
 * the whole (tiny) system in apf_params; above, Lanczos (120 steps, 30 to 120 when N is
 * huge) on the mass-normalized stiffness with a matrix-free product, linear in the edges,
 * and the fastest mode's damping by Rayleigh quotients. The Lanczos path runs on a rank's
 * share of the swarm (stability_share: its owned robots, ghosts, formation part), its
 * vectors split over the ranks like the states, with no stored basis (three vectors, a
 * second pass regenerates them for the Ritz vector); its sums are exact, so the report is
 * bitwise the same on any number of ranks.
 * Pure: plain arrays and apf_params' scalars, no MPI (the ranks talk through the share's
 * callbacks), no files. Units: 1/time, time. */
#ifndef APFSIM_STABILITY_H
#define APFSIM_STABILITY_H

#include "base/params.h"
#include "model/formation.h"

#include <stdbool.h>
#include <stdio.h>

enum { STABILITY_EXACT_MAX = 64, STABILITY_MAX_DEGREE = 16 };

typedef struct stability_report {
    bool exact;           /* dgeev on the full Jacobian; else Lanczos (modal) */
    int lanczos_steps;    /* Lanczos iterations (0 when exact) */
    double rho;           /* largest |lambda| of the first-order system */
    double lambda[2];     /* that eigenvalue (re, im) */
    double omega_max;     /* sqrt of the largest eigenvalue of M^-1 K (0 if none > 0) */
    double growth;        /* largest Re lambda: > 0 is a physically growing mode */
    double h_rk4;         /* classic RK4, stage coupling */
    double h_step;        /* the 2005 step coupling; 0 if unstable at every step */
    double h_step_simple; /* the leading-order 2 c / omega_max^2 (README), for comparison */
    bool has_method;      /* integrator = "arkode", explicit: h_method below */
    double h_method;      /* the configured ARKode table (fixed steps) */
    double h_imex;        /* IMEX: the explicit part's limit (friction -c/m only) */
    double h_limit;       /* the limit of the configured run; HUGE_VAL if none applies */
    const char *limit_of; /* which scheme h_limit belongs to, e.g. "rk4, stage" */
} stability_report;

/* Analyses the run in params at t_start (positions, velocities, edges, masses, the
 * potential and control). Returns 0, or -1 if out of memory or LAPACK failed. */
int stability_analyze(const apf_params *params, stability_report *report);
/* The same with the path forced (tests): exact < 0 automatic, 0 Lanczos, 1 exact. */
int stability_analyze_path(const apf_params *params, stability_report *report, int exact);

/* A rank's share of the swarm for the Lanczos path (partition.h's local view): robots
 * [offset, offset + n_owned) of the n_local it holds are its own, the others ghosts. */
typedef struct stability_share {
    apf_index n_global;         /* robots in the run */
    int n_owned, n_local, offset;
    const apf_index *global;    /* n_local: global index of every local robot (NULL: the identity) */
    const double *states;       /* 4 n_local: (x, y, vx, vy) at t_start, ghosts included */
    const double *mass;         /* n_owned */
    const formation_part *part; /* the edges with an owned end (local ends, rest lengths, counted) */
    /* collectives on every rank, in the same order (NULL: one rank, no ghosts): */
    void *context;
    void (*share)(void *context, double *local); /* 2 values per local robot: the ghosts' from their owners */
    void (*sum)(void *context, double *values, int n); /* elementwise over the ranks, in place */
    void (*max)(void *context, double *values, int n);
} stability_share;

/* The Lanczos path on every rank of the run (collective through share's callbacks), from
 * params' scalars (potential, control, stiffness, integrator) and the share: the same
 * report, bit for bit, on every rank and for any number of ranks. Returns 0, or -1 on
 * every rank if one ran out of memory or LAPACK failed. */
int stability_analyze_shared(const apf_params *params, const stability_share *share, stability_report *report);

/* The lines --check prints ("largest stable step: 0.021 (rk4, stage); ..."), each line
 * starting with prefix. */
void stability_print(FILE *stream, const char *prefix, const apf_params *params, const stability_report *report);

/* If the run's step exceeds the limit: writes a warning (or, with simulation.stability =
 * "refuse", an error) naming what to change into message and returns 1 (or 2 to refuse);
 * returns 0 when the step is within the limit or stability = "ignore". */
int stability_verdict(const apf_params *params, const stability_report *report, char *message, size_t size);

/* ---- pieces, for the tests ---- */

/* The stability polynomial R(z) = sum_k coef[k] z^k of an explicit Butcher table (s
 * stages, A row-major s x s, strictly lower triangular, weights b): coef[k] = b^T A^(k-1) 1.
 * Returns the degree (<= s). */
int stability_polynomial(int stages, const double *A, const double *b, double *coef);
/* The same for "rk4" or a SUNDIALS ERK table name (ARKodeButcherTable_LoadERKByName).
 * Returns the degree, or -1 for an unknown name. */
int stability_polynomial_of(const char *method, double coef[STABILITY_MAX_DEGREE + 1]);

/* The largest h with |R(t lambda)| <= 1 for all t in (0, h] (lambda = re + i im).
 * A growing mode (re > 0) is taken on the imaginary axis (its ray is never in the
 * region); returns HUGE_VAL for lambda = 0 or a real positive lambda. */
double stability_ray_limit(const double *coef, int degree, double re, double im);

/* One mode of the step coupling: x'' = -omega2 x_n - d_held x'_n - d_stage x' over a
 * step (x_n, x'_n held), RK4 in the stage quantities. The largest h with spectral
 * radius <= 1 of its 2 x 2 amplification (0 if none). */
double stability_step_mode_limit(double omega2, double d_held, double d_stage);

#endif

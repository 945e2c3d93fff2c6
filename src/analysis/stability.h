/* The stability advisor (docs/model.md, "Stability of the time steppers"): the
 * linearization of the robots' equations at t_start, its largest eigenvalue magnitude,
 * and from it and each scheme's stability region the largest stable fixed step:
 *   - classic RK4 with stage coupling (= RK4 of the whole system): the exact spectrum
 *     against its tableau's R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24, by bisection along each
 *     eigenvalue's ray (stability_polynomial.h);
 *   - the 2005 step coupling (u and f held over the step): the spectral radius of its
 *     one-step amplification matrix, by bisection on h (stability_step.h);
 *   - an explicit ARKode table: its stability polynomial from the Butcher table;
 *   - IMEX: not limited by the springs (only the explicit friction's -c/m is).
 * Exact (LAPACK dgeev on the 4N x 4N Jacobian, 6N x 6N in 3-D: stability_dense.h) for N <=
 * STABILITY_EXACT_MAX robots, from the whole (tiny) system in apf_params; above, the
 * fastest mode by a distributed Lanczos on a rank's share of the swarm
 * (stability_lanczos.h), bitwise the same report on any number of ranks.
 * Pure: plain arrays and apf_params' scalars, no MPI (the ranks talk through the share's
 * callbacks), no files. Units: 1/time, time. */
#ifndef APFSIM_STABILITY_H
#define APFSIM_STABILITY_H

#include "analysis/stability_lanczos.h"
#include "analysis/stability_polynomial.h"
#include "analysis/stability_step.h"
#include "base/params.h"

#include <stdbool.h>
#include <stdio.h>

enum { STABILITY_EXACT_MAX = 64 };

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
    bool kinematic;       /* a unicycle: not estimated */
    bool single_integrator; /* the single integrator's exact spectrum of (J_u - K) / c */
} stability_report;

/* Analyses the run in params at t_start (positions, velocities, edges, masses, the
 * potential and control). Returns 0, or -1 if out of memory or LAPACK failed. */
int stability_analyze(const apf_params *params, stability_report *report);
/* The same with the path forced (tests): exact < 0 automatic, 0 Lanczos, 1 exact. */
int stability_analyze_path(const apf_params *params, stability_report *report, int exact);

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

#endif

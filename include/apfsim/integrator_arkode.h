/* The SUNDIALS ARKode integrator (simulation.integrator = "arkode"): one ERKStep or
 * ARKStep (IMEX) integrator for the whole run over an NVECTOR_PARALLEL vector that wraps
 * the rank's own robot states; its right-hand side is dynamics_rhs, the one RK4 uses.
 * This is the only module that includes SUNDIALS headers. */
#ifndef APFSIM_INTEGRATOR_ARKODE_H
#define APFSIM_INTEGRATOR_ARKODE_H

#include "apfsim/diagnostics.h"
#include "apfsim/dynamics.h"
#include "apfsim/params.h"

typedef struct arkode_integrator arkode_integrator;

typedef struct arkode_stats {
    long steps;                 /* internal steps taken */
    long rhs_explicit;          /* explicit right-hand side evaluations */
    long rhs_implicit;          /* implicit ones (IMEX) */
    long error_test_failures;
    long nonlinear_iterations;
    long linear_iterations;
} arkode_stats;

/* Checks the arkode group against SUNDIALS (method names, embeddings, combinations);
 * every problem goes to diag. Returns 0 or -1. Needs no MPI. */
int arkode_check_params(const apf_params *params, diagnostics *diag);

/* Creates the integrator at t_start for y_local (n_local doubles, wrapped, not copied).
 * Every rank calls it. Returns NULL with the problem in diag. */
arkode_integrator *arkode_create(const apf_params *params, dynamics *dyn, double *y_local, int n_local,
                                 diagnostics *diag);
/* Advances y_local to exactly t_next. Every rank calls it with the same t_next, so the
 * collectives inside the right-hand side match. Returns 0, or -1 with diag. */
int arkode_advance(arkode_integrator *ark, double t_next, diagnostics *diag);
void arkode_get_stats(const arkode_integrator *ark, arkode_stats *stats);
void arkode_destroy(arkode_integrator *ark);

#endif

/* The SUNDIALS ARKode integrator (simulation.integrator = "arkode"): one ERKStep or
 * ARKStep (IMEX) integrator for the whole run over an NVECTOR_PARALLEL vector that wraps
 * the rank's own robot states; its right-hand side is dynamics_rhs, the one RK4 uses.
 * This is the only module that includes SUNDIALS headers (docs/integrators.md).
 *
 * Methods (arkode.method):
 *   "rk4"              classic RK4 from a user-supplied Butcher table (no embedding);
 *   "ARKODE_..."       a SUNDIALS ERK table by name, e.g. "ARKODE_DORMAND_PRINCE_7_4_5";
 *   with imex = true   the explicit half of an ARK IMEX pair, e.g.
 *                      "ARKODE_ARK436L2SA_ERK_6_3_4": its DIRK partner takes the stiff
 *                      part (formation springs and kinematics, see dynamics.h). */
#ifndef APFSIM_INTEGRATOR_ARKODE_H
#define APFSIM_INTEGRATOR_ARKODE_H

#include "apfsim/diagnostics.h"
#include "apfsim/dynamics.h"
#include "apfsim/params.h"

#include <stdbool.h>

typedef struct arkode_integrator arkode_integrator;

typedef struct arkode_stats {
    long steps;        /* internal steps taken */
    long rhs_explicit; /* explicit right-hand side evaluations */
    long rhs_implicit; /* implicit ones (IMEX); the exact Jacobian-vector
                          products, one per linear iteration, are not counted */
    long error_test_failures;
    long nonlinear_iterations;
    long linear_iterations;
} arkode_stats;

/* What a method name stands for (arkode_method_info). */
typedef struct arkode_method {
    int stages;          /* s of the explicit table */
    int order;           /* q */
    int embedding_order; /* p of the embedded error estimate, 0 if none */
    bool fsal;           /* first same as last: s - 1 evaluations per step */
    bool erk_workaround; /* c[s-1] = 1 without being FSAL: SUNDIALS 6.4.1's ERKStep
                            would reuse the last stage as the next first one, so the
                            adapter forces a fresh first stage (s evaluations) */
    bool imex;           /* an ARK pair: ARKStep with the implicit partner */
} arkode_method;

/* The valid method names: "rk4", then SUNDIALS' ERK tables (index 0 .. count - 1). */
int arkode_method_count(void);
const char *arkode_method_name(int index);

/* Looks up arkode.method (with imex as in arkode.imex). Returns 0, or -1 with the valid
 * names in diag. Needs no MPI. */
int arkode_method_info(const char *method, bool imex, arkode_method *info, diagnostics *diag);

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
/* The statistics so far (updated by every arkode_advance). */
void arkode_get_stats(const arkode_integrator *ark, arkode_stats *stats);
void arkode_destroy(arkode_integrator *ark);

#endif

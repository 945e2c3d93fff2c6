/* The SUNDIALS ARKode integrator (simulation.integrator = "arkode"): one ERKStep or
 * ARKStep (IMEX) integrator for the whole run over a vector that wraps the rank's owned
 * robot states (SUNDIALS' serial vector, its reductions over the ranks through exchange.h);
 * its right-hand side is dynamics_rhs, the one RK4 uses (which shares the ghosts, or every
 * state, before the forces).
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

#include "base/diagnostics.h"
#include "integrate/dynamics.h"
#include "integrate/integrator.h"
#include "base/params.h"

#include <stdbool.h>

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

/* The integrator of simulation.integrator = "arkode" (see integrator_create): created at
 * t_start over y (n_owned robots, wrapped, not copied). Every rank calls it. */
integrator *arkode_create(const apf_params *params, dynamics *dyn, double *y, diagnostics *diag);

#endif

/* One interface to the time integrators (simulation.integrator): the hand-written RK4
 * (integrator_rk4.c, stage or step coupling) and SUNDIALS ARKode (integrator_arkode.c:
 * fixed, adaptive, IMEX). The time loop (run/loop.c) only creates, advances and destroys.
 *
 * Contract: after integrator_create and after every integrator_advance, y (the owned
 * robots' states, n_owned x STATE_PER_ROBOT) holds the state at the time reached and
 * dyn->states the local states (owned and ghosts) at that time, shared. Every rank makes
 * the same calls with the same arguments (the exchanges inside are collective), and
 * integrator_advance returns the same status on every rank. */
#ifndef APFSIM_INTEGRATOR_H
#define APFSIM_INTEGRATOR_H

#include "base/diagnostics.h"
#include "integrate/dynamics.h"
#include "base/params.h"

#include <stdbool.h>
#include <stddef.h>

typedef struct integrator_stats {
    long steps;        /* steps taken (internal steps, when adaptive) */
    long rhs_explicit; /* (explicit) right-hand side evaluations */
    long rhs_implicit; /* implicit ones (IMEX); the exact Jacobian-vector products, one
                          per linear iteration, are not counted */
    long error_test_failures;
    long nonlinear_iterations;
    long linear_iterations;
} integrator_stats;

typedef struct integrator integrator;

/* The operations behind the interface (one set per integrator). */
typedef struct integrator_ops {
    const char *name; /* "rk4", "arkode" */
    int (*advance)(integrator *it, long to_step, diagnostics *diag);
    void (*get_stats)(const integrator *it, integrator_stats *stats);
    /* one line: steps, evaluations, ... */
    void (*describe)(const integrator *it, char *buffer, size_t size);
    void (*destroy)(integrator *it);
    /* continue from step (a restart): y holds the state there, already shared */
    int (*restart)(integrator *it, long step, diagnostics *diag);
} integrator_ops;

/* The common head of every integrator (its first member). */
struct integrator {
    const integrator_ops *ops;
    const apf_params *params;
    dynamics *dyn;
    double *y;     /* the owned states; not owned */
    long step;     /* the step reached: t = params_time(params, step) */
    long interval; /* steps between the time loop's looks at the state: 1, or
                      simulation.output_every when the integrator chooses its own steps */
    bool forces_from_shared; /* an advance begins with formation forces from dyn->states
                                as they are (the states at the step reached): RK4 */
};

/* Advances y to t = params_time(to_step), to_step > the step reached. Returns 0, or -1 on
 * every rank with the problem in diag of the lowest failing rank (empty on the others). */
int integrator_advance(integrator *it, long to_step, diagnostics *diag);
/* A restart: the integrator, created with y set to the checkpoint's state at step,
 * continues from there as if it had reached it (fixed steps: exactly the same steps;
 * ARKode's adaptive step and IMEX predictor history start afresh). Collective. Returns 0,
 * or -1 with diag. */
int integrator_restart(integrator *it, long step, diagnostics *diag);
void integrator_get_stats(const integrator *it, integrator_stats *stats);
void integrator_describe(const integrator *it, char *buffer, size_t size);
const char *integrator_name(const integrator *it);
void integrator_destroy(integrator *it);

/* The energy budget's extra states (dynamics.h, WORK_*) over one step h of an explicit
 * table with weights b (stages of them), from its stages' powers D, P:
 * dyn->work += h sum_i b_i g(power_i), g = dynamics_work_rates. For an integrator that
 * keeps its stages' powers (ARKode); RK4 advances them in its stage loop. */
void dynamics_powers_step(dynamics *dyn, int stages, const double *b, const double (*power)[2], double h);

#endif

/* The root object of a run: owns the parameters, potential, formation, exchange,
 * dynamics, integrator, output and timers; builds them in dependency order and
 * destroys them in reverse. */
#ifndef APFSIM_SIM_H
#define APFSIM_SIM_H

#include "apfsim/budget.h" /* numerics hook */
#include "apfsim/cli.h"
#include "apfsim/dynamics.h"
#include "apfsim/exchange.h"
#include "apfsim/formation.h"
#include "apfsim/integrator_arkode.h"
#include "apfsim/integrator_rk4.h"
#include "apfsim/output.h"
#include "apfsim/params.h"
#include "apfsim/potential.h"
#include "apfsim/timers.h"

typedef struct sim_metrics {
    double max_edge_error;         /* max over the run of | |r_ij| - d_ij | */
    long max_edge_error_at[2];     /* edge, step */
    double min_obstacle_clearance; /* min over the run of the distance to an obstacle */
    long min_obstacle_clearance_at[2];
    double min_workspace_clearance; /* min over the run of the distance to the workspace boundary */
    long min_workspace_clearance_at[2];
} sim_metrics;

typedef struct sim {
    int rank, size;
    bool quiet;
    apf_params params;
    potential pot;
    formation form;
    exchange *ex;
    dynamics dyn;
    rk4 rk;                 /* simulation.integrator = "rk4" */
    arkode_integrator *ark; /* simulation.integrator = "arkode" */
    output out;
    timers time;
    double *y_local; /* this rank's robots, STATE_PER_ROBOT each; owned */
    long steps_done;
    sim_metrics metrics; /* this rank's part until sim_run combines them */
    budget bud;          /* numerics hook: energy budget, DIR/diagnostics.dat */
    int built;           /* how many parts sim_init built, for sim_destroy */
} sim;

/* Reads and checks the configuration and builds the run. Returns 0, 1 for a problem
 * reported on every rank (exit status 1), or -1 for --check done (exit status 0). */
int sim_init(sim *s, const cli_options *options);
/* The time loop. Returns the exit status: 0, or 1 after a failure reported on every
 * rank (collision, non-finite state, write error). */
int sim_run(sim *s);
void sim_destroy(sim *s);

#endif

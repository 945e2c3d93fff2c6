/* The root object of a run: owns the parameters, potential, formation, partition,
 * exchange, dynamics, integrator, output and timers; builds them in dependency order and
 * destroys them in reverse. */
#ifndef APFSIM_SIM_H
#define APFSIM_SIM_H

#include "analysis/budget.h" /* numerics hook */
#include "io/checkpoint.h"
#include "config/cli.h"
#include "integrate/dynamics.h"
#include "parallel/exchange.h"
#include "model/formation.h"
#include "integrate/integrator.h"
#include "io/output.h"
#include "base/params.h"
#include "swarm/partition.h"
#include "parallel/spread.h"
#include "model/potential.h"
#include "run/hooks.h"
#include "base/timers.h"

typedef struct sim_metrics {
    double max_edge_error;         /* max over the run of | |r_ij| - d_ij | */
    apf_index max_edge_error_at[2]; /* edge, step (as the checkpoint stores them: int64) */
    double min_obstacle_clearance;  /* min over the run of the distance to an obstacle */
    apf_index min_obstacle_clearance_at[2]; /* robot, step */
    double min_workspace_clearance; /* min over the run of the distance to the workspace boundary */
    apf_index min_workspace_clearance_at[2];
} sim_metrics;

/* How a run ended, the summary's figures (duty_summary.c), on every rank after sim_run:
 * NaN for no edges, no obstacles, no workspace. For the rows of a sweep. */
typedef struct sim_outcome {
    double centroid_distance, max_edge_error, min_obstacle_clearance, min_workspace_clearance;
} sim_outcome;

typedef struct sim {
    const apf_comm *comm; /* the ranks this run lives on (not owned): every collective uses it */
    int rank, size;
    bool quiet;
    bool overwrite;  /* --overwrite: an earlier run in the output directory is replaced */
    bool restarting; /* --restart: the directory holds the run being continued (kept as is) */
    apf_params params;
    potential pot;
    formation form;
    partition pt;
    exchange *ex;
    dynamics dyn;
    integrator *integ;
    output out;
    timers time;
    double *y;         /* the owned robots' states, STATE_PER_ROBOT each; owned */
    int exchange_kind; /* exchange_kind that runs (auto resolved) */
    long ghosts_total; /* ghosts summed over ranks (the auto rule's measure) */
    spread_held held;  /* a spread swarm's setup: the most robot and edge records held */
    spread_file file_rows; /* a spread file layout's rows this rank read, until the setup */
    long steps_done;
    sim_metrics metrics; /* this rank's part until sim_run combines them */
    budget bud;          /* the energy budget, DIR/diagnostics.dat (simulation.diagnostics) */
    int track_at;        /* where the edge metric rose in a tracked force evaluation */
    checkpoint resume;      /* the checkpoint read (restarting); owned */
    long start_step;        /* the step the time loop begins at (resume.step, or 0) */
    bool checkpointed;      /* this run wrote DIR/checkpoint.bin */
    /* how the run ended, the same on every rank once sim_run returns: */
    int exit_status;        /* what sim_run returns: 0, 1 (failure), 128 + signal (clean stop) */
    char stop_reason[1024]; /* "completed", or the failure's message, or "interrupted by SIGINT at t = .." */
    int built;           /* how many parts sim_build built, for sim_destroy */
    sim_hooks hooks;     /* the time loop's duties (duties.h) and any a program adds */
    bool repeating_look; /* a restart's first look: its rows and samples were written before */
    bool stopped_on_write;             /* the stop agreement saw a write failure */
    exchange_counters loop_counters;   /* the exchanges of the time loop */
    /* sweeps: */
    sim_outcome outcome; /* set by the summary duty */
    bool no_files;       /* a sweep member of keep = "none": no run.cfg, no summary.json (set before sim_build) */
} sim;

/* Reads and checks the configuration and builds the run. Returns 0, 1 for a problem
 * reported on every rank (exit status 1), or -1 for --check done (exit status 0). */
int sim_init(sim *s, const cli_options *options, const apf_comm *comm);
/* Builds the run from s->params, already filled and checked (s zeroed otherwise but for
 * comm, params, quiet, overwrite and restarting; sim_init's second half, for programs that make
 * their own parameters). Returns 0, or 1 for a problem reported on every rank. */
int sim_build(sim *s);
void sim_destroy(sim *s);

/* The exchange the run uses after simulation.exchange = "auto": "neighbor" when
 * n_robots >= SIM_AUTO_MIN_ROBOTS and the ghosts summed over ranks are at most half of
 * what Allgather delivers, (size - 1) n_robots; else "allgather". Pure. */
enum { SIM_AUTO_MIN_ROBOTS = 64 };
int sim_auto_exchange(apf_index n_robots, int size, long ghosts_total);

#endif

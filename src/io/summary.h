/* The end-of-run summary: every figure of a run in one struct, filled by sim.c (which
 * gathers them over the ranks), printed as text on stdout and written as JSON to
 * DIR/summary.json by rank 0 (docs/output.md, "summary.json"). No MPI here: this module
 * only formats what it is given. */
#ifndef APFSIM_SUMMARY_H
#define APFSIM_SUMMARY_H

#include "analysis/budget.h"
#include "integrate/integrator.h"
#include "base/timers.h"
#include "io/failure.h"

#include <stdbool.h>
#include <stdio.h>

/* A figure over the ranks: min / avg / max, and each rank's value. */
typedef struct summary_spread {
    double min, avg, max;
    const double *per_rank; /* ranks values on rank 0, else NULL (JSON null); not owned */
} summary_spread;

/* Where an extreme of the run was reached. */
typedef struct summary_extreme {
    bool present;     /* false: no edges / no obstacles / no workspace (JSON null) */
    double value;     /* the largest error, or the smallest clearance */
    apf_index index;  /* the edge (formation error) or the robot (clearances) */
    const char *name; /* the robot's name (clearances) */
    long step;
    double t;
} summary_extreme;

typedef struct summary {
    /* the run */
    const char *version, *config_path;
    apf_index robots;
    int ranks;
    const char *integrator, *coupling;
    double h;
    /* how it ended */
    int exit_status;     /* apfsim's exit status: 0, 1 (failure), 128 + signal */
    apf_failure failure; /* its kind (failure.h) */
    const char *reason; /* "completed" or the message; "" until sim_run sets one */
    long start_step;        /* 0, or the checkpoint's step a restart began at */
    const char *checkpoint; /* the last checkpoint this run wrote, or NULL */
    /* progress and speed */
    long steps_done, steps_planned;
    double t_start, t_reached, t_end;
    double wall;                    /* the total timer's max over ranks, seconds */
    double steps_per_second;        /* 0 when wall is 0 (as the text prints) */
    double us_per_robot_step;       /* wall x ranks / (steps x robots), microseconds */
    double robot_stages_per_second; /* RHS evaluations x robots / wall */
    long rhs_evaluations;           /* explicit ones, max over ranks */
    /* the timers of timers.h, per rank, and their calls (max over ranks, and per rank) */
    summary_spread timer[TIMER_COUNT];
    long timer_calls[TIMER_COUNT];
    const long *timer_calls_per_rank[TIMER_COUNT]; /* ranks values on rank 0, else NULL */
    /* where the robots ended */
    double centroid[3], target[3], centroid_distance; /* z: 3-D runs */
    int dimension; /* 2, or 3: the points above have three components */
    /* per-robot goals: whether any robot has one of its own, their centroid (the target
     * without), which centroid_distance is measured to, and max_i |q_i - q_T,i| */
    bool goals;
    double goal_centroid[3], max_goal_distance;
    /* the run's extremes */
    summary_extreme edge_error; /* index: the edge */
    apf_index edge_robots[2];   /* its robots' indices */
    const char *edge_names[2];  /* and names */
    double rest_length;         /* its rest length d_ij */
    summary_extreme obstacle_clearance, workspace_clearance; /* index, name: the robot */
    /* robot-robot contact (run/duty_contact.c): off (contact_mode NULL: JSON null), or its
     * mode, the entries into contact, and the smallest separation (present: some pair came
     * closer than the skin) with its two robots */
    const char *contact_mode;
    apf_index contacts;
    summary_extreme min_separation; /* index: the first robot */
    apf_index separation_robots[2];
    const char *separation_names[2];
    /* the actuator limit (control.max_acceleration) */
    bool limited;              /* a limit was configured */
    double max_acceleration;   /* alpha (limited) */
    apf_index saturated_stages; /* robot-stages where it bound, summed over the ranks (0 unlimited) */
    /* the safety filter (control.safety): its settings and ledger (integrate/safety_filter.h) */
    bool safety;
    double safety_distance; /* D_s, NAN: "bodies" (r_i + r_j) */
    double safety_gamma, safety_range;
    bool safety_right_hand;    /* control.safety.deadlock = "right_hand" */
    double safety_deflection;  /* its largest turn (radians) */
    apf_index safety_filtered, safety_saturated, safety_infeasible; /* robot-stages */
    double safety_h_min;    /* the smallest h over the run (INFINITY: no barrier) */
    const budget *budget; /* the energy budget, NULL when not open (output "none") */
    /* the exchange */
    bool replicated; /* allgather: every rank holds every robot */
    summary_spread ghosts;
    long ghosts_total;
    summary_spread bytes_per_step; /* bytes each rank sent per step */
    /* the setup */
    bool spread;                 /* each rank made its share (parallel/spread.h) */
    apf_index edges;             /* formation edges of the run */
    long held_robots, held_edges; /* the most robot and edge records a rank held at setup */
    /* the integrator (rank 0's statistics: every rank takes the same steps) */
    const char *integrator_name;
    integrator_stats stats;
    char integrator_line[512]; /* integrator_describe's line */
    /* the output */
    int output_format; /* output_format_kind */
    const char *output_dir;
    long rows_written; /* rows per robot file (text) or of trajectory.h5 (hdf5) */
} summary;

/* The summary's text (the lines docs and tests know), on stream. */
void summary_print_text(const summary *sm, FILE *stream);

/* Writes DIR/summary.json atomically: DIR/summary.json.tmp, flushed to disk, renamed.
 * Returns 0, or -1 after one message on stderr naming the file and the reason; no
 * summary.json.tmp is left and an earlier summary.json is not touched. */
int summary_write_json(const summary *sm);

#endif

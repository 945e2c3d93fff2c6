/* The root object of a run: owns the parameters, potential, formation, partition,
 * exchange, dynamics, integrator, output and timers; builds them in dependency order and
 * destroys them in reverse. What is private to one duty of the time loop (the checks'
 * metrics, the energy budget, the progress line's clock) is that duty's state (duties.h);
 * what a part of the run keeps across a restart is its own checkpoint section
 * (sim_add_section). Reading the configuration, applying the command line, reading a
 * checkpoint and --check are the program's (program.c). */
#ifndef APFSIM_SIM_H
#define APFSIM_SIM_H

#include "io/checkpoint.h"
#include "io/failure.h"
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

struct sim;

/* How a run is to be built, beside its parameters. */
typedef struct sim_options {
    bool quiet;     /* -q: no summary text, no progress line */
    bool overwrite; /* --overwrite: an earlier run in the output directory is replaced */
    bool no_files;  /* a sweep member of keep = "none": no directory prepared, no run.cfg, no summary.json */
    bool advise;    /* the stability advisor's verdict before the first step (a sweep gave its members theirs) */
    /* Adds the run's duties (duties_add_standard, and any of the caller's) once the states
     * and the integrator are built and before any file is opened or cut back: a restart's
     * sections reach their duties before the run touches its directory. Collective; returns
     * 0, or -1 on every rank (a message printed by one). NULL: the caller adds them after
     * sim_init. */
    int (*add_duties)(struct sim *s, void *context);
    void *context;
    /* control.law = "plugin" with the controller's functions handed in (the library's
     * apf_open_options.controller) in place of control.plugin's file; NULL: the file */
    const apf_controller_plugin *controller;
} sim_options;

/* How the run ended, the same on every rank once sim_run returns. */
typedef struct sim_end {
    int exit_status;     /* what sim_run returns: 0, 1 (failure), 128 + signal (clean stop) */
    apf_failure failure; /* its kind (io/failure.h), set with the reason where it is found */
    char reason[1024];   /* "completed", or the failure's message, or "interrupted at t = .." */
} sim_end;

/* The parts that keep restart data: each section with its owner, in registration order
 * (the order of the checkpoint's sections). */
typedef struct sim_sections {
    int count;
    const checkpoint_section *section[CHECKPOINT_SECTIONS_MAX];
    void *owner[CHECKPOINT_SECTIONS_MAX];
} sim_sections;

/* Where a stepped time loop stands (loop.c: sim_begin, sim_advance_to, sim_finish). */
typedef struct sim_loop {
    bool begun, finished;
    long n;           /* the step the states are at */
    long looks;       /* looks made, for the stop agreement's interval */
    bool looked;      /* step n's look (its duties) is made */
    int status;       /* 0, or the loop's end: 1 failed, 128 + N stopped */
    exchange_counters before; /* the exchanges and the integrator's counts at sim_begin */
    integrator_stats initial;
} sim_loop;

enum { SIM_BUILT_ALL = 8 }; /* sim.built once every part is built (the duties' files next) */

typedef struct sim {
    const apf_comm *comm; /* the ranks this run lives on (not owned): every collective uses it */
    int rank, size;
    sim_options options;
    bool restarting; /* the run continues the checkpoint resume (its directory kept as is) */
    apf_params params;
    potential pot;
    formation form;
    partition pt;
    exchange *ex;
    dynamics dyn;
    integrator *integ;
    output out;
    timers time;
    double *y;                 /* the owned robots' states, dyn.stride each (4; 6 in 3-D); owned */
    apf_index ghosts_total;    /* ghosts summed over ranks (the auto rule's measure) */
    spread_held held;          /* a spread swarm's setup: the most robot and edge records held */
    spread_file file_rows;     /* a spread file layout's rows this rank read, until the setup */
    checkpoint resume;         /* the checkpoint continued (restarting); owned */
    sim_sections sections;     /* what a checkpoint holds beside the states */
    long start_step;           /* the step the time loop begins at (resume.step, or 0) */
    long steps_done;           /* the last step checked without a problem */
    bool checkpointed;         /* this run wrote DIR/checkpoint.bin */
    sim_end end;               /* how the run ended */
    int built;                 /* how many parts sim_build built, for sim_destroy (SIM_BUILT_ALL: done) */
    sim_hooks hooks;           /* the time loop's duties (duties.h) and any a program adds */
    bool repeating_look;       /* a restart's first look: its rows and samples were written before */
    bool stopped_on_write;     /* the stop agreement saw a write failure */
    exchange_counters loop_counters; /* the exchanges of the time loop */
    sim_loop loop;             /* the time loop's place (sim_run, or a program that steps it) */
} sim;

/* What a run is built from (the program's prolog, program.c): sim_init takes it over. */
typedef struct sim_inputs {
    apf_params params;     /* filled and checked */
    spread_file file_rows; /* a spread file layout's rows this rank read (spread_read_file), or none */
    bool restarting;       /* resume holds the checkpoint to continue (checkpoint_read) */
    checkpoint resume;
} sim_inputs;

/* Builds the run on comm from inputs (taken over: s owns them, *inputs is zeroed).
 * Returns 0, or 1 for a problem reported on every rank (s is to be destroyed all the
 * same). */
int sim_init(sim *s, sim_inputs *inputs, const sim_options *options, const apf_comm *comm);
/* sim_init's building, for a program that fills s itself (s zeroed but for comm, params,
 * options, and restarting with resume). Returns 0, or 1 for a problem reported on every
 * rank. */
int sim_build(sim *s);
void sim_destroy(sim *s);

/* --check's analyses of params (the stability advisor, the rigidity), printed by rank 0
 * as comments. Collective above STABILITY_EXACT_MAX robots: the ranks build the run's
 * states on comm and analyse their shares. */
void sim_print_check(const apf_params *params, const apf_comm *comm);

/* Adds a part's checkpoint section (checkpoint.h) with its owner, for every checkpoint the
 * run writes; on a restart the section is unpacked from resume at once. The same sections
 * in the same order on every rank. Returns 0, or -1 with the problem in diag (the list is
 * full, or the section is missing or damaged in the checkpoint). */
int sim_add_section(sim *s, const checkpoint_section *section, void *owner, diagnostics *diag);

/* The centroid of the robots' positions, on every rank (collective: the owned robots'
 * sums, reduced). The summary's and the sweep's arrival. */
void sim_centroid(const sim *s, double centroid[2]);
/* The centroid's z in a 3-D run (collective: every rank; 0 in 2-D). */
void sim_centroid_z(const sim *s, double *z);
/* The largest distance |q_i - q_T,i| of a robot from its own goal at dyn->states
 * (collective: the same on every rank). */
double sim_max_goal_distance(const sim *s);

/* The exchange the run uses after simulation.exchange = "auto": "neighbor" when
 * n_robots >= SIM_AUTO_MIN_ROBOTS and the ghosts summed over ranks are at most half of
 * what Allgather delivers, (size - 1) n_robots; else "allgather". Pure. */
enum { SIM_AUTO_MIN_ROBOTS = 64 };
int sim_auto_exchange(apf_index n_robots, int size, apf_index ghosts_total);

#endif

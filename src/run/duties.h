/* The time loop's standard duties (hooks.h), one file each, registered by
 * duties_add_standard in this order: checks and metrics, output, energy budget, clean
 * stops, checkpoints, progress, summary. Each returns 0, or -1 when out of memory (or the
 * list is full). */
#ifndef APFSIM_DUTIES_H
#define APFSIM_DUTIES_H

#include "run/loop.h"
#include "analysis/budget.h"
#include "run/sim.h"

/* Collective: every standard duty the run needs, while sim_init builds the run
 * (sim_options.add_duties: a restart's sections reach them before a file is touched) or
 * after it, and before any extra duty of the program's. Returns 0, or -1 on every rank
 * when one ran out of memory (or a restart's section was missing). */
int duties_add_standard(sim *s);

int duty_checks_register(sim *s);     /* duty_checks.c: free space, finite states, metrics */
int duty_output_register(sim *s);     /* duty_output.c: rows, the files closed */
int duty_budget_register(sim *s);     /* duty_budget.c: the energy budget, diagnostics.dat */
int duty_stop_register(sim *s);       /* duty_stop.c: signals and write failures, agreed */
int duty_checkpoint_register(sim *s); /* duty_checkpoint.c: simulation.checkpoint_every */
int duty_progress_register(sim *s);   /* duty_progress.c: rank 0's progress line */
int duty_summary_register(sim *s);    /* duty_summary.c: the text summary, summary.json */
int duty_contact_register(sim *s);    /* duty_contact.c: robot-robot contact (simulation.contact) */
int duty_safety_register(sim *s);     /* duty_safety.c: the safety filter's safety.dat (control.safety) */

/* The contact duty's figures of the run so far (collective; on: the duty runs, else the
 * rest is unset and nothing was reduced). */
typedef struct contact_figures {
    bool on;
    int mode;                        /* CONTACT_STOP or CONTACT_COUNT */
    apf_index contacts;              /* entries into contact over the run (a pair again only after it separated) */
    double min_separation;           /* min |q_a - q_b| - r_a - r_b over pairs closer than the skin; HUGE_VAL: none */
    apf_index min_separation_at[3];  /* a, b (a < b), step; -1: none */
} contact_figures;
void duty_contact_figures(const sim *s, contact_figures *figures);

/* The checks duty's metrics of the run so far: the largest formation error, the smallest
 * clearances, with where and when. */
typedef struct sim_metrics {
    double max_edge_error;                  /* max over the run of | |r_ij| - d_ij | */
    apf_index max_edge_error_at[2];         /* edge, step */
    double min_obstacle_clearance;          /* min over the run of the distance to an obstacle */
    apf_index min_obstacle_clearance_at[2]; /* robot, step */
    double min_workspace_clearance;         /* min over the run of the distance to the workspace boundary */
    apf_index min_workspace_clearance_at[2];
} sim_metrics;

/* Collective: the run's metrics so far, combined over the ranks (the same on every rank;
 * +-HUGE_VAL where nothing was measured, no edges, obstacles or workspace: the caller
 * looks at isfinite). The summary's and a sweep's; the checks duty must be registered. */
void duty_checks_metrics(const sim *s, sim_metrics *metrics);
/* The energy budget duty's budget (its state), or NULL without it (simulation.diagnostics
 * false). The summary's. */
const budget *duty_budget_of(const sim *s);

/* Collective. Every file gets its rows up to step n, then rank 0 writes the checkpoint of
 * step n (after that step's rows, before its advance). Returns 0, or 1 after a failure
 * reported by one rank (its message is that rank's reason, s->end). */
int sim_write_checkpoint(sim *s, long n);
/* Collective: the agreed stop on signal_number at step n: the checkpoint, the message, the
 * reason. Returns the exit status, 128 + signal_number (1 if the checkpoint failed). */
int sim_stop_cleanly(sim *s, long n, int signal_number);

#endif

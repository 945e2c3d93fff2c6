/* The run's energy budget and diagnostics time series (docs/output.md,
 * "diagnostics.dat"; docs/model.md, "Energy budget").
 *
 * The integrals of the dissipated and the input power are extra states of the integrator
 * (dynamics.h: dyn->work, advanced with the same stages as the robots' states from the
 * powers each derivative pass sums), each rank its own robots and counted edges; the budget
 * itself only looks at output rows. On a row each rank sums E (kinetic + springs +
 * potential) of its robots and edges and keeps its part of the row; the row's instantaneous
 * powers come from the next step's first stage (budget_step), or are computed alone when no
 * step follows. Every BUDGET_BLOCK rows (and at budget_flush / budget_close) the kept rows
 * are reduced over ranks in one go (exchange_sum_many / max_many: two collectives per
 * block, not per row; every rank calls budget_row at the same steps) and rank 0 writes
 * them to DIR/diagnostics.dat. The budget residual
 *     R(t) = E(t) - E(t_start) + integral (dissipation - input) dt
 * is zero for the exact solution, and the integrator's error of the augmented system
 * otherwise (order 4 from the first step with RK4); max |R| over the rows relative to the
 * run's energy scale |E(t_start)| + integral (dissipation + |input|) dt (to the last row)
 * is what the summary reports.
 *
 * The time loop calls: budget_init after the integrator is created; budget_row(b, t) on
 * every output row (after the states at t are shared); budget_step(b) after every
 * integrator advance; budget_flush before a checkpoint; budget_close at the end. */
#ifndef APFSIM_BUDGET_H
#define APFSIM_BUDGET_H

#include "base/diagnostics.h"
#include "integrate/dynamics.h"
#include "model/energy.h"
#include "base/params.h"
#include "parallel/exchange.h"

#include <stdbool.h>
#include <stdio.h>

enum { BUDGET_BLOCK = 512, BUDGET_SUMS = 9, BUDGET_MAXIMA = 3 }; /* sums: E, D, P, 3 works, the centroid's x, y, z */
/* doubles of budget_save's state: the rank's extra states (dyn->work), then 10 reduced figures */
enum { BUDGET_STATE = WORK_TERMS + 10 };

typedef struct budget {
    const apf_comm *comm; /* the run's ranks: the rows are reduced over them */
    energy_model model;
    dynamics *dyn; /* its states, powers and extra states (dyn->work); not owned */
    /* rows kept until the next reduction: time, this rank's sums and maxima per row */
    int kept;
    bool pending; /* the last kept row waits for its powers (the next step's first stage) */
    double kept_t[BUDGET_BLOCK];
    double kept_sums[BUDGET_BLOCK][BUDGET_SUMS];
    double kept_maxima[BUDGET_BLOCK][BUDGET_MAXIMA];
    apf_index n_global; /* robots in the run, for the centroid */
    double target[3]; /* z: 3-D */
    int dimension;    /* 2, or 3: the 3-D rows (states of 6 doubles a robot, |.| in R^3) */
    int first, n_robots;          /* this rank's robots: states [first, first + n_robots) */
    const double *mass;           /* their masses (the dynamics') */
    const apf_params *params;     /* the robots' body radii, when bodies (not owned) */
    bool bodies;                  /* some body_radius > 0: the clearances are the bodies' */
    const formation_part *part;   /* its edges: the part's counted ones (the partition's) */
    bool writer;     /* rank 0: writes DIR/diagnostics.dat */
    int fd;          /* DIR/diagnostics.dat, or -1 */
    char *text;      /* the formatting buffer of a block of rows; owned */
    char path[APF_PATH_MAX + 32];
    bool failed;     /* a write failed: nothing more is written (the rows before stay whole) */
    char error[APF_PATH_MAX + 256]; /* the first failure: "PATH: write failed: strerror" */
    /* reduced at rows */
    long rows;
    double e_start, e_last, dissipated_last, input_last, gross_last, t_last;
    double max_residual, max_residual_t; /* max |R| over the rows, and where */
    double max_violation, max_violation_t; /* max |R| / (|E(t_start)| + integral (D + |P|) to the last row) */
} budget;

/* This rank's robots are the states first .. first + n_robots - 1 of the state array, with
 * masses mass; its edges part's counted ones (each edge counted on exactly one rank); both
 * are read in place and must outlive the budget. dyn: the run's dynamics, whose powers it
 * turns on (dynamics_enable_powers). Rank 0 (writer) opens DIR/diagnostics.dat
 * (resume_rows >= 0, a restart: continues it after that many rows). Returns 0, or -1 with
 * the problem in diag. */
int budget_init(budget *b, const apf_params *params, const potential *pot, dynamics *dyn, int first,
                const double *mass, int n_robots, const formation_part *part, bool writer, long resume_rows,
                diagnostics *diag);
/* The rank's running state, for a checkpoint (no rows may be kept: budget_flush first),
 * and back on a restart on the same number of ranks. */
void budget_save(const budget *b, double state[BUDGET_STATE]);
void budget_restore(budget *b, const double state[BUDGET_STATE]);
/* A restart on another number of ranks, from the n_ranks states of the checkpoint: the
 * extra states summed over them (they are linear in the powers) on the rank that holds
 * them, zero on the others; the reduced figures (the same in every state) on all. The
 * sums then agree with an uninterrupted run's to rounding. */
void budget_restore_merged(budget *b, const double *states, long n_ranks, bool holder);
/* Completes and reduces the kept rows and writes them (collective: every rank). */
void budget_flush(budget *b);
/* An output row at time t from dyn->states (the states at t, shared): E, the metrics and
 * the extra states; collective every BUDGET_BLOCK rows (every rank calls it at the same
 * steps). */
void budget_row(budget *b, double t);
/* After an integrator advance: a row left waiting takes the powers of the advance's first
 * stage (dyn->start_power, at the row's states). No communication. */
void budget_step(budget *b);
/* The summary lines (rank 0). */
void budget_summary(const budget *b, FILE *stream);
/* Reduces and writes the kept rows (collective: every rank), closes the file. Safe to call
 * twice. Returns 0, or -1 if a write failed (budget_error says which and why). */
int budget_close(budget *b);
/* A write of diagnostics.dat failed (rank 0; now or before). */
bool budget_failed(const budget *b);
/* The first failure's text, or "". */
const char *budget_error(const budget *b);

#endif

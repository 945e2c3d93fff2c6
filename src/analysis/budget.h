/* The run's energy budget and diagnostics time series (docs/output.md,
 * "diagnostics.dat"; docs/model.md, "Energy budget").
 *
 * Every sampled step each rank sums the energy terms of its own robots and edges
 * (energy.h) and integrates its net outflow, dissipation - input power, with a
 * fourth-order quadrature on the sampling grid (Simpson, 3/8, then the 3-step
 * Adams-Moulton weights), which is linear, so the ranks' integrals add up. On output rows
 * each rank keeps its part of the row; every BUDGET_BLOCK rows (and at budget_close) the
 * kept rows are reduced over ranks in one go (exchange_sum_many / max_many: two
 * collectives per block, not per row; every rank calls budget_sample with row = true at
 * the same steps, and budget_close) and rank 0 writes them to DIR/diagnostics.dat. The budget residual
 *     R(t) = E(t) - E(t_start) + integral (dissipation - input) dt
 * is zero for the exact solution; its largest relative size |R| / (|E(t_start)| +
 * integral (dissipation + |input|) dt) over the rows from the fourth sample on is what
 * the summary reports. */
#ifndef APFSIM_BUDGET_H
#define APFSIM_BUDGET_H

#include "base/diagnostics.h"
#include "model/energy.h"
#include "base/params.h"
#include "parallel/exchange.h"

#include <stdbool.h>
#include <stdio.h>

/* A running integral of samples f_0, f_1, ... at spacing h, fourth order from the
 * fourth sample on: Simpson (n = 2), Simpson's 3/8 (n = 3), then
 * I_n = I_(n-1) + h/24 (9 f_n + 19 f_(n-1) - 5 f_(n-2) + f_(n-3)). */
typedef struct quadrature {
    double first[4]; /* f_0 .. f_3 */
    double last[4];  /* f_n, f_(n-1), f_(n-2), f_(n-3) */
    long n;          /* index of the last sample; -1 before the first */
    double value;    /* I_n */
} quadrature;

enum { BUDGET_BLOCK = 512, BUDGET_SUMS = 8, BUDGET_MAXIMA = 3 };
/* doubles of budget_save's state: three quadratures of 10, then 9 reduced figures */
enum { BUDGET_STATE = 39 };

typedef struct budget {
    const apf_comm *comm; /* the run's ranks: the rows are reduced over them */
    energy_model model;
    /* rows kept until the next reduction: time, this rank's sums and maxima per row */
    int kept;
    double kept_t[BUDGET_BLOCK];
    bool kept_fourth_order[BUDGET_BLOCK]; /* the quadrature had its fourth sample */
    double kept_sums[BUDGET_BLOCK][BUDGET_SUMS];
    double kept_maxima[BUDGET_BLOCK][BUDGET_MAXIMA];
    int n_global; /* robots in the run, for the centroid */
    double target[2];
    int n_robots;    /* this rank's robots: indices into the state array, and masses */
    int *robots;     /* owned */
    double *mass;    /* owned */
    int n_edges;     /* this rank's edges: index pairs into the state array, rest lengths */
    int (*edges)[2]; /* owned */
    double *rest;    /* owned */
    double h;        /* sampling interval */
    double t_sample; /* time of the last sample */
    bool writer;     /* rank 0: writes DIR/diagnostics.dat */
    int fd;          /* DIR/diagnostics.dat, or -1 */
    char *text;      /* the formatting buffer of a block of rows; owned */
    char path[APF_PATH_MAX + 32];
    bool failed;     /* a write failed: nothing more is written (the rows before stay whole) */
    char error[APF_PATH_MAX + 256]; /* the first failure: "PATH: write failed: strerror" */
    /* local running integrals: dissipation, input power, and dissipation + |input| */
    quadrature dissipated, input, gross;
    /* reduced at rows */
    long rows;
    double e_start, e_last, dissipated_last, input_last, t_last;
    double max_violation, max_violation_t;
} budget;

/* robots: indices into the state array of this rank's robots, mass their masses; edges,
 * rest: this rank's edges (each edge on exactly one rank). h: the sampling interval.
 * Rank 0 (writer) opens DIR/diagnostics.dat (resume_rows >= 0, a restart: continues it
 * after that many rows). Returns 0, or -1 with the problem in diag. */
int budget_init(budget *b, const apf_comm *comm, const apf_params *params, const potential *pot, const int *robots,
                const double *mass, int n_robots, const int (*edges)[2], const double *rest, int n_edges,
                double h, bool writer, long resume_rows, diagnostics *diag);
/* The rank's running state, for a checkpoint (no rows may be kept: budget_flush first),
 * and back on a restart on the same number of ranks. */
void budget_save(const budget *b, double state[BUDGET_STATE]);
void budget_restore(budget *b, const double state[BUDGET_STATE]);
/* A restart on another number of ranks, from the n_ranks states of the checkpoint: the
 * running integrals summed over them (they are linear in the samples) on the rank that
 * holds them, zero on the others; the reduced figures (the same in every state) on all.
 * The sums then agree with an uninterrupted run's to rounding. */
void budget_restore_merged(budget *b, const double *states, long n_ranks, bool holder);
/* Reduces the kept rows and writes them (collective: every rank). */
void budget_flush(budget *b);
/* One sample at time t from the state array (every step; row = true on output rows, on
 * every rank alike: then it reduces over ranks and rank 0 writes the row). */
void budget_sample(budget *b, const double *states, double t, bool row);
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

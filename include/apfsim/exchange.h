/* The only door to MPI: start and stop, the decomposition of robots over ranks, the
 * per-step gather of robot states, agreement between ranks, reductions and the clock.
 * Nothing else in apfsim includes <mpi.h>. */
#ifndef APFSIM_EXCHANGE_H
#define APFSIM_EXCHANGE_H

#include <stdbool.h>
#include <stdint.h>

/* MPI_Init / MPI_Finalize. exchange_start returns 0, or -1 if MPI failed to start. */
int exchange_start(int *argc, char ***argv);
void exchange_stop(void);
int exchange_rank(void);
int exchange_size(void);
/* Abort every rank (for failures that leave no clean way out). */
void exchange_abort(int code);

/* Contiguous blocks: the first n_global mod size ranks hold one robot more. Pure. */
void exchange_block(int n_global, int size, int rank, int *first, int *count);

/* The per-step all-gather of robot states (values_per_robot doubles each). */
typedef struct exchange exchange;

exchange *exchange_create(int n_global, int values_per_robot);
void exchange_destroy(exchange *ex);
int exchange_first(const exchange *ex); /* first robot of this rank */
int exchange_count(const exchange *ex); /* robots of this rank */
/* Gathers every rank's local block into global (all robots, in robot order). */
void exchange_gather(exchange *ex, const double *local, double *global);
long exchange_calls(const exchange *ex); /* gathers so far */

/* True on every rank if ok is true on every rank. */
bool exchange_all_ok(bool ok);
/* The lowest rank where ok is false, or -1 if it is true everywhere (the same answer on
 * every rank: that rank reports, all stop). */
int exchange_first_failure(bool ok);
double exchange_max(double value);
double exchange_min(double value);
double exchange_sum(double value);
/* The smallest (largest) value over ranks, with the n ints of payload that the rank
 * holding it attached (which robot, which step): every rank gets both. */
void exchange_min_with(double *value, long *payload, int n);
void exchange_max_with(double *value, long *payload, int n);

/* An HDF5 file-access property list (hid_t) set for MPI-IO on all ranks, for parallel
 * HDF5 (output_hdf5.c); the caller closes it. -1 on failure. */
int64_t exchange_parallel_file_access(void);

/* Wall clock in seconds. */
double exchange_wtime(void);

#endif

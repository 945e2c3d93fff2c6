/* The only door to MPI: start and stop, the sharing of robot states between ranks (every
 * stage), agreement between ranks, reductions and the clock. Nothing else in apfsim
 * includes <mpi.h> (the ARKode adapter holds the communicator NVECTOR_PARALLEL needs).
 *
 * The sharing follows a partition (partition.h), built once:
 *   replicated: MPI_Allgather(v) of every rank's block: every rank gets every state;
 *   ghosted: an MPI distributed graph communicator (MPI_Dist_graph_create_adjacent) over
 *     the ghost plan's neighbours, and MPI_Neighbor_alltoallv of the ghosts only: the hot
 *     loop packs the robots each neighbour needs, exchanges, and receives straight into
 *     the local array's ghost part (no unpacking). */
#ifndef APFSIM_EXCHANGE_H
#define APFSIM_EXCHANGE_H

#include "swarm/partition.h"

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/* MPI_Init / MPI_Finalize. exchange_start returns 0, or -1 if MPI failed to start. */
int exchange_start(int *argc, char ***argv);
void exchange_stop(void);
int exchange_rank(void);
int exchange_size(void);
/* Abort every rank (for failures that leave no clean way out). */
void exchange_abort(int code);

typedef struct exchange exchange;

/* Built from the partition (kept by pointer: it must outlive the exchange), for
 * values_per_robot doubles per robot. Every rank calls it (the graph communicator is a
 * collective). Returns NULL when out of memory, on that rank. */
exchange *exchange_create(const partition *pt, int values_per_robot);
void exchange_destroy(exchange *ex);

/* Fills local (n_local robots) from owned (n_owned robots): the owned part, then the
 * ghosts (every other robot, if replicated). owned may already be local's owned part
 * (local + offset robots), which saves a copy. One collective call: all ranks. */
void exchange_share(exchange *ex, const double *owned, double *local);

typedef struct exchange_counters {
    long calls;        /* exchange_share calls */
    double seconds;    /* wall time in them */
    long bytes_sent;   /* payload this rank sent: its block to every other rank
                          (replicated), or its robots to each neighbour that needs them */
} exchange_counters;
void exchange_get_counters(const exchange *ex, exchange_counters *counters);

/* True on every rank if ok is true on every rank. */
bool exchange_all_ok(bool ok);
/* The lowest rank where ok is false, or -1 if it is true everywhere (the same answer on
 * every rank: that rank reports, all stop). */
int exchange_first_failure(bool ok);
double exchange_max(double value);
double exchange_min(double value);
double exchange_sum(double value);
long exchange_min_long(long value);
long exchange_sum_long(long value);
/* numerics hook: elementwise over ranks, in place, n values (one collective each) */
void exchange_sum_many(double *values, int n);
void exchange_max_many(double *values, int n);
/* The smallest (largest) value over ranks, with the n ints of payload that the rank
 * holding it attached (which robot, which step): every rank gets both. */
void exchange_min_with(double *value, long *payload, int n);
void exchange_max_with(double *value, long *payload, int n);

/* Rank 0 receives every rank's n values, in rank order, into all (size x n values;
 * ignored elsewhere, may be NULL there). One collective: every rank calls it. */
void exchange_gather_doubles(const double *mine, int n, double *all);
void exchange_gather_longs(const long *mine, int n, long *all);
/* The same with a count of its own on each rank: all holds the sum of the counts (the
 * checkpoint's states). */
void exchange_gather_varying(const double *mine, int count, double *all);
/* Every rank gets from_rank's text (size bytes, the same size on every rank; the result
 * is NUL-terminated). One collective (MPI_Bcast). */
void exchange_share_text(int from_rank, char *text, size_t size);

/* An HDF5 file-access property list (hid_t) set for MPI-IO on all ranks, for parallel
 * HDF5 (output_hdf5.c); the caller closes it. -1 on failure. */
int64_t exchange_parallel_file_access(void);

/* Wall clock in seconds. */
double exchange_wtime(void);

/* The stop agreement of the time loop: the largest signal number and whether any rank
 * failed to write, on every rank (one collective). */
void exchange_agree_stop(int *signal_number, bool *failed);

#endif

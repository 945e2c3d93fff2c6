/* The only door to MPI: start and stop, the sharing of robot states between ranks (every
 * stage), agreement between ranks, reductions and the clock. Nothing else in apfsim
 * includes MPI's header.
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

typedef struct apf_comm apf_comm;
/* The whole job: for the program's start only. Not to be freed. */
apf_comm *exchange_world(void);
/* Collective on parent: the ranks of the same color form a communicator, ordered by key.
 * color < 0: this rank joins none (NULL). NULL on failure too. */
apf_comm *exchange_split(const apf_comm *parent, int color, int key);
/* Frees a communicator of exchange_split (collective on it); the world is left alone. */
void exchange_comm_free(apf_comm *c);
/* A run's own duplicate of a caller's communicator (the library API, src/api: mpi_comm
 * points to an MPI_Comm, as this header names no MPI type), freed with exchange_comm_free.
 * Collective on it. NULL when MPI is not initialized (or already finalized) or the
 * duplication failed. */
apf_comm *exchange_adopt(const void *mpi_comm);
int exchange_rank(const apf_comm *c);
int exchange_size(const apf_comm *c);
/* Abort every rank of c (for failures that leave no clean way out). */
void exchange_abort(const apf_comm *c, int code);

typedef struct exchange exchange;

/* Built from the partition (kept by pointer: it must outlive the exchange), for
 * values_per_robot doubles per robot. Every rank calls it (the graph communicator is a
 * collective). Returns NULL when out of memory, on that rank. */
exchange *exchange_create(const apf_comm *comm, const partition *pt, int values_per_robot);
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
/* The communicator the exchange was created on. */
const apf_comm *exchange_comm(const exchange *ex);

/* True on every rank if ok is true on every rank. */
bool exchange_all_ok(const apf_comm *c, bool ok);
/* The lowest rank where ok is false, or -1 if it is true everywhere (the same answer on
 * every rank: that rank reports, all stop). */
int exchange_first_failure(const apf_comm *c, bool ok);
double exchange_max(const apf_comm *c, double value);
double exchange_min(const apf_comm *c, double value);
double exchange_sum(const apf_comm *c, double value);
long exchange_min_long(const apf_comm *c, long value);
/* The sum of a global count or offset over the ranks (robots, edges, bytes, lines: 64 bits,
 * params.h's apf_index). */
apf_index exchange_sum_index(const apf_comm *c, apf_index value);
/* numerics hook: elementwise over ranks, in place, n values (one collective each) */
void exchange_sum_many(const apf_comm *c, double *values, int n);
void exchange_max_many(const apf_comm *c, double *values, int n);
/* Each of the n values summed over the ranks in MPI's order (one MPI_Allreduce, which may
 * choose its order by n: exchange_sum_many's order is the ranks'), in place: the ARKode
 * vector's fused dot products, as SUNDIALS' parallel vector sums them. */
void exchange_sum_each(const apf_comm *c, double *values, int n);
/* The smallest (largest) value over ranks, with the n integers of payload that the rank
 * holding it attached (which robot or edge, which step): every rank gets both. */
void exchange_min_with(const apf_comm *c, double *value, int64_t *payload, int n);
void exchange_max_with(const apf_comm *c, double *value, int64_t *payload, int n);

/* Rank 0 receives every rank's n values, in rank order, into all (size x n values;
 * ignored elsewhere, may be NULL there). One collective: every rank calls it. */
void exchange_gather_doubles(const apf_comm *c, const double *mine, int n, double *all);
void exchange_gather_longs(const apf_comm *c, const long *mine, int n, long *all);
/* The same with a count of its own on each rank: all holds the sum of the counts (the
 * checkpoint's states). */
void exchange_gather_varying(const apf_comm *c, const double *mine, int count, double *all);
/* Rank 0 receives every rank's length bytes of text, in rank order, after its own, which
 * are at the start of text (text holds the sum of the lengths there). Returns the sum on
 * rank 0, 0 elsewhere. One collective (MPI_Gather, MPI_Gatherv). */
size_t exchange_gather_text(const apf_comm *c, char *text, size_t length);
/* Every rank gets from_rank's text (size bytes, the same size on every rank; the result
 * is NUL-terminated). One collective (MPI_Bcast). */
void exchange_share_text(const apf_comm *c, int from_rank, char *text, size_t size);

/* An HDF5 file-access property list (hid_t) set for MPI-IO on all ranks, for parallel
 * HDF5 (output_hdf5.c); the caller closes it. -1 on failure. */
int64_t exchange_parallel_file_access(const apf_comm *c);

/* ---- collective files: MPI-IO for the files every rank writes its share of (the
 * checkpoint, robots.dat, edges.dat), and the reductions and the redistribution they need.
 * Each function is one collective on c (every rank calls it, with its own pieces); each
 * returns 0, or -1 on the rank where MPI failed with "PATH: what failed: MPI's words" in
 * error (the caller agrees). ---- */
typedef struct apf_file apf_file;
/* Opens path on every rank of c: for writing (created, cut to 0 bytes) or reading. NULL on
 * failure (every rank fails together: MPI_File_open is collective). */
apf_file *exchange_file_open(const apf_comm *c, const char *path, bool writing, char *error, size_t size);
/* n pieces of this rank: piece k is lengths[k] bytes at file offset offsets[k] (increasing,
 * not overlapping), taken from (put into) data one after the other. n may be 0. */
int exchange_file_write_at_all(const apf_comm *c, apf_file *f, int n, const long *offsets, const long *lengths,
                               const void *data, char *error, size_t size);
int exchange_file_read_at_all(const apf_comm *c, apf_file *f, int n, const long *offsets, const long *lengths,
                              void *data, char *error, size_t size);
/* Every rank's writes reach the disk (MPI_File_sync: fsync). */
int exchange_file_sync(const apf_comm *c, apf_file *f, char *error, size_t size);
/* Closes and frees f (NULL: nothing). */
int exchange_file_close(const apf_comm *c, apf_file *f, char *error, size_t size);
/* The sum over ranks mod 2^64 (checksums: the same whatever the rank count). */
uint64_t exchange_sum_u64(const apf_comm *c, uint64_t value);
/* The sum of value over the ranks below this one (0 on rank 0). */
apf_index exchange_exscan_index(const apf_comm *c, apf_index value);
/* Rank r sends send_counts[r'] bytes to each rank r' (from send, one rank's bytes after the
 * other's); *received (to free) gets every rank's bytes for this one, in rank order,
 * *received_bytes of them. -1 when out of memory (on every rank: agreed). */
int exchange_redistribute(const apf_comm *c, const void *send, const long *send_counts, char **received,
                          long *received_bytes);

/* Wall clock in seconds. */
double exchange_wtime(void);

/* The stop agreement of the time loop: the largest signal number and whether any rank
 * failed to write, on every rank (one collective). */
void exchange_agree_stop(const apf_comm *c, int *signal_number, bool *failed);

/* ---- ensemble: the messages of a sweep (sweep_run.c) ---- */
/* Whether a message of tag waits from any rank of c (its sender in *source); returns at once. */
bool exchange_ensemble_probe(const apf_comm *c, int tag, int *source);
/* size bytes to (from) one rank of c; blocking. */
void exchange_ensemble_send(const apf_comm *c, int to, int tag, const void *bytes, size_t size);
void exchange_ensemble_recv(const apf_comm *c, int from, int tag, void *bytes, size_t size);
/* The next message of tag from any rank (its sender in *source). */
void exchange_ensemble_recv_any(const apf_comm *c, int tag, void *bytes, size_t size, int *source);
/* Rank 0 of c's size bytes to every rank of c (collective on c). */
void exchange_ensemble_bcast(const apf_comm *c, void *bytes, size_t size);

#endif

/* ---- the distributed setup (spread.c): records moved between ranks ---- */

/* Every rank sends send_counts[r] records of record_size bytes (in rank order in send) to
 * rank r and receives into *recv (allocated here, to free; counts per source rank in
 * recv_counts, size entries), in source-rank order. Returns the number of records
 * received, or -1 on every rank if any rank ran out of memory (nothing to free then).
 * One collective. */
long exchange_records(const apf_comm *c, const void *send, const long *send_counts, size_t record_size,
                      void **recv, long *recv_counts);
/* Every rank gets every rank's n doubles, in rank order, into all (size x n). */
void exchange_allgather_doubles(const apf_comm *c, const double *mine, int n, double *all);
/* A sum carried from rank to rank in rank order (the same additions, in the same order, as
 * one rank summing everything): receive the running n values from the rank below (rank 0:
 * left as they are), add this rank's, pass them on; then every rank gets the last rank's. */
void exchange_carry_receive(const apf_comm *c, double *values, int n);
void exchange_carry_pass(const apf_comm *c, double *values, int n);

/* The MPI module (see exchange.h): every MPI call of apfsim is in this file. */
#include "parallel/exchange.h"

#include <hdf5.h>
#include <mpi.h>
#include <stdlib.h>
#include <string.h>

struct exchange {
    const partition *pt;
    int values; /* doubles per robot */
    exchange_counters counters;
    /* replicated */
    bool equal_blocks;    /* every rank holds the same number: MPI_Allgather */
    int *counts, *displs; /* per rank, in doubles, for MPI_Allgatherv */
    long block_bytes;     /* this rank's block, sent to size - 1 ranks */
    /* ghosted */
    MPI_Comm graph;       /* the ghost plan's neighbours (MPI_COMM_NULL on 1 rank) */
    int *send_counts, *send_displs, *recv_counts, *recv_displs; /* per neighbour, doubles */
    double *send_buffer;  /* the packed robots */
    long send_bytes;      /* per exchange */
    long n_send;          /* robots packed per exchange */
};

int exchange_start(int *argc, char ***argv) { return MPI_Init(argc, argv) == MPI_SUCCESS ? 0 : -1; }

void exchange_stop(void) { MPI_Finalize(); }

int exchange_rank(void)
{
    int rank = 0;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    return rank;
}

int exchange_size(void)
{
    int size = 1;
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    return size;
}

void exchange_abort(int code) { MPI_Abort(MPI_COMM_WORLD, code); }

static void *alloc(size_t count, size_t size) { return calloc(count > 0 ? count : 1, size); }

exchange *exchange_create(const partition *pt, int values_per_robot)
{
    exchange *ex = calloc(1, sizeof *ex);
    if (!ex) return NULL;
    ex->pt = pt;
    ex->values = values_per_robot;
    ex->graph = MPI_COMM_NULL;
    int size = pt->size;
    bool ok = true;
    if (pt->replicated) {
        ex->counts = alloc((size_t)size, sizeof *ex->counts);
        ex->displs = alloc((size_t)size, sizeof *ex->displs);
        ok = ex->counts && ex->displs;
        for (int r = 0; ok && r < size; ++r) {
            int first, count;
            partition_block(pt->n_global, size, r, &first, &count);
            ex->counts[r] = count * values_per_robot;
            ex->displs[r] = first * values_per_robot;
        }
        ex->equal_blocks = pt->n_global % size == 0;
        ex->block_bytes = (long)pt->n_owned * values_per_robot * (long)sizeof(double) * (size - 1);
    } else {
        int k = pt->n_neighbors;
        ex->send_counts = alloc((size_t)k, sizeof(int));
        ex->send_displs = alloc((size_t)k, sizeof(int));
        ex->recv_counts = alloc((size_t)k, sizeof(int));
        ex->recv_displs = alloc((size_t)k, sizeof(int));
        long n_send = 0, n_recv = 0;
        for (int b = 0; b < k; ++b) {
            n_send += pt->send_count[b];
            n_recv += pt->recv_count[b];
        }
        ex->send_buffer = alloc((size_t)n_send * (size_t)values_per_robot, sizeof(double));
        ok = ex->send_counts && ex->send_displs && ex->recv_counts && ex->recv_displs && ex->send_buffer;
        long sent = 0, received = 0;
        for (int b = 0; ok && b < k; ++b) {
            ex->send_counts[b] = pt->send_count[b] * values_per_robot;
            ex->send_displs[b] = (int)sent;
            ex->recv_counts[b] = pt->recv_count[b] * values_per_robot;
            ex->recv_displs[b] = (int)received;
            sent += ex->send_counts[b];
            received += ex->recv_counts[b];
        }
        ex->send_bytes = sent * (long)sizeof(double);
        ex->n_send = n_send;
        (void)n_recv;
    }
    /* the graph communicator is collective: every rank takes part even if it failed */
    if (!pt->replicated && size > 1) {
        int k = ok ? pt->n_neighbors : 0;
        /* unit weights rather than MPI_UNWEIGHTED, a sentinel pointer compilers flag */
        int *weights = alloc((size_t)k, sizeof *weights), none = 0;
        for (int b = 0; weights && b < k; ++b)
            weights[b] = 1;
        if (!weights) k = 0, ok = false;
        const int *ranks = k > 0 ? pt->neighbors : &none;
        int rc = MPI_Dist_graph_create_adjacent(MPI_COMM_WORLD, k, ranks, weights ? weights : &none, k, ranks,
                                                weights ? weights : &none, MPI_INFO_NULL, 0, &ex->graph);
        free(weights);
        if (rc != MPI_SUCCESS) ok = false;
    }
    if (!ok) {
        exchange_destroy(ex);
        return NULL;
    }
    return ex;
}

void exchange_destroy(exchange *ex)
{
    if (!ex) return;
    if (ex->graph != MPI_COMM_NULL) MPI_Comm_free(&ex->graph);
    free(ex->counts);
    free(ex->displs);
    free(ex->send_counts);
    free(ex->send_displs);
    free(ex->recv_counts);
    free(ex->recv_displs);
    free(ex->send_buffer);
    free(ex);
}

void exchange_share(exchange *ex, const double *owned, double *local)
{
    double started = MPI_Wtime();
    const partition *pt = ex->pt;
    const int v = ex->values;
    double *mine = local + (size_t)pt->offset * (size_t)v;
    int n = pt->n_owned * v;
    if (pt->replicated) {
        const void *send = owned == mine ? MPI_IN_PLACE : (const void *)owned;
        if (ex->equal_blocks)
            MPI_Allgather(send, n, MPI_DOUBLE, local, n, MPI_DOUBLE, MPI_COMM_WORLD);
        else
            MPI_Allgatherv(send, n, MPI_DOUBLE, local, ex->counts, ex->displs, MPI_DOUBLE, MPI_COMM_WORLD);
        ex->counters.bytes_sent += ex->block_bytes;
    } else {
        if (owned != mine) memcpy(mine, owned, (size_t)n * sizeof *mine);
        if (ex->graph != MPI_COMM_NULL) {
            const int *send_local = pt->send_local;
            double *buffer = ex->send_buffer;
            const long n_send = ex->n_send;
            for (long k = 0; k < n_send; ++k)
                memcpy(buffer + k * v, mine + (size_t)send_local[k] * (size_t)v, (size_t)v * sizeof *buffer);
            MPI_Neighbor_alltoallv(buffer, ex->send_counts, ex->send_displs, MPI_DOUBLE,
                                   local + (size_t)pt->n_owned * (size_t)v, ex->recv_counts, ex->recv_displs,
                                   MPI_DOUBLE, ex->graph);
            ex->counters.bytes_sent += ex->send_bytes;
        }
    }
    ex->counters.calls++;
    ex->counters.seconds += MPI_Wtime() - started;
}

void exchange_get_counters(const exchange *ex, exchange_counters *counters) { *counters = ex->counters; }

bool exchange_all_ok(bool ok)
{
    int mine = ok ? 1 : 0, all = 0;
    MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_LAND, MPI_COMM_WORLD);
    return all != 0;
}

int exchange_first_failure(bool ok)
{
    int size = exchange_size();
    int mine = ok ? size : exchange_rank(), lowest = size;
    MPI_Allreduce(&mine, &lowest, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
    return lowest < size ? lowest : -1;
}

static double reduce(double value, MPI_Op op)
{
    double result = value;
    MPI_Allreduce(&value, &result, 1, MPI_DOUBLE, op, MPI_COMM_WORLD);
    return result;
}

double exchange_max(double value) { return reduce(value, MPI_MAX); }
double exchange_min(double value) { return reduce(value, MPI_MIN); }
double exchange_sum(double value) { return reduce(value, MPI_SUM); }

static long reduce_long(long value, MPI_Op op)
{
    long result = value;
    MPI_Allreduce(&value, &result, 1, MPI_LONG, op, MPI_COMM_WORLD);
    return result;
}

long exchange_min_long(long value) { return reduce_long(value, MPI_MIN); }
long exchange_sum_long(long value) { return reduce_long(value, MPI_SUM); }

/* numerics hook: one collective for a block of rows' sums and one for their maxima
 * (budget.c). The sums are added on rank 0 in rank order: MPI_Allreduce may pick its
 * summation order by message size, and a block cut short by a checkpoint would then round
 * differently from the same rows in a longer block. */
void exchange_sum_many(double *values, int n)
{
    int size = exchange_size(), rank = exchange_rank();
    if (size == 1) return;
    double *all = rank == 0 ? malloc((size_t)size * (size_t)n * sizeof *all) : NULL;
    if (rank == 0 && !all) exchange_abort(1); /* a few pages */
    MPI_Gather(values, n, MPI_DOUBLE, all, n, MPI_DOUBLE, 0, MPI_COMM_WORLD);
    if (rank == 0)
        for (int i = 0; i < n; ++i) {
            double sum = all[i];
            for (int r = 1; r < size; ++r)
                sum += all[(size_t)r * (size_t)n + (size_t)i];
            values[i] = sum;
        }
    free(all);
    MPI_Bcast(values, n, MPI_DOUBLE, 0, MPI_COMM_WORLD);
}
void exchange_max_many(double *values, int n)
{
    MPI_Allreduce(MPI_IN_PLACE, values, n, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
}

static void reduce_with(double *value, long *payload, int n, MPI_Op op)
{
    struct {
        double value;
        int rank;
    } mine = {*value, exchange_rank()}, best;
    MPI_Allreduce(&mine, &best, 1, MPI_DOUBLE_INT, op, MPI_COMM_WORLD);
    MPI_Bcast(payload, n, MPI_LONG, best.rank, MPI_COMM_WORLD);
    *value = best.value;
}

void exchange_min_with(double *value, long *payload, int n) { reduce_with(value, payload, n, MPI_MINLOC); }
void exchange_max_with(double *value, long *payload, int n) { reduce_with(value, payload, n, MPI_MAXLOC); }

/* the summary's per-rank figures and the reason a run stopped (sim.c, summary.c) */
void exchange_gather_doubles(const double *mine, int n, double *all)
{
    MPI_Gather(mine, n, MPI_DOUBLE, all, n, MPI_DOUBLE, 0, MPI_COMM_WORLD);
}

void exchange_gather_longs(const long *mine, int n, long *all)
{
    MPI_Gather(mine, n, MPI_LONG, all, n, MPI_LONG, 0, MPI_COMM_WORLD);
}

void exchange_gather_varying(const double *mine, int count, double *all)
{
    int size = exchange_size(), rank = exchange_rank();
    int *counts = NULL, *displs = NULL;
    if (rank == 0) {
        counts = calloc((size_t)size, sizeof *counts);
        displs = calloc((size_t)size, sizeof *displs);
        if (!counts || !displs) exchange_abort(1); /* a few ints per rank */
    }
    MPI_Gather(&count, 1, MPI_INT, counts, 1, MPI_INT, 0, MPI_COMM_WORLD);
    if (rank == 0)
        for (int r = 1; r < size; ++r)
            displs[r] = displs[r - 1] + counts[r - 1];
    MPI_Gatherv(mine, count, MPI_DOUBLE, all, counts, displs, MPI_DOUBLE, 0, MPI_COMM_WORLD);
    free(counts);
    free(displs);
}

void exchange_share_text(int from_rank, char *text, size_t size)
{
    if (size == 0) return;
    /* sent whole (size bytes): the receivers' lengths need no agreement first */
    MPI_Bcast(text, (int)size, MPI_CHAR, from_rank, MPI_COMM_WORLD);
    text[size - 1] = '\0';
}

double exchange_wtime(void) { return MPI_Wtime(); }

int64_t exchange_parallel_file_access(void)
{
    hid_t access = H5Pcreate(H5P_FILE_ACCESS);
    if (access < 0) return -1;
    if (H5Pset_fapl_mpio(access, MPI_COMM_WORLD, MPI_INFO_NULL) < 0) {
        H5Pclose(access);
        return -1;
    }
    return access;
}

void exchange_agree_stop(int *signal_number, bool *failed)
{
    int mine[2] = {*signal_number, *failed ? 1 : 0}, all[2];
    MPI_Allreduce(mine, all, 2, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    *signal_number = all[0];
    *failed = all[1] != 0;
}

/* The MPI module (see exchange.h): every MPI call of apfsim is in this file. */
#include "apfsim/exchange.h"

#include <hdf5.h>
#include <mpi.h>
#include <stdlib.h>

struct exchange {
    int n_global;
    int values_per_robot;
    int first, count;     /* this rank's robots */
    bool equal_blocks;    /* every rank holds the same number: MPI_Allgather */
    int *counts, *displs; /* per rank, in doubles, for MPI_Allgatherv */
    long calls;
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

void exchange_block(int n_global, int size, int rank, int *first, int *count)
{
    int base = n_global / size, extra = n_global % size;
    *count = base + (rank < extra ? 1 : 0);
    *first = rank * base + (rank < extra ? rank : extra);
}

exchange *exchange_create(int n_global, int values_per_robot)
{
    int size = exchange_size(), rank = exchange_rank();
    exchange *ex = calloc(1, sizeof *ex);
    if (!ex) return NULL;
    ex->counts = calloc((size_t)size, sizeof *ex->counts);
    ex->displs = calloc((size_t)size, sizeof *ex->displs);
    if (!ex->counts || !ex->displs) {
        exchange_destroy(ex);
        return NULL;
    }
    ex->n_global = n_global;
    ex->values_per_robot = values_per_robot;
    for (int r = 0; r < size; ++r) {
        int first, count;
        exchange_block(n_global, size, r, &first, &count);
        ex->counts[r] = count * values_per_robot;
        ex->displs[r] = first * values_per_robot;
    }
    exchange_block(n_global, size, rank, &ex->first, &ex->count);
    ex->equal_blocks = n_global % size == 0;
    return ex;
}

void exchange_destroy(exchange *ex)
{
    if (!ex) return;
    free(ex->counts);
    free(ex->displs);
    free(ex);
}

int exchange_first(const exchange *ex) { return ex->first; }
int exchange_count(const exchange *ex) { return ex->count; }
long exchange_calls(const exchange *ex) { return ex->calls; }

void exchange_gather(exchange *ex, const double *local, double *global)
{
    int n = ex->count * ex->values_per_robot;
    if (ex->equal_blocks)
        MPI_Allgather(local, n, MPI_DOUBLE, global, n, MPI_DOUBLE, MPI_COMM_WORLD);
    else
        MPI_Allgatherv(local, n, MPI_DOUBLE, global, ex->counts, ex->displs, MPI_DOUBLE, MPI_COMM_WORLD);
    ex->calls++;
}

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

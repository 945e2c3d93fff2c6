/* The MPI module (see exchange.h): every MPI call of apfsim is in this file. */
#include "parallel/exchange.h"
#include "base/util.h"

#include <hdf5.h>
#include <limits.h>
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* A group of ranks a run lives on: the whole job, or a part of it (ensembles). */
struct apf_comm {
    MPI_Comm comm;
    int rank, size;
    bool owned; /* made by exchange_split: freed with it */
};

struct exchange {
    const apf_comm *comm;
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

/* Under LeakSanitizer (the asan builds) the leaks looked for are apfsim's, not Open MPI's:
 * what MPI_Init allocates is not tracked, and the leak check runs in exchange_stop, when
 * apfsim has freed everything and what MPI holds is still reachable and its components
 * loaded (so the few leaks of MPI's own are named by module, tests/lsan.supp). No
 * suppression then needs a complete stack: the fast unwinder does, and a sanitized run
 * costs a tenth of what the slow one took (measured: 2000 steps of case 2 on 3 ranks,
 * 1.3 CPU s against 6 CPU s for 200). */
#if defined(__SANITIZE_ADDRESS__)
#define APF_LEAK_CHECKED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define APF_LEAK_CHECKED 1
#endif
#endif
#ifdef APF_LEAK_CHECKED
#include <sanitizer/lsan_interface.h>
#endif

int exchange_start(int *argc, char ***argv)
{
#ifdef APF_LEAK_CHECKED
    __lsan_disable();
#endif
    int status = MPI_Init(argc, argv) == MPI_SUCCESS ? 0 : -1;
#ifdef APF_LEAK_CHECKED
    __lsan_enable();
#endif
    return status;
}

void exchange_stop(void)
{
#ifdef APF_LEAK_CHECKED
    __lsan_do_leak_check(); /* exits with ASAN_OPTIONS' exitcode on a leak; none at exit */
#endif
    MPI_Finalize();
}

static apf_comm world = {.comm = MPI_COMM_NULL};

static void comm_fill(apf_comm *c, MPI_Comm comm, bool owned)
{
    c->comm = comm;
    c->owned = owned;
    MPI_Comm_rank(comm, &c->rank);
    MPI_Comm_size(comm, &c->size);
}

/* The program's start is the one place that names MPI_COMM_WORLD. */
apf_comm *exchange_world(void)
{
    if (world.comm == MPI_COMM_NULL) comm_fill(&world, MPI_COMM_WORLD, false);
    return &world;
}

apf_comm *exchange_split(const apf_comm *parent, int color, int key)
{
    MPI_Comm comm = MPI_COMM_NULL;
    apf_comm *c = calloc(1, sizeof *c);
    int rc = MPI_Comm_split(parent->comm, color < 0 ? MPI_UNDEFINED : color, key, &comm);
    if (!c || rc != MPI_SUCCESS || comm == MPI_COMM_NULL) {
        if (comm != MPI_COMM_NULL) MPI_Comm_free(&comm);
        free(c);
        return NULL;
    }
    comm_fill(c, comm, true);
    return c;
}

apf_comm *exchange_adopt(const void *mpi_comm)
{
    int initialized = 0, finalized = 0;
    MPI_Initialized(&initialized);
    MPI_Finalized(&finalized);
    if (!initialized || finalized || !mpi_comm) return NULL;
    MPI_Comm comm = MPI_COMM_NULL;
    apf_comm *c = calloc(1, sizeof *c);
    if (!c || MPI_Comm_dup(*(const MPI_Comm *)mpi_comm, &comm) != MPI_SUCCESS) {
        free(c);
        return NULL;
    }
    comm_fill(c, comm, true);
    return c;
}

void exchange_comm_free(apf_comm *c)
{
    if (!c || !c->owned) return;
    MPI_Comm_free(&c->comm);
    free(c);
}

int exchange_rank(const apf_comm *c) { return c->rank; }
int exchange_size(const apf_comm *c) { return c->size; }


void exchange_abort(const apf_comm *c, int code) { MPI_Abort(c->comm, code); }


exchange *exchange_create(const apf_comm *comm, const partition *pt, int values_per_robot)
{
    exchange *ex = calloc(1, sizeof *ex);
    if (!ex) return NULL;
    ex->comm = comm;
    ex->pt = pt;
    ex->values = values_per_robot;
    ex->graph = MPI_COMM_NULL;
    int size = pt->size;
    bool ok = true;
    if (pt->replicated) {
        ex->counts = apf_calloc((size_t)size, sizeof *ex->counts);
        ex->displs = apf_calloc((size_t)size, sizeof *ex->displs);
        ok = ex->counts && ex->displs;
        for (int r = 0; ok && r < size; ++r) {
            apf_index first, count; /* a whole swarm's: int */
            partition_block(pt->n_global, size, r, &first, &count);
            ex->counts[r] = (int)(count * values_per_robot);
            ex->displs[r] = (int)(first * values_per_robot);
        }
        ex->equal_blocks = pt->n_global % size == 0;
        ex->block_bytes = (long)pt->n_owned * values_per_robot * (long)sizeof(double) * (size - 1);
    } else {
        int k = pt->n_neighbors;
        ex->send_counts = apf_calloc((size_t)k, sizeof(int));
        ex->send_displs = apf_calloc((size_t)k, sizeof(int));
        ex->recv_counts = apf_calloc((size_t)k, sizeof(int));
        ex->recv_displs = apf_calloc((size_t)k, sizeof(int));
        long n_send = 0, n_recv = 0;
        for (int b = 0; b < k; ++b) {
            n_send += pt->send_count[b];
            n_recv += pt->recv_count[b];
        }
        ex->send_buffer = apf_calloc((size_t)n_send * (size_t)values_per_robot, sizeof(double));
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
        int *weights = apf_calloc((size_t)k, sizeof *weights), none = 0;
        for (int b = 0; weights && b < k; ++b)
            weights[b] = 1;
        if (!weights) k = 0, ok = false;
        const int *ranks = k > 0 ? pt->neighbors : &none;
        int rc = MPI_Dist_graph_create_adjacent(comm->comm, k, ranks, weights ? weights : &none, k, ranks,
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
            MPI_Allgather(send, n, MPI_DOUBLE, local, n, MPI_DOUBLE, ex->comm->comm);
        else
            MPI_Allgatherv(send, n, MPI_DOUBLE, local, ex->counts, ex->displs, MPI_DOUBLE, ex->comm->comm);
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

const apf_comm *exchange_comm(const exchange *ex) { return ex->comm; }

/* Every scalar reduction of the run: value on every rank, combined by op. */
static void reduce(const apf_comm *c, void *value, int count, MPI_Datatype type, MPI_Op op)
{
    MPI_Allreduce(MPI_IN_PLACE, value, count, type, op, c->comm);
}

bool exchange_all_ok(const apf_comm *c, bool ok)
{
    int all = ok ? 1 : 0;
    reduce(c, &all, 1, MPI_INT, MPI_LAND);
    return all != 0;
}

int exchange_first_failure(const apf_comm *c, bool ok)
{
    int lowest = ok ? c->size : c->rank;
    reduce(c, &lowest, 1, MPI_INT, MPI_MIN);
    return lowest < c->size ? lowest : -1;
}

double exchange_max(const apf_comm *c, double value) { return reduce(c, &value, 1, MPI_DOUBLE, MPI_MAX), value; }
double exchange_min(const apf_comm *c, double value) { return reduce(c, &value, 1, MPI_DOUBLE, MPI_MIN), value; }
double exchange_sum(const apf_comm *c, double value) { return reduce(c, &value, 1, MPI_DOUBLE, MPI_SUM), value; }
long exchange_min_long(const apf_comm *c, long value) { return reduce(c, &value, 1, MPI_LONG, MPI_MIN), value; }
apf_index exchange_sum_index(const apf_comm *c, apf_index value)
{
    return reduce(c, &value, 1, MPI_INT64_T, MPI_SUM), value;
}

/* numerics hook: one collective for a block of rows' sums and one for their maxima
 * (budget.c). The sums are added on rank 0 in rank order: MPI_Allreduce may pick its
 * summation order by message size, and a block cut short by a checkpoint would then round
 * differently from the same rows in a longer block. */
void exchange_sum_many(const apf_comm *c, double *values, int n)
{
    int size = c->size, rank = c->rank;
    if (size == 1) return;
    double *all = rank == 0 ? malloc((size_t)size * (size_t)n * sizeof *all) : NULL;
    if (rank == 0 && !all) exchange_abort(c, 1); /* a few pages */
    MPI_Gather(values, n, MPI_DOUBLE, all, n, MPI_DOUBLE, 0, c->comm);
    if (rank == 0)
        for (int i = 0; i < n; ++i) {
            double sum = all[i];
            for (int r = 1; r < size; ++r)
                sum += all[(size_t)r * (size_t)n + (size_t)i];
            values[i] = sum;
        }
    free(all);
    MPI_Bcast(values, n, MPI_DOUBLE, 0, c->comm);
}
void exchange_max_many(const apf_comm *c, double *values, int n) { reduce(c, values, n, MPI_DOUBLE, MPI_MAX); }
/* the ARKode vector's fused dot products: MPI's summation order, as SUNDIALS' parallel
 * vector sums them (one MPI_Allreduce) */
void exchange_sum_each(const apf_comm *c, double *values, int n) { reduce(c, values, n, MPI_DOUBLE, MPI_SUM); }

static void reduce_with(const apf_comm *c, double *value, int64_t *payload, int n, MPI_Op op)
{
    struct {
        double value;
        int rank;
    } best = {*value, c->rank};
    reduce(c, &best, 1, MPI_DOUBLE_INT, op);
    MPI_Bcast(payload, n, MPI_INT64_T, best.rank, c->comm);
    *value = best.value;
}

void exchange_min_with(const apf_comm *c, double *value, int64_t *payload, int n)
{
    reduce_with(c, value, payload, n, MPI_MINLOC);
}
void exchange_max_with(const apf_comm *c, double *value, int64_t *payload, int n)
{
    reduce_with(c, value, payload, n, MPI_MAXLOC);
}

/* the summary's per-rank figures and the reason a run stopped (run/duty_summary.c) */
void exchange_gather_doubles(const apf_comm *c, const double *mine, int n, double *all)
{
    MPI_Gather(mine, n, MPI_DOUBLE, all, n, MPI_DOUBLE, 0, c->comm);
}

void exchange_gather_longs(const apf_comm *c, const long *mine, int n, long *all)
{
    MPI_Gather(mine, n, MPI_LONG, all, n, MPI_LONG, 0, c->comm);
}

/* A gather's layout on rank 0: every rank's count and where it goes (NULL elsewhere; the
 * caller frees both). One collective (MPI_Gather). */
static void gather_layout(const apf_comm *c, int count, int **counts, int **displs)
{
    *counts = *displs = NULL;
    if (c->rank == 0) {
        *counts = calloc((size_t)c->size, sizeof **counts);
        *displs = calloc((size_t)c->size, sizeof **displs);
        if (!*counts || !*displs) exchange_abort(c, 1); /* a few ints per rank */
    }
    MPI_Gather(&count, 1, MPI_INT, *counts, 1, MPI_INT, 0, c->comm);
    if (c->rank == 0)
        for (int r = 1; r < c->size; ++r)
            (*displs)[r] = (*displs)[r - 1] + (*counts)[r - 1];
}

void exchange_gather_varying(const apf_comm *c, const double *mine, int count, double *all)
{
    int *counts, *displs;
    gather_layout(c, count, &counts, &displs);
    MPI_Gatherv(mine, count, MPI_DOUBLE, all, counts, displs, MPI_DOUBLE, 0, c->comm);
    free(counts);
    free(displs);
}

size_t exchange_gather_text(const apf_comm *c, char *text, size_t length)
{
    if (c->size == 1) return length;
    int *counts, *displs;
    gather_layout(c, (int)length, &counts, &displs);
    size_t total = 0;
    if (c->rank == 0) {
        total = (size_t)displs[c->size - 1] + (size_t)counts[c->size - 1];
        MPI_Gatherv(MPI_IN_PLACE, 0, MPI_CHAR, text, counts, displs, MPI_CHAR, 0, c->comm);
    } else {
        MPI_Gatherv(text, (int)length, MPI_CHAR, NULL, NULL, NULL, MPI_CHAR, 0, c->comm);
    }
    free(counts);
    free(displs);
    return total;
}

void exchange_share_text(const apf_comm *c, int from_rank, char *text, size_t size)
{
    if (size == 0) return;
    /* sent whole (size bytes): the receivers' lengths need no agreement first */
    MPI_Bcast(text, (int)size, MPI_CHAR, from_rank, c->comm);
    text[size - 1] = '\0';
}

/* ------------------------------------------------------------------------------------ */
/* collective files: MPI-IO (the checkpoint, robots.dat, edges.dat), each rank its own    */
/* pieces of one file through a file view, and the reductions and the redistribution     */
/* their writers need                                                                     */
/* ------------------------------------------------------------------------------------ */

struct apf_file {
    MPI_File handle;
    char path[4096];
};

/* "PATH: what: MPI's words" into error; -1. */
static int file_failed(const char *path, const char *what, int code, char *error, size_t size)
{
    char words[MPI_MAX_ERROR_STRING] = "";
    int length = 0;
    if (MPI_Error_string(code, words, &length) != MPI_SUCCESS) snprintf(words, sizeof words, "MPI error %d", code);
    snprintf(error, size, "%s: %s: %s", path, what, words);
    return -1;
}

apf_file *exchange_file_open(const apf_comm *c, const char *path, bool writing, char *error, size_t size)
{
    apf_file *f = calloc(1, sizeof *f);
    int ok = f != NULL && strlen(path) < sizeof f->path;
    reduce(c, &ok, 1, MPI_INT, MPI_LAND); /* MPI_File_open is collective: all or none */
    if (!ok) {
        snprintf(error, size, "%s: out of memory (or a path too long) opening it", path);
        free(f);
        return NULL;
    }
    snprintf(f->path, sizeof f->path, "%s", path);
    f->handle = MPI_FILE_NULL;
    int mode = writing ? MPI_MODE_CREATE | MPI_MODE_WRONLY : MPI_MODE_RDONLY;
    /* collective buffering of 4 MiB per aggregator rather than the default 32 MiB: the
     * aggregating rank (rank 0) should not hold much more than its own share */
    MPI_Info info = MPI_INFO_NULL;
    if (MPI_Info_create(&info) == MPI_SUCCESS) MPI_Info_set(info, "cb_buffer_size", "4194304");
    int rc = MPI_File_open(c->comm, path, mode, info, &f->handle);
    if (info != MPI_INFO_NULL) MPI_Info_free(&info);
    bool opened = rc == MPI_SUCCESS;
    if (opened && writing) rc = MPI_File_set_size(f->handle, 0); /* collective too */
    if (rc != MPI_SUCCESS) {
        file_failed(path, writing ? "cannot open for writing" : "cannot open", rc, error, size);
        if (opened) MPI_File_close(&f->handle);
        free(f);
        return NULL;
    }
    return f;
}

/* The view of this rank's pieces (one collective MPI_File_set_view); the bytes in total. */
static int file_view(const apf_comm *c, apf_file *f, int n, const long *offsets, const long *lengths, int *total,
                     char *error, size_t size)
{
    (void)c;
    int *blocks = apf_calloc((size_t)n, sizeof *blocks);
    MPI_Aint *places = apf_calloc((size_t)n, sizeof *places);
    long sum = 0;
    bool fits = blocks && places;
    for (int k = 0; fits && k < n; ++k) {
        fits = lengths[k] >= 0 && lengths[k] <= INT_MAX && offsets[k] >= 0 && (k == 0 || offsets[k] >= offsets[k - 1] + lengths[k - 1]);
        blocks[k] = (int)lengths[k];
        places[k] = (MPI_Aint)offsets[k];
        sum += lengths[k];
    }
    fits = fits && sum <= INT_MAX;
    MPI_Datatype pieces = MPI_BYTE;
    int rc = MPI_SUCCESS;
    if (fits && n > 0) {
        rc = MPI_Type_create_hindexed(n, blocks, places, MPI_BYTE, &pieces);
        if (rc == MPI_SUCCESS) rc = MPI_Type_commit(&pieces);
    }
    free(blocks);
    free(places);
    if (rc != MPI_SUCCESS && pieces != MPI_BYTE) MPI_Type_free(&pieces);
    if (rc != MPI_SUCCESS) pieces = MPI_BYTE;
    /* every rank sets a view (collective), a failed one of plain bytes, and writes nothing */
    int status = MPI_File_set_view(f->handle, 0, MPI_BYTE, pieces, "native", MPI_INFO_NULL);
    if (status == MPI_SUCCESS) status = rc;
    if (pieces != MPI_BYTE) MPI_Type_free(&pieces);
    *total = fits && n > 0 ? (int)sum : 0;
    if (!fits) {
        snprintf(error, size, "%s: pieces out of order or above 2 GiB on one rank (out of memory?)", f->path);
        return -1;
    }
    return status == MPI_SUCCESS ? 0 : file_failed(f->path, "cannot set the file view", status, error, size);
}

int exchange_file_write_at_all(const apf_comm *c, apf_file *f, int n, const long *offsets, const long *lengths,
                               const void *data, char *error, size_t size)
{
    int total = 0;
    int status = file_view(c, f, n, offsets, lengths, &total, error, size);
    /* the collective write is entered by every rank, a failed one with nothing */
    int rc = MPI_File_write_all(f->handle, data, status == 0 ? total : 0, MPI_BYTE, MPI_STATUS_IGNORE);
    if (status == 0 && rc != MPI_SUCCESS) status = file_failed(f->path, "cannot write", rc, error, size);
    return status;
}

int exchange_file_read_at_all(const apf_comm *c, apf_file *f, int n, const long *offsets, const long *lengths,
                              void *data, char *error, size_t size)
{
    int total = 0;
    int status = file_view(c, f, n, offsets, lengths, &total, error, size);
    MPI_Status got;
    int rc = MPI_File_read_all(f->handle, data, status == 0 ? total : 0, MPI_BYTE, &got);
    int count = 0;
    if (status == 0 && rc != MPI_SUCCESS) status = file_failed(f->path, "cannot read", rc, error, size);
    if (status == 0 && (MPI_Get_count(&got, MPI_BYTE, &count) != MPI_SUCCESS || count != total)) {
        snprintf(error, size, "%s: cannot read: %d bytes of %d (a file cut short?)", f->path, count, total);
        status = -1;
    }
    return status;
}

int exchange_file_sync(const apf_comm *c, apf_file *f, char *error, size_t size)
{
    (void)c;
    int rc = MPI_File_sync(f->handle);
    return rc == MPI_SUCCESS ? 0 : file_failed(f->path, "cannot write to disk (fsync)", rc, error, size);
}

int exchange_file_close(const apf_comm *c, apf_file *f, char *error, size_t size)
{
    (void)c;
    if (!f) return 0;
    int rc = MPI_File_close(&f->handle);
    int status = rc == MPI_SUCCESS ? 0 : file_failed(f->path, "cannot write (close)", rc, error, size);
    free(f);
    return status;
}

uint64_t exchange_sum_u64(const apf_comm *c, uint64_t value)
{
    reduce(c, &value, 1, MPI_UINT64_T, MPI_SUM); /* unsigned: wraps mod 2^64, in any order */
    return value;
}

apf_index exchange_exscan_index(const apf_comm *c, apf_index value)
{
    apf_index below = 0;
    MPI_Exscan(&value, &below, 1, MPI_INT64_T, MPI_SUM, c->comm);
    return c->rank == 0 ? 0 : below; /* MPI leaves rank 0's undefined */
}

int exchange_redistribute(const apf_comm *c, const void *send, const long *send_counts, char **received,
                          long *received_bytes)
{
    long *counts = apf_calloc((size_t)c->size, sizeof *counts);
    if (!counts) exchange_abort(c, 1); /* a few longs per rank */
    long got = exchange_records(c, send, send_counts, 1, (void **)received, counts); /* bytes as records */
    free(counts);
    if (got < 0) return -1;
    *received_bytes = got;
    return 0;
}

double exchange_wtime(void) { return MPI_Wtime(); }

int64_t exchange_parallel_file_access(const apf_comm *c)
{
    hid_t access = H5Pcreate(H5P_FILE_ACCESS);
    if (access < 0) return -1;
    if (H5Pset_fapl_mpio(access, c->comm, MPI_INFO_NULL) < 0) {
        H5Pclose(access);
        return -1;
    }
    return access;
}

void exchange_agree_stop(const apf_comm *c, int *signal_number, bool *failed)
{
    int all[2] = {*signal_number, *failed ? 1 : 0};
    reduce(c, all, 2, MPI_INT, MPI_MAX);
    *signal_number = all[0];
    *failed = all[1] != 0;
}

/* ------------------------------------------------------------------------------------ */
/* ensemble: a sweep's requests and rows between its groups (sweep_run.c), point to      */
/* point on the world communicator (plain bytes: one job, one machine type), and a      */
/* group's broadcast of the member it runs next                                         */
/* ------------------------------------------------------------------------------------ */

bool exchange_ensemble_probe(const apf_comm *c, int tag, int *source)
{
    int flag = 0;
    MPI_Status status;
    if (MPI_Iprobe(MPI_ANY_SOURCE, tag, c->comm, &flag, &status) != MPI_SUCCESS || !flag) return false;
    *source = status.MPI_SOURCE;
    return true;
}

void exchange_ensemble_send(const apf_comm *c, int to, int tag, const void *bytes, size_t size)
{
    MPI_Send(bytes, (int)size, MPI_BYTE, to, tag, c->comm);
}

void exchange_ensemble_recv(const apf_comm *c, int from, int tag, void *bytes, size_t size)
{
    MPI_Recv(bytes, (int)size, MPI_BYTE, from, tag, c->comm, MPI_STATUS_IGNORE);
}

void exchange_ensemble_recv_any(const apf_comm *c, int tag, void *bytes, size_t size, int *source)
{
    MPI_Status status;
    MPI_Recv(bytes, (int)size, MPI_BYTE, MPI_ANY_SOURCE, tag, c->comm, &status);
    *source = status.MPI_SOURCE;
}

void exchange_ensemble_bcast(const apf_comm *c, void *bytes, size_t size)
{
    if (c->size > 1) MPI_Bcast(bytes, (int)size, MPI_BYTE, 0, c->comm);
}

/* ------------------------------------------------------------------------------------ */
/* The distributed setup (spread.c)                                                      */
/* ------------------------------------------------------------------------------------ */

enum { TAG_CARRY = 71 };

/* Counts and offsets in records as MPI ints: a rank's share of records fits an int at
 * every size apfsim accepts (10^8 robots, 10^9 edges over at least one rank: checked). */
static bool counts_to_int(const long *counts, int size, int *as_int, int *displs)
{
    long offset = 0;
    for (int r = 0; r < size; ++r) {
        if (counts[r] < 0 || counts[r] > INT_MAX || offset > INT_MAX) return false;
        as_int[r] = (int)counts[r];
        displs[r] = (int)offset;
        offset += counts[r];
    }
    return offset <= INT_MAX;
}

long exchange_records(const apf_comm *c, const void *send, const long *send_counts, size_t record_size,
                      void **recv, long *recv_counts)
{
    int size = c->size;
    *recv = NULL;
    MPI_Alltoall(send_counts, 1, MPI_LONG, recv_counts, 1, MPI_LONG, c->comm);
    long total = 0;
    for (int r = 0; r < size; ++r)
        total += recv_counts[r];
    int *counts = apf_calloc(4 * (size_t)size, sizeof *counts);
    bool ok = counts && counts_to_int(send_counts, size, counts, counts + size) &&
              counts_to_int(recv_counts, size, counts + 2 * size, counts + 3 * size);
    void *into = ok ? apf_calloc((size_t)total, record_size) : NULL;
    MPI_Datatype record = MPI_DATATYPE_NULL;
    ok = into != NULL && MPI_Type_contiguous((int)record_size, MPI_BYTE, &record) == MPI_SUCCESS &&
         MPI_Type_commit(&record) == MPI_SUCCESS;
    if (!exchange_all_ok(c, ok)) {
        if (record != MPI_DATATYPE_NULL) MPI_Type_free(&record);
        free(into);
        free(counts);
        return -1;
    }
    MPI_Alltoallv(send, counts, counts + size, record, into, counts + 2 * size, counts + 3 * size, record,
                  c->comm);
    MPI_Type_free(&record);
    free(counts);
    *recv = into;
    return total;
}

void exchange_allgather_doubles(const apf_comm *c, const double *mine, int n, double *all)
{
    MPI_Allgather(mine, n, MPI_DOUBLE, all, n, MPI_DOUBLE, c->comm);
}

void exchange_carry_receive(const apf_comm *c, double *values, int n)
{
    if (c->rank > 0) MPI_Recv(values, n, MPI_DOUBLE, c->rank - 1, TAG_CARRY, c->comm, MPI_STATUS_IGNORE);
}

void exchange_carry_pass(const apf_comm *c, double *values, int n)
{
    if (c->rank + 1 < c->size) MPI_Send(values, n, MPI_DOUBLE, c->rank + 1, TAG_CARRY, c->comm);
    MPI_Bcast(values, n, MPI_DOUBLE, c->size - 1, c->comm);
}

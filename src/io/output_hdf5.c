/* The HDF5 run file and its XDMF view (see output_hdf5.h and docs/output.md).
 *
 * File layout (all float64 unless said):
 *   /time (T)                      extendible, chunked
 *   /state (T, N, 4)               extendible, chunked; columns x, vx, y, vy (unicycles: x, heading, y, 0)
 *   /robots/name (N)               fixed-length strings; /robots/mass (N)
 *   /formation/edges (E, 2) int64; /formation/rest_length (E)
 *   /potential                     attributes type, target, kappa; /potential/obstacles (M, 3)
 *                                  center x, center y, radius; attribute workspace (3) if any
 *   attributes of /: apfsim_version, config (run.cfg's text), config_file, columns "x vx y vy"
 *   /xdmf/position/<k>, /xdmf/velocity/<k> (N, 3): virtual datasets onto /state row k
 *                                  (x, y, 0) and (vx, vy, 0), written at close for the XDMF
 *                                  view; /xdmf/vertices (N, 1) int64 0 .. N-1
 * A 3-D run (simulation.dimension = 3): /state (T, N, 6), columns x, vx, y, vy, z, vz; the
 * views (x, y, z) and (vx, vy, vz); /potential's target (3), obstacles (M, 4) center x, y,
 * z, radius, workspace (4). */
#define _GNU_SOURCE /* fallocate(2) */
#include "io/output_hdf5.h"

#include "base/diagnostics.h"
#include "config/config.h"
#include "parallel/exchange.h"
#include "base/util.h"

#include <errno.h>
#include <fcntl.h>
#include <hdf5.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#ifndef APFSIM_VERSION
#define APFSIM_VERSION "unknown"
#endif

enum {
    KEEP_BYTES = 4 << 20,
    CHUNK_BYTES = 1 << 20,
    CHUNK_ROBOTS = 1024,
    TIME_CHUNK = 4096,
    METADATA_SLACK = 256 << 10, /* what a block's metadata (B-trees, heaps) may add, at most */
};

struct output_hdf5 {
    char path[APF_PATH_MAX + 32];      /* DIR/trajectory.h5 */
    char xdmf_path[APF_PATH_MAX + 32]; /* DIR/trajectory.xdmf */
    char old_path[APF_PATH_MAX + 32];  /* DIR/trajectory.h5.old: a restart's earlier file */
    const apf_comm *comm; /* the run's ranks: the file's MPI-IO and agreements */
    apf_index n_global;
    int count;
    long rows_planned; /* rows the whole run writes at most: the chunks are no longer */
    bool is_root;
    hid_t file, time_set, state_set, transfer;
    int n_runs;
    hsize_t (*runs)[2]; /* this rank's robots as runs of consecutive global indices: start, length */
    int *slot;          /* count: where robot l's columns go in a kept row (sorted global order) */
    int capacity, kept; /* rows kept at most, and now */
    double *times;      /* capacity */
    double *rows;       /* capacity x count x columns, columns x vx y vy (z vz), robots in global order */
    hsize_t rows_on_disk;
    bool failed;  /* this rank's own failure, in error: it reports it (output_hdf5_close: -1) */
    bool stopped; /* some rank failed a collective write: nothing more is written, by any rank */
    bool closed;
    bool skip_views; /* a clean stop: no time for the views (the restart writes them) */
    bool unicycle;   /* a unicycle run: /state's columns are x, heading, y, unused (0) */
    int columns;     /* /state's columns: 4, or 6 in 3-D (x vx y vy z vz) */
    int (*interrupted)(void); /* a signal came: the views stop (NULL: never asked) */
    bool views_interrupted;
    char error[APF_PATH_MAX + 512];
};

/* The innermost message of HDF5's error stack (the system's or MPI's words, when HDF5
 * got any), for the failure's line; "" when the stack is empty. */
typedef struct stack_cause {
    char text[256];
} stack_cause;

static herr_t innermost_cause(unsigned n, const H5E_error2_t *entry, void *data)
{
    stack_cause *cause = data;
    if (n == 0 && entry->desc) {
        /* the sec2 driver's text holds "error message = '...'": keep just that */
        const char *said = strstr(entry->desc, "error message = '");
        if (said) {
            said += strlen("error message = '");
            snprintf(cause->text, sizeof cause->text, "%.*s", (int)strcspn(said, "'"), said);
        } else {
            snprintf(cause->text, sizeof cause->text, "%s", entry->desc);
        }
    }
    return 0;
}

/* Keeps the first failure: "PATH: what happened[: strerror][ (HDF5: innermost cause)]".
 * error_number: errno right after the failing call (0: none); the HDF5 error stack is
 * read and cleared. */
static void fail(output_hdf5 *out, const char *path, const char *what, int error_number)
{
    stack_cause cause = {{0}};
    H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost_cause, &cause);
    H5Eclear2(H5E_DEFAULT);
    if (out->failed) return;
    out->failed = true;
    int used = snprintf(out->error, sizeof out->error, "%.4096s: %.200s", path, what);
    if (error_number && used > 0 && (size_t)used < sizeof out->error)
        used += snprintf(out->error + used, sizeof out->error - (size_t)used, ": %.200s",
                         strerror(error_number));
    /* the stack's words when they add to errno's (MPI-IO's, or HDF5's alone) */
    if (cause.text[0] && (!error_number || !strstr(cause.text, strerror(error_number))) && used > 0 &&
        (size_t)used < sizeof out->error)
        snprintf(out->error + used, sizeof out->error - (size_t)used, " (HDF5: %.250s)", cause.text);
}

/* ------------------------------------------------------------------------------------ */
/* Metadata, written by rank 0 on a serial handle                                        */
/* ------------------------------------------------------------------------------------ */

/* Object creation without modification times, so that the same run writes the same bytes
 * (HDF5 stamps each object header with the time by default). */
static hid_t untimed(hid_t class_id)
{
    hid_t list = H5Pcreate(class_id);
    H5Pset_obj_track_times(list, 0);
    return list;
}

static hid_t create_group(hid_t where, const char *name)
{
    hid_t create = untimed(H5P_GROUP_CREATE);
    hid_t group = H5Gcreate2(where, name, H5P_DEFAULT, create, H5P_DEFAULT);
    H5Pclose(create);
    return group;
}

static hid_t create_dataset(hid_t where, const char *name, hid_t type, int rank, const hsize_t *dims)
{
    hid_t space = H5Screate_simple(rank, dims, NULL);
    hid_t create = untimed(H5P_DATASET_CREATE);
    hid_t set = H5Dcreate2(where, name, type, space, H5P_DEFAULT, create, H5P_DEFAULT);
    H5Pclose(create);
    H5Sclose(space);
    return set;
}

static int write_dataset(hid_t where, const char *name, hid_t type, int rank, const hsize_t *dims,
                         const void *data)
{
    hid_t set = create_dataset(where, name, type, rank, dims);
    herr_t status = set < 0 ? -1 : H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
    if (set >= 0) H5Dclose(set);
    return status < 0 ? -1 : 0;
}

static int write_attribute(hid_t where, const char *name, hid_t type, hsize_t n, const void *data)
{
    hid_t space = n == 0 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, NULL);
    hid_t attribute = H5Acreate2(where, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
    herr_t status = attribute < 0 ? -1 : H5Awrite(attribute, type, data);
    if (attribute >= 0) H5Aclose(attribute);
    H5Sclose(space);
    return status < 0 ? -1 : 0;
}

static int write_string_attribute(hid_t where, const char *name, const char *text)
{
    hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, strlen(text) + 1);
    int status = write_attribute(where, name, type, 0, text);
    H5Tclose(type);
    return status;
}

/* The resolved configuration as text, as in run.cfg. */
static char *resolved_configuration(const apf_params *params)
{
    char *text = NULL;
    size_t size = 0;
    FILE *stream = open_memstream(&text, &size);
    if (!stream) return NULL;
    config_write_resolved(stream, params);
    if (fclose(stream) != 0) {
        free(text);
        return NULL;
    }
    return text;
}

/* ---- /robots and /formation: every rank its share at its global indices ---- */

/* This rank's elements of /robots (its robots, in increasing global order: the runs of
 * out->runs) and of /formation (the edges it counts, in increasing global edge order). */
typedef struct share_rows {
    hid_t name_type;  /* fixed-length strings as wide as the longest name on any rank */
    char *names;      /* count x width */
    double *mass;     /* count */
    apf_index n_edges; /* the run's */
    int count_edges;  /* this rank's */
    int n_edge_runs;
    hsize_t (*edge_runs)[2];
    int64_t *edges;   /* count_edges x 2 */
    double *rest;     /* count_edges */
} share_rows;

static void share_rows_destroy(share_rows *rows)
{
    if (rows->name_type >= 0) H5Tclose(rows->name_type);
    free(rows->names);
    free(rows->mass);
    free(rows->edge_runs);
    free(rows->edges);
    free(rows->rest);
}

/* Collective (every rank: the width of the names is agreed). 0, or -1 (memory). */
static int share_rows_build(share_rows *rows, const output_hdf5 *out, const apf_params *p, const output_hdf5_share *share,
                            const apf_index *global_of, bool planned)
{
    memset(rows, 0, sizeof *rows);
    rows->name_type = H5I_INVALID_HID;
    size_t width = 1;
    for (int l = 0; planned && l < out->count; ++l) {
        char name[APF_NAME_MAX];
        size_t length = strlen(params_robot_name(p, global_of[l], name)) + 1;
        if (length > width) width = length;
    }
    width = (size_t)exchange_max(out->comm, (double)width);
    if (!planned) return -1;
    const formation_part *part = share->part;
    rows->n_edges = share->n_edges;
    for (int k = 0; k < part->n_edges; ++k)
        rows->count_edges += formation_part_counts(part, k);
    size_t robots = out->count > 0 ? (size_t)out->count : 1, edges = rows->count_edges > 0 ? (size_t)rows->count_edges : 1;
    rows->names = calloc(robots, width);
    rows->mass = malloc(robots * sizeof *rows->mass);
    rows->edge_runs = malloc(edges * sizeof *rows->edge_runs);
    rows->edges = malloc(edges * 2 * sizeof *rows->edges);
    rows->rest = malloc(edges * sizeof *rows->rest);
    if (!rows->names || !rows->mass || !rows->edge_runs || !rows->edges || !rows->rest) return -1;
    rows->name_type = H5Tcopy(H5T_C_S1);
    H5Tset_size(rows->name_type, width);
    H5Tset_strpad(rows->name_type, H5T_STR_NULLPAD);
    for (int l = 0; l < out->count; ++l) {
        char buffer[APF_NAME_MAX];
        const char *name = params_robot_name(p, global_of[l], buffer);
        memcpy(rows->names + (size_t)out->slot[l] * width, name, strlen(name));
        rows->mass[out->slot[l]] = share->mass[l];
    }
    int n = 0, runs = 0;
    for (int k = 0; k < part->n_edges; ++k) {
        if (!formation_part_counts(part, k)) continue;
        hsize_t e = (hsize_t)formation_part_global(part, k);
        rows->edges[2 * n] = share->global[part->edge[k].i];
        rows->edges[2 * n + 1] = share->global[part->edge[k].j];
        rows->rest[n++] = part->edge[k].rest;
        if (runs > 0 && rows->edge_runs[runs - 1][0] + rows->edge_runs[runs - 1][1] == e) {
            rows->edge_runs[runs - 1][1]++;
        } else {
            rows->edge_runs[runs][0] = e;
            rows->edge_runs[runs++][1] = 1;
        }
    }
    rows->n_edge_runs = runs;
    return 0;
}

/* The elements of runs (start, length along the first dimension; rank 1 or 2, the second
 * of columns elements) from data (total of them, one after the other). */
static herr_t write_runs(hid_t set, hid_t type, int rank, hsize_t columns, const hsize_t (*runs)[2], int n_runs,
                         hsize_t total, const void *data, hid_t transfer)
{
    hid_t file_space = H5Dget_space(set);
    hsize_t memory_dims[2] = {total > 0 ? total : 1, columns};
    hid_t memory = H5Screate_simple(rank, memory_dims, NULL);
    H5Sselect_none(file_space);
    for (int r = 0; r < n_runs; ++r) {
        hsize_t start[2] = {runs[r][0], 0}, block[2] = {runs[r][1], columns};
        H5Sselect_hyperslab(file_space, H5S_SELECT_OR, start, NULL, block, NULL);
    }
    if (total == 0) H5Sselect_none(memory);
    herr_t status = H5Dwrite(set, type, memory, file_space, transfer, data);
    H5Sclose(memory);
    H5Sclose(file_space);
    return status;
}

enum { SET_NAME, SET_MASS, SET_EDGES, SET_REST, SETS };
static const char *const SET_PATH[SETS] = {"robots/name", "robots/mass", "formation/edges", "formation/rest_length"};

/* This rank's share of one of the four datasets. In rank 0's serial creation (stand_in)
 * its own share, which allocates the dataset where the file has always had it (right
 * after its creation); with no edge of its own it writes edge 0 as zeros there, which
 * edge 0's rank overwrites in the collective writes that follow. */
static herr_t write_share(hid_t set, int which, const output_hdf5 *out, const share_rows *rows, hid_t transfer,
                          bool stand_in)
{
    static const int64_t no_edge[2] = {0, 0};
    static const double no_rest = 0.0;
    static const hsize_t first_edge[1][2] = {{0, 1}};
    const hsize_t(*robot_runs)[2] = (const hsize_t(*)[2])out->runs, (*edge_runs)[2] = (const hsize_t(*)[2])rows->edge_runs;
    hsize_t robots = (hsize_t)out->count, edges = (hsize_t)rows->count_edges;
    bool none = stand_in && rows->count_edges == 0;
    if (none && rows->n_edges == 0 && which >= SET_EDGES) return 0; /* nothing to allocate */
    switch (which) {
    case SET_NAME:
        return write_runs(set, rows->name_type, 1, 1, robot_runs, out->n_runs, robots, rows->names, transfer);
    case SET_MASS:
        return write_runs(set, H5T_NATIVE_DOUBLE, 1, 1, robot_runs, out->n_runs, robots, rows->mass, transfer);
    case SET_EDGES:
        return none ? write_runs(set, H5T_NATIVE_INT64, 2, 2, first_edge, 1, 1, no_edge, transfer)
                    : write_runs(set, H5T_NATIVE_INT64, 2, 2, edge_runs, rows->n_edge_runs, edges, rows->edges, transfer);
    default:
        return none ? write_runs(set, H5T_NATIVE_DOUBLE, 1, 1, first_edge, 1, 1, &no_rest, transfer)
                    : write_runs(set, H5T_NATIVE_DOUBLE, 1, 1, edge_runs, rows->n_edge_runs, edges, rows->rest, transfer);
    }
}

/* Rank 0, serial: the groups and datasets, each written (its share) right after its
 * creation, in the file's order. */
static int create_robots_formation(hid_t file, const output_hdf5 *out, const share_rows *rows)
{
    hid_t groups[2] = {create_group(file, "robots"), H5I_INVALID_HID};
    hsize_t n = (hsize_t)out->n_global, edge_dims[2] = {(hsize_t)rows->n_edges, 2};
    int status = groups[0] >= 0 ? 0 : -1;
    for (int which = 0; status == 0 && which < SETS; ++which) {
        if (which == SET_EDGES && (groups[1] = create_group(file, "formation")) < 0) {
            status = -1;
            break;
        }
        hid_t where = groups[which >= SET_EDGES], type = which == SET_NAME    ? rows->name_type
                                                         : which == SET_EDGES ? H5T_NATIVE_INT64
                                                                              : H5T_NATIVE_DOUBLE;
        hid_t set = create_dataset(where, strchr(SET_PATH[which], '/') + 1, type, which == SET_EDGES ? 2 : 1,
                                   which >= SET_EDGES ? edge_dims : &n);
        if (set < 0 || write_share(set, which, out, rows, H5P_DEFAULT, true) < 0) status = -1;
        if (set >= 0) H5Dclose(set);
    }
    for (int g = 0; g < 2; ++g)
        if (groups[g] >= 0) H5Gclose(groups[g]);
    return status;
}

/* Collective, on the parallel handle: every rank writes its share. */
static int write_shares(const output_hdf5 *out, const share_rows *rows)
{
    int status = 0;
    for (int which = 0; which < SETS; ++which) {
        hid_t set = H5Dopen2(out->file, SET_PATH[which], H5P_DEFAULT);
        /* a rank that cannot open it still takes part in the collective write, with nothing */
        if (set < 0) status = -1;
        else if (write_share(set, which, out, rows, out->transfer, false) < 0) status = -1;
        if (set >= 0) H5Dclose(set);
    }
    return status;
}

static int write_potential(hid_t file, const apf_params *p)
{
    hid_t group = create_group(file, "potential");
    if (group < 0) return -1;
    size_t m = (size_t)p->n_obstacles, d = p->dimension == 3 ? 3 : 2; /* a ball's centre in 3-D */
    double *discs = apf_calloc((d + 1) * m, sizeof *discs);
    int status = -1;
    if (discs) {
        for (size_t k = 0; k < m; ++k) {
            for (size_t c = 0; c < d; ++c)
                discs[(d + 1) * k + c] = p->obstacles[k].center[c];
            discs[(d + 1) * k + d] = p->obstacles[k].radius;
        }
        hsize_t dims[2] = {(hsize_t)m, (hsize_t)(d + 1)};
        status = write_string_attribute(group, "type",
                                        p->potential_type == POTENTIAL_NAVIGATION ? "navigation" : "quadratic") |
                 write_attribute(group, "target", H5T_NATIVE_DOUBLE, (hsize_t)d, p->target) |
                 write_attribute(group, "kappa", H5T_NATIVE_DOUBLE, 0, &p->kappa) |
                 write_dataset(group, "obstacles", H5T_NATIVE_DOUBLE, 2, dims, discs);
        if (p->has_workspace) {
            double workspace[4] = {p->workspace.center[0], p->workspace.center[1], p->workspace.center[2], 0};
            workspace[d] = p->workspace.radius;
            status |= write_attribute(group, "workspace", H5T_NATIVE_DOUBLE, (hsize_t)d + 1, workspace);
        }
    }
    free(discs);
    H5Gclose(group);
    return status;
}

/* A chunk of /state: up to CHUNK_ROBOTS robots, rows up to CHUNK_BYTES and no more than the
 * run writes (a short run of a large swarm would otherwise allocate whole unused chunks). */
static void state_chunk(const output_hdf5 *out, hsize_t *chunk_rows, hsize_t *chunk_robots)
{
    hsize_t robots = (hsize_t)out->n_global;
    *chunk_robots = robots < CHUNK_ROBOTS ? robots : CHUNK_ROBOTS;
    *chunk_rows = CHUNK_BYTES / (*chunk_robots * (hsize_t)out->columns * sizeof(double));
    if (*chunk_rows > (hsize_t)out->rows_planned) *chunk_rows = (hsize_t)out->rows_planned;
    if (*chunk_rows < 1) *chunk_rows = 1;
}

/* /time and /state, empty and extendible. */
static int create_series(hid_t file, const output_hdf5 *out)
{
    hsize_t robots = (hsize_t)out->n_global, chunk_rows, chunk_robots;
    state_chunk(out, &chunk_rows, &chunk_robots);
    int status = 0;

    hsize_t time_dims = 0, time_max = H5S_UNLIMITED, time_chunk = TIME_CHUNK;
    hid_t space = H5Screate_simple(1, &time_dims, &time_max);
    hid_t create = untimed(H5P_DATASET_CREATE);
    H5Pset_chunk(create, 1, &time_chunk);
    H5Pset_alloc_time(create, H5D_ALLOC_TIME_EARLY);
    hid_t set = H5Dcreate2(file, "time", H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, create, H5P_DEFAULT);
    status |= set < 0 ? -1 : 0;
    if (set >= 0) H5Dclose(set);
    H5Pclose(create);
    H5Sclose(space);

    const hsize_t width = (hsize_t)out->columns;
    hsize_t dims[3] = {0, robots, width}, max[3] = {H5S_UNLIMITED, robots, width};
    hsize_t chunk[3] = {chunk_rows, chunk_robots, width};
    space = H5Screate_simple(3, dims, max);
    create = untimed(H5P_DATASET_CREATE);
    H5Pset_chunk(create, 3, chunk);
    /* parallel writes need their chunks allocated by the (collective) extension */
    H5Pset_alloc_time(create, H5D_ALLOC_TIME_EARLY);
    set = H5Dcreate2(file, "state", H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, create, H5P_DEFAULT);
    status |= set < 0 ? -1 : 0;
    if (set >= 0) {
        const char *columns[6] = {"x", "vx", "y", "vy", "z", "vz"};
        /* a unicycle's state (x, y, theta, 0): its heading in the vx column (docs/output.md) */
        const char *unicycle_columns[4] = {"x", "heading", "y", "unused"};
        const char *const *names = out->unicycle ? unicycle_columns : columns;
        const size_t name_width = out->unicycle ? 8 : 3;
        hid_t type = H5Tcopy(H5T_C_S1);
        H5Tset_size(type, name_width);
        char packed[6][8] = {{0}}, narrow[6][3] = {{0}};
        for (int c = 0; c < out->columns; ++c) {
            memcpy(packed[c], names[c], strlen(names[c]));
            memcpy(narrow[c], names[c], strlen(names[c]) < 3 ? strlen(names[c]) : 3);
        }
        status |= write_attribute(set, "columns", type, (hsize_t)out->columns,
                                  out->unicycle ? (void *)packed : (void *)narrow);
        H5Tclose(type);
        H5Dclose(set);
    }
    H5Pclose(create);
    H5Sclose(space);
    return status;
}

static int create_file(const output_hdf5 *out, const apf_params *p, const share_rows *rows)
{
    hid_t file = H5Fcreate(out->path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (file < 0) return -1;
    char *configuration = resolved_configuration(p);
    int status = configuration ? 0 : -1;
    if (configuration) {
        status |= write_string_attribute(file, "apfsim_version", APFSIM_VERSION) |
                   write_string_attribute(file, "config", configuration) |
                   write_string_attribute(file, "config_file", p->config_path) |
                   write_string_attribute(file, "columns", out->unicycle ? "x heading y unused" : out->columns == 6 ? "x vx y vy z vz" : "x vx y vy");
        free(configuration);
    }
    status |= create_robots_formation(file, out, rows) | write_potential(file, p) | create_series(file, out);
    if (H5Fclose(file) < 0) status = -1;
    return status;
}

/* ------------------------------------------------------------------------------------ */
/* Rows, written by all ranks together                                                   */
/* ------------------------------------------------------------------------------------ */

static int compare_indices(const void *a, const void *b)
{
    apf_index x = *(const apf_index *)a, y = *(const apf_index *)b;
    return (x > y) - (x < y);
}

/* The runs of consecutive global indices and each local robot's slot in global order. */
static int plan_runs(output_hdf5 *out, const apf_index *global_of)
{
    int n = out->count;
    apf_index *sorted = malloc((size_t)(n > 0 ? n : 1) * sizeof *sorted);
    out->slot = malloc((size_t)(n > 0 ? n : 1) * sizeof *out->slot);
    out->runs = malloc((size_t)(n > 0 ? n : 1) * sizeof *out->runs);
    if (!sorted || !out->slot || !out->runs) {
        free(sorted);
        return -1;
    }
    memcpy(sorted, global_of, (size_t)n * sizeof *sorted);
    qsort(sorted, (size_t)n, sizeof *sorted, compare_indices);
    for (int l = 0; l < n; ++l) {
        apf_index *found = bsearch(&global_of[l], sorted, (size_t)n, sizeof *sorted, compare_indices);
        out->slot[l] = (int)(found - sorted);
    }
    out->n_runs = 0;
    for (int k = 0; k < n; ++k) {
        if (out->n_runs > 0 && out->runs[out->n_runs - 1][0] + out->runs[out->n_runs - 1][1] == (hsize_t)sorted[k]) {
            out->runs[out->n_runs - 1][1]++;
        } else {
            out->runs[out->n_runs][0] = (hsize_t)sorted[k];
            out->runs[out->n_runs][1] = 1;
            out->n_runs++;
        }
    }
    free(sorted);
    return 0;
}

/* A restart, rank 0: the file of the run being continued must hold the checkpoint's rows;
 * it is moved aside (DIR/trajectory.h5.old) for replay_rows, and the new file is created
 * as a fresh run's. */
static int prepare_resume(const output_hdf5 *out, hsize_t rows, diagnostics *diag)
{
    hid_t file = H5Fopen(out->path, H5F_ACC_RDONLY, H5P_DEFAULT);
    if (file < 0) {
        diagnostics_add(diag, "%s: cannot open it to continue%s%s", out->path, errno ? ": " : "",
                        errno ? strerror(errno) : "");
        return -1;
    }
    int status = 0;
    hid_t set = H5Dopen2(file, "time", H5P_DEFAULT);
    hid_t space = set >= 0 ? H5Dget_space(set) : H5I_INVALID_HID;
    hsize_t on_disk = 0;
    if (space < 0 || H5Sget_simple_extent_dims(space, &on_disk, NULL) != 1) {
        diagnostics_add(diag, "%s: no /time dataset to continue", out->path);
        status = -1;
    } else if (on_disk < rows) {
        diagnostics_add(diag, "%s holds %llu rows; the checkpoint needs %llu (is this the directory its run wrote?)",
                        out->path, (unsigned long long)on_disk, (unsigned long long)rows);
        status = -1;
    }
    if (space >= 0) H5Sclose(space);
    if (set >= 0) H5Dclose(set);
    if (H5Fclose(file) < 0) status = -1;
    if (status == 0 && rename(out->path, out->old_path) != 0) {
        diagnostics_add(diag, "%s: cannot move it aside to %s: %s", out->path, out->old_path, strerror(errno));
        status = -1;
    }
    return status;
}

/* A restart, collective: the old file's first rows written again through the new file's
 * own path, in the blocks of the run that was never stopped (a block at every `capacity`
 * rows and at every periodic checkpoint), so that the file comes out byte for byte the
 * same; each rank reads its own robots' columns. */
static int replay_rows(output_hdf5 *out, const apf_params *p, hsize_t rows, diagnostics *diag)
{
    hid_t old = H5Fopen(out->old_path, H5F_ACC_RDONLY, H5P_DEFAULT);
    hid_t time_set = old >= 0 ? H5Dopen2(old, "time", H5P_DEFAULT) : H5I_INVALID_HID;
    hid_t state_set = old >= 0 ? H5Dopen2(old, "state", H5P_DEFAULT) : H5I_INVALID_HID;
    bool ok = time_set >= 0 && state_set >= 0;
    long every = p->checkpoint_every, next_checkpoint = every;
    for (hsize_t k = 0; k < rows && exchange_all_ok(out->comm, ok);) {
        /* the rows up to the next block's end: full, or the periodic checkpoint's step */
        hsize_t m = (hsize_t)(out->capacity - out->kept);
        while (every > 0 && next_checkpoint < p->steps &&
               (hsize_t)(next_checkpoint / p->output_every + 1) <= k)
            next_checkpoint += every;
        if (every > 0 && next_checkpoint < p->steps) {
            hsize_t boundary = (hsize_t)(next_checkpoint / p->output_every + 1);
            if (boundary - k < m) m = boundary - k;
        }
        if (rows - k < m) m = rows - k;
        hid_t file_space = H5Dget_space(time_set);
        hid_t memory = H5Screate_simple(1, &m, NULL);
        H5Sselect_hyperslab(file_space, H5S_SELECT_SET, &k, NULL, &m, NULL);
        ok = H5Dread(time_set, H5T_NATIVE_DOUBLE, memory, file_space, H5P_DEFAULT, out->times + out->kept) >= 0;
        H5Sclose(memory);
        H5Sclose(file_space);
        file_space = H5Dget_space(state_set);
        hsize_t memory_dims[3] = {m, (hsize_t)(out->count > 0 ? out->count : 1), (hsize_t)out->columns};
        memory = H5Screate_simple(3, memory_dims, NULL);
        H5Sselect_none(file_space);
        for (int r = 0; r < out->n_runs; ++r) {
            hsize_t start[3] = {k, out->runs[r][0], 0}, block[3] = {m, out->runs[r][1], (hsize_t)out->columns};
            H5Sselect_hyperslab(file_space, H5S_SELECT_OR, start, NULL, block, NULL);
        }
        if (out->count == 0) H5Sselect_none(memory);
        double *to = out->rows + (size_t)out->kept * (size_t)out->count * (size_t)out->columns;
        if (ok && out->count > 0)
            ok = H5Dread(state_set, H5T_NATIVE_DOUBLE, memory, file_space, H5P_DEFAULT, to) >= 0;
        H5Sclose(memory);
        H5Sclose(file_space);
        out->kept += (int)m; /* a failed read ends the loop on every rank at its next test */
        k += m;
        bool at_checkpoint = every > 0 && next_checkpoint < p->steps &&
                             k == (hsize_t)(next_checkpoint / p->output_every + 1);
        if (out->kept == out->capacity || at_checkpoint) output_hdf5_flush(out); /* collective */
    }
    if (state_set >= 0) H5Dclose(state_set);
    if (time_set >= 0) H5Dclose(time_set);
    if (old >= 0) H5Fclose(old);
    ok = exchange_all_ok(out->comm, ok) && !out->failed && !out->stopped;
    if (!ok) diagnostics_add(diag, "%s: cannot read the rows of the run being continued", out->old_path);
    else if (out->is_root) remove(out->old_path);
    return ok ? 0 : -1;
}

output_hdf5 *output_hdf5_open(const apf_comm *comm, const apf_params *params, const output_hdf5_share *share,
                              const apf_index *global_of, int count, long resume_rows, diagnostics *diag)
{
    /* apfsim reports the failure; HDF5 prints its error stack only when asked (debugging) */
    if (!getenv("APFSIM_HDF5_ERRORS")) H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    output_hdf5 *out = calloc(1, sizeof *out);
    if (!out) {
        diagnostics_add(diag, "out of memory opening the HDF5 output");
        return NULL;
    }
    out->file = out->time_set = out->state_set = out->transfer = H5I_INVALID_HID;
    snprintf(out->path, sizeof out->path, "%s/trajectory.h5", params->output_dir);
    snprintf(out->xdmf_path, sizeof out->xdmf_path, "%s/trajectory.xdmf", params->output_dir);
    snprintf(out->old_path, sizeof out->old_path, "%s/trajectory.h5.old", params->output_dir);
    out->n_global = params->n_robots;
    out->unicycle = params_model(params) == MODEL_UNICYCLE;
    out->columns = params->dimension == 3 ? 6 : 4;
    out->rows_planned = params->steps / params->output_every + 2; /* every output_every steps, and t_end */
    out->count = count;
    out->comm = comm;
    out->is_root = exchange_rank(comm) == 0;
    size_t row_bytes = (size_t)(count > 0 ? count : 1) * (size_t)out->columns * sizeof(double);
    out->capacity = (int)(KEEP_BYTES / row_bytes);
    if (out->capacity < 1) out->capacity = 1;
    if (out->capacity > 4096) out->capacity = 4096;
    /* every rank keeps the same number of rows, so that all flush at the same row */
    out->capacity = (int)exchange_min(comm, out->capacity);
    out->times = malloc((size_t)out->capacity * sizeof *out->times);
    out->rows = malloc((size_t)out->capacity * row_bytes);
    bool ok = out->times && out->rows && plan_runs(out, global_of) == 0;
    share_rows rows = {.name_type = H5I_INVALID_HID};
    ok = share_rows_build(&rows, out, params, share, global_of, ok) == 0 && ok; /* collective */
    if (!ok) diagnostics_add(diag, "out of memory opening the HDF5 output");

    int created = 0;
    if (out->is_root && ok) {
        errno = 0;
        H5Eclear2(H5E_DEFAULT);
        created = resume_rows >= 0 ? prepare_resume(out, (hsize_t)resume_rows, diag) : 0;
        bool moved = created == 0;
        if (created == 0) created = create_file(out, params, &rows);
        if (created != 0 && moved) {
            int error = errno;
            fail(out, out->path, "cannot create the HDF5 file", error);
            diagnostics_add(diag, "%s", out->error);
            remove(out->path); /* a file without its metadata is no run's result */
        }
    }
    if (!exchange_all_ok(comm, ok && created == 0)) {
        share_rows_destroy(&rows);
        output_hdf5_destroy(out);
        return NULL;
    }

    hid_t access = (hid_t)exchange_parallel_file_access(comm);
    out->file = access < 0 ? H5I_INVALID_HID : H5Fopen(out->path, H5F_ACC_RDWR, access);
    if (access >= 0) H5Pclose(access);
    if (out->file >= 0) {
        out->time_set = H5Dopen2(out->file, "time", H5P_DEFAULT);
        out->state_set = H5Dopen2(out->file, "state", H5P_DEFAULT);
    }
    out->transfer = H5Pcreate(H5P_DATASET_XFER);
    H5Pset_dxpl_mpio(out->transfer, H5FD_MPIO_COLLECTIVE);
    ok = out->file >= 0 && out->time_set >= 0 && out->state_set >= 0;
    if (!ok) diagnostics_add(diag, "%s: cannot open the HDF5 file for parallel writing", out->path);
    /* every rank's robots and edges, at their global indices (collective) */
    if (exchange_all_ok(comm, ok) && write_shares(out, &rows) != 0) {
        diagnostics_add(diag, "%s: cannot write this rank's /robots and /formation", out->path);
        ok = false;
    }
    share_rows_destroy(&rows);
    if (!exchange_all_ok(comm, ok)) {
        output_hdf5_close(out);
        output_hdf5_destroy(out);
        return NULL;
    }
    if (resume_rows >= 0 && replay_rows(out, params, (hsize_t)resume_rows, diag) != 0) {
        output_hdf5_close(out);
        output_hdf5_destroy(out);
        return NULL;
    }
    return out;
}

void output_hdf5_row(output_hdf5 *out, double t, const double *y)
{
    if (out->columns == 6) { /* (x, y, z, vx, vy, vz) as x vx y vy z vz */
        double *row = out->rows + (size_t)out->kept * (size_t)out->count * 6;
        for (int l = 0; l < out->count; ++l) {
            const double *s = y + 6 * (size_t)l;
            double *d = row + 6 * (size_t)out->slot[l];
            for (int c = 0; c < 3; ++c) {
                d[2 * c] = s[c];
                d[2 * c + 1] = s[3 + c];
            }
        }
        out->times[out->kept++] = t;
        if (out->kept == out->capacity) output_hdf5_flush(out);
        return;
    }
    double *row = out->rows + (size_t)out->kept * (size_t)out->count * 4;
    for (int l = 0; l < out->count; ++l) {
        const double *s = y + 4 * (size_t)l;
        double *d = row + 4 * (size_t)out->slot[l];
        d[0] = s[0];
        d[1] = s[2];
        d[2] = s[1];
        d[3] = s[3];
    }
    out->times[out->kept++] = t;
    if (out->kept == out->capacity) output_hdf5_flush(out);
}

/* One collective step of a block's write: every rank learns whether any failed (so that
 * all stop after the same step and none waits in a collective the others left); the
 * lowest rank that failed itself keeps the message. Returns 0, or -1 on every rank. */
static int agree_step(output_hdf5 *out, herr_t status, int error_number)
{
    int first = exchange_first_failure(out->comm, status >= 0);
    if (first < 0) return 0;
    out->stopped = true;
    if (exchange_rank(out->comm) == first) {
        char what[128];
        snprintf(what, sizeof what, "writing rows %llu to %llu failed", (unsigned long long)out->rows_on_disk,
                 (unsigned long long)(out->rows_on_disk + (hsize_t)out->kept - 1));
        fail(out, out->path, what, error_number);
    } else {
        H5Eclear2(H5E_DEFAULT);
    }
    return -1;
}

/* errno right after an HDF5 call, before later calls overwrite it. */
#define STEP(call) (errno = 0, status = (call), error = errno, agree_step(out, status, error))

/* Extends /state by the kept rows and writes them, then /time, then flushes (collective,
 * each step agreed): /time then counts only rows whose states are written. */
static int write_kept(output_hdf5 *out)
{
    hsize_t first = out->rows_on_disk, rows = (hsize_t)out->kept;
    hsize_t time_extent = first + rows, state_extent[3] = {first + rows, (hsize_t)out->n_global, (hsize_t)out->columns};
    herr_t status;
    int error;

    H5Eclear2(H5E_DEFAULT);
    if (STEP(H5Dset_extent(out->state_set, state_extent)) != 0) return -1;
    hid_t file_space = H5Dget_space(out->state_set);
    hsize_t memory_dims[3] = {rows, (hsize_t)(out->count > 0 ? out->count : 1), (hsize_t)out->columns};
    hid_t memory = H5Screate_simple(3, memory_dims, NULL);
    H5Sselect_none(file_space);
    for (int r = 0; r < out->n_runs; ++r) {
        hsize_t start[3] = {first, out->runs[r][0], 0}, block[3] = {rows, out->runs[r][1], (hsize_t)out->columns};
        H5Sselect_hyperslab(file_space, H5S_SELECT_OR, start, NULL, block, NULL);
    }
    if (out->count == 0) H5Sselect_none(memory);
    int written =
        STEP(H5Dwrite(out->state_set, H5T_NATIVE_DOUBLE, memory, file_space, out->transfer, out->rows));
    H5Sclose(memory);
    H5Sclose(file_space);
    if (written != 0) return -1;

    if (STEP(H5Dset_extent(out->time_set, &time_extent)) != 0) return -1;
    file_space = H5Dget_space(out->time_set);
    memory = H5Screate_simple(1, &rows, NULL);
    if (out->is_root) {
        H5Sselect_hyperslab(file_space, H5S_SELECT_SET, &first, NULL, &rows, NULL);
    } else {
        H5Sselect_none(file_space);
        H5Sselect_none(memory);
    }
    written = STEP(H5Dwrite(out->time_set, H5T_NATIVE_DOUBLE, memory, file_space, out->transfer, out->times));
    H5Sclose(memory);
    H5Sclose(file_space);
    if (written != 0) return -1;
    return STEP(H5Fflush(out->file, H5F_SCOPE_GLOBAL));
}
#undef STEP

/* Rank 0, before a block: will the file take it? HDF5 1.10's parallel writes are not
 * failure-safe (a write that fails on some ranks inside H5Fflush leaves the others
 * waiting in its collectives), so a full disk or the file size limit is found here, on
 * a bound of what the block adds (whole chunks of /state and /time, and metadata): the
 * limit (RLIMIT_FSIZE) is compared, and the space reserved (fallocate, keeping the
 * size; skipped where the file system cannot). Returns 0, or -1 with errno set. */
static int check_room(const output_hdf5 *out)
{
    struct stat info;
    if (stat(out->path, &info) != 0) return -1;
    hsize_t robots = (hsize_t)out->n_global, chunk_rows, chunk_robots;
    state_chunk(out, &chunk_rows, &chunk_robots);
    hsize_t rows = (hsize_t)out->kept + chunk_rows; /* the rows, and a partly filled chunk */
    double growth = (double)rows * (double)robots * out->columns * sizeof(double) +
                    (double)((hsize_t)out->kept + TIME_CHUNK) * sizeof(double) + METADATA_SLACK;
    struct rlimit limit;
    if (getrlimit(RLIMIT_FSIZE, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY &&
        (double)info.st_size + growth > (double)limit.rlim_cur) {
        errno = EFBIG;
        return -1;
    }
#ifdef __linux__
    int fd = open(out->path, O_WRONLY);
    if (fd < 0) return -1;
    int reserved = fallocate(fd, FALLOC_FL_KEEP_SIZE, info.st_size, (off_t)growth);
    int error = errno;
    close(fd);
    if (reserved != 0 && error != EOPNOTSUPP && error != ENOSYS) {
        errno = error;
        return -1;
    }
#endif
    return 0;
}

int output_hdf5_flush(output_hdf5 *out)
{
    if (out->kept > 0 && !out->failed && !out->stopped) {
        errno = 0;
        int room = out->is_root ? check_room(out) : 0;
        if (agree_step(out, room, room == 0 ? 0 : errno) != 0) {
            out->kept = 0;
            return -1;
        }
    }
    if (out->kept > 0 && !out->failed && !out->stopped && write_kept(out) == 0)
        out->rows_on_disk += (hsize_t)out->kept;
    out->kept = 0;
    return out->failed || out->stopped ? -1 : 0;
}

bool output_hdf5_failed(const output_hdf5 *out) { return out->failed || out->stopped; }

/* ------------------------------------------------------------------------------------ */
/* The XDMF view                                                                         */
/* ------------------------------------------------------------------------------------ */

/* A virtual (N, 3) dataset of row k of /state: every other column from column (2 of them
 * then zeros; 3 of a 3-D run's 6 columns). */
static int create_view(hid_t group, const char *name, hsize_t k, hsize_t n, int column, int columns)
{
    hsize_t dims[2] = {n, 3}, taken = (hsize_t)columns / 2;
    hid_t space = H5Screate_simple(2, dims, NULL);
    hsize_t state_dims[3] = {k + 1, n, (hsize_t)columns};
    hid_t source = H5Screate_simple(3, state_dims, NULL);
    hsize_t start[3] = {k, 0, (hsize_t)column}, stride[3] = {1, 1, 2}, count[3] = {1, n, taken};
    H5Sselect_hyperslab(source, H5S_SELECT_SET, start, stride, count, NULL);
    hsize_t vstart[2] = {0, 0}, vcount[2] = {n, taken};
    H5Sselect_hyperslab(space, H5S_SELECT_SET, vstart, NULL, vcount, NULL);
    hid_t create = untimed(H5P_DATASET_CREATE);
    double zero = 0;
    H5Pset_fill_value(create, H5T_NATIVE_DOUBLE, &zero);
    int status = H5Pset_virtual(create, space, ".", "/state", source) < 0 ? -1 : 0;
    H5Sselect_all(space);
    hid_t set = H5Dcreate2(group, name, H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, create, H5P_DEFAULT);
    if (set < 0) status = -1;
    else H5Dclose(set);
    H5Pclose(create);
    H5Sclose(source);
    H5Sclose(space);
    return status;
}

static int write_xdmf_file(const output_hdf5 *out, const double *times)
{
    FILE *xdmf = fopen(out->xdmf_path, "w");
    if (!xdmf) return -1;
    const char *h5 = "trajectory.h5";
    apf_index n = out->n_global;
    fprintf(xdmf, "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n  <Domain>\n"
                  "    <Grid Name=\"robots\" GridType=\"Collection\" CollectionType=\"Temporal\">\n");
    for (hsize_t k = 0; k < out->rows_on_disk; ++k) {
        fprintf(xdmf,
                "      <Grid Name=\"row %llu\" GridType=\"Uniform\">\n        <Time Value=\"%.17g\"/>\n"
                "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"%" PRId64 "\" NodesPerElement=\"1\">\n"
                "          <DataItem Dimensions=\"%" PRId64 " 1\" NumberType=\"Int\" Precision=\"8\" "
                "Format=\"HDF\">%s:/xdmf/vertices</DataItem>\n        </Topology>\n"
                "        <Geometry GeometryType=\"XYZ\">\n"
                "          <DataItem Dimensions=\"%" PRId64 " 3\" NumberType=\"Float\" Precision=\"8\" "
                "Format=\"HDF\">%s:/xdmf/position/%llu</DataItem>\n        </Geometry>\n",
                (unsigned long long)k, times[k], n, n, h5, n, h5, (unsigned long long)k);
        const char *attributes[2] = {"velocity", "position"};
        for (int a = 0; a < 2; ++a) /* a unicycle's "velocity" view holds (heading, 0, 0): named so */
            fprintf(xdmf,
                    "        <Attribute Name=\"%s\" AttributeType=\"Vector\" Center=\"Node\">\n"
                    "          <DataItem Dimensions=\"%" PRId64 " 3\" NumberType=\"Float\" Precision=\"8\" "
                    "Format=\"HDF\">%s:/xdmf/%s/%llu</DataItem>\n        </Attribute>\n",
                    a == 0 && out->unicycle ? "heading" : attributes[a], n, h5, attributes[a], (unsigned long long)k);
        fputs("      </Grid>\n", xdmf);
    }
    fputs("    </Grid>\n  </Domain>\n</Xdmf>\n", xdmf);
    int failed = ferror(xdmf);
    return fclose(xdmf) != 0 || failed ? -1 : 0;
}

/* Rank 0, on a serial handle after the parallel file is closed. */
static int write_xdmf(output_hdf5 *out)
{
    hid_t file = H5Fopen(out->path, H5F_ACC_RDWR, H5P_DEFAULT);
    if (file < 0) return -1;
    hsize_t n = (hsize_t)out->n_global, rows = out->rows_on_disk;
    double *times = malloc((size_t)(rows > 0 ? rows : 1) * sizeof *times);
    int64_t *vertices = malloc((size_t)n * sizeof *vertices);
    int status = times && vertices ? 0 : -1;
    hid_t group = create_group(file, "xdmf");
    hid_t position = create_group(group, "position");
    hid_t velocity = create_group(group, "velocity");
    if (group < 0 || position < 0 || velocity < 0) status = -1;
    if (status == 0) {
        for (hsize_t i = 0; i < n; ++i)
            vertices[i] = (int64_t)i;
        hsize_t dims[2] = {n, 1};
        status |= write_dataset(group, "vertices", H5T_NATIVE_INT64, 2, dims, vertices);
        hid_t set = H5Dopen2(file, "time", H5P_DEFAULT);
        if (set < 0 || (rows > 0 && H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, times) < 0))
            status = -1;
        if (set >= 0) H5Dclose(set);
        char name[32];
        for (hsize_t k = 0; k < rows && status == 0; ++k) {
            /* a signal now (mpirun SIGKILLs a second later) must not find the file open
             * in the middle of its metadata: the views stop, the file closes whole */
            if (k % 64 == 0 && out->interrupted && out->interrupted()) {
                out->views_interrupted = true;
                break;
            }
            snprintf(name, sizeof name, "%llu", (unsigned long long)k);
            status |= create_view(position, name, k, n, 0, out->columns) |
                      create_view(velocity, name, k, n, 1, out->columns);
        }
    }
    if (velocity >= 0) H5Gclose(velocity);
    if (position >= 0) H5Gclose(position);
    if (group >= 0) H5Gclose(group);
    if (H5Fclose(file) < 0) status = -1;
    if (status == 0 && !out->views_interrupted) status = write_xdmf_file(out, times);
    free(times);
    free(vertices);
    return status;
}

int output_hdf5_close(output_hdf5 *out)
{
    if (!out || out->closed) return out && out->failed ? -1 : 0;
    if (out->file >= 0) output_hdf5_flush(out);
    if (out->transfer >= 0) H5Pclose(out->transfer);
    if (out->time_set >= 0) H5Dclose(out->time_set);
    if (out->state_set >= 0) H5Dclose(out->state_set);
    bool opened = out->file >= 0;
    errno = 0;
    /* after a failed block the close may fail too: the block's failure is what is reported */
    if (opened && H5Fclose(out->file) < 0 && !out->stopped) fail(out, out->path, "closing the file failed", errno);
    out->file = out->time_set = out->state_set = out->transfer = H5I_INVALID_HID;
    out->closed = true;
    /* no view of a file a write failed on (the disk is full, or the file is cut) */
    if (opened && out->is_root && !out->failed && !out->stopped && !out->skip_views) {
        errno = 0;
        H5Eclear2(H5E_DEFAULT);
        if (write_xdmf(out) != 0) {
            fail(out, out->xdmf_path, "writing the XDMF view failed", errno);
            remove(out->xdmf_path); /* a cut XDMF file is no view */
        }
        if (out->views_interrupted)
            fprintf(diagnostics_stream(),
                    "apfsim: note: a signal came while the XDMF view was written: %s is complete and closed, "
                    "%s was not written\n",
                    out->path, out->xdmf_path);
    }
    return out->failed ? -1 : 0;
}

void output_hdf5_destroy(output_hdf5 *out)
{
    if (!out) return;
    free(out->runs);
    free(out->slot);
    free(out->times);
    free(out->rows);
    free(out);
}

const char *output_hdf5_error(const output_hdf5 *out) { return out->error; }
void output_hdf5_skip_views(output_hdf5 *out) { out->skip_views = true; }
void output_hdf5_on_interrupt(output_hdf5 *out, int (*interrupted)(void)) { out->interrupted = interrupted; }
bool output_hdf5_views_interrupted(const output_hdf5 *out) { return out->views_interrupted; }
long output_hdf5_rows(const output_hdf5 *out) { return (long)(out->rows_on_disk + (hsize_t)out->kept); }

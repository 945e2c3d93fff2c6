/* Drives the HDF5 writer alone, on any rank count: robot i is owned by rank i mod size (so
 * each rank's robots are not contiguous), and row k holds the closed-form state
 *     x = i + t, y = -i + 2 t, vx = 1000 + i, vy = k
 * at t = 0.5 k, which check_hdf5.py verifies with h5py and meshio.
 * Usage: hdf5_writer CONFIG OUTPUT_DIR ROWS */
#include "config/config.h"
#include "parallel/exchange.h"
#include "io/output_hdf5.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

int main(int argc, char **argv)
{
    if (exchange_start(&argc, &argv) != 0 || argc != 4) return 2;
    int rank = exchange_rank(exchange_world()), size = exchange_size(exchange_world()), status = 1;
    apf_params params;
    diagnostics diag;
    diagnostics_init(&diag);
    if (config_load(argv[1], NULL, 0, &params, &diag) != 0) goto done;
    snprintf(params.output_dir, sizeof params.output_dir, "%s", argv[2]);
    for (char *slash = argv[2] + 1; (slash = strchr(slash, '/')) != NULL; ++slash) {
        *slash = '\0';
        mkdir(argv[2], 0777);
        *slash = '/';
    }
    mkdir(argv[2], 0777);
    long rows = strtol(argv[3], NULL, 10);
    int n = params.n_robots, count = 0;
    apf_index *global_of = malloc((size_t)n * sizeof *global_of);
    double *y = malloc((size_t)n * 4 * sizeof *y);
    double *rest = calloc((size_t)params.n_edges + 1, sizeof *rest);
    for (int i = rank; i < n; i += size)
        global_of[count++] = i;
    for (int e = 0; e < params.n_edges; ++e)
        rest[e] = 1.0 + e;
    /* this rank's share: its robots' masses, and the edges whose first end it owns (its
     * part, ends as local indices; here local index = global index) */
    apf_index *identity = malloc((size_t)n * sizeof *identity);
    double *mass = malloc((size_t)n * sizeof *mass);
    formation_edge *edge = calloc((size_t)params.n_edges + 1, sizeof *edge);
    apf_index *edge_global = calloc((size_t)params.n_edges + 1, sizeof *edge_global);
    /* every edge of the part is counted: its first ends all count as owned */
    formation_part part = {.edge = edge, .global = edge_global, .owned_first = 0, .owned_end = n};
    for (int i = 0; i < n; ++i)
        identity[i] = i;
    for (int l = 0; l < count; ++l)
        mass[l] = params.robots[global_of[l]].mass;
    for (int e = 0; e < params.n_edges; ++e)
        if (params.edges[e][0] % size == rank) {
            edge[part.n_edges] = (formation_edge){params.edges[e][0], params.edges[e][1], rest[e]};
            edge_global[part.n_edges++] = e;
        }
    output_hdf5_share share = {.mass = mass, .n_edges = params.n_edges, .part = &part, .global = identity};
    output_hdf5 *out = output_hdf5_open(exchange_world(), &params, &share, global_of, count, -1, &diag);
    if (out) {
        for (long k = 0; k < rows; ++k) {
            double t = 0.5 * (double)k;
            for (int l = 0; l < count; ++l) {
                apf_index i = global_of[l];
                y[4 * l] = i + t;
                y[4 * l + 1] = -i + 2 * t;
                y[4 * l + 2] = 1000 + i;
                y[4 * l + 3] = (double)k;
            }
            output_hdf5_row(out, t, y);
        }
        status = output_hdf5_close(out) == 0 ? 0 : 1;
        if (status) fprintf(stderr, "hdf5_writer: %s\n", output_hdf5_error(out));
        output_hdf5_destroy(out);
    }
    free(global_of);
    free(y);
    free(rest);
    free(identity);
    free(mass);
    free(edge);
    free(edge_global);
    params_destroy(&params);
done:
    if (diag.count) diagnostics_print(&diag, stderr);
    diagnostics_destroy(&diag);
    exchange_stop();
    return status;
}

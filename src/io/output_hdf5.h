/* The HDF5 run file DIR/trajectory.h5 and its XDMF companion DIR/trajectory.xdmf
 * (simulation.output_format = "hdf5"; layout and guarantees: docs/output.md).
 *
 * All ranks write /state together through parallel HDF5 (MPI-IO, collective hyperslab
 * writes): each rank its own robots' columns, rows kept in memory and appended in blocks
 * (the dataset is extended once per block, not once per row). The static metadata and,
 * at the end, the XDMF view are written by rank 0 alone on a serial handle, so that no
 * collective metadata operation runs per output row. */
#ifndef APFSIM_OUTPUT_HDF5_H
#define APFSIM_OUTPUT_HDF5_H

#include "base/diagnostics.h"
#include "base/params.h"
#include "model/formation.h"
#include "parallel/exchange.h"

#include <stdbool.h>

typedef struct output_hdf5 output_hdf5;

/* What this rank writes of /robots and /formation: its robots' masses (in the order of
 * global_of) and the edges of its formation part that it counts (each edge counted by one
 * rank), each at its global index: no rank holds every robot or edge. */
typedef struct output_hdf5_share {
    const double *mass;         /* per robot of global_of */
    apf_index n_edges;          /* the formation's edges, over all ranks */
    const formation_part *part; /* this rank's edges (increasing global edge order) */
    const apf_index *global;    /* global robot index of each local index of part's ends */
} output_hdf5_share;

/* Collective. Creates DIR/trajectory.h5 with the run's metadata (rank 0), then opens it on
 * every rank for the rows of its robots (global_of: the global index of each of the
 * count robots, in the order of the states given to output_hdf5_row). Returns the
 * writer, or NULL with the problem in diag (on the rank that saw it; the caller agrees). */
output_hdf5 *output_hdf5_open(const apf_comm *comm, const apf_params *params, const output_hdf5_share *share,
                              const apf_index *global_of, int count, long resume_rows, diagnostics *diag);
/* Collective (every rank at the same rows). One row of the owned states y (4 doubles per
 * robot, x y vx vy) at time t; written when the kept block is full. */
void output_hdf5_row(output_hdf5 *out, double t, const double *y);
/* Collective. Writes the kept rows and flushes the file. Returns 0, or -1 if a write
 * failed (now or before; the message is in output_hdf5_error). */
int output_hdf5_flush(output_hdf5 *out);
/* Whether a write failed on some rank (every rank then stops writing; the lowest rank
 * that failed itself holds the message and returns -1 from output_hdf5_close). */
bool output_hdf5_failed(const output_hdf5 *out);
/* Collective. Flushes, closes and (rank 0) writes the XDMF view. Returns 0 or -1 (the
 * message in output_hdf5_error). Safe to call twice. */
int output_hdf5_close(output_hdf5 *out);
void output_hdf5_destroy(output_hdf5 *out);
/* The first failure, or "" (for the caller's one message). */
const char *output_hdf5_error(const output_hdf5 *out);
/* The close writes no /xdmf views and no XDMF file (a clean stop on a signal, which has a
 * second before mpirun's SIGKILL; a 2000-row view takes about that): the restart writes
 * them for every row. */
void output_hdf5_skip_views(output_hdf5 *out);
/* The close's view writing asks interrupted() every 64 rows and stops when it is non-zero
 * (a signal after the time loop's last agreement): trajectory.h5 is then closed whole,
 * with a partial /xdmf group and no XDMF file (output_hdf5_views_interrupted). */
void output_hdf5_on_interrupt(output_hdf5 *out, int (*interrupted)(void));
bool output_hdf5_views_interrupted(const output_hdf5 *out);
long output_hdf5_rows(const output_hdf5 *out);

#endif

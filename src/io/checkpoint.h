/* Checkpoint files (format and guarantees: docs/output.md, "Checkpoints").
 *
 * A checkpoint holds what the run needs to continue exactly from a step: every robot's
 * state in global order, the rows written so far, the metrics so far, the integrator's
 * counters, each writing rank's energy-budget state, and the digest of the configuration
 * that ran. Every rank writes its share into the one file (MPI-IO through exchange.h:
 * its owned robots' states at their global offsets, its budget state; rank 0 the header
 * and the configuration), DIR/checkpoint.bin.tmp, made durable, then renamed by rank 0
 * onto DIR/checkpoint.bin (then the directory is fsynced), so that DIR/checkpoint.bin is
 * always a whole checkpoint. The file is in global order: a restart on any number of
 * ranks reads it, each rank only its own robots' states. */
#ifndef APFSIM_CHECKPOINT_H
#define APFSIM_CHECKPOINT_H

#include "base/diagnostics.h"
#include "base/params.h"
#include "parallel/exchange.h"

#include <stdint.h>

enum { CHECKPOINT_METRICS = 3, CHECKPOINT_STATS = 6 };

typedef struct checkpoint {
    long step;                            /* the step reached; t = params_time(step) */
    double t;
    apf_index n_robots;
    long rows;                            /* data rows written per robot (text or HDF5) */
    long budget_rows;                     /* rows of diagnostics.dat */
    double metrics[CHECKPOINT_METRICS];   /* max edge error, min obstacle and workspace clearance */
    apf_index metrics_at[CHECKPOINT_METRICS][2]; /* the edge or robot, the step */
    long stats[CHECKPOINT_STATS];         /* integrator_stats, in its order */
    long n_ranks;                         /* ranks of the run that wrote it */
    long blob_doubles;                    /* per-rank energy-budget state length */
    double *blobs;                        /* read: n_ranks x blob_doubles; owned */
    /* read: where the states are and their checksum, for checkpoint_read_states */
    char path[APF_PATH_MAX + 32];
    long states_at;
    uint64_t states_sum;
} checkpoint;

/* One rank's share: its owned robots (global indices increasing) and their states. */
typedef struct checkpoint_share {
    int count;
    const apf_index *global; /* count global indices, increasing */
    double *states;      /* count x 4 (x, y, vx, vy), in that order: written, or read into */
    const double *blob;  /* blob_doubles of this rank's energy-budget state (writing) */
} checkpoint_share;

/* FNV-1a 64 of the configuration as it bears on the results: the resolved text without
 * the keys that do not (output directory, checkpoint interval, exchange, stability). */
uint64_t checkpoint_config_digest(const apf_params *params);
/* DIR/checkpoint.bin. */
void checkpoint_path(const apf_params *params, char *path, size_t size);
/* Collective. Writes ck (the same on every rank; its blobs unused) and every rank's share
 * atomically to DIR/checkpoint.bin. Returns 0; or -1, on the ranks that failed, with the
 * file and the OS (MPI) error in diag: every rank stops at the same point, the others
 * return 0 and the caller agrees. */
int checkpoint_write(const apf_comm *comm, const apf_params *params, const checkpoint *ck,
                     const checkpoint_share *share, diagnostics *diag);
/* Reads path's header, budget states and configuration (no states: every rank can, on
 * its own) and checks them against params (format, checksum, length, configuration
 * digest, robot count). Returns 0, or -1 with what is wrong in diag (ck then holds
 * nothing to free). */
int checkpoint_read(const char *path, const apf_params *params, checkpoint *ck, diagnostics *diag);
/* Collective, after checkpoint_read: each rank's share of the states, read at their
 * global offsets, and the states' checksum checked over all ranks. Returns 0, or -1 with
 * the problem in diag on the rank that reports it (rank 0 for a checksum; the others
 * return 0, the caller agrees). */
int checkpoint_read_states(const apf_comm *comm, const checkpoint *ck, checkpoint_share *share,
                           diagnostics *diag);
/* The configuration stored in the checkpoint at path (the resolved settings that bear on
 * the results: no output directory, checkpoint interval, exchange or stability setting),
 * format and checksum checked: a NUL-terminated text to free, or NULL with the problem in
 * diag. --restart without CONFIG reads the run from it. */
char *checkpoint_read_config(const char *path, diagnostics *diag);
void checkpoint_destroy(checkpoint *ck);

#endif

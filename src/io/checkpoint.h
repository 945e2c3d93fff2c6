/* Checkpoint files (format and guarantees: docs/output.md, "Checkpoints").
 *
 * A checkpoint holds what the run needs to continue exactly from a step: every robot's
 * state in global order, the rows written so far, the metrics so far, the integrator's
 * counters, each writing rank's energy-budget state, and the digest of the configuration
 * that ran. It is written by rank 0 to DIR/checkpoint.bin.tmp, fsynced and renamed onto
 * DIR/checkpoint.bin (then the directory is fsynced), so that DIR/checkpoint.bin is always
 * a whole checkpoint. No MPI here: the caller gathers the states. */
#ifndef APFSIM_CHECKPOINT_H
#define APFSIM_CHECKPOINT_H

#include "base/diagnostics.h"
#include "base/params.h"

#include <stdint.h>

enum { CHECKPOINT_METRICS = 3, CHECKPOINT_STATS = 6 };

typedef struct checkpoint {
    long step;                            /* the step reached; t = params_time(step) */
    double t;
    long n_robots;
    long rows;                            /* data rows written per robot (text or HDF5) */
    long budget_rows;                     /* rows of diagnostics.dat */
    double metrics[CHECKPOINT_METRICS];   /* max edge error, min obstacle and workspace clearance */
    long metrics_at[CHECKPOINT_METRICS][2];
    long stats[CHECKPOINT_STATS];         /* integrator_stats, in its order */
    double *states;                       /* n_robots x 4 (x, y, vx, vy), global order; owned */
    long n_ranks;                         /* ranks of the run that wrote it */
    long blob_doubles;                    /* per-rank energy-budget state length */
    double *blobs;                        /* n_ranks x blob_doubles; owned */
} checkpoint;

/* FNV-1a 64 of the configuration as it bears on the results: the resolved text without
 * the keys that do not (output directory, checkpoint interval, exchange, stability). */
uint64_t checkpoint_config_digest(const apf_params *params);
/* DIR/checkpoint.bin. */
void checkpoint_path(const apf_params *params, char *path, size_t size);
/* Writes ck atomically to DIR/checkpoint.bin. Returns 0, or -1 with the file and the OS
 * error in diag. */
int checkpoint_write(const apf_params *params, const checkpoint *ck, diagnostics *diag);
/* Reads path and checks it against params (its format, checksum, length, configuration
 * digest, robot count). Returns 0, or -1 with what is wrong in diag (ck then holds
 * nothing to free). */
int checkpoint_read(const char *path, const apf_params *params, checkpoint *ck, diagnostics *diag);
/* The configuration stored in the checkpoint at path (the resolved settings that bear on
 * the results: no output directory, checkpoint interval, exchange or stability setting),
 * format and checksum checked: a NUL-terminated text to free, or NULL with the problem in
 * diag. --restart without CONFIG reads the run from it. */
char *checkpoint_read_config(const char *path, diagnostics *diag);
void checkpoint_destroy(checkpoint *ck);

#endif

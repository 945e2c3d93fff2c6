/* Checkpoint files (format and guarantees: docs/output.md, "Checkpoints").
 *
 * A checkpoint holds what the run needs to continue exactly from a step: its header (the
 * step, t, the robots, the writing run's ranks), the sections of the parts of the run
 * that keep restart data (the output's rows, the checks' metrics, the energy budget's
 * per-rank states, the integrator's counts: each part packs and unpacks its own, by
 * name), the configuration that ran, and every robot's state in global order. Every rank
 * writes its share into the one file (MPI-IO through exchange.h: its owned robots' states
 * at their global offsets, its copy of a per-rank section; rank 0 the header, the
 * one-copy sections and the configuration), DIR/checkpoint.bin.tmp, made durable, then
 * renamed by rank 0 onto DIR/checkpoint.bin (then the directory is fsynced), so that
 * DIR/checkpoint.bin is always a whole checkpoint. The file is in global order: a restart
 * on any number of ranks reads it, each rank only its own robots' states. */
#ifndef APFSIM_CHECKPOINT_H
#define APFSIM_CHECKPOINT_H

#include "base/diagnostics.h"
#include "base/params.h"
#include "parallel/exchange.h"

#include <stdbool.h>
#include <stdint.h>

enum { CHECKPOINT_NAME_MAX = 16, CHECKPOINT_SECTIONS_MAX = 16 };

/* A section's bytes in a checkpoint: one copy, or one per rank of the run that wrote it
 * (copy r at bytes + r size). */
typedef struct checkpoint_data {
    const unsigned char *bytes;
    long size;   /* bytes per copy, a multiple of 8 */
    long copies; /* 1, or the writing run's ranks */
} checkpoint_data;

/* A part of the run that keeps restart data, registered once with its owner (the run's
 * sim_add_section): its name in the file, its size, how it packs its state and takes it
 * back. Numbers are packed as 8-byte words (int64, float64; checkpoint_put, _get). */
typedef struct checkpoint_section {
    const char *name; /* at most CHECKPOINT_NAME_MAX - 1 characters */
    long size;        /* bytes per copy, a multiple of 8, the same on every rank */
    bool per_rank;    /* every rank writes its own copy (else rank 0 writes the one copy) */
    /* Fills out[size] with the owner's state at the checkpoint. Collective: every rank
     * calls the sections' packs in their order (a pack may reduce over the ranks). */
    void (*pack)(void *owner, unsigned char *out);
    /* Takes the state back from data (checked: its size and copies are the section's;
     * rank of ranks: this run's). Returns 0, or -1 with the problem in diag. */
    int (*unpack)(void *owner, const checkpoint_data *data, int rank, int ranks, diagnostics *diag);
} checkpoint_section;

/* One section's bytes to write: this rank's copy (per_rank) or the one copy (rank 0's is
 * written). */
typedef struct checkpoint_piece {
    const checkpoint_section *section;
    const unsigned char *bytes; /* section->size bytes */
} checkpoint_piece;

/* What the header says, and what a restart read. */
typedef struct checkpoint {
    long step; /* the step reached; t = params_time(step) */
    double t;
    apf_index n_robots;
    long n_ranks; /* ranks of the run that wrote it */
    /* read: the sections, their bytes in head (owned) */
    int n_sections;
    char names[CHECKPOINT_SECTIONS_MAX][CHECKPOINT_NAME_MAX];
    checkpoint_data data[CHECKPOINT_SECTIONS_MAX];
    unsigned char *head;
    /* read: where the states are and their checksum, for checkpoint_read_states */
    char path[APF_PATH_MAX + 32];
    long states_at;
    long robot_bytes; /* of a robot's state: 32, or 48 in 3-D */
    uint64_t states_sum;
} checkpoint;

/* One rank's share: its owned robots (global indices increasing) and their states. */
typedef struct checkpoint_share {
    int count;
    const apf_index *global; /* count global indices, increasing */
    double *states;          /* count x 4 (x, y, vx, vy), in that order: written, or read into */
    int stride;              /* doubles a robot: 0 or 4, or 6 in 3-D (x, y, z, vx, vy, vz) */
} checkpoint_share;

/* 8-byte words of a section: value at word k of bytes. */
void checkpoint_put_long(unsigned char *bytes, long k, int64_t value);
void checkpoint_put_double(unsigned char *bytes, long k, double value);
int64_t checkpoint_get_long(const unsigned char *bytes, long k);
double checkpoint_get_double(const unsigned char *bytes, long k);

/* FNV-1a 64 of the configuration as it bears on the results: the resolved text without
 * the keys that do not (output directory, checkpoint interval, exchange, stability). */
uint64_t checkpoint_config_digest(const apf_params *params);
/* DIR/checkpoint.bin. */
void checkpoint_path(const apf_params *params, char *path, size_t size);
/* Collective. Writes the header of ck (step, t, n_robots, n_ranks: the same on every
 * rank), the n pieces (the same sections in the same order on every rank) and every
 * rank's share atomically to DIR/checkpoint.bin. Returns 0; or -1, on the ranks that
 * failed, with the file and the OS (MPI) error in diag: every rank stops at the same
 * point, the others return 0 and the caller agrees. */
int checkpoint_write(const apf_comm *comm, const apf_params *params, const checkpoint *ck,
                     const checkpoint_piece *pieces, int n, const checkpoint_share *share, diagnostics *diag);
/* Reads path's header, sections and configuration (no states: every rank can, on its
 * own) and checks them against params (format, checksum, length, configuration digest,
 * robot count: a spread file layout's counted first). Returns 0, or -1 with
 * what is wrong in diag (ck then holds nothing to free). */
int checkpoint_read(const char *path, const apf_params *params, checkpoint *ck, diagnostics *diag);
/* The section named section->name of a checkpoint read, checked against section (its
 * size, and its copies: 1, or the writing run's ranks for a per-rank one): 0 with *data
 * set, or -1 with the problem in diag. */
int checkpoint_find(const checkpoint *ck, const checkpoint_section *section, checkpoint_data *data,
                    diagnostics *diag);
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

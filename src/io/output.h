/* Per-robot data files Robot<name>.dat and the resolved configuration run.cfg
 * (format: docs/output.md). Each rank writes its own robots' files.
 *
 * No file stays open: the rows of the owned robots are kept as raw states (32 bytes per
 * robot and row) and written at each flush, robot by robot, each file opened for
 * appending, written and closed; a flush happens once a second of wall time, when the
 * kept rows reach OUTPUT_KEEP_BYTES, and at the end. Files only ever get whole rows: a
 * write that fails (disk full, file size limit, ...) is cut back to the rows before it,
 * a file that did not get its header is removed, and nothing more is written after a
 * failure (output_failed). run.cfg is written through a temporary and a rename.
 * simulation.output_format = "none" writes no data files (run.cfg still). */
#ifndef APFSIM_OUTPUT_H
#define APFSIM_OUTPUT_H

#include "base/diagnostics.h"
#include "model/formation.h"
#include "io/output_hdf5.h"
#include "base/params.h"

#include <stdbool.h>

typedef struct output {
    output_hdf5 *hdf5;  /* output_format "hdf5": the shared file (collective calls); owned */
    int count;          /* the robots written by this rank */
    const apf_params *params; /* names, the directory; not owned (outlives the output) */
    apf_index *robots;  /* count: global index of each robot written; owned */
    int capacity;       /* rows kept at most between flushes */
    int kept;           /* rows kept now */
    double *times;      /* capacity: t of each kept row; owned */
    int stride;         /* doubles of a robot's state: 4, or 6 in 3-D (simulation.dimension) */
    double *rows;       /* capacity x count x stride: the owned states of each kept row; owned */
    char *text;         /* the formatting buffer; owned */
    double last_flush;  /* wall time of the last flush */
    long rows_written;  /* rows per robot so far (kept ones included) */
    bool failed;        /* a write failed */
    char error[APF_PATH_MAX + 256]; /* the first failure */
} output;

/* Before any rank writes (rank 0 alone; the caller makes the ranks agree): an earlier run
 * in params->output_dir (a run.cfg, a Robot*.dat, a trajectory.h5 file) is refused with
 * refuse_existing (a message naming --overwrite in diag, -1); with remove_existing that
 * run's files (run.cfg, Robot*.dat, trajectory.h5, trajectory.xdmf, diagnostics.dat,
 * robots.dat, edges.dat, summary.json, checkpoint.bin, checkpoint.bin.*, the *.tmp of
 * run.cfg, robots.dat, edges.dat) are removed and nothing else; remove_existing wins over
 * refuse_existing. With neither (--restart: the directory holds the run being continued)
 * nothing is looked at. A directory that does not exist is fine (output_open makes it).
 * Returns 0, or -1 with the problem in diag. */
int output_prepare_directory(const apf_params *params, bool refuse_existing, bool remove_existing,
                             diagnostics *diag);
/* Creates the output directory (and its parents; not for a run without files, whose
 * output_format is "none") and, for text output, writes the headers
 * of the owned robots' files (global_of: global index of each owned robot; share: what
 * this rank writes of HDF5's /robots and /formation). With
 * resume_rows >= 0 (a restart) the files are continued instead: cut back to their header
 * and first resume_rows rows. Returns 0, or -1 with the problem in diag. */
int output_open(output *out, const apf_comm *comm, const apf_params *params, const output_hdf5_share *share, const apf_index *global_of, int count,
                long resume_rows, bool no_files, diagnostics *diag);
/* One row (t x vx y vy; 3-D: t x vx y vy z vz) per owned robot from the owned states y
 * (4 doubles per robot; 3-D: 6, x y z vx vy vz). */
void output_rows(output *out, double t, const double *y);
/* Writes what is kept. Returns 0, or -1 if a write failed (now or before). */
int output_flush(output *out);
/* A write failed (text or HDF5; now or before): the run should stop. */
bool output_failed(const output *out);
/* Flushes and frees; safe to call twice. Returns 0, or -1 if a write failed. */
int output_close(output *out);

/* Writes <output_dir>/run.cfg (through run.cfg.tmp and a rename). Returns 0, or -1 with the
 * problem in diag. */
int output_write_config(const apf_params *params, diagnostics *diag);

#endif

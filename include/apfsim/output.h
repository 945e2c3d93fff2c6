/* Per-robot data files Robot<name>.dat and the resolved configuration run.cfg
 * (format: docs/output.md). Each rank writes its own robots' files. */
#ifndef APFSIM_OUTPUT_H
#define APFSIM_OUTPUT_H

#include "apfsim/diagnostics.h"
#include "apfsim/params.h"

#include <stdio.h>

typedef struct output {
    int first, count;  /* the robots written by this rank */
    FILE **files;      /* count; owned */
    char **buffers;    /* count stdio buffers; owned */
    double last_flush; /* wall time of the last flush */
    long rows;         /* rows written per robot */
} output;

/* Creates the output directory (and its parents) and opens the local robots' files with
 * their headers. Returns 0, or -1 with the problem in diag. */
int output_open(output *out, const apf_params *params, int first, int count, diagnostics *diag);
/* One row (t x vx y vy) per local robot from the local state; flushes once a second. */
void output_rows(output *out, double t, const double *y_local);
/* Flushes and closes; safe to call twice. Returns 0, or -1 if a write failed. */
int output_close(output *out);

/* Writes <output_dir>/run.cfg. Returns 0, or -1 with the problem in diag. */
int output_write_config(const apf_params *params, diagnostics *diag);

#endif

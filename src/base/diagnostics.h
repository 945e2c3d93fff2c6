/* A list of problems found while checking a run's input: every problem is collected
 * first, then all are printed together, so that a user fixes a config in one go. */
#ifndef APFSIM_DIAGNOSTICS_H
#define APFSIM_DIAGNOSTICS_H

#include <stdio.h>

typedef struct diagnostics {
    int count;
    int capacity;
    char **messages; /* count messages, each one line without its newline */
} diagnostics;

void diagnostics_init(diagnostics *diag);
void diagnostics_destroy(diagnostics *diag);
void diagnostics_add(diagnostics *diag, const char *format, ...) __attribute__((format(printf, 2, 3)));
/* "source:line: key: message" (or "source: key: message" when line <= 0): a problem of a
 * configuration file, where it is (the configuration layer and the generators report so). */
void diagnostics_add_at(diagnostics *diag, const char *source, int line, const char *key, const char *format, ...)
    __attribute__((format(printf, 5, 6)));
/* Prints every message on its own line, each prefixed with "apfsim: error: ". */
void diagnostics_print(const diagnostics *diag, FILE *stream);

/* The process-wide stream of the run's messages (errors, warnings, notes, the progress
 * line): stderr unless diagnostics_set_stream changed it. Every message of src/ goes to it,
 * so that a caller of the library (src/api) can capture them during its calls. */
FILE *diagnostics_stream(void);
/* Makes stream (NULL: stderr) the messages' stream; returns the one it replaces. Not
 * thread-safe: a process drives its runs from one thread (docs/api.md). */
FILE *diagnostics_set_stream(FILE *stream);

#endif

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
/* Prints every message on its own line, each prefixed with "apfsim: error: ". */
void diagnostics_print(const diagnostics *diag, FILE *stream);

#endif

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

#endif

/* Collected problem messages (see diagnostics.h). */
#include "apfsim/diagnostics.h"

#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

void diagnostics_init(diagnostics *diag) { memset(diag, 0, sizeof *diag); }

void diagnostics_destroy(diagnostics *diag)
{
    for (int i = 0; i < diag->count; ++i)
        free(diag->messages[i]);
    free(diag->messages);
    memset(diag, 0, sizeof *diag);
}

void diagnostics_add(diagnostics *diag, const char *format, ...)
{
    va_list args;
    va_start(args, format);
    int length = vsnprintf(NULL, 0, format, args);
    va_end(args);
    if (length < 0) return;

    if (diag->count == diag->capacity) {
        int capacity = diag->capacity ? 2 * diag->capacity : 8;
        char **grown = realloc(diag->messages, (size_t)capacity * sizeof *grown);
        if (!grown) return; /* out of memory: the message is lost, not the program */
        diag->messages = grown;
        diag->capacity = capacity;
    }
    char *message = malloc((size_t)length + 1);
    if (!message) return;
    va_start(args, format);
    vsnprintf(message, (size_t)length + 1, format, args);
    va_end(args);
    diag->messages[diag->count++] = message;
}

void diagnostics_print(const diagnostics *diag, FILE *stream)
{
    for (int i = 0; i < diag->count; ++i)
        fprintf(stream, "apfsim: error: %s\n", diag->messages[i]);
}

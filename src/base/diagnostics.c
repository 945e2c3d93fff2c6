/* Collected problem messages (see diagnostics.h). */
#include "base/diagnostics.h"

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

void diagnostics_add_at(diagnostics *diag, const char *source, int line, const char *key, const char *format, ...)
{
    char message[1024];
    va_list args;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    if (line > 0)
        diagnostics_add(diag, "%s:%d: %s: %s", source, line, key, message);
    else
        diagnostics_add(diag, "%s: %s: %s", source, key, message);
}

void diagnostics_print(const diagnostics *diag, FILE *stream)
{
    for (int i = 0; i < diag->count; ++i)
        fprintf(stream, "apfsim: error: %s\n", diag->messages[i]);
}

static FILE *message_stream; /* NULL: stderr (not a constant initializer in C) */

FILE *diagnostics_stream(void) { return message_stream ? message_stream : stderr; }

FILE *diagnostics_set_stream(FILE *stream)
{
    FILE *previous = diagnostics_stream();
    message_stream = stream;
    return previous;
}

/* A text that grows as it is written (printf-style), for files written whole at once
 * (summary.json, the sweep's tables). An allocation failure is kept, not reported: the
 * caller checks failed once at the end. */
#ifndef APFSIM_TEXT_BUFFER_H
#define APFSIM_TEXT_BUFFER_H

#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>

typedef struct text_buffer {
    char *data; /* NUL-terminated once anything was written; owned (free it) */
    size_t length, capacity;
    bool failed; /* out of memory, or a bad format: nothing more is written */
} text_buffer;

void text_put(text_buffer *t, const char *format, ...) __attribute__((format(printf, 2, 3)));
void text_vput(text_buffer *t, const char *format, va_list args) __attribute__((format(printf, 2, 0)));

#endif

/* A growing text (see text_buffer.h). */
#include "base/text_buffer.h"

#include <stdio.h>
#include <stdlib.h>

void text_vput(text_buffer *t, const char *format, va_list args)
{
    if (t->failed) return;
    va_list again;
    va_copy(again, args);
    int n = vsnprintf(NULL, 0, format, args);
    if (n < 0) {
        t->failed = true;
        va_end(again);
        return;
    }
    if (t->length + (size_t)n + 1 > t->capacity) {
        size_t capacity = t->capacity ? 2 * t->capacity : 4096;
        while (capacity < t->length + (size_t)n + 1)
            capacity *= 2;
        char *grown = realloc(t->data, capacity);
        if (!grown) {
            t->failed = true;
            va_end(again);
            return;
        }
        t->data = grown;
        t->capacity = capacity;
    }
    vsnprintf(t->data + t->length, t->capacity - t->length, format, again);
    va_end(again);
    t->length += (size_t)n;
}

void text_put(text_buffer *t, const char *format, ...)
{
    va_list args;
    va_start(args, format);
    text_vput(t, format, args);
    va_end(args);
}

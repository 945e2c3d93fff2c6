/* libFuzzer target for the configuration loader and checker (config_load_text), fed from
 * memory. Built with clang -fsanitize=fuzzer,address,undefined (APFSIM_FUZZ).
 *
 * Input: the configuration text, then optionally up to MAX_OVERRIDES "--set" values, each
 * after a NUL byte ("text\0simulation.steps=5\0robots[0].mass=2"). The seeds are the shipped
 * configs (no NUL); the mutator and the dictionary (config.dict) make the rest.
 *
 * Besides crashes, leaks and undefined behaviour, two properties abort (and so are reported):
 * - a rejected input has at least one message, an accepted one none;
 * - an accepted configuration's resolved echo (config_write_resolved, what --check prints
 *   and run.cfg holds) loads again and echoes to the same text. */
#define _POSIX_C_SOURCE 200809L
#include "config/config.h"

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { MAX_OVERRIDES = 8 };

static void fail(const char *what, const char *text, const diagnostics *diag)
{
    fprintf(stderr, "fuzz_config: %s\n--- text ---\n%s\n--- messages ---\n", what, text ? text : "");
    if (diag) diagnostics_print(diag, stderr);
    abort();
}

/* The resolved echo of params as a malloc'd string. */
static char *resolved_text(const apf_params *params)
{
    char *buffer = NULL;
    size_t size = 0;
    FILE *stream = open_memstream(&buffer, &size);
    if (!stream) abort();
    config_write_resolved(stream, params);
    if (fclose(stream) != 0) abort();
    return buffer;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    /* a NUL-terminated copy; the NULs inside split it into the text and the overrides */
    char *copy = malloc(size + 1);
    if (!copy) return 0;
    memcpy(copy, data, size);
    copy[size] = '\0';
    const char *overrides[MAX_OVERRIDES];
    int n_overrides = 0;
    for (size_t i = 0; i < size && n_overrides < MAX_OVERRIDES; ++i)
        if (copy[i] == '\0') overrides[n_overrides++] = copy + i + 1;

    apf_params params;
    diagnostics diag;
    diagnostics_init(&diag);
    int status = config_load_text(copy, "fuzz.cfg", overrides, n_overrides, &params, &diag);
    if (status != 0 && diag.count == 0) fail("rejected without a message", copy, &diag);
    if (status == 0 && diag.count != 0) fail("accepted with messages", copy, &diag);

    if (status == 0) {
        char *first = resolved_text(&params);
        apf_params again;
        diagnostics reread;
        diagnostics_init(&reread);
        if (config_load_text(first, "resolved.cfg", NULL, 0, &again, &reread) != 0)
            fail("the resolved configuration does not load again", first, &reread);
        char *second = resolved_text(&again);
        /* the first line names the file it was read from: compare from the second on */
        const char *body1 = strchr(first, '\n'), *body2 = strchr(second, '\n');
        if (!body1 || !body2 || strcmp(body1, body2) != 0)
            fail("the resolved echo is not a fixed point", first, NULL);
        free(second);
        free(first);
        params_destroy(&again);
        diagnostics_destroy(&reread);
    }
    params_destroy(&params);
    diagnostics_destroy(&diag);
    free(copy);
    return 0;
}

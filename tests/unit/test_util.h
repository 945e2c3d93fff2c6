/* Helpers shared by the unit tests: a config from a string, a reproducible random
 * number generator. */
#ifndef APFSIM_TEST_UTIL_H
#define APFSIM_TEST_UTIL_H

#include "config/config.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

/* Writes text to a temporary file and loads it; exits on failure (a test bug). */
static inline void load_config_text(const char *text, apf_params *params)
{
    char path[] = "/tmp/apfsim_test_XXXXXX";
    int fd = mkstemp(path);
    FILE *file = fd >= 0 ? fdopen(fd, "w") : NULL;
    if (!file) {
        perror("mkstemp");
        exit(2);
    }
    fputs(text, file);
    fclose(file);
    diagnostics diag;
    diagnostics_init(&diag);
    if (config_load(path, NULL, 0, params, &diag) != 0) {
        diagnostics_print(&diag, stderr);
        exit(2);
    }
    diagnostics_destroy(&diag);
    remove(path);
}

#define TEST_PI 3.14159265358979323846

/* xorshift64*: the same numbers on every machine. */
static uint64_t test_random_state = 0x9E3779B97F4A7C15ull;
static inline double test_uniform(double low, double high)
{
    test_random_state ^= test_random_state >> 12;
    test_random_state ^= test_random_state << 25;
    test_random_state ^= test_random_state >> 27;
    uint64_t bits = test_random_state * 0x2545F4914F6CDD1Dull;
    return low + (high - low) * (double)(bits >> 11) * (1.0 / 9007199254740992.0);
}

#endif

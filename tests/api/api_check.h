/* The API tests' check: a failed condition counted and named on stderr with the rank. */
#ifndef APFSIM_TESTS_API_CHECK_H
#define APFSIM_TESTS_API_CHECK_H

#include <stdio.h>

static int failures, rank;

static void check(const char *what, int ok)
{
    if (!ok) {
        ++failures;
        fprintf(stderr, "rank %d: FAIL: %s\n", rank, what);
    }
}

#endif

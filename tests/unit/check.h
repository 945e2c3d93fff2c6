/* A tiny test harness: check(condition, "what", ...) records a failure with its
 * message; check_report() prints the tally and gives the exit status for ctest. */
#ifndef APFSIM_TEST_CHECK_H
#define APFSIM_TEST_CHECK_H

#include <stdarg.h>
#include <stdio.h>

static int check_failures = 0;
static int check_count = 0;

__attribute__((format(printf, 2, 3))) static int check(int condition, const char *format, ...)
{
    ++check_count;
    if (!condition) {
        ++check_failures;
        va_list args;
        va_start(args, format);
        fputs("FAIL: ", stdout);
        vprintf(format, args);
        fputc('\n', stdout);
        va_end(args);
    }
    return condition;
}

static int check_report(const char *suite)
{
    printf("%s: %d passed, %d failed\n", suite, check_count - check_failures, check_failures);
    return check_failures ? 1 : 0;
}

#endif

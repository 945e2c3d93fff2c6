/* A tiny test harness: check(condition, "what", ...) records a failure with its
 * message; check_report() prints the tally and gives the exit status for ctest.
 * check_max() / check_min() keep the worst value of a series with a NaN winning: fmax()
 * and `if (value > worst)` drop a NaN, and a NaN error would then pass its check. Write
 * the checks themselves so that a NaN fails (worst <= tol, not !(worst > tol)). */
#ifndef APFSIM_TEST_CHECK_H
#define APFSIM_TEST_CHECK_H

#include <math.h>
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

/* the larger of worst and value; NaN if either is NaN */
static inline double check_max(double worst, double value)
{
    return isnan(value) || value > worst ? value : worst;
}

/* the smaller of best and value; NaN if either is NaN */
static inline double check_min(double best, double value)
{
    return isnan(value) || value < best ? value : best;
}

static int check_report(const char *suite)
{
    printf("%s: %d passed, %d failed\n", suite, check_count - check_failures, check_failures);
    return check_failures ? 1 : 0;
}

#endif

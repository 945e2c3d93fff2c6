/* Doubles as text, the bytes printf's "%.17g" writes (17 significant digits: they read
 * back to the same double), in a tenth of glibc's time for the numbers of output rows:
 * glibc converts through multi-precision arithmetic (about 3000 instructions a number), a
 * row of diagnostics.dat is eleven numbers. */
#ifndef APFSIM_NUMBER_TEXT_H
#define APFSIM_NUMBER_TEXT_H

#include <stddef.h>

/* room for one number: "-1.2345678901234567e-308" and its NUL */
enum { NUMBER_TEXT_MAX = 32 };

/* Writes x at out as snprintf(out, NUMBER_TEXT_MAX, "%.17g", x) does, byte for byte, and
 * returns its length. Magnitudes in [1e-22, 1e17) are converted here exactly (integer
 * arithmetic, ties to even as glibc rounds); 0, others, infinities and NaN through
 * snprintf itself. */
int number_text_g17(double x, char *out);

#endif

/* number_text_g17 against glibc's snprintf "%.17g", byte for byte: random bit patterns
 * (every exponent, the fallback), random magnitudes over the exact range and past its ends,
 * exact ties (m / 2^s with few fraction bits: the tie-to-even rounding), the neighbours of
 * every power of 10 in range (log10's off-by-one, the carry to one digit more), integers
 * up to 2^57, and 0, -0, the infinities, NaN, subnormals. */
#include "base/number_text.h"
#include "base/util.h"

#include "check.h"

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

static long compared, differing;
static char first_difference[200];

static void compare(double x)
{
    char ours[NUMBER_TEXT_MAX], theirs[NUMBER_TEXT_MAX];
    int length = number_text_g17(x, ours);
    int expected = snprintf(theirs, sizeof theirs, "%.17g", x);
    ++compared;
    if (length != expected || strcmp(ours, theirs) != 0) {
        if (differing++ == 0)
            snprintf(first_difference, sizeof first_difference, "%a: \"%s\" (%d), printf \"%s\" (%d)", x, ours,
                     length, theirs, expected);
    }
}

static void report(const char *what)
{
    check(differing == 0, "%s: %ld of %ld numbers differ from printf's %%.17g (first: %s)", what, differing,
          compared, first_difference);
    compared = differing = 0;
}

static double uniform(uint64_t *state) { return (double)(apf_splitmix64(state) >> 11) * 0x1p-53; }

int main(void)
{
    uint64_t state = 20261224;
    for (int i = 0; i < 300000; ++i) {
        uint64_t bits = apf_splitmix64(&state);
        double x;
        memcpy(&x, &bits, sizeof x);
        compare(x);
    }
    report("random bit patterns");

    for (int i = 0; i < 1000000; ++i) { /* log-uniform over 1e-24 .. 1e18, either sign */
        double x = pow(10, -24 + 42 * uniform(&state));
        compare(apf_splitmix64(&state) & 1 ? -x : x);
    }
    report("random magnitudes 1e-24 .. 1e18");

    for (int i = 0; i < 300000; ++i) { /* the figures of a diagnostics row: O(1) numbers */
        double x = 2 * uniform(&state) - 1;
        compare(x);
        compare(x * 1e3);
    }
    report("random numbers in (-1000, 1000)");

    for (int i = 0; i < 400000; ++i) { /* m / 2^s, s small: short exact expansions, ties */
        uint64_t m = apf_splitmix64(&state) >> (11 + apf_splitmix64(&state) % 40);
        compare(ldexp((double)m, -(int)(apf_splitmix64(&state) % 24)));
    }
    report("few fraction bits (ties to even)");

    for (int p = -24; p <= 18; ++p) { /* around every power of 10 */
        double x = pow(10, p);
        double below = x, above = x;
        for (int k = 0; k < 2000; ++k) {
            compare(below);
            compare(above);
            below = nextafter(below, 0);
            above = nextafter(above, INFINITY);
        }
    }
    report("the neighbours of the powers of 10");

    for (uint64_t m = 1; m < (1ull << 57); m = m * 3 + 1) { /* integers */
        compare((double)m);
        compare((double)(m - 1));
    }
    compare(99999999999999999.0);
    compare(1e16);
    compare(1e17);
    report("integers");

    const double special[] = {0.0, -0.0, INFINITY, -INFINITY, NAN, -NAN, DBL_MIN, -DBL_MIN, DBL_MAX,
                              DBL_TRUE_MIN, 1e-22, 1e-23, 0.1, 0.2, 0.3, 1.0 / 3, 2.0 / 3, 0.5, 1.5, 1e-5,
                              1e-4, 9.9999999999999995e-5, 123456789.0, 0.09999999999999999, 1e16 - 2};
    for (size_t i = 0; i < sizeof special / sizeof *special; ++i)
        compare(special[i]);
    report("zeros, infinities, NaN, subnormals, the classic decimals");
    return check_report("test_number_text");
}

/* "%.17g" without printf (see number_text.h). A double is m 2^e exactly (m < 2^53); its 17
 * digits are m 2^e 10^k rounded to an integer, k = 16 - floor(log10 |x|): for k in
 * [0, 38] the product m 10^k (below 2^180) fits three 64-bit words, the division by 2^-e
 * is a shift, and the remainder's bits say how to round. */
#include "base/number_text.h"

#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

__extension__ typedef unsigned __int128 u128; /* GCC's and Clang's 128-bit integers */

enum {
    SCALE_MAX = 38, /* the largest k: m 10^38 < 2^53 2^127 */
    SHIFT_MAX = 128, /* the largest shift (magnitudes from 1e-22: below 2^-73 2^-53) */
    DIGITS = 17,
};
static const uint64_t DIGITS_LOW = 10000000000000000ull;  /* 10^16 */
static const uint64_t DIGITS_HIGH = 100000000000000000ull; /* 10^17 */

/* 10^p, p = 0 .. 19 */
static uint64_t power10(int p)
{
    static const uint64_t power[20] = {1ull, 10ull, 100ull, 1000ull, 10000ull, 100000ull, 1000000ull, 10000000ull, 100000000ull, 1000000000ull, 10000000000ull, 100000000000ull, 1000000000000ull, 10000000000000ull, 100000000000000ull, 1000000000000000ull, 10000000000000000ull, 100000000000000000ull, 1000000000000000000ull, 10000000000000000000ull};
    return power[p];
}

/* m 10^k (k <= 38) as four 64-bit words, least significant first (below 2^180) */
static void scaled(uint64_t m, int k, uint64_t word[4])
{
    u128 low = (u128)m * power10(k < 19 ? k : 19); /* below 2^53 2^64 */
    u128 high = 0;
    if (k > 19) { /* times 10^(k - 19) < 2^64 more: a 128 x 64 bit product */
        uint64_t factor = power10(k - 19);
        u128 bottom = (u128)(uint64_t)low * factor;
        u128 top = (low >> 64) * factor + (bottom >> 64);
        low = (u128)(uint64_t)bottom | top << 64;
        high = top >> 64;
    }
    word[0] = (uint64_t)low;
    word[1] = (uint64_t)(low >> 64);
    word[2] = (uint64_t)high;
    word[3] = 0;
}

/* The 17 digits of magnitude (> 0) as an integer in [10^16, 10^17), with its decimal
 * exponent in *exponent (magnitude ~ digits 10^(exponent - 16)); 0 outside the range. */
static uint64_t decimal_digits(double magnitude, int *exponent)
{
    uint64_t bits;
    memcpy(&bits, &magnitude, sizeof bits);
    int biased = (int)(bits >> 52); /* magnitude > 0: no sign bit */
    if (biased == 0) return 0;      /* subnormal */
    uint64_t m = (bits & ((1ull << 52) - 1)) | 1ull << 52;
    int shift = 1075 - biased; /* magnitude = m / 2^shift */
    if (shift < 0) {           /* an integer (below 10^17 < 2^57: m 2^-shift fits) */
        m <<= -shift;
        shift = 0;
    }
    if (shift > SHIFT_MAX) return 0;
    /* floor(log10 magnitude) is floor(p log10 2) or one more, p = biased - 1023; 1233 / 4096
     * is log10 2 to 5e-6, so x starts at most 2 below it */
    int p = biased - 1023;
    int x = p >= 0 ? p * 1233 / 4096 : -((-p * 1233 + 4095) / 4096);
    for (int attempt = 0; attempt < 4; ++attempt) {
        int k = DIGITS - 1 - x;
        if (k < 0 || k > SCALE_MAX) return 0;
        uint64_t word[4];
        scaled(m, k, word);
        /* q = m 10^k / 2^shift, rounded down; it must fit in 64 bits */
        int at = shift / 64, bit = shift % 64;
        uint64_t q = bit ? word[at] >> bit | word[at + 1] << (64 - bit) : word[at];
        bool fits = (bit ? word[at + 1] >> bit : word[at + 1]) == 0 && (at + 2 > 3 || word[at + 2] == 0);
        if (!fits || q >= DIGITS_HIGH) {
            ++x;
            continue;
        }
        if (q < DIGITS_LOW) {
            --x;
            continue;
        }
        /* to nearest, a tie to even, as glibc's printf rounds the exact value: the
         * remainder's top bit (half) and the bits below it */
        if (shift > 0) {
            int half = shift - 1;
            bool at_least_half = (word[half / 64] >> (half % 64)) & 1u;
            bool more = (word[half / 64] & ((1ull << (half % 64)) - 1u)) != 0 || (half >= 64 && word[0] != 0) ||
                        (half >= 128 && word[1] != 0);
            if (at_least_half && (more || (q & 1))) ++q;
        }
        if (q == DIGITS_HIGH) { /* 9.99..95 up to 10.0: one digit more in front */
            q = DIGITS_LOW;
            ++x;
        }
        *exponent = x;
        return q;
    }
    return 0;
}

int number_text_g17(double x, char *out)
{
    double magnitude = fabs(x);
    int exponent = 0;
    uint64_t value = magnitude >= 1e-22 && magnitude < 1e17 ? decimal_digits(magnitude, &exponent) : 0;
    if (value == 0) return snprintf(out, NUMBER_TEXT_MAX, "%.17g", x);
    static const char pairs[201] = "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
                                   "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
                                   "8081828384858687888990919293949596979899";
    char digit[DIGITS];
    for (int i = DIGITS - 2; i > 0; i -= 2) { /* two at a time, from the last */
        memcpy(digit + i, pairs + 2 * (value % 100), 2);
        value /= 100;
    }
    digit[0] = (char)('0' + value);
    int last = DIGITS - 1; /* %g drops the trailing zeros */
    while (last > 0 && digit[last] == '0')
        --last;
    char *p = out;
    if (x < 0) *p++ = '-';
    if (exponent < -4 || exponent >= DIGITS) { /* %e's form: d.ddde-XX */
        *p++ = digit[0];
        if (last > 0) {
            *p++ = '.';
            memcpy(p, digit + 1, (size_t)last);
            p += last;
        }
        *p++ = 'e';
        *p++ = exponent < 0 ? '-' : '+';
        int size = abs(exponent);
        if (size >= 100) *p++ = (char)('0' + size / 100);
        *p++ = (char)('0' + size / 10 % 10);
        *p++ = (char)('0' + size % 10);
    } else if (exponent >= 0) { /* %f's: ddd.ddd */
        memcpy(p, digit, (size_t)exponent + 1);
        p += exponent + 1;
        if (last > exponent) {
            *p++ = '.';
            memcpy(p, digit + exponent + 1, (size_t)(last - exponent));
            p += last - exponent;
        }
    } else { /* 0.000ddd */
        *p++ = '0';
        *p++ = '.';
        for (int i = 0; i < -exponent - 1; ++i)
            *p++ = '0';
        memcpy(p, digit, (size_t)last + 1);
        p += last + 1;
    }
    *p = '\0';
    return (int)(p - out);
}

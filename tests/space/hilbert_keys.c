/* partition_hilbert_key_3d on points read from stdin (tests/space/check_space_spread.py
 * compares them with its own implementation of the curve): "N" then N lines "x y z";
 * prints N keys, one a line, over the points' box as the run takes it. */
#include "swarm/partition.h"

#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

int main(void)
{
    long n = 0;
    if (scanf("%ld", &n) != 1 || n < 1) return 2;
    double *q = calloc(3 * (size_t)n, sizeof *q);
    if (!q) return 2;
    double low[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, high[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    for (long k = 0; k < n; ++k)
        for (int a = 0; a < 3; ++a) {
            if (scanf("%lf", &q[3 * k + a]) != 1) return 2;
            low[a] = fmin(low[a], q[3 * k + a]);
            high[a] = fmax(high[a], q[3 * k + a]);
        }
    double scale = partition_hilbert_scale_3d(low, high);
    for (long k = 0; k < n; ++k)
        printf("%" PRIu64 "\n", partition_hilbert_key_3d(low, scale, q + 3 * k));
    free(q);
    return 0;
}

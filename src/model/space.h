/* Vectors of a robot's space, for the 3-D model (simulation.dimension = 3; docs/model.md,
 * "3-D"): the arithmetic written once for a dimension D that is a constant where these
 * inline functions are used (SPACE_D = 3 for now), so that a loop over the components
 * unrolls as the 2-D code's written-out x and y do. The state of a robot in D dimensions
 * is 2 D doubles: its position, then its velocity. */
#ifndef APFSIM_SPACE_H
#define APFSIM_SPACE_H

#include <stddef.h>

enum { SPACE_D = 3, SPACE_STATE = 2 * SPACE_D };

/* a . b over D components (summed from the first: the 2-D code's x then y) */
static inline double space_dot(const double *a, const double *b, int dimension)
{
    double sum = a[0] * b[0];
    for (int c = 1; c < dimension; ++c)
        sum += a[c] * b[c];
    return sum;
}

/* out = a - b */
static inline void space_sub(const double *a, const double *b, double *out, int dimension)
{
    for (int c = 0; c < dimension; ++c)
        out[c] = a[c] - b[c];
}

#endif

/* The arithmetic of robot-robot contact (docs/model.md, "Bodies and contact"): the
 * separation of two bodies, and the pairs that entered contact between two steps. Pure: no
 * MPI, no files.
 *
 * Determinism: a pair is always written (a, b) with a < b (global indices) and its
 * separation computed with a's operands first, so that every rank count finds the same
 * bits for the same pair. */
#ifndef APFSIM_CONTACT_H
#define APFSIM_CONTACT_H

#include "base/params.h"

#include <math.h>

/* A pair of robots by global index, a < b. */
typedef struct contact_pair {
    apf_index a, b;
} contact_pair;

/* |q_a - q_b| - (r_a + r_b): negative when the bodies overlap (contact), robot a the one of
 * the smaller global index. */
static inline double contact_separation(const double qa[2], double ra, const double qb[2], double rb)
{
    double dx = qa[0] - qb[0], dy = qa[1] - qb[1];
    return sqrt(dx * dx + dy * dy) - (ra + rb);
}
/* The same for two balls in R^3 (simulation.dimension = 3). */
static inline double contact_separation_3d(const double qa[3], double ra, const double qb[3], double rb)
{
    double dx = qa[0] - qb[0], dy = qa[1] - qb[1], dz = qa[2] - qb[2];
    return sqrt(dx * dx + dy * dy + dz * dz) - (ra + rb);
}

/* Sorts n pairs by (a, b). */
void contact_pairs_sort(contact_pair *pairs, long n);
/* Whether (a, b) is before (c, d) in that order. */
static inline int contact_pair_before(apf_index a, apf_index b, apf_index c, apf_index d)
{
    return a < c || (a == c && b < d);
}
/* The pairs of now that are not in before (both sorted): the contacts entered since. */
long contact_entries(const contact_pair *before, long n_before, const contact_pair *now, long n_now);

#endif

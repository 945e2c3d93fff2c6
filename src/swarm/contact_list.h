/* The contact search's list of candidate pairs (LAMMPS' neighbor list with a skin): built
 * from the positions of a build, with a cell list (cells.h), it holds every pair (u, v) of
 * a rank's robots (its owned ones first, then its contact ghosts) with u owned, index[u] <
 * index[v] (a pair is on one rank only: the owner of its smaller global index) and
 * separation below cut at the build, with that separation (its gap), sorted by gap.
 * Between builds a pair's separation changes by at most twice the largest displacement, so
 * a build with cut = 2 skin, redone when a robot moved half the skin, keeps every pair
 * whose separation is below the skin; and a pair whose gap is at least skin + 2 moved
 * (moved: the largest displacement since the build) is not below the skin yet, so that
 * only the list's first pairs (contact_list_watched) need a look. */
#ifndef APFSIM_CONTACT_LIST_H
#define APFSIM_CONTACT_LIST_H

#include "base/params.h"

#include <stddef.h>

/* A rank's robots as the lists see them, without a copy: candidate k < n_owned is owned
 * robot k (position owned_q + owned_stride k, radius owned_r[k], or uniform_r for all when
 * owned_r is NULL), candidate n_owned + g ghost g (ghost_q + ghost_stride g). */
typedef struct contact_points {
    int n, n_owned;
    const double *owned_q, *owned_r;
    double uniform_r;
    const apf_index *owned_index;
    int owned_stride;
    const double *ghost_q, *ghost_r;
    const apf_index *ghost_index;
    int ghost_stride;
    int dim; /* 3: positions in R^3 (x, y, z; simulation.dimension = 3); 0 or 2: the plane */
} contact_points;

static inline const double *contact_points_q(const contact_points *p, int k)
{
    return k < p->n_owned ? p->owned_q + (size_t)p->owned_stride * (size_t)k
                          : p->ghost_q + (size_t)p->ghost_stride * (size_t)(k - p->n_owned);
}
static inline double contact_points_r(const contact_points *p, int k)
{
    return k < p->n_owned ? (p->owned_r ? p->owned_r[k] : p->uniform_r) : p->ghost_r[k - p->n_owned];
}
static inline apf_index contact_points_index(const contact_points *p, int k)
{
    return k < p->n_owned ? p->owned_index[k] : p->ghost_index[k - p->n_owned];
}

typedef struct contact_list {
    long n_pairs, capacity;
    int (*pair)[2]; /* n_pairs (u, v): local candidate numbers, by increasing gap; owned */
    double *gap;    /* n_pairs: the pair's separation at the build; owned */
    double ghost_gap; /* the smallest gap of a pair with a ghost (HUGE_VAL: none) */
} contact_list;

/* The pairs of the points p with separation < cut; cell >= 2 r_max + cut (in R^3 when
 * p->dim is 3: cubes, |.| in R^3). Returns 0 or -1 (memory). */
int contact_list_build(contact_list *list, const contact_points *p, double cut, double cell);
/* How many of the list's first pairs can have a separation below skin now, when no robot
 * moved farther than moved since the build (with a margin for rounding: the separations
 * are computed again from the positions, the gaps and moved were rounded). */
long contact_list_watched(const contact_list *list, double skin, double moved, double margin);
void contact_list_destroy(contact_list *list);

#endif

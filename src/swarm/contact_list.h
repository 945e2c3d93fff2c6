/* The contact search's list of candidate pairs (LAMMPS' neighbor list with a skin): built
 * from the positions of a build, with a cell list (cells.h), it holds every pair (u, v) of
 * a rank's robots (its owned ones first, then its contact ghosts) with u owned, index[u] <
 * index[v] (a pair is on one rank only: the owner of its smaller global index) and
 * separation below cut at the build. Between builds a pair's separation changes by at most
 * twice the largest displacement, so a build with cut = 2 skin, redone when a robot moved
 * half the skin, keeps every pair whose separation is below the skin. */
#ifndef APFSIM_CONTACT_LIST_H
#define APFSIM_CONTACT_LIST_H

#include "base/params.h"

typedef struct contact_list {
    long n_pairs, capacity;
    int (*pair)[2]; /* n_pairs (u, v): local candidate numbers; owned */
} contact_list;

/* The pairs of the n robots (the first n_owned owned) at positions q (2 each), radii r,
 * global indices index, with separation < cut; cell >= 2 r_max + cut. Returns 0 or -1
 * (memory). */
int contact_list_build(contact_list *list, int n, int n_owned, const apf_index *index, const double *q,
                       const double *r, double cut, double cell);
void contact_list_destroy(contact_list *list);

#endif

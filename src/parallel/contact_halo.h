/* The contact ghosts: the robots of other ranks within reach of a rank's own, for the
 * robot-robot contact search (run/duty_contact.c; docs/architecture.md, "The contact
 * halo"), in the manner of LAMMPS' neighbor lists with a skin.
 *
 * A build (collective): every rank's bounding box of its owned robots (one allgather of 4
 * doubles a rank, 6 in 3-D: O(P)), then each rank sends each other rank the owned robots within
 * reach = 2 r_max + 2 skin of that rank's box (index, position, radius). Between builds
 * the same robots' positions are sent again, in the same order (exchange_records), and a
 * build is due when some robot moved more than half the skin since the last one (one
 * allreduce of the largest displacement). Nothing here is O(N): a rank holds its owned
 * robots' build positions, the robots it sends and the ghosts it receives, and O(P)
 * counts. Only exchange.c's collectives: no MPI here.
 *
 * Width: the contact search refreshes positions (width 2); the safety filter
 * (integrate/safety_filter.c) positions and velocities at every right-hand-side
 * evaluation (width 4: its robots' stage states), with reach range + 2 skin. In 3-D
 * (contact_halo_init_space, dim 3) positions and boxes have three components and the
 * widths are 3 and 6. */
#ifndef APFSIM_CONTACT_HALO_H
#define APFSIM_CONTACT_HALO_H

#include "parallel/exchange.h"

#include <stdbool.h>

typedef struct contact_halo {
    const apf_comm *comm;
    int size, rank;
    double reach;     /* 2 r_max + 2 skin: the distance from a rank's box within which it needs a robot */
    double half_skin; /* a build is due when a robot moved farther than this since the last */
    int dim;          /* 2 or 3: a position's components */
    int width;        /* values of a robot's state sent: dim (position) or 2 dim (position, velocity) */
    int n_owned;
    double *built;    /* n_owned x dim: the owned robots' positions at the last build */
    long *send_counts, *recv_counts; /* size each: robots sent to, received from, each rank */
    long n_send;
    int *send_owned;  /* n_send: the owned robots sent (their owned position), rank by rank */
    double *send_q;   /* n_send x width: their states, packed for a refresh */
    long n_ghosts;    /* robots received, in source-rank order, each rank's in its order */
    apf_index *ghost_index;
    double *ghost_q;  /* n_ghosts x width: position (then velocity) */
    double *ghost_r;  /* n_ghosts */
    long builds;      /* builds so far */
    double uniform_radius; /* the owned robots' radius when a build is given none (NULL) */
    double moved;     /* after an update: the largest displacement of any rank's robot since the
                         last build (0 at a build), the same on every rank */
} contact_halo;

/* An empty halo for n_owned robots, width 2. Returns 0 or -1 (memory, on this rank). */
int contact_halo_init(contact_halo *h, const apf_comm *comm, int n_owned, double reach, double half_skin);
/* The same with width values of each state sent (2 or 4). */
int contact_halo_init_width(contact_halo *h, const apf_comm *comm, int n_owned, double reach, double half_skin,
                            int width);
/* The same in dimension dim (2 or 3), width dim or 2 dim. */
int contact_halo_init_space(contact_halo *h, const apf_comm *comm, int n_owned, double reach, double half_skin,
                            int dim, int width);
void contact_halo_destroy(contact_halo *h);

/* The update in its parts, for a caller that refreshes only when it needs the ghosts'
 * states (all collective, each called on every rank or none):
 * contact_halo_due: whether a build is due (first, or some robot moved more than half the
 * skin since the last), with h->moved set (0 when due); then contact_halo_build (returns 0
 * or -1 on every rank, out of memory) or, when the ghosts' states are wanted,
 * contact_halo_refresh (0 or -1). */
bool contact_halo_due(contact_halo *h, const double *states, int stride, bool first);
int contact_halo_build(contact_halo *h, const double *states, int stride, const apf_index *index,
                       const double *radius);
int contact_halo_refresh(contact_halo *h, const double *states, int stride);

/* Collective. The ghosts for the owned robots' current states (stride >= width values
 * each, position first), global indices index and radii radius (NULL: all h->uniform_radius): a build when first or due
 * (*rebuilt then true), else a refresh of the ghosts' positions. Returns 0, or -1 on every
 * rank when one ran out of memory. On one rank: no ghosts, only the build decision. */
int contact_halo_update(contact_halo *h, const double *states, int stride, const apf_index *index,
                        const double *radius, bool first, bool *rebuilt);

#endif

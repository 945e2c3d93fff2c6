/* The safety filter in the right-hand side (control.safety = { type = "barrier"; ... };
 * docs/model.md, "Safety filter"): at every derivative pass each owned robot's commanded
 * acceleration a_i = (u_i - f_i) / m_i is replaced by the answer of its QP
 * (model/safety.h) over the barrier rows of
 *   - every robot j whose centre is within `range` of its own at the pass's states, by
 *     increasing global index (owned robots and the filter's ghosts alike),
 *   - every obstacle whose surface is within `range` of its centre, in the configuration's
 *     order,
 *   - the workspace, when there is one,
 * with the limit |a| <= alpha (control.max_acceleration), so that the rows and their
 * order, and so the answer's bits, do not depend on the partition.
 *
 * The neighbours' stage states: a contact halo of width 4 (6 in 3-D; parallel/contact_halo.c:
 * positions and velocities of other ranks' robots within range + 2 skin of the rank's
 * box, refreshed at every pass, rebuilt when some robot moved more than half the skin,
 * the skin being max(range / 4, r_max)), and a candidate list per owned robot (its
 * candidates within range + 2 skin at the build, sorted by global index), rebuilt with the
 * halo. The pass's owned states are read in place (safety_filter_begin, collective, gives
 * them): the pass computes every robot's QP before the fused RK4 loop overwrites any of
 * them with the next stage's (dynamics_pass_prepare). A robot's rows are made in its
 * candidate loop and checked as they are made against the optimum of the limit alone (the
 * answer when none is violated); a pair of owned robots makes its row once, the second
 * robot taking it from the first's bucket (safety_filter.c, "Shared pairs"): the same bits.
 *
 * The ledger (this rank's owned robots, summed over the ranks by the summary): stages
 * filtered (the answer differs from a_i), saturated (the limit active at the answer),
 * infeasible (the least-violating fallback), and the smallest h of every barrier of every
 * pass. */
#ifndef APFSIM_SAFETY_FILTER_H
#define APFSIM_SAFETY_FILTER_H

#include "base/params.h"
#include "model/safety.h"
#include "parallel/contact_halo.h"
#include "parallel/exchange.h"
#include "swarm/contact_list.h"

#include <stdbool.h>

typedef struct safety_filter {
    int dim;                  /* simulation.dimension: 2 or 3 */
    int state;                /* values of a candidate's state: 2 dim (q, then v) */
    double gamma, range, alpha;
    bool distance_bodies;     /* D_s = r_i + r_j (else distance) */
    double distance;
    int deadlock;             /* safety_deadlock_kind: how the nominal acceleration is turned */
    double deflection;        /* "right_hand": its largest turn, radians */
    double skin;              /* of the candidate lists and the halo */
    contact_halo halo;        /* the other ranks' robots within reach, with their states */
    int n_owned;
    const apf_index *owned_index; /* the owned robots' global indices (the partition's); not owned */
    double *owned_radius;         /* n_owned body radii (NULL: all halo.uniform_radius); owned */
    /* the candidates of the pass: the owned robots, then the halo's ghosts (in place) */
    contact_points points; /* the pass's: owned states (4 each), then the halo's ghosts */
    /* candidate lists (at the last build): owned robot l's in neighbor[first[l] .. first[l+1]) */
    int *first;     /* n_owned + 1 */
    int *neighbor;
    long n_neighbor_capacity;
    int longest;    /* the longest list: the rows' storage holds it and the obstacles and workspace */
    const apf_disc *obstacles;
    int n_obstacles;
    bool has_workspace;
    apf_disc workspace;
    safety_halfspace *rows;
    int row_capacity;
    safety_set set;              /* on rows: the obstacles' and workspace's rows after the pairs' */
    bool started;
    /* A pair's barrier is the same bits from either robot (|dp|, h, the curvature term; the
     * normal changes sign, only the friction term of the bound is the robot's): owned
     * robot u's QP leaves its row with an owned v > u (the pass's robots go by increasing
     * local number) in v's bucket, v's QP takes it from there (safety_filter.c, "Shared
     * pairs"). Buckets by v modulo share_window; long a pass: stamped with the pass. */
    struct safety_share_bucket *share;
    int share_window; /* a power of two; 0: no buckets (n_owned < 2) */
    long pass;        /* safety_filter_begin's count */
    int next;         /* the robot the pass is to filter next when it goes in turn */
    bool in_turn;     /* the pass went by robots 0, 1, ... so far */
    int *row_from;    /* row_capacity: the candidate of each of a robot's pair rows */
    /* the ledger of this rank's owned robots (robot-stages) */
    long filtered, saturated, infeasible;
    double h_min; /* INFINITY: no barrier yet */
    double h_window; /* the smallest h since the safety duty's last row (run/duty_safety.c resets it) */
} safety_filter;

/* A filter for the owned robots (global indices owned_index, n_owned), from the params
 * (control.safety, control.max_acceleration, the bodies, obstacles and workspace).
 * Returns 0, or -1 out of memory (this rank). */
int safety_filter_init(safety_filter *f, const apf_params *params, const apf_comm *comm, int n_owned,
                       const apf_index *owned_index);
void safety_filter_destroy(safety_filter *f);

/* Collective (every rank, at every pass): the pass's candidates from the owned states
 * owned_states (2 dim each; read in place by safety_filter_robot, so unchanged until the pass's
 * last QP), the halo and the lists brought up to date. Returns 0, or -1 on
 * every rank when one ran out of memory (the pass then leaves the accelerations
 * unfiltered; the run is stopped by the caller). */
int safety_filter_begin(safety_filter *f, const double *owned_states);

/* Owned robot l's filtered commanded acceleration a from its desired one a_des, with its
 * friction rate c / m_l; counts the ledger. Returns whether the limit is active at a.
 * No communication. The plane's (f->dim 2). */
bool safety_filter_robot(safety_filter *f, int l, const double a_des[2], double friction_rate, double a[2]);

/* The same in 3-D (f->dim 3; the 3-D pass, dynamics_space.c): a_des and a of 3
 * components, the rows made by the set (model/safety.h) in the same order (candidates by
 * increasing global index, the obstacles, the workspace), no shared pairs, no deadlock
 * turn (refused in 3-D). */
bool safety_filter_robot_space(safety_filter *f, int l, const double a_des[3], double friction_rate, double a[3]);

/* The run's ledger over the ranks (collective; f NULL on every rank: the filter is off). */
typedef struct safety_ledger {
    bool on;
    apf_index filtered, saturated, infeasible; /* robot-stages, summed over the ranks */
    double h_min;                              /* the smallest h (INFINITY: no barrier) */
} safety_ledger;
void safety_filter_ledger(const safety_filter *f, const apf_comm *comm, safety_ledger *ledger);

#endif

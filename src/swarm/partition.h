/* Which rank owns which robots, and what else each rank must hold: its ghost plan
 * (LAMMPS' ghost atoms; docs/performance.md). Pure: no MPI; every rank builds the same
 * ownership from the same parameters, and its own local view.
 *
 * Two kinds:
 *   replicated (simulation.exchange = "allgather"): contiguous blocks of robot indices
 *     (the first n mod size ranks hold one more); every rank holds every robot, local
 *     index = global index, its own block at [offset, offset + n_owned);
 *   ghosted ("neighbor"): robots sorted along a Hilbert curve of their initial positions
 *     (the plane's, in 3-D the space's; ties by index), contiguous chunks of the curve per rank (equal counts +-1); a rank
 *     holds its robots (local 0 .. n_owned - 1, in increasing global index) and then
 *     ghost copies of the other ranks' robots its edges reach (ordered by owner rank, then
 *     global index: the order in which each owner sends them).
 * In both, the rank's formation part holds the edges with an owned end in global edge
 * order, in local indices (formation.h). Global indices and counts are apf_index (a
 * spread swarm's pass 2^31), local ones int (a rank's arrays: checked at setup). The
 * owner array and partition_build are for whole swarms (int-indexed, params.h). */
#ifndef APFSIM_PARTITION_H
#define APFSIM_PARTITION_H

#include "model/formation.h"
#include "base/params.h"

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

typedef struct partition {
    apf_index n_global; /* robots in the run */
    int size, rank; /* ranks, and the one this view is of */
    bool replicated;
    int n_owned;    /* robots this rank integrates */
    int offset;     /* local index of its first owned robot (0 unless replicated) */
    int n_local;    /* robots it holds: owned + ghosts (n_global when replicated) */
    int *owner;     /* n_global: the rank of every robot (NULL when spread); owned */
    apf_index *global; /* n_local: global index of every local robot; owned */
    /* the ghost plan (ghosted only; the graph is symmetric: a rank sends to the ranks it
     * receives from) */
    int n_neighbors;
    int *neighbors;  /* n_neighbors ranks, increasing; owned */
    int *recv_count; /* per neighbor: ghosts received from it, in local order; owned */
    int *send_count; /* per neighbor: owned robots sent to it; owned */
    int *send_local; /* sum of send_count: local indices of the robots sent, per neighbor in
                        increasing global index (the receiver's ghost order); owned */
    formation_part part; /* the edges with an owned end */
} partition;

/* Contiguous blocks: the first n_global mod size ranks hold one robot more. */
void partition_block(apf_index n_global, int size, int rank, apf_index *first, apf_index *count);

/* The rank whose block (partition_block) holds index k. */
int partition_block_owner(apf_index n_global, int size, apf_index k);
/* Whether this rank owns robot (global index), and its local index (-1 if not owned). */
bool partition_owns(const partition *pt, apf_index robot);
int partition_owned_local(const partition *pt, apf_index robot);
/* The Hilbert key of position q in the 2^20 x 2^20 grid over the box [low, high] (scale
 * from partition_hilbert_scale): the curve order is by (key, index). */
double partition_hilbert_scale(const double low[2], const double high[2]);
uint64_t partition_hilbert_key(const double low[2], double scale, const double q[2]);
/* The same in 3-D (simulation.dimension = 3): the 2^17 x 2^17 x 2^17 grid over the box
 * (Skilling's curve, partition.c); the plane's curve is the one above. */
double partition_hilbert_scale_3d(const double low[3], const double high[3]);
uint64_t partition_hilbert_key_3d(const double low[3], double scale, const double q[3]);
/* The position of robot i along the Hilbert curve order of params' initial positions:
 * order[k] = the k-th robot along the curve (ties by index). Returns 0 or -1 (memory). */
int partition_hilbert_order(const apf_params *params, int *order);

/* A robot and the rank that owns it (ghost plans). */
typedef struct partition_link {
    int rank;
    apf_index robot;
} partition_link;
/* The ghost plan of a ghosted view whose owned robots (pt->global[0 .. n_owned), in
 * increasing global index) are set: recv[k] is (owner, robot) of a far end some owned
 * robot's edge reaches, send[k] (that owner, the owned near end); m pairs each, in any
 * order with repeats (sorted here). Appends the ghosts to pt->global. Returns 0 or -1. */
int partition_plan(partition *pt, partition_link *recv, partition_link *send, size_t m);
/* Builds rank's view. Returns 0, or -1 when out of memory. */
int partition_build(partition *pt, const apf_params *params, const formation *form, int size, int rank,
                    bool replicated);
void partition_destroy(partition *pt);

/* Ghosts this rank holds (n_local - n_owned). */
static inline int partition_ghosts(const partition *pt) { return pt->n_local - pt->n_owned; }

#endif

/* Step 2 of a spread swarm's setup: every robot to its owner. The Hilbert keys over the
 * swarm's box (a max reduction: exact), a parallel sort by (key, index) with regular
 * sampling, then each robot to the rank whose block of the curve holds its place: the
 * owners of partition.c's Hilbert chunks, never gathered. In 3-D the space's curve
 * (partition_hilbert_key_3d) over the box in R^3. */
#ifndef APFSIM_SPREAD_SORT_H
#define APFSIM_SPREAD_SORT_H

#include "parallel/spread_record.h"

/* Sends this rank's block (mine: count records, freed here on success) to the owners;
 * *owned gets this rank's robots (their rank set), in index order, to free; box the whole
 * swarm's (lows, then highs: 4 doubles, 6 in 3-D), as its keys took it. Collective.
 * Returns their count, or -1 on every rank (out of memory). */
long spread_sort_to_owners(const apf_comm *comm, const apf_params *p, robot_record *mine, long count,
                           robot_record **owned, double box[6], spread_held *held);

#endif

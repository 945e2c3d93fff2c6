/* Step 5 of a spread swarm's setup: the rank's view of its edges. The ghost plan
 * (partition_plan) from the edges' far ends, the part (formation.h) in local indices, and
 * the global numbers of the edges this rank counts: per owned robot the number of its
 * first edge (i, j > i), a prefix sum over index blocks (partition_block), kept as the
 * part's base (formation_part_global), 8 B a robot rather than 8 B an edge. */
#ifndef APFSIM_SPREAD_VIEW_H
#define APFSIM_SPREAD_VIEW_H

#include "parallel/spread_record.h"

/* Completes pt (its owned robots' global indices set, in index order) from w: the ghosts,
 * the ghost plan and pt->part. Collective. Returns 0, or -1 on every rank. */
int spread_build_view(const apf_comm *comm, const apf_params *p, spread_work *w, partition *pt,
                      spread_held *held);

#endif

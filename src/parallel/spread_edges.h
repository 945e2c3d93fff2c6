/* Step 4 of a spread swarm's setup: the owned robots' edges, from graph.c on the owned
 * robots and the candidates in global index order (the same pairs, ties and order as on the
 * whole swarm); nearest's symmetric closure sends each pair (i -> j) with j elsewhere to
 * j's owner, which adds the edge (and i, with its position). 3-D radius edges: the known
 * robots in slabs of z, each slab with the next searched by graph_radius in x, y, the
 * pairs kept when closer in R^3 (the whole swarm's test). 3-D nearest: the whole swarm's
 * search in R^3 (graph_nearest_directed_space) over the axes of the whole swarm's box. */
#ifndef APFSIM_SPREAD_EDGES_H
#define APFSIM_SPREAD_EDGES_H

#include "parallel/spread_record.h"

#include <stddef.h>

/* w->edges: the pairs with an owned end, i < j, in (i, j) order of their places in
 * w->known (nearest may add robots to w->known). Collective. Returns 0, or -1 on every
 * rank (error: why). */
int spread_find_edges(const apf_comm *comm, const apf_params *p, spread_work *w, spread_held *held, char *error,
                      size_t size);

#endif

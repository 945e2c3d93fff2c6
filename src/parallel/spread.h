/* The distributed setup of a spread swarm (params->spread: a grid, polygon, random or file
 * layout with radius or nearest edges and a ghosted exchange, from APF_SPREAD_MIN_ROBOTS
 * robots (a file's: rows); the same in 3-D): each rank makes its share, and no rank ever holds every robot,
 * every edge or an owner of every robot (docs/scaling.md, "Memory"). Five steps, a file
 * each:
 *   1. spread_block.c: the robots of this rank's block of indices (partition_block), by
 *      the layout (a file's: the rows it read, spread_file.c), moved by start = { ... }
 *      about the centroid carried from rank to rank in index order, and checked;
 *   2. spread_sort.c: the Hilbert sample sort, each robot to its owner (the owners of
 *      partition.c's Hilbert chunks, ungathered);
 *   3. spread_candidates.c: the other ranks' robots the owned robots' edges may reach;
 *   4. spread_edges.c: the owned robots' edges, from graph.c on owned + candidates in
 *      global index order (the same pairs, ties and order as on the whole swarm);
 *   5. spread_view.c: the ghost plan (partition_plan), the part (formation.h) and the
 *      edges' global numbers (a prefix sum over index blocks).
 * The same partition, edges and states as partition_build on the whole swarm: results stay
 * byte-identical on any rank count. */
#ifndef APFSIM_SPREAD_H
#define APFSIM_SPREAD_H

#include "parallel/spread_file.h"

/* Builds this rank's partition pt (ghosted, owner NULL) and its owned robots' initial
 * states (*states: 4 per owned robot, 6 in 3-D, in local order, to free), and sets params->n_edges.
 * rows: a file layout's (spread_read_file; emptied once the owners have their velocities,
 * names and masses, params->owned), else NULL.
 * Collective on comm. Returns SPREAD_OK on every rank, or on every rank one of
 * SPREAD_FAILED (this rank's problems in diag: configuration errors name the file and
 * line) and SPREAD_FAILED_ELSEWHERE. */
int spread_build(const apf_comm *comm, apf_params *params, spread_file *rows, partition *pt, double **states,
                 spread_held *held, diagnostics *diag);

#endif

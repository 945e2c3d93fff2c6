/* Step 1 of a spread swarm's setup: the robots of this rank's block of indices (consecutive,
 * rising with the rank), made by the layout: by formula (grid, polygon: layout_position; in
 * 3-D layout_position_3d, moved by start.offset alone), a random layout's tiles placed
 * colour by colour with the neighbouring ranks' tiles shared (3-D: cubes, 26 neighbours),
 * or a file's rows this rank read (spread_read_file; 3-D: with z). Then start = { ... }, with the
 * centroid carried from rank to rank in index order (the same additions as one rank
 * summing all), and the start checks. */
#ifndef APFSIM_SPREAD_BLOCK_H
#define APFSIM_SPREAD_BLOCK_H

#include "parallel/spread_file.h"

/* This rank's block (*out: *count records, in index order, to free), moved by start and
 * checked (a file's robots by their names and lines). rows: a file layout's, else NULL.
 * Collective. Returns SPREAD_OK, or on every rank a failure as spread_build. */
int spread_make_block(const apf_comm *comm, const apf_params *p, const spread_file *rows, robot_record **out,
                      long *count, spread_held *held, diagnostics *diag);

#endif

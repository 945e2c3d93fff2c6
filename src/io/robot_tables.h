/* robots.dat and edges.dat (text output): what the run was given, written by every rank
 * for its share (its owned robots, the edges it counts) into the one file each, in global
 * order: no rank holds every row. */
#ifndef APFSIM_ROBOT_TABLES_H
#define APFSIM_ROBOT_TABLES_H

#include "base/diagnostics.h"
#include "base/params.h"
#include "parallel/exchange.h"
#include "swarm/partition.h"

/* Collective. OUTPUT_DIR/robots.dat (name x y vx vy mass at t_start, index order) from each
 * rank's owned robots (states: 4 per owned robot, the initial ones; mass: per owned robot)
 * and OUTPUT_DIR/edges.dat (name_i name_j rest_length, edge order) from the edges each
 * rank counts; each through PATH.tmp and a rename, whole or absent. Returns 0; or -1, on
 * the rank that failed, with the problem in diag (the others return 0: the caller
 * agrees). */
int robot_tables_write(const apf_comm *comm, const apf_params *params, const partition *pt, const double *states,
                       const double *mass, diagnostics *diag);

#endif

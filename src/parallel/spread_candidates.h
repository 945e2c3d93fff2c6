/* Step 3 of a spread swarm's setup: the other ranks' robots the owned robots' edges may
 * reach. Each rank's box grown by the edges' reach (radius: r; nearest: the largest k-th
 * distance of its robots among themselves, a bound on the true one); the robots of the
 * other ranks inside it are its candidates. In 3-D the boxes are boxes of R^3 (nearest's
 * distances too). */
#ifndef APFSIM_SPREAD_CANDIDATES_H
#define APFSIM_SPREAD_CANDIDATES_H

#include "parallel/spread_record.h"

/* *candidates: the other ranks' robots inside this rank's grown box (their rank set), to
 * free. owned: n_owned records. Collective. Returns their count, or -1 on every rank. */
long spread_gather_candidates(const apf_comm *comm, const apf_params *p, const robot_record *owned, long n_owned,
                              robot_record **candidates);

#endif

/* The distributed setup of a spread swarm (params->spread: a grid, polygon or file layout
 * with radius or nearest edges and a ghosted exchange, from APF_SPREAD_MIN_ROBOTS robots
 * (a file's: rows)): each rank
 * makes its share, and no rank ever holds every robot, every edge or an owner of every
 * robot (docs/scaling.md, "Memory").
 *   1. each rank makes the robots of its block of indices (partition_block): positions by
 *      formula (layout_position), or a file's rows from its part of the file, start = { ... } with the centroid carried from rank to
 *      rank in index order (the same additions as one rank summing all), the start checks;
 *   2. the Hilbert keys over the swarm's box (a max reduction: exact), a parallel sort by
 *      (key, index) (regular sampling), then each robot to the rank whose block of the
 *      curve holds its place: the owners of partition.c's Hilbert chunks, ungathered;
 *   3. each rank's box grown by the edges' reach (radius: r; nearest: the largest k-th
 *      distance of its robots among themselves, a bound on the true one), and the robots
 *      of the other ranks inside it as candidates;
 *   4. the owned robots' edges, from graph.c on owned + candidates in global index order
 *      (the same pairs, ties and order as on the whole swarm); nearest's symmetric closure
 *      sends each pair (i -> j) with j elsewhere to j's owner;
 *   5. the part (formation.h), the edges' global numbers (a prefix sum over index blocks)
 *      and the ghost plan (partition_plan).
 * The same partition, edges and states as partition_build on the whole swarm: results stay
 * byte-identical on any rank count. */
#ifndef APFSIM_SPREAD_H
#define APFSIM_SPREAD_H

#include "base/diagnostics.h"
#include "base/params.h"
#include "parallel/exchange.h"
#include "swarm/partition.h"

/* The most robot and edge records a rank held at once during the setup (the counter the
 * tests hold against a rank's share). */
typedef struct spread_held {
    long robots, robots_peak;
    long edges, edges_peak;
} spread_held;

enum { SPREAD_OK = 0, SPREAD_FAILED = 1, SPREAD_FAILED_ELSEWHERE = 2 };

/* A spread file layout's rows read by this rank: the file's robots first .. first +
 * count - 1, in file order (their names, lines, velocities and masses). */
typedef struct spread_file {
    bool read; /* spread_read_file succeeded (params->n_robots is the count) */
    apf_robot *robot;
    long count;
    apf_index first;
} spread_file;

/* A spread file layout (params_names_on_owners): rank r reads bytes [r S / P, (r + 1) S / P)
 * of the file cut at line ends (and line 1, the header), never the whole file; the first
 * line and robot of its part are exclusive scans of the ranks' '\n's and rows, the count
 * (params->n_robots) their sum. Bad rows give the whole-file reader's messages (file:line)
 * on the rank that read them; each name goes to the rank its hash picks, which reports
 * duplicates ("PATH:LINE: duplicate robot name ..."); nearest's k is checked against the
 * count. params->layout.path becomes absolute (run.cfg). Collective. Returns as
 * spread_build (rows empty unless SPREAD_OK). */
int spread_read_file(const apf_comm *comm, apf_params *params, spread_file *rows, diagnostics *diag);
void spread_file_destroy(spread_file *rows);

/* Builds this rank's partition pt (ghosted, owner NULL) and its owned robots' initial
 * states (*states: 4 per owned robot, in local order, to free), and sets params->n_edges.
 * rows: a file layout's (spread_read_file; emptied once the owners have their velocities,
 * names and masses, params->owned), else NULL.
 * Collective on comm. Returns SPREAD_OK on every rank, or on every rank one of
 * SPREAD_FAILED (this rank's problems in diag: configuration errors name the file and
 * line) and SPREAD_FAILED_ELSEWHERE. */
int spread_build(const apf_comm *comm, apf_params *params, spread_file *rows, partition *pt, double **states,
                 spread_held *held, diagnostics *diag);

#endif

/* What the steps of a spread swarm's setup (spread.c and the spread_*.c of each step) share:
 * the robot record they move between ranks, the work of the edge steps, and small helpers.
 * Internal to the setup. */
#ifndef APFSIM_SPREAD_RECORD_H
#define APFSIM_SPREAD_RECORD_H

#include "base/diagnostics.h"
#include "base/params.h"
#include "parallel/exchange.h"
#include "swarm/graph.h"
#include "swarm/partition.h"

#include <stdint.h>

/* The most robot and edge records a rank held at once during the setup (the counter the
 * tests hold against a rank's share). */
typedef struct spread_held {
    long robots, robots_peak;
    long edges, edges_peak;
} spread_held;

enum { SPREAD_OK = 0, SPREAD_FAILED = 1, SPREAD_FAILED_ELSEWHERE = 2 };

/* A robot on its way to its owner: 40 bytes, the key sharing its word with the owner and
 * local index (known only once the key has done its work); q[2] is z in 3-D (0 in the
 * plane). */
typedef struct robot_record {
    union {
        uint64_t key; /* the Hilbert key, on the way to the owner */
        struct {
            int local; /* then its local index (-1: a candidate that is no ghost) */
            int rank;  /* and its owner */
        };
    };
    double q[3];     /* initial position */
    apf_index index; /* global index */
} robot_record;

/* The robots a rank knows and the edges of its owned robots among them. */
typedef struct spread_work {
    robot_record *known; /* owned and candidates (and closure robots), sorted by index */
    long n_known;        /* fits an int (spread_build checks) */
    graph_edges edges;   /* pairs with an owned end, i < j: places in known (rising with the global index) */
    double box[6];       /* the whole swarm's (lows, then highs; 3-D: 3 each), from the sort */
} spread_work;

/* Counts change records held (robots, edges) and raises the peak. */
void spread_held_robots(spread_held *h, long change);
void spread_held_edges(spread_held *h, long change);
/* qsort's order of records by global index. */
int spread_compare_index(const void *a, const void *b);
/* The record of global index among n sorted by index, or NULL. */
const robot_record *spread_find_robot(const robot_record *sorted, long n, apf_index index);
/* Every rank's answer from this rank's ok: SPREAD_OK everywhere, or SPREAD_FAILED where
 * it failed (its messages in diag) and SPREAD_FAILED_ELSEWHERE on the others. Collective. */
int spread_settle(const apf_comm *comm, bool ok);

#endif

/* Formation rigidity (docs/model.md, "Rigidity of the formation graph"): a formation
 * graph holds its shape only if it is infinitesimally rigid at t_start, i.e. the E x DN
 * rigidity matrix (row of edge (i, j): r_ij^T in robot i's columns, -r_ij^T in j's) has
 * rank DN - D(D+1)/2: 2N - 3 in the plane (N >= 2), 3N - 6 in 3-D (N >= 3; N(N-1)/2, every
 * edge of the complete graph, for fewer robots than D). For N <= RIGIDITY_SVD_MAX robots
 * the rank comes from LAPACK's SVD (dgesvd) at the actual positions, and the rigid parts
 * from its null space; above, in the plane, from the (2,3) pebble game (generic rigidity,
 * time ~ N E at worst), with the rigid part of the first edge. 3-D bar frameworks have no
 * such counting test (Laman's condition fails there: the double banana), so a 3-D swarm
 * above RIGIDITY_SVD_MAX is not checked (report.checked false). Pure: plain arrays, no MPI,
 * no files. */
#ifndef APFSIM_RIGIDITY_H
#define APFSIM_RIGIDITY_H

#include "base/params.h"

#include <stdbool.h>
#include <stdio.h>

enum { RIGIDITY_SVD_MAX = 100 };

typedef struct rigidity_report {
    int n_robots, n_edges;
    int dimension; /* 2 or 3 */
    bool checked;  /* false: a 3-D swarm above RIGIDITY_SVD_MAX, not analysed */
    int rank;      /* of the rigidity matrix (its generic rank with the pebble game) */
    int expected;  /* 2N - 3 for N >= 2, 0 for N = 1; 3-D: 3N - 6 for N >= 3, N(N-1)/2 below */
    bool rigid;    /* rank == expected */
    bool generic;  /* the pebble game (else the SVD at the positions) */
    int n_parts;   /* rigid parts found: all of them (SVD), or the first edge's (pebble game) */
    int *part_start;  /* n_parts + 1; owned */
    int *part_robots; /* robots of part k: part_robots[part_start[k] .. part_start[k+1]); owned */
} rigidity_report;

/* positions: 2 per robot; edges: robot index pairs. Returns 0, or -1 (memory, LAPACK). */
int rigidity_analyze(int n_robots, const double *positions, int n_edges, const int (*edges)[2],
                     rigidity_report *report);
/* The same in dimension 2 or 3 (positions: dimension per robot). */
int rigidity_analyze_in(int dimension, int n_robots, const double *positions, int n_edges, const int (*edges)[2],
                        rigidity_report *report);
/* The expected (full) rank of N robots in dimension D: DN - D(D+1)/2, or N(N-1)/2 for N < D. */
int rigidity_expected_rank(int dimension, int n_robots);
/* The pebble game only (for large N, and to check it against the SVD in tests). */
int rigidity_pebble(int n_robots, int n_edges, const int (*edges)[2], rigidity_report *report);
/* From the parameters at t_start (simulation.dimension's positions). */
int rigidity_analyze_params(const apf_params *params, rigidity_report *report);
void rigidity_destroy(rigidity_report *report);

/* The full rank's formula for the messages: "2N - 3", "3N - 6" or "N(N-1)/2". */
const char *rigidity_rank_formula(const rigidity_report *report);
/* The lines --check prints, each starting with prefix. */
void rigidity_print(FILE *stream, const char *prefix, const apf_params *params, const rigidity_report *report);

#endif

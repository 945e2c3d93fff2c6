/* Formation rigidity (docs/model.md, "Rigidity of the formation graph"): a formation
 * graph holds its shape only if it is infinitesimally rigid at t_start, i.e. the E x 2N
 * rigidity matrix (row of edge (i, j): r_ij^T in robot i's columns, -r_ij^T in j's) has
 * rank 2N - 3 (N >= 2). For N <= RIGIDITY_SVD_MAX robots the rank comes from LAPACK's
 * SVD (dgesvd) at the actual positions, and the rigid parts from its null space; above,
 * from the (2,3) pebble game (generic rigidity, time ~ N E at worst), with the rigid part
 * of the first edge. Pure: plain arrays, no MPI, no files. */
#ifndef APFSIM_RIGIDITY_H
#define APFSIM_RIGIDITY_H

#include "base/params.h"

#include <stdbool.h>
#include <stdio.h>

enum { RIGIDITY_SVD_MAX = 100 };

typedef struct rigidity_report {
    int n_robots, n_edges;
    int rank;      /* of the rigidity matrix (its generic rank with the pebble game) */
    int expected;  /* 2N - 3 for N >= 2; 0 for N = 1 */
    bool rigid;    /* rank == expected */
    bool generic;  /* the pebble game (else the SVD at the positions) */
    int n_parts;   /* rigid parts found: all of them (SVD), or the first edge's (pebble game) */
    int *part_start;  /* n_parts + 1; owned */
    int *part_robots; /* robots of part k: part_robots[part_start[k] .. part_start[k+1]); owned */
} rigidity_report;

/* positions: 2 per robot; edges: robot index pairs. Returns 0, or -1 (memory, LAPACK). */
int rigidity_analyze(int n_robots, const double *positions, int n_edges, const int (*edges)[2],
                     rigidity_report *report);
/* The pebble game only (for large N, and to check it against the SVD in tests). */
int rigidity_pebble(int n_robots, int n_edges, const int (*edges)[2], rigidity_report *report);
/* From the parameters at t_start. */
int rigidity_analyze_params(const apf_params *params, rigidity_report *report);
void rigidity_destroy(rigidity_report *report);

/* The lines --check prints, each starting with prefix. */
void rigidity_print(FILE *stream, const char *prefix, const apf_params *params, const rigidity_report *report);

#endif

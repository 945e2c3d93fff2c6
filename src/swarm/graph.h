/* Generated formation graphs (formation.edges = { type = ...; }) from the initial
 * positions: radius (pairs closer than r, a cell list), nearest (each robot's k nearest,
 * ties to the lower index, made symmetric; a cell list searched ring by ring) and
 * delaunay (Qhull's reentrant libqhull_r; co-circular cells triangulated by a rule of
 * apfsim's own, see graph.c). Edges come out sorted, (i, j) with i < j. Every search is
 * O(N log N) or better for points spread over their bounding box (grids, discs, files of
 * such): the cells are sized from the box (radius: the radius; nearest: about k + 1 robots
 * a cell), so a swarm of dense clusters far apart puts many robots in a cell and is
 * slower (a k-d tree would not be; not needed for the layouts apfsim makes). */
#ifndef APFSIM_GRAPH_H
#define APFSIM_GRAPH_H

#include "base/diagnostics.h"
#include "base/params.h"

#include <stddef.h>

/* A growing sorted-or-not list of edges. */
typedef struct graph_edges {
    int (*pairs)[2];
    size_t count, capacity;
} graph_edges;

/* The functions below take n points (xy: x0, y0, x1, y1, ...), append edges i < j to out
 * in sorted order (graph_finish sorts and removes repeats), and return 0, or -1 with a
 * message in error. */
int graph_radius(const double *xy, int n, double radius, graph_edges *out, char *error, size_t size);
int graph_nearest(const double *xy, int n, int k, graph_edges *out, char *error, size_t size);
int graph_delaunay(const double *xy, int n, graph_edges *out, char *error, size_t size);

/* Generates params->edges from params->graph and the robots' positions. */
int graph_generate(apf_params *params, const char *source, diagnostics *diag);

#endif

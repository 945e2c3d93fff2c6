/* Generated formation graphs (formation.edges = { type = ...; }) from the initial
 * positions: radius (pairs closer than r, a cell list), nearest (each robot's k nearest,
 * ties to the lower index, made symmetric; a cell list searched ring by ring) and
 * delaunay (Qhull's reentrant libqhull_r; co-circular cells triangulated by a rule of
 * apfsim's own, see graph.c); in 3-D nearest in R^3 and Qhull's tetrahedra (below). Edges come out sorted, (i, j) with i < j. Every search is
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
/* graph_radius: the pairs closer than radius with a queried end (query[i] != 0; every pair
 * if query is NULL). */
int graph_radius(const double *xy, int n, double radius, const unsigned char *query, graph_edges *out, char *error,
                 size_t size);
int graph_nearest(const double *xy, int n, int k, graph_edges *out, char *error, size_t size);
/* Each queried point's k nearest (all points if query is NULL), as directed pairs (i, j)
 * appended to out (out may be NULL), ties to the lower index; kth_d2[i] (if not NULL) the
 * squared distance of i's k-th nearest, HUGE_VAL when fewer than k others. */
int graph_nearest_directed(const double *xy, int n, int k, const unsigned char *query, graph_edges *out,
                           double *kth_d2, char *error, size_t size);
/* Appends the pair as (min, max). Returns 0 or -1 (memory). */
int graph_add(graph_edges *out, int i, int j);
/* Sorts the pairs and removes repeats. */
void graph_finish(graph_edges *out);
int graph_delaunay(const double *xy, int n, graph_edges *out, char *error, size_t size);

/* In 3-D (simulation.dimension = 3). graph_nearest_directed_space: graph_nearest_directed
 * on n points of R^3, the first at first and each stride bytes after the one before (a
 * field of an array of structs), searched over the plane's cells of axes[0], axes[1] with
 * axes[2] a depth (the distances in R^3; a ring beyond is farther in the plane, so in
 * R^3). graph_space_axes: those axes for the box lo .. hi (the depth the axis of the
 * smallest extent): the same box gives the same axes, so the same sums of squares, the
 * same ties and the same edges, whoever searches (a whole swarm, a rank of a spread one).
 * graph_delaunay_3d:
 * n points xyz (x0, y0, z0, x1, ...), the edges of Qhull's 3-D Delaunay tetrahedra ('Qt':
 * co-spherical cells split into tetrahedra, as scipy.spatial.Delaunay's); coplanar points
 * get the plane's Delaunay graph in their plane (collinear ones the path), robots at the
 * same position are refused. */
void graph_space_axes(const double lo[3], const double hi[3], int axes[3]);
int graph_nearest_directed_space(const double *first, size_t stride, int n, int k, const int axes[3],
                                 const unsigned char *query, graph_edges *out, double *kth_d2, char *error,
                                 size_t size);
int graph_delaunay_3d(const double *xyz, int n, graph_edges *out, char *error, size_t size);

/* The checks of the counts alone (nearest: k < N, k N within APF_EDGES_MAX), for a
 * spread swarm whose edges are made at setup. Returns 0, or -1 with the problem in diag. */
int graph_check_counts(const apf_params *params, const char *source, diagnostics *diag);
/* Generates params->edges from params->graph and the robots' positions. */
int graph_generate(apf_params *params, const char *source, diagnostics *diag);

#endif

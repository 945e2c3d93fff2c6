/* Generated formation graphs (see graph.h).
 *
 * Delaunay and degenerate points: Qhull ("d Qbb Qc Qz Q12", no 'Qt', no joggle 'QJ', so
 * nothing random) merges the triangles of co-circular points into one convex facet (a
 * grid's unit squares, a polygon's whole circle). apfsim triangulates each such facet
 * itself, as a fan from its lowest-index robot: on a grid, square (row, col) gets the
 * diagonal from robot row * cols + col (lower left) to (row + 1) * cols + col + 1 (upper
 * right). The result depends on the positions and the robot order only. Collinear point
 * sets (a 1-row grid) have no triangles: their Delaunay graph is the path through the
 * points in order along the line. Robots at (nearly) the same position are refused. */
#define _POSIX_C_SOURCE 200809L
#include "swarm/graph.h"

#include "swarm/cells.h"
#include "base/diagnostics.h"
#include "base/params.h"
#include "base/util.h"

#include <libqhull_r/qhull_ra.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------------------------------ */
/* Edge lists                                                                            */
/* ------------------------------------------------------------------------------------ */

static int edges_add_directed(graph_edges *out, int i, int j)
{
    if (out->count == out->capacity) {
        size_t capacity = out->capacity ? 2 * out->capacity : 1024;
        void *grown = realloc(out->pairs, capacity * sizeof *out->pairs);
        if (!grown) return -1;
        out->pairs = grown;
        out->capacity = capacity;
    }
    out->pairs[out->count][0] = i;
    out->pairs[out->count][1] = j;
    ++out->count;
    return 0;
}

int graph_add(graph_edges *out, int i, int j) { return edges_add_directed(out, i < j ? i : j, i < j ? j : i); }


static int compare_pairs(const void *a, const void *b)
{
    const int *x = a, *y = b;
    if (x[0] != y[0]) return x[0] < y[0] ? -1 : 1;
    return (x[1] > y[1]) - (x[1] < y[1]);
}

/* Sorts and removes repeats. */
static void edges_finish(graph_edges *out)
{
    if (out->count == 0) return;
    bool sorted = true; /* radius edges come out sorted already */
    for (size_t e = 1; e < out->count && sorted; ++e)
        sorted = compare_pairs(out->pairs[e - 1], out->pairs[e]) < 0;
    if (!sorted) qsort(out->pairs, out->count, sizeof *out->pairs, compare_pairs);
    size_t kept = 1;
    for (size_t e = 1; e < out->count; ++e)
        if (out->pairs[e][0] != out->pairs[kept - 1][0] || out->pairs[e][1] != out->pairs[kept - 1][1]) {
            out->pairs[kept][0] = out->pairs[e][0];
            out->pairs[kept][1] = out->pairs[e][1];
            ++kept;
        }
    out->count = kept;
}

void graph_finish(graph_edges *out) { edges_finish(out); }

static void bounding_box(const double *xy, int n, double box[4])
{
    box[0] = box[2] = xy[0];
    box[1] = box[3] = xy[1];
    for (int i = 1; i < n; ++i) {
        box[0] = fmin(box[0], xy[2 * i]);
        box[1] = fmin(box[1], xy[2 * i + 1]);
        box[2] = fmax(box[2], xy[2 * i]);
        box[3] = fmax(box[3], xy[2 * i + 1]);
    }
}

/* A cell list packed by cell: the robots of each cell lie next to each other in sx, sy,
 * sid (so a search reads memory in order, whatever the robots' order), and the cells are
 * found through an open-addressing hash of their coordinates (memory O(N) however far
 * apart the robots are). A slot names its cell by its first robot (sid[slot_start], the
 * lowest index in the cell, whose cx, cy are the cell's): 8 bytes a slot, not 16. */
typedef struct cell_grid {
    cells coords;          /* origin and cell size; cx, cy of every robot */
    size_t mask;           /* hash slots - 1 */
    int *slot_start;       /* per slot: first robot in sx, sy, sid; -1: empty slot */
    int *slot_count;
    double *sx, *sy;       /* positions, grouped by cell */
    int *sid;              /* robot indices, grouped by cell */
} cell_grid;

static void grid_destroy(cell_grid *g)
{
    cells_destroy(&g->coords);
    free(g->slot_start);
    free(g->slot_count);
    free(g->sx);
    free(g->sy);
    free(g->sid);
    memset(g, 0, sizeof *g);
}

/* The slot of cell (cx, cy) (or the empty slot it would take). counting: grid_build's
 * first pass, when a slot holds its first robot itself; later it holds that robot's place
 * in sid. */
static size_t grid_slot_of(const cell_grid *g, int cx, int cy, bool counting)
{
    size_t s = (size_t)(apf_cell_hash(cx, cy) & g->mask);
    const int *rcx = g->coords.cx, *rcy = g->coords.cy;
    for (; g->slot_start[s] >= 0; s = (s + 1) & g->mask) {
        int first = counting ? g->slot_start[s] : g->sid[g->slot_start[s]];
        if (rcx[first] == cx && rcy[first] == cy) break;
    }
    return s;
}

static size_t grid_slot(const cell_grid *g, int cx, int cy) { return grid_slot_of(g, cx, cy, false); }

/* The robots of cell (cx, cy): sid[*begin .. *end). */
static void grid_cell(const cell_grid *g, int cx, int cy, int *begin, int *end)
{
    size_t s = grid_slot(g, cx, cy);
    *begin = g->slot_start[s] < 0 ? 0 : g->slot_start[s];
    *end = g->slot_start[s] < 0 ? 0 : g->slot_start[s] + g->slot_count[s];
}

static int grid_build(cell_grid *g, const double *xy, int n, double size)
{
    memset(g, 0, sizeof *g);
    double box[4];
    bounding_box(xy, n, box);
    size_t slots = 16;
    while (slots < 2 * (size_t)n)
        slots *= 2;
    g->mask = slots - 1;
    g->slot_start = malloc(slots * sizeof *g->slot_start);
    g->slot_count = calloc(slots, sizeof *g->slot_count);
    g->sx = malloc((size_t)n * sizeof *g->sx);
    g->sy = malloc((size_t)n * sizeof *g->sy);
    g->sid = malloc((size_t)n * sizeof *g->sid);
    /* only the coordinates of the cell list: no buckets */
    g->coords = (cells){.x0 = box[0], .y0 = box[1], .inverse = 1.0 / size};
    g->coords.cx = malloc((size_t)n * sizeof *g->coords.cx);
    g->coords.cy = malloc((size_t)n * sizeof *g->coords.cy);
    bool ok = g->slot_start && g->slot_count && g->sx && g->sy && g->sid &&
              g->coords.cx && g->coords.cy;
    if (!ok) {
        grid_destroy(g);
        return -1;
    }
    for (size_t s = 0; s < slots; ++s)
        g->slot_start[s] = -1;
    int *cx = g->coords.cx, *cy = g->coords.cy;
    for (int i = 0; i < n; ++i) {
        cells_coords(&g->coords, xy + 2 * i, &cx[i], &cy[i]);
        size_t s = grid_slot_of(g, cx[i], cy[i], true);
        if (g->slot_start[s] < 0) g->slot_start[s] = i; /* the cell's first robot */
        g->slot_count[s]++;
    }
    int start = 0;
    for (size_t s = 0; s < slots; ++s)
        if (g->slot_start[s] >= 0) { /* the first robot placed at once: it names the cell */
            int first = g->slot_start[s];
            g->slot_start[s] = start;
            start += g->slot_count[s];
            g->slot_count[s] = 1;
            g->sx[g->slot_start[s]] = xy[2 * first];
            g->sy[g->slot_start[s]] = xy[2 * first + 1];
            g->sid[g->slot_start[s]] = first;
        }
    for (int i = 0; i < n; ++i) {
        size_t s = grid_slot(g, cx[i], cy[i]);
        if (g->sid[g->slot_start[s]] == i) continue; /* placed above */
        int place = g->slot_start[s] + g->slot_count[s]++;
        g->sx[place] = xy[2 * i];
        g->sy[place] = xy[2 * i + 1];
        g->sid[place] = i;
    }
    return 0;
}

/* ------------------------------------------------------------------------------------ */
/* radius: every pair with |q_i - q_j|^2 < r^2, from cells of side r                     */
/* ------------------------------------------------------------------------------------ */

static int compare_ints(const void *a, const void *b)
{
    int x = *(const int *)a, y = *(const int *)b;
    return (x > y) - (x < y);
}

int graph_radius(const double *xy, int n, double radius, const unsigned char *query, graph_edges *out, char *error,
                 size_t size)
{
    cell_grid g;
    int *near = NULL;
    size_t near_capacity = 0;
    int status = -1;
    if (grid_build(&g, xy, n, radius) != 0) goto memory;
    const double r2 = radius * radius;
    /* robots in index order, each one's neighbours sorted: the pairs come out sorted */
    for (int i = 0; i < n; ++i) {
        size_t found = 0;
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
                int begin, end;
                grid_cell(&g, g.coords.cx[i] + dx, g.coords.cy[i] + dy, &begin, &end);
                for (int q = begin; q < end; ++q) {
                    double ex = xy[2 * i] - g.sx[q], ey = xy[2 * i + 1] - g.sy[q];
                    if (g.sid[q] <= i || ex * ex + ey * ey >= r2) continue;
                    if (query && !query[i] && !query[g.sid[q]]) continue;
                    if (found == near_capacity) {
                        size_t capacity = near_capacity ? 2 * near_capacity : 64;
                        int *grown = realloc(near, capacity * sizeof *near);
                        if (!grown) goto memory;
                        near = grown;
                        near_capacity = capacity;
                    }
                    near[found++] = g.sid[q];
                }
            }
        if (found > 1) qsort(near, found, sizeof *near, compare_ints);
        if (out->count + found > (size_t)APF_WHOLE_EDGES_MAX) { /* int-indexed: a whole swarm, a rank's share */
            snprintf(error, size, "radius %g gives more than %" PRId64 " edges: expected a smaller radius", radius,
                     APF_WHOLE_EDGES_MAX);
            goto done;
        }
        for (size_t f = 0; f < found; ++f)
            if (graph_add(out, i, near[f]) != 0) goto memory;
    }
    status = 0;
    goto done;
memory:
    snprintf(error, size, "out of memory");
done:
    free(near);
    grid_destroy(&g);
    return status;
}

/* ------------------------------------------------------------------------------------ */
/* nearest: each robot's k nearest by (|q_i - q_j|^2, j), searched ring by ring of cells */
/* ------------------------------------------------------------------------------------ */

typedef struct candidate {
    double d2;
    int j;
} candidate;

static bool closer(double d2, int j, const candidate *c) { return d2 < c->d2 || (d2 == c->d2 && j < c->j); }

/* graph_nearest_directed over the cells of the plane xy; depth (NULL in the plane) the
 * points' third coordinates, added to each distance: a robot in a ring beyond is farther
 * in the plane, so farther in R^3 too, and the search stops where the plane's does. */
static int nearest_directed(const double *xy, const double *depth, int n, int k, const unsigned char *query,
                            graph_edges *out, double *kth_d2, char *error, size_t size)
{
    double box[4];
    bounding_box(xy, n, box);
    double width = box[2] - box[0], height = box[3] - box[1], extent = fmax(width, height);
    /* about k + 1 robots per cell for points spread over the box (or along a line) */
    double side = fmax(sqrt(width * height * (k + 1) / n), extent * (k + 1) / n);
    if (!(side > 0)) side = 1;
    int rings = (int)fmin(ceil(extent / side) + 2, 1073741824.0);
    cell_grid g;
    candidate *best = malloc((size_t)(k > 0 ? k : 1) * sizeof *best);
    if (!best || grid_build(&g, xy, n, side) != 0) {
        free(best);
        snprintf(error, size, "out of memory");
        return -1;
    }
    int status = 0;
    for (int p = 0; p < n && status == 0; ++p) {
        int i = g.sid[p];
        if (query && !query[i]) continue;
        double x = g.sx[p], y = g.sy[p];
        int found = 0;
        for (int ring = 0; ring <= rings; ++ring) {
            /* the cells at Chebyshev distance ring from robot i's cell */
            for (int dy = -ring; dy <= ring; ++dy) {
                int step = (dy == -ring || dy == ring || ring == 0) ? 1 : 2 * ring; /* the ring only */
                for (int dx = -ring; dx <= ring; dx += step) {
                    int begin, end;
                    grid_cell(&g, g.coords.cx[i] + dx, g.coords.cy[i] + dy, &begin, &end);
                    for (int q = begin; q < end; ++q) {
                        int j = g.sid[q];
                        if (j == i) continue;
                        double ex = x - g.sx[q], ey = y - g.sy[q];
                        double d2 = ex * ex + ey * ey;
                        if (depth) {
                            double ez = depth[i] - depth[j];
                            d2 += ez * ez;
                        }
                        if (found == k && !closer(d2, j, &best[k - 1])) continue;
                        int slot = found < k ? found++ : k - 1;
                        while (slot > 0 && closer(d2, j, &best[slot - 1])) {
                            best[slot] = best[slot - 1];
                            --slot;
                        }
                        best[slot] = (candidate){d2, j};
                    }
                }
            }
            /* robots not seen yet lie in rings > ring: at least ring * side away */
            double reach = ring * side;
            if (found == k && best[k - 1].d2 < reach * reach) break;
        }
        if (kth_d2) kth_d2[i] = found == k && k > 0 ? best[k - 1].d2 : HUGE_VAL;
        for (int f = 0; f < found && out; ++f)
            if (edges_add_directed(out, i, best[f].j) != 0) {
                snprintf(error, size, "out of memory");
                status = -1;
                break;
            }
    }
    free(best);
    grid_destroy(&g);
    return status;
}

int graph_nearest_directed(const double *xy, int n, int k, const unsigned char *query, graph_edges *out,
                           double *kth_d2, char *error, size_t size)
{
    return nearest_directed(xy, NULL, n, k, query, out, kth_d2, error, size);
}

void graph_space_axes(const double lo[3], const double hi[3], int axes[3])
{
    int deep = 2; /* the axis of the smallest extent is the depth */
    for (int a = 1; a >= 0; --a)
        if (hi[a] - lo[a] < hi[deep] - lo[deep]) deep = a;
    axes[0] = deep == 0 ? 1 : 0;
    axes[1] = deep == 2 ? 1 : 2;
    axes[2] = deep;
}

int graph_nearest_directed_space(const double *first, size_t stride, int n, int k, const int axes[3],
                                 const unsigned char *query, graph_edges *out, double *kth_d2, char *error,
                                 size_t size)
{
    double *xy = malloc(2 * (size_t)(n > 0 ? n : 1) * sizeof *xy), *depth = malloc((size_t)(n > 0 ? n : 1) * sizeof *depth);
    if (!xy || !depth) {
        free(xy), free(depth);
        snprintf(error, size, "out of memory (%d robots)", n);
        return -1;
    }
    const char *at = (const char *)first;
    for (int i = 0; i < n; ++i, at += stride) {
        const double *q = (const double *)at;
        xy[2 * i] = q[axes[0]];
        xy[2 * i + 1] = q[axes[1]];
        depth[i] = q[axes[2]];
    }
    int status = nearest_directed(xy, depth, n, k, query, out, kth_d2, error, size);
    free(xy), free(depth);
    return status;
}

/* Directed pairs from before on made (min, max). */
static void undirect(graph_edges *out, size_t before)
{
    for (size_t e = before; e < out->count; ++e) /* undirected: (i, j) with i < j */
        if (out->pairs[e][0] > out->pairs[e][1]) {
            int t = out->pairs[e][0];
            out->pairs[e][0] = out->pairs[e][1];
            out->pairs[e][1] = t;
        }
}

int graph_nearest(const double *xy, int n, int k, graph_edges *out, char *error, size_t size)
{
    size_t before = out->count;
    if (graph_nearest_directed(xy, n, k, NULL, out, NULL, error, size) != 0) return -1;
    undirect(out, before);
    return 0;
}

/* ------------------------------------------------------------------------------------ */
/* delaunay                                                                              */
/* ------------------------------------------------------------------------------------ */

typedef struct angle_of {
    double angle;
    int point;
} angle_of;

static int compare_angles(const void *a, const void *b)
{
    const angle_of *x = a, *y = b;
    if (x->angle != y->angle) return x->angle < y->angle ? -1 : 1;
    return (x->point > y->point) - (x->point < y->point);
}

/* The path through collinear points, in order along their line. */
static int collinear_path(const double *xy, int n, const double direction[2], graph_edges *out)
{
    angle_of *order = malloc((size_t)n * sizeof *order);
    if (!order) return -1;
    for (int i = 0; i < n; ++i)
        order[i] = (angle_of){(xy[2 * i] - xy[0]) * direction[0] + (xy[2 * i + 1] - xy[1]) * direction[1], i};
    qsort(order, (size_t)n, sizeof *order, compare_angles);
    int status = 0;
    for (int i = 1; i < n && status == 0; ++i)
        status = graph_add(out, order[i - 1].point, order[i].point);
    free(order);
    return status;
}

/* A direction along which all points lie (within rounding), or false if they span the plane. */
static bool all_collinear(const double *xy, int n, double direction[2])
{
    double box[4];
    bounding_box(xy, n, box);
    double extent = fmax(box[2] - box[0], box[3] - box[1]);
    int far = 0;
    double far_d2 = 0;
    for (int i = 1; i < n; ++i) {
        double ex = xy[2 * i] - xy[0], ey = xy[2 * i + 1] - xy[1];
        if (ex * ex + ey * ey > far_d2) {
            far_d2 = ex * ex + ey * ey;
            far = i;
        }
    }
    if (far == 0) {
        direction[0] = 1;
        direction[1] = 0;
        return true;
    }
    double length = sqrt(far_d2);
    direction[0] = (xy[2 * far] - xy[0]) / length;
    direction[1] = (xy[2 * far + 1] - xy[1]) / length;
    for (int i = 1; i < n; ++i) {
        double ex = xy[2 * i] - xy[0], ey = xy[2 * i + 1] - xy[1];
        if (fabs(ex * direction[1] - ey * direction[0]) > 1e-12 * extent) return false;
    }
    return true;
}

/* Robots at the same position (within 1e-12 of the extent), found by sorting. */
static int find_coincident(const double *xy, int n, int *a, int *b)
{
    angle_of *order = malloc((size_t)n * sizeof *order);
    if (!order) return -1;
    for (int i = 0; i < n; ++i)
        order[i] = (angle_of){xy[2 * i], i};
    qsort(order, (size_t)n, sizeof *order, compare_angles);
    double box[4];
    bounding_box(xy, n, box);
    double tolerance = 1e-12 * fmax(fmax(box[2] - box[0], box[3] - box[1]), 1e-300);
    int found = 0;
    /* same x within tolerance, then same y: a window scan over the x order */
    for (int s = 0; s < n && !found; ++s)
        for (int t = s + 1; t < n && order[t].angle - order[s].angle <= tolerance; ++t) {
            int i = order[s].point, j = order[t].point;
            if (fabs(xy[2 * i + 1] - xy[2 * j + 1]) <= tolerance) {
                *a = i < j ? i : j;
                *b = i < j ? j : i;
                found = 1;
                break;
            }
        }
    free(order);
    return found;
}

typedef struct morton_key {
    uint64_t key;
    int point;
} morton_key;

static int compare_morton(const void *a, const void *b)
{
    const morton_key *x = a, *y = b;
    if (x->key != y->key) return x->key < y->key ? -1 : 1;
    return (x->point > y->point) - (x->point < y->point);
}

/* The bits of a 21-bit v spread to the even bits of the result. */
static uint64_t spread_bits(uint64_t v)
{
    v &= 0x1fffff;
    v = (v | v << 32) & 0x1f00000000ffffULL;
    v = (v | v << 16) & 0x1f0000ff0000ffULL;
    v = (v | v << 8) & 0x100f00f00f00f00fULL;
    v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
    v = (v | v << 2) & 0x1249249249249249ULL;
    return v;
}

/* order[k] = the point with the k-th Morton key of its cell (2^21 cells a side). */
static int morton_order(const double *xy, int n, int *order)
{
    morton_key *keys = malloc((size_t)n * sizeof *keys);
    if (!keys) return -1;
    double box[4];
    bounding_box(xy, n, box);
    double extent = fmax(box[2] - box[0], box[3] - box[1]);
    double scale = extent > 0 ? 2097151.0 / extent : 0;
    for (int i = 0; i < n; ++i) {
        uint64_t cx = (uint64_t)((xy[2 * i] - box[0]) * scale);
        uint64_t cy = (uint64_t)((xy[2 * i + 1] - box[1]) * scale);
        keys[i] = (morton_key){spread_bits(cx) | spread_bits(cy) << 1, i};
    }
    qsort(keys, (size_t)n, sizeof *keys, compare_morton);
    for (int i = 0; i < n; ++i)
        order[i] = keys[i].point;
    free(keys);
    return 0;
}

int graph_delaunay(const double *xy, int n, graph_edges *out, char *error, size_t size)
{
    int a, b;
    int coincident = n >= 2 ? find_coincident(xy, n, &a, &b) : 0;
    if (coincident < 0) {
        snprintf(error, size, "out of memory");
        return -1;
    }
    if (coincident) {
        snprintf(error, size, "robots %d and %d start at the same position (%g, %g): a Delaunay graph needs "
                              "distinct positions",
                 a, b, xy[2 * a], xy[2 * a + 1]);
        return -1;
    }
    double direction[2] = {1, 0};
    if (n < 3 || all_collinear(xy, n, direction)) {
        if (n < 2) return 0;
        if (collinear_path(xy, n, direction, out) != 0) {
            snprintf(error, size, "out of memory");
            return -1;
        }
        edges_finish(out);
        return 0;
    }

    /* Qhull gets the points in Morton (Z-curve) order of their cells: its point location
     * walks fewer facets (about 1.4x faster at 10^6); ids map back through order[]. */
    coordT *points = malloc(2 * (size_t)n * sizeof *points);
    int *order = malloc((size_t)n * sizeof *order);
    angle_of *fan = NULL;
    size_t fan_capacity = 0;
    if (!points || !order || morton_order(xy, n, order) != 0) {
        free(points);
        free(order);
        snprintf(error, size, "out of memory");
        return -1;
    }
    for (int i = 0; i < n; ++i) {
        points[2 * i] = xy[2 * order[i]];
        points[2 * i + 1] = xy[2 * order[i] + 1];
    }
    char *messages = NULL;
    size_t messages_length = 0;
    FILE *errors = open_memstream(&messages, &messages_length);
    qhT qh_qh;
    qhT *qh = &qh_qh;
    qh_zero(qh, errors);
    char options[] = "qhull d Qbb Qc Qz Q12";
    int status = 0;
    int exitcode = qh_new_qhull(qh, 2, n, points, False, options, NULL, errors);
    if (exitcode != 0) {
        if (errors) fflush(errors);
        snprintf(error, size, "Qhull failed (code %d): %.300s", exitcode, messages ? messages : "");
        status = -1;
    } else {
        facetT *facet;
        vertexT *vertex, **vertexp;
        FORALLfacets
        {
            if (facet->upperdelaunay || status != 0) continue;
            size_t m = 0;
            double cx = 0, cy = 0;
            FOREACHvertex_(facet->vertices)
            {
                int id = qh_pointid(qh, vertex->point);
                if (id < 0 || id >= n) continue;
                id = order[id];
                if (m == fan_capacity) {
                    size_t capacity = fan_capacity ? 2 * fan_capacity : 16;
                    angle_of *grown = realloc(fan, capacity * sizeof *fan);
                    if (!grown) {
                        status = -1;
                        break;
                    }
                    fan = grown;
                    fan_capacity = capacity;
                }
                fan[m++].point = id;
                cx += xy[2 * id];
                cy += xy[2 * id + 1];
            }
            if (status != 0 || m < 2) continue;
            cx /= (double)m;
            cy /= (double)m;
            for (size_t v = 0; v < m; ++v)
                fan[v].angle = atan2(xy[2 * fan[v].point + 1] - cy, xy[2 * fan[v].point] - cx);
            qsort(fan, m, sizeof *fan, compare_angles);
            size_t low = 0;
            for (size_t v = 1; v < m; ++v)
                if (fan[v].point < fan[low].point) low = v;
            /* the boundary of the facet, and a fan from its lowest-index robot */
            for (size_t v = 0; v < m && status == 0; ++v)
                status = graph_add(out, fan[v].point, fan[(v + 1) % m].point);
            for (size_t v = 2; v + 1 < m && status == 0; ++v)
                status = graph_add(out, fan[low].point, fan[(low + v) % m].point);
        }
        if (status != 0) snprintf(error, size, "out of memory");
    }
    int curlong, totlong;
    qh_freeqhull(qh, !qh_ALL);
    qh_memfreeshort(qh, &curlong, &totlong);
    if (errors) fclose(errors);
    free(messages);
    free(points);
    free(order);
    free(fan);
    if (status == 0) edges_finish(out);
    return status;
}

/* ------------------------------------------------------------------------------------ */
/* delaunay in 3-D: the edges of Qhull's tetrahedra                                      */
/* ------------------------------------------------------------------------------------ */

static double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static void minus3(const double *a, const double *b, double *d)
{
    d[0] = a[0] - b[0];
    d[1] = a[1] - b[1];
    d[2] = a[2] - b[2];
}

/* The largest side of the points' bounding box (1e-300 at least). */
static double extent_3d(const double *xyz, int n)
{
    double lo[3] = {xyz[0], xyz[1], xyz[2]}, hi[3] = {xyz[0], xyz[1], xyz[2]};
    for (int i = 1; i < n; ++i)
        for (int a = 0; a < 3; ++a) {
            lo[a] = fmin(lo[a], xyz[3 * i + a]);
            hi[a] = fmax(hi[a], xyz[3 * i + a]);
        }
    return fmax(fmax(fmax(hi[0] - lo[0], hi[1] - lo[1]), hi[2] - lo[2]), 1e-300);
}

/* Robots at the same position in R^3 (within 1e-12 of the extent), found by sorting on x. */
static int find_coincident_3d(const double *xyz, int n, int *a, int *b)
{
    angle_of *order = malloc((size_t)n * sizeof *order);
    if (!order) return -1;
    for (int i = 0; i < n; ++i)
        order[i] = (angle_of){xyz[3 * i], i};
    qsort(order, (size_t)n, sizeof *order, compare_angles);
    double tolerance = 1e-12 * extent_3d(xyz, n);
    int found = 0;
    for (int s = 0; s < n && !found; ++s)
        for (int t = s + 1; t < n && order[t].angle - order[s].angle <= tolerance; ++t) {
            int i = order[s].point, j = order[t].point;
            if (fabs(xyz[3 * i + 1] - xyz[3 * j + 1]) <= tolerance && fabs(xyz[3 * i + 2] - xyz[3 * j + 2]) <= tolerance) {
                *a = i < j ? i : j;
                *b = i < j ? j : i;
                found = 1;
                break;
            }
        }
    free(order);
    return found;
}

/* Whether the points lie in a plane (within 1e-12 of the extent): then u, w are an
 * orthonormal basis of it (through point 0; w = 0 when they lie on a line). */
static bool all_coplanar(const double *xyz, int n, double u[3], double w[3])
{
    const double extent = extent_3d(xyz, n), tolerance = 1e-12 * extent;
    int far = 0;
    double far_d2 = 0, e[3];
    for (int i = 1; i < n; ++i) {
        minus3(xyz + 3 * i, xyz, e);
        if (dot3(e, e) > far_d2) far_d2 = dot3(e, e), far = i;
    }
    u[0] = 1, u[1] = u[2] = 0;
    w[0] = w[1] = w[2] = 0;
    if (far == 0) return true;
    minus3(xyz + 3 * far, xyz, u);
    double length = sqrt(far_d2);
    for (int a = 0; a < 3; ++a)
        u[a] /= length;
    double off_d2 = 0; /* the point farthest from the line through 0 along u */
    for (int i = 1; i < n; ++i) {
        minus3(xyz + 3 * i, xyz, e);
        double along = dot3(e, u), d2 = dot3(e, e) - along * along;
        if (d2 > off_d2) {
            off_d2 = d2;
            for (int a = 0; a < 3; ++a)
                w[a] = e[a] - along * u[a];
        }
    }
    if (!(sqrt(off_d2) > tolerance)) { /* on a line */
        w[0] = w[1] = w[2] = 0;
        return true;
    }
    double off = sqrt(off_d2);
    for (int a = 0; a < 3; ++a)
        w[a] /= off;
    double normal[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    for (int i = 1; i < n; ++i) {
        minus3(xyz + 3 * i, xyz, e);
        if (fabs(dot3(e, normal)) > tolerance) return false;
    }
    return true;
}

/* order[k] = the point with the k-th 3-D Morton key of its cell (2^21 cells a side). */
static int morton_order_3d(const double *xyz, int n, int *order)
{
    morton_key *keys = malloc((size_t)n * sizeof *keys);
    if (!keys) return -1;
    double lo[3] = {xyz[0], xyz[1], xyz[2]};
    for (int i = 1; i < n; ++i)
        for (int a = 0; a < 3; ++a)
            lo[a] = fmin(lo[a], xyz[3 * i + a]);
    double scale = 2097151.0 / extent_3d(xyz, n);
    for (int i = 0; i < n; ++i) {
        uint64_t c[3];
        for (int a = 0; a < 3; ++a)
            c[a] = (uint64_t)fmin((xyz[3 * i + a] - lo[a]) * scale, 2097151.0);
        keys[i] = (morton_key){spread_bits(c[0]) | spread_bits(c[1]) << 1 | spread_bits(c[2]) << 2, i};
    }
    qsort(keys, (size_t)n, sizeof *keys, compare_morton);
    for (int i = 0; i < n; ++i)
        order[i] = keys[i].point;
    free(keys);
    return 0;
}

int graph_delaunay_3d(const double *xyz, int n, graph_edges *out, char *error, size_t size)
{
    int a, b;
    int coincident = n >= 2 ? find_coincident_3d(xyz, n, &a, &b) : 0;
    if (coincident < 0) {
        snprintf(error, size, "out of memory");
        return -1;
    }
    if (coincident) {
        snprintf(error, size, "robots %d and %d start at the same position (%g, %g, %g): a Delaunay graph needs "
                              "distinct positions",
                 a, b, xyz[3 * a], xyz[3 * a + 1], xyz[3 * a + 2]);
        return -1;
    }
    if (n < 2) return 0;
    double u[3], w[3];
    if (all_coplanar(xyz, n, u, w)) { /* (3 points always) the plane's Delaunay graph in the points' plane */
        double *plane = malloc(2 * (size_t)n * sizeof *plane);
        if (!plane) {
            snprintf(error, size, "out of memory");
            return -1;
        }
        for (int i = 0; i < n; ++i) {
            double e[3];
            minus3(xyz + 3 * i, xyz, e);
            plane[2 * i] = dot3(e, u);
            plane[2 * i + 1] = dot3(e, w);
        }
        int status = graph_delaunay(plane, n, out, error, size);
        free(plane);
        return status;
    }
    /* Qhull's 3-D Delaunay triangulation, 'Qt': merged cells of co-spherical points (a
     * grid's cubes) come out as tetrahedra too (some flat), as scipy.spatial.Delaunay's */
    coordT *points = malloc(3 * (size_t)n * sizeof *points);
    int *order = malloc((size_t)n * sizeof *order);
    if (!points || !order || morton_order_3d(xyz, n, order) != 0) {
        free(points);
        free(order);
        snprintf(error, size, "out of memory");
        return -1;
    }
    for (int i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c)
            points[3 * i + c] = xyz[3 * order[i] + c];
    char *messages = NULL;
    size_t messages_length = 0;
    FILE *errors = open_memstream(&messages, &messages_length);
    qhT qh_qh;
    qhT *qh = &qh_qh;
    qh_zero(qh, errors);
    char options[] = "qhull d Qbb Qc Qz Q12 Qt";
    int status = 0;
    int exitcode = qh_new_qhull(qh, 3, n, points, False, options, NULL, errors);
    if (exitcode != 0) {
        if (errors) fflush(errors);
        snprintf(error, size, "Qhull failed (code %d): %.300s", exitcode, messages ? messages : "");
        status = -1;
    } else {
        facetT *facet;
        vertexT *vertex, **vertexp;
        FORALLfacets
        {
            if (facet->upperdelaunay || status != 0) continue;
            int ids[8], m = 0;
            FOREACHvertex_(facet->vertices)
            {
                int id = qh_pointid(qh, vertex->point);
                if (id >= 0 && id < n && m < 8) ids[m++] = order[id];
            }
            for (int x = 0; x < m && status == 0; ++x) /* every pair of the tetrahedron's corners */
                for (int y = x + 1; y < m && status == 0; ++y)
                    status = graph_add(out, ids[x], ids[y]);
        }
        if (status != 0) snprintf(error, size, "out of memory");
    }
    int curlong, totlong;
    qh_freeqhull(qh, !qh_ALL);
    qh_memfreeshort(qh, &curlong, &totlong);
    if (errors) fclose(errors);
    free(messages);
    free(points);
    free(order);
    if (status == 0) edges_finish(out);
    return status;
}

/* ------------------------------------------------------------------------------------ */
/* From the parameters                                                                   */
/* ------------------------------------------------------------------------------------ */

int graph_check_counts(const apf_params *params, const char *source, diagnostics *diag)
{
    const apf_graph *graph = &params->graph;
    apf_index n = params->n_robots, most = params->spread ? APF_EDGES_MAX : APF_WHOLE_EDGES_MAX;
    if (graph->kind == GRAPH_NEAREST && graph->k >= n) {
        diagnostics_add_at(diag, source, graph->head.line, "formation.edges.k",
                           "expected k < the number of robots (%" PRId64 "), got %ld", n, graph->k);
        return -1;
    }
    if (graph->kind == GRAPH_DELAUNAY && n > APF_DELAUNAY_MAX_ROBOTS) {
        diagnostics_add_at(diag, source, graph->head.line, "formation.edges",
                           "type \"delaunay\" is made from the whole swarm on every rank, up to %ld robots: "
                           "got %" PRId64 "; for larger swarms use type = \"radius\" or \"nearest\" (each rank "
                           "makes its share)",
                           APF_DELAUNAY_MAX_ROBOTS, n);
        return -1;
    }
    if (graph->kind == GRAPH_NEAREST && graph->k > most / n) { /* k N, without overflow */
        diagnostics_add_at(diag, source, graph->head.line, "formation.edges",
                           "type \"nearest\": k = %ld on %" PRId64 " robots is more than %" PRId64 " edges", graph->k,
                           n, most);
        return -1;
    }
    return 0;
}

/* 3-D radius edges (simulation.dimension = 3): the plane's pairs closer than radius in x, y
 * hold every pair closer in R^3 (|dq| >= |(dx, dy)|); those closer in R^3 are kept, in
 * their order (the z from params->robots_z). */
static void keep_within_3d(const apf_params *params, double radius, graph_edges *out)
{
    size_t kept = 0;
    const double r2 = radius * radius;
    for (size_t e = 0; e < out->count; ++e) {
        int i = out->pairs[e][0], j = out->pairs[e][1];
        const double *qi = params->robots[i].position, *qj = params->robots[j].position;
        double dx = qi[0] - qj[0], dy = qi[1] - qj[1];
        double dz = params_robot_z(params, i).position - params_robot_z(params, j).position;
        if (dx * dx + dy * dy + dz * dz < r2) {
            out->pairs[kept][0] = i;
            out->pairs[kept][1] = j;
            ++kept;
        }
    }
    out->count = kept;
}

/* The nearest or Delaunay edges of a 3-D swarm. Nearest: the cells over the two axes of
 * the widest extents (a tall column or a flat layer keeps its few robots a cell), the
 * third a depth (graph_space_axes, from the swarm's box). */
static int generate_3d(const apf_params *params, int n, graph_edges *out, char *error, size_t size)
{
    double *xyz = malloc(3 * (size_t)(n > 0 ? n : 1) * sizeof *xyz);
    if (!xyz) {
        snprintf(error, size, "out of memory (%d robots)", n);
        return -1;
    }
    double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    for (int i = 0; i < n; ++i) {
        xyz[3 * i] = params->robots[i].position[0];
        xyz[3 * i + 1] = params->robots[i].position[1];
        xyz[3 * i + 2] = params_robot_z(params, i).position;
        for (int a = 0; a < 3; ++a) {
            lo[a] = fmin(lo[a], xyz[3 * i + a]);
            hi[a] = fmax(hi[a], xyz[3 * i + a]);
        }
    }
    int status;
    if (params->graph.kind == GRAPH_DELAUNAY) {
        status = graph_delaunay_3d(xyz, n, out, error, size);
    } else {
        int axes[3];
        graph_space_axes(lo, hi, axes);
        size_t before = out->count;
        status = graph_nearest_directed_space(xyz, 3 * sizeof *xyz, n, (int)params->graph.k, axes, NULL, out, NULL,
                                              error, size);
        if (status == 0) undirect(out, before);
    }
    free(xyz);
    return status;
}

int graph_generate(apf_params *params, const char *source, diagnostics *diag)
{
    const apf_graph *graph = &params->graph;
    int n = (int)params->n_robots; /* a whole swarm: int (APF_WHOLE_ROBOTS_MAX) */
    char error[512] = "";
    if (graph_check_counts(params, source, diag) != 0) return -1;
    double *xy = malloc(2 * (size_t)(n > 0 ? n : 1) * sizeof *xy);
    graph_edges out = {0};
    int status = -1;
    if (xy) {
        for (int i = 0; i < n; ++i) {
            xy[2 * i] = params->robots[i].position[0];
            xy[2 * i + 1] = params->robots[i].position[1];
        }
        switch (params->dimension == 3 && graph->kind != GRAPH_RADIUS ? -1 : graph->kind) {
        case -1:
            status = generate_3d(params, n, &out, error, sizeof error);
            break;
        case GRAPH_RADIUS:
            status = graph_radius(xy, n, graph->radius, NULL, &out, error, sizeof error);
            if (status == 0 && params->dimension == 3) keep_within_3d(params, graph->radius, &out);
            break;
        case GRAPH_NEAREST:
            status = graph_nearest(xy, n, (int)graph->k, &out, error, sizeof error); /* k N checked */
            break;
        default:
            status = graph_delaunay(xy, n, &out, error, sizeof error);
            break;
        }
    } else {
        snprintf(error, sizeof error, "out of memory (%d robots)", n);
    }
    free(xy);
    if (status == 0) {
        edges_finish(&out);
        free(params->edges);
        params->edges = out.pairs;
        params->n_edges = (int)out.count;
        if (!params->edges) params->edges = calloc(1, sizeof *params->edges);
        return 0;
    }
    free(out.pairs);
    const char *kind = graph->kind == GRAPH_RADIUS    ? "radius"
                       : graph->kind == GRAPH_NEAREST ? "nearest"
                                                      : "delaunay";
    diagnostics_add_at(diag, source, graph->head.line, "formation.edges", "type \"%s\": %s", kind, error);
    return -1;
}

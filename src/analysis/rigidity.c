/* Rigidity of the formation graph (see rigidity.h). */
#include "analysis/rigidity.h"

#include <float.h>
#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

void rigidity_destroy(rigidity_report *r)
{
    free(r->part_start);
    free(r->part_robots);
    memset(r, 0, sizeof *r);
}

int rigidity_expected_rank(int dimension, int n)
{
    return n >= dimension ? dimension * n - dimension * (dimension + 1) / 2 : n * (n - 1) / 2;
}

static int expected_rank(int n) { return rigidity_expected_rank(2, n); }

/* |r| of an edge vector: the plane's hypot (its bits as before), or the norm in R^3 */
static double edge_length(const double *r, int dimension)
{
    return dimension == 2 ? hypot(r[0], r[1]) : sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
}

/* Appends a part (robots[0 .. count)) to the report; capacity grows as needed. */
static int add_part(rigidity_report *r, const int *robots, int count, int *capacity)
{
    int used = r->n_parts ? r->part_start[r->n_parts] : 0;
    int *start = realloc(r->part_start, (size_t)(r->n_parts + 2) * sizeof *start);
    if (!start) return -1;
    r->part_start = start;
    if (used + count > *capacity) {
        int grown = 2 * (used + count);
        int *robots_grown = realloc(r->part_robots, (size_t)grown * sizeof *robots_grown);
        if (!robots_grown) return -1;
        r->part_robots = robots_grown;
        *capacity = grown;
    }
    if (r->n_parts == 0) r->part_start[0] = 0;
    memcpy(r->part_robots + used, robots, (size_t)count * sizeof *robots);
    r->part_start[r->n_parts + 1] = used + count;
    r->n_parts++;
    return 0;
}

/* ------------------------------------------------------------------------------------ */
/* Exact: SVD of the rigidity matrix                                                     */
/* ------------------------------------------------------------------------------------ */

static int analyze_svd(int D, int n, const double *q, int ne, const int (*edges)[2], rigidity_report *r)
{
    const int cols = D * n, rows = ne > 0 ? ne : 1;
    double *R = calloc((size_t)rows * (size_t)cols, sizeof *R), *S = calloc((size_t)cols + 1, sizeof *S);
    double *VT = calloc((size_t)cols * (size_t)cols, sizeof *VT), *superb = calloc((size_t)cols + 1, sizeof *superb);
    char *pair = calloc((size_t)n * (size_t)n, 1);
    int *cluster = calloc((size_t)n, sizeof *cluster);
    char *in = calloc((size_t)n, 1), *covered = calloc((size_t)ne + 1, 1);
    int status = -1, capacity = 0;
    if (!R || !S || !VT || !superb || !pair || !cluster || !in || !covered) goto done;
    for (int e = 0; e < ne; ++e) {
        int i = edges[e][0], j = edges[e][1];
        double *row = R + (size_t)e * (size_t)cols;
        for (int c = 0; c < D; ++c) {
            double rc = q[D * i + c] - q[D * j + c];
            row[D * i + c] = rc;
            row[D * j + c] = -rc;
        }
    }
    int k_min = ne < cols ? ne : cols;
    if (ne > 0) {
        lapack_int info = LAPACKE_dgesvd(LAPACK_ROW_MAJOR, 'N', 'A', ne, cols, R, cols, S, NULL, 1, VT, cols, superb);
        if (info != 0) goto done;
    } else {
        for (int c = 0; c < cols; ++c)
            VT[(size_t)c * (size_t)cols + (size_t)c] = 1;
        k_min = 0;
    }
    double tol = (ne > cols ? ne : cols) * DBL_EPSILON * (k_min > 0 ? S[0] : 0) * 100;
    int rank = 0;
    while (rank < k_min && S[rank] > tol)
        ++rank;
    r->rank = rank;
    /* robots i, j move as one body under every infinitesimal motion: r_ij . (v_i - v_j) = 0
     * for the whole null space (rows rank .. cols - 1 of VT) */
    for (int i = 0; i < n; ++i)
        for (int j = i + 1; j < n; ++j) {
            double rij[3];
            for (int c = 0; c < D; ++c)
                rij[c] = q[D * i + c] - q[D * j + c];
            double length = edge_length(rij, D), worst = 0;
            for (int k = rank; k < cols; ++k) {
                const double *v = VT + (size_t)k * (size_t)cols;
                double rate = rij[0] * (v[D * i] - v[D * j]);
                for (int c = 1; c < D; ++c)
                    rate += rij[c] * (v[D * i + c] - v[D * j + c]);
                worst = fmax(worst, fabs(rate));
            }
            pair[(size_t)i * (size_t)n + (size_t)j] = pair[(size_t)j * (size_t)n + (size_t)i] = worst <= 1e-7 * length;
        }
    /* rigid parts: greedily grown from each edge not yet inside one, then lone robots */
    char *touched = in; /* robots in some part */
    for (int e = 0; e < ne; ++e) {
        if (covered[e]) continue;
        int count = 0;
        cluster[count++] = edges[e][0];
        cluster[count++] = edges[e][1];
        for (int k = 0; k < n; ++k) {
            if (k == edges[e][0] || k == edges[e][1]) continue;
            bool all = true;
            for (int m = 0; m < count && all; ++m)
                all = pair[(size_t)k * (size_t)n + (size_t)cluster[m]];
            if (all) cluster[count++] = k;
        }
        /* sort the part's robots */
        for (int a = 1; a < count; ++a)
            for (int b = a; b > 0 && cluster[b - 1] > cluster[b]; --b) {
                int t = cluster[b];
                cluster[b] = cluster[b - 1];
                cluster[b - 1] = t;
            }
        char *member = calloc((size_t)n, 1);
        if (!member) goto done;
        for (int m = 0; m < count; ++m)
            member[cluster[m]] = touched[cluster[m]] = 1;
        for (int f = 0; f < ne; ++f)
            if (member[edges[f][0]] && member[edges[f][1]]) covered[f] = 1;
        free(member);
        if (add_part(r, cluster, count, &capacity) != 0) goto done;
    }
    for (int i = 0; i < n; ++i)
        if (!touched[i] && add_part(r, &i, 1, &capacity) != 0) goto done;
    status = 0;
done:
    free(R);
    free(S);
    free(VT);
    free(superb);
    free(pair);
    free(cluster);
    free(in);
    free(covered);
    return status;
}

/* ------------------------------------------------------------------------------------ */
/* Generic: the (2,3) pebble game (Jacobs and Hendrickson 1997)                          */
/* ------------------------------------------------------------------------------------ */

typedef struct pebbles {
    int n;
    int *free;    /* free pebbles per vertex (0..2) */
    int *out;     /* 2 per vertex: heads of the edges it covers, -1 if none */
    int *seen;    /* search stamp per vertex */
    int *parent;  /* search tree */
    int *stack;
    int stamp;
} pebbles;

/* Depth-first search from v (already stamped) along covered edges for a free pebble on a
 * vertex not yet stamped; on success the path's edges are reversed and the pebble moves
 * to v. Returns 1 on success, 0 if none is reachable (every vertex reached is stamped). */
static int pebble_search(pebbles *g, int v)
{
    int top = 0;
    g->stack[top++] = v;
    g->parent[v] = -1;
    while (top > 0) {
        int x = g->stack[--top];
        for (int s = 0; s < 2; ++s) {
            int y = g->out[2 * x + s];
            if (y < 0 || g->seen[y] == g->stamp) continue;
            g->seen[y] = g->stamp;
            g->parent[y] = x;
            if (g->free[y] > 0) {
                /* reverse the path v -> ... -> y: each edge (p -> c) becomes (c -> p) */
                g->free[y]--;
                int c = y;
                while (g->parent[c] >= 0) {
                    int p = g->parent[c];
                    for (int t = 0; t < 2; ++t)
                        if (g->out[2 * p + t] == c) {
                            g->out[2 * p + t] = -1;
                            break;
                        }
                    for (int t = 0; t < 2; ++t)
                        if (g->out[2 * c + t] < 0) {
                            g->out[2 * c + t] = p;
                            break;
                        }
                    c = p;
                }
                g->free[v]++;
                return 1;
            }
            g->stack[top++] = y;
        }
    }
    return 0;
}

/* One more free pebble on v while u keeps its pebbles. */
static int pebble_gather(pebbles *g, int v, int u)
{
    g->stamp++;
    g->seen[v] = g->seen[u] = g->stamp;
    return pebble_search(g, v);
}

int rigidity_pebble(int n, int ne, const int (*edges)[2], rigidity_report *r)
{
    memset(r, 0, sizeof *r);
    r->n_robots = n;
    r->n_edges = ne;
    r->expected = expected_rank(n);
    r->dimension = 2;
    r->checked = true;
    r->generic = true;
    pebbles g = {.n = n};
    g.free = malloc((size_t)n * sizeof *g.free);
    g.out = malloc(2 * (size_t)n * sizeof *g.out);
    g.seen = calloc((size_t)n, sizeof *g.seen);
    g.parent = malloc((size_t)n * sizeof *g.parent);
    g.stack = malloc(((size_t)n + 1) * sizeof *g.stack); /* each vertex is pushed at most once */
    int *part = malloc((size_t)n * sizeof *part);
    int status = -1, capacity = 0;
    if (!g.free || !g.out || !g.seen || !g.parent || !g.stack || !part) goto done;
    for (int v = 0; v < n; ++v) {
        g.free[v] = 2;
        g.out[2 * v] = g.out[2 * v + 1] = -1;
    }
    int independent = 0;
    for (int e = 0; e < ne; ++e) {
        int u = edges[e][0], v = edges[e][1];
        while (g.free[u] + g.free[v] < 4) {
            int got = g.free[u] < 2 ? pebble_gather(&g, u, v) : pebble_gather(&g, v, u);
            if (!got) break;
        }
        if (g.free[u] + g.free[v] < 4) continue; /* redundant edge */
        g.free[u]--;
        g.out[2 * u + (g.out[2 * u] < 0 ? 0 : 1)] = v;
        ++independent;
    }
    r->rank = independent;
    r->rigid = independent == r->expected;
    /* the rigid part of the first edge: with 3 pebbles pinned on its ends, a vertex whose
     * search finds no free pebble is rigid with it, and so is every vertex that search
     * reached */
    if (ne > 0) {
        int u = edges[0][0], v = edges[0][1];
        while (g.free[u] < 2 && pebble_gather(&g, u, v))
            ;
        while (g.free[v] < 1 && pebble_gather(&g, v, u))
            ;
        char *rigid = calloc((size_t)n, 1);
        if (!rigid) goto done;
        rigid[u] = rigid[v] = 1;
        for (int w = 0; w < n; ++w) {
            if (rigid[w]) continue;
            g.stamp++;
            g.seen[u] = g.seen[v] = g.seen[w] = g.stamp;
            if (g.free[w] > 0) continue;
            int found = pebble_search(&g, w);
            if (found) {
                /* give the pebble back along no path: it stays on w, which is free to move */
                continue;
            }
            for (int x = 0; x < n; ++x)
                if (g.seen[x] == g.stamp) rigid[x] = 1;
        }
        int count = 0;
        for (int w = 0; w < n; ++w)
            if (rigid[w]) part[count++] = w;
        free(rigid);
        if (add_part(r, part, count, &capacity) != 0) goto done;
    }
    status = 0;
done:
    free(g.free);
    free(g.out);
    free(g.seen);
    free(g.parent);
    free(g.stack);
    free(part);
    if (status != 0) rigidity_destroy(r);
    return status;
}

int rigidity_analyze_in(int D, int n, const double *positions, int ne, const int (*edges)[2], rigidity_report *r)
{
    if (n > RIGIDITY_SVD_MAX && D == 2) return rigidity_pebble(n, ne, edges, r);
    memset(r, 0, sizeof *r);
    r->n_robots = n;
    r->n_edges = ne;
    r->dimension = D;
    r->expected = rigidity_expected_rank(D, n);
    if (n > RIGIDITY_SVD_MAX) return 0; /* 3-D: no counting test; not checked */
    r->checked = true;
    if (analyze_svd(D, n, positions, ne, edges, r) != 0) {
        rigidity_destroy(r);
        return -1;
    }
    r->rigid = r->rank == r->expected;
    return 0;
}

int rigidity_analyze(int n, const double *positions, int ne, const int (*edges)[2], rigidity_report *r)
{
    return rigidity_analyze_in(2, n, positions, ne, edges, r);
}

int rigidity_analyze_params(const apf_params *p, rigidity_report *r)
{
    const int D = p->dimension == 3 ? 3 : 2;
    double *q = malloc((size_t)D * (size_t)p->n_robots * sizeof *q);
    if (!q) return -1;
    for (int i = 0; i < p->n_robots; ++i) {
        q[D * i] = p->robots[i].position[0];
        q[D * i + 1] = p->robots[i].position[1];
        if (D == 3) q[D * i + 2] = params_robot_z(p, i).position;
    }
    int status = rigidity_analyze_in(D, (int)p->n_robots, q, (int)p->n_edges, (const int(*)[2])p->edges, r);
    free(q);
    return status;
}

/* Robot names of part k, at most limit of them. */
static void print_part(FILE *stream, const apf_params *p, const rigidity_report *r, int k, int limit)
{
    int count = r->part_start[k + 1] - r->part_start[k];
    fputc('{', stream);
    for (int m = 0; m < count && m < limit; ++m)
        fprintf(stream, "%s%s", m ? " " : "", p->robots[r->part_robots[r->part_start[k] + m]].name);
    if (count > limit) fprintf(stream, " ... %d robots", count);
    fputc('}', stream);
}

/* The full rank's formula: "2N - 3" (the plane), "3N - 6" (3-D, N >= 3), "N(N-1)/2" (N < 3). */
const char *rigidity_rank_formula(const rigidity_report *r)
{
    if (r->dimension != 3) return "2N - 3";
    return r->n_robots >= 3 ? "3N - 6" : "N(N-1)/2";
}

void rigidity_print(FILE *stream, const char *prefix, const apf_params *p, const rigidity_report *r)
{
    const char *how = r->generic ? "generic rank by the (2,3) pebble game" : "SVD of the rigidity matrix at t_start";
    const char *full = rigidity_rank_formula(r);
    if (!r->checked) {
        fprintf(stream, "%srigidity: not checked in 3-D above %d robots (N = %d: no counting test such as the "
                "pebble game decides 3-D rigidity)\n", prefix, RIGIDITY_SVD_MAX, r->n_robots);
        return;
    }
    if (r->rigid) {
        fprintf(stream, "%srigidity: the formation graph is %srigid (rank %d = %s, %d edges; %s)\n", prefix,
                r->generic ? "generically " : "infinitesimally ", r->rank, full, r->n_edges, how);
        return;
    }
    fprintf(stream,
            "%srigidity: the formation graph is NOT rigid: rank %d < %s = %d (%d internal degree%s of freedom; "
            "%s): it cannot hold its shape whatever formation.stiffness is\n",
            prefix, r->rank, full, r->expected, r->expected - r->rank, r->expected - r->rank == 1 ? "" : "s", how);
    if (r->n_parts == 0) return;
    if (r->generic) {
        fprintf(stream, "%srigidity: the rigid part of the first edge: ", prefix);
        print_part(stream, p, r, 0, 20);
        fputc('\n', stream);
        return;
    }
    fprintf(stream, "%srigidity: its rigid parts (they move relative to each other):", prefix);
    for (int k = 0; k < r->n_parts && k < 12; ++k) {
        fputc(' ', stream);
        print_part(stream, p, r, k, 12);
    }
    if (r->n_parts > 12) fprintf(stream, " ... %d parts", r->n_parts);
    fputc('\n', stream);
}

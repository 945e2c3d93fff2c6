/* The contact search's candidate pairs (see contact_list.h). */
#include "swarm/contact_list.h"

#include "model/contact.h"
#include "swarm/cells.h"

#include <math.h>
#include <stdbool.h>
#include <stdlib.h>

static int append(contact_list *list, int u, int v, double gap)
{
    if (list->n_pairs == list->capacity) {
        long capacity = list->capacity > 0 ? 2 * list->capacity : 256;
        int(*grown)[2] = realloc(list->pair, (size_t)capacity * sizeof *grown);
        if (grown) list->pair = grown;
        double *grown_gap = realloc(list->gap, (size_t)capacity * sizeof *grown_gap);
        if (grown_gap) list->gap = grown_gap;
        if (!grown || !grown_gap) return -1;
        list->capacity = capacity;
    }
    list->pair[list->n_pairs][0] = u;
    list->pair[list->n_pairs][1] = v;
    list->gap[list->n_pairs++] = gap;
    return 0;
}

/* A pair with its gap, for the sort. */
typedef struct gap_pair {
    double gap;
    int u, v;
} gap_pair;

static int compare_gaps(const void *x, const void *y)
{
    const gap_pair *a = x, *b = y;
    if (a->gap != b->gap) return a->gap < b->gap ? -1 : 1;
    if (a->u != b->u) return a->u < b->u ? -1 : 1;
    return (a->v > b->v) - (a->v < b->v);
}

/* The pairs by increasing gap (the order of their evaluation does not matter: the smallest
 * separation breaks ties by pair, the contacts are sorted; only the watched prefix does). */
static int sort_by_gap(contact_list *list)
{
    if (list->n_pairs < 2) return 0;
    gap_pair *sorted = malloc((size_t)list->n_pairs * sizeof *sorted);
    if (!sorted) return -1;
    for (long k = 0; k < list->n_pairs; ++k)
        sorted[k] = (gap_pair){list->gap[k], list->pair[k][0], list->pair[k][1]};
    qsort(sorted, (size_t)list->n_pairs, sizeof *sorted, compare_gaps);
    for (long k = 0; k < list->n_pairs; ++k)
        list->gap[k] = sorted[k].gap, list->pair[k][0] = sorted[k].u, list->pair[k][1] = sorted[k].v;
    free(sorted);
    return 0;
}

/* The pairs below cut over a cell list of side cell: squares and their 9 neighbours in the
 * plane, cubes and their 27 in R^3 (space: a constant where inlined, so that neither loop
 * tests the dimension). */
static inline __attribute__((always_inline)) int build_pairs(contact_list *list, const contact_points *p, double cut,
                                                             double cell, bool space)
{
    const int n = p->n, dims = space ? 3 : 2, layers = space ? 1 : 0;
    const double *q0 = contact_points_q(p, 0);
    double low[3] = {q0[0], q0[1], space ? q0[2] : 0};
    for (int k = 1; k < n; ++k) {
        const double *q = contact_points_q(p, k);
        for (int d = 0; d < dims; ++d)
            low[d] = q[d] < low[d] ? q[d] : low[d];
    }
    cells c;
    if ((space ? cells_init_3d(&c, n, low[0], low[1], low[2], cell) : cells_init(&c, n, low[0], low[1], cell)) != 0)
        return -1;
    for (int k = 0; k < n; ++k)
        cells_insert(&c, k, contact_points_q(p, k));
    int status = 0;
    for (int u = 0; u < p->n_owned && status == 0; ++u) {
        const double *qu = contact_points_q(p, u);
        const double ru = contact_points_r(p, u);
        const apf_index iu = p->owned_index[u];
        for (int dx = -1; dx <= 1; ++dx)
            for (int dy = -1; dy <= 1; ++dy)
                for (int dz = -layers; dz <= layers; ++dz) {
                    int cx = c.cx[u] + dx, cy = c.cy[u] + dy, cz = space ? c.cz[u] + dz : 0;
                    for (int v = space ? cells_first_3d(&c, cx, cy, cz) : cells_first(&c, cx, cy); v >= 0 && status == 0;
                         v = cells_next(&c, v)) {
                        bool in = space ? cells_in_3d(&c, v, cx, cy, cz) : cells_in(&c, v, cx, cy);
                        if (!in || !(iu < contact_points_index(p, v))) continue;
                        const double *qv = contact_points_q(p, v);
                        double rv = contact_points_r(p, v);
                        double gap = space ? contact_separation_3d(qu, ru, qv, rv) : contact_separation(qu, ru, qv, rv);
                        if (!(gap < cut)) continue;
                        status = append(list, u, v, gap);
                        if (v >= p->n_owned && gap < list->ghost_gap) list->ghost_gap = gap;
                    }
                }
    }
    cells_destroy(&c);
    return status == 0 ? sort_by_gap(list) : status;
}

int contact_list_build(contact_list *list, const contact_points *p, double cut, double cell)
{
    list->n_pairs = 0;
    list->ghost_gap = HUGE_VAL;
    if (p->n == 0) return 0;
    return p->dim == 3 ? build_pairs(list, p, cut, cell, true) : build_pairs(list, p, cut, cell, false);
}

long contact_list_watched(const contact_list *list, double skin, double moved, double margin)
{
    const double reach = skin + 2 * moved + margin;
    long lo = 0, hi = list->n_pairs; /* the first pair with gap >= reach */
    while (lo < hi) {
        long mid = lo + (hi - lo) / 2;
        if (list->gap[mid] < reach)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo;
}

void contact_list_destroy(contact_list *list)
{
    free(list->pair);
    free(list->gap);
    list->pair = NULL;
    list->gap = NULL;
    list->n_pairs = list->capacity = 0;
}

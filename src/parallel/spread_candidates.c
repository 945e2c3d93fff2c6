/* Step 3 of a spread swarm's setup: the candidates from the neighbouring ranks (see
 * spread_candidates.h). */
#include "parallel/spread_candidates.h"

#include "base/util.h"

#include <math.h>
#include <stdlib.h>

/* How far an owned robot's edges reach: radius r, or for nearest the largest k-th
 * distance among the owned robots alone (HUGE_VAL when too few; in 3-D the distance in
 * R^3, the depth the smallest extent of own, the owned robots' box). -1 if out of memory. */
static double reach_of(const apf_params *p, const robot_record *owned, long n_owned, const double *own)
{
    if (p->graph.kind == GRAPH_RADIUS) return p->graph.radius;
    if (n_owned <= p->graph.k) return HUGE_VAL;
    double *kth = apf_calloc((size_t)n_owned, sizeof *kth);
    double reach = -1;
    char error[256];
    int status = -1, n = (int)n_owned, k = (int)p->graph.k;
    if (kth && p->dimension == 3) {
        int axes[3];
        graph_space_axes(own, own + 3, axes);
        status = graph_nearest_directed_space(owned[0].q, sizeof *owned, n, k, axes, NULL, NULL, kth, error, sizeof error);
    } else if (kth) {
        double *xy = apf_calloc(2 * (size_t)n_owned, sizeof *xy);
        for (long t = 0; xy && t < n_owned; ++t) {
            xy[2 * t] = owned[t].q[0];
            xy[2 * t + 1] = owned[t].q[1];
        }
        if (xy) status = graph_nearest_directed(xy, n, k, NULL, NULL, kth, error, sizeof error);
        free(xy);
    }
    if (status == 0) {
        reach = 0;
        for (long t = 0; t < n_owned; ++t)
            reach = fmax(reach, kth[t]);
        reach = sqrt(reach);
    }
    free(kth);
    return reach;
}

/* Boxes of d dimensions (2, or 3 in 3-D): lows, then highs, 2 d doubles. */
static bool inside(const double *box, int d, const double q[3])
{
    for (int a = 0; a < d; ++a)
        if (q[a] < box[a] || q[a] > box[d + a]) return false;
    return true;
}

static bool boxes_meet(const double *a, const double *b, int d)
{
    for (int c = 0; c < d; ++c)
        if (a[c] > b[d + c] || a[d + c] < b[c]) return false;
    return true;
}

long spread_gather_candidates(const apf_comm *comm, const apf_params *p, const robot_record *owned, long n_owned,
                              robot_record **candidates)
{
    int size = exchange_size(comm), rank = exchange_rank(comm);
    const int d = p->dimension == 3 ? 3 : 2;
    double own[6], grown[6], extent = 0, largest = 0;
    for (int a = 0; a < d; ++a) {
        own[a] = HUGE_VAL;
        own[d + a] = -HUGE_VAL;
    }
    for (long t = 0; t < n_owned; ++t)
        for (int a = 0; a < d; ++a) {
            own[a] = fmin(own[a], owned[t].q[a]);
            own[d + a] = fmax(own[d + a], owned[t].q[a]);
        }
    double reach = reach_of(p, owned, n_owned, own);
    double *boxes = apf_calloc(2 * (size_t)d * (size_t)size, sizeof *boxes);
    long *counts = apf_calloc(2 * (size_t)size, sizeof *counts);
    int *near = apf_calloc((size_t)size, sizeof *near);
    if (!exchange_all_ok(comm, reach >= 0 && boxes && counts && near)) {
        free(boxes), free(counts), free(near);
        return -1;
    }
    for (int a = 0; a < d; ++a) {
        extent = a == 0 ? own[d] - own[0] : fmax(extent, own[d + a] - own[a]);
        largest = fmax(largest, fmax(fabs(own[a]), fabs(own[d + a])));
    }
    /* grown by the reach and a margin far above the rounding of the growth */
    double margin = 1e-9 * (extent + (isfinite(reach) ? reach : 0) + largest);
    for (int a = 0; a < d; ++a) {
        grown[a] = own[a] - reach - margin;
        grown[d + a] = own[d + a] + reach + margin;
    }
    exchange_allgather_doubles(comm, grown, 2 * d, boxes);
    /* the ranks whose grown box meets this rank's box */
    int n_near = 0;
    for (int r = 0; r < size; ++r)
        if (r != rank && boxes_meet(boxes + 2 * d * r, own, d)) near[n_near++] = r;
    for (long t = 0; t < n_owned; ++t)
        for (int k = 0; k < n_near; ++k)
            counts[near[k]] += inside(boxes + 2 * d * near[k], d, owned[t].q);
    long total = 0, *at = counts + size;
    for (int r = 0; r < size; ++r) {
        at[r] = total;
        total += counts[r];
    }
    robot_record *send = apf_calloc((size_t)total, sizeof *send);
    long received = -1;
    if (exchange_all_ok(comm, send != NULL)) {
        for (long t = 0; t < n_owned; ++t)
            for (int k = 0; k < n_near; ++k)
                if (inside(boxes + 2 * d * near[k], d, owned[t].q)) send[at[near[k]]++] = owned[t];
        received = exchange_records(comm, send, counts, sizeof *send, (void **)candidates, counts + size);
    }
    free(send), free(boxes), free(counts), free(near);
    return received;
}

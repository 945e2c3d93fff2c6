/* Step 3 of a spread swarm's setup: the candidates from the neighbouring ranks (see
 * spread_candidates.h). */
#include "parallel/spread_candidates.h"

#include "base/util.h"

#include <math.h>
#include <stdlib.h>

/* How far an owned robot's edges reach: radius r, or for nearest the largest k-th
 * distance among the owned robots alone (HUGE_VAL when too few). -1 if out of memory. */
static double reach_of(const apf_params *p, const robot_record *owned, long n_owned)
{
    if (p->graph.kind == GRAPH_RADIUS) return p->graph.radius;
    if (n_owned <= p->graph.k) return HUGE_VAL;
    double *xy = apf_calloc(2 * (size_t)n_owned, sizeof *xy), *kth = apf_calloc((size_t)n_owned, sizeof *kth);
    double reach = -1;
    char error[256];
    if (xy && kth) {
        for (long t = 0; t < n_owned; ++t) {
            xy[2 * t] = owned[t].q[0];
            xy[2 * t + 1] = owned[t].q[1];
        }
        if (graph_nearest_directed(xy, (int)n_owned, (int)p->graph.k, NULL, NULL, kth, error, sizeof error) == 0) {
            reach = 0;
            for (long t = 0; t < n_owned; ++t)
                reach = fmax(reach, kth[t]);
            reach = sqrt(reach);
        }
    }
    free(xy);
    free(kth);
    return reach;
}

static bool inside(const double *box, const double q[2])
{
    return q[0] >= box[0] && q[1] >= box[1] && q[0] <= box[2] && q[1] <= box[3];
}

long spread_gather_candidates(const apf_comm *comm, const apf_params *p, const robot_record *owned, long n_owned,
                              robot_record **candidates)
{
    int size = exchange_size(comm), rank = exchange_rank(comm);
    double reach = reach_of(p, owned, n_owned);
    double *boxes = apf_calloc(4 * (size_t)size, sizeof *boxes);
    long *counts = apf_calloc(2 * (size_t)size, sizeof *counts);
    int *near = apf_calloc((size_t)size, sizeof *near);
    if (!exchange_all_ok(comm, reach >= 0 && boxes && counts && near)) {
        free(boxes), free(counts), free(near);
        return -1;
    }
    double own[4] = {HUGE_VAL, HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    for (long t = 0; t < n_owned; ++t) {
        own[0] = fmin(own[0], owned[t].q[0]);
        own[1] = fmin(own[1], owned[t].q[1]);
        own[2] = fmax(own[2], owned[t].q[0]);
        own[3] = fmax(own[3], owned[t].q[1]);
    }
    /* grown by the reach and a margin far above the rounding of the growth */
    double margin = 1e-9 * (fmax(own[2] - own[0], own[3] - own[1]) + (isfinite(reach) ? reach : 0) +
                            fmax(fmax(fabs(own[0]), fabs(own[1])), fmax(fabs(own[2]), fabs(own[3]))));
    double grown[4] = {own[0] - reach - margin, own[1] - reach - margin, own[2] + reach + margin,
                       own[3] + reach + margin};
    exchange_allgather_doubles(comm, grown, 4, boxes);
    /* the ranks whose grown box meets this rank's box */
    int n_near = 0;
    for (int r = 0; r < size; ++r) {
        const double *b = boxes + 4 * r;
        if (r != rank && b[0] <= own[2] && b[2] >= own[0] && b[1] <= own[3] && b[3] >= own[1]) near[n_near++] = r;
    }
    for (long t = 0; t < n_owned; ++t)
        for (int k = 0; k < n_near; ++k)
            counts[near[k]] += inside(boxes + 4 * near[k], owned[t].q);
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
                if (inside(boxes + 4 * near[k], owned[t].q)) send[at[near[k]]++] = owned[t];
        received = exchange_records(comm, send, counts, sizeof *send, (void **)candidates, counts + size);
    }
    free(send), free(boxes), free(counts), free(near);
    return received;
}

/* The shared helpers of a spread swarm's setup (see spread_record.h). */
#include "parallel/spread_record.h"

void spread_held_robots(spread_held *h, long change)
{
    h->robots += change;
    if (h->robots > h->robots_peak) h->robots_peak = h->robots;
}

void spread_held_edges(spread_held *h, long change)
{
    h->edges += change;
    if (h->edges > h->edges_peak) h->edges_peak = h->edges;
}

int spread_compare_index(const void *a, const void *b)
{
    const robot_record *p = a, *q = b;
    return (p->index > q->index) - (p->index < q->index);
}

const robot_record *spread_find_robot(const robot_record *sorted, long n, apf_index index)
{
    long lo = 0, hi = n - 1;
    while (lo <= hi) {
        long mid = lo + (hi - lo) / 2;
        if (sorted[mid].index == index) return &sorted[mid];
        if (sorted[mid].index < index)
            lo = mid + 1;
        else
            hi = mid - 1;
    }
    return NULL;
}

int spread_settle(const apf_comm *comm, bool ok)
{
    if (exchange_all_ok(comm, ok)) return SPREAD_OK;
    return ok ? SPREAD_FAILED_ELSEWHERE : SPREAD_FAILED;
}

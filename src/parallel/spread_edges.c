/* Step 4 of a spread swarm's setup: the owned robots' edges (see spread_edges.h). */
#include "parallel/spread_edges.h"

#include "base/util.h"

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

/* A nearest pair (from -> to) for the owner of to, with from's position (z 0 in the plane). */
typedef struct pair_record {
    double q[3];
    apf_index to, from;
} pair_record;

/* The place in known of the robot of global index (one w knows). */
static int place_of(const spread_work *w, apf_index index)
{
    return (int)(spread_find_robot(w->known, w->n_known, index) - w->known);
}

/* nearest: the pairs (i -> j) with j on another rank go to j's owner, which adds the edge
 * (and i, a robot it may not have had, with its position). */
static int close_nearest(const apf_comm *comm, spread_work *w, const graph_edges *directed, int rank)
{
    int size = exchange_size(comm);
    long *counts = apf_calloc(2 * (size_t)size, sizeof *counts), *at = NULL;
    pair_record *send = NULL, *recv = NULL;
    long n_send = 0;
    for (size_t e = 0; counts && e < directed->count; ++e) {
        const robot_record *j = &w->known[directed->pairs[e][1]];
        if (j->rank != rank) counts[j->rank]++, ++n_send;
    }
    send = counts ? apf_calloc((size_t)n_send, sizeof *send) : NULL;
    at = counts ? apf_calloc((size_t)size, sizeof *at) : NULL;
    if (!exchange_all_ok(comm, counts && send && at)) {
        free(counts), free(send), free(at);
        return -1;
    }
    for (int r = 1; r < size; ++r)
        at[r] = at[r - 1] + counts[r - 1];
    for (size_t e = 0; e < directed->count; ++e) {
        const robot_record *i = &w->known[directed->pairs[e][0]], *j = &w->known[directed->pairs[e][1]];
        if (j->rank != rank) send[at[j->rank]++] = (pair_record){{i->q[0], i->q[1], i->q[2]}, j->index, i->index};
    }
    long received = exchange_records(comm, send, counts, sizeof *send, (void **)&recv, counts + size);
    free(send), free(at);
    if (received < 0) {
        free(counts);
        return -1;
    }
    /* the senders of pairs become known robots of their owners (the source rank); the edges
     * so far hold places in known, which move: their ends' indices are kept to find them */
    long n = w->n_known, source = 0, left = counts[size];
    robot_record *grown = realloc(w->known, (size_t)(n + received + 1) * sizeof *grown);
    apf_index *index_of = apf_calloc((size_t)n, sizeof *index_of);
    int status = grown && index_of && n + received <= INT_MAX ? 0 : -1;
    if (grown) w->known = grown;
    for (long t = 0; status == 0 && t < n; ++t)
        index_of[t] = w->known[t].index;
    for (long t = 0; status == 0 && t < received; ++t) {
        while (left == 0)
            left = counts[size + ++source];
        --left;
        if (!spread_find_robot(w->known, n, recv[t].from))
            w->known[w->n_known++] = (robot_record){.q = {recv[t].q[0], recv[t].q[1], recv[t].q[2]}, .index = recv[t].from,
                                                    .rank = (int)source};
    }
    free(counts);
    if (status == 0) { /* sorted again, repeats (a robot sent by two pairs) dropped */
        qsort(w->known, (size_t)w->n_known, sizeof *w->known, spread_compare_index);
        long kept = 0;
        for (long t = 0; t < w->n_known; ++t)
            if (kept == 0 || w->known[t].index != w->known[kept - 1].index) w->known[kept++] = w->known[t];
        w->n_known = kept;
        for (size_t e = 0; e < w->edges.count; ++e)
            for (int end = 0; end < 2; ++end)
                w->edges.pairs[e][end] = place_of(w, index_of[w->edges.pairs[e][end]]);
    }
    for (long t = 0; status == 0 && t < received; ++t)
        if (graph_add(&w->edges, place_of(w, recv[t].to), place_of(w, recv[t].from)) != 0) status = -1;
    free(recv);
    free(index_of);
    return exchange_all_ok(comm, status == 0) ? 0 : -1;
}

/* A known robot's slab of z (3-D radius edges). */
typedef struct slab_place {
    long slab;
    int place;
} slab_place;

static int compare_slab_place(const void *a, const void *b)
{
    const slab_place *x = a, *y = b;
    if (x->slab != y->slab) return (x->slab > y->slab) - (x->slab < y->slab);
    return (x->place > y->place) - (x->place < y->place);
}

/* 3-D radius edges with an owned end: a whole swarm's are the plane's pairs (graph_radius
 * on x, y) closer in R^3 (graph.c). The plane's pairs of a whole column of layers would be
 * too many, so the known robots go in slabs of z a little thicker than the radius (a pair
 * closer than it lies in one slab or two adjacent ones), and each slab with the next is
 * searched in x, y; a pair is taken in the search of its lower slab (a pair within one
 * slab: of that slab and the next), kept when closer in R^3 as the whole swarm's test
 * has it. The same pairs; graph_finish sorts them. */
static int radius_edges_3d(const apf_params *p, spread_work *w, int rank, char *error, size_t size)
{
    long n = w->n_known;
    const double radius = p->graph.radius, r2 = radius * radius, thickness = radius * (1 + 1e-6);
    slab_place *slabs = apf_calloc((size_t)n, sizeof *slabs);
    double *xy = apf_calloc(2 * (size_t)n, sizeof *xy);
    unsigned char *query = apf_calloc((size_t)n, sizeof *query);
    int *place_of_point = apf_calloc((size_t)n, sizeof *place_of_point);
    bool *in_lower = apf_calloc((size_t)n, sizeof *in_lower);
    graph_edges found = {0};
    int status = -1;
    snprintf(error, size, "out of memory");
    if (!slabs || !xy || !query || !place_of_point || !in_lower) goto done;
    double z_low = HUGE_VAL;
    for (long t = 0; t < n; ++t)
        z_low = fmin(z_low, w->known[t].q[2]);
    for (long t = 0; t < n; ++t)
        slabs[t] = (slab_place){(long)floor((w->known[t].q[2] - z_low) / thickness), (int)t};
    qsort(slabs, (size_t)n, sizeof *slabs, compare_slab_place);
    status = 0;
    for (long begin = 0; status == 0 && begin < n;) {
        long middle = begin, end;
        while (middle < n && slabs[middle].slab == slabs[begin].slab)
            ++middle;
        end = middle;
        while (end < n && slabs[end].slab == slabs[begin].slab + 1)
            ++end;
        /* this slab and the next, merged in place order (graph_radius's points in order) */
        long m = 0;
        for (long x = begin, y = middle; x < middle || y < end; ++m) {
            bool from_lower = y == end || (x < middle && slabs[x].place < slabs[y].place);
            place_of_point[m] = from_lower ? slabs[x++].place : slabs[y++].place;
            in_lower[m] = from_lower;
            const robot_record *r = &w->known[place_of_point[m]];
            xy[2 * m] = r->q[0];
            xy[2 * m + 1] = r->q[1];
            query[m] = r->rank == rank;
        }
        found.count = 0;
        status = graph_radius(xy, (int)m, radius, query, &found, error, size);
        for (size_t e = 0; status == 0 && e < found.count; ++e) {
            int i = found.pairs[e][0], j = found.pairs[e][1];
            if (!in_lower[i] && !in_lower[j]) continue; /* both in the next slab: its own search */
            const robot_record *a = &w->known[place_of_point[i]], *b = &w->known[place_of_point[j]];
            double dx = a->q[0] - b->q[0], dy = a->q[1] - b->q[1], dz = a->q[2] - b->q[2];
            if (dx * dx + dy * dy + dz * dz < r2 && graph_add(&w->edges, place_of_point[i], place_of_point[j]) != 0) {
                snprintf(error, size, "out of memory");
                status = -1;
            }
        }
        begin = middle;
    }
done:
    free(found.pairs);
    free(slabs), free(xy), free(query), free(place_of_point), free(in_lower);
    return status;
}

int spread_find_edges(const apf_comm *comm, const apf_params *p, spread_work *w, spread_held *held, char *error,
                      size_t size)
{
    int rank = exchange_rank(comm);
    if (p->dimension == 3 && p->graph.kind == GRAPH_RADIUS) {
        int status = radius_edges_3d(p, w, rank, error, size);
        spread_held_edges(held, (long)w->edges.count);
        if (!exchange_all_ok(comm, status == 0)) return -1;
        graph_finish(&w->edges);
        return 0;
    }
    long n = w->n_known;
    const bool space = p->dimension == 3;
    double *xy = space ? NULL : apf_calloc(2 * (size_t)n, sizeof *xy);
    unsigned char *query = apf_calloc((size_t)n, sizeof *query);
    graph_edges found = {0};
    int status = -1;
    snprintf(error, size, "out of memory");
    if ((xy || space) && query) {
        for (long t = 0; t < n; ++t) {
            if (xy) {
                xy[2 * t] = w->known[t].q[0];
                xy[2 * t + 1] = w->known[t].q[1];
            }
            query[t] = w->known[t].rank == rank;
        }
        /* only the pairs with an owned end: radius's straight into the edges, nearest's
         * directed (i -> j, i owned) kept for the closure; in 3-D the k nearest in R^3 over
         * the whole swarm's axes (graph_space_axes of its box), as the whole swarm's search */
        if (space) {
            int axes[3];
            graph_space_axes(w->box, w->box + 3, axes);
            status = graph_nearest_directed_space(w->known[0].q, sizeof *w->known, (int)n, (int)p->graph.k, axes, query,
                                                  &found, NULL, error, size);
        } else if (p->graph.kind == GRAPH_RADIUS) {
            status = graph_radius(xy, (int)n, p->graph.radius, query, &w->edges, error, size);
        } else {
            status = graph_nearest_directed(xy, (int)n, (int)p->graph.k, query, &found, NULL, error, size);
        }
    }
    free(xy);
    free(query);
    spread_held_edges(held, (long)found.count);
    for (size_t e = 0; status == 0 && e < found.count; ++e) /* places in known: the same order */
        if (graph_add(&w->edges, found.pairs[e][0], found.pairs[e][1]) != 0) status = -1;
    if (!exchange_all_ok(comm, status == 0)) status = -1;
    if (status == 0 && p->graph.kind == GRAPH_NEAREST) status = close_nearest(comm, w, &found, rank);
    spread_held_edges(held, (long)w->edges.count); /* the edges kept, while the pairs found are still held */
    free(found.pairs);
    spread_held_edges(held, -(long)found.count);
    if (status != 0) return -1;
    graph_finish(&w->edges); /* in (i, j) order of the places: of the global indices too */
    return 0;
}

/* Step 5 of a spread swarm's setup: the ghost plan, the part and the edges' global numbers
 * (see spread_view.h). */
#include "parallel/spread_view.h"

#include "base/util.h"

#include <math.h>
#include <stdlib.h>

/* A robot's count of edges, or the number of its first edge, on its way to or from the
 * rank whose index block holds it. */
typedef struct index_count {
    apf_index index, count;
} index_count;

/* first[l]: the global number of owned robot l's first edge (i, j > i): the edges before
 * it in (i, j) order, counted over index blocks (partition_block) and their prefix sums. */
static int number_edges(const apf_comm *comm, const partition *pt, const long *forward, apf_index *first)
{
    int size = exchange_size(comm), rank = exchange_rank(comm);
    long *counts = apf_calloc(2 * (size_t)size, sizeof *counts);
    index_count *send = apf_calloc((size_t)pt->n_owned, sizeof *send), *recv = NULL;
    if (!exchange_all_ok(comm, counts && send)) {
        free(counts), free(send);
        return -1;
    }
    for (int l = 0; l < pt->n_owned; ++l) { /* owned robots rise in index: so do the ranks */
        send[l] = (index_count){pt->global[l], forward[l]};
        counts[partition_block_owner(pt->n_global, size, pt->global[l])]++;
    }
    long received = exchange_records(comm, send, counts, sizeof *send, (void **)&recv, counts + size);
    apf_index block_first, block_count;
    partition_block(pt->n_global, size, rank, &block_first, &block_count);
    apf_index *in_block = received >= 0 ? apf_calloc((size_t)block_count + 1, sizeof *in_block) : NULL;
    bool ok = received >= 0 && in_block;
    for (long t = 0; ok && t < received; ++t)
        in_block[recv[t].index - block_first] = recv[t].count;
    apf_index sum = 0;
    for (apf_index b = 0; ok && b < block_count; ++b) { /* exclusive prefix sums */
        apf_index c = in_block[b];
        in_block[b] = sum;
        sum += c;
    }
    apf_index before = exchange_exscan_index(comm, ok ? sum : 0);
    for (long t = 0; ok && t < received; ++t) /* the answers, in the order asked */
        recv[t].count = before + in_block[recv[t].index - block_first];
    free(in_block);
    index_count *answers = NULL;
    long *back = counts + size; /* what each rank asked of this one is what it gets back */
    long got = exchange_all_ok(comm, ok)
                   ? exchange_records(comm, recv, back, sizeof *recv, (void **)&answers, counts)
                   : -1;
    for (long t = 0; got == pt->n_owned && t < got; ++t)
        first[t] = answers[t].count;
    free(answers), free(recv), free(send), free(counts);
    return got == pt->n_owned ? 0 : -1;
}

/* The part's bases by runs (formation_part's base_runs) when that is at most half the
 * memory: runs of 12 bytes against 8 a robot. Returns 0, or -1 out of memory. */
static int compress_bases(formation_part *part)
{
    int n = part->owned_end - part->owned_first, runs = 0;
    for (int l = 0; l < n; ++l)
        runs += l == 0 || part->base[l] != part->base[l - 1];
    if (3 * (long)runs > n) return 0;
    apf_index *base = apf_calloc((size_t)runs, sizeof *base);
    int *starts = apf_calloc((size_t)runs, sizeof *starts);
    if (!base || !starts) {
        free(base), free(starts);
        return -1;
    }
    for (int l = 0, r = 0; l < n; ++l)
        if (l == 0 || part->base[l] != part->base[l - 1]) {
            base[r] = part->base[l];
            starts[r++] = l;
        }
    free(part->base);
    part->base = base;
    part->base_runs = starts;
    part->n_base_runs = runs;
    return 0;
}

/* An edge's initial length, as formation_init measures a whole swarm's (a: its lower end). */
static double initial_length(const apf_params *p, const robot_record *a, const robot_record *b)
{
    if (p->dimension != 3) return hypot(a->q[0] - b->q[0], a->q[1] - b->q[1]);
    double dz = a->q[2] - b->q[2];
    return sqrt((a->q[0] - b->q[0]) * (a->q[0] - b->q[0]) + (a->q[1] - b->q[1]) * (a->q[1] - b->q[1]) + dz * dz);
}

int spread_build_view(const apf_comm *comm, const apf_params *p, spread_work *w, partition *pt, spread_held *held)
{
    int rank = exchange_rank(comm);
    long m = (long)w->edges.count;
    int(*pairs)[2] = w->edges.pairs;
    robot_record *known = w->known;
    partition_link *recv = apf_calloc((size_t)m, sizeof *recv), *send = apf_calloc((size_t)m, sizeof *send);
    long *forward = apf_calloc((size_t)pt->n_owned, sizeof *forward);
    formation_part *part = &pt->part;
    apf_index *first = part->base = apf_calloc((size_t)pt->n_owned, sizeof *part->base); /* made the base below */
    part->edge = apf_calloc((size_t)m, sizeof *part->edge);
    bool ok = recv && send && forward && first && part->edge;
    int next_local = 0;
    for (long t = 0; t < w->n_known; ++t) /* owned robots first, in index order */
        known[t].local = known[t].rank == rank ? next_local++ : -1;
    size_t links = 0;
    for (long e = 0; ok && e < m; ++e) {
        const robot_record *a = &known[pairs[e][0]], *b = &known[pairs[e][1]];
        if (a->rank == rank) forward[a->local]++;
        if (a->rank != rank || b->rank != rank) { /* the far end is a ghost */
            const robot_record *near = a->rank == rank ? a : b, *far = a->rank == rank ? b : a;
            recv[links] = (partition_link){far->rank, far->index};
            send[links++] = (partition_link){far->rank, near->index};
        }
    }
    ok = exchange_all_ok(comm, ok && partition_plan(pt, recv, send, links) == 0);
    free(recv), free(send);
    ok = ok && number_edges(comm, pt, forward, first) == 0;
    for (int l = pt->n_owned; ok && l < pt->n_local; ++l) /* the ghosts' local indices */
        ((robot_record *)spread_find_robot(known, w->n_known, pt->global[l]))->local = l;
    part->n_edges = (int)m;
    part->owned_first = 0;
    part->owned_end = pt->n_owned;
    part->stiffness = p->stiffness;
    part->damping = p->formation_damping;
    for (long e = 0; ok && e < m; ++e) {
        const robot_record *a = &known[pairs[e][0]], *b = &known[pairs[e][1]];
        part->edge[e] = (formation_edge){a->local, b->local, p->rest_initial ? initial_length(p, a, b) : p->rest_length};
        /* counted here (formation_part_counts): a's edges follow its first, numbered on */
        if (a->rank == rank && (e == 0 || pairs[e - 1][0] != pairs[e][0])) first[a->local] -= e;
    }
    free(forward);
    spread_held_edges(held, m);
    return ok && compress_bases(part) == 0 ? 0 : -1;
}

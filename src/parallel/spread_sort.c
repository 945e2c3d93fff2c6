/* Step 2 of a spread swarm's setup: the Hilbert sample sort to the owners (see
 * spread_sort.h). */
#include "parallel/spread_sort.h"

#include "base/util.h"

#include <math.h>
#include <stdlib.h>

static int compare_curve(const void *a, const void *b)
{
    const robot_record *p = a, *q = b;
    if (p->key != q->key) return p->key < q->key ? -1 : 1;
    return (p->index > q->index) - (p->index < q->index);
}

/* The whole swarm's box over every rank's block (d coordinates: box[0 .. d) the lows,
 * box[d .. 2 d) the highs; exact: a max of -min and max). Collective. */
static void swarm_box(const apf_comm *comm, const robot_record *mine, long count, int d, double *box)
{
    for (int a = 0; a < 2 * d; ++a)
        box[a] = -HUGE_VAL;
    for (long k = 0; k < count; ++k)
        for (int a = 0; a < d; ++a) {
            box[a] = fmax(box[a], -mine[k].q[a]);
            box[d + a] = fmax(box[d + a], mine[k].q[a]);
        }
    exchange_max_many(comm, box, 2 * d);
    for (int a = 0; a < d; ++a)
        box[a] = -box[a];
}

/* Sends sorted[0 .. n) to the ranks dest_of gives (non-decreasing along sorted). */
static long send_runs(const apf_comm *comm, const robot_record *sorted, long n, const int *dest, robot_record **recv)
{
    int size = exchange_size(comm);
    long *counts = apf_calloc(2 * (size_t)size, sizeof *counts);
    if (!exchange_all_ok(comm, counts != NULL)) {
        free(counts);
        return -1;
    }
    for (long t = 0; t < n; ++t)
        counts[dest[t]]++;
    long received = exchange_records(comm, sorted, counts, sizeof **recv, (void **)recv, counts + size);
    free(counts);
    return received;
}

long spread_sort_to_owners(const apf_comm *comm, const apf_params *p, robot_record *mine, long count,
                           robot_record **owned, double box[6], spread_held *held)
{
    int size = exchange_size(comm);
    double *low = box, *high = box + (p->dimension == 3 ? 3 : 2);
    if (p->dimension == 3) { /* the space's keys, as the whole swarm's partition_hilbert_order takes them */
        swarm_box(comm, mine, count, 3, box);
        double scale = partition_hilbert_scale_3d(low, high);
        for (long k = 0; k < count; ++k)
            mine[k].key = partition_hilbert_key_3d(low, scale, mine[k].q);
    } else {
        swarm_box(comm, mine, count, 2, box);
        double scale = partition_hilbert_scale(low, high);
        for (long k = 0; k < count; ++k)
            mine[k].key = partition_hilbert_key(low, scale, mine[k].q);
    }
    qsort(mine, (size_t)count, sizeof *mine, compare_curve);

    /* regular sampling: size samples a rank (key, index; -1 where it has none), the
     * splitters every size-th of them */
    double *samples = apf_calloc(2 * (size_t)size * (size_t)size, sizeof *samples);
    int *dest = apf_calloc((size_t)count, sizeof *dest);
    robot_record *splitters = apf_calloc((size_t)size * (size_t)size, sizeof *splitters);
    double *local = apf_calloc(2 * (size_t)size, sizeof *local);
    if (!exchange_all_ok(comm, samples && dest && splitters && local)) {
        free(samples), free(dest), free(splitters), free(local);
        return -1;
    }
    for (int j = 0; j < size; ++j) {
        long at = count > 0 ? (long)((double)j * (double)count / size) : -1;
        local[2 * j] = at >= 0 ? (double)mine[at].key : -1;
        local[2 * j + 1] = at >= 0 ? (double)mine[at].index : -1;
    }
    exchange_allgather_doubles(comm, local, 2 * size, samples);
    long m = 0;
    for (long s = 0; s < (long)size * size; ++s)
        if (samples[2 * s] >= 0) /* keys < 2^51 and indices: exact in doubles */
            splitters[m++] = (robot_record){.key = (uint64_t)samples[2 * s], .index = (apf_index)samples[2 * s + 1]};
    qsort(splitters, (size_t)m, sizeof *splitters, compare_curve);
    for (int r = 1; r < size; ++r)
        splitters[r - 1] = splitters[(long)r * m / size];
    for (long t = 0, r = 0; t < count; ++t) { /* mine is sorted: the ranks rise along it */
        while (r < size - 1 && compare_curve(&mine[t], &splitters[r]) >= 0)
            ++r;
        dest[t] = (int)r;
    }
    robot_record *bucket = NULL;
    long n_bucket = send_runs(comm, mine, count, dest, &bucket);
    free(samples), free(dest), free(splitters), free(local);
    if (n_bucket < 0) return -1;
    spread_held_robots(held, n_bucket);
    free(mine);
    spread_held_robots(held, -count);
    qsort(bucket, (size_t)n_bucket, sizeof *bucket, compare_curve);

    /* each robot's place along the curve gives its owner (partition_block of the curve) */
    apf_index before = exchange_exscan_index(comm, n_bucket);
    dest = apf_calloc((size_t)n_bucket, sizeof *dest);
    if (!exchange_all_ok(comm, dest != NULL)) {
        free(bucket);
        free(dest);
        return -1;
    }
    for (long t = 0; t < n_bucket; ++t)
        dest[t] = partition_block_owner(p->n_robots, size, before + t);
    long n_owned = send_runs(comm, bucket, n_bucket, dest, owned);
    free(dest);
    free(bucket);
    spread_held_robots(held, -n_bucket);
    if (n_owned < 0) return -1;
    spread_held_robots(held, n_owned);
    int rank = exchange_rank(comm);
    for (long t = 0; t < n_owned; ++t)
        (*owned)[t].rank = rank;
    qsort(*owned, (size_t)n_owned, sizeof **owned, spread_compare_index);
    return n_owned;
}

/* Robots -> ranks and the ghost plan (see partition.h). */
#include "swarm/partition.h"
#include "base/util.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

void partition_block(apf_index n_global, int size, int rank, apf_index *first, apf_index *count)
{
    apf_index base = n_global / size, extra = n_global % size;
    *count = base + (rank < extra ? 1 : 0);
    *first = rank * base + (rank < extra ? rank : extra);
}

int partition_block_owner(apf_index n_global, int size, apf_index k)
{
    apf_index base = n_global / size, extra = n_global % size;
    apf_index in_long = extra * (base + 1); /* the first extra ranks hold base + 1 */
    return (int)(k < in_long ? k / (base + 1) : extra + (k - in_long) / base);
}

int partition_owned_local(const partition *pt, apf_index robot)
{
    if (pt->replicated) return (int)robot; /* local = global: a whole swarm's, an int */
    int lo = 0, hi = pt->n_owned - 1; /* owned robots are in increasing global index */
    while (lo <= hi) {
        int mid = lo + (hi - lo) / 2;
        apf_index g = pt->global[mid];
        if (g == robot) return mid;
        if (g < robot)
            lo = mid + 1;
        else
            hi = mid - 1;
    }
    return -1;
}

bool partition_owns(const partition *pt, apf_index robot)
{
    if (pt->replicated) return robot >= pt->offset && robot < pt->offset + pt->n_owned;
    return partition_owned_local(pt, robot) >= 0;
}

/* ------------------------------------------------------------------------------------ */
/* The Hilbert curve                                                                     */
/* ------------------------------------------------------------------------------------ */

enum { HILBERT_BITS = 20 }; /* a 2^20 x 2^20 grid over the robots' bounding box */

/* The distance along the Hilbert curve of cell (x, y) of a 2^bits square: at each level
 * the quadrant's index (0 1 / 3 2 in the curve's U), then the cell is turned into that
 * quadrant's frame (reflected and transposed as the curve enters it). */
static uint64_t hilbert_distance(uint32_t x, uint32_t y)
{
    uint64_t d = 0;
    for (uint32_t s = 1u << (HILBERT_BITS - 1); s > 0; s >>= 1) {
        uint32_t rx = (x & s) ? 1 : 0, ry = (y & s) ? 1 : 0;
        d += (uint64_t)s * s * ((3 * rx) ^ ry);
        if (ry == 0) {
            if (rx == 1) {
                x = ~x;
                y = ~y;
            }
            uint32_t t = x;
            x = y;
            y = t;
        }
    }
    return d;
}

/* The 3-D curve (simulation.dimension = 3): a 2^17 cube (3 x 17 = 51 bits, so that a key
 * stays exact in the double of the setup's sample sort), after Skilling, "Programming the
 * Hilbert curve" (AIP Conf. Proc. 707, 2004): the axes to the curve's transpose (the
 * inverse undo of the excess work, then the Gray code), whose bits, read level by level
 * from the top and x, y, z within a level, are the distance along the curve. */
enum { HILBERT_BITS_3D = 17 };

static uint64_t hilbert_distance_3d(uint32_t x, uint32_t y, uint32_t z)
{
    uint32_t axis[3] = {x, y, z};
    for (uint32_t q = 1u << (HILBERT_BITS_3D - 1); q > 1; q >>= 1) {
        uint32_t p = q - 1;
        for (int i = 0; i < 3; ++i)
            if (axis[i] & q) {
                axis[0] ^= p; /* invert */
            } else {
                uint32_t t = (axis[0] ^ axis[i]) & p; /* exchange */
                axis[0] ^= t;
                axis[i] ^= t;
            }
    }
    for (int i = 1; i < 3; ++i)
        axis[i] ^= axis[i - 1];
    uint32_t t = 0;
    for (uint32_t q = 1u << (HILBERT_BITS_3D - 1); q > 1; q >>= 1)
        if (axis[2] & q) t ^= q - 1;
    uint64_t d = 0;
    for (int level = HILBERT_BITS_3D - 1; level >= 0; --level)
        for (int i = 0; i < 3; ++i)
            d = (d << 1) | (((axis[i] ^ t) >> level) & 1u);
    return d;
}

typedef struct keyed {
    uint64_t key;
    int index;
} keyed;

static int compare_keyed(const void *a, const void *b)
{
    const keyed *p = a, *q = b;
    if (p->key != q->key) return p->key < q->key ? -1 : 1;
    return (p->index > q->index) - (p->index < q->index);
}

double partition_hilbert_scale(const double low[2], const double high[2])
{
    double extent = fmax(high[0] - low[0], high[1] - low[1]);
    return extent > 0 ? (double)((1u << HILBERT_BITS) - 1) / extent : 0;
}

uint64_t partition_hilbert_key(const double low[2], double scale, const double q[2])
{
    const double cells = (double)((1u << HILBERT_BITS) - 1);
    double cx = (q[0] - low[0]) * scale, cy = (q[1] - low[1]) * scale;
    uint32_t x = (uint32_t)fmin(fmax(cx, 0), cells), y = (uint32_t)fmin(fmax(cy, 0), cells);
    return hilbert_distance(x, y);
}

double partition_hilbert_scale_3d(const double low[3], const double high[3])
{
    double extent = fmax(fmax(high[0] - low[0], high[1] - low[1]), high[2] - low[2]);
    return extent > 0 ? (double)((1u << HILBERT_BITS_3D) - 1) / extent : 0;
}

uint64_t partition_hilbert_key_3d(const double low[3], double scale, const double q[3])
{
    const double cells = (double)((1u << HILBERT_BITS_3D) - 1);
    uint32_t cell[3];
    for (int a = 0; a < 3; ++a)
        cell[a] = (uint32_t)fmin(fmax((q[a] - low[a]) * scale, 0), cells);
    return hilbert_distance_3d(cell[0], cell[1], cell[2]);
}

/* partition_hilbert_order in 3-D: the positions with their z (params_robot_z). */
static void hilbert_keys_3d(const apf_params *params, keyed *keys, int n)
{
    double low[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, high[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    for (int i = 0; i < n; ++i) {
        const double q[3] = {params->robots[i].position[0], params->robots[i].position[1],
                             params_robot_z(params, i).position};
        for (int a = 0; a < 3; ++a) {
            low[a] = fmin(low[a], q[a]);
            high[a] = fmax(high[a], q[a]);
        }
    }
    double scale = n > 0 ? partition_hilbert_scale_3d(low, high) : 0;
    for (int i = 0; i < n; ++i) {
        const double q[3] = {params->robots[i].position[0], params->robots[i].position[1],
                             params_robot_z(params, i).position};
        keys[i].key = partition_hilbert_key_3d(low, scale, q);
        keys[i].index = i;
    }
}

int partition_hilbert_order(const apf_params *params, int *order)
{
    int n = (int)params->n_robots; /* a whole swarm: int (APF_WHOLE_ROBOTS_MAX) */
    keyed *keys = malloc((n > 0 ? (size_t)n : 1) * sizeof *keys);
    if (!keys) return -1;
    if (params->dimension == 3) {
        hilbert_keys_3d(params, keys, n);
        goto sort;
    }
    double low[2] = {HUGE_VAL, HUGE_VAL}, high[2] = {-HUGE_VAL, -HUGE_VAL};
    for (int i = 0; i < n; ++i)
        for (int a = 0; a < 2; ++a) {
            low[a] = fmin(low[a], params->robots[i].position[a]);
            high[a] = fmax(high[a], params->robots[i].position[a]);
        }
    double scale = n > 0 ? partition_hilbert_scale(low, high) : 0;
    for (int i = 0; i < n; ++i) {
        keys[i].key = partition_hilbert_key(low, scale, params->robots[i].position);
        keys[i].index = i;
    }
sort:
    qsort(keys, (size_t)n, sizeof *keys, compare_keyed);
    for (int k = 0; k < n; ++k)
        order[k] = keys[k].index;
    free(keys);
    return 0;
}

/* ------------------------------------------------------------------------------------ */
/* A rank's view                                                                         */
/* ------------------------------------------------------------------------------------ */

static int compare_index(const void *a, const void *b)
{
    apf_index x = *(const apf_index *)a, y = *(const apf_index *)b;
    return (x > y) - (x < y);
}

static int compare_rank_robot(const void *a, const void *b)
{
    const partition_link *p = a, *q = b;
    if (p->rank != q->rank) return (p->rank > q->rank) - (p->rank < q->rank);
    return (p->robot > q->robot) - (p->robot < q->robot);
}


/* The owners: blocks of indices, or chunks of the Hilbert order. */
static int assign_owners(partition *pt, const apf_params *params)
{
    int n = (int)pt->n_global; /* a whole swarm */
    if (pt->replicated) {
        for (int r = 0; r < pt->size; ++r) {
            apf_index first, count;
            partition_block(n, pt->size, r, &first, &count);
            for (apf_index i = first; i < first + count; ++i)
                pt->owner[i] = r;
        }
        return 0;
    }
    int *order = apf_calloc((size_t)n, sizeof *order);
    if (!order || partition_hilbert_order(params, order) != 0) {
        free(order);
        return -1;
    }
    for (int r = 0; r < pt->size; ++r) {
        apf_index first, count;
        partition_block(n, pt->size, r, &first, &count);
        for (apf_index k = first; k < first + count; ++k)
            pt->owner[order[k]] = r;
    }
    free(order);
    return 0;
}

/* The edges with an owned end, in global order, in local indices (local_of: global ->
 * local, -1 where not held). */
static int build_part(partition *pt, const formation *form, const int *local_of)
{
    formation_part *part = &pt->part;
    part->stiffness = form->stiffness;
    part->damping = form->damping;
    part->owned_first = pt->offset;
    part->owned_end = pt->offset + pt->n_owned;
    size_t capacity = 0;
    for (int l = pt->offset; l < pt->offset + pt->n_owned; ++l) {
        int i = (int)pt->global[l];
        capacity += (size_t)(form->incident_start[i + 1] - form->incident_start[i]);
    }
    apf_index *ids = apf_calloc(capacity, sizeof *ids);
    if (!ids) return -1;
    size_t m = 0;
    for (int l = pt->offset; l < pt->offset + pt->n_owned; ++l) {
        int i = (int)pt->global[l];
        for (int slot = form->incident_start[i]; slot < form->incident_start[i + 1]; ++slot) {
            int e = form->incident_edge[slot], j = form->incident_other[slot];
            /* an edge with both ends owned is taken once, from its first end */
            if (pt->owner[j] != pt->rank || form->edges[e][0] == i) ids[m++] = e;
        }
    }
    qsort(ids, m, sizeof *ids, compare_index);
    part->n_edges = (int)m;
    part->edge = apf_calloc(m, sizeof *part->edge);
    if (!part->edge) {
        free(ids);
        return -1;
    }
    for (size_t k = 0; k < m; ++k) {
        apf_index e = ids[k];
        part->edge[k].i = local_of[form->edges[e][0]];
        part->edge[k].j = local_of[form->edges[e][1]];
        part->edge[k].rest = form->rest_length[e];
    }
    part->global = ids; /* sorted edge indices: the part's global numbering */
    return 0;
}

int partition_plan(partition *pt, partition_link *recv, partition_link *send, size_t m)
{
    qsort(recv, m, sizeof *recv, compare_rank_robot);
    qsort(send, m, sizeof *send, compare_rank_robot);
    size_t n_recv = 0, n_send = 0;
    for (size_t k = 0; k < m; ++k) {
        if (k == 0 || compare_rank_robot(&recv[k], &recv[n_recv - 1]) != 0) recv[n_recv++] = recv[k];
        if (k == 0 || compare_rank_robot(&send[k], &send[n_send - 1]) != 0) send[n_send++] = send[k];
    }
    int n_neighbors = 0;
    for (size_t k = 0; k < n_recv; ++k)
        if (k == 0 || recv[k].rank != recv[k - 1].rank) ++n_neighbors;

    pt->n_local = pt->n_owned + (int)n_recv;
    apf_index *global = realloc(pt->global, (pt->n_local > 0 ? (size_t)pt->n_local : 1) * sizeof *global);
    pt->neighbors = apf_calloc((size_t)n_neighbors, sizeof *pt->neighbors);
    pt->recv_count = apf_calloc((size_t)n_neighbors, sizeof *pt->recv_count);
    pt->send_count = apf_calloc((size_t)n_neighbors, sizeof *pt->send_count);
    pt->send_local = apf_calloc(n_send, sizeof *pt->send_local);
    if (global) pt->global = global;
    if (!global || !pt->neighbors || !pt->recv_count || !pt->send_count || !pt->send_local) return -1;
    pt->n_neighbors = n_neighbors;
    int b = -1;
    for (size_t k = 0; k < n_recv; ++k) {
        if (k == 0 || recv[k].rank != recv[k - 1].rank) pt->neighbors[++b] = recv[k].rank;
        pt->recv_count[b]++;
        pt->global[pt->n_owned + (int)k] = recv[k].robot;
    }
    /* the graph is symmetric: the ranks sent to are the ranks received from */
    b = 0;
    for (size_t k = 0; k < n_send; ++k) {
        while (b < n_neighbors && pt->neighbors[b] != send[k].rank)
            ++b;
        if (b == n_neighbors) return -1; /* cannot happen for an undirected graph */
        pt->send_count[b]++;
        pt->send_local[k] = partition_owned_local(pt, send[k].robot);
    }
    return 0;
}

/* Ghosts and the send lists of a ghosted view; local_of gets the ghosts' local indices. */
static int build_ghosts(partition *pt, const formation *form, int *local_of)
{
    /* every (other rank, robot) pair an owned robot's edge reaches: the ghosts received
     * are (owner of the far end, far end), the robots sent are (owner of the far end,
     * near end) */
    size_t capacity = 0;
    for (int l = 0; l < pt->n_owned; ++l) {
        int i = (int)pt->global[l];
        capacity += (size_t)(form->incident_start[i + 1] - form->incident_start[i]);
    }
    partition_link *recv = apf_calloc(capacity, sizeof *recv), *send = apf_calloc(capacity, sizeof *send);
    size_t m = 0;
    for (int l = 0; recv && send && l < pt->n_owned; ++l) {
        int i = (int)pt->global[l];
        for (int slot = form->incident_start[i]; slot < form->incident_start[i + 1]; ++slot) {
            int j = form->incident_other[slot], r = pt->owner[j];
            if (r == pt->rank) continue;
            recv[m] = (partition_link){r, j};
            send[m] = (partition_link){r, i};
            ++m;
        }
    }
    int status = recv && send ? partition_plan(pt, recv, send, m) : -1;
    for (int l = pt->n_owned; status == 0 && l < pt->n_local; ++l)
        local_of[pt->global[l]] = l;
    free(recv);
    free(send);
    return status;
}

int partition_build(partition *pt, const apf_params *params, const formation *form, int size, int rank,
                    bool replicated)
{
    memset(pt, 0, sizeof *pt);
    int n = (int)params->n_robots; /* a whole swarm: int (APF_WHOLE_ROBOTS_MAX) */
    pt->n_global = n;
    pt->size = size;
    pt->rank = rank;
    pt->replicated = replicated;
    pt->owner = apf_calloc((size_t)n, sizeof *pt->owner);
    int *local_of = apf_calloc((size_t)n, sizeof *local_of);
    int status = -1;
    if (!pt->owner || !local_of || assign_owners(pt, params) != 0) goto done;

    if (replicated) {
        apf_index first, count;
        partition_block(n, size, rank, &first, &count);
        pt->offset = (int)first;
        pt->n_owned = (int)count;
        pt->n_local = n;
        pt->global = apf_calloc((size_t)n, sizeof *pt->global);
        if (!pt->global) goto done;
        for (int i = 0; i < n; ++i)
            pt->global[i] = local_of[i] = i;
    } else {
        for (int i = 0; i < n; ++i)
            if (pt->owner[i] == rank) pt->n_owned++;
        pt->global = apf_calloc((size_t)pt->n_owned, sizeof *pt->global);
        if (!pt->global) goto done;
        for (int i = 0; i < n; ++i)
            local_of[i] = -1;
        int l = 0;
        for (int i = 0; i < n; ++i)
            if (pt->owner[i] == rank) {
                pt->global[l] = i;
                local_of[i] = l++;
            }
        pt->n_local = pt->n_owned;
        if (build_ghosts(pt, form, local_of) != 0) goto done;
    }
    status = build_part(pt, form, local_of);
done:
    free(local_of);
    if (status != 0) partition_destroy(pt);
    return status;
}

void partition_destroy(partition *pt)
{
    free(pt->owner);
    free(pt->global);
    free(pt->neighbors);
    free(pt->recv_count);
    free(pt->send_count);
    free(pt->send_local);
    formation_part_destroy(&pt->part);
    memset(pt, 0, sizeof *pt);
}

/* The contact ghosts (see contact_halo.h). */
#include "parallel/contact_halo.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* A robot as a build sends it: its index, its width values of state, its radius, packed
 * (32 bytes at the plane's width 2, 56 at 3-D's 6). */
static size_t record_size(int width) { return sizeof(apf_index) + (size_t)(width + 1) * sizeof(double); }

static void record_put(char *record, int width, apf_index index, const double *state, double radius)
{
    memcpy(record, &index, sizeof index);
    memcpy(record + sizeof index, state, (size_t)width * sizeof *state);
    memcpy(record + sizeof index + (size_t)width * sizeof *state, &radius, sizeof radius);
}

int contact_halo_init(contact_halo *h, const apf_comm *comm, int n_owned, double reach, double half_skin)
{
    return contact_halo_init_space(h, comm, n_owned, reach, half_skin, 2, 2);
}

int contact_halo_init_width(contact_halo *h, const apf_comm *comm, int n_owned, double reach, double half_skin,
                            int width)
{
    return contact_halo_init_space(h, comm, n_owned, reach, half_skin, 2, width);
}

int contact_halo_init_space(contact_halo *h, const apf_comm *comm, int n_owned, double reach, double half_skin,
                            int dim, int width)
{
    memset(h, 0, sizeof *h);
    h->comm = comm;
    h->size = exchange_size(comm);
    h->rank = exchange_rank(comm);
    h->reach = reach;
    h->half_skin = half_skin;
    h->dim = dim;
    h->width = width;
    h->n_owned = n_owned;
    h->built = calloc((size_t)dim * (size_t)(n_owned > 0 ? n_owned : 1), sizeof *h->built);
    h->send_counts = calloc((size_t)h->size, sizeof *h->send_counts);
    h->recv_counts = calloc((size_t)h->size, sizeof *h->recv_counts);
    if (!h->built || !h->send_counts || !h->recv_counts) {
        contact_halo_destroy(h);
        return -1;
    }
    return 0;
}

void contact_halo_destroy(contact_halo *h)
{
    free(h->built), free(h->send_counts), free(h->recv_counts), free(h->send_owned), free(h->send_q);
    free(h->ghost_index), free(h->ghost_q), free(h->ghost_r);
    memset(h, 0, sizeof *h);
}

/* The distance from q to the box (its dim lows, then its dim highs); inf for an empty box. */
static double box_distance(const double *box, int dim, const double *q)
{
    if (!(box[0] <= box[dim])) return HUGE_VAL;
    double dx = fmax(fmax(box[0] - q[0], q[0] - box[dim]), 0), dy = fmax(fmax(box[1] - q[1], q[1] - box[dim + 1]), 0);
    if (dim == 2) return sqrt(dx * dx + dy * dy);
    double dz = fmax(fmax(box[2] - q[2], q[2] - box[5]), 0);
    return sqrt(dx * dx + dy * dy + dz * dz);
}

/* The squared distance of owned robot l from its build position. */
static double moved_squared(const contact_halo *h, int l, const double *q)
{
    const double *b = h->built + (size_t)h->dim * (size_t)l;
    double dx = q[0] - b[0], dy = q[1] - b[1];
    if (h->dim == 2) return dx * dx + dy * dy;
    double dz = q[2] - b[2];
    return dx * dx + dy * dy + dz * dz;
}

static void keep_built(contact_halo *h, const double *states, int stride)
{
    const size_t dim = (size_t)h->dim;
    for (int l = 0; l < h->n_owned; ++l)
        memcpy(h->built + dim * (size_t)l, states + (size_t)stride * (size_t)l, dim * sizeof *states);
}

static int build(contact_halo *h, const double *states, int stride, const apf_index *index, const double *radius)
{
    const int dim = h->dim, n_box = 2 * dim;
    double box[6];
    for (int c = 0; c < dim; ++c)
        box[c] = HUGE_VAL, box[dim + c] = -HUGE_VAL;
    for (int l = 0; l < h->n_owned; ++l) {
        const double *q = states + (size_t)stride * (size_t)l;
        for (int c = 0; c < dim; ++c)
            box[c] = fmin(box[c], q[c]), box[dim + c] = fmax(box[dim + c], q[c]);
    }
    keep_built(h, states, stride);
    double *boxes = malloc((size_t)n_box * (size_t)h->size * sizeof *boxes);
    if (!exchange_all_ok(h->comm, boxes != NULL)) {
        free(boxes);
        return -1;
    }
    exchange_allgather_doubles(h->comm, box, n_box, boxes);
    /* what each rank needs: counted, then filled rank by rank */
    long n_send = 0;
    for (int r = 0; r < h->size; ++r) {
        h->send_counts[r] = 0;
        for (int l = 0; r != h->rank && l < h->n_owned; ++l)
            if (box_distance(boxes + n_box * r, dim, states + (size_t)stride * (size_t)l) < h->reach) ++h->send_counts[r];
        n_send += h->send_counts[r];
    }
    free(h->send_owned), free(h->send_q);
    h->n_send = n_send;
    h->send_owned = malloc((size_t)(n_send > 0 ? n_send : 1) * sizeof *h->send_owned);
    const size_t width = (size_t)h->width;
    h->send_q = malloc(width * (size_t)(n_send > 0 ? n_send : 1) * sizeof *h->send_q);
    const size_t record = record_size(h->width);
    char *records = malloc((size_t)(n_send > 0 ? n_send : 1) * record);
    bool ok = h->send_owned && h->send_q && records;
    if (ok) {
        long k = 0;
        for (int r = 0; r < h->size; ++r)
            for (int l = 0; r != h->rank && l < h->n_owned; ++l) {
                const double *q = states + (size_t)stride * (size_t)l;
                if (box_distance(boxes + n_box * r, dim, q) < h->reach) {
                    h->send_owned[k] = l;
                    record_put(records + record * (size_t)k, h->width, index[l], q, radius ? radius[l] : h->uniform_radius);
                    ++k;
                }
            }
    }
    free(boxes);
    if (!exchange_all_ok(h->comm, ok)) {
        free(records);
        return -1;
    }
    void *received = NULL;
    long got = exchange_records(h->comm, records, h->send_counts, record, &received, h->recv_counts);
    free(records);
    if (got < 0) return -1;
    free(h->ghost_index), free(h->ghost_q), free(h->ghost_r);
    h->n_ghosts = got;
    h->ghost_index = malloc((size_t)(got > 0 ? got : 1) * sizeof *h->ghost_index);
    h->ghost_q = malloc(width * (size_t)(got > 0 ? got : 1) * sizeof *h->ghost_q);
    h->ghost_r = malloc((size_t)(got > 0 ? got : 1) * sizeof *h->ghost_r);
    ok = h->ghost_index && h->ghost_q && h->ghost_r;
    const char *in = received;
    for (long k = 0; ok && k < got; ++k) {
        const char *at = in + record * (size_t)k;
        memcpy(&h->ghost_index[k], at, sizeof *h->ghost_index);
        memcpy(h->ghost_q + width * (size_t)k, at + sizeof(apf_index), width * sizeof *h->ghost_q);
        memcpy(&h->ghost_r[k], at + sizeof(apf_index) + width * sizeof *h->ghost_q, sizeof *h->ghost_r);
    }
    free(received);
    ++h->builds;
    return exchange_all_ok(h->comm, ok) ? 0 : -1;
}

/* The same robots' states again, in the build's order. */
static int refresh(contact_halo *h, const double *states, int stride)
{
    const size_t width = (size_t)h->width;
    for (long k = 0; k < h->n_send; ++k) {
        const double *q = states + (size_t)stride * (size_t)h->send_owned[k];
        memcpy(h->send_q + width * (size_t)k, q, width * sizeof *q);
    }
    void *received = NULL;
    long got = exchange_records(h->comm, h->send_q, h->send_counts, width * sizeof *h->send_q, &received,
                                h->recv_counts);
    if (got < 0) return -1;
    if (got > 0) memcpy(h->ghost_q, received, width * (size_t)got * sizeof *h->ghost_q);
    free(received);
    return 0;
}

bool contact_halo_due(contact_halo *h, const double *states, int stride, bool first)
{
    bool due = first;
    h->moved = 0;
    if (!first) {
        /* the largest squared displacement, then one root: sqrt is correctly rounded and
         * monotone, so sqrt(max d^2) is max sqrt(d^2) bit for bit; a NaN is skipped, as
         * fmax skipped it (the comparison is false), without fmax's call */
        double moved2 = 0;
        for (int l = 0; l < h->n_owned; ++l) {
            double d2 = moved_squared(h, l, states + (size_t)stride * (size_t)l);
            moved2 = d2 > moved2 ? d2 : moved2;
        }
        double moved = sqrt(moved2);
        h->moved = h->size > 1 ? exchange_max(h->comm, moved) : moved;
        due = h->moved > h->half_skin;
    }
    if (due) h->moved = 0; /* the build's positions will be the current ones */
    return due;
}

int contact_halo_build(contact_halo *h, const double *states, int stride, const apf_index *index,
                       const double *radius)
{
    if (h->size == 1) { /* no other rank: only the build positions (for the next decision) */
        keep_built(h, states, stride);
        return 0;
    }
    return build(h, states, stride, index, radius);
}

int contact_halo_refresh(contact_halo *h, const double *states, int stride)
{
    return h->size == 1 ? 0 : refresh(h, states, stride);
}

int contact_halo_update(contact_halo *h, const double *states, int stride, const apf_index *index,
                        const double *radius, bool first, bool *rebuilt)
{
    *rebuilt = contact_halo_due(h, states, stride, first);
    return *rebuilt ? contact_halo_build(h, states, stride, index, radius) : contact_halo_refresh(h, states, stride);
}

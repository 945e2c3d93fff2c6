/* The contact ghosts (see contact_halo.h). */
#include "parallel/contact_halo.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* A robot as a build sends it. */
typedef struct halo_record {
    apf_index index;
    double s[4], r; /* position, velocity (width 4; else 0), radius */
} halo_record;

int contact_halo_init(contact_halo *h, const apf_comm *comm, int n_owned, double reach, double half_skin)
{
    return contact_halo_init_width(h, comm, n_owned, reach, half_skin, 2);
}

int contact_halo_init_width(contact_halo *h, const apf_comm *comm, int n_owned, double reach, double half_skin,
                            int width)
{
    memset(h, 0, sizeof *h);
    h->comm = comm;
    h->size = exchange_size(comm);
    h->rank = exchange_rank(comm);
    h->reach = reach;
    h->half_skin = half_skin;
    h->width = width;
    h->n_owned = n_owned;
    h->built = calloc(2 * (size_t)(n_owned > 0 ? n_owned : 1), sizeof *h->built);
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

/* The distance from q to the box (low x, low y, high x, high y); inf for an empty box. */
static double box_distance(const double box[4], const double q[2])
{
    if (!(box[0] <= box[2])) return HUGE_VAL;
    double dx = fmax(fmax(box[0] - q[0], q[0] - box[2]), 0), dy = fmax(fmax(box[1] - q[1], q[1] - box[3]), 0);
    return sqrt(dx * dx + dy * dy);
}

static int build(contact_halo *h, const double *states, int stride, const apf_index *index, const double *radius)
{
    double box[4] = {HUGE_VAL, HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    for (int l = 0; l < h->n_owned; ++l) {
        const double *q = states + (size_t)stride * (size_t)l;
        box[0] = fmin(box[0], q[0]), box[1] = fmin(box[1], q[1]);
        box[2] = fmax(box[2], q[0]), box[3] = fmax(box[3], q[1]);
        h->built[2 * l] = q[0], h->built[2 * l + 1] = q[1];
    }
    double *boxes = malloc(4 * (size_t)h->size * sizeof *boxes);
    if (!exchange_all_ok(h->comm, boxes != NULL)) {
        free(boxes);
        return -1;
    }
    exchange_allgather_doubles(h->comm, box, 4, boxes);
    /* what each rank needs: counted, then filled rank by rank */
    long n_send = 0;
    for (int r = 0; r < h->size; ++r) {
        h->send_counts[r] = 0;
        for (int l = 0; r != h->rank && l < h->n_owned; ++l)
            if (box_distance(boxes + 4 * r, states + (size_t)stride * (size_t)l) < h->reach) ++h->send_counts[r];
        n_send += h->send_counts[r];
    }
    free(h->send_owned), free(h->send_q);
    h->n_send = n_send;
    h->send_owned = malloc((size_t)(n_send > 0 ? n_send : 1) * sizeof *h->send_owned);
    const size_t width = (size_t)h->width;
    h->send_q = malloc(width * (size_t)(n_send > 0 ? n_send : 1) * sizeof *h->send_q);
    halo_record *records = malloc((size_t)(n_send > 0 ? n_send : 1) * sizeof *records);
    bool ok = h->send_owned && h->send_q && records;
    if (ok) {
        long k = 0;
        for (int r = 0; r < h->size; ++r)
            for (int l = 0; r != h->rank && l < h->n_owned; ++l) {
                const double *q = states + (size_t)stride * (size_t)l;
                if (box_distance(boxes + 4 * r, q) < h->reach) {
                    h->send_owned[k] = l;
                    records[k] = (halo_record){index[l], {q[0], q[1], 0, 0}, radius ? radius[l] : h->uniform_radius};
                    if (width == 4) records[k].s[2] = q[2], records[k].s[3] = q[3];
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
    long got = exchange_records(h->comm, records, h->send_counts, sizeof *records, &received, h->recv_counts);
    free(records);
    if (got < 0) return -1;
    free(h->ghost_index), free(h->ghost_q), free(h->ghost_r);
    h->n_ghosts = got;
    h->ghost_index = malloc((size_t)(got > 0 ? got : 1) * sizeof *h->ghost_index);
    h->ghost_q = malloc(width * (size_t)(got > 0 ? got : 1) * sizeof *h->ghost_q);
    h->ghost_r = malloc((size_t)(got > 0 ? got : 1) * sizeof *h->ghost_r);
    ok = h->ghost_index && h->ghost_q && h->ghost_r;
    const halo_record *in = received;
    for (long k = 0; ok && k < got; ++k) {
        h->ghost_index[k] = in[k].index;
        for (size_t c = 0; c < width; ++c)
            h->ghost_q[width * (size_t)k + c] = in[k].s[c];
        h->ghost_r[k] = in[k].r;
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
            const double *q = states + (size_t)stride * (size_t)l;
            double dx = q[0] - h->built[2 * l], dy = q[1] - h->built[2 * l + 1];
            double d2 = dx * dx + dy * dy;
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
        for (int l = 0; l < h->n_owned; ++l)
            h->built[2 * l] = states[(size_t)stride * (size_t)l], h->built[2 * l + 1] = states[(size_t)stride * (size_t)l + 1];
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

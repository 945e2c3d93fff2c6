/* The distributed setup of a spread swarm (see spread.h): its five steps, each in its file
 * (spread_block.c, spread_sort.c, spread_candidates.c, spread_edges.c, spread_view.c; a
 * file layout's reading and rows: spread_file.c), run in order, with the checks that a
 * rank's share fits its int-indexed arrays. */
#include "parallel/spread.h"

#include "base/util.h"
#include "parallel/spread_block.h"
#include "parallel/spread_candidates.h"
#include "parallel/spread_edges.h"
#include "parallel/spread_file.h"
#include "parallel/spread_record.h"
#include "parallel/spread_sort.h"
#include "parallel/spread_view.h"

#include <inttypes.h>
#include <limits.h>
#include <stdlib.h>
#include <string.h>

/* The most robots a rank may own: its arrays of owned robots, ghosts and edges are indexed
 * in int (formation_edge), with room left for the ghosts and candidates of its share. */
#define SPREAD_RANK_ROBOTS_MAX (INT_MAX / 4)

/* Whether this rank's count of what (its robots known, its edges) fits its int-indexed
 * arrays (up to most): SPREAD_OK on every rank, or the failure (the ranks that are over
 * say so, naming the limit). Collective. */
static int fits_rank(const apf_comm *comm, const apf_params *p, long count, long most, const char *what,
                     diagnostics *diag)
{
    bool ok = count <= most;
    if (!ok)
        diagnostics_add(diag,
                        "%" PRId64 " robots on %d ranks: rank %d holds %ld %s, more than the %ld one rank holds "
                        "(its local indices are int): expected more ranks",
                        p->n_robots, exchange_size(comm), exchange_rank(comm), count, what, most);
    return spread_settle(comm, ok);
}

/* The owned robots' initial states (*states: 4 doubles a robot, 6 in 3-D, in local order)
 * from their records (owned robots in index order in w->known) and a file's velocities
 * (velocity: 2 a robot, 3 in 3-D; or NULL: the layout's). Collective: 0, or -1 on every rank. */
static int make_states(const apf_comm *comm, const apf_params *p, const spread_work *w, const double *velocity,
                       const partition *pt, double **states)
{
    const long stride = p->dimension == 3 ? 6 : 4; /* a robot's state (dynamics.h) */
    *states = apf_calloc((size_t)stride * (size_t)pt->n_owned, sizeof **states);
    if (!exchange_all_ok(comm, *states != NULL)) return -1;
    for (long t = 0, l = 0; t < w->n_known; ++t)
        if (w->known[t].rank == pt->rank) {
            double *y = *states + stride * l;
            if (stride == 6) { /* x, y, z, vx, vy, vz */
                for (int c = 0; c < 3; ++c) {
                    y[c] = w->known[t].q[c];
                    y[3 + c] = velocity ? velocity[3 * l + c] : p->layout.velocity[c];
                }
                ++l;
                continue;
            }
            y[0] = w->known[t].q[0];
            y[1] = w->known[t].q[1];
            y[2] = velocity ? velocity[2 * l] : p->layout.velocity[0];
            y[3] = velocity ? velocity[2 * l + 1] : p->layout.velocity[1];
            ++l;
        }
    return 0;
}

int spread_build(const apf_comm *comm, apf_params *p, spread_file *rows, partition *pt, double **states,
                 spread_held *held, diagnostics *diag)
{
    memset(pt, 0, sizeof *pt);
    memset(held, 0, sizeof *held);
    *states = NULL;
    robot_record *mine = NULL, *owned = NULL, *candidates = NULL;
    double *velocity = NULL; /* a file's: the owned robots' initial velocities */
    spread_work w = {0};
    long count = 0;
    int size = exchange_size(comm);
    apf_index share = p->n_robots / size + (p->n_robots % size != 0); /* the most a rank owns */
    if (share > SPREAD_RANK_ROBOTS_MAX) {
        if (exchange_rank(comm) == 0)
            diagnostics_add(diag,
                            "%" PRId64 " robots on %d rank%s are %" PRId64 " a rank, more than the %d one rank "
                            "holds (its local indices are int): expected at least %" PRId64 " ranks",
                            p->n_robots, size, size == 1 ? "" : "s", share, SPREAD_RANK_ROBOTS_MAX,
                            (p->n_robots + SPREAD_RANK_ROBOTS_MAX - 1) / SPREAD_RANK_ROBOTS_MAX);
        return exchange_rank(comm) == 0 ? SPREAD_FAILED : SPREAD_FAILED_ELSEWHERE;
    }
    int status = spread_make_block(comm, p, rows, &mine, &count, held, diag);
    if (status != SPREAD_OK) return status;
    long n_owned = spread_sort_to_owners(comm, p, mine, count, &owned, w.box, held);
    if (n_owned < 0) goto out_of_memory;
    if (rows) {
        velocity = apf_calloc((p->dimension == 3 ? 3 : 2) * (size_t)n_owned, sizeof *velocity);
        if (!exchange_all_ok(comm, velocity != NULL) || spread_take_file_rows(comm, p, rows, owned, n_owned, velocity) != 0)
            goto out_of_memory;
        spread_held_robots(held, -rows->count);
        spread_file_destroy(rows); /* the owners have them */
    }
    long n_candidates = spread_gather_candidates(comm, p, owned, n_owned, &candidates);
    if (n_candidates < 0) goto out_of_memory;
    spread_held_robots(held, n_candidates);

    w.known = realloc(owned, (size_t)(n_owned + n_candidates + 1) * sizeof *owned);
    bool ok = w.known != NULL;
    if (ok) {
        memcpy(w.known + n_owned, candidates, (size_t)n_candidates * sizeof *candidates);
        w.n_known = n_owned + n_candidates;
        owned = NULL;
        qsort(w.known, (size_t)w.n_known, sizeof *w.known, spread_compare_index);
    }
    free(candidates);
    if (!exchange_all_ok(comm, ok)) goto out_of_memory;
    /* room left for the robots nearest's closure adds (checked as it adds them) */
    status = fits_rank(comm, p, w.n_known, INT_MAX / 2, "robot records (owned and candidates)", diag);
    if (status != SPREAD_OK) goto done;

    pt->n_global = p->n_robots;
    pt->size = exchange_size(comm);
    pt->rank = exchange_rank(comm);
    pt->n_owned = pt->n_local = (int)n_owned;
    pt->global = apf_calloc((size_t)n_owned, sizeof *pt->global);
    if (!exchange_all_ok(comm, pt->global != NULL)) goto out_of_memory;
    for (long t = 0, l = 0; t < w.n_known; ++t)
        if (w.known[t].rank == pt->rank) pt->global[l++] = w.known[t].index;

    char error[512];
    if (spread_find_edges(comm, p, &w, held, error, sizeof error) != 0) goto out_of_memory;
    status = fits_rank(comm, p, (long)w.edges.count, INT_MAX, "edges", diag);
    if (status != SPREAD_OK) goto done;
    apf_index counted = 0;
    for (size_t e = 0; e < w.edges.count; ++e)
        counted += w.known[w.edges.pairs[e][0]].rank == pt->rank;
    apf_index total = exchange_sum_index(comm, counted);
    if (total > APF_EDGES_MAX) {
        if (pt->rank == 0)
            diagnostics_add_at(diag, p->config_path, p->graph.head.line, "formation.edges",
                               "type \"%s\": %" PRId64 " edges, more than the %" PRId64 " allowed: expected a smaller %s",
                               p->graph.kind == GRAPH_RADIUS ? "radius" : "nearest", total, APF_EDGES_MAX,
                               p->graph.kind == GRAPH_RADIUS ? "radius" : "k");
        status = pt->rank == 0 ? SPREAD_FAILED : SPREAD_FAILED_ELSEWHERE;
        goto done;
    }
    p->n_edges = total;
    if (spread_build_view(comm, p, &w, pt, held) != 0) goto out_of_memory;
    if (params_names_on_owners(p) && spread_add_ghost_names(comm, p, pt) != 0) goto out_of_memory;
    /* the states last: the edge search's peak holds no states beside its records */
    if (make_states(comm, p, &w, velocity, pt, states) != 0) goto out_of_memory;
    status = SPREAD_OK;
    goto done;
out_of_memory:
    diagnostics_add(diag, "out of memory making this rank's share of the %" PRId64 " robots", p->n_robots);
    status = SPREAD_FAILED; /* every rank: the lowest reports */
done:
    free(velocity);
    free(owned);
    free(w.known);
    free(w.edges.pairs);
    if (status != SPREAD_OK) {
        partition_destroy(pt);
        free(*states);
        *states = NULL;
    }
    return status;
}

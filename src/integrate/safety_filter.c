/* The safety filter in the right-hand side (see safety_filter.h). */
#include "integrate/safety_filter.h"

#include "swarm/cells.h"
#include "swarm/contact_list.h"

#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

enum { FILTER_STATE = 4 }; /* q, v of a candidate in the plane (the state layout, dynamics.h) */
enum { FILTER_STATE_3D = 6 }; /* in 3-D (dynamics.h's SPACE_STATE) */

/* Shared pairs. A pair's row is the same bits from either robot but for the friction
 * term: |dp|, h and the margin are the same operations on the same values from either side
 * (dp and dv change sign, products and |dp| do not), the normal changes sign (-dp / |dp|
 * exactly). Owned robot u's QP, when it makes the row of a pair with an owned robot v
 * less than share_window after it in local number, leaves v the normal n and the margin's
 * share in v's bucket; v's QP, when the pass went through the robots one after another
 * from 0 (the pass's loops do: every robot below v has then left its rows), takes them
 * from there instead of making them: -n and the margin plus its own friction term, its h
 * counted by u on this rank. The candidates below v within the window are marked in the
 * lists (LIST_BELOW; LIST_ABOVE: above u within it). The rows go in the order they come;
 * when one binds (the solve is needed), they are put in the lists' order, by increasing
 * global index, first: the same rows in the same order as without sharing. */
enum {
    SHARE_WINDOW = 4096, /* buckets at most */
    SHARE_ROWS = 4,      /* rows a bucket holds (more: v makes its rows below itself) */
    LIST_BELOW = 1 << 30,
    LIST_ABOVE = 1 << 29,
    LIST_CANDIDATE = LIST_ABOVE - 1 /* the candidate's number in a list entry */
};
typedef struct safety_share_bucket {
    long pass;                 /* the pass its rows are of */
    int v;                     /* the robot they are for */
    int count;                 /* rows left; SHARE_ROWS + 1: more came (v makes them all) */
    int u[SHARE_ROWS];         /* from whom */
    double row[SHARE_ROWS][3]; /* u's normal, the margin's share */
} safety_share_bucket;

int safety_filter_init(safety_filter *f, const apf_params *params, const apf_comm *comm, int n_owned,
                       const apf_index *owned_index)
{
    memset(f, 0, sizeof *f);
    f->dim = params->dimension == 3 ? 3 : 2;
    f->state = f->dim == 3 ? FILTER_STATE_3D : FILTER_STATE;
    f->gamma = params->safety_gamma;
    f->range = params->safety_range;
    f->alpha = params->max_acceleration;
    f->distance_bodies = params->safety_distance_bodies;
    f->distance = params->safety_distance;
    f->deadlock = params->safety_deadlock;
    f->deflection = params->safety_deflection;
    /* a skin that is a fair part of the range, and no smaller than a body: the lists are
     * rebuilt when a robot moved half of it */
    double r_max = params_body_radius_max(params);
    f->skin = fmax(0.25 * f->range, r_max);
    f->n_owned = n_owned;
    f->owned_index = owned_index;
    f->obstacles = params->obstacles;
    f->n_obstacles = (int)params->n_obstacles;
    f->has_workspace = params->has_workspace;
    f->workspace = params->workspace;
    f->h_min = f->h_window = INFINITY;
    safety_set_init(&f->set, f->dim, NULL, 0); /* its rows from the first build (build_lists) */
    size_t owned = (size_t)(n_owned > 0 ? n_owned : 1);
    /* the radii: one for all (a layout: no array), else each owned robot's */
    double uniform = 0;
    bool one_radius = params_uniform_radius(params, &uniform);
    f->owned_radius = one_radius ? NULL : malloc(owned * sizeof *f->owned_radius);
    f->first = calloc(owned + 1, sizeof *f->first);
    f->share_window = 0;
    if (n_owned >= 2 && f->dim == 2) { /* the plane's shared pairs (3-D: each robot its own rows) */
        f->share_window = 2;
        while (f->share_window < n_owned && f->share_window < SHARE_WINDOW)
            f->share_window *= 2;
        f->share = calloc((size_t)f->share_window, sizeof *f->share);
        for (int b = 0; f->share && b < f->share_window; ++b)
            f->share[b].pass = -1;
    }
    const double reach = f->range + 2 * f->skin;
    if ((!one_radius && !f->owned_radius) || !f->first || (f->share_window > 0 && !f->share) ||
        (f->dim == 3 ? contact_halo_init_space(&f->halo, comm, n_owned, reach, f->skin / 2, 3, FILTER_STATE_3D)
                     : contact_halo_init_width(&f->halo, comm, n_owned, reach, f->skin / 2, FILTER_STATE)) != 0) {
        safety_filter_destroy(f);
        return -1;
    }
    f->halo.uniform_radius = uniform;
    for (int l = 0; !one_radius && l < n_owned; ++l)
        f->owned_radius[l] = params_robot_radius(params, owned_index[l]);
    return 0;
}

void safety_filter_destroy(safety_filter *f)
{
    contact_halo_destroy(&f->halo);
    free(f->owned_radius);
    free(f->first), free(f->neighbor), free(f->rows), free(f->row_from), free(f->share);
    memset(f, 0, sizeof *f);
}

/* The candidates as they are now: the pass's owned states and the halo's ghosts, in place
 * (the pass computes every QP before it writes a state: dynamics_pass_prepare). */
static void see_points(safety_filter *f, const double *owned_states)
{
    f->points = (contact_points){.n = f->n_owned + (int)f->halo.n_ghosts,
                                 .n_owned = f->n_owned,
                                 .owned_q = owned_states,
                                 .owned_r = f->owned_radius,
                                 .uniform_r = f->halo.uniform_radius,
                                 .owned_index = f->owned_index,
                                 .owned_stride = f->state,
                                 .ghost_q = f->halo.ghost_q,
                                 .ghost_r = f->halo.ghost_r,
                                 .ghost_index = f->halo.ghost_index,
                                 .ghost_stride = f->state};
}

/* A candidate of a list, by global index (the rows' order). */
typedef struct ranked {
    apf_index index;
    int candidate;
} ranked;

/* By increasing global index (each once: the order is qsort's), by insertion: a list is a
 * handful of candidates, for which qsort's merge sort (a buffer and a call a comparison)
 * cost more than the rest of the build. */
static void sort_ranked(ranked *segment, long count)
{
    for (long k = 1; k < count; ++k) {
        const ranked key = segment[k];
        long i = k;
        for (; i > 0 && segment[i - 1].index > key.index; --i)
            segment[i] = segment[i - 1];
        segment[i] = key;
    }
}

/* A robot's pair rows, from[k] the candidate of row k, by increasing global index of their
 * candidates (each once), by insertion: into the lists' order. */
static void sort_rows(const contact_points *p, safety_halfspace *rows, int *from, int n)
{
    for (int k = 1; k < n; ++k) {
        const safety_halfspace row = rows[k];
        const int candidate = from[k];
        const apf_index at = contact_points_index(p, candidate);
        int i = k;
        for (; i > 0 && contact_points_index(p, from[i - 1]) > at; --i)
            rows[i] = rows[i - 1], from[i] = from[i - 1];
        rows[i] = row, from[i] = candidate;
    }
}

/* Each owned robot's candidates within range + 2 skin at the pass's positions, sorted by
 * global index, over the squares of a cell list (the 9 around each robot's) or in R^3
 * (space: the cubes, the 27 around; a constant where inlined, so that neither loop tests
 * the dimension). The plane's entries carry the shared pairs' marks; the 3-D robot makes
 * each of its rows. Returns 0 or -1 (memory). */
static inline __attribute__((always_inline)) int build_lists_in(safety_filter *f, bool space)
{
    const contact_points *p = &f->points;
    const int n = p->n, dims = space ? 3 : 2, layers = space ? 1 : 0;
    const double cut = f->range + 2 * f->skin;
    f->longest = 0;
    f->first[0] = 0;
    if (f->n_owned == 0) return 0;
    double low[3] = {0, 0, 0};
    for (int d = 0; d < dims; ++d)
        low[d] = contact_points_q(p, 0)[d];
    for (int k = 1; k < n; ++k) {
        const double *q = contact_points_q(p, k);
        for (int d = 0; d < dims; ++d)
            low[d] = q[d] < low[d] ? q[d] : low[d];
    }
    cells c;
    if ((space ? cells_init_3d(&c, n, low[0], low[1], low[2], cut) : cells_init(&c, n, low[0], low[1], cut)) != 0)
        return -1;
    for (int k = 0; k < n; ++k)
        cells_insert(&c, k, contact_points_q(p, k));
    long used = 0;
    int status = 0;
    ranked *segment = NULL;
    long segment_capacity = 0;
    for (int u = 0; u < f->n_owned && status == 0; ++u) {
        const double *qu = contact_points_q(p, u);
        long count = 0;
        for (int dx = -1; dx <= 1; ++dx)
            for (int dy = -1; dy <= 1; ++dy)
                for (int dz = -layers; dz <= layers; ++dz) {
                    int cx = c.cx[u] + dx, cy = c.cy[u] + dy, cz = space ? c.cz[u] + dz : 0;
                    for (int v = space ? cells_first_3d(&c, cx, cy, cz) : cells_first(&c, cx, cy); v >= 0 && status == 0;
                         v = cells_next(&c, v)) {
                        if (v == u || !(space ? cells_in_3d(&c, v, cx, cy, cz) : cells_in(&c, v, cx, cy))) continue;
                        const double *qv = contact_points_q(p, v);
                        double ex = qu[0] - qv[0], ey = qu[1] - qv[1], e2 = ex * ex + ey * ey;
                        if (space) e2 += (qu[2] - qv[2]) * (qu[2] - qv[2]);
                        if (!(e2 < cut * cut)) continue;
                        if (count == segment_capacity) {
                            long grown_capacity = segment_capacity > 0 ? 2 * segment_capacity : 32;
                            ranked *grown = realloc(segment, (size_t)grown_capacity * sizeof *grown);
                            if (!grown) {
                                status = -1;
                                break;
                            }
                            segment = grown, segment_capacity = grown_capacity;
                        }
                        segment[count++] = (ranked){contact_points_index(p, v), v};
                    }
                }
        if (status != 0) break;
        sort_ranked(segment, count);
        if (used + count > f->n_neighbor_capacity) {
            long capacity = used + count > 2 * f->n_neighbor_capacity ? used + count : 2 * f->n_neighbor_capacity;
            int *grown = realloc(f->neighbor, (size_t)capacity * sizeof *grown);
            if (!grown) {
                status = -1;
                break;
            }
            f->neighbor = grown, f->n_neighbor_capacity = capacity;
        }
        for (long k = 0; k < count; ++k) { /* marked for the shared pairs (the plane's) */
            const int v = segment[k].candidate;
            const unsigned window = (unsigned)f->share_window;
            const int mark = space                                                   ? 0
                             : v < u && (unsigned)(u - v) < window                      ? LIST_BELOW
                             : v > u && v < f->n_owned && (unsigned)(v - u) < window ? LIST_ABOVE
                                                                                      : 0;
            f->neighbor[used + k] = v | mark;
        }
        used += count;
        if (used > INT32_MAX) status = -1; /* a rank's lists: int offsets */
        f->first[u + 1] = (int)used;
        if (count > f->longest) f->longest = (int)count;
    }
    free(segment);
    cells_destroy(&c);
    if (status != 0) return -1;
    int rows = f->longest + f->n_obstacles + 1;
    if (rows > f->row_capacity) {
        safety_halfspace *grown = realloc(f->rows, (size_t)rows * sizeof *grown);
        if (!grown) return -1;
        f->rows = grown, f->row_capacity = rows;
        int *from = realloc(f->row_from, (size_t)rows * sizeof *from);
        if (!from) return -1;
        f->row_from = from;
    }
    safety_set_init(&f->set, f->dim, f->rows, f->row_capacity);
    return 0;
}

static int build_lists(safety_filter *f) { return f->dim == 3 ? build_lists_in(f, true) : build_lists_in(f, false); }

int safety_filter_begin(safety_filter *f, const double *owned_states)
{
    bool rebuilt = false;
    if (contact_halo_update(&f->halo, owned_states, f->state, f->owned_index, f->owned_radius, !f->started,
                            &rebuilt) != 0)
        return -1;
    f->started = true;
    ++f->pass; /* new states: the buckets' rows are of the last pass */
    f->next = 0, f->in_turn = true;
    long n = f->n_owned + f->halo.n_ghosts;
    bool ok = n <= LIST_CANDIDATE; /* the lists' entries: the number and its marks */
    if (ok) {
        see_points(f, owned_states);
        if (rebuilt) ok = build_lists(f) == 0;
    }
    return exchange_all_ok(f->halo.comm, ok) ? 0 : -1;
}

/* control.safety.deadlock = "right_hand" (docs/model.md, "Deadlocks"): the nominal
 * acceleration a_des turned clockwise by theta = deflection * max_j w_j, with, for each
 * robot j within range, w_j = max(0, e_ij . a_des / |a_des|) * clamp(2 (range - |q_j -
 * q_i|) / (range - D_ij), 0, 1) and e_ij the unit vector from i to j: the more a robot is
 * ahead and the closer it is, the more the turn (all of it from halfway between range and
 * D_ij in). Robots that meet head-on all turn the same way round each other, as traffic in
 * a roundabout does, before their barriers lock them into a symmetric ring. Only the QP's
 * target moves: its rows stay as they are. The same robots and states as the rows, in the
 * same order, so the answer does not depend on the partition either. In R^3 (dims 3) the
 * weights take |.| in R^3 and the turn is about the z axis (clockwise seen from above: x
 * and y turned, z kept), so that a plane z = const gives the plane's turn bit for bit. */
static void deadlock_turn(const safety_filter *f, int l, const double *a_des, double *a_nom, int dims)
{
    const bool space = dims == 3;
    for (int c = 0; c < dims; ++c)
        a_nom[c] = a_des[c];
    double length2 = a_des[0] * a_des[0] + a_des[1] * a_des[1];
    if (space) length2 += a_des[2] * a_des[2];
    double length = sqrt(length2);
    if (!(length > 0.0)) return;
    const double *s = contact_points_q(&f->points, l);
    const double ux = a_des[0] / length, uy = a_des[1] / length, uz = space ? a_des[2] / length : 0.0;
    const double range2 = f->range * f->range;
    double weight = 0.0;
    for (int k = f->first[l]; k < f->first[l + 1]; ++k) {
        int j = f->neighbor[k] & LIST_CANDIDATE;
        const double *t = contact_points_q(&f->points, j);
        double ex = t[0] - s[0], ey = t[1] - s[1], d2 = ex * ex + ey * ey, along = ex * ux + ey * uy;
        if (space) {
            double ez = t[2] - s[2];
            d2 += ez * ez;
            along += ez * uz;
        }
        if (!(d2 < range2) || !(d2 > 0.0)) continue;
        double d = sqrt(d2), ahead = along / d;
        if (!(ahead > 0.0)) continue;
        double distance = f->distance_bodies ? contact_points_r(&f->points, l) + contact_points_r(&f->points, j) : f->distance;
        double span = f->range - distance;
        double near = span > 0.0 ? 2.0 * (f->range - d) / span : 1.0;
        if (near > 1.0) near = 1.0;
        if (ahead * near > weight) weight = ahead * near;
    }
    if (!(weight > 0.0)) return;
    double theta = f->deflection * weight, c = cos(theta), sn = sin(theta);
    a_nom[0] = c * a_des[0] + sn * a_des[1];
    a_nom[1] = -sn * a_des[0] + c * a_des[1];
}

bool safety_filter_robot(safety_filter *f, int l, const double a_des_given[2], double friction_rate, double a[2])
{
    /* locals: the row stores cannot be taken to change them */
    const int n_owned = f->points.n_owned;
    const double *const owned_q = f->points.owned_q, *const ghost_q = f->points.ghost_q;
    const double *const owned_r = f->points.owned_r, *const ghost_r = f->points.ghost_r;
    const double uniform_r = f->points.uniform_r;
    const double *s = owned_q + FILTER_STATE * (size_t)l;
    const double r_l = owned_r ? owned_r[l] : uniform_r;
    double a_turned[2];
    const double *a_des = a_des_given;
    if (f->deadlock == SAFETY_DEADLOCK_RIGHT_HAND) {
        deadlock_turn(f, l, a_des_given, a_turned, 2);
        a_des = a_turned;
    }
    /* safety_solve's first candidate, the optimum of the limit alone: each row is checked
     * against it as it is made, and when none is violated it is the answer (the solve's
     * own first case, the same bits) */
    double x[2] = {0.0, 0.0}, tol = 0.0;
    bool unbound = safety_limit_optimum_2d(a_des, f->alpha, x, &tol);
    /* the rows of the candidates within range, in the list's order (squares first: no root
     * for those out of range), made here with the set's arithmetic (safety_pair_row_2d) */
    const double alpha = f->alpha, alpha_sum = alpha + alpha, share_of_margin = alpha / alpha_sum, gamma = f->gamma;
    const double range2 = f->range * f->range;
    const bool distance_bodies = f->distance_bodies;
    const double distance = f->distance;
    const int *neighbor = f->neighbor;
    safety_halfspace *rows = f->rows;
    const double q[2] = {s[0], s[1]}, v[2] = {s[2], s[3]};
    int n_rows = 0, n_contact = 0;
    double h_min = INFINITY;
    int *from = f->row_from; /* the rows' neighbours: their order when the solve is needed */
    /* the shared pairs: the robots below l have all been through in this pass */
    const bool in_turn = f->in_turn && l == f->next && f->share_window > 0;
    f->in_turn = in_turn, f->next = l + 1;
    safety_share_bucket *const share = f->share;
    const unsigned window_mask = (unsigned)f->share_window - 1u;
    const long pass = f->pass;
    const safety_share_bucket *mine = in_turn ? &share[(unsigned)l & window_mask] : NULL;
    const int left = mine && mine->pass == pass && mine->v == l ? mine->count : 0;
    const int take = in_turn && left <= SHARE_ROWS ? LIST_BELOW : 0; /* the list's mark of the rows taken */
    for (int k = f->first[l], end = f->first[l + 1]; k < end; ++k) {
        const int entry = neighbor[k];
        if (entry & take) continue; /* its row, if any, is in l's bucket */
        const int j = entry & LIST_CANDIDATE;
        const double *t = j < n_owned ? owned_q + FILTER_STATE * (size_t)j
                                      : ghost_q + FILTER_STATE * (size_t)(j - n_owned);
        const double ex = q[0] - t[0], ey = q[1] - t[1];
        if (!(ex * ex + ey * ey < range2)) continue;
        const double r_j = j < n_owned ? (owned_r ? owned_r[j] : uniform_r) : ghost_r[j - n_owned];
        double h, margin_share;
        bool contact;
        safety_halfspace *row = &rows[n_rows];
        if (safety_pair_row_2d(q, v, t, t + 2, alpha_sum, share_of_margin, gamma, friction_rate,
                               distance_bodies ? r_l + r_j : distance, row, &h, &contact, &margin_share)) {
            from[n_rows++] = j;
            unbound = unbound && safety_row_holds_2d(row, x, tol);
            if (in_turn && (entry & LIST_ABOVE)) { /* j's bucket: this pass's, for j */
                safety_share_bucket *theirs = &share[(unsigned)j & window_mask];
                if (theirs->pass != pass || theirs->v != j) theirs->pass = pass, theirs->v = j, theirs->count = 0;
                if (theirs->count < SHARE_ROWS) {
                    const int e = theirs->count++;
                    theirs->u[e] = l;
                    theirs->row[e][0] = row->normal[0], theirs->row[e][1] = row->normal[1];
                    theirs->row[e][2] = margin_share;
                } else {
                    theirs->count = SHARE_ROWS + 1;
                }
            }
        }
        n_contact += contact;
        if (h < h_min) h_min = h;
    }
    for (int e = 0, taken = take ? left : 0; e < taken; ++e) { /* the rows the robots below left */
        safety_halfspace *row = &rows[n_rows];
        const double n0 = -mine->row[e][0], n1 = -mine->row[e][1];
        row->normal[0] = n0, row->normal[1] = n1, row->normal[2] = 0.0;
        row->bound = mine->row[e][2] + friction_rate * (n0 * v[0] + n1 * v[1]);
        from[n_rows++] = mine->u[e];
        unbound = unbound && safety_row_holds_2d(row, x, tol);
    }
    const int n_pair_rows = n_rows;
    safety_set *set = &f->set; /* on the rows' storage (build_lists) */
    if (f->n_obstacles > 0 || f->has_workspace) { /* their rows after the pairs', checked the same way */
        safety_set_begin(set, s, s + 2, alpha, friction_rate, gamma);
        set->n_rows = n_rows, set->n_contact = n_contact, set->h_min = h_min;
        for (int k = 0; k < f->n_obstacles; ++k) {
            const apf_disc *o = &f->obstacles[k];
            double ex = s[0] - o->center[0], ey = s[1] - o->center[1];
            if (sqrt(ex * ex + ey * ey) - o->radius < f->range) safety_set_add_obstacle(set, o->center, o->radius + r_l);
        }
        if (f->has_workspace) safety_set_add_workspace(set, f->workspace.center, f->workspace.radius - r_l);
        for (int k = n_rows; k < set->n_rows && unbound; ++k)
            unbound = safety_row_holds_2d(&rows[k], x, tol);
        n_rows = set->n_rows, h_min = set->h_min;
    }
    bool changed, saturated, infeasible = false;
    if (unbound) { /* safety_solve's answer: its first case */
        a[0] = x[0], a[1] = x[1];
        changed = x[0] != a_des[0] || x[1] != a_des[1];
        saturated = safety_saturated_2d(x, alpha);
    } else {
        if (take && left > 0) sort_rows(&f->points, rows, from, n_pair_rows); /* the lists' order: the solve's */
        safety_result result;
        safety_solve(2, rows, n_rows, a_des, alpha, &result);
        a[0] = result.a[0], a[1] = result.a[1];
        changed = result.changed, saturated = result.saturated, infeasible = result.infeasible;
    }
    if (a_des != a_des_given) changed = a[0] != a_des_given[0] || a[1] != a_des_given[1];
    f->filtered += changed;
    f->saturated += saturated;
    f->infeasible += infeasible;
    if (h_min < f->h_min) f->h_min = h_min;
    if (h_min < f->h_window) f->h_window = h_min;
    return saturated;
}

bool safety_filter_robot_space(safety_filter *f, int l, const double a_des[3], double friction_rate, double a[3])
{
    const contact_points *p = &f->points;
    const double *s = contact_points_q(p, l);
    const double r_l = contact_points_r(p, l);
    const double range2 = f->range * f->range;
    safety_set *set = &f->set; /* on the rows' storage (build_lists) */
    safety_set_begin(set, s, s + 3, f->alpha, friction_rate, f->gamma);
    /* the candidates within range, by increasing global index (the list's order) */
    for (int k = f->first[l], end = f->first[l + 1]; k < end; ++k) {
        const int j = f->neighbor[k];
        const double *t = contact_points_q(p, j);
        const double ex = s[0] - t[0], ey = s[1] - t[1], ez = s[2] - t[2];
        if (!(ex * ex + ey * ey + ez * ez < range2)) continue;
        const double distance = f->distance_bodies ? r_l + contact_points_r(p, j) : f->distance;
        safety_set_add_pair(set, t, t + 3, f->alpha, distance);
    }
    for (int k = 0; k < f->n_obstacles; ++k) {
        const apf_disc *o = &f->obstacles[k];
        double ex = s[0] - o->center[0], ey = s[1] - o->center[1], ez = s[2] - o->center[2];
        if (sqrt(ex * ex + ey * ey + ez * ez) - o->radius < f->range)
            safety_set_add_obstacle(set, o->center, o->radius + r_l);
    }
    if (f->has_workspace) safety_set_add_workspace(set, f->workspace.center, f->workspace.radius - r_l);
    double a_turned[3];
    if (f->deadlock == SAFETY_DEADLOCK_RIGHT_HAND) {
        deadlock_turn(f, l, a_des, a_turned, 3);
        a_des = a_turned;
    }
    safety_result result;
    safety_set_solve(set, a_des, &result);
    for (int d = 0; d < 3; ++d)
        a[d] = result.a[d];
    f->filtered += result.changed;
    f->saturated += result.saturated;
    f->infeasible += result.infeasible;
    if (set->h_min < f->h_min) f->h_min = set->h_min;
    if (set->h_min < f->h_window) f->h_window = set->h_min;
    return result.saturated;
}

void safety_filter_ledger(const safety_filter *f, const apf_comm *comm, safety_ledger *ledger)
{
    *ledger = (safety_ledger){.on = f != NULL, .h_min = INFINITY};
    if (!f) return;
    apf_index counts[3] = {f->filtered, f->saturated, f->infeasible};
    for (int k = 0; k < 3; ++k) /* integers: the same sum in any order */
        counts[k] = exchange_sum_index(comm, counts[k]);
    ledger->filtered = counts[0], ledger->saturated = counts[1], ledger->infeasible = counts[2];
    ledger->h_min = exchange_min(comm, f->h_min);
}

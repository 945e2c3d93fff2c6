/* The safety filter in the right-hand side (see safety_filter.h). */
#include "integrate/safety_filter.h"

#include "swarm/cells.h"
#include "swarm/contact_list.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

enum { FILTER_STATE = 4 }; /* q, v of a candidate (the state layout, dynamics.h) */

int safety_filter_init(safety_filter *f, const apf_params *params, const apf_comm *comm, int n_owned,
                       const apf_index *owned_index)
{
    memset(f, 0, sizeof *f);
    f->dim = 2;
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
    if ((!one_radius && !f->owned_radius) || !f->first ||
        contact_halo_init_width(&f->halo, comm, n_owned, f->range + 2 * f->skin, f->skin / 2, FILTER_STATE) != 0) {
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
    free(f->first), free(f->neighbor), free(f->rows), free(f->near), free(f->near_distance);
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
                                 .owned_stride = FILTER_STATE,
                                 .ghost_q = f->halo.ghost_q,
                                 .ghost_r = f->halo.ghost_r,
                                 .ghost_index = f->halo.ghost_index,
                                 .ghost_stride = FILTER_STATE};
}

/* A candidate of a list, by global index (the rows' order). */
typedef struct ranked {
    apf_index index;
    int candidate;
} ranked;

static int compare_ranked(const void *a, const void *b)
{
    apf_index x = ((const ranked *)a)->index, y = ((const ranked *)b)->index;
    return (x > y) - (x < y);
}

/* Each owned robot's candidates within range + 2 skin at the pass's positions, sorted by
 * global index. Returns 0 or -1 (memory). */
static int build_lists(safety_filter *f)
{
    const contact_points *p = &f->points;
    const int n = p->n;
    const double cut = f->range + 2 * f->skin;
    f->longest = 0;
    f->first[0] = 0;
    if (f->n_owned == 0) return 0;
    double x0 = contact_points_q(p, 0)[0], y0 = contact_points_q(p, 0)[1];
    for (int k = 1; k < n; ++k) {
        const double *q = contact_points_q(p, k);
        x0 = q[0] < x0 ? q[0] : x0, y0 = q[1] < y0 ? q[1] : y0;
    }
    cells c;
    if (cells_init(&c, n, x0, y0, cut) != 0) return -1;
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
            for (int dy = -1; dy <= 1; ++dy) {
                int cx = c.cx[u] + dx, cy = c.cy[u] + dy;
                for (int v = cells_first(&c, cx, cy); v >= 0 && status == 0; v = cells_next(&c, v)) {
                    if (v == u || !cells_in(&c, v, cx, cy)) continue;
                    const double *qv = contact_points_q(p, v);
                    double ex = qu[0] - qv[0], ey = qu[1] - qv[1];
                    if (!(ex * ex + ey * ey < cut * cut)) continue;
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
        if (count > 1) qsort(segment, (size_t)count, sizeof *segment, compare_ranked); /* none: no array */
        if (used + count > f->n_neighbor_capacity) {
            long capacity = used + count > 2 * f->n_neighbor_capacity ? used + count : 2 * f->n_neighbor_capacity;
            int *grown = realloc(f->neighbor, (size_t)capacity * sizeof *grown);
            if (!grown) {
                status = -1;
                break;
            }
            f->neighbor = grown, f->n_neighbor_capacity = capacity;
        }
        for (long k = 0; k < count; ++k)
            f->neighbor[used + k] = segment[k].candidate;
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
        const double **near = realloc(f->near, (size_t)rows * sizeof *near);
        if (!near) return -1;
        f->near = near;
        double *near_distance = realloc(f->near_distance, (size_t)rows * sizeof *near_distance);
        if (!near_distance) return -1;
        f->near_distance = near_distance;
    }
    safety_set_init(&f->set, f->dim, f->rows, f->row_capacity);
    return 0;
}

int safety_filter_begin(safety_filter *f, const double *owned_states)
{
    bool rebuilt = false;
    if (contact_halo_update(&f->halo, owned_states, FILTER_STATE, f->owned_index, f->owned_radius, !f->started,
                            &rebuilt) != 0)
        return -1;
    f->started = true;
    long n = f->n_owned + f->halo.n_ghosts;
    bool ok = n <= INT32_MAX;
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
 * same order, so the answer does not depend on the partition either. */
static void deadlock_turn(const safety_filter *f, int l, const double a_des[2], double a_nom[2])
{
    a_nom[0] = a_des[0], a_nom[1] = a_des[1];
    double length = sqrt(a_des[0] * a_des[0] + a_des[1] * a_des[1]);
    if (!(length > 0.0)) return;
    const double *s = contact_points_q(&f->points, l);
    const double ux = a_des[0] / length, uy = a_des[1] / length;
    const double range2 = f->range * f->range;
    double weight = 0.0;
    for (int k = f->first[l]; k < f->first[l + 1]; ++k) {
        int j = f->neighbor[k];
        const double *t = contact_points_q(&f->points, j);
        double ex = t[0] - s[0], ey = t[1] - s[1], d2 = ex * ex + ey * ey;
        if (!(d2 < range2) || !(d2 > 0.0)) continue;
        double d = sqrt(d2), ahead = (ex * ux + ey * uy) / d;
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
    const double *s = contact_points_q(&f->points, l);
    const double r_l = contact_points_r(&f->points, l);
    double a_turned[2];
    const double *a_des = a_des_given;
    if (f->deadlock == SAFETY_DEADLOCK_RIGHT_HAND) {
        deadlock_turn(f, l, a_des_given, a_turned);
        a_des = a_turned;
    }
    safety_set *set = &f->set; /* on the rows' storage (build_lists) */
    safety_set_begin(set, s, s + 2, f->alpha, friction_rate, f->gamma);
    const double range2 = f->range * f->range; /* squares: no root for the candidates out of range */
    /* the candidates in range, in the list's order, then their rows at once (locals: the
     * stores below cannot then be taken to change the filter's fields) */
    const contact_points points = f->points;
    const int *neighbor = f->neighbor;
    const double **near_state = f->near;
    double *near_distance = f->near_distance;
    const bool distance_bodies = f->distance_bodies;
    const double distance = f->distance;
    int near = 0;
    for (int k = f->first[l], end = f->first[l + 1]; k < end; ++k) {
        int j = neighbor[k];
        const double *t = contact_points_q(&points, j);
        double ex = s[0] - t[0], ey = s[1] - t[1];
        if (!(ex * ex + ey * ey < range2)) continue;
        near_state[near] = t;
        near_distance[near++] = distance_bodies ? r_l + contact_points_r(&points, j) : distance;
    }
    safety_set_add_pairs(set, near, near_state, near_distance, f->alpha);
    for (int k = 0; k < f->n_obstacles; ++k) {
        const apf_disc *o = &f->obstacles[k];
        double ex = s[0] - o->center[0], ey = s[1] - o->center[1];
        if (sqrt(ex * ex + ey * ey) - o->radius < f->range) safety_set_add_obstacle(set, o->center, o->radius + r_l);
    }
    if (f->has_workspace) safety_set_add_workspace(set, f->workspace.center, f->workspace.radius - r_l);
    safety_result result;
    safety_set_solve(set, a_des, &result);
    a[0] = result.a[0];
    a[1] = result.a[1];
    if (a_des != a_des_given) result.changed = a[0] != a_des_given[0] || a[1] != a_des_given[1];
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

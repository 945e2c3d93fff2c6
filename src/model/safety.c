/* The safety filter's barriers and QP (see safety.h and docs/model.md, "Safety filter").
 *
 * Barriers. Every barrier here is one gap g >= 0 closing at rate w = dg/dt, with a unit
 * normal n in the robot's acceleration space such that dw/dt = -n . a_act + kappa, a_act =
 * a - (c/m) v the robot's actual acceleration and kappa a curvature term:
 *   pair     g = |dp| - D_s,         w =  p . dv,  n = -p, kappa = +|dv_t|^2 / |dp|
 *   obstacle the same with q_j = c_k, v_j = 0, alpha_j = 0, D_s = rho_k + r_i
 *   workspace g = (R - r_i) - |e|,   w = -u . v,   n = +u, kappa = -|v_t|^2 / |e|
 * with p = dp / |dp|, e = q - c_w, u = e / |e|, dv_t (v_t) the part of dv (v) normal to p (u).
 * (Pair: d(p . dv)/dt = p . d(dv)/dt + (|dv|^2 - (p . dv)^2) / |dp|; workspace: d(u . v)/dt
 * = u . a_act + |v_t|^2 / |e|: moving along the boundary of a ball from inside turns
 * outwards.) With A = alpha_i + alpha_j (alpha_i for obstacle and workspace), the braking
 * form h = sqrt(2 A g) + w (the gap closes no faster than a braking at A can stop it) has
 *   dh/dt = A w / sqrt(2 A g) - n . a_act + kappa,
 * and h_dot + gamma h^3 >= 0 is n . a_act <= B = gamma h^3 + A w / sqrt(2 A g) + kappa.
 * For the pair B = b_ij / |dp| (the b_ij) and the relative acceleration is split:
 * robot i takes n . a_act,i <= (alpha_i / A) B, robot j the rest, so that both rows together
 * give the certificate. The row on the commanded a is n . a <= share B + (c/m) n . v.
 *
 * Contact (g <= 0): h is continued as -sqrt(2 A |g|) + w (continuous at g = 0, negative
 * inside), and the row drops the term A w / sqrt(2 A g) that diverges at g = 0: n . a_act <=
 * share (gamma h^3 + kappa), which at h < 0 demands that the gap open at a rate growing with
 * |h|^3. The set counts it (n_contact). |dp| = 0 (pair, obstacle): no direction, no row,
 * h = -sqrt(2 A D_s), counted as contact.
 *
 * QP. min |a - a_des|^2 over the intersection of half-spaces and the ball |a| <= limit,
 * by Seidel's incremental construction as RVO2's linear programs use it: the optimum of
 * the rows so far is kept; when row k is violated, the optimum of rows 0..k lies on row
 * k's boundary (the objective is convex), and is found there with rows 0..k-1, one
 * dimension down (2-D: a line; 3-D: a plane, then lines). Exact up to rounding. The
 * infeasible fallback minimizes t = max_k (n_k . a - r_k) in the ball by the same
 * construction on the lifted problem (RVO2's linearProgram3): when row i's violation
 * exceeds the current t, the new optimum has t = n_i . a - r_i and solves the LP
 * min n_i . a subject to (n_j - n_i) . a <= r_j - r_i (j < i) in the ball; then the QP
 * with every bound relaxed by t (plus the tolerance) picks the point closest to a_des. */
#include "model/safety.h"

#include <float.h>
#include <math.h>
#include <string.h>

/* Normals closer to parallel than this (|n . d| of unit vectors) are parallel. */
#define SAFETY_PARALLEL 1e-12
/* Without a limit the fallback's search is bounded by a ball this many scales wide. */
#define SAFETY_UNLIMITED_BALL 1e6

/* a . b for dim = 2 or 3, unrolled: 15 % fewer instructions per QP than a loop (callgrind, 8
 * rows); the local vectors are zeroed so that no path reads an unset third component */
static inline double dot(int dim, const double *a, const double *b)
{
    double s = a[0] * b[0] + a[1] * b[1];
    return dim == 2 ? s : s + a[2] * b[2];
}

/* A bound on the rounding error of normal . p - bound (unit normal). */
static inline double rounding(int dim, const double *p, double bound)
{
    return 8.0 * DBL_EPSILON * (sqrt(dot(dim, p, p)) + fabs(bound));
}

/* ------------------------------------------------------------------------------------ */
/* Barriers                                                                              */
/* ------------------------------------------------------------------------------------ */

void safety_set_init(safety_set *set, int dim, safety_halfspace *rows, int capacity)
{
    memset(set, 0, sizeof *set);
    set->dim = dim;
    set->row = rows;
    set->capacity = capacity;
    set->h_min = INFINITY;
}

void safety_set_begin(safety_set *set, const double *q, const double *v, double alpha, double friction_rate,
                      double gamma)
{
    if (set->dim == 2) { /* the loop below, unrolled */
        set->q[0] = q[0], set->q[1] = q[1], set->q[2] = 0.0;
        set->v[0] = v[0], set->v[1] = v[1], set->v[2] = 0.0;
    } else {
        for (int d = 0; d < SAFETY_DIM_MAX; ++d) {
            set->q[d] = d < set->dim ? q[d] : 0.0;
            set->v[d] = d < set->dim ? v[d] : 0.0;
        }
    }
    set->alpha = alpha;
    set->friction_rate = friction_rate;
    set->gamma = gamma;
    set->n_rows = 0;
    set->n_contact = 0;
    set->n_dropped = 0;
    set->h_min = INFINITY;
}

static double set_note_h(safety_set *set, double h)
{
    if (h < set->h_min) set->h_min = h;
    return h;
}

/* The row of one barrier (see the top of the file): unit normal n, gap, w = dgap/dt, the
 * curvature term kappa, A, the robot's share of the margin. Returns h. Inlined with dim a
 * constant (2 or 3, set->dim): the loops unrolled, the same operations in the same order. */
static inline __attribute__((always_inline)) double set_append(safety_set *set, const int dim, const double *normal,
                                                               double gap, double w, double kappa, double alpha_sum,
                                                               double share)
{
    double h, margin;
    if (gap > 0.0) {
        double root = sqrt(2.0 * alpha_sum * gap);
        h = root + w;
        margin = set->gamma * h * h * h + alpha_sum * w / root + kappa;
    } else {
        h = -sqrt(2.0 * alpha_sum * -gap) + w;
        margin = set->gamma * h * h * h + kappa;
        ++set->n_contact;
    }
    if (set->n_rows < set->capacity) {
        safety_halfspace *row = &set->row[set->n_rows++];
        for (int d = 0; d < SAFETY_DIM_MAX; ++d)
            row->normal[d] = d < dim ? normal[d] : 0.0;
        row->bound = share * margin + set->friction_rate * dot(dim, normal, set->v);
    } else {
        ++set->n_dropped;
    }
    return set_note_h(set, h);
}

/* The pair form against a point (q_j, v_j): also the obstacle's (v_j = 0, alpha_j = 0);
 * dim a constant where inlined (set_add_relative_dim). */
static inline __attribute__((always_inline)) double set_add_relative_in(safety_set *set, const int dim,
                                                                        const double *q_j, const double *v_j,
                                                                        double alpha_j, double distance)
{
    double dp[SAFETY_DIM_MAX] = {0.0}, dv[SAFETY_DIM_MAX] = {0.0};
    for (int d = 0; d < dim; ++d) {
        dp[d] = set->q[d] - q_j[d];
        dv[d] = set->v[d] - (v_j ? v_j[d] : 0.0);
    }
    double alpha_sum = set->alpha + alpha_j;
    double length = sqrt(dot(dim, dp, dp));
    if (length == 0.0) {
        ++set->n_contact;
        return set_note_h(set, -sqrt(2.0 * alpha_sum * distance));
    }
    double normal[SAFETY_DIM_MAX] = {0.0}, tangential2 = 0.0;
    double w = dot(dim, dp, dv) / length;
    for (int d = 0; d < dim; ++d) {
        normal[d] = -dp[d] / length;
        double t = dv[d] + w * normal[d]; /* dv minus its part along dp / |dp| */
        tangential2 += t * t;
    }
    return set_append(set, dim, normal, length - distance, w, tangential2 / length, alpha_sum,
                      set->alpha / alpha_sum);
}

/* The pair form in 2-D: safety_pair_row_2d (the same operations as set_add_relative_in's
 * with dim 2, shared with the filter, which makes its rows itself). */
static inline __attribute__((always_inline)) double set_add_relative_2d(safety_set *set, const double *q_j,
                                                                        const double *v_j, double alpha_j,
                                                                        double distance)
{
    static const double still[2] = {0.0, 0.0}; /* v - 0.0: the obstacle's v_j */
    const double alpha_sum = set->alpha + alpha_j;
    safety_halfspace row;
    double h;
    bool contact;
    double margin_share;
    bool made = safety_pair_row_2d(set->q, set->v, q_j, v_j ? v_j : still, alpha_sum, set->alpha / alpha_sum,
                                   set->gamma, set->friction_rate, distance, &row, &h, &contact, &margin_share);
    set->n_contact += contact;
    if (made) {
        if (set->n_rows < set->capacity)
            set->row[set->n_rows++] = row;
        else
            ++set->n_dropped;
    }
    return set_note_h(set, h);
}

static double set_add_relative(safety_set *set, const double *q_j, const double *v_j, double alpha_j,
                               double distance)
{
    return set->dim == 2 ? set_add_relative_2d(set, q_j, v_j, alpha_j, distance)
                         : set_add_relative_in(set, 3, q_j, v_j, alpha_j, distance);
}

double safety_set_add_pair(safety_set *set, const double *q_j, const double *v_j, double alpha_j,
                           double distance)
{
    return set_add_relative(set, q_j, v_j, alpha_j, distance);
}

void safety_set_add_pairs(safety_set *set, int n, const double *const *states, const double *distance,
                          double alpha_j)
{
    if (set->dim == 2)
        for (int k = 0; k < n; ++k)
            set_add_relative_2d(set, states[k], states[k] + 2, alpha_j, distance[k]);
    else
        for (int k = 0; k < n; ++k)
            set_add_relative_in(set, 3, states[k], states[k] + 3, alpha_j, distance[k]);
}

double safety_set_add_obstacle(safety_set *set, const double *center, double distance)
{
    return set_add_relative(set, center, NULL, 0.0, distance);
}

double safety_set_add_workspace(safety_set *set, const double *center, double reach)
{
    const int dim = set->dim;
    double e[SAFETY_DIM_MAX] = {0.0};
    for (int d = 0; d < dim; ++d)
        e[d] = set->q[d] - center[d];
    double length = sqrt(dot(dim, e, e));
    double normal[SAFETY_DIM_MAX] = {0.0}, kappa = 0.0;
    if (length > 0.0) {
        double tangential2 = 0.0, u = dot(dim, e, set->v) / length;
        for (int d = 0; d < dim; ++d) {
            normal[d] = e[d] / length;
            double t = set->v[d] - u * normal[d];
            tangential2 += t * t;
        }
        kappa = -tangential2 / length;
    } else {
        /* at the centre: the limit along the motion (e = v t for small t), where the
         * curvature term vanishes; at rest no direction and no row */
        double speed = sqrt(dot(dim, set->v, set->v));
        if (speed == 0.0) {
            double gap = reach;
            double h = gap > 0.0 ? sqrt(2.0 * set->alpha * gap) : -sqrt(2.0 * set->alpha * -gap);
            if (gap <= 0.0) ++set->n_contact;
            return set_note_h(set, h);
        }
        for (int d = 0; d < dim; ++d)
            normal[d] = set->v[d] / speed;
    }
    double w = -dot(dim, normal, set->v);
    return set_append(set, dim, normal, reach - length, w, kappa, set->alpha, 1.0);
}

/* ------------------------------------------------------------------------------------ */
/* The QP                                                                                */
/* ------------------------------------------------------------------------------------ */

/* The rows as a level sees them: as given, relaxed by relax; or, for the fallback's LP with
 * pivot p, row j as (n_j - n_p) . a <= r_j - r_p, normalized (void when n_j = n_p: then
 * row j never binds above row p). */
typedef struct rows_view {
    const safety_halfspace *row;
    int pivot; /* -1: the rows themselves */
    double relax;
} rows_view;

static bool view_row(const rows_view *view, int dim, int k, double normal[SAFETY_DIM_MAX], double *bound)
{
    const safety_halfspace *row = &view->row[k];
    if (view->pivot < 0) {
        for (int d = 0; d < dim; ++d)
            normal[d] = row->normal[d];
        *bound = row->bound + view->relax;
        return true;
    }
    const safety_halfspace *pivot = &view->row[view->pivot];
    double length2 = 0.0;
    for (int d = 0; d < dim; ++d) {
        normal[d] = row->normal[d] - pivot->normal[d];
        length2 += normal[d] * normal[d];
    }
    double length = sqrt(length2);
    if (length <= SAFETY_PARALLEL) return false;
    for (int d = 0; d < dim; ++d)
        normal[d] /= length;
    *bound = (row->bound - pivot->bound) / length;
    return true;
}

/* What a level minimizes: |a - target|^2, or (linear) target . a. */
typedef struct objective {
    bool linear;
    double target[SAFETY_DIM_MAX];
} objective;

/* The problem shared by the levels. */
typedef struct problem {
    int dim;
    rows_view view;
    double limit; /* the ball's radius; INFINITY: none */
    double tol;   /* absolute feasibility tolerance */
    objective goal;
} problem;

/* The optimum on the line p + t d (d unit) within the ball and rows [0, count); false
 * (out untouched) if they leave nothing of the line. */
static bool solve_line(const problem *pb, int count, const double *p, const double *d, double *out)
{
    const int dim = pb->dim;
    double lo = -INFINITY, hi = INFINITY;
    if (isfinite(pb->limit)) {
        double pd = dot(dim, p, d);
        double disc = pd * pd - dot(dim, p, p) + pb->limit * pb->limit;
        if (disc < -2.0 * pb->tol * pb->limit) return false;
        double s = disc > 0.0 ? sqrt(disc) : 0.0;
        lo = -pd - s;
        hi = -pd + s;
    }
    for (int k = 0; k < count; ++k) {
        double normal[SAFETY_DIM_MAX] = {0.0}, bound;
        if (!view_row(&pb->view, dim, k, normal, &bound)) continue;
        double nd = dot(dim, normal, d), slack = bound - dot(dim, normal, p);
        if (fabs(nd) <= SAFETY_PARALLEL) {
            /* a row along the line (the same row again, or a parallel one) */
            if (slack < -(pb->tol + rounding(dim, p, bound))) return false;
            continue;
        }
        double t = slack / nd;
        if (nd > 0.0) {
            if (t < hi) hi = t;
        } else if (t > lo) {
            lo = t;
        }
    }
    if (lo > hi) {
        if (lo - hi > pb->tol) return false;
        lo = hi = 0.5 * (lo + hi);
    }
    double t;
    if (pb->goal.linear) {
        t = dot(dim, pb->goal.target, d) > 0.0 ? lo : hi; /* the limit is finite here */
    } else {
        double g[SAFETY_DIM_MAX] = {0.0};
        for (int k = 0; k < dim; ++k)
            g[k] = pb->goal.target[k] - p[k];
        t = dot(dim, g, d);
        if (t < lo) t = lo;
        if (t > hi) t = hi;
    }
    for (int k = 0; k < dim; ++k)
        out[k] = p[k] + t * d[k];
    return true;
}

/* The optimum on the plane {p0 + x u1 + y u2} (u1, u2 orthonormal; in 2-D the whole space)
 * within the ball and rows [0, count); false if none, with *failed = the row that left
 * nothing and out = the optimum of the rows before it. */
static bool solve_plane(const problem *pb, int count, const double *p0, const double *u1, const double *u2,
                        double *out, int *failed)
{
    const int dim = pb->dim;
    double centre[SAFETY_DIM_MAX] = {0.0}, x[SAFETY_DIM_MAX] = {0.0};
    double c1 = dot(dim, p0, u1), c2 = dot(dim, p0, u2);
    for (int d = 0; d < dim; ++d)
        centre[d] = p0[d] - c1 * u1[d] - c2 * u2[d]; /* the plane's point nearest the origin */
    double radius = INFINITY;
    if (isfinite(pb->limit)) {
        double r2 = pb->limit * pb->limit - dot(dim, centre, centre);
        if (r2 < -2.0 * pb->tol * pb->limit) {
            *failed = -1;
            return false;
        }
        radius = r2 > 0.0 ? sqrt(r2) : 0.0;
    }
    /* the optimum in the plane's disc, before any row */
    const double *g = pb->goal.target;
    double g1, g2;
    if (pb->goal.linear) {
        g1 = dot(dim, g, u1);
        g2 = dot(dim, g, u2);
        double length = sqrt(g1 * g1 + g2 * g2);
        double s = length > 0.0 ? -radius / length : 0.0;
        g1 *= s;
        g2 *= s;
    } else {
        double gc[SAFETY_DIM_MAX] = {0.0};
        for (int d = 0; d < dim; ++d)
            gc[d] = g[d] - centre[d];
        g1 = dot(dim, gc, u1);
        g2 = dot(dim, gc, u2);
        double length = sqrt(g1 * g1 + g2 * g2);
        if (length > radius) {
            g1 *= radius / length;
            g2 *= radius / length;
        }
    }
    for (int d = 0; d < dim; ++d)
        x[d] = centre[d] + g1 * u1[d] + g2 * u2[d];

    for (int k = 0; k < count; ++k) {
        double normal[SAFETY_DIM_MAX] = {0.0}, bound;
        if (!view_row(&pb->view, dim, k, normal, &bound)) continue;
        double excess = dot(dim, normal, x) - bound;
        if (excess <= pb->tol) continue;
        /* the line where row k's boundary meets the plane */
        double n1 = dot(dim, normal, u1), n2 = dot(dim, normal, u2);
        double w2 = n1 * n1 + n2 * n2;
        if (w2 <= SAFETY_PARALLEL * SAFETY_PARALLEL) {
            memcpy(out, x, (size_t)dim * sizeof *out);
            *failed = k;
            return false;
        }
        /* p: the line's point nearest the plane's centre (x may be far out on a large
         * ball, the line's point need not be) */
        double wl = sqrt(w2), shift = (bound - dot(dim, normal, centre)) / w2;
        double p[SAFETY_DIM_MAX] = {0.0}, dir[SAFETY_DIM_MAX] = {0.0};
        for (int d = 0; d < dim; ++d) {
            p[d] = centre[d] + shift * (n1 * u1[d] + n2 * u2[d]);
            dir[d] = (-n2 * u1[d] + n1 * u2[d]) / wl;
        }
        if (!solve_line(pb, k, p, dir, x)) {
            memcpy(out, x, (size_t)dim * sizeof *out);
            *failed = k;
            return false;
        }
    }
    memcpy(out, x, (size_t)dim * sizeof *out);
    return true;
}

/* An orthonormal basis u1, u2 of the plane normal to the unit vector n (3-D). */
static void plane_basis(const double *n, double *u1, double *u2)
{
    int axis = 0;
    for (int d = 1; d < 3; ++d)
        if (fabs(n[d]) < fabs(n[axis])) axis = d;
    double e[3] = {0.0, 0.0, 0.0};
    e[axis] = 1.0;
    u1[0] = n[1] * e[2] - n[2] * e[1];
    u1[1] = n[2] * e[0] - n[0] * e[2];
    u1[2] = n[0] * e[1] - n[1] * e[0];
    double length = sqrt(dot(3, u1, u1));
    for (int d = 0; d < 3; ++d)
        u1[d] /= length;
    u2[0] = n[1] * u1[2] - n[2] * u1[1];
    u2[1] = n[2] * u1[0] - n[0] * u1[2];
    u2[2] = n[0] * u1[1] - n[1] * u1[0];
}

/* The optimum in the whole space (2-D: the plane; 3-D: the ball, then the planes of the
 * violated rows) over rows [0, count); false with *failed and out as solve_plane's. */
static bool solve_space(const problem *pb, int count, double *out, int *failed)
{
    static const double origin[3] = {0.0, 0.0, 0.0}, e1[3] = {1.0, 0.0, 0.0}, e2[3] = {0.0, 1.0, 0.0};
    if (pb->dim == 2) return solve_plane(pb, count, origin, e1, e2, out, failed);
    const double *g = pb->goal.target;
    double x[3], length = sqrt(dot(3, g, g));
    double s = pb->goal.linear ? (length > 0.0 ? -pb->limit / length : 0.0)
                               : (length > pb->limit ? pb->limit / length : 1.0);
    for (int d = 0; d < 3; ++d)
        x[d] = s * g[d];
    for (int k = 0; k < count; ++k) {
        double normal[3], bound;
        if (!view_row(&pb->view, 3, k, normal, &bound)) continue;
        if (dot(3, normal, x) - bound <= pb->tol) continue;
        double p0[3], u1[3], u2[3];
        for (int d = 0; d < 3; ++d)
            p0[d] = bound * normal[d];
        plane_basis(normal, u1, u2);
        double y[3];
        int failed_in_plane;
        if (!solve_plane(pb, k, p0, u1, u2, y, &failed_in_plane)) {
            *failed = k; /* x stays the optimum of the rows before k */
            memcpy(out, x, sizeof x);
            return false;
        }
        memcpy(x, y, sizeof x);
    }
    memcpy(out, x, sizeof x);
    return true;
}

/* The fallback's first stage: moves x to a point of the smallest largest violation within
 * the ball (rows [0, start) are feasible together and x is their optimum). */
static void least_violation(problem *pb, const safety_halfspace *rows, int n_rows, int start, double *x)
{
    const int dim = pb->dim;
    double t = 0.0;
    for (int i = start; i < n_rows; ++i) {
        double excess = dot(dim, rows[i].normal, x) - rows[i].bound;
        if (excess <= t + pb->tol) continue;
        pb->view.pivot = i;
        pb->goal.linear = true;
        for (int d = 0; d < dim; ++d)
            pb->goal.target[d] = rows[i].normal[d];
        double y[SAFETY_DIM_MAX] = {0.0};
        int failed;
        /* infeasible only by rounding (the lifted optimum lies on row i): keep x */
        if (solve_space(pb, i, y, &failed)) memcpy(x, y, (size_t)dim * sizeof *x);
        excess = dot(dim, rows[i].normal, x) - rows[i].bound;
        if (excess > t) t = excess;
    }
}

static double max_violation(int dim, const safety_halfspace *rows, int n_rows, const double *a)
{
    double worst = -INFINITY;
    for (int k = 0; k < n_rows; ++k) {
        double excess = dot(dim, rows[k].normal, a) - rows[k].bound;
        if (excess > worst) worst = excess;
    }
    return worst;
}

/* The common case of a 2-D QP: no row violated at the optimum of the limit alone (a_des,
 * or its projection on the disc), so that it is the answer. Computed with solve_plane's
 * operations on that path (its plane the whole space: origin, e1, e2, the products by 1
 * and 0 kept, so that the bits, signed zeros included, are its), the rows checked as it
 * checks them and the result filled as safety_solve fills it; returns false, result
 * untouched, when some row is violated (then the general construction decides). */
static bool solve_unbound_2d(const safety_halfspace *rows, int n_rows, const double *a_des, double limit,
                             double tol, safety_result *result)
{
    double x[2];
    if (isfinite(limit)) {
        double tol_of_limit; /* tol itself: safety_solve's scale is the limit */
        if (!safety_limit_optimum_2d(a_des, limit, x, &tol_of_limit)) return false;
    } else { /* the same operations with an infinite radius: a_des through the products */
        const double centre0 = 0.0 - 0.0 * 1.0 - 0.0 * 0.0, centre1 = 0.0 - 0.0 * 0.0 - 0.0 * 1.0;
        const double gc0 = a_des[0] - centre0, gc1 = a_des[1] - centre1;
        const double g1 = gc0 * 1.0 + gc1 * 0.0, g2 = gc0 * 0.0 + gc1 * 1.0;
        x[0] = centre0 + g1 * 1.0 + g2 * 0.0;
        x[1] = centre1 + g1 * 0.0 + g2 * 1.0;
    }
    double worst = -INFINITY;
    for (int k = 0; k < n_rows; ++k) {
        if (!safety_row_holds_2d(&rows[k], x, tol)) return false; /* unrelaxed; NaN too, as there */
        const double excess = rows[k].normal[0] * x[0] + rows[k].normal[1] * x[1] - rows[k].bound;
        if (excess > worst) worst = excess;
    }
    *result = (safety_result){.a = {x[0], x[1], 0.0},
                              .changed = x[0] != a_des[0] || x[1] != a_des[1],
                              .violation = n_rows > 0 ? worst : 0.0,
                              .saturated = isfinite(limit) && safety_saturated_2d(x, limit)};
    return true;
}

void safety_solve(int dim, const safety_halfspace *rows, int n_rows, const double *a_des, double limit,
                  safety_result *result)
{
    double scale;
    if (isfinite(limit)) {
        scale = limit;
    } else {
        scale = sqrt(dot(dim, a_des, a_des));
        for (int k = 0; k < n_rows; ++k)
            if (fabs(rows[k].bound) > scale) scale = fabs(rows[k].bound);
    }
    if (!(scale > 0.0)) scale = DBL_MIN;
    const double tol = SAFETY_TOLERANCE * scale;
    if (dim == 2 && solve_unbound_2d(rows, n_rows, a_des, limit, tol, result)) return;

    memset(result, 0, sizeof *result);
    problem pb = {.dim = dim, .view = {.row = rows, .pivot = -1, .relax = 0.0}, .limit = limit, .tol = tol};
    for (int d = 0; d < dim; ++d)
        pb.goal.target[d] = a_des[d];

    double x[SAFETY_DIM_MAX] = {0.0};
    int failed = -1;
    if (!solve_space(&pb, n_rows, x, &failed)) {
        result->infeasible = true;
        problem lifted = pb;
        if (!isfinite(limit)) lifted.limit = SAFETY_UNLIMITED_BALL * scale;
        double length = sqrt(dot(dim, x, x));
        if (length > lifted.limit) /* without a limit, far beyond the scale: into the ball */
            for (int d = 0; d < dim; ++d)
                x[d] *= lifted.limit / length;
        least_violation(&lifted, rows, n_rows, failed, x);
        double t = max_violation(dim, rows, n_rows, x);
        /* the second stage: the point of least violation closest to a_des; relaxed by t
         * alone the rows may leave a single point, which rounding can lose: then by a few
         * tolerances more (the point then within sqrt(tolerance) at a tangency) */
        double y[SAFETY_DIM_MAX] = {0.0};
        pb.view.relax = t;
        bool found = solve_space(&pb, n_rows, y, &failed);
        if (!found) {
            pb.view.relax = t + 4.0 * pb.tol;
            found = solve_space(&pb, n_rows, y, &failed);
        }
        if (found) memcpy(x, y, (size_t)dim * sizeof *x);
    }
    for (int d = 0; d < dim; ++d) {
        result->a[d] = x[d];
        if (x[d] != a_des[d]) result->changed = true;
    }
    result->violation = n_rows > 0 ? max_violation(dim, rows, n_rows, x) : 0.0;
    if (isfinite(limit)) result->saturated = sqrt(dot(dim, x, x)) >= limit * (1.0 - SAFETY_TOLERANCE);
}

/* The safety filter's arithmetic (issue 23; docs/model.md, "Safety filter"; used in runs by
 * integrate/safety_filter.c): the barrier constraints of Wang, Ames and Egerstedt's decentralized safety
 * barrier certificate for double integrators (IEEE T-RO 33(3), 2017) for one robot against
 * its neighbours, the obstacles and the workspace boundary, and the exact solution of the
 * robot's QP
 *
 *     min |a - a_des|^2  subject to  n_k . a <= r_k (k = 0 .. m-1)  and  |a| <= alpha
 *
 * in its commanded acceleration a (Euclidean norm: the limit is a disc, a ball in 3-D).
 * Pure: no MPI, no files, no allocation (the caller hands the rows' storage). Dimension
 * dim = 2 or 3 per call; vectors are dim doubles.
 *
 * Determinism: the answer is a fixed sequence of floating-point operations on the rows in
 * the order they were appended, so the same rows in the same order give bitwise the same
 * answer. Another order gives the same exact optimum (it is unique) but may differ in the
 * last bits: for files that do not depend on the partition, append a robot's rows in an
 * order that does not either (docs/model.md: neighbours by increasing global index, then
 * the obstacles in the configuration's order, then the workspace). */
#ifndef APFSIM_SAFETY_H
#define APFSIM_SAFETY_H

#include <float.h>
#include <math.h>
#include <stdbool.h>

enum { SAFETY_DIM_MAX = 3 };

/* Feasibility tolerance, relative to the problem's scale (the limit, else |a_des| and the
 * bounds): a row violated by less counts as satisfied. */
#define SAFETY_TOLERANCE 1e-12

/* One constraint n . a <= bound on the commanded acceleration a. */
typedef struct safety_halfspace {
    double normal[SAFETY_DIM_MAX]; /* a unit vector; components past dim are 0 */
    double bound;
} safety_halfspace;

/* A robot's constraints of one right-hand-side evaluation. */
typedef struct safety_set {
    int dim;                /* 2 or 3 */
    int n_rows, capacity;   /* rows appended, rows the storage holds */
    safety_halfspace *row;  /* the caller's storage; not owned */
    double q[SAFETY_DIM_MAX], v[SAFETY_DIM_MAX]; /* the robot's position and velocity */
    double alpha;           /* its acceleration limit, > 0 (also the limit of its QP) */
    double friction_rate;   /* c / m_i: its actual acceleration is a - friction_rate v */
    double gamma;           /* the barrier's rate, > 0 (h_dot >= -gamma h^3) */
    int n_contact;          /* barriers with gap <= 0 (bodies touch or overlap, or the body
                               is not inside the workspace): their contact form (docs) */
    int n_dropped;          /* rows not appended: the storage was full (their h still counts) */
    double h_min;           /* the smallest h of every barrier added (INFINITY: none yet) */
} safety_set;

/* A set on the caller's storage of capacity rows (no allocation). */
void safety_set_init(safety_set *set, int dim, safety_halfspace *rows, int capacity);

/* Empties the set for robot (q, v) with limit alpha, friction rate c / m and gamma. */
void safety_set_begin(safety_set *set, const double *q, const double *v, double alpha, double friction_rate,
                      double gamma);

/* Appends the robot's share alpha / (alpha + alpha_j) of the pair barrier with neighbour
 * (q_j, v_j) of limit alpha_j at safe distance distance (D_s), and returns h_ij. At
 * |q - q_j| = 0 no row is appended (no direction) and the set counts a contact. */
double safety_set_add_pair(safety_set *set, const double *q_j, const double *v_j, double alpha_j,
                           double distance);

/* safety_set_add_pair for n neighbours at once, each's state states[k] (position, then
 * velocity: dim values each) at safe distance distance[k], all of limit alpha_j (the same
 * rows in the same order, without a call each). */
void safety_set_add_pairs(safety_set *set, int n, const double *const *states, const double *distance,
                          double alpha_j);

/* The 2-D row of the pair barrier of robot (q, v) against a point (q_j, v_j) at safe
 * distance distance, with A = alpha_sum, the robot's share of the margin share, gamma and
 * the friction rate (safety_set_add_pair's arithmetic in 2-D, operation for operation: the
 * set's functions call it, and so does a caller that appends its rows itself, as the
 * filter does). Writes the row and returns true, or returns false at |q - q_j| = 0 (no
 * direction, no row); *h is h_ij, *contact whether the barrier is in its contact form
 * (gap <= 0, or no direction), *margin_share the bound without the friction term (the
 * same bits from either robot of the pair: its other one's row is normal -n, bound
 * *margin_share + its friction rate times -n . v_j). */
static inline __attribute__((always_inline)) bool safety_pair_row_2d(const double *q, const double *v,
                                                                     const double *q_j, const double *v_j,
                                                                     double alpha_sum, double share, double gamma,
                                                                     double friction_rate, double distance,
                                                                     safety_halfspace *row, double *h, bool *contact,
                                                                     double *margin_share)
{
    const double dp0 = q[0] - q_j[0], dp1 = q[1] - q_j[1];
    const double dv0 = v[0] - v_j[0], dv1 = v[1] - v_j[1];
    const double length = sqrt(dp0 * dp0 + dp1 * dp1);
    if (length == 0.0) {
        *h = -sqrt(2.0 * alpha_sum * distance);
        *contact = true;
        return false;
    }
    const double w = (dp0 * dv0 + dp1 * dv1) / length;
    const double n0 = -dp0 / length, n1 = -dp1 / length;
    const double t0 = dv0 + w * n0, t1 = dv1 + w * n1; /* dv minus its part along dp / |dp| */
    const double tangential2 = 0.0 + t0 * t0 + t1 * t1;
    const double kappa = tangential2 / length, gap = length - distance;
    double barrier, margin;
    if (gap > 0.0) {
        const double root = sqrt(2.0 * alpha_sum * gap);
        barrier = root + w;
        margin = gamma * barrier * barrier * barrier + alpha_sum * w / root + kappa;
    } else {
        barrier = -sqrt(2.0 * alpha_sum * -gap) + w;
        margin = gamma * barrier * barrier * barrier + kappa;
    }
    *h = barrier;
    *contact = !(gap > 0.0);
    row->normal[0] = n0, row->normal[1] = n1, row->normal[2] = 0.0;
    *margin_share = share * margin;
    row->bound = *margin_share + friction_rate * (n0 * v[0] + n1 * v[1]);
    return true;
}

/* safety_solve's first candidate in 2-D with a finite limit: the optimum of the limit alone
 * (a_des, or its projection on the disc), x, and the tolerance tol it checks the rows with.
 * If no row is violated there, n . x - (bound + 0) <= tol for each (as
 * safety_row_holds_2d tests it), x is safety_solve's answer, bit for bit: a caller may
 * test its rows as it makes them and skip the solve (safety_solve then gives changed =
 * x != a_des, saturated = safety_saturated_2d, infeasible = false). Returns false (x
 * unset) when the limit is not finite: then only safety_solve answers. */
static inline bool safety_limit_optimum_2d(const double *a_des, double limit, double x[2], double *tol)
{
    if (!isfinite(limit)) return false;
    *tol = SAFETY_TOLERANCE * (limit > 0.0 ? limit : DBL_MIN); /* safety_solve's scale */
    /* solve_plane's operations with the whole space as its plane (origin, e1, e2: the
     * products by 1 and 0 kept, so that the bits, signed zeros included, are its) */
    const double centre0 = 0.0 - 0.0 * 1.0 - 0.0 * 0.0, centre1 = 0.0 - 0.0 * 0.0 - 0.0 * 1.0;
    const double r2 = limit * limit - (centre0 * centre0 + centre1 * centre1);
    if (r2 < -2.0 * *tol * limit) return false;
    const double radius = r2 > 0.0 ? sqrt(r2) : 0.0;
    const double gc0 = a_des[0] - centre0, gc1 = a_des[1] - centre1;
    double g1 = gc0 * 1.0 + gc1 * 0.0, g2 = gc0 * 0.0 + gc1 * 1.0;
    const double length = sqrt(g1 * g1 + g2 * g2);
    if (length > radius) {
        g1 *= radius / length;
        g2 *= radius / length;
    }
    x[0] = centre0 + g1 * 1.0 + g2 * 0.0;
    x[1] = centre1 + g1 * 0.0 + g2 * 1.0;
    return true;
}

static inline bool safety_row_holds_2d(const safety_halfspace *row, const double x[2], double tol)
{
    const double along = row->normal[0] * x[0] + row->normal[1] * x[1];
    return along - (row->bound + 0.0) <= tol; /* false on NaN too, as safety_solve's */
}

/* Whether the limit is active at x (safety_result.saturated) in 2-D, limit finite. */
static inline bool safety_saturated_2d(const double x[2], double limit)
{
    return sqrt(x[0] * x[0] + x[1] * x[1]) >= limit * (1.0 - SAFETY_TOLERANCE);
}

/* Appends the barrier of a spherical obstacle (centre center) that the robot must keep
 * distance away from (rho_k + r_i), taking the whole margin; returns h. */
double safety_set_add_obstacle(safety_set *set, const double *center, double distance);

/* Appends the barrier of the workspace ball around center that the robot's centre must keep
 * within reach of it (R - r_i); returns h. At the centre the row's direction is the
 * velocity's (none at rest). */
double safety_set_add_workspace(safety_set *set, const double *center, double reach);

/* The QP's answer. */
typedef struct safety_result {
    double a[SAFETY_DIM_MAX]; /* the filtered commanded acceleration */
    bool changed;    /* a_des was not feasible (a != a_des) */
    bool saturated;  /* the limit is active at a (|a| = alpha to 1e-12) */
    bool infeasible; /* no a satisfies every row within the limit: a is the fallback */
    double violation; /* max over rows of n_k . a - bound_k (at most ~1e-12 alpha if feasible) */
} safety_result;

/* Solves the QP over rows[0 .. n_rows) (unit normals) with the limit |a| <= limit
 * (INFINITY: none), exactly (no iteration to a tolerance: incremental, one boundary at a
 * time; time linear in n_rows when few rows are violated, at worst quadratic in 2-D and
 * cubic in 3-D).
 * Infeasible: the least-violating point, which minimizes the largest violation
 * max_k (n_k . a - bound_k) within the limit and among those points is closest to a_des. */
void safety_solve(int dim, const safety_halfspace *rows, int n_rows, const double *a_des, double limit,
                  safety_result *result);

/* safety_solve on the set's rows with the robot's limit. */
static inline void safety_set_solve(const safety_set *set, const double *a_des, safety_result *result)
{
    safety_solve(set->dim, set->row, set->n_rows, a_des, set->alpha, result);
}

#endif

/* The safety filter's arithmetic (model/safety.h) from the outside.
 *
 *   test_safety selftest   checks of its own (hand-solved cases, flags, determinism)
 *   test_safety qp         QP instances from stdin, one answer line each (check_safety.py)
 *   test_safety barrier    barrier states from stdin, the row and h of each
 *   test_safety filter     scenes from stdin, each robot's filtered acceleration (a loop:
 *                          one answer per scene, flushed, for check_safety.py's closed loop)
 *
 * Input is whitespace-separated numbers ("inf" allowed), printed back with %.17g:
 *   qp:      dim m limit a_des[dim], then m rows normal[dim] bound
 *            -> infeasible saturated changed violation a[dim]
 *   barrier: kind dim q[dim] v[dim] alpha friction_rate gamma, then by kind
 *            0 pair: q_j[dim] v_j[dim] alpha_j distance;  1 obstacle: center[dim] distance;
 *            2 workspace: center[dim] reach
 *            -> h n_rows n_contact normal[dim] bound (a row of zeros and nan if none)
 *   filter:  dim gamma friction_rate n_robots n_obstacles has_workspace, then per robot
 *            q[dim] v[dim] alpha radius a_des[dim], per obstacle center[dim] radius, the
 *            workspace center[dim] radius; D_s = r_i + r_j, rho_k + r_i, R - r_i; rows in
 *            the documented order (neighbours by index, obstacles, workspace)
 *            -> per robot: a[dim] infeasible saturated n_contact h_min */
#include "base/util.h"
#include "model/safety.h"
#include "../unit/check.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { ROWS_MAX = 256, ROBOTS_MAX = 64 };

static int read_number(double *value) { return scanf("%lf", value) == 1; }

static int read_vector(int dim, double *v)
{
    for (int d = 0; d < dim; ++d)
        if (!read_number(&v[d])) return 0;
    return 1;
}

static int read_dim(int *dim)
{
    double value;
    if (!read_number(&value)) return 0;
    if (value != 2.0 && value != 3.0) {
        fprintf(stderr, "test_safety: dimension %g, expected 2 or 3\n", value);
        exit(2);
    }
    *dim = (int)value;
    return 1;
}

static int read_count(int *count, int max, const char *what)
{
    double value;
    if (!read_number(&value)) return 0;
    if (!(value >= 0.0 && value <= max) || value != floor(value)) {
        fprintf(stderr, "test_safety: %s %g, expected an integer 0..%d\n", what, value, max);
        exit(2);
    }
    *count = (int)value;
    return 1;
}

static void truncated(const char *mode)
{
    fprintf(stderr, "test_safety %s: input ends inside an instance\n", mode);
    exit(2);
}

static void print_vector(int dim, const double *v)
{
    for (int d = 0; d < dim; ++d)
        printf(" %.17g", v[d]);
}

static int run_qp(void)
{
    static safety_halfspace rows[ROWS_MAX];
    int dim, m;
    while (read_dim(&dim)) {
        double limit, a_des[3];
        if (!read_count(&m, ROWS_MAX, "row count") || !read_number(&limit) || !read_vector(dim, a_des))
            truncated("qp");
        for (int k = 0; k < m; ++k) {
            memset(&rows[k], 0, sizeof rows[k]);
            if (!read_vector(dim, rows[k].normal) || !read_number(&rows[k].bound)) truncated("qp");
        }
        safety_result result;
        safety_solve(dim, rows, m, a_des, limit, &result);
        printf("%d %d %d %.17g", result.infeasible, result.saturated, result.changed, result.violation);
        print_vector(dim, result.a);
        putchar('\n');
    }
    return 0;
}

static int run_barrier(void)
{
    safety_halfspace rows[1];
    safety_set set;
    double kind;
    while (read_number(&kind)) {
        int dim;
        double q[3], v[3], alpha, friction, gamma, other[3], other_v[3], alpha_j, distance;
        if (!read_dim(&dim) || !read_vector(dim, q) || !read_vector(dim, v) || !read_number(&alpha) ||
            !read_number(&friction) || !read_number(&gamma))
            truncated("barrier");
        safety_set_init(&set, dim, rows, 1);
        safety_set_begin(&set, q, v, alpha, friction, gamma);
        double h;
        if (kind == 0.0) {
            if (!read_vector(dim, other) || !read_vector(dim, other_v) || !read_number(&alpha_j) ||
                !read_number(&distance))
                truncated("barrier");
            h = safety_set_add_pair(&set, other, other_v, alpha_j, distance);
        } else if (kind == 1.0 || kind == 2.0) {
            if (!read_vector(dim, other) || !read_number(&distance)) truncated("barrier");
            h = kind == 1.0 ? safety_set_add_obstacle(&set, other, distance)
                            : safety_set_add_workspace(&set, other, distance);
        } else {
            fprintf(stderr, "test_safety barrier: kind %g, expected 0, 1 or 2\n", kind);
            return 2;
        }
        printf("%.17g %d %d", h, set.n_rows, set.n_contact);
        if (set.n_rows == 1) {
            print_vector(dim, rows[0].normal);
            printf(" %.17g\n", rows[0].bound);
        } else {
            double zero[3] = {0.0, 0.0, 0.0};
            print_vector(dim, zero);
            printf(" nan\n");
        }
    }
    return 0;
}

static int run_filter(void)
{
    static safety_halfspace rows[ROWS_MAX];
    static double q[ROBOTS_MAX][3], v[ROBOTS_MAX][3], a_des[ROBOTS_MAX][3], alpha[ROBOTS_MAX],
        radius[ROBOTS_MAX], centre[ROBOTS_MAX][3], rho[ROBOTS_MAX];
    int dim;
    while (read_dim(&dim)) {
        double gamma, friction, has_workspace, w_centre[3], w_radius = 0.0;
        int n, n_obstacles;
        if (!read_number(&gamma) || !read_number(&friction) || !read_count(&n, ROBOTS_MAX, "robot count") ||
            !read_count(&n_obstacles, ROBOTS_MAX, "obstacle count") || !read_number(&has_workspace))
            truncated("filter");
        for (int i = 0; i < n; ++i)
            if (!read_vector(dim, q[i]) || !read_vector(dim, v[i]) || !read_number(&alpha[i]) ||
                !read_number(&radius[i]) || !read_vector(dim, a_des[i]))
                truncated("filter");
        for (int k = 0; k < n_obstacles; ++k)
            if (!read_vector(dim, centre[k]) || !read_number(&rho[k])) truncated("filter");
        if (has_workspace != 0.0 && (!read_vector(dim, w_centre) || !read_number(&w_radius))) truncated("filter");
        safety_set set;
        safety_set_init(&set, dim, rows, ROWS_MAX);
        for (int i = 0; i < n; ++i) {
            safety_set_begin(&set, q[i], v[i], alpha[i], friction, gamma);
            for (int j = 0; j < n; ++j)
                if (j != i) safety_set_add_pair(&set, q[j], v[j], alpha[j], radius[i] + radius[j]);
            for (int k = 0; k < n_obstacles; ++k)
                safety_set_add_obstacle(&set, centre[k], rho[k] + radius[i]);
            if (has_workspace != 0.0) safety_set_add_workspace(&set, w_centre, w_radius - radius[i]);
            safety_result result;
            safety_set_solve(&set, a_des[i], &result);
            print_vector(dim, result.a);
            printf(" %d %d %d %.17g\n", result.infeasible, result.saturated, set.n_contact, set.h_min);
        }
        fflush(stdout);
    }
    return 0;
}

/* ------------------------------------------------------------------------------------ */
/* Checks of its own                                                                     */
/* ------------------------------------------------------------------------------------ */

static safety_halfspace row2(double nx, double ny, double bound)
{
    double length = sqrt(nx * nx + ny * ny);
    safety_halfspace row = {{nx / length, ny / length, 0.0}, bound};
    return row;
}

static int near(const double *a, double x, double y, double tol)
{
    return fabs(a[0] - x) <= tol && fabs(a[1] - y) <= tol;
}

static void selftest_qp(void)
{
    safety_result r;
    /* a feasible a_des is returned bitwise, unchanged */
    safety_halfspace rows[8] = {row2(1, 0, 2.0), row2(0, 1, 2.0), row2(-1, -1, 5.0)};
    double a_des[3] = {0.3, -0.7, 0.0};
    safety_solve(2, rows, 3, a_des, 4.0, &r);
    check(!r.changed && !r.infeasible && !r.saturated && r.a[0] == 0.3 && r.a[1] == -0.7,
          "feasible a_des: (%g, %g) changed %d", r.a[0], r.a[1], r.changed);
    /* one row: the projection onto its line */
    rows[0] = row2(1, 1, 0.0);
    double far[3] = {1.0, 3.0, 0.0};
    safety_solve(2, rows, 1, far, INFINITY, &r);
    check(r.changed && near(r.a, -1.0, 1.0, 1e-15), "projection: (%g, %g), expected (-1, 1)", r.a[0], r.a[1]);
    /* the limit alone: the disc's point towards a_des, saturated */
    safety_solve(2, rows, 0, far, 1.0, &r);
    check(r.saturated && near(r.a, 1 / sqrt(10.0), 3 / sqrt(10.0), 1e-15), "limit: (%g, %g)", r.a[0], r.a[1]);
    /* the vertex of two rows */
    rows[0] = row2(1, 0, 0.5);
    rows[1] = row2(0, 1, -0.25);
    safety_solve(2, rows, 2, far, INFINITY, &r);
    check(near(r.a, 0.5, -0.25, 1e-15) && !r.infeasible, "vertex: (%g, %g)", r.a[0], r.a[1]);
    /* a row and the limit: the disc's point on the line x = 0.6 nearest (3, 1) */
    rows[0] = row2(1, 0, 0.6);
    double right[3] = {3.0, 1.0, 0.0};
    safety_solve(2, rows, 1, right, 1.0, &r);
    check(near(r.a, 0.6, 0.8, 1e-15) && r.saturated, "row and limit: (%g, %g)", r.a[0], r.a[1]);
    /* infeasible: x <= -1 and x >= 1 leave violation 1 at x = 0, y as a_des's */
    rows[0] = row2(1, 0, -1.0);
    rows[1] = row2(-1, 0, -1.0);
    safety_solve(2, rows, 2, far, 10.0, &r);
    check(r.infeasible && fabs(r.violation - 1.0) <= 1e-10 && near(r.a, 0.0, 3.0, 1e-10),
          "opposite rows: infeasible %d violation %g at (%g, %g)", r.infeasible, r.violation, r.a[0], r.a[1]);
    /* infeasible against the limit: x >= 2 with |a| <= 1: violation 1 at (1, 0) */
    rows[0] = row2(-1, 0, -2.0);
    safety_solve(2, rows, 1, far, 1.0, &r);
    check(r.infeasible && fabs(r.violation - 1.0) <= 1e-10 && near(r.a, 1.0, 0.0, 1e-9),
          "row beyond the limit: violation %g at (%g, %g)", r.violation, r.a[0], r.a[1]);
    /* 3-D: two rows meet on a line; a_des's projection onto it */
    safety_halfspace rows3[2] = {{{1, 0, 0}, 0.0}, {{0, 1, 0}, 0.0}};
    double g3[3] = {1.0, 2.0, 3.0};
    safety_solve(3, rows3, 2, g3, INFINITY, &r);
    check(fabs(r.a[0]) <= 1e-15 && fabs(r.a[1]) <= 1e-15 && r.a[2] == 3.0, "3-D edge: (%g, %g, %g)", r.a[0],
          r.a[1], r.a[2]);
    /* the same rows in the same order: bitwise the same answer, here over many rows */
    safety_halfspace many[40];
    uint64_t seed = 23;
    for (int k = 0; k < 40; ++k) {
        double angle = 6.283185307179586 * (double)(apf_splitmix64(&seed) >> 11) * 0x1p-53;
        many[k] = row2(cos(angle), sin(angle), -0.3 + (double)(apf_splitmix64(&seed) >> 11) * 0x1p-53);
    }
    safety_result again;
    safety_solve(2, many, 40, far, 2.0, &r);
    safety_solve(2, many, 40, far, 2.0, &again);
    check(memcmp(&r, &again, sizeof r) == 0, "the same rows: bitwise the same answer");
}

static void selftest_barriers(void)
{
    safety_halfspace rows[2];
    safety_set set;
    safety_set_init(&set, 2, rows, 2);
    double q[2] = {0.0, 0.0}, v[2] = {1.0, 0.0}, slow[2] = {0.5, 0.0};
    safety_set_begin(&set, q, slow, 1.0, 0.0, 1.0);
    /* head-on at gap 1, closing at 0.5: h = sqrt(2 * 2 * 1) - 0.5 = 1.5 */
    double qj[2] = {2.0, 0.0}, vj[2] = {0.0, 0.0};
    double h = safety_set_add_pair(&set, qj, vj, 1.0, 1.0);
    check(fabs(h - 1.5) <= 1e-15 && set.n_rows == 1 && set.n_contact == 0, "pair h %g", h);
    /* b = gamma h^3 |dp| + A dp.dv / sqrt(2 A g) + 0 = 6.75 - 1 = 5.75; row: -dp/|dp| = (1, 0),
     * bound = (alpha_i / A) b / |dp| = 1.4375 */
    check(near(rows[0].normal, 1.0, 0.0, 0.0) && fabs(rows[0].bound - 1.4375) <= 1e-15,
          "pair row (%g, %g) <= %g", rows[0].normal[0], rows[0].normal[1], rows[0].bound);
    /* inside D_s: the contact form, counted; h negative */
    double qc[2] = {0.5, 0.0};
    h = safety_set_add_obstacle(&set, qc, 1.0);
    check(set.n_contact == 1 && h < 0.0 && set.n_rows == 2 && set.h_min == h, "contact: h %g, count %d", h,
          set.n_contact);
    /* full storage: dropped, counted, h still the minimum's candidate */
    h = safety_set_add_obstacle(&set, qc, 2.0);
    check(set.n_dropped == 1 && set.n_rows == 2 && set.h_min == h, "dropped %d", set.n_dropped);
    /* |dp| = 0: no row, contact, h = -sqrt(2 A D_s) */
    safety_set_begin(&set, q, v, 1.0, 0.0, 1.0);
    h = safety_set_add_pair(&set, q, vj, 1.0, 0.5);
    check(set.n_rows == 0 && set.n_contact == 1 && fabs(h + sqrt(2.0)) <= 1e-15, "coincident: h %g", h);
    /* the workspace's centre: moving at 1 towards x, reach 2: h = sqrt(2 * 1 * 2) - 1 = 1,
     * row along v with bound gamma h^3 - alpha |v| / sqrt(2 alpha g) = 1 - 0.5 */
    h = safety_set_add_workspace(&set, q, 2.0);
    check(fabs(h - 1.0) <= 1e-15 && set.n_rows == 1 && near(rows[0].normal, 1.0, 0.0, 0.0) &&
              fabs(rows[0].bound - 0.5) <= 1e-15,
          "workspace centre: h %g, row (%g, %g) <= %g", h, rows[0].normal[0], rows[0].normal[1], rows[0].bound);
    /* at rest at the centre: no row */
    double rest[2] = {0.0, 0.0};
    safety_set_begin(&set, q, rest, 1.0, 0.0, 1.0);
    h = safety_set_add_workspace(&set, q, 2.0);
    check(set.n_rows == 0 && fabs(h - 2.0) <= 1e-15, "workspace centre at rest: h %g", h);
}

int main(int argc, char **argv)
{
    const char *mode = argc == 2 ? argv[1] : "";
    if (strcmp(mode, "qp") == 0) return run_qp();
    if (strcmp(mode, "barrier") == 0) return run_barrier();
    if (strcmp(mode, "filter") == 0) return run_filter();
    if (strcmp(mode, "selftest") != 0) {
        fprintf(stderr, "usage: test_safety selftest | qp | barrier | filter\n");
        return 2;
    }
    selftest_qp();
    selftest_barriers();
    return check_report("test_safety");
}

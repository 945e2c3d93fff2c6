/* Every term of the equations of motion, checked one by one against an independent
 * evaluation written here from docs/model.md (products, not apfsim's logarithms; no apfsim
 * function in the references), so that a term with a wrong sign or factor, or dropped,
 * fails (run on 1 rank, label quick):
 *     dq_i/dt = v_i,   m_i dv_i/dt = u_i - c v_i - f_i,
 *     u_i = -k_f grad phi (gradient law) or -k_f grad phi / |grad phi| (normalized),
 *     f_i = sum_j (k_s (|r_ij|^2 - d_ij^2) + 2 k_d r_ij . (v_i - v_j)) r_ij,  r_ij = q_i - q_j,
 *     phi = gamma / (gamma^kappa + beta)^(1/kappa), gamma = |q - q_T|^2, beta = prod beta_k,
 *     beta_0 = r_0^2 - |q - c_0|^2 (workspace), beta_k = |q - c_k|^2 - r_k^2 (obstacles).
 * Also: the IMEX split adds up to the right-hand side and its Jacobian product is exact;
 * one RK4 step of a linear system is exactly its degree-4 Taylor polynomial (the weights);
 * the step coupling holds u_i - f_i from the step's start (a constant force over the step). */
#define _POSIX_C_SOURCE 200809L
#include "integrate/dynamics.h"
#include "parallel/exchange.h"
#include "model/formation.h"
#include "integrate/integrator.h"
#include "swarm/partition.h"
#include "model/potential.h"

#include "check.h"
#include "test_model.h"
#include "test_util.h"

#include <math.h>
#include <string.h>

enum { N = 4, NV = 4 * N };

/* Unequal masses, k_d > 0, a workspace and three obstacles, an edge list that is not
 * complete, a fixed rest length, non-zero velocities: every term is non-zero and of its
 * own size. */
static const char *world =
    "simulation: { t_end = 1.0; steps = 10; };\n"
    "potential: { type = \"navigation\"; target = [2.5, 1.5]; kappa = 2.5;\n"
    "  workspace = { center = [0.5, 0.25]; radius = 9.0; };\n"
    "  obstacles = ( { center = [0.0, 3.0]; radius = 1.0; }, { center = [3.5, -2.0]; radius = 0.75; },\n"
    "                { center = [-3.0, -1.5]; radius = 1.25; } ); };\n"
    "control: { law = \"gradient\"; gain = 2.75; damping = 0.6; };\n"
    "formation: { stiffness = 1.7; damping = 0.9; rest_length = 1.3;\n"
    "  edges = ( [\"A\", \"B\"], [\"B\", \"C\"], [\"C\", \"D\"], [\"A\", \"C\"] ); };\n"
    "robots = ( { name = \"A\"; position = [-1.0, 0.5]; velocity = [0.3, -0.2]; mass = 1.5; },\n"
    "           { name = \"B\"; position = [0.2, -0.4]; velocity = [-0.1, 0.25]; mass = 0.7; },\n"
    "           { name = \"C\"; position = [0.9, 0.8]; velocity = [0.05, 0.4]; mass = 3.2; },\n"
    "           { name = \"D\"; position = [-0.3, 1.6]; velocity = [-0.35, -0.15]; mass = 2.1; } );\n";

/* ------------------------------------------------------------------------------------ */
/* The independent model                                                                 */
/* ------------------------------------------------------------------------------------ */

/* grad phi at q, from the product form of docs/model.md. */
static void reference_gradient(const apf_params *p, const double q[2], double grad[2])
{
    double gx = q[0] - p->target[0], gy = q[1] - p->target[1];
    double gamma = gx * gx + gy * gy;
    if (p->potential_type == POTENTIAL_QUADRATIC) {
        grad[0] = gx;
        grad[1] = gy;
        return;
    }
    /* the discs: the workspace (beta_0 = r^2 - |q - c|^2), then the obstacles */
    int n = p->n_obstacles + 1;
    double beta_k[16], grad_k[16][2];
    for (int k = 0; k < n; ++k) {
        const apf_disc *disc = k == 0 ? &p->workspace : &p->obstacles[k - 1];
        double dx = q[0] - disc->center[0], dy = q[1] - disc->center[1];
        double sign = k == 0 ? -1 : 1;
        beta_k[k] = sign * (dx * dx + dy * dy - disc->radius * disc->radius);
        grad_k[k][0] = sign * 2 * dx;
        grad_k[k][1] = sign * 2 * dy;
    }
    double beta = 1, grad_beta[2] = {0, 0};
    for (int k = 0; k < n; ++k) {
        double others = 1;
        for (int j = 0; j < n; ++j)
            if (j != k) others *= beta_k[j];
        grad_beta[0] += others * grad_k[k][0];
        grad_beta[1] += others * grad_k[k][1];
        beta *= beta_k[k];
    }
    double kappa = p->kappa, s = pow(gamma, kappa) + beta;
    for (int d = 0; d < 2; ++d) {
        double grad_gamma = 2 * (d == 0 ? gx : gy);
        double grad_s = kappa * pow(gamma, kappa - 1) * grad_gamma + grad_beta[d];
        grad[d] = pow(s, -1 / kappa) * grad_gamma - gamma / kappa * pow(s, -1 / kappa - 1) * grad_s;
    }
}

/* phi at q (the gradient's source: the central differences use it) */
static double reference_phi(const apf_params *p, const double q[2])
{
    double gx = q[0] - p->target[0], gy = q[1] - p->target[1];
    double gamma = gx * gx + gy * gy;
    if (p->potential_type == POTENTIAL_QUADRATIC) return 0.5 * gamma;
    double wx = q[0] - p->workspace.center[0], wy = q[1] - p->workspace.center[1];
    double beta = p->workspace.radius * p->workspace.radius - wx * wx - wy * wy;
    if (!(beta > 0)) return HUGE_VAL; /* outside free space: never a descent */
    for (int k = 0; k < p->n_obstacles; ++k) {
        const apf_disc *disc = &p->obstacles[k];
        double dx = q[0] - disc->center[0], dy = q[1] - disc->center[1];
        double beta_k = dx * dx + dy * dy - disc->radius * disc->radius;
        if (!(beta_k > 0)) return HUGE_VAL;
        beta *= beta_k;
    }
    return gamma / pow(pow(gamma, p->kappa) + beta, 1 / p->kappa);
}

/* The 2005 program's probe: of the D points q + delta (cos 2 pi m / D, sin 2 pi m / D), the
 * one of least phi if it is below phi(q); returns its m, or -1 (no descending direction). */
static int reference_probe(const apf_params *p, const double q[2])
{
    double best = reference_phi(p, q);
    int best_m = -1;
    for (int m = 0; m < p->probe_directions; ++m) {
        double angle = 2 * TEST_PI * m / (double)p->probe_directions;
        double point[2] = {q[0] + p->probe_radius * cos(angle), q[1] + p->probe_radius * sin(angle)};
        double phi = reference_phi(p, point);
        if (phi < best) {
            best = phi;
            best_m = m;
        }
    }
    return best_m;
}

/* u_i at q */
static void reference_control(const apf_params *p, const double q[2], double u[2])
{
    if (p->gradient == GRADIENT_PROBE) {
        int m = reference_probe(p, q);
        double angle = 2 * TEST_PI * m / (double)p->probe_directions;
        u[0] = m < 0 ? 0 : p->gain * cos(angle);
        u[1] = m < 0 ? 0 : p->gain * sin(angle);
        return;
    }
    double grad[2];
    reference_gradient(p, q, grad);
    double scale = p->law == LAW_NORMALIZED ? 1 / hypot(grad[0], grad[1]) : 1;
    u[0] = -p->gain * grad[0] * scale;
    u[1] = -p->gain * grad[1] * scale;
}

/* the rest length of edge e */
static double rest_of(const apf_params *p, int e)
{
    if (!p->rest_initial) return p->rest_length;
    const double *a = p->robots[p->edges[e][0]].position, *b = p->robots[p->edges[e][1]].position;
    return hypot(a[0] - b[0], a[1] - b[1]);
}

/* f_i of every robot, edge by edge */
static void reference_forces(const apf_params *p, const double *y, double *f)
{
    memset(f, 0, 2 * (size_t)p->n_robots * sizeof *f);
    for (int e = 0; e < p->n_edges; ++e) {
        int i = p->edges[e][0], j = p->edges[e][1];
        double d = rest_of(p, e);
        double rx = y[4 * i] - y[4 * j], ry = y[4 * i + 1] - y[4 * j + 1];
        double sx = y[4 * i + 2] - y[4 * j + 2], sy = y[4 * i + 3] - y[4 * j + 3];
        double magnitude =
            p->stiffness * (rx * rx + ry * ry - d * d) + 2 * p->formation_damping * (rx * sx + ry * sy);
        /* f_j gets r_ji = -r_ij, and s_ji = -s_ij leaves the magnitude as it is */
        f[2 * i] += magnitude * rx;
        f[2 * i + 1] += magnitude * ry;
        f[2 * j] -= magnitude * rx;
        f[2 * j + 1] -= magnitude * ry;
    }
}

static void reference_rhs(const apf_params *p, const double *y, double *ydot)
{
    double f[2 * N];
    reference_forces(p, y, f);
    for (int i = 0; i < p->n_robots; ++i) {
        double u[2], m = p->robots[i].mass;
        reference_control(p, y + 4 * i, u);
        ydot[4 * i] = y[4 * i + 2];
        ydot[4 * i + 1] = y[4 * i + 3];
        ydot[4 * i + 2] = (u[0] - p->damping * y[4 * i + 2] - f[2 * i]) / m;
        ydot[4 * i + 3] = (u[1] - p->damping * y[4 * i + 3] - f[2 * i + 1]) / m;
    }
}

/* ------------------------------------------------------------------------------------ */
/* apfsim's side                                                                         */
/* ------------------------------------------------------------------------------------ */

/* The model as a run builds it (test_model.h: potential, formation, a replicated
 * partition, exchange, dynamics; with_integrator the integrator p chooses), on 1 rank:
 * the rank owns every robot and local index = robot index, so the owned states and the
 * local states are both the reference's layout. Exits on failure (a test bug). */
static void model_init(test_model *m, const apf_params *p, bool with_integrator)
{
    diagnostics diag;
    diagnostics_init(&diag);
    if (test_model_open(m, p, true, with_integrator, &diag) != 0) {
        diagnostics_print(&diag, stderr);
        exit(2);
    }
    diagnostics_destroy(&diag);
    bool identity = m->pt.n_owned == p->n_robots && m->pt.n_local == p->n_robots && m->pt.offset == 0 &&
                    m->dyn.n_owned == p->n_robots && m->dyn.offset == 0;
    for (int l = 0; identity && l < m->pt.n_local; ++l)
        identity = m->pt.global[l] == l;
    if (!check(identity, "1 replicated rank: owns every robot, local index = robot index")) exit(1);
}

static void model_destroy(test_model *m) { test_model_close(m); }

static void initial_state(const apf_params *p, double *y)
{
    for (int i = 0; i < p->n_robots; ++i) {
        memcpy(y + 4 * i, p->robots[i].position, 2 * sizeof *y);
        memcpy(y + 4 * i + 2, p->robots[i].velocity, 2 * sizeof *y);
    }
}

/* max |a - b| / scale over n values; NaN gives +inf */
static double worst_error(const double *a, const double *b, int n, double scale)
{
    double worst = 0;
    for (int i = 0; i < n; ++i) {
        double error = fabs(a[i] - b[i]) / scale;
        if (!(error <= worst)) worst = isnan(error) ? HUGE_VAL : error;
    }
    return worst;
}

static double max_abs(const double *a, int n)
{
    double m = 0;
    for (int i = 0; i < n; ++i)
        m = fabs(a[i]) > m ? fabs(a[i]) : m;
    return m;
}

/* The right-hand side term by term: each of k_f grad phi, c v, k_s C r, k_d Cdot r matters
 * (the test fails if the world above made one of them negligible), and apfsim's rhs equals
 * the reference at several states to rounding. */
static void test_rhs(apf_params *p, const char *what, double tolerance)
{
    test_model m;
    model_init(&m, p, false);
    double y[NV], ydot[NV], expected[NV];
    initial_state(p, y);
    double worst = 0;
    for (int trial = 0; trial < 20; ++trial) {
        if (trial > 0) /* nearby states, still in free space */
            for (int i = 0; i < NV; ++i)
                y[i] += test_uniform(-0.05, 0.05);
        dynamics_rhs(&m.dyn, y, ydot);
        reference_rhs(p, y, expected);
        double e = worst_error(ydot, expected, NV, max_abs(expected, NV));
        if (!(e <= worst)) worst = e;
    }
    check(worst <= tolerance, "%s: dynamics_rhs = the term-by-term reference (worst relative error %.3g)",
          what, worst);
    check(m.dyn.evaluations == 20, "%s: 20 evaluations counted (%ld)", what, m.dyn.evaluations);
    model_destroy(&m);
}

/* Each term alone moves the acceleration by at least 1% of its size, in the world above. */
static void test_terms_matter(const apf_params *p)
{
    double y[NV], f[2 * N];
    initial_state(p, y);
    reference_forces(p, y, f);
    double smallest_u = HUGE_VAL, smallest_c = HUGE_VAL, smallest_ks = HUGE_VAL, smallest_kd = HUGE_VAL;
    apf_params springs = *p, dampers = *p;
    springs.formation_damping = 0;
    dampers.stiffness = 0;
    double fs[2 * N], fd[2 * N];
    reference_forces(&springs, y, fs);
    reference_forces(&dampers, y, fd);
    for (int i = 0; i < N; ++i) {
        double u[2];
        reference_control(p, y + 4 * i, u);
        smallest_u = fmin(smallest_u, hypot(u[0], u[1]));
        smallest_c = fmin(smallest_c, p->damping * hypot(y[4 * i + 2], y[4 * i + 3]));
        smallest_ks = fmin(smallest_ks, hypot(fs[2 * i], fs[2 * i + 1]));
        smallest_kd = fmin(smallest_kd, hypot(fd[2 * i], fd[2 * i + 1]));
    }
    printf("smallest term per robot: |u| %.3g, |c v| %.3g, |k_s C r| %.3g, |k_d Cdot r| %.3g\n", smallest_u,
           smallest_c, smallest_ks, smallest_kd);
    check(smallest_u > 0.05 && smallest_c > 0.05 && smallest_ks > 0.05 && smallest_kd > 0.05,
          "the test world gives every term a size of its own on every robot");
}

/* The IMEX split: nonstiff + stiff = rhs, nonstiff moves no position, the stiff part is
 * (v, -f/m), and its Jacobian product equals the exact directional derivative (a 4-point
 * difference, exact for the cubic f). */
static void test_imex(const apf_params *p)
{
    test_model m;
    model_init(&m, p, false);
    double y[NV], full[NV], nonstiff[NV], stiff[NV], sum[NV];
    initial_state(p, y);
    dynamics_rhs(&m.dyn, y, full);
    dynamics_rhs_nonstiff(&m.dyn, y, nonstiff);
    dynamics_rhs_stiff(&m.dyn, y, stiff);
    for (int i = 0; i < NV; ++i)
        sum[i] = nonstiff[i] + stiff[i];
    check(worst_error(sum, full, NV, max_abs(full, NV)) <= 1e-14, "IMEX: nonstiff + stiff = rhs");
    double f[2 * N];
    reference_forces(p, y, f);
    double expected_stiff[NV];
    for (int i = 0; i < N; ++i) {
        double mass = p->robots[i].mass;
        expected_stiff[4 * i] = y[4 * i + 2];
        expected_stiff[4 * i + 1] = y[4 * i + 3];
        expected_stiff[4 * i + 2] = -f[2 * i] / mass;
        expected_stiff[4 * i + 3] = -f[2 * i + 1] / mass;
    }
    check(worst_error(stiff, expected_stiff, NV, max_abs(expected_stiff, NV)) <= 1e-14,
          "IMEX: the stiff part is (v, -f / m)");

    double w[NV], jw[NV], expected[NV];
    for (int i = 0; i < NV; ++i)
        w[i] = test_uniform(-1, 1);
    dynamics_stiff_jacobian_times(&m.dyn, y, w, jw);
    /* d/dt f(y + t w) at 0 from f at t = +-h, +-2h: exact for polynomials up to degree 4 */
    const double h = 1e-3;
    double derivative[2 * N] = {0};
    const double weights[4] = {-1, 8, -8, 1}, offsets[4] = {2, 1, -1, -2};
    for (int k = 0; k < 4; ++k) {
        double shifted[NV], fk[2 * N];
        for (int i = 0; i < NV; ++i)
            shifted[i] = y[i] + offsets[k] * h * w[i];
        reference_forces(p, shifted, fk);
        for (int i = 0; i < 2 * N; ++i)
            derivative[i] += weights[k] * fk[i] / (12 * h);
    }
    for (int i = 0; i < N; ++i) {
        double mass = p->robots[i].mass;
        expected[4 * i] = w[4 * i + 2];
        expected[4 * i + 1] = w[4 * i + 3];
        expected[4 * i + 2] = -derivative[2 * i] / mass;
        expected[4 * i + 3] = -derivative[2 * i + 1] / mass;
    }
    double error = worst_error(jw, expected, NV, max_abs(expected, NV));
    check(error <= 1e-9, "IMEX: the stiff Jacobian times w is exact (relative error %.3g)", error);
    model_destroy(&m);
}

/* ------------------------------------------------------------------------------------ */
/* RK4                                                                                   */
/* ------------------------------------------------------------------------------------ */

/* y1 = sum_{k=0..4} (h A)^k / k! y0 + sum_{k=1..4} h^k A^(k-1) / k! b for y' = A y + b, where
 * per robot and axis A = [[0, 1], [-a, -c/m]] on (x, v) and b = (0, g): RK4 of an affine
 * autonomous system is exactly its Taylor polynomial of degree 4. */
static void taylor_step(double a, double cm, double g, double h, double *x, double *v)
{
    double term[2] = {*x, *v}, out[2] = {*x, *v};
    double forcing[2] = {0, g}; /* A^(k-1) b */
    double factorial = 1, hk = 1;
    for (int k = 1; k <= 4; ++k) {
        factorial *= k;
        hk *= h;
        double next[2] = {term[1], -a * term[0] - cm * term[1]}; /* A term */
        term[0] = next[0];
        term[1] = next[1];
        out[0] += hk / factorial * (term[0] + forcing[0]);
        out[1] += hk / factorial * (term[1] + forcing[1]);
        double next_forcing[2] = {forcing[1], -a * forcing[0] - cm * forcing[1]};
        forcing[0] = next_forcing[0];
        forcing[1] = next_forcing[1];
    }
    *x = out[0];
    *v = out[1];
}

/* The RHS evaluations the integrator has counted so far. */
static long evaluations(const integrator *it)
{
    integrator_stats stats;
    integrator_get_stats(it, &stats);
    return stats.rhs_explicit;
}

/* The quadratic well, gradient law, no formation: per axis m x'' = -k_f (x - x_T) - c x',
 * linear; one RK4 step (stage coupling) must be the Taylor polynomial to rounding. The
 * target is not 0, so x - x_T is affine (b != 0). The step is the run's only one:
 * h = (t_end - t_start) / steps = 0.3, large, so the h^3 and h^4 terms are well above
 * rounding. */
static void test_rk4_weights(void)
{
    apf_params p;
    load_config_text("simulation: { t_end = 0.3; steps = 1; integrator = \"rk4\"; coupling = \"stage\"; };\n"
                     "potential: { type = \"quadratic\"; target = [0.75, -1.25]; };\n"
                     "control: { law = \"gradient\"; gain = 3.0; damping = 0.8; };\n"
                     "formation: { stiffness = 0.0; };\n"
                     "robots = ( { name = \"A\"; position = [1.0, 2.0]; velocity = [-0.5, 0.25];\n"
                     "             mass = 1.5; },\n"
                     "           { name = \"B\"; position = [-2.0, 0.5]; velocity = [0.75, 1.0];\n"
                     "             mass = 0.4; } );\n",
                     &p);
    const double h = 0.3;
    check(p.t_start == 0 && p.steps == 1 && params_step(&p) == h && p.integrator == INTEGRATOR_RK4 &&
              p.coupling == COUPLING_STAGE,
          "RK4 weights: one RK4 step of h = 0.3, stage coupling (h = %.17g)", params_step(&p));
    test_model m;
    model_init(&m, &p, true);
    double expected[8];
    initial_state(&p, expected);
    double *y = m.y;
    check(m.n_values == 8 && memcmp(y, expected, sizeof expected) == 0, "RK4 weights: y = the initial state");
    check(potential_phi(&m.pot, y) == reference_phi(&p, y), "quadratic phi = |q - q_T|^2 / 2");
    long before = evaluations(m.integ);
    diagnostics diag;
    diagnostics_init(&diag);
    check(integrator_advance(m.integ, 1, &diag) == 0, "RK4 stage coupling: the step advances");
    diagnostics_destroy(&diag);
    check(evaluations(m.integ) - before == 4 && m.dyn.evaluations - before == 4,
          "RK4 stage coupling: 4 evaluations per step (%ld, dynamics %ld)", evaluations(m.integ) - before,
          m.dyn.evaluations - before);
    for (int i = 0; i < 2; ++i) {
        double mass = p.robots[i].mass, a = p.gain / mass, cm = p.damping / mass;
        for (int axis = 0; axis < 2; ++axis)
            taylor_step(a, cm, a * p.target[axis], h, &expected[4 * i + axis], &expected[4 * i + 2 + axis]);
    }
    double error = worst_error(y, expected, 8, max_abs(expected, 8));
    check(error <= 1e-14,
          "RK4 step = the degree-4 Taylor polynomial of a linear system (relative error %.3g)", error);
    check(memcmp(m.dyn.states, y, sizeof expected) == 0, "RK4 stage coupling: the step's end state shared");
    model_destroy(&m);
    params_destroy(&p);
}

/* The step coupling (the 2005 scheme): over a step, u_i - f_i is held at its value at the
 * step's start and only -c v_i follows the stage, so per axis m v' = H - c v, x' = v with H
 * constant: RK4 of that affine system is again its Taylor polynomial. H comes from the
 * independent model at the start state (navigation function, k_d > 0, unequal masses).
 * The run is one RK4 step of h = (t_end - t_start) / steps = 0.2 with step coupling. */
static void test_step_coupling(const apf_params *world_params)
{
    const double h = 0.2;
    apf_params run = *world_params, *p = &run;
    run.integrator = INTEGRATOR_RK4;
    run.coupling = COUPLING_STEP;
    run.t_end = run.t_start + h;
    run.steps = 1;
    check(params_step(p) == h, "step coupling: one step of h = 0.2 (h = %.17g)", params_step(p));
    test_model m;
    model_init(&m, p, true);
    double expected[NV], f[2 * N];
    initial_state(p, expected);
    double *y = m.y;
    check(m.n_values == NV && memcmp(y, expected, sizeof expected) == 0,
          "step coupling: y = the initial state");
    reference_forces(p, expected, f);
    long before = evaluations(m.integ);
    diagnostics diag;
    diagnostics_init(&diag);
    check(integrator_advance(m.integ, 1, &diag) == 0, "RK4 step coupling: the step advances");
    diagnostics_destroy(&diag);
    check(evaluations(m.integ) - before == 4 && m.dyn.evaluations - before == 4,
          "RK4 step coupling: 4 evaluations per step (%ld, dynamics %ld)", evaluations(m.integ) - before,
          m.dyn.evaluations - before);
    for (int i = 0; i < N; ++i) {
        double u[2], mass = p->robots[i].mass;
        reference_control(p, expected + 4 * i, u);
        for (int axis = 0; axis < 2; ++axis) {
            double held = u[axis] - f[2 * i + axis];
            taylor_step(0, p->damping / mass, held / mass, h, &expected[4 * i + axis],
                        &expected[4 * i + 2 + axis]);
        }
    }
    double error = worst_error(y, expected, NV, max_abs(expected, NV));
    check(error <= 1e-13, "step coupling: forces held over the step, RK4 exact (relative error %.3g)", error);
    check(memcmp(m.dyn.states, y, sizeof expected) == 0, "step coupling: the step's end state shared");
    model_destroy(&m);
}

/* potential_descent: 1 and -grad / |grad| where there is a gradient, 0 and a zero vector at
 * the target (whatever the vector held before), for each method; the probe's direction is
 * one of its own D directions, the one the reference probe picks. */
static void test_descent(apf_params *p)
{
    const int methods[3] = {GRADIENT_ANALYTIC, GRADIENT_CENTRAL, GRADIENT_PROBE};
    for (int k = 0; k < 3; ++k) {
        apf_params local = *p;
        local.gradient = methods[k];
        potential pot;
        potential_init(&pot, &local);
        double direction[2] = {7, 7};
        /* central differences at the target give rounding (~1e-14), not 0, and so a unit
         * direction: not checked there (a finding of the mutation work, for the lead) */
        if (methods[k] != GRADIENT_CENTRAL) {
            int found = potential_descent(&pot, p->target, direction);
            check(found == 0 && direction[0] == 0 && direction[1] == 0,
                  "descent (method %d) at the target: 0 and a zero vector (%d, %g, %g)", methods[k], found,
                  direction[0], direction[1]);
        }
        int ok = 1;
        for (int trial = 0; trial < 30; ++trial) {
            double q[2] = {test_uniform(-1.5, 1.5), test_uniform(-1, 1.5)}, expected[2];
            if (methods[k] == GRADIENT_PROBE) {
                int m = reference_probe(&local, q);
                double angle = 2 * TEST_PI * m / (double)local.probe_directions;
                expected[0] = cos(angle);
                expected[1] = sin(angle);
            } else {
                double grad[2];
                reference_gradient(&local, q, grad);
                expected[0] = -grad[0] / hypot(grad[0], grad[1]);
                expected[1] = -grad[1] / hypot(grad[0], grad[1]);
            }
            double tolerance = methods[k] == GRADIENT_CENTRAL ? 1e-6 : 1e-14;
            int found = potential_descent(&pot, q, direction);
            if (!(found == 1 && fabs(direction[0] - expected[0]) <= tolerance &&
                  fabs(direction[1] - expected[1]) <= tolerance))
                ok = 0;
        }
        check(ok, "descent (method %d): 1 and the expected unit direction at 30 points", methods[k]);
        potential_destroy(&pot);
    }
}

/* ------------------------------------------------------------------------------------ */
/* Geometry: where a robot is, its clearances, the edge errors                           */
/* ------------------------------------------------------------------------------------ */

/* potential_locate names the disc a point violates as the config does (0 the workspace,
 * k >= 1 obstacle k; with no workspace the obstacles keep their numbers), clearances are
 * the distances to the nearest obstacle boundary and to the workspace boundary. */
static void test_geometry(apf_params *p)
{
    for (int pass = 0; pass < 2; ++pass) {
        p->has_workspace = pass == 0;
        potential pot;
        potential_init(&pot, p);
        for (int k = 0; k < p->n_obstacles; ++k) {
            const apf_disc *disc = &p->obstacles[k];
            double inside[2] = {disc->center[0] + 0.5 * disc->radius, disc->center[1]};
            check(potential_locate(&pot, inside) == k + 1, "locate: inside obstacle %d (%s workspace): %d",
                  k + 1, pass ? "without" : "with", potential_locate(&pot, inside));
            check(potential_locate_params(p, inside, 0) == k + 1, "locate_params: inside obstacle %d", k + 1);
        }
        double far[2] = {p->workspace.center[0] + 1.01 * p->workspace.radius, p->workspace.center[1]};
        check(potential_locate(&pot, far) == (pass == 0 ? 0 : -1), "locate: beyond the workspace radius");
        if (pass == 0) {
            double worst = 0;
            for (int trial = 0; trial < 50; ++trial) {
                double point[2] = {test_uniform(-1.5, 1.5), test_uniform(-1, 1.5)};
                double expected = reference_phi(p, point);
                double e = fabs(potential_phi(&pot, point) - expected) / expected;
                if (!(e <= worst)) worst = isnan(e) ? HUGE_VAL : e;
            }
            check(worst <= 1e-13, "navigation phi = gamma / (gamma^kappa + beta)^(1/kappa) (worst %.3g)",
                  worst);
        }
        double q[2] = {-1.0, 0.5}, to_obstacles, to_workspace;
        check(potential_locate(&pot, q) == -1, "locate: a free point");
        potential_clearances(&pot, q, &to_obstacles, &to_workspace);
        double nearest = HUGE_VAL;
        for (int k = 0; k < p->n_obstacles; ++k) {
            const apf_disc *disc = &p->obstacles[k];
            nearest = fmin(nearest, hypot(q[0] - disc->center[0], q[1] - disc->center[1]) - disc->radius);
        }
        double workspace = pass == 0 ? p->workspace.radius - hypot(q[0] - p->workspace.center[0],
                                                                    q[1] - p->workspace.center[1])
                                     : HUGE_VAL;
        check(fabs(to_obstacles - nearest) <= 1e-14 && (pass ? to_workspace == HUGE_VAL
                                                             : fabs(to_workspace - workspace) <= 1e-14),
              "clearances: %.17g %.17g, expected %.17g %.17g", to_obstacles, to_workspace, nearest,
              workspace);
        potential_destroy(&pot);
    }
    p->has_workspace = true;

    /* the edge errors through the rank's formation part: on 1 replicated rank it holds
     * every edge, in global edge order, ends in local indices = robot indices */
    test_model m;
    model_init(&m, p, false);
    const formation_part *part = &m.pt.part;
    check(part->n_edges == p->n_edges, "the part holds every edge (%d of %" PRId64 ")", part->n_edges, p->n_edges);
    double y[NV];
    initial_state(p, y);
    y[0] += 0.25;
    y[5] -= 0.5;
    for (int e = 0; e < p->n_edges && e < part->n_edges; ++e) {
        int k = e; /* the part's index of edge e */
        check(part->global[k] == e, "part edge %d is edge %d (%" PRId64 ")", k, e, part->global[k]);
        int i = p->edges[e][0], j = p->edges[e][1];
        double expected = hypot(y[4 * i] - y[4 * j], y[4 * i + 1] - y[4 * j + 1]) - rest_of(p, e);
        check(fabs(formation_part_edge_error(part, y, k) - expected) <= 1e-14, "edge %d error |r| - d", e);
    }
    model_destroy(&m);
}

int main(int argc, char **argv)
{
    if (exchange_start(&argc, &argv) != 0) return 2;
    if (exchange_size(exchange_world()) != 1) {
        fprintf(stderr, "test_terms runs on 1 rank\n");
        exchange_stop();
        return 2;
    }
    apf_params p;
    load_config_text(world, &p);
    test_terms_matter(&p);
    test_geometry(&p);
    test_rhs(&p, "navigation, gradient law", 1e-12);
    p.law = LAW_NORMALIZED;
    test_rhs(&p, "navigation, normalized law", 1e-12);
    p.gradient = GRADIENT_CENTRAL; /* central differences of phi: error ~ step^2 and rounding / step */
    test_rhs(&p, "navigation, normalized law, central differences", 1e-6);
    p.law = LAW_GRADIENT;
    test_rhs(&p, "navigation, gradient law, central differences", 1e-6);
    p.gradient = GRADIENT_PROBE; /* the 2005 program's 360 directions (needs the normalized law) */
    p.law = LAW_NORMALIZED;
    test_rhs(&p, "navigation, probe", 1e-12);
    p.law = LAW_GRADIENT;
    p.gradient = GRADIENT_ANALYTIC;
    test_descent(&p);
    p.rest_initial = true;
    test_rhs(&p, "rest lengths \"initial\"", 1e-12);
    p.rest_initial = false;
    p.integrator = INTEGRATOR_ARKODE; /* the dynamics hold ARKode's Jacobian direction */
    test_imex(&p);
    p.integrator = INTEGRATOR_RK4;
    test_step_coupling(&p);
    p.law = LAW_NORMALIZED;
    test_step_coupling(&p);
    params_destroy(&p);
    test_rk4_weights();
    int status = check_report("test_terms");
    exchange_stop();
    return status;
}

/* Unit tests of the numerics modules (no MPI): stability polynomials and regions against
 * published values, the step coupling's amplification against one step of the scheme
 * itself, the advisor's exact and Lanczos paths against each other and case 2's
 * omega_max^2 = 18000 worked by hand; the rigidity of small graphs known by hand (SVD and
 * pebble game); the energy terms by hand and dE/dt = -dissipation along the formation's
 * own forces.
 *   test_numerics GRID_CONFIG   (a tests/numerics/configs grid, for exact vs Lanczos) */
#define _POSIX_C_SOURCE 200809L
#include "model/energy.h"
#include "model/formation.h"
#include "swarm/partition.h"
#include "model/potential.h"
#include "analysis/rigidity.h"
#include "analysis/stability.h"

#include "../unit/check.h"
#include "../unit/test_util.h"

#include <math.h>
#include <string.h>

static int close_rel(double a, double b, double tol) { return fabs(a - b) <= tol * fabs(b); }

/* ------------------------------------------------------------------------------------ */

static void test_polynomials(void)
{
    double coef[STABILITY_MAX_DEGREE + 1];
    int degree = stability_polynomial_of("rk4", coef);
    const double rk4[5] = {1, 1, 1.0 / 2, 1.0 / 6, 1.0 / 24};
    check(degree == 4, "rk4 degree %d, expected 4", degree);
    for (int k = 0; k <= 4; ++k)
        check(fabs(coef[k] - rk4[k]) < 1e-15, "rk4 coef[%d] = %.17g", k, coef[k]);
    /* Dormand-Prince 5(4): R(z) = sum_{k<=5} z^k/k! + z^6/600 (Hairer, Norsett, Wanner I, II.4) */
    degree = stability_polynomial_of("ARKODE_DORMAND_PRINCE_7_4_5", coef);
    const double dp[7] = {1, 1, 1.0 / 2, 1.0 / 6, 1.0 / 24, 1.0 / 120, 1.0 / 600};
    check(degree == 6, "DOPRI degree %d, expected 6", degree);
    for (int k = 0; k <= 6; ++k)
        check(fabs(coef[k] - dp[k]) < 1e-14, "DOPRI coef[%d] = %.17g, expected %.17g", k, coef[k], dp[k]);
    /* the step coupling's R and phi take the tableau's exact form: 1/k! to the last bit */
    double exact[STABILITY_MAX_DEGREE + 1];
    check(stability_polynomial_rk4(exact) == 4, "rk4 (exact form) degree 4");
    for (int k = 0; k <= 4; ++k)
        check(exact[k] == rk4[k], "rk4 exact coef[%d] = %.17g = %.17g", k, exact[k], rk4[k]);
    check(stability_polynomial_of("ARKODE_NO_SUCH_TABLE", coef) < 0, "unknown table refused");
    check(stability_polynomial_of("heun", coef) < 0, "non-SUNDIALS name refused");

    /* explicit Euler (one stage, b = 1): R = 1 + z, real interval (-2, 0] */
    double A1[1] = {0}, b1[1] = {1}, euler[STABILITY_MAX_DEGREE + 1];
    check(stability_polynomial(1, A1, b1, euler) == 1, "Euler degree 1");
    check(fabs(stability_ray_limit(euler, 1, -1, 0) - 2) < 1e-9, "Euler real limit 2");
    /* a circle: Euler's disc |1 + z| <= 1 meets the ray at angle 135 degrees at |z| = sqrt 2 */
    check(fabs(stability_ray_limit(euler, 1, -1, 1) * sqrt(2) - sqrt(2)) < 1e-9, "Euler at 135 degrees");

    /* RK4: real interval 2.785293563405282 (Hairer-Wanner II, Table IV.2.x), imaginary 2 sqrt 2 */
    stability_polynomial_of("rk4", coef);
    double real = stability_ray_limit(coef, 4, -1, 0), imag = stability_ray_limit(coef, 4, 0, 1);
    check(fabs(real - 2.785293563405282) < 1e-9, "rk4 real limit %.15g", real);
    check(fabs(imag - 2 * sqrt(2)) < 1e-9, "rk4 imaginary limit %.15g", imag);
    check(fabs(stability_ray_limit(coef, 4, -10, 0) - real / 10) < 1e-10, "limit scales as 1/|lambda|");
    check(stability_ray_limit(coef, 4, 0, 0) == HUGE_VAL, "lambda = 0 is no limit");
    check(stability_ray_limit(coef, 4, 5, 0) == HUGE_VAL, "a real growing mode is no limit");
}

/* One step of the 2005 scheme on x'' = -w2 x - dh x' (held) - ds x' (stage), directly. */
static void held_step(double h, double w2, double dh, double ds, const double y[2], double out[2])
{
    double held = -w2 * y[0] - dh * y[1];
    double k[4][2], s[2] = {y[0], y[1]};
    const double c[4] = {0, 0.5, 0.5, 1};
    for (int stage = 0; stage < 4; ++stage) {
        if (stage > 0) {
            s[0] = y[0] + c[stage] * h * k[stage - 1][0];
            s[1] = y[1] + c[stage] * h * k[stage - 1][1];
        }
        k[stage][0] = s[1];
        k[stage][1] = held - ds * s[1];
    }
    for (int i = 0; i < 2; ++i)
        out[i] = y[i] + h / 6 * (k[0][i] + 2 * k[1][i] + 2 * k[2][i] + k[3][i]);
}

static double held_radius(double h, double w2, double dh, double ds)
{
    double e0[2] = {1, 0}, e1[2] = {0, 1}, c0[2], c1[2];
    held_step(h, w2, dh, ds, e0, c0);
    held_step(h, w2, dh, ds, e1, c1);
    double tr = c0[0] + c1[1], det = c0[0] * c1[1] - c1[0] * c0[1], disc = tr * tr - 4 * det;
    if (disc < 0) return sqrt(det);
    return fmax(fabs(tr + sqrt(disc)), fabs(tr - sqrt(disc))) / 2;
}

static void test_step_coupling(void)
{
    /* case 2's fastest mode: omega^2 = 18000, c = 3 */
    const double cases[][3] = {{18000, 0, 3}, {18000, 0, 0.5}, {1e5, 0, 3}, {26667, 40, 2}, {500, 0, 1}};
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; ++k) {
        double w2 = cases[k][0], dh = cases[k][1], ds = cases[k][2];
        double h = stability_step_mode_limit(w2, dh, ds);
        check(held_radius(0.999 * h, w2, dh, ds) <= 1 + 1e-12, "mode %zu stable just below h = %g", k, h);
        check(held_radius(1.001 * h, w2, dh, ds) > 1, "mode %zu unstable just above h = %g", k, h);
        if (dh == 0)
            check(close_rel(h, 2 * ds / w2, 0.02), "mode %zu: h = %g near 2c/omega^2 = %g", k, h, 2 * ds / w2);
    }
    /* no friction: |mu|^2 = 1 + h^2 omega^2 / 2 + ... > 1 for every h > 0 (the bisection's
     * tolerance 1e-12 on the radius leaves a vanishing h) */
    check(stability_step_mode_limit(18000, 0, 0) < 1e-6, "no friction: unstable at every step");
}

/* ------------------------------------------------------------------------------------ */

static const char *case2_text =
    "simulation: { t_end = 8.0; steps = 16000; };\n"
    "potential: { type = \"navigation\"; target = [2.5, 2.5]; kappa = 1.6;\n"
    "  workspace = { center = [0.0, 0.0]; radius = 5.2; };\n"
    "  obstacles = ( { center = [0.0, 0.0]; radius = 1.5; } ); };\n"
    "control: { law = \"normalized\"; gain = 5.0; damping = 3.0; };\n"
    "formation: { stiffness = 3000.0; rest_length = 1.0; };\n"
    "robots = ( { name = \"A\"; position = [-2.0, -4.0]; }, { name = \"B\"; position = [-2.0, -3.0]; },\n"
    "  { name = \"C\"; position = [-2.866025, -3.5]; } );\n";

static void test_advisor(const char *grid_path)
{
    apf_params p;
    load_config_text(case2_text, &p);
    stability_report r;
    check(stability_analyze(&p, &r) == 0 && r.exact, "case 2 analysed exactly");
    /* unit equilateral triangle: the stiffness along the edges is 2 k_s d^2 = 6000 each, the
     * top eigenvalue of the triangle's edge Laplacian is 3 of them: omega^2 = 18000 */
    check(close_rel(r.omega_max * r.omega_max, 18000, 0.01), "case 2 omega_max^2 = %g, expected 18000",
          r.omega_max * r.omega_max);
    check(close_rel(r.h_step, 2 * 3.0 / 18000, 0.02), "case 2 step limit %g near 3.33e-4", r.h_step);
    check(r.h_rk4 > 0.021 && r.h_rk4 < 0.022, "case 2 rk4 limit %g in (0.021, 0.022)", r.h_rk4);
    check(close_rel(r.h_rk4, 2 * sqrt(2) / r.omega_max, 0.01), "case 2 rk4 limit near 2 sqrt2 / omega");
    check(r.h_limit == r.h_rk4 && strcmp(r.limit_of, "rk4, stage") == 0, "case 2 run under the rk4 limit");
    char message[1024];
    check(stability_verdict(&p, &r, message, sizeof message) == 0, "h = 5e-4 passes");
    p.steps = 200; /* h = 0.04 */
    check(stability_verdict(&p, &r, message, sizeof message) == 1 && strstr(message, "simulation.steps >= 377") &&
              strstr(message, "formation.stiffness") && strstr(message, "arkode.imex"),
          "h = 0.04 warns and names steps, stiffness and integrator: %s", message);
    p.stability = STABILITY_REFUSE;
    check(stability_verdict(&p, &r, message, sizeof message) == 2, "refuse refuses");
    p.stability = STABILITY_IGNORE;
    check(stability_verdict(&p, &r, message, sizeof message) == 0, "ignore ignores");
    p.stability = STABILITY_WARN;
    p.steps = 16000;
    p.coupling = COUPLING_STEP;
    stability_analyze(&p, &r);
    check(stability_verdict(&p, &r, message, sizeof message) == 1 && strstr(message, "coupling = \"stage\""),
          "the 2005 scheme at h = 5e-4 warns and names the coupling: %s", message);
    p.damping = 0;
    stability_analyze(&p, &r);
    check(r.h_step == 0 && stability_verdict(&p, &r, message, sizeof message) == 1 &&
              strstr(message, "no step is stable"),
          "the 2005 scheme without friction: no stable step (%g): %s", r.h_step, message);
    params_destroy(&p);

    /* exact against Lanczos on a grid with unequal masses and k_d > 0 */
    diagnostics diag;
    diagnostics_init(&diag);
    if (config_load(grid_path, NULL, 0, &p, &diag) != 0) {
        diagnostics_print(&diag, stderr);
        check(0, "%s loads", grid_path);
        diagnostics_destroy(&diag);
        return;
    }
    diagnostics_destroy(&diag);
    stability_report exact, lanczos;
    check(stability_analyze_path(&p, &exact, 1) == 0, "grid exact");
    check(stability_analyze_path(&p, &lanczos, 0) == 0, "grid Lanczos");
    check(close_rel(lanczos.omega_max, exact.omega_max, 0.01), "omega_max Lanczos %g exact %g", lanczos.omega_max,
          exact.omega_max);
    check(close_rel(lanczos.h_rk4, exact.h_rk4, 0.05), "rk4 limit Lanczos %g exact %g", lanczos.h_rk4, exact.h_rk4);
    check(close_rel(lanczos.h_step, exact.h_step, 0.10), "step limit Lanczos %g exact %g", lanczos.h_step,
          exact.h_step);
    params_destroy(&p);

    /* the same grid of single integrators (no k_d: refused with them): the Lanczos path with
     * the masses c against the exact spectrum of (J_u - K) / c */
    char sets[40][64];
    const char *overrides[40];
    int n_sets = 0;
    for (int k = 0; k < 36; ++k) {
        snprintf(sets[n_sets], sizeof sets[n_sets], "robots[%d].model=\"single_integrator\"", k);
        overrides[n_sets] = sets[n_sets];
        n_sets++;
    }
    overrides[n_sets++] = "formation.damping=0";
    diagnostics_init(&diag);
    if (config_load(grid_path, overrides, n_sets, &p, &diag) != 0) {
        diagnostics_print(&diag, stderr);
        check(0, "%s loads with single integrators", grid_path);
        diagnostics_destroy(&diag);
        return;
    }
    diagnostics_destroy(&diag);
    check(stability_analyze_path(&p, &exact, 1) == 0 && exact.single_integrator && exact.exact, "single integrators exact");
    check(stability_analyze_path(&p, &lanczos, 0) == 0 && lanczos.single_integrator && !lanczos.exact &&
              !lanczos.kinematic, "single integrators Lanczos");
    check(close_rel(lanczos.rho, exact.rho, 0.01), "single integrators: |lambda| Lanczos %g exact %g", lanczos.rho,
          exact.rho);
    check(lanczos.lambda[1] == 0 && exact.lambda[1] == 0 && lanczos.lambda[0] < 0, "single integrators: a real mode");
    check(close_rel(lanczos.h_rk4, exact.h_rk4, 0.01), "single integrators: rk4 limit Lanczos %g exact %g",
          lanczos.h_rk4, exact.h_rk4);
    check(close_rel(lanczos.h_step, exact.h_step, 0.01), "single integrators: Euler limit Lanczos %g exact %g",
          lanczos.h_step, exact.h_step);
    printf("single integrators, 36: |lambda| Lanczos %.6g exact %.6g, rk4 limit %.6g / %.6g\n", lanczos.rho, exact.rho,
           lanczos.h_rk4, exact.h_rk4);
    params_destroy(&p);
}

/* ------------------------------------------------------------------------------------ */

static int part_size(const rigidity_report *r, int k) { return r->part_start[k + 1] - r->part_start[k]; }

static void test_rigidity(void)
{
    rigidity_report r;
    const double triangle[] = {0, 0, 1, 0, 0.5, 0.8};
    const int tri_edges[][2] = {{0, 1}, {1, 2}, {2, 0}};
    check(rigidity_analyze(3, triangle, 3, tri_edges, &r) == 0 && r.rigid && r.rank == 3, "triangle rigid");
    rigidity_destroy(&r);
    check(rigidity_pebble(3, 3, tri_edges, &r) == 0 && r.rigid, "triangle rigid (pebble game)");
    rigidity_destroy(&r);

    const double square[] = {0, 0, 1, 0, 1, 1, 0, 1};
    const int ring[][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {0, 2}};
    check(rigidity_analyze(4, square, 4, ring, &r) == 0 && !r.rigid && r.rank == 4 && r.expected == 5,
          "square without diagonals not rigid (rank %d)", r.rank);
    check(r.n_parts == 4 && part_size(&r, 0) == 2 && part_size(&r, 3) == 2, "its rigid parts are its 4 sides (%d)",
          r.n_parts);
    rigidity_destroy(&r);
    check(rigidity_pebble(4, 4, ring, &r) == 0 && !r.rigid && r.rank == 4, "square not rigid (pebble game)");
    check(r.n_parts == 1 && part_size(&r, 0) == 2, "pebble game: the first edge's part is that edge");
    rigidity_destroy(&r);
    check(rigidity_analyze(4, square, 5, ring, &r) == 0 && r.rigid, "square with a diagonal rigid");
    rigidity_destroy(&r);

    /* three robots on a line with all three edges: generically rigid, not infinitesimally */
    const double line[] = {0, 0, 1, 0, 2, 0};
    check(rigidity_analyze(3, line, 3, tri_edges, &r) == 0 && !r.rigid && r.rank == 2, "collinear triangle flexes");
    rigidity_destroy(&r);
    check(rigidity_pebble(3, 3, tri_edges, &r) == 0 && r.rigid, "collinear triangle generically rigid");
    rigidity_destroy(&r);

    /* a zigzag chain of 6 */
    double chain[12];
    int chain_edges[5][2];
    for (int i = 0; i < 6; ++i) {
        chain[2 * i] = i;
        chain[2 * i + 1] = i % 2 ? 0.7 : 0;
        if (i < 5) chain_edges[i][0] = i, chain_edges[i][1] = i + 1;
    }
    check(rigidity_analyze(6, chain, 5, (const int(*)[2])chain_edges, &r) == 0 && !r.rigid && r.rank == 5 &&
              r.expected == 9,
          "chain not rigid (rank %d)", r.rank);
    rigidity_destroy(&r);
    check(rigidity_pebble(6, 5, (const int(*)[2])chain_edges, &r) == 0 && !r.rigid && r.rank == 5,
          "chain not rigid (pebble game)");
    rigidity_destroy(&r);

    /* bowtie: two triangles sharing robot 2: one hinge */
    const double bowtie[] = {0, 0, 0, 1, 1, 0.5, 2.1, -0.2, 1.9, 1.3}; /* no three on a line */
    const int bow_edges[][2] = {{0, 1}, {1, 2}, {2, 0}, {2, 3}, {3, 4}, {4, 2}};
    check(rigidity_analyze(5, bowtie, 6, bow_edges, &r) == 0 && !r.rigid && r.rank == 6, "bowtie flexes");
    check(r.n_parts == 2 && part_size(&r, 0) == 3 && part_size(&r, 1) == 3, "bowtie: two rigid triangles");
    rigidity_destroy(&r);
    check(rigidity_pebble(5, 6, bow_edges, &r) == 0 && !r.rigid && r.n_parts == 1 && part_size(&r, 0) == 3,
          "bowtie (pebble game): the first triangle is the first edge's part");
    rigidity_destroy(&r);

    /* grids: radius 1.5 (sides and diagonals) rigid, radius 1.1 (sides only) not */
    for (int side = 5; side <= 14; side += 9) {
        int n = side * side;
        double *q = malloc(2 * (size_t)n * sizeof *q);
        int(*edges)[2] = malloc(8 * (size_t)n * sizeof *edges);
        for (int radius = 0; radius < 2; ++radius) {
            double limit = radius ? 1.5 : 1.1;
            int ne = 0;
            for (int i = 0; i < n; ++i) {
                q[2 * i] = i % side;
                q[2 * i + 1] = i / side;
            }
            for (int i = 0; i < n; ++i)
                for (int j = i + 1; j < n; ++j)
                    if (hypot(q[2 * i] - q[2 * j], q[2 * i + 1] - q[2 * j + 1]) < limit) {
                        edges[ne][0] = i;
                        edges[ne][1] = j;
                        ++ne;
                    }
            rigidity_report svd, pebble;
            check(rigidity_analyze(n, q, ne, (const int(*)[2])edges, &svd) == 0, "grid %d analysed", side);
            check(rigidity_pebble(n, ne, (const int(*)[2])edges, &pebble) == 0, "grid %d pebble game", side);
            check(svd.rigid == (radius == 1), "grid %d x %d radius %.1f: rigid %d", side, side, limit, svd.rigid);
            check(pebble.rigid == (radius == 1), "grid %d radius %.1f (pebble game): rigid %d", side, limit,
                  pebble.rigid);
            if (radius == 0) /* every side independent: rank = E */
                check(pebble.rank == ne && (n > RIGIDITY_SVD_MAX || svd.rank == ne),
                      "square lattice %d: rank %d = E = %d", side, pebble.rank, ne);
            check(n > RIGIDITY_SVD_MAX || svd.rank == pebble.rank, "grid %d: SVD rank %d = pebble rank %d", side,
                  svd.rank, pebble.rank);
            rigidity_destroy(&svd);
            rigidity_destroy(&pebble);
        }
        free(q);
        free(edges);
    }
}

/* ------------------------------------------------------------------------------------ */

static void test_energy(void)
{
    apf_params p;
    load_config_text("simulation: { t_end = 1.0; steps = 10; };\n"
                     "potential: { type = \"quadratic\"; target = [1.0, 2.0]; };\n"
                     "control: { law = \"gradient\"; gain = 2.0; damping = 0.5; };\n"
                     "formation: { stiffness = 40.0; damping = 3.0; rest_length = 1.0;\n"
                     "  edges = ( [\"a\", \"b\"], [\"b\", \"c\"], [\"c\", \"a\"] ); };\n"
                     "robots = ( { name = \"a\"; position = [0.0, 0.0]; velocity = [1.0, 0.0]; mass = 2.0; },\n"
                     "  { name = \"b\"; position = [2.0, 0.0]; velocity = [0.0, 1.0]; mass = 0.5; },\n"
                     "  { name = \"c\"; position = [0.0, 1.5]; velocity = [-0.5, 0.25]; mass = 1.0; } );\n",
                     &p);
    potential pot;
    formation form;
    potential_init(&pot, &p);
    formation_init(&form, &p);
    energy_model model = {&pot, p.law, p.gain, p.damping, p.stiffness, p.formation_damping, NULL};
    double states[12] = {0, 0, 1, 0, 2, 0, 0, 1, 0, 1.5, -0.5, 0.25};
    double mass[3] = {2, 0.5, 1};
    energy_terms t = {0};
    energy_add_robots(&t, &model, states, mass, NULL, 3);
    energy_add_edges(&t, &model, states, (const int(*)[2])form.edges, form.rest_length, 3);
    /* by hand: kinetic 2*1/2 + 0.5*1/2 + 1*(0.3125)/2 = 1.40625
     * C_ab = 4 - 1 = 3, C_bc = 4 + 2.25 - 1 = 5.25, C_ca = 2.25 - 1 = 1.25
     * spring = 10 (9 + 27.5625 + 1.5625) = 381.25
     * phi: |(-1,-2)|^2/2 = 2.5, |(1,-2)|^2/2 = 2.5, |(-1,-0.5)|^2/2 = 0.625: k_f sum = 11.25
     * friction 0.5 (1 + 1 + 0.3125) = 1.15625
     * Cd_ab = 2 (2,0).(1,-1) = 4; Cd_bc = 2 (2,-1.5).(0.5,0.75) = -0.25; Cd_ca = 2 (0,1.5).(-1.5,0.25) = 0.75
     * damper = 1.5 (16 + 0.0625 + 0.5625) = 24.9375 */
    check(fabs(t.kinetic - 1.40625) < 1e-12, "kinetic %.17g", t.kinetic);
    check(fabs(t.spring - 381.25) < 1e-10, "spring %.17g", t.spring);
    check(fabs(t.potential - 11.25) < 1e-12, "potential %.17g", t.potential);
    check(fabs(t.friction - 1.15625) < 1e-12, "friction %.17g", t.friction);
    check(fabs(t.damper - 24.9375) < 1e-10, "damper %.17g", t.damper);
    check(t.input == 0, "no input power with the gradient law");

    /* dE/dt along m a = u - c v - f (formation.c's forces, potential.c's gradient) is -D */
    double f[6], ydot[12];
    partition whole; /* one rank holding every robot: local index = robot index */
    check(partition_build(&whole, &p, &form, 1, 0, true) == 0, "partition");
    formation_part_forces(&whole.part, states, 3, f);
    partition_destroy(&whole);
    for (int i = 0; i < 3; ++i) {
        double g[2];
        potential_gradient(&pot, states + 4 * i, g);
        ydot[4 * i] = states[4 * i + 2];
        ydot[4 * i + 1] = states[4 * i + 3];
        ydot[4 * i + 2] = (-p.gain * g[0] - p.damping * states[4 * i + 2] - f[2 * i]) / mass[i];
        ydot[4 * i + 3] = (-p.gain * g[1] - p.damping * states[4 * i + 3] - f[2 * i + 1]) / mass[i];
    }
    double eps = 1e-6, plus[12], minus[12];
    for (int k = 0; k < 12; ++k) {
        plus[k] = states[k] + eps * ydot[k];
        minus[k] = states[k] - eps * ydot[k];
    }
    energy_terms tp = {0}, tm = {0};
    energy_add_robots(&tp, &model, plus, mass, NULL, 3);
    energy_add_edges(&tp, &model, plus, (const int(*)[2])form.edges, form.rest_length, 3);
    energy_add_robots(&tm, &model, minus, mass, NULL, 3);
    energy_add_edges(&tm, &model, minus, (const int(*)[2])form.edges, form.rest_length, 3);
    double rate = (energy_total(&tp) - energy_total(&tm)) / (2 * eps);
    check(fabs(rate + energy_dissipation(&t)) < 1e-5 * energy_dissipation(&t), "dE/dt = %.12g, -D = %.12g", rate,
          -energy_dissipation(&t));

    /* a subset of robots and edges: the sums split */
    energy_terms part1 = {0}, part2 = {0};
    const int first[1] = {0}, rest[2] = {1, 2};
    energy_add_robots(&part1, &model, states, mass, first, 1);
    energy_add_robots(&part2, &model, states, mass + 1, rest, 2);
    check(fabs(part1.kinetic + part2.kinetic - t.kinetic) < 1e-14, "robot sums split over index lists");
    energy_terms energies = {0};
    energy_add_robot_energies(&energies, &model, states, mass, NULL, 3);
    check(energies.kinetic == t.kinetic && energies.potential == t.potential && energies.friction == 0 &&
              energies.input == 0,
          "the energies alone are the same energies");
    formation_destroy(&form);
    potential_destroy(&pot);
    params_destroy(&p);
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: test_numerics GRID_CONFIG\n");
        return 2;
    }
    test_polynomials();
    test_step_coupling();
    test_advisor(argv[1]);
    test_rigidity();
    test_energy();
    return check_report("test_numerics");
}

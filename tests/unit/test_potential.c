/* Unit tests of the potential: analytic gradient against central differences, the
 * navigation function's properties, many obstacles without overflow, the probe. */
#define _POSIX_C_SOURCE 200809L
#include "model/potential.h"

#include "check.h"
#include "test_util.h"

#include <math.h>

static const char *world_text =
    "simulation: { t_end = 1.0; steps = 10; };\n"
    "potential: { type = \"navigation\"; target = [3.0, -1.0]; kappa = 2.5;\n"
    "  workspace = { center = [0.5, 0.0]; radius = 8.0; };\n"
    "  obstacles = ( { center = [0.0, 0.0]; radius = 1.0; }, { center = [-3.0, 2.5]; radius = 1.5; },\n"
    "                { center = [2.0, 3.0]; radius = 0.7; }, { center = [-2.0, -4.0]; radius = 1.2; },\n"
    "                { center = [4.5, 1.5]; radius = 0.5; } ); };\n"
    "robots = ( { name = \"A\"; position = [6.0, 0.0]; } );\n";

/* A random point of free space of pot (at least margin from every boundary). */
static void random_free_point(const potential *pot, double margin, double q[2])
{
    double to_obstacles, to_workspace;
    do {
        q[0] = test_uniform(-8, 9);
        q[1] = test_uniform(-8.5, 8.5);
        potential_clearances(pot, q, &to_obstacles, &to_workspace);
    } while (potential_locate(pot, q) >= 0 || to_obstacles < margin || to_workspace < margin);
}

static void test_gradient_matches_central_differences(const potential *pot, const char *world)
{
    double worst = 0;
    for (int trial = 0; trial < 2000; ++trial) {
        double q[2], grad[2];
        random_free_point(pot, 1e-2, q);
        potential_gradient(pot, q, grad);
        const double h = 1e-6;
        double fd[2];
        for (int d = 0; d < 2; ++d) {
            double qp[2] = {q[0], q[1]}, qm[2] = {q[0], q[1]};
            qp[d] += h;
            qm[d] -= h;
            fd[d] = (potential_phi(pot, qp) - potential_phi(pot, qm)) / (2 * h);
        }
        double scale = check_max(hypot(grad[0], grad[1]), 1e-3);
        double error = hypot(grad[0] - fd[0], grad[1] - fd[1]) / scale;
        worst = check_max(worst, error);
    }
    printf("%s: analytic vs central differences at 2000 points: worst relative error %.3g\n", world, worst);
    check(worst < 1e-5, "%s: analytic gradient matches central differences (worst %.3g)", world, worst);
}

static void test_navigation_properties(const potential *pot)
{
    double low = 1, high = 0;
    for (int trial = 0; trial < 5000; ++trial) {
        double q[2];
        random_free_point(pot, 0, q);
        double phi = potential_phi(pot, q);
        low = check_min(low, phi);
        high = check_max(high, phi);
    }
    check(low > 0 && high < 1, "phi in (0, 1) at free points away from the target (min %g, max %g)", low,
          high);
    check(potential_phi(pot, pot->target) == 0, "phi = 0 at the target");
    double near_target[2] = {pot->target[0] + 1e-4, pot->target[1]};
    check(potential_phi(pot, near_target) > 0, "phi > 0 next to the target");

    /* phi -> 1 at every boundary: approach each disc from the free side */
    for (int k = 0; k < pot->n_discs; ++k) {
        const apf_disc *disc = &pot->discs[k];
        bool workspace = pot->has_workspace && k == 0;
        double worst = 1;
        for (int m = 0; m < 36; ++m) {
            double angle = 2 * TEST_PI * m / 36;
            for (double eps = 1e-3; eps >= 1e-9; eps /= 1e3) {
                double r = workspace ? disc->radius - eps : disc->radius + eps;
                double q[2] = {disc->center[0] + r * cos(angle), disc->center[1] + r * sin(angle)};
                if (potential_locate(pot, q) >= 0) continue; /* that point is inside another disc */
                if (eps == 1e-9) worst = check_min(worst, potential_phi(pot, q));
            }
        }
        check(worst > 1 - 1e-3, "phi -> 1 at the boundary of disc %d (smallest phi at distance 1e-9: %.9f)",
              k, worst);
    }
    double outside[2] = {pot->discs[1].center[0], pot->discs[1].center[1]};
    check(potential_phi(pot, outside) == 1, "phi = 1 inside an obstacle");
    double grad[2];
    potential_gradient(pot, outside, grad);
    check(grad[0] == 0 && grad[1] == 0, "zero gradient outside free space");
}

static void test_many_obstacles(void)
{
    /* a large workspace and 50 obstacles: the product of the beta_k is ~1e300..1e400,
     * which overflows a double; the log-space evaluation must stay finite and exact */
    char text[8192];
    int used = snprintf(text, sizeof text,
                        "simulation: { t_end = 1.0; steps = 10; };\n"
                        "potential: { type = \"navigation\"; target = [0.0, 0.0]; kappa = 3.0;\n"
                        "  workspace = { center = [0.0, 0.0]; radius = 2000.0; };\n  obstacles = (");
    for (int k = 0; k < 50; ++k) {
        double angle = 2 * TEST_PI * k / 50;
        used +=
            snprintf(text + used, sizeof text - (size_t)used, "%s{ center = [%.6f, %.6f]; radius = 20.0; }",
                     k ? ", " : " ", 800 * cos(angle), 800 * sin(angle));
    }
    snprintf(text + used, sizeof text - (size_t)used,
             " ); };\nrobots = ( { name = \"A\"; position = [100.0, 0.0]; } );\n");
    apf_params params;
    load_config_text(text, &params);
    potential pot;
    potential_init(&pot, &params);
    int finite = 1, descent = 1;
    for (int trial = 0; trial < 500; ++trial) {
        double q[2], grad[2], direction[2];
        do {
            q[0] = test_uniform(-1900, 1900);
            q[1] = test_uniform(-1900, 1900);
        } while (potential_locate(&pot, q) >= 0 || hypot(q[0], q[1]) > 1990);
        double phi = potential_phi(&pot, q);
        potential_gradient(&pot, q, grad);
        potential_descent(&pot, q, direction);
        if (!(isfinite(phi) && phi > 0 && phi < 1 && isfinite(grad[0]) && isfinite(grad[1]))) finite = 0;
        /* the direction is that of -grad */
        double norm = hypot(grad[0], grad[1]);
        if (norm > 0 && fabs(direction[0] + grad[0] / norm) + fabs(direction[1] + grad[1] / norm) > 1e-12)
            descent = 0;
    }
    check(finite, "50 obstacles: phi in (0, 1) and a finite gradient at 500 random points");
    check(descent, "50 obstacles: the descent direction is -grad / |grad|");
    test_gradient_matches_central_differences(&pot, "50 obstacles");
    potential_destroy(&pot);
    params_destroy(&params);
}

static void test_probe(void)
{
    apf_params params;
    load_config_text(world_text, &params);
    params.gradient = GRADIENT_PROBE;
    params.probe_directions = 360;
    params.probe_radius = 1e-4;
    potential pot;
    potential_init(&pot, &params);
    enum { POINTS = 500 };
    double worst = 0;
    int found = 0;
    for (int trial = 0; trial < POINTS; ++trial) {
        double q[2], grad[2], direction[2];
        random_free_point(&pot, 0.05, q);
        potential_gradient(&pot, q, grad); /* gradient = analytic for GRADIENT_PROBE */
        if (!potential_descent(&pot, q, direction)) continue;
        ++found;
        double cosine = -(direction[0] * grad[0] + direction[1] * grad[1]) / hypot(grad[0], grad[1]);
        double angle = acos(cosine > 1 ? 1 : cosine); /* a NaN cosine stays NaN (fmin would drop it) */
        worst = check_max(worst, angle);
    }
    /* 0.05 or more from every boundary and (almost surely) far from the critical points, phi
     * decreases along some probed direction at every point: a probe that finds none fails */
    check(found == POINTS, "probe finds a descending direction at every point (%d of %d)", found, POINTS);
    /* with a small radius the best of 360 directions is within half a degree of -grad */
    check(found > 0 && worst <= 0.5 * TEST_PI / 180 + 1e-3,
          "probe picks the direction nearest -grad (worst %.3f degrees over %d points)",
          worst * 180 / TEST_PI, found);
    double direction[2];
    check(potential_descent(&pot, pot.target, direction) == 0 && direction[0] == 0 && direction[1] == 0,
          "probe at the target: no descending direction");
    potential_destroy(&pot);
    params_destroy(&params);
}

static void test_quadratic(void)
{
    apf_params params;
    load_config_text("simulation: { t_end = 1.0; steps = 10; };\n"
                     "potential: { type = \"quadratic\"; target = [1.0, 2.0]; };\n"
                     "robots = ( { name = \"A\"; position = [0.0, 0.0]; } );\n",
                     &params);
    potential pot;
    potential_init(&pot, &params);
    double q[2] = {4.0, -2.0}, grad[2];
    potential_gradient(&pot, q, grad);
    check(potential_phi(&pot, q) == 12.5 && grad[0] == 3 && grad[1] == -4, "quadratic phi and gradient");
    potential_destroy(&pot);
    params_destroy(&params);
}

int main(void)
{
    /* the harness: a NaN in a series of errors survives to its tolerance check and fails it */
    double nan_worst = check_max(check_max(0.0, NAN), 1e-9);
    check(isnan(nan_worst) && isnan(check_min(check_min(1.0, NAN), 0.5)) && !(nan_worst <= 1e-5),
          "check_max / check_min keep a NaN");
    apf_params params;
    load_config_text(world_text, &params);
    potential pot;
    potential_init(&pot, &params);
    test_gradient_matches_central_differences(&pot, "5 obstacles");
    test_navigation_properties(&pot);
    potential_destroy(&pot);
    params_destroy(&params);
    test_many_obstacles();
    test_probe();
    test_quadratic();
    return check_report("test_potential");
}

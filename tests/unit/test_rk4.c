/* Unit tests of the hand-written RK4 through the real right-hand side (run on 1 rank):
 * its tableau against the eight conditions of order 4 (and the fused loop's assumption on
 * it), order 4 on a damped oscillator with a known solution, and the 2005 scheme's step
 * coupling converging to the stage coupling as h -> 0. */
#define _POSIX_C_SOURCE 200809L
#include "integrate/dynamics.h"
#include "parallel/exchange.h"
#include "integrate/integrator.h"
#include "integrate/integrator_rk4.h"

#include "check.h"
#include "test_model.h"
#include "test_util.h"

#include <math.h>
#include <string.h>

/* The tableau rk4_classic: b = weight / denominator meets the eight order conditions of
 * order 4 (Butcher; Hairer, Norsett, Wanner I, II.2), c_i = sum_j a_ij, and A is zero off
 * its subdiagonal (the fused stage loop builds each stage from the last derivative). */
static void test_tableau(void)
{
    const rk4_tableau *t = &rk4_classic;
    enum { S = RK4_STAGE_COUNT };
    double b[S], ac[S] = {0}, ac2[S] = {0}, aac[S] = {0};
    for (int i = 0; i < S; ++i) {
        b[i] = t->weight[i] / t->denominator;
        double row = 0;
        for (int j = 0; j < S; ++j) {
            row += t->a[i][j];
            ac[i] += t->a[i][j] * t->c[j];
            ac2[i] += t->a[i][j] * t->c[j] * t->c[j];
            if (j != i - 1) check(t->a[i][j] == 0, "a[%d][%d] = %g: A is zero off its subdiagonal", i, j, t->a[i][j]);
        }
        check(fabs(row - t->c[i]) < 1e-15, "c[%d] = %g = the row sum %g", i, t->c[i], row);
    }
    for (int i = 0; i < S; ++i)
        for (int j = 0; j < S; ++j)
            aac[i] += t->a[i][j] * ac[j];
    double sums[8] = {0};
    for (int i = 0; i < S; ++i) {
        const double c = t->c[i];
        sums[0] += b[i];
        sums[1] += b[i] * c;
        sums[2] += b[i] * c * c;
        sums[3] += b[i] * ac[i];
        sums[4] += b[i] * c * c * c;
        sums[5] += b[i] * c * ac[i];
        sums[6] += b[i] * ac2[i];
        sums[7] += b[i] * aac[i];
    }
    const double expected[8] = {1, 1.0 / 2, 1.0 / 3, 1.0 / 6, 1.0 / 4, 1.0 / 8, 1.0 / 12, 1.0 / 24};
    const char *names[8] = {"sum b", "b.c", "b.c^2", "b.Ac", "b.c^3", "b.(c Ac)", "b.Ac^2", "b.AAc"};
    for (int k = 0; k < 8; ++k)
        check(fabs(sums[k] - expected[k]) < 1e-15, "order condition %s = %.17g, expected %.17g", names[k], sums[k],
              expected[k]);
}

/* Integrates params with the given coupling and step count; final owned state in y
 * (1 rank: every robot, in index order). */
static void integrate(const apf_params *params, int coupling, long steps, double *y)
{
    apf_params p = *params;
    p.coupling = coupling;
    p.steps = steps;
    test_model m;
    diagnostics diag;
    diagnostics_init(&diag);
    if (test_model_open(&m, &p, false, true, &diag) != 0) {
        diagnostics_print(&diag, stderr);
        exit(2);
    }
    diagnostics_destroy(&diag);
    integrator_advance(m.integ, steps, NULL);
    memcpy(y, m.y, (size_t)m.n_values * sizeof *y);
    test_model_close(&m);
}

/* m x'' + c x' + k x = 0 with x(0) = x0, x'(0) = v0 (underdamped). */
static void oscillator(double m, double c, double k, double x0, double v0, double t, double *x, double *v)
{
    double alpha = c / (2 * m), omega = sqrt(k / m - alpha * alpha);
    double a = x0, b = (v0 + alpha * x0) / omega;
    double e = exp(-alpha * t), cs = cos(omega * t), sn = sin(omega * t);
    *x = e * (a * cs + b * sn);
    *v = -alpha * *x + e * omega * (-a * sn + b * cs);
}

static void test_order(void)
{
    apf_params params;
    load_config_text(
        "simulation: { t_end = 5.0; steps = 50; };\n"
        "potential: { type = \"quadratic\"; target = [0.0, 0.0]; };\n"
        "control: { law = \"gradient\"; gain = 4.0; damping = 0.4; };\n"
        "robots = ( { name = \"A\"; position = [1.0, -0.5]; velocity = [0.0, 0.3]; mass = 2.0; } );\n",
        &params);
    double x, vx, yy, vy;
    oscillator(2.0, 0.4, 4.0, 1.0, 0.0, 5.0, &x, &vx);
    oscillator(2.0, 0.4, 4.0, -0.5, 0.3, 5.0, &yy, &vy);
    double previous = 0;
    printf("RK4 on m x'' + c x' + k x = 0 to t = 5:\n");
    for (long steps = 50; steps <= 800; steps *= 2) {
        double y[4];
        integrate(&params, COUPLING_STAGE, steps, y);
        double error = check_max(check_max(fabs(y[0] - x), fabs(y[1] - yy)),
                                 check_max(fabs(y[2] - vx), fabs(y[3] - vy)));
        if (steps > 50) { /* a NaN error fails the ratio check (previous > 0 would skip it) */
            double ratio = previous / error;
            printf("  h = %-8g error %.3e  ratio %.2f\n", 5.0 / (double)steps, error, ratio);
            check(ratio > 14 && ratio < 18, "RK4 error ratio per halving ~16 (h = %g: %.2f)", 5.0 / (double)steps,
                  ratio);
        } else {
            printf("  h = %-8g error %.3e\n", 5.0 / (double)steps, error);
        }
        previous = error;
    }
    params_destroy(&params);
}

static void test_step_converges_to_stage(void)
{
    apf_params params;
    load_config_text("simulation: { t_end = 1.0; steps = 100; };\n"
                     "potential: { type = \"quadratic\"; target = [0.0, 0.0]; };\n"
                     "control: { law = \"gradient\"; gain = 1.0; damping = 3.0; };\n"
                     "formation: { stiffness = 100.0; rest_length = 1.0; };\n"
                     "robots = ( { name = \"A\"; position = [5.0, 5.0]; velocity = [0.5, 0.0]; },\n"
                     "           { name = \"B\"; position = [6.1, 5.0]; },\n"
                     "           { name = \"C\"; position = [5.5, 5.9]; } );\n",
                     &params);
    double previous = 0;
    printf("step coupling vs stage coupling, max state difference at t = 1:\n");
    for (long steps = 250; steps <= 4000; steps *= 2) {
        double stage[12], step[12];
        integrate(&params, COUPLING_STAGE, steps, stage);
        integrate(&params, COUPLING_STEP, steps, step);
        double difference = 0;
        for (int i = 0; i < 12; ++i)
            difference = check_max(difference, fabs(stage[i] - step[i]));
        if (steps > 250) {
            printf("  h = %-8g difference %.3e  ratio %.2f\n", 1.0 / (double)steps, difference,
                   previous / difference);
            check(previous / difference > 1.8,
                  "the step scheme converges to the stage scheme (first order: "
                  "ratio %.2f at h = %g)",
                  previous / difference, 1.0 / (double)steps);
        } else {
            printf("  h = %-8g difference %.3e\n", 1.0 / (double)steps, difference);
        }
        previous = difference;
    }
    check(previous < 1e-2, "step and stage agree to 1e-2 at h = 2.5e-4 (%.3g)", previous);
    params_destroy(&params);
}

int main(int argc, char **argv)
{
    if (exchange_start(&argc, &argv) != 0) return 2;
    test_tableau();
    test_order();
    test_step_converges_to_stage();
    int status = check_report("test_rk4");
    exchange_stop();
    return status;
}

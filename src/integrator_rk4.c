/* Classic fixed-step RK4 (see integrator_rk4.h):
 *   k1 = F(y), k2 = F(y + h/2 k1), k3 = F(y + h/2 k2), k4 = F(y + h k3),
 *   y <- y + h/6 (k1 + 2 k2 + 2 k3 + k4). */
#include "apfsim/integrator_rk4.h"

#include <stdlib.h>
#include <string.h>

int rk4_init(rk4 *rk, int n_values)
{
    memset(rk, 0, sizeof *rk);
    size_t n = n_values > 0 ? (size_t)n_values : 1;
    rk->n = n_values;
    rk->slope = calloc(n, sizeof *rk->slope);
    rk->sum = calloc(n, sizeof *rk->sum);
    rk->stage = calloc(n, sizeof *rk->stage);
    if (!rk->slope || !rk->sum || !rk->stage) {
        rk4_destroy(rk);
        return -1;
    }
    return 0;
}

void rk4_destroy(rk4 *rk)
{
    free(rk->slope);
    free(rk->sum);
    free(rk->stage);
    memset(rk, 0, sizeof *rk);
}

/* F at rk->stage into rk->slope, by the chosen coupling. */
static void evaluate_stage(rk4 *rk, dynamics *dyn, int coupling)
{
    if (coupling == COUPLING_STAGE)
        dynamics_rhs(dyn, rk->stage, rk->slope);
    else
        dynamics_held_derivative(dyn, rk->stage, rk->slope);
}

void rk4_step(rk4 *rk, dynamics *dyn, int coupling, double h, double *y_local)
{
    const int n = rk->n;
    const double half = 0.5 * h;

    /* k1 from the gathered start-of-step states */
    if (coupling == COUPLING_STAGE) {
        dynamics_derivative(dyn, rk->slope);
    } else {
        dynamics_hold(dyn);
        dynamics_held_derivative(dyn, y_local, rk->slope);
    }
    for (int i = 0; i < n; ++i) {
        rk->sum[i] = rk->slope[i];
        rk->stage[i] = y_local[i] + half * rk->slope[i];
    }
    evaluate_stage(rk, dyn, coupling); /* k2 */
    for (int i = 0; i < n; ++i) {
        rk->sum[i] += 2 * rk->slope[i];
        rk->stage[i] = y_local[i] + half * rk->slope[i];
    }
    evaluate_stage(rk, dyn, coupling); /* k3 */
    for (int i = 0; i < n; ++i) {
        rk->sum[i] += 2 * rk->slope[i];
        rk->stage[i] = y_local[i] + h * rk->slope[i];
    }
    evaluate_stage(rk, dyn, coupling); /* k4 */
    const double sixth = h / 6;
    for (int i = 0; i < n; ++i)
        y_local[i] += sixth * (rk->sum[i] + rk->slope[i]);
}

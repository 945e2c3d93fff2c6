/* Classic fixed-step RK4 (see integrator_rk4.h):
 *   k1 = F(y), k2 = F(y + h/2 k1), k3 = F(y + h/2 k2), k4 = F(y + h k3),
 *   y <- y + h/6 (k1 + 2 k2 + 2 k3 + k4).
 * Per step, stage coupling: k1 from the states shared at the end of the last step, each
 * later stage's state built straight in the dynamics' owned states and shared from there
 * (3 exchanges), then y shared (1): 4 exchanges per step. Step coupling: only the last.
 * With the energy budget on, the integrals of the dissipated and the input power are extra
 * states of the same RK4 (dynamics_powers_rk4), from the powers each stage's derivative
 * pass sums: no evaluation of their own. */
#include "integrate/integrator_rk4.h"

#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct rk4 {
    integrator base;
    int n;         /* doubles in the owned state */
    int coupling;  /* coupling_kind */
    double h;      /* the fixed step */
    double *slope; /* k of the current stage (step coupling, else NULL); owned */
    double *sum;   /* k1 + 2 k2 + 2 k3 + k4 so far; owned */
    double *stage; /* the stage state (step coupling, else NULL); owned */
} rk4;

/* F at the stage state (step coupling) into slope; with the energy budget on, the stage's
 * powers into its extra states (stage coupling does both inside dynamics_derivative_rk4). */
static void stage_slope(rk4 *rk, int index, const double *stage)
{
    dynamics_held_derivative(rk->base.dyn, stage, rk->slope);
    if (rk->base.dyn->powers) dynamics_powers_rk4(rk->base.dyn, index, rk->h);
}

/* Stage coupling: each stage's state is built where the exchange reads it (the owned part
 * of the dynamics' states), and each derivative is combined as it is computed. */
static void rk4_step_stage(rk4 *rk)
{
    dynamics *dyn = rk->base.dyn;
    double *y = rk->base.y, *next = dynamics_owned(dyn);
    dynamics_derivative_rk4(dyn, 1, rk->h, y, rk->sum, next); /* k1 from the shared states */
    for (int stage = 2; stage <= 4; ++stage) {
        dynamics_share(dyn, next);
        dynamics_derivative_rk4(dyn, stage, rk->h, y, rk->sum, next);
    }
    dynamics_share(dyn, y);
}

/* Step coupling: u_i - f_i held from the start of the step. */
static void rk4_step_held(rk4 *rk)
{
    dynamics *dyn = rk->base.dyn;
    double *restrict y = rk->base.y;
    double *restrict slope = rk->slope, *restrict sum = rk->sum, *restrict stage = rk->stage;
    const int n = rk->n;
    const double h = rk->h, half = 0.5 * h;

    dynamics_hold(dyn);
    stage_slope(rk, 1, y); /* k1 */
    for (int i = 0; i < n; ++i) {
        sum[i] = slope[i];
        stage[i] = y[i] + half * slope[i];
    }
    stage_slope(rk, 2, stage); /* k2 */
    for (int i = 0; i < n; ++i) {
        sum[i] += 2 * slope[i];
        stage[i] = y[i] + half * slope[i];
    }
    stage_slope(rk, 3, stage); /* k3 */
    for (int i = 0; i < n; ++i) {
        sum[i] += 2 * slope[i];
        stage[i] = y[i] + h * slope[i];
    }
    stage_slope(rk, 4, stage); /* k4 */
    const double sixth = h / 6;
    for (int i = 0; i < n; ++i)
        y[i] += sixth * (sum[i] + slope[i]);
    dynamics_share(dyn, y);
}

static void rk4_step(rk4 *rk)
{
    if (rk->coupling == COUPLING_STAGE)
        rk4_step_stage(rk);
    else
        rk4_step_held(rk);
}

static int rk4_advance(integrator *it, long to_step, diagnostics *diag)
{
    (void)diag; /* fixed steps cannot fail; the time loop checks the states */
    rk4 *rk = (rk4 *)it;
    for (; it->step < to_step; ++it->step)
        rk4_step(rk);
    return 0;
}

static void rk4_get_stats(const integrator *it, integrator_stats *stats)
{
    memset(stats, 0, sizeof *stats);
    stats->steps = it->step;
    stats->rhs_explicit = it->dyn->evaluations;
}

static void rk4_describe(const integrator *it, char *buffer, size_t size)
{
    const rk4 *rk = (const rk4 *)it;
    snprintf(buffer, size, "%ld steps, %ld RHS evaluations (%s coupling)", it->step, it->dyn->evaluations,
             rk->coupling == COUPLING_STAGE ? "stage" : "step");
}

static void rk4_destroy(integrator *it)
{
    rk4 *rk = (rk4 *)it;
    free(rk->slope);
    free(rk->sum);
    free(rk->stage);
    free(rk);
}

/* RK4 carries nothing from step to step but the shared states. */
static int rk4_restart(integrator *it, long step, diagnostics *diag)
{
    (void)diag;
    it->step = step;
    return 0;
}

static const integrator_ops rk4_ops = {"rk4", rk4_advance, rk4_get_stats, rk4_describe, rk4_destroy, rk4_restart};

integrator *rk4_create(const apf_params *params, dynamics *dyn, double *y, diagnostics *diag)
{
    rk4 *rk = calloc(1, sizeof *rk);
    int n = STATE_PER_ROBOT * dyn->n_owned;
    size_t size = n > 0 ? (size_t)n : 1;
    bool held = params->coupling == COUPLING_STEP; /* stage coupling builds its stages in place */
    if (rk) {
        rk->slope = held ? calloc(size, sizeof *rk->slope) : NULL;
        rk->sum = calloc(size, sizeof *rk->sum);
        rk->stage = held ? calloc(size, sizeof *rk->stage) : NULL;
    }
    /* the first share is collective: every rank makes it, even one out of memory */
    dynamics_share(dyn, y);
    if (!rk || !rk->sum || (held && (!rk->slope || !rk->stage))) {
        if (rk) rk4_destroy(&rk->base);
        diagnostics_add(diag, "out of memory creating the RK4 integrator");
        return NULL;
    }
    rk->base = (integrator){&rk4_ops, params, dyn, y, 0, 1, true};
    rk->n = n;
    rk->coupling = params->coupling;
    rk->h = params_step(params);
    return &rk->base;
}

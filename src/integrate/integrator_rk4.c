/* Classic fixed-step RK4 (see integrator_rk4.h), from the tableau rk4_classic:
 *   k1 = F(y), k2 = F(y + h/2 k1), k3 = F(y + h/2 k2), k4 = F(y + h k3),
 *   y <- y + h/6 (k1 + 2 k2 + 2 k3 + k4).
 * The integrator owns its stages: each stage is one derivative pass of the dynamics
 * (dynamics_pass_*), whose per-robot derivatives this file combines at once (a fused loop,
 * no stored slope; the same arithmetic as storing k_s and combining after).
 * Per step, stage coupling: k1 from the states shared at the end of the last step, each
 * later stage's state built straight in the dynamics' owned states and shared from there
 * (3 exchanges), then y shared (1): 4 exchanges per step. Step coupling: only the last.
 * With the energy budget on, the integrals dyn->work are extra states of the same stages,
 * from the powers each stage's derivative pass sums: no evaluation of their own. */
#include "integrate/integrator_rk4.h"
#include "model/space.h"

#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const rk4_tableau rk4_classic = {
    .a = {{0, 0, 0, 0}, {0.5, 0, 0, 0}, {0, 0.5, 0, 0}, {0, 0, 1, 0}},
    .c = {0, 0.5, 0.5, 1},
    .weight = {1, 2, 2, 1},
    .denominator = 6,
};

enum { LAST = RK4_STAGE_COUNT - 1 };
/* rk4.coupling's third value: a 3-D run's stage coupling (rk4_step_space) */
enum { RK4_SPACE = COUPLING_STEP + 1 };

typedef struct rk4 {
    integrator base;
    int n;         /* doubles in the owned state */
    int coupling;  /* coupling_kind, or RK4_SPACE */
    double h;      /* the fixed step */
    double *slope; /* k of the current stage (step coupling, else NULL); owned */
    double *sum;   /* weight . k of the stages so far; owned */
    double *stage; /* the stage state (step coupling, else NULL); owned */
    double work_sum[WORK_TERMS]; /* the same sum for the extra states dyn->work */
} rk4;

/* ------------------------------------------------------------------------------------ */
/* The stages: what stage s (0 .. LAST) does with its derivative k                       */
/* ------------------------------------------------------------------------------------ */

/* Stage s's coefficients for the step h, from the tableau. */
typedef struct stage_use {
    double weight; /* of k in the sum */
    double next;   /* h a[s+1][s]: the next stage's state is y + next k (s < LAST) */
    double end;    /* h / denominator: the step's end is y + end (sum + weight k) (s = LAST) */
} stage_use;

static inline stage_use stage_use_of(int s, double h)
{
    const rk4_tableau *t = &rk4_classic;
    return (stage_use){t->weight[s], s < LAST ? t->a[s + 1][s] * h : 0, h / t->denominator};
}

/* Component k of stage s's derivative at index i into the weighted sum; at the last stage,
 * the step's end into y. */
static inline void weigh(int s, const stage_use *use, size_t i, double k, double *restrict y,
                         double *restrict sum)
{
    if (s == 0)
        sum[i] = use->weight * k;
    else if (s < LAST)
        sum[i] += use->weight * k;
    else
        y[i] += use->end * (sum[i] + use->weight * k);
}

/* ... and before the last stage, the next stage's state into out. */
static inline void combine(int s, const stage_use *use, size_t i, double k, double *restrict y,
                           double *restrict sum, double *restrict out)
{
    weigh(s, use, i, k, y, sum);
    if (s < LAST) out[i] = y[i] + use->next * k;
}

/* The extra states' share of stage s, from the powers of its derivative pass (dyn->power);
 * the first stage's powers are the step's start_power. */
static void work_stage(rk4 *rk, int s)
{
    dynamics *dyn = rk->base.dyn;
    if (s == 0) {
        dyn->start_power[0] = dyn->power[0];
        dyn->start_power[1] = dyn->power[1];
    }
    double rate[WORK_TERMS];
    dynamics_work_rates(dyn->power, rate);
    const stage_use use = stage_use_of(s, rk->h);
    for (int k = 0; k < WORK_TERMS; ++k)
        weigh(s, &use, (size_t)k, rate[k], dyn->work, rk->work_sum);
}

/* ------------------------------------------------------------------------------------ */
/* Stage coupling: one fused pass per stage                                              */
/* ------------------------------------------------------------------------------------ */

/* Stage s's derivative pass at dyn->states, each robot's derivative combined as it is
 * computed; next (the owned part of dyn->states) receives the next stage's state, each
 * robot written after it is read. s and variant are constants where it is inlined (in
 * every one of the stage functions below: always, so that no flag is tested in the loop). */
static inline __attribute__((always_inline)) void fused_stage(dynamics *dyn, int s, unsigned variant, double h,
                                                              double *restrict y, double *restrict sum,
                                                              double *restrict next)
{
    const stage_use use = stage_use_of(s, h);
    dynamics_pass pass = dynamics_pass_begin(dyn);
    dynamics_pass_prepare(&pass, variant);
    const int n = dyn->n_owned;
    for (int l = 0; l < n; ++l) {
        double d[STATE_PER_ROBOT];
        dynamics_pass_robot(&pass, l, variant, d);
        const size_t at = STATE_PER_ROBOT * (size_t)l;
        for (int c = 0; c < STATE_PER_ROBOT; ++c)
            combine(s, &use, at + (size_t)c, d[c], y, sum, next);
    }
    dynamics_pass_end(dyn, &pass);
}

/* One function per stage and pass variant (dynamics_pass_variant: control, powers, limit,
 * goals), each fused_stage with its constants. */
typedef void stage_function(dynamics *dyn, double h, double *restrict y, double *restrict sum, double *restrict next);
#define RK4_STAGE(V, S)                                                                                            \
    static void stage_##V##_##S(dynamics *dyn, double h, double *restrict y, double *restrict sum,                 \
                                double *restrict next)                                                             \
    {                                                                                                              \
        fused_stage(dyn, S, V##u, h, y, sum, next);                                                                \
    }
#define RK4_STAGES(V) RK4_STAGE(V, 0) RK4_STAGE(V, 1) RK4_STAGE(V, 2) RK4_STAGE(V, 3)
RK4_STAGES(0) RK4_STAGES(1) RK4_STAGES(2) RK4_STAGES(3) RK4_STAGES(4) RK4_STAGES(5) RK4_STAGES(6) RK4_STAGES(7)
RK4_STAGES(8) RK4_STAGES(9) RK4_STAGES(10) RK4_STAGES(11) RK4_STAGES(12) RK4_STAGES(13) RK4_STAGES(14) RK4_STAGES(15)
RK4_STAGES(16) RK4_STAGES(17) RK4_STAGES(18) RK4_STAGES(19) RK4_STAGES(20) RK4_STAGES(21) RK4_STAGES(22) RK4_STAGES(23)
RK4_STAGES(24) RK4_STAGES(25) RK4_STAGES(26) RK4_STAGES(27) RK4_STAGES(28) RK4_STAGES(29) RK4_STAGES(30) RK4_STAGES(31)
RK4_STAGES(32) RK4_STAGES(33) RK4_STAGES(34) RK4_STAGES(35) RK4_STAGES(36) RK4_STAGES(37) RK4_STAGES(38) RK4_STAGES(39)
RK4_STAGES(40) RK4_STAGES(41) RK4_STAGES(42) RK4_STAGES(43) RK4_STAGES(44) RK4_STAGES(45) RK4_STAGES(46) RK4_STAGES(47)
RK4_STAGES(48) RK4_STAGES(49) RK4_STAGES(50) RK4_STAGES(51) RK4_STAGES(52) RK4_STAGES(53) RK4_STAGES(54) RK4_STAGES(55)
RK4_STAGES(56) RK4_STAGES(57) RK4_STAGES(58) RK4_STAGES(59) RK4_STAGES(60) RK4_STAGES(61) RK4_STAGES(62) RK4_STAGES(63)
#define RK4_ROW(V) {stage_##V##_0, stage_##V##_1, stage_##V##_2, stage_##V##_3}
static stage_function *const stage_functions[PASS_VARIANTS][RK4_STAGE_COUNT] = {
    RK4_ROW(0), RK4_ROW(1), RK4_ROW(2), RK4_ROW(3), RK4_ROW(4), RK4_ROW(5), RK4_ROW(6), RK4_ROW(7),
    RK4_ROW(8), RK4_ROW(9), RK4_ROW(10), RK4_ROW(11), RK4_ROW(12), RK4_ROW(13), RK4_ROW(14), RK4_ROW(15),
    RK4_ROW(16), RK4_ROW(17), RK4_ROW(18), RK4_ROW(19), RK4_ROW(20), RK4_ROW(21), RK4_ROW(22), RK4_ROW(23),
    RK4_ROW(24), RK4_ROW(25), RK4_ROW(26), RK4_ROW(27), RK4_ROW(28), RK4_ROW(29), RK4_ROW(30), RK4_ROW(31),
    RK4_ROW(32), RK4_ROW(33), RK4_ROW(34), RK4_ROW(35), RK4_ROW(36), RK4_ROW(37), RK4_ROW(38), RK4_ROW(39),
    RK4_ROW(40), RK4_ROW(41), RK4_ROW(42), RK4_ROW(43), RK4_ROW(44), RK4_ROW(45), RK4_ROW(46), RK4_ROW(47),
    RK4_ROW(48), RK4_ROW(49), RK4_ROW(50), RK4_ROW(51), RK4_ROW(52), RK4_ROW(53), RK4_ROW(54), RK4_ROW(55),
    RK4_ROW(56), RK4_ROW(57), RK4_ROW(58), RK4_ROW(59), RK4_ROW(60), RK4_ROW(61), RK4_ROW(62), RK4_ROW(63)};
#undef RK4_ROW
#undef RK4_STAGES
#undef RK4_STAGE

static void combine_slope(rk4 *rk, int s, double *out);
static void space_stage(rk4 *rk, int s);

/* Stage s from dyn->states: its variant's specialized pass (the double integrator), or the
 * kinematic models' pass into the slope, then combined (dynamics_model.c). */
static void stage_pass(rk4 *rk, int s)
{
    dynamics *dyn = rk->base.dyn;
    if (dyn->controller) /* the plugin's time: the stage's node */
        dyn->time = params_time(rk->base.params, rk->base.step) + rk4_classic.c[s] * rk->h;
    if (dyn->general_pass && !rk->slope) { /* the 3-D double integrator, in blocks */
        space_stage(rk, s);
        if (dyn->powers) work_stage(rk, s);
        return;
    }
    if (dyn->general_pass) {
        dynamics_general_derivative(dyn, rk->slope);
        if (dyn->powers) work_stage(rk, s);
        combine_slope(rk, s, dynamics_owned_any(dyn));
        return;
    }
    stage_functions[dynamics_pass_variant(dyn)][s](dyn, rk->h, rk->base.y, rk->sum, dynamics_owned(dyn));
    if (dyn->powers) work_stage(rk, s);
}

/* Each stage's state is built where the exchange reads it (the owned part of the
 * dynamics' states). */
static void rk4_step_stage(rk4 *rk)
{
    dynamics *dyn = rk->base.dyn;
    stage_pass(rk, 0); /* k1 from the shared states */
    for (int s = 1; s < RK4_STAGE_COUNT; ++s) {
        dynamics_share(dyn, dynamics_owned(dyn));
        stage_pass(rk, s);
    }
    dynamics_share(dyn, rk->base.y);
    if (dyn->controller) dyn->time = params_time(rk->base.params, rk->base.step + 1);
}

/* rk4_step_stage of a 3-D run (its stage states 6 doubles a robot). */
static void rk4_step_space(rk4 *rk)
{
    dynamics *dyn = rk->base.dyn;
    stage_pass(rk, 0);
    for (int s = 1; s < RK4_STAGE_COUNT; ++s) {
        dynamics_share(dyn, dynamics_owned_any(dyn));
        stage_pass(rk, s);
    }
    dynamics_share(dyn, rk->base.y);
    if (dyn->controller) dyn->time = params_time(rk->base.params, rk->base.step + 1);
}

/* ------------------------------------------------------------------------------------ */
/* Step coupling: u_i - f_i held from the start of the step                              */
/* ------------------------------------------------------------------------------------ */

static inline void combine_all(int s, double h, int n, const double *restrict k, double *restrict y,
                               double *restrict sum, double *restrict out)
{
    const stage_use use = stage_use_of(s, h);
    for (int i = 0; i < n; ++i)
        combine(s, &use, (size_t)i, k[i], y, sum, out);
}

/* Stage s's slope combined: into the sum, the next stage's state into out. */
static void combine_slope(rk4 *rk, int s, double *out)
{
    switch (s) { /* one specialized loop per stage */
    case 0: combine_all(0, rk->h, rk->n, rk->slope, rk->base.y, rk->sum, out); break;
    case 1: combine_all(1, rk->h, rk->n, rk->slope, rk->base.y, rk->sum, out); break;
    case 2: combine_all(2, rk->h, rk->n, rk->slope, rk->base.y, rk->sum, out); break;
    default: combine_all(LAST, rk->h, rk->n, rk->slope, rk->base.y, rk->sum, out); break;
    }
}

/* n doubles of stage s's derivative k combined (a block's, at its offset). */
static void combine_block(int s, double h, int n, const double *k, double *y, double *sum, double *out)
{
    switch (s) { /* one specialized loop per stage */
    case 0: combine_all(0, h, n, k, y, sum, out); break;
    case 1: combine_all(1, h, n, k, y, sum, out); break;
    case 2: combine_all(2, h, n, k, y, sum, out); break;
    default: combine_all(LAST, h, n, k, y, sum, out); break;
    }
}

/* A 3-D stage in blocks of robots (dynamics_space_pass_*): each block's derivatives, in a
 * buffer that stays in cache, combined at once; the next stage's state written in the
 * owned states after the block read them. The same arithmetic as combine_slope's. */
enum { SPACE_BLOCK_ROBOTS = 64 };
static void space_stage(rk4 *rk, int s)
{
    dynamics *dyn = rk->base.dyn;
    double block[SPACE_BLOCK_ROBOTS * SPACE_STATE];
    double *out = dynamics_owned_any(dyn);
    dynamics_space_pass pass;
    dynamics_space_pass_begin(dyn, &pass);
    for (int first = 0; first < dyn->n_owned; first += SPACE_BLOCK_ROBOTS) {
        int count = dyn->n_owned - first < SPACE_BLOCK_ROBOTS ? dyn->n_owned - first : SPACE_BLOCK_ROBOTS;
        dynamics_space_pass_block(dyn, &pass, first, count, block);
        size_t at = SPACE_STATE * (size_t)first;
        combine_block(s, rk->h, SPACE_STATE * count, block, rk->base.y + at, rk->sum + at, out + at);
    }
    dynamics_space_pass_end(dyn, &pass);
}

/* Stage s at the stage state `from`: the held derivative into slope, then combined. */
static void held_stage(rk4 *rk, int s, const double *from)
{
    dynamics *dyn = rk->base.dyn;
    dynamics_held_derivative(dyn, from, rk->slope);
    if (dyn->powers) work_stage(rk, s);
    combine_slope(rk, s, rk->stage);
}

static void rk4_step_held(rk4 *rk)
{
    dynamics *dyn = rk->base.dyn;
    dynamics_hold(dyn);
    held_stage(rk, 0, rk->base.y); /* k1 */
    for (int s = 1; s < RK4_STAGE_COUNT; ++s)
        held_stage(rk, s, rk->stage);
    dynamics_share(dyn, rk->base.y);
}

static void rk4_step(rk4 *rk)
{
    if (rk->coupling == COUPLING_STAGE)
        rk4_step_stage(rk);
    else if (rk->coupling == COUPLING_STEP)
        rk4_step_held(rk);
    else
        rk4_step_space(rk);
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
             rk->coupling == COUPLING_STEP ? "step" : "stage");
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
    int n = dyn->stride * dyn->n_owned;
    size_t size = n > 0 ? (size_t)n : 1;
    bool held = params->coupling == COUPLING_STEP; /* stage coupling builds its stages in place */
    /* a kinematic model's or the 3-D single integrator's pass stores its slope; the 3-D
     * double integrator's combines its blocks (space_stage) */
    bool sloped = held || (dyn->general_pass && !(dyn->dimension == 3 && dynamics_space_blocks(dyn)));
    if (rk) {
        rk->slope = sloped ? calloc(size, sizeof *rk->slope) : NULL;
        rk->sum = calloc(size, sizeof *rk->sum);
        rk->stage = held ? calloc(size, sizeof *rk->stage) : NULL;
    }
    /* the first share is collective: every rank makes it, even one out of memory */
    dynamics_share(dyn, y);
    if (!rk || !rk->sum || (sloped && !rk->slope) || (held && !rk->stage)) {
        if (rk) rk4_destroy(&rk->base);
        diagnostics_add(diag, "out of memory creating the RK4 integrator");
        return NULL;
    }
    rk->base = (integrator){&rk4_ops, params, dyn, y, 0, 1, true};
    rk->n = n;
    /* 3-D stage coupling: its own loop (6 doubles a robot); the step coupling's is any dimension's */
    rk->coupling = dyn->dimension == 3 && params->coupling == COUPLING_STAGE ? RK4_SPACE : params->coupling;
    rk->h = params_step(params);
    return &rk->base;
}

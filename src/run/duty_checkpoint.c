/* The checkpoint duty: DIR/checkpoint.bin every simulation.checkpoint_every steps, and
 * the checkpoint write itself, which a clean stop makes too (format and guarantees:
 * docs/output.md, "Checkpoints and restarts"). */
#include "run/duties.h"

#include <stdio.h>
#include <string.h>

/* Collective. Every file gets its rows up to step n, then every rank writes its share of
 * the checkpoint of step n (after that step's rows, before its advance). Returns 0, or 1 after a failure
 * reported by one rank (its message is that rank's stop_reason). */
int sim_write_checkpoint(sim *s, long n)
{
    const apf_params *p = &s->params;
    diagnostics diag;
    diagnostics_init(&diag);
    bool flushed = output_flush(&s->out) == 0;
    if (s->params.diagnostics) budget_flush(&s->bud);
    if (!exchange_all_ok(s->comm, flushed)) { /* the message comes with the end of the run's */
        diagnostics_destroy(&diag);
        return 1;
    }
    checkpoint ck = {.step = n, .t = params_time(p, n), .n_robots = p->n_robots, .rows = s->out.rows_written,
                     .budget_rows = s->params.diagnostics ? s->bud.rows : 0, .n_ranks = s->size,
                     .blob_doubles = s->params.diagnostics ? BUDGET_STATE : 0};
    sim_metrics m = s->metrics;
    exchange_max_with(s->comm, &m.max_edge_error, m.max_edge_error_at, 2);
    exchange_min_with(s->comm, &m.min_obstacle_clearance, m.min_obstacle_clearance_at, 2);
    exchange_min_with(s->comm, &m.min_workspace_clearance, m.min_workspace_clearance_at, 2);
    ck.metrics[0] = m.max_edge_error;
    ck.metrics[1] = m.min_obstacle_clearance;
    ck.metrics[2] = m.min_workspace_clearance;
    memcpy(ck.metrics_at[0], m.max_edge_error_at, sizeof ck.metrics_at[0]);
    memcpy(ck.metrics_at[1], m.min_obstacle_clearance_at, sizeof ck.metrics_at[1]);
    memcpy(ck.metrics_at[2], m.min_workspace_clearance_at, sizeof ck.metrics_at[2]);
    integrator_stats st;
    integrator_get_stats(s->integ, &st);
    long stats[CHECKPOINT_STATS] = {st.steps, st.rhs_explicit, st.rhs_implicit, st.error_test_failures,
                                    st.nonlinear_iterations, st.linear_iterations};
    memcpy(ck.stats, stats, sizeof stats);

    /* every rank writes its owned robots' states (local order = increasing global index)
     * and its budget state into the one file: nothing is gathered */
    double blob[BUDGET_STATE] = {0};
    if (s->params.diagnostics) budget_save(&s->bud, blob);
    checkpoint_share share = {.count = s->pt.n_owned, .global = s->pt.global + s->pt.offset, .states = s->y,
                              .blob = blob};
    int status = checkpoint_write(s->comm, p, &ck, &share, &diag);
    int failing = exchange_first_failure(s->comm, status == 0);
    if (failing >= 0 && s->rank == failing) {
        diagnostics_print(&diag, stderr);
        fflush(stderr);
        snprintf(s->stop_reason, sizeof s->stop_reason, "%s",
                 diag.count > 0 ? diag.messages[0] : "writing the checkpoint failed");
    }
    if (failing < 0) s->checkpointed = true;
    diagnostics_destroy(&diag);
    return failing >= 0;
}

static int checkpoint_call(sim *s, void *state, sim_point point, long step)
{
    (void)state;
    (void)point;
    long every = s->params.checkpoint_every;
    if (step % every != 0 || step == s->start_step) return 0;
    return sim_write_checkpoint(s, step);
}

static const sim_hook checkpoint_hook = {
    .name = "checkpoints",
    .points = SIM_POINT(SIM_BEFORE_ADVANCE),
    .call = checkpoint_call,
};

int duty_checkpoint_register(sim *s) { return sim_add_hook(s, &checkpoint_hook, NULL); }

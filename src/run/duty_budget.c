/* The energy-budget duty (analysis/budget.h): the dissipated energy and the input work are
 * extra states of the integrator (no work of this duty's per step but a copy after each
 * advance); on output rows the energy is evaluated, reduced over the ranks and written to
 * DIR/diagnostics.dat; counted as checks. */
#include "run/duties.h"

static int budget_call(sim *s, void *state, sim_point point, long step)
{
    (void)state;
    switch (point) {
    case SIM_AT_ROW:
        if (s->repeating_look) return 0; /* written before the checkpoint */
        timers_start(&s->time, TIMER_CHECK);
        budget_row(&s->bud, params_time(&s->params, step));
        timers_stop(&s->time, TIMER_CHECK);
        return 0;
    case SIM_AFTER_ADVANCE:
        budget_step(&s->bud);
        return 0;
    default: /* SIM_AT_END */
        timers_start(&s->time, TIMER_OUTPUT);
        budget_close(&s->bud);
        timers_stop(&s->time, TIMER_OUTPUT);
        s->time.calls[TIMER_OUTPUT]--; /* calls count rows, not the close */
        return 0;
    }
}

static int budget_flush_call(sim *s, void *state)
{
    (void)state;
    budget_flush(&s->bud);
    return 0; /* a failure comes with budget_write_error */
}

static const char *budget_write_error(const sim *s, void *state)
{
    (void)state;
    return budget_failed(&s->bud) ? budget_error(&s->bud) : NULL;
}

static const sim_hook budget_hook = {
    .name = "energy budget",
    .points = SIM_POINT(SIM_AT_ROW) | SIM_POINT(SIM_AFTER_ADVANCE) | SIM_POINT(SIM_AT_END),
    .call = budget_call,
    .flush = budget_flush_call,
    .write_error = budget_write_error,
};

int duty_budget_register(sim *s) { return sim_add_hook(s, &budget_hook, NULL); }

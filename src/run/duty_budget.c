/* The energy-budget duty (analysis/budget.h): a sample at every look, reduced over the
 * ranks and written to DIR/diagnostics.dat on output rows; counted as checks. */
#include "run/duties.h"

static int budget_call(sim *s, void *state, sim_point point, long step)
{
    (void)state;
    if (point == SIM_AT_END) {
        timers_start(&s->time, TIMER_OUTPUT);
        budget_close(&s->bud);
        timers_stop(&s->time, TIMER_OUTPUT);
        s->time.calls[TIMER_OUTPUT]--; /* calls count rows, not the close */
        return 0;
    }
    if (s->repeating_look) return 0; /* sampled before the checkpoint */
    const apf_params *p = &s->params;
    timers_start(&s->time, TIMER_CHECK);
    budget_sample(&s->bud, s->dyn.states, params_time(p, step), sim_is_row(p, step));
    timers_stop(&s->time, TIMER_CHECK);
    return 0;
}

static const char *budget_write_error(const sim *s, void *state)
{
    (void)state;
    return budget_failed(&s->bud) ? budget_error(&s->bud) : NULL;
}

static const sim_hook budget_hook = {
    .name = "energy budget",
    .points = SIM_POINT(SIM_AT_STEP) | SIM_POINT(SIM_AT_END),
    .call = budget_call,
    .write_error = budget_write_error,
};

int duty_budget_register(sim *s) { return sim_add_hook(s, &budget_hook, NULL); }

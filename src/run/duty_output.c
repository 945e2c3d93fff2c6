/* The output duty: the rows of the owned robots (text, HDF5 or none, output.h) on every
 * output row, and the files closed at the end. */
#include "run/duties.h"

static int output_call(sim *s, void *state, sim_point point, long step)
{
    (void)state;
    if (point == SIM_AT_END) {
        timers_start(&s->time, TIMER_OUTPUT);
        output_close(&s->out);
        timers_stop(&s->time, TIMER_OUTPUT);
        s->time.calls[TIMER_OUTPUT]--; /* calls count rows, not the close */
        return 0;
    }
    if (s->repeating_look) return 0; /* written before the checkpoint */
    timers_start(&s->time, TIMER_OUTPUT);
    output_rows(&s->out, params_time(&s->params, step), s->y);
    timers_stop(&s->time, TIMER_OUTPUT);
    return 0;
}

static int output_flush_call(sim *s, void *state)
{
    (void)state;
    return output_flush(&s->out);
}

static const char *output_write_error(const sim *s, void *state)
{
    (void)state;
    return s->out.failed ? s->out.error : NULL;
}

static const sim_hook output_hook = {
    .name = "output",
    .points = SIM_POINT(SIM_AT_ROW) | SIM_POINT(SIM_AT_END),
    .call = output_call,
    .flush = output_flush_call,
    .write_error = output_write_error,
};

int duty_output_register(sim *s) { return sim_add_hook(s, &output_hook, NULL); }

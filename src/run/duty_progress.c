/* The progress duty: rank 0's line on stderr every twentieth of the run, on runs longer
 * than a second (a live line on a terminal, one line each otherwise). */
#include "run/duties.h"

#include "base/diagnostics.h"
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

typedef struct progress {
    bool live;
    double started;
    long next_step;
} progress;

static int progress_call(sim *s, void *state, sim_point point, long step)
{
    progress *pr = state;
    if (point == SIM_AT_START) {
        pr->started = timers_now();
        pr->next_step = step;
        return 0;
    }
    if (point == SIM_AT_END) {
        if (pr->live && timers_now() - pr->started >= 1.0) fputc('\n', diagnostics_stream());
        return 0;
    }
    step = s->integ->step; /* the step reached by the advance */
    if (step < pr->next_step) return 0;
    long total = s->params.steps;
    double elapsed = timers_now() - pr->started;
    pr->next_step = step + (total / 20 > 0 ? total / 20 : 1);
    if (elapsed < 1.0) return 0; /* short runs stay silent */
    double fraction = (double)step / (double)total;
    double left = fraction > 0 ? elapsed * (1 - fraction) / fraction : 0;
    fprintf(diagnostics_stream(), "%sapfsim: %3.0f%%  t = %-10.6g  %.1f s elapsed, about %.1f s left%s", pr->live ? "\r" : "",
            100 * fraction, params_time(&s->params, step), elapsed, left, pr->live ? "   " : "\n");
    fflush(diagnostics_stream());
    return 0;
}

static const sim_hook progress_hook = {
    .name = "progress",
    .points = SIM_POINT(SIM_AT_START) | SIM_POINT(SIM_AFTER_ADVANCE) | SIM_POINT(SIM_AT_END),
    .call = progress_call,
    .destroy = free,
};

int duty_progress_register(sim *s)
{
    progress *pr = calloc(1, sizeof *pr);
    if (!pr) return -1;
    pr->live = isatty(STDERR_FILENO) != 0;
    if (sim_add_hook(s, &progress_hook, pr) != 0) {
        free(pr);
        return -1;
    }
    return 0;
}

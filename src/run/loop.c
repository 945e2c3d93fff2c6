/* The time loop (see loop.h and hooks.h): at each look the duties of the step, of the row
 * and of the agreement, then the integrator's advance; the loop names no duty. */
#include "run/loop.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

int sim_add_hook(sim *s, const sim_hook *hook, void *state) { return hooks_add(&s->hooks, hook, state); }

bool sim_is_row(const apf_params *p, long step) { return step % p->output_every == 0 || step == p->steps; }

const char *sim_write_error(const sim *s) { return hooks_write_error(&s->hooks, s); }

int sim_flush(sim *s) { return hooks_flush(&s->hooks, s); }

/* Looks between stop agreements: each costs one small reduction, so the small runs (fast
 * steps) agree every few ms of work and the large ones every step. */
static long agreement_interval(apf_index n_robots)
{
    apf_index looks = 65536 / (n_robots > 0 ? n_robots : 1);
    return looks < 1 ? 1 : looks > 64 ? 64 : (long)looks;
}

void sim_fail(sim *s, apf_failure kind, const char *format, ...)
{
    va_list args;
    va_start(args, format);
    vsnprintf(s->end.reason, sizeof s->end.reason, format, args);
    va_end(args);
    s->end.failure = kind;
}

/* The integrator's advance from step n to the next look; on a failure its messages are
 * printed and become this rank's reason (kind "failed"). Returns 0 or 1, the same on
 * every rank. */
static int advance(sim *s, long n)
{
    const long steps = s->params.steps, next = n + s->integ->interval < steps ? n + s->integ->interval : steps;
    diagnostics diag;
    diagnostics_init(&diag);
    timers_start(&s->time, TIMER_COMPUTE);
    int advanced = integrator_advance(s->integ, next, &diag);
    timers_stop(&s->time, TIMER_COMPUTE);
    if (diag.count > 0) {
        diagnostics_print(&diag, stderr);
        fflush(stderr);
    }
    char *reason = s->end.reason;
    for (int k = 0; advanced != 0 && k < diag.count; ++k) /* the messages, one a line */
        snprintf(reason + strlen(reason), sizeof s->end.reason - strlen(reason), "%s%s", k ? "\n" : "",
                 diag.messages[k]);
    if (advanced != 0) s->end.failure = APF_FAIL_OTHER;
    diagnostics_destroy(&diag);
    return advanced != 0;
}

/* After the loop: the first write failure is reported once, by the lowest rank that has
 * one, and fails the run; the run's reason and kind are then the lowest rank's that holds
 * one (the failure's finder), shared with every rank. */
static int settle(sim *s, int status)
{
    const char *error = sim_write_error(s);
    int failing = exchange_first_failure(s->comm, error == NULL);
    if (failing >= 0) {
        const char *dir = s->params.output_dir;
        if (s->rank == failing) {
            fprintf(stderr, "apfsim: error: writing the output files in %s failed: %s\n", dir, error);
            fflush(stderr);
        }
        /* the first failure is the run's reason */
        if ((status == 0 || s->stopped_on_write) && s->rank == failing)
            sim_fail(s, APF_FAIL_OTHER, "writing the output files in %s failed: %s", dir, error);
        status = 1;
    }
    if (status == 0) sim_fail(s, APF_OK, "completed");
    if (status == 1) { /* a clean stop's reason is already everywhere */
        int from = exchange_first_failure(s->comm, s->end.reason[0] == '\0');
        if (from < 0) from = 0;
        if (s->rank == from && !s->end.reason[0]) sim_fail(s, APF_FAIL_OTHER, "failed");
        exchange_share_text(s->comm, from, s->end.reason, sizeof s->end.reason);
        s->end.failure = (apf_failure)exchange_max(s->comm, s->rank == from ? (double)s->end.failure : -1.0);
    }
    return status;
}

/* The loop: at each look the duties of the step (and of the row, and of the agreement),
 * then the advance; every duty is a hook (hooks.h). The exchanges inside the steps are
 * timed on their own; compute is the rest. */
/* The loop's share of the exchanges and of the integrator's evaluations, in the timers
 * (compute is the advance less the exchanges inside it). */
static void account(sim *s, const exchange_counters *before, const integrator_stats *initial)
{
    exchange_counters after;
    exchange_get_counters(s->ex, &after);
    s->loop_counters = (exchange_counters){after.calls - before->calls, after.seconds - before->seconds,
                                           after.bytes_sent - before->bytes_sent};
    s->time.elapsed[TIMER_EXCHANGE] = s->loop_counters.seconds;
    s->time.calls[TIMER_EXCHANGE] = s->loop_counters.calls;
    s->time.elapsed[TIMER_COMPUTE] -= s->loop_counters.seconds;
    integrator_stats final;
    integrator_get_stats(s->integ, &final);
    s->time.calls[TIMER_COMPUTE] =
        final.rhs_explicit + final.rhs_implicit - initial->rhs_explicit - initial->rhs_implicit;
}

int sim_run(sim *s)
{
    const apf_params *p = &s->params;
    const long agree_every = agreement_interval(p->n_robots);
    exchange_counters before;
    exchange_get_counters(s->ex, &before);
    integrator_stats initial;
    integrator_get_stats(s->integ, &initial);
    s->end = (sim_end){.failure = APF_OK}; /* set by a failure, on the rank that found it */

    timers_start(&s->time, TIMER_TOTAL);
    long n = s->start_step;
    s->repeating_look = s->restarting; /* a restart's first look was made before its checkpoint */
    int status = hooks_call(&s->hooks, s, SIM_AT_START, n);
    for (long looks = 1; status == 0; ++looks) {
        status = hooks_call(&s->hooks, s, SIM_AT_STEP, n);
        if (status == 0 && sim_is_row(p, n)) status = hooks_call(&s->hooks, s, SIM_AT_ROW, n);
        s->repeating_look = false;
        if (status != 0 || n == p->steps) break;
        if (looks % agree_every == 0) status = hooks_call(&s->hooks, s, SIM_AT_AGREE, n);
        if (status == 0) status = hooks_call(&s->hooks, s, SIM_BEFORE_ADVANCE, n);
        if (status != 0) break;
        status = advance(s, n);
        hooks_call(&s->hooks, s, SIM_AFTER_ADVANCE, n);
        n = s->integ->step;
    }
    timers_stop(&s->time, TIMER_TOTAL);
    hooks_call(&s->hooks, s, SIM_AT_END, n);

    account(s, &before, &initial);
    s->end.exit_status = status = settle(s, status);
    if (hooks_call(&s->hooks, s, SIM_AT_FINISH, n) != 0) status = 1;
    return status;
}

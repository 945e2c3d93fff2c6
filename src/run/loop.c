/* The time loop (see loop.h and hooks.h): at each look the duties of the step, of the row
 * and of the agreement, then the integrator's advance; the loop names no duty. */
#include "run/loop.h"

#include "base/diagnostics.h"
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

int sim_add_hook(sim *s, const sim_hook *hook, void *state)
{
    if (hooks_add(&s->hooks, hook, state) != 0) return -1;
    /* added after sim_build (a program's own duty): its files are opened now */
    bool late = s->built >= SIM_BUILT_ALL && (hook->points & SIM_POINT(SIM_AT_OPEN));
    return late && !exchange_all_ok(s->comm, hook->call(s, state, SIM_AT_OPEN, s->start_step) == 0) ? -1 : 0;
}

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

/* The integrator's advance from step n to the next look (until at most); on a failure its messages are
 * printed and become this rank's reason (kind "failed"). Returns 0 or 1, the same on
 * every rank. */
static int advance(sim *s, long n, long until)
{
    const long next = n + s->integ->interval < until ? n + s->integ->interval : until;
    diagnostics diag;
    diagnostics_init(&diag);
    timers_start(&s->time, TIMER_COMPUTE);
    int advanced = integrator_advance(s->integ, next, &diag);
    timers_stop(&s->time, TIMER_COMPUTE);
    if (diag.count > 0) {
        diagnostics_print(&diag, diagnostics_stream());
        fflush(diagnostics_stream());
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
            fprintf(diagnostics_stream(), "apfsim: error: writing the output files in %s failed: %s\n", dir, error);
            fflush(diagnostics_stream());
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

int sim_begin(sim *s)
{
    sim_loop *l = &s->loop;
    *l = (sim_loop){.begun = true, .n = s->start_step};
    exchange_get_counters(s->ex, &l->before);
    integrator_get_stats(s->integ, &l->initial);
    s->end = (sim_end){.failure = APF_OK}; /* set by a failure, on the rank that found it */
    s->repeating_look = s->restarting; /* a restart's first look was made before its checkpoint */
    timers_start(&s->time, TIMER_TOTAL);
    l->status = hooks_call(&s->hooks, s, SIM_AT_START, l->n);
    timers_stop(&s->time, TIMER_TOTAL);
    s->time.calls[TIMER_TOTAL]--; /* calls count sim_advance_to's */
    return l->status;
}

bool sim_loop_ended(const sim *s)
{
    return s->loop.finished || s->loop.status != 0 || (s->loop.looked && s->loop.n == s->params.steps);
}

int sim_advance_to(sim *s, long step)
{
    const apf_params *p = &s->params;
    sim_loop *l = &s->loop;
    const long agree_every = agreement_interval(p->n_robots), until = step < p->steps ? step : p->steps;
    if (!l->begun || l->finished) return l->status != 0 ? l->status : 1;
    timers_start(&s->time, TIMER_TOTAL);
    while (l->status == 0) {
        if (!l->looked) {
            l->status = hooks_call(&s->hooks, s, SIM_AT_STEP, l->n);
            if (l->status == 0 && sim_is_row(p, l->n)) l->status = hooks_call(&s->hooks, s, SIM_AT_ROW, l->n);
            s->repeating_look = false;
            l->looked = true;
            l->looks++;
        }
        if (l->status != 0 || l->n >= until) break;
        if (l->looks % agree_every == 0) l->status = hooks_call(&s->hooks, s, SIM_AT_AGREE, l->n);
        if (l->status == 0) l->status = hooks_call(&s->hooks, s, SIM_BEFORE_ADVANCE, l->n);
        if (l->status != 0) break;
        l->status = advance(s, l->n, until);
        hooks_call(&s->hooks, s, SIM_AFTER_ADVANCE, l->n);
        l->n = s->integ->step;
        l->looked = false;
    }
    timers_stop(&s->time, TIMER_TOTAL);
    return l->status;
}

int sim_finish(sim *s)
{
    sim_loop *l = &s->loop;
    if (!l->begun || l->finished) return s->end.exit_status;
    l->finished = true;
    hooks_call(&s->hooks, s, SIM_AT_END, l->n);
    account(s, &l->before, &l->initial);
    int status = s->end.exit_status = settle(s, l->status);
    if (hooks_call(&s->hooks, s, SIM_AT_FINISH, l->n) != 0) status = 1;
    return status;
}

int sim_run(sim *s)
{
    if (sim_begin(s) == 0) sim_advance_to(s, s->params.steps);
    return sim_finish(s);
}

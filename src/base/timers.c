/* Wall-clock timers (see timers.h). */
#define _POSIX_C_SOURCE 200809L
#include "base/timers.h"

#include <string.h>
#include <time.h>

const char *const timer_names[TIMER_COUNT] = {"total", "  compute", "  exchange", "  checks", "  output"};

double timers_now(void)
{
    struct timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    return (double)now.tv_sec + 1e-9 * (double)now.tv_nsec;
}

void timers_reset(timers *t) { memset(t, 0, sizeof *t); }
void timers_start(timers *t, timer_id id) { t->start[id] = timers_now(); }
void timers_stop(timers *t, timer_id id)
{
    t->elapsed[id] += timers_now() - t->start[id];
    t->calls[id]++;
}

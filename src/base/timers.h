/* Wall-clock timers of the phases of a run, in the manner of CoMD's performanceTimers:
 * an enum, a name table that shows the hierarchy, time and calls summed over the run,
 * and their spread over ranks (min / avg / max) in the summary (run/duty_summary.c). */
#ifndef APFSIM_TIMERS_H
#define APFSIM_TIMERS_H

typedef enum {
    TIMER_TOTAL,    /* the whole time loop */
    TIMER_COMPUTE,  /*   integrator steps, less the exchanges inside them (calls: RHS evaluations) */
    TIMER_EXCHANGE, /*   sharing robot states between ranks (calls: exchanges) */
    TIMER_CHECK,    /*   free-space checks, their agreement, formation metrics (calls: steps checked) */
    TIMER_OUTPUT,   /*   keeping and writing rows (calls: rows) */
    TIMER_COUNT
} timer_id;

extern const char *const timer_names[TIMER_COUNT];

typedef struct timers {
    double start[TIMER_COUNT];
    double elapsed[TIMER_COUNT];
    long calls[TIMER_COUNT];
} timers;

/* Monotonic wall clock, seconds. */
double timers_now(void);
void timers_reset(timers *t);
void timers_start(timers *t, timer_id id);
/* Adds the time since timers_start and one call. */
void timers_stop(timers *t, timer_id id);

#endif

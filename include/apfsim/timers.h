/* Wall-clock timers of the phases of a run, summed over the run; their spread over
 * ranks is reported at the end (sim.c). */
#ifndef APFSIM_TIMERS_H
#define APFSIM_TIMERS_H

typedef enum {
    TIMER_TOTAL,  /* the whole time loop */
    TIMER_STEP,   /*   integrator steps (forces and exchanges inside) */
    TIMER_CHECK,  /*   free-space checks and formation metrics */
    TIMER_OUTPUT, /*   writing rows */
    TIMER_COUNT
} timer_id;

extern const char *const timer_names[TIMER_COUNT];

typedef struct timers {
    double start[TIMER_COUNT];
    double elapsed[TIMER_COUNT];
} timers;

/* Monotonic wall clock, seconds. */
double timers_now(void);
void timers_reset(timers *t);
void timers_start(timers *t, timer_id id);
void timers_stop(timers *t, timer_id id);

#endif

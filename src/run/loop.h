/* The time loop of a run (loop.c): sim_run calls, at each point of a step, the duties
 * registered for it (hooks.h; the standard ones: duties_add_standard in duties.h). */
#ifndef APFSIM_LOOP_H
#define APFSIM_LOOP_H

#include "run/sim.h"

/* The time loop (hooks.h). Returns the exit status: 0, 1 after a failure reported on
 * every rank (collision, non-finite state, write error), 128 + N after a clean stop. */
int sim_run(sim *s);
/* sim_run in pieces, for a program that steps a run and looks at it between the pieces:
 * sim_begin (the duties' start), sim_advance_to (the looks and advances up to step, made
 * as sim_run makes them: sim_run is these three), sim_finish (the files closed, the run's
 * end settled, the summary). Each is collective. sim_begin and sim_advance_to return 0, or
 * the loop's end as sim_run's status before settling (1 a failure, 128 + N a clean stop);
 * a step past the run's last is its last (the integrator stops at step: an adaptive
 * ARKode's steps then differ from one sim_run); sim_finish returns the exit status. The
 * loop time (the timer "total") counts sim_advance_to's calls only. */
int sim_begin(sim *s);
int sim_advance_to(sim *s, long step);
int sim_finish(sim *s);
/* The loop can go no further: its last step's look is made, or it failed or stopped. */
bool sim_loop_ended(const sim *s);
/* Adds a duty to the time loop, after the standard ones (call between sim_init and
 * sim_run; collective when the duty has SIM_AT_OPEN, which is then called at once).
 * Returns 0, or -1 when the list is full or its files failed to open on some rank. */
int sim_add_hook(sim *s, const sim_hook *hook, void *state);
/* Step is an output row: every output_every steps, and the last. */
bool sim_is_row(const apf_params *p, long step);
/* The run's failure on this rank, where it is found: its kind and its message (cut at
 * s->end.reason's size), the run's end once sim_run settles it on every rank. */
void sim_fail(sim *s, apf_failure kind, const char *format, ...) __attribute__((format(printf, 3, 4)));
/* Every duty's files' kept rows on the disk (the duties' flush, before a checkpoint).
 * Returns 0, or -1 when a write failed on this rank (its message: sim_write_error). */
int sim_flush(sim *s);
/* The first write failure of the run's files on this rank, or NULL. */
const char *sim_write_error(const sim *s);

#endif

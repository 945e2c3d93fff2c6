/* The time loop's checkpoints and clean stops (sim_stop.c), apart from the loop itself
 * (sim.c). All three are called by every rank at the same step. */
#ifndef APFSIM_SIM_STOP_H
#define APFSIM_SIM_STOP_H

#include "run/sim.h"

/* Looks between the ranks' stop agreements for n_robots robots: 64 for a few, down to 1
 * from 65536 on (each agreement is one small reduction). */
long sim_stop_interval(int n_robots);
/* Collective. Every file gets its rows up to step n, then rank 0 writes the checkpoint of
 * step n (after that step's rows, before its advance). Returns 0, or 1 after a failure
 * reported by one rank, which *reason_from then names. */
int sim_write_checkpoint(sim *s, long n, int *reason_from);
/* The agreed stop on signal_number at step n: the checkpoint, the message, the reason.
 * Returns the exit status, 128 + signal_number (1 if the checkpoint failed). */
int sim_stop_cleanly(sim *s, long n, int signal_number, int *reason_from);

#endif

/* Clean stops on SIGINT and SIGTERM (docs/output.md, "Clean stops").
 *
 * The handler only records the signal; the time loop asks stop_requested() at its
 * agreement points and all ranks stop at the same step. A second signal (more than
 * STOP_DUPLICATE_SECONDS after the first: a terminal's Ctrl-C can reach a rank twice, from
 * the terminal and from mpirun) ends the process at once with status 128 + signal. */
#ifndef APFSIM_STOP_H
#define APFSIM_STOP_H

#include <stdbool.h>

/* Installs the handlers for SIGINT and SIGTERM. */
void stop_install(void);
/* The first signal received, or 0 (0 while held). */
int stop_requested(void);
/* A sweep holds the signals while its members run (they go on to their end; the sweep
 * stops between members): stop_requested() then answers 0, stop_received() the signal. */
void stop_hold(bool hold);
int stop_received(void);
/* After a clean stop: if the process has not ended within seconds (MPI_Finalize waits
 * for mpirun, which is tearing the job down after a Ctrl-C and will SIGKILL the ranks a
 * second after its SIGTERM), it ends with status. */
void stop_exit_deadline(double seconds, int status);
/* "SIGINT", "SIGTERM", or "signal N" (static storage). */
const char *stop_signal_name(int signal_number);

#endif

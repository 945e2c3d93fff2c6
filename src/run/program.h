/* The apfsim program: prolog (MPI, command line, configuration), the run, epilog. main.c
 * is this with nothing added; a test program may add a duty to the run (tests/restart's
 * apfsim_wait). */
#ifndef APFSIM_PROGRAM_H
#define APFSIM_PROGRAM_H

#include "config/cli.h"
#include "parallel/exchange.h"
#include "run/hooks.h"

/* Runs apfsim with argv; extra (NULL: none) is added to the run's duties with its state.
 * Returns the process's exit status. */
int program_main(int argc, char **argv, const sim_hook *extra, void *extra_state);

/* The driver of `apfsim --sweep` (sweep/sweep_run.h's sweep_main: a layer above this one,
 * so src/main.c hands it in): runs the whole sweep on world, returns the exit status. */
typedef int (*program_sweep)(const cli_options *options, apf_comm *world);
/* program_main with a sweep driver for --sweep (NULL: --sweep is refused). */
int program_main_sweeps(int argc, char **argv, const sim_hook *extra, void *extra_state, program_sweep sweep);

#endif

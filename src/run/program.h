/* The apfsim program: prolog (MPI, command line, signal handlers, configuration, -o, the
 * checkpoint of --restart; --check's report), the run, epilog. main.c
 * is this with nothing added; a test program may add a duty to the run (tests/restart's
 * apfsim_wait). */
#ifndef APFSIM_PROGRAM_H
#define APFSIM_PROGRAM_H

#include "config/cli.h"
#include "parallel/exchange.h"
#include "run/hooks.h"
#include "run/sim.h"

/* Runs apfsim with argv; extra (NULL: none) is added to the run's duties with its state.
 * Returns the process's exit status. */
int program_main(int argc, char **argv, const sim_hook *extra, void *extra_state);

/* The program's prolog and the run it builds: the configuration of options (CONFIG and
 * its --sets, or the checkpoint's), -o, a spread file's rows, the checkpoint of --restart,
 * then sim_init on comm with the standard duties (the stability advisor's verdict
 * included). Not --check. Returns
 * 0, or 1 for a problem reported on every rank (s is to be destroyed all the same). */
int program_build_run(sim *s, const cli_options *options, const apf_comm *comm);

/* The driver of `apfsim --sweep` (sweep/sweep_run.h's sweep_main: a layer above this one,
 * so src/main.c hands it in): runs the whole sweep on world, returns the exit status. */
typedef int (*program_sweep)(const cli_options *options, apf_comm *world);
/* program_main with a sweep driver for --sweep (NULL: --sweep is refused). */
int program_main_sweeps(int argc, char **argv, const sim_hook *extra, void *extra_state, program_sweep sweep);

#endif

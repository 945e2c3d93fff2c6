/* What the apfsim executable (program/program.c) and its sweep driver (sweep/sweep_run.c)
 * need of the library beyond the public calls of include/apfsim/apfsim.h, where MPI is
 * exchange.c's: a run opened from its parsed command line, its messages shown as they come
 * even with -q (which hides progress and summary only), with a test program's extra duty; a
 * run opened on one of the program's communicators; and the process's exit status of a run. */
#ifndef APFSIM_API_PROGRAM_H
#define APFSIM_API_PROGRAM_H

#include "apfsim/apfsim.h"
#include "config/cli.h"
#include "parallel/exchange.h"
#include "run/hooks.h"

/* apf_open_file / apf_open_checkpoint of the options (CONFIG or --restart's checkpoint,
 * --set, -o, -q, --overwrite), extra (NULL: none) added to its duties with extra_state.
 * On a failure *exit_status is the executable's status (1, or 128 + N). Collective. */
int api_open_command_line(const apf_comm *comm, const cli_options *options, const sim_hook *extra, void *extra_state,
                          apf_run **run, int *exit_status);

/* apf_open_file on a duplicate of the program's communicator comm (the sweep's member on
 * its group). Collective. */
int api_open_file_on(const apf_comm *comm, const char *config_path, const char *const *overrides, int n_overrides,
                     const apf_open_options *options, apf_run **run);

/* The executable's exit status for the run so far: 0, 1 (it failed), 128 + N (stopped
 * cleanly on signal N). Local. */
int api_exit_status(const apf_run *run);

#endif

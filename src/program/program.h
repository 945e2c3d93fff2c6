/* The apfsim program: MPI, the command line, signal handlers; --check's report, a sweep
 * (--sweep), or the run, opened and stepped through the library (api/, the public C API)
 * as any client does. src/main.c is this with nothing added; a test program may add a duty
 * to the run (tests/restart's apfsim_wait). */
#ifndef APFSIM_PROGRAM_H
#define APFSIM_PROGRAM_H

#include "run/hooks.h"

/* Runs apfsim with argv; extra (NULL: none) is added to the run's duties with its state.
 * Returns the process's exit status. */
int program_main(int argc, char **argv, const sim_hook *extra, void *extra_state);

#endif

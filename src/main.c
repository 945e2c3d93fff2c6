/* apfsim: the program (run/program.h) with the standard duties, and its sweeps
 * (sweep/sweep_run.h) for --sweep. */
#include "run/program.h"
#include "sweep/sweep_run.h"

#include <stddef.h>

int main(int argc, char **argv) { return program_main_sweeps(argc, argv, NULL, NULL, sweep_main); }

/* apfsim --sweep SWEEP CONFIG: an ensemble of runs of CONFIG in one job (docs/sweeps.md).
 * The ranks are split into groups of ranks_per_member, each group runs one member at a
 * time on its own communicator through the ordinary run (sim.h), and world rank 0 hands
 * the members out and keeps the table (sweep_table.h) while it runs members itself. */
#ifndef APFSIM_SWEEP_RUN_H
#define APFSIM_SWEEP_RUN_H

#include "config/cli.h"
#include "parallel/exchange.h"

/* The whole sweep, on every rank of world. Returns the exit status: 0, 1 (a bad sweep
 * file, base configuration or output directory, reported before any member ran; or the
 * table could not be written), 128 + signal after a clean stop. */
int sweep_main(const cli_options *options, apf_comm *world);

#endif

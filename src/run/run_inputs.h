/* A run from the command line's options: what the executable (program/program.c) and the
 * library (api/api.c) build a run from. The inputs: the configuration (CONFIG and its
 * --sets, a library's text, or the checkpoint's own for --restart without CONFIG), -o, a
 * spread file layout's rows, the checkpoint of --restart; then sim_init with the standard
 * duties (the stability advisor's verdict included). */
#ifndef APFSIM_RUN_INPUTS_H
#define APFSIM_RUN_INPUTS_H

#include "base/diagnostics.h"
#include "config/cli.h"
#include "parallel/exchange.h"
#include "run/sim.h"

/* The first rank that failed (ok false) prints its problems in diag; every rank learns
 * that one failed. Returns 0 (none failed) or 1, on every rank. Collective. */
int run_agree(const apf_comm *comm, bool ok, const diagnostics *diag);

/* The run's inputs of options (not yet a run; --check shows them). Returns 0, or 1 on
 * every rank (one reported the problem); in is to be destroyed all the same. Collective. */
int run_load_inputs(const cli_options *options, const apf_comm *comm, sim_inputs *in);
void run_inputs_destroy(sim_inputs *in);

/* run_load_inputs, then sim_init on comm with the standard duties. Returns 0, or 1 for a
 * problem reported on every rank (s is to be destroyed all the same). Collective. */
int run_build_from_options(sim *s, const cli_options *options, const apf_comm *comm);

#endif

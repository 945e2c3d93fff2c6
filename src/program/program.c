/* The apfsim program (see program.h). */
#include "program/program.h"

#include "api/api_program.h"
#include "base/diagnostics.h"
#include "config/config.h"
#include "parallel/exchange.h"
#include "run/run_inputs.h"
#include "run/sim.h"
#include "run/stop.h"
#include "sweep/sweep_run.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#ifdef __GLIBC__
#include <malloc.h>
#endif

/* glibc raises its mmap threshold as large blocks are freed, so that the setup's large
 * temporaries (a spread swarm's sort buckets, candidates, cell lists) would stay in the
 * heap after they are freed and count in the run's resident memory; a fixed threshold
 * keeps blocks of 1 MiB and more mapped, returned to the system when freed. */
static void keep_large_blocks_mapped(void)
{
#ifdef __GLIBC__
    mallopt(M_MMAP_THRESHOLD, 1 << 20);
#endif
}

/* --check: the resolved configuration (a spread swarm made whole on every rank, to be
 * shown), the numerics' analyses and the notes, printed by rank 0. Returns 0, or 1 on
 * every rank. */
static int program_check(apf_params *params, const apf_comm *comm)
{
    diagnostics diag;
    diagnostics_init(&diag);
    int failed = run_agree(comm, config_make_whole(params, &diag) == 0, &diag);
    diagnostics_destroy(&diag);
    if (failed) return 1;
    if (exchange_rank(comm) == 0) config_write_resolved(stdout, params);
    sim_print_check(params, comm); /* numerics hook: collective above STABILITY_EXACT_MAX robots */
    if (exchange_rank(comm) == 0) config_print_notes(stdout, params);
    return 0;
}

/* The run of the command line: its inputs, then --check's report, or the run with its
 * standard duties (and a program's extra one) opened and stepped through the library
 * (include/apfsim/apfsim.h). Returns the exit status. */
static int program_run(const cli_options *options, apf_comm *world, const sim_hook *extra, void *extra_state)
{
    stop_install();
    if (options->check) {
        sim_inputs in;
        memset(&in, 0, sizeof in);
        int status = run_load_inputs(options, world, &in);
        if (status == 0) status = program_check(&in.params, world);
        run_inputs_destroy(&in);
        return status;
    }
    /* the run through the library, as any client runs it (api/api_program.h: from the
     * parsed command line, messages shown even with -q, the exit status) */
    apf_run *run = NULL;
    int status = 1;
    if (api_open_command_line(world, options, extra, extra_state, &run, &status) == APF_SUCCESS) {
        apf_step(run, apf_last_step(run));
        apf_finish(run);
        status = api_exit_status(run);
        apf_destroy(run);
    }
    return status;
}

int program_main(int argc, char **argv, const sim_hook *extra, void *extra_state)
{
    keep_large_blocks_mapped();
    if (exchange_start(&argc, &argv) != 0) {
        fprintf(diagnostics_stream(), "apfsim: error: MPI failed to start\n");
        return 1;
    }
    apf_comm *world = exchange_world();
    cli_options options;
    cli_status parsed = cli_parse(argc, argv, &options, exchange_rank(world) == 0 ? CLI_SPEAK : CLI_SILENT);
    int status = parsed == CLI_USAGE_ERROR ? 2 : 0;

    if (parsed == CLI_RUN && options.sweep_path) { /* an ensemble of runs (docs/sweeps.md) */
        status = sweep_main(&options, world);
    } else if (parsed == CLI_RUN) {
        status = program_run(&options, world, extra, extra_state);
    }

    cli_destroy(&options);
    if (status > 128) { /* a clean stop on a signal: its files are closed, its status set */
        fflush(NULL);
        stop_exit_deadline(0.3, status);
    }
    exchange_stop();
    return status;
}

/* The apfsim program (see program.h). */
#include "run/program.h"

#include "config/cli.h"
#include "parallel/exchange.h"
#include "run/duties.h"
#include "run/sim.h"
#include "run/stop.h"

#include <stdio.h>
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

int program_main(int argc, char **argv, const sim_hook *extra, void *extra_state)
{
    return program_main_sweeps(argc, argv, extra, extra_state, NULL);
}

int program_main_sweeps(int argc, char **argv, const sim_hook *extra, void *extra_state, program_sweep sweep)
{
    keep_large_blocks_mapped();
    if (exchange_start(&argc, &argv) != 0) {
        fprintf(stderr, "apfsim: error: MPI failed to start\n");
        return 1;
    }
    apf_comm *world = exchange_world();
    cli_options options;
    cli_status parsed = cli_parse(argc, argv, &options, exchange_rank(world) == 0);
    int status = parsed == CLI_USAGE_ERROR ? 2 : 0;

    if (parsed == CLI_RUN && options.sweep_path) { /* an ensemble of runs (docs/sweeps.md) */
        if (sweep) {
            status = sweep(&options, world);
        } else {
            if (exchange_rank(world) == 0) fprintf(stderr, "apfsim: error: this program runs no sweeps (--sweep)\n");
            status = 1;
        }
    } else if (parsed == CLI_RUN) {
        sim run;
        status = sim_init(&run, &options, world);
        if (status == 0 && duties_add_standard(&run) != 0) status = 1;
        if (status == 0 && extra && !exchange_all_ok(world, sim_add_hook(&run, extra, extra_state) == 0)) status = 1;
        if (status == 0) status = sim_run(&run);
        if (status < 0) status = 0; /* --check */
        sim_destroy(&run);
    }

    cli_destroy(&options);
    if (status > 128) { /* a clean stop on a signal: its files are closed, its status set */
        fflush(NULL);
        stop_exit_deadline(0.3, status);
    }
    exchange_stop();
    return status;
}

/* The apfsim program (see program.h). */
#include "run/program.h"

#include "config/cli.h"
#include "parallel/exchange.h"
#include "run/duties.h"
#include "run/sim.h"
#include "run/stop.h"

#include <stdio.h>

int program_main(int argc, char **argv, const sim_hook *extra, void *extra_state)
{
    if (exchange_start(&argc, &argv) != 0) {
        fprintf(stderr, "apfsim: error: MPI failed to start\n");
        return 1;
    }
    apf_comm *world = exchange_world();
    cli_options options;
    cli_status parsed = cli_parse(argc, argv, &options, exchange_rank(world) == 0);
    int status = parsed == CLI_USAGE_ERROR ? 2 : 0;

    if (parsed == CLI_RUN) {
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

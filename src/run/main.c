/* apfsim: prolog (MPI, command line, configuration), the run or the sweep, epilog. */
#include "config/cli.h"
#include "parallel/exchange.h"
#include "run/sim.h"
#include "run/stop.h"
#include "sweep/sweep_run.h"

#include <stdio.h>

int main(int argc, char **argv)
{
    if (exchange_start(&argc, &argv) != 0) {
        fprintf(stderr, "apfsim: error: MPI failed to start\n");
        return 1;
    }
    cli_options options;
    cli_status parsed = cli_parse(argc, argv, &options, exchange_rank(exchange_world()) == 0);
    int status = parsed == CLI_USAGE_ERROR ? 2 : 0;

    if (parsed == CLI_RUN && options.sweep_path) {
        status = sweep_main(&options, exchange_world()); /* an ensemble of runs (docs/sweeps.md) */
    } else if (parsed == CLI_RUN) {
        sim run;
        status = sim_init(&run, &options, exchange_world());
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

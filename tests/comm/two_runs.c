/* Two independent runs side by side in one MPI job: the job's ranks are split in two
 * halves (exchange_split), and each half runs its own configuration on its own
 * communicator through the ordinary run object. The test (CMakeLists.txt beside this file)
 * compares each run's files with those of the same configuration run alone: a run that
 * reached past its communicator (a reduction or a file over the whole job) would hang,
 * fail or differ.
 *
 * usage: two_runs CONFIG_A DIR_A [KEY=VALUE ...] -- CONFIG_B DIR_B [KEY=VALUE ...]  (2+ ranks) */
#include "config/cli.h"
#include "parallel/exchange.h"
#include "run/duties.h"
#include "run/run_inputs.h"
#include "run/sim.h"

#include <stdio.h>
#include <string.h>

int main(int argc, char **argv)
{
    if (exchange_start(&argc, &argv) != 0) return 1;
    apf_comm *world = exchange_world();
    int rank = exchange_rank(world), size = exchange_size(world), status = 2;
    int second = 1; /* argv index of the second half's CONFIG */
    while (second < argc && strcmp(argv[second], "--") != 0)
        ++second;
    ++second;
    if (second < 3 || second + 2 > argc || size < 2) {
        if (rank == 0)
            fprintf(stderr, "usage: two_runs CONFIG_A DIR_A [KEY=VALUE ...] -- CONFIG_B DIR_B [KEY=VALUE ...]"
                            " (2+ ranks)\n");
        exchange_stop();
        return 2;
    }
    int half = rank < size / 2 ? 0 : 1;
    int first_arg = half == 0 ? 1 : second, end = half == 0 ? second - 1 : argc;
    apf_comm *mine = exchange_split(world, half, rank);
    if (mine) {
        cli_options options = {.config_path = argv[first_arg], .output_dir = argv[first_arg + 1],
                               .overrides = (const char **)argv + first_arg + 2, .n_overrides = end - first_arg - 2,
                               .quiet = true, .overwrite = true};
        sim run;
        status = run_build_from_options(&run, &options, mine); /* with the standard duties */
        if (status == 0) status = sim_run(&run);
        sim_destroy(&run);
        if (exchange_rank(mine) == 0)
            printf("two_runs: half %d (%d ranks) ran %s into %s: status %d\n", half, exchange_size(mine),
                   options.config_path, options.output_dir, status);
        exchange_comm_free(mine);
    }
    /* both halves' statuses, so that a failure of either fails the job */
    bool ok = exchange_all_ok(world, status == 0);
    exchange_stop();
    return ok ? 0 : 1;
}

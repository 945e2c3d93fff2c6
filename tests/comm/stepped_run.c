/* A run stepped in pieces (sim_begin, sim_advance_to, sim_finish: what a program that
 * drives a run and looks at it between pieces calls, as the library API will): CONFIG is
 * run into DIR to its last step in pieces of uneven sizes (7, 1, 250, 1, 7, 250, ...). The
 * test compares DIR's files with the executable's run of the same configuration: a piece
 * that skipped, repeated or reordered a duty's look (a row, a check, the stop agreement)
 * would show. Prints the step reached after each piece, which must be the piece's end.
 *
 * usage: stepped_run CONFIG DIR [KEY=VALUE ...] */
#include "config/cli.h"
#include "parallel/exchange.h"
#include "run/loop.h"
#include "run/run_inputs.h"
#include "run/sim.h"

#include <stdio.h>

int main(int argc, char **argv)
{
    if (exchange_start(&argc, &argv) != 0) return 1;
    apf_comm *world = exchange_world();
    int rank = exchange_rank(world);
    if (argc < 3) {
        if (rank == 0) fprintf(stderr, "usage: stepped_run CONFIG DIR [KEY=VALUE ...]\n");
        exchange_stop();
        return 2;
    }
    cli_options options = {.config_path = argv[1], .output_dir = argv[2], .overrides = (const char **)argv + 3,
                           .n_overrides = argc - 3, .quiet = true, .overwrite = true};
    sim run;
    int status = run_build_from_options(&run, &options, world); /* with the standard duties */
    static const long pieces[] = {7, 1, 250, 1, 7, 250};
    long pieces_made = 0, wrong = 0;
    if (status == 0) status = sim_begin(&run);
    for (long step = run.start_step, k = 0; status == 0 && !sim_loop_ended(&run); ++k) {
        long next = step + pieces[k % 6] < run.params.steps ? step + pieces[k % 6] : run.params.steps;
        status = sim_advance_to(&run, next);
        if (status == 0 && run.loop.n != next) ++wrong; /* stopped short of, or past, the piece */
        step = next;
        ++pieces_made;
    }
    if (status == 0 && sim_advance_to(&run, run.params.steps + 5) != 0) ++wrong; /* the end: nothing more */
    if (run.loop.n != run.params.steps) ++wrong;
    int finished = sim_finish(&run);
    if (status == 0) status = finished;
    sim_destroy(&run);
    if (rank == 0)
        printf("stepped_run: %s into %s in %ld pieces, %ld ended wrong: status %d\n", options.config_path,
               options.output_dir, pieces_made, wrong, status);
    bool ok = exchange_all_ok(world, status == 0 && wrong == 0);
    exchange_stop();
    return ok ? 0 : 1;
}

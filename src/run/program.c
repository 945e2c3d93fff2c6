/* The apfsim program (see program.h). */
#include "run/program.h"

#include "base/diagnostics.h"
#include "config/cli.h"
#include "config/config.h"
#include "integrate/integrators.h"
#include "parallel/exchange.h"
#include "parallel/spread.h"
#include "run/duties.h"
#include "run/sim.h"
#include "run/stop.h"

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

/* The first rank that failed prints its problems; every rank learns that one failed. */
static int agree(const apf_comm *comm, bool ok, const diagnostics *diag)
{
    int failing = exchange_first_failure(comm, ok);
    if (failing < 0) return 0;
    if (exchange_rank(comm) == failing) {
        diagnostics_print(diag, diagnostics_stream());
        fflush(diagnostics_stream());
    }
    return 1;
}

static int load_from_checkpoint(const cli_options *options, apf_params *params, diagnostics *diag)
{
    static const char blank[] = "output_dir = \"\";";
    char *text = checkpoint_read_config(options->restart_path, diag);
    if (!text) return -1;
    const char *path = options->restart_path, *slash = strrchr(path, '/');
    size_t length = slash ? (size_t)(slash - path) : 1;
    char *at = strstr(text, blank);
    /* the text with the directory in place of the blank, quoted as libconfig reads it */
    size_t size = at ? strlen(text) + 2 * length + 1 : 0, used = 0;
    char *filled = at ? malloc(size) : NULL;
    int status = -1;
    if (filled) {
        used += (size_t)snprintf(filled, size, "%.*soutput_dir = \"", (int)(at - text), text);
        for (size_t k = 0; k < length; ++k) {
            char c = slash ? path[k] : '.';
            if (c == '"' || c == '\\') filled[used++] = '\\';
            filled[used++] = c;
        }
        snprintf(filled + used, size - used, "\";%s", at + strlen(blank));
        status = config_load_text(filled, path, options->overrides, options->n_overrides, params, diag);
    } else {
        diagnostics_add(diag, "%s: %s", path, at ? "out of memory reading the checkpoint's configuration"
                                                 : "the checkpoint's configuration has no output_dir");
    }
    free(filled);
    free(text);
    return status;
}

/* The run's inputs from the command line: the configuration (CONFIG, or the checkpoint's
 * for --restart without CONFIG) with its --sets and -o, a spread file layout's rows (their
 * count first: the checkpoint and the ranks are held against it), the checkpoint to
 * continue. Returns 0, or 1 on every rank (one reported the problem). */
static int program_load(const cli_options *options, const apf_comm *comm, sim_inputs *in)
{
    apf_params *p = &in->params;
    diagnostics diag;
    diagnostics_init(&diag);
    int status = options->config_text
                     ? config_load_text(options->config_text, options->config_source, options->overrides,
                                        options->n_overrides, p, &diag)
                 : options->config_path
                     ? config_load(options->config_path, options->overrides, options->n_overrides, p, &diag)
                     : load_from_checkpoint(options, p, &diag);
    if (status == 0 && options->output_dir) {
        if (strlen(options->output_dir) >= sizeof p->output_dir || !options->output_dir[0]) {
            diagnostics_add(&diag, "-o %s: expected a directory name of 1 to %zu characters", options->output_dir,
                            sizeof p->output_dir - 1);
            status = -1;
        } else {
            snprintf(p->output_dir, sizeof p->output_dir, "%s", options->output_dir);
        }
    }
    if (status == 0) status = integrator_check_params(p, &diag);
    int failed = agree(comm, status == 0, &diag);
    if (!failed && params_names_on_owners(p)) /* collective */
        failed = agree(comm, spread_read_file(comm, p, &in->file_rows, &diag) != SPREAD_FAILED, &diag);
    if (!failed && options->restart_path) {
        status = checkpoint_read(options->restart_path, p, &in->resume, &diag);
        in->restarting = status == 0;
        failed = agree(comm, status == 0, &diag);
    }
    if (!failed && exchange_size(comm) > p->n_robots) {
        diagnostics_add(&diag,
                        "%d MPI ranks for %" PRId64 " robots: each rank needs at least one robot (run with "
                        "mpirun -np %" PRId64 " or fewer)",
                        exchange_size(comm), p->n_robots, p->n_robots);
        failed = agree(comm, false, &diag);
    }
    diagnostics_destroy(&diag);
    return failed;
}

/* --check: the resolved configuration (a spread swarm made whole on every rank, to be
 * shown), the numerics' analyses and the notes, printed by rank 0. Returns 0, or 1 on
 * every rank. */
static int program_check(apf_params *params, const apf_comm *comm)
{
    diagnostics diag;
    diagnostics_init(&diag);
    int failed = agree(comm, config_make_whole(params, &diag) == 0, &diag);
    diagnostics_destroy(&diag);
    if (failed) return 1;
    if (exchange_rank(comm) == 0) config_write_resolved(stdout, params);
    sim_print_check(params, comm); /* numerics hook: collective above STABILITY_EXACT_MAX robots */
    if (exchange_rank(comm) == 0) config_print_notes(stdout, params);
    return 0;
}

static int add_standard_duties(sim *s, void *context)
{
    (void)context;
    return duties_add_standard(s);
}

int program_build_run(sim *s, const cli_options *options, const apf_comm *comm)
{
    memset(s, 0, sizeof *s);
    sim_inputs in;
    memset(&in, 0, sizeof in);
    if (program_load(options, comm, &in) != 0) {
        params_destroy(&in.params);
        spread_file_destroy(&in.file_rows);
        checkpoint_destroy(&in.resume);
        return 1;
    }
    sim_options run_options = {.quiet = options->quiet, .overwrite = options->overwrite, .advise = true,
                               .add_duties = add_standard_duties, .controller = options->controller};
    return sim_init(s, &in, &run_options, comm);
}

/* The run of the command line: its inputs, then --check's report, or the run with its
 * standard duties (and a program's extra one). Returns the exit status. */
static int program_run(const cli_options *options, apf_comm *world, const sim_hook *extra, void *extra_state)
{
    stop_install();
    if (options->check) {
        sim_inputs in;
        memset(&in, 0, sizeof in);
        int status = program_load(options, world, &in);
        if (status == 0) status = program_check(&in.params, world);
        params_destroy(&in.params);
        spread_file_destroy(&in.file_rows);
        checkpoint_destroy(&in.resume);
        return status;
    }
    sim run;
    int status = program_build_run(&run, options, world);
    if (status == 0 && extra && !exchange_all_ok(world, sim_add_hook(&run, extra, extra_state) == 0)) status = 1;
    if (status == 0) status = sim_run(&run);
    sim_destroy(&run);
    return status;
}

int program_main(int argc, char **argv, const sim_hook *extra, void *extra_state)
{
    return program_main_sweeps(argc, argv, extra, extra_state, NULL);
}

int program_main_sweeps(int argc, char **argv, const sim_hook *extra, void *extra_state, program_sweep sweep)
{
    keep_large_blocks_mapped();
    if (exchange_start(&argc, &argv) != 0) {
        fprintf(diagnostics_stream(), "apfsim: error: MPI failed to start\n");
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
            if (exchange_rank(world) == 0) fprintf(diagnostics_stream(), "apfsim: error: this program runs no sweeps (--sweep)\n");
            status = 1;
        }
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

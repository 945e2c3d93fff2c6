/* A run's inputs and the run itself from the command line's options (see run_inputs.h). */
#include "run/run_inputs.h"

#include "base/diagnostics.h"
#include "config/config.h"
#include "integrate/integrators.h"
#include "io/checkpoint.h"
#include "parallel/exchange.h"
#include "parallel/spread.h"
#include "run/duties.h"

#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The first rank that failed prints its problems; every rank learns that one failed. */
int run_agree(const apf_comm *comm, bool ok, const diagnostics *diag)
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

/* The run's inputs from the command line (see run_inputs.h): the configuration (CONFIG, or the checkpoint's
 * for --restart without CONFIG) with its --sets and -o, a spread file layout's rows (their
 * count first: the checkpoint and the ranks are held against it), the checkpoint to
 * continue. Returns 0, or 1 on every rank (one reported the problem). */
int run_load_inputs(const cli_options *options, const apf_comm *comm, sim_inputs *in)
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
    int failed = run_agree(comm, status == 0, &diag);
    if (!failed && params_names_on_owners(p)) /* collective */
        failed = run_agree(comm, spread_read_file(comm, p, &in->file_rows, &diag) != SPREAD_FAILED, &diag);
    if (!failed && options->restart_path) {
        status = checkpoint_read(options->restart_path, p, &in->resume, &diag);
        in->restarting = status == 0;
        failed = run_agree(comm, status == 0, &diag);
    }
    if (!failed && exchange_size(comm) > p->n_robots) {
        diagnostics_add(&diag,
                        "%d MPI ranks for %" PRId64 " robots: each rank needs at least one robot (run with "
                        "mpirun -np %" PRId64 " or fewer)",
                        exchange_size(comm), p->n_robots, p->n_robots);
        failed = run_agree(comm, false, &diag);
    }
    diagnostics_destroy(&diag);
    return failed;
}

void run_inputs_destroy(sim_inputs *in)
{
    params_destroy(&in->params);
    spread_file_destroy(&in->file_rows);
    checkpoint_destroy(&in->resume);
}

static int add_standard_duties(sim *s, void *context)
{
    (void)context;
    return duties_add_standard(s);
}

int run_build_from_options(sim *s, const cli_options *options, const apf_comm *comm)
{
    memset(s, 0, sizeof *s);
    sim_inputs in;
    memset(&in, 0, sizeof in);
    if (run_load_inputs(options, comm, &in) != 0) {
        run_inputs_destroy(&in);
        return 1;
    }
    sim_options run_options = {.quiet = options->quiet, .overwrite = options->overwrite, .advise = true,
                               .no_files = options->no_files,
                               .add_duties = add_standard_duties, .controller = options->controller};
    return sim_init(s, &in, &run_options, comm);
}


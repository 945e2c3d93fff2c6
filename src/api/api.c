/* The public C API (include/apfsim/apfsim.h, docs/api.md): a run built by the program's
 * prolog (run_build_from_options) on the caller's communicator, stepped with the time loop in
 * pieces (sim_begin, sim_advance_to, sim_finish). The run's messages are captured during
 * each call (diagnostics_stream) to be the handle's error text, and printed on stderr as
 * they come unless the run is quiet. The apfsim executable is a client too (program/program.c,
 * through api_program.h's two additions). */
#define _GNU_SOURCE /* fopencookie: the messages shown as they come and kept */
#include "apfsim/apfsim.h"
#include "api/api_program.h"

#include "base/diagnostics.h"
#include "config/cli.h"
#include "io/failure.h"
#include "parallel/exchange.h"
#include "run/duties.h"
#include "run/loop.h"
#include "run/run_inputs.h"
#include "run/sim.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define APF_EXPORT __attribute__((visibility("default")))

struct apf_run {
    apf_comm *comm; /* the run's duplicate of the caller's communicator; owned */
    sim s;
    bool shown;   /* its messages go to stderr as they come (else only kept: quiet) */
    bool finished;
    int exit_status;   /* the executable's exit status of the run so far (0, 1, 128 + N) */
    int finish_status; /* apf_finish's return, for a second call */
    char *error;       /* the last failed call's messages ("" none); owned */
    bool no_files;     /* apf_open_options.no_files */
    apf_step_callback callback; /* after every step (apf_set_step_callback), or NULL */
    void *callback_user;
    bool in_callback; /* a callback may read the run, not step it */
};

static char *open_error;  /* the last failed open's messages on this process; owned */
static char *open_reason; /* its reason (summary.json's "reason"); owned */
static const char *open_outcome; /* its kind's name (static), NULL: none */
static const char nothing[] = "";

/* ------------------------------------------------------------------------------------ */
/* the messages of a call                                                                */
/* ------------------------------------------------------------------------------------ */

typedef struct capture {
    FILE *stream, *previous, *memory;
    char *text;
    size_t size;
} capture;

/* a shown capture's writes: kept in memory and passed on where messages went */
static ssize_t tee_write(void *cookie, const char *bytes, size_t size)
{
    capture *c = cookie;
    fwrite(bytes, 1, size, c->memory);
    fwrite(bytes, 1, size, c->previous);
    fflush(c->previous);
    return (ssize_t)size;
}

static int tee_close(void *cookie)
{
    capture *c = cookie;
    return fclose(c->memory);
}

/* Captures the messages of a call; shown: they also go where messages went, as they come
 * (a long step's progress lines), else only kept. */
static void capture_begin(capture *c, bool shown)
{
    *c = (capture){.previous = diagnostics_stream()};
    c->memory = open_memstream(&c->text, &c->size);
    c->stream = c->memory;
    if (c->memory && shown) {
        c->stream = fopencookie(c, "w", (cookie_io_functions_t){.write = tee_write, .close = tee_close});
        if (c->stream) {
            setvbuf(c->stream, NULL, _IONBF, 0); /* unbuffered, as stderr */
        } else { /* no tee: shown, not kept */
            fclose(c->memory);
            free(c->text);
            c->memory = NULL;
            c->text = NULL;
        }
    }
    /* without a memory stream (out of memory) the messages go where they went */
    if (c->stream) diagnostics_set_stream(c->stream);
}

/* Ends the capture; on a failed call (failed: the same on every rank) the first rank's
 * non-empty text, shared with every rank, is returned (owned by the caller), else NULL.
 * Collective when failed. */
static char *capture_end(capture *c, const apf_comm *comm, bool failed)
{
    if (c->stream) {
        diagnostics_set_stream(c->previous);
        fclose(c->stream); /* a tee's closes its memory stream */
    }
    const char *text = c->text ? c->text : nothing;
    char *shared = NULL;
    if (failed && comm) {
        int from = exchange_first_failure(comm, text[0] == '\0');
        size_t size = from < 0 ? 1 : (size_t)exchange_max(comm, (double)strlen(text) + 1.0);
        shared = calloc(size, 1);
        if (shared && from >= 0) {
            if (exchange_rank(comm) == from) memcpy(shared, text, size);
            exchange_share_text(comm, from, shared, size);
        }
    } else if (failed) {
        shared = strdup(text);
    }
    free(c->text);
    return shared;
}

static void keep_error(apf_run *run, char *text)
{
    free(run->error);
    run->error = text;
}

/* sim's statuses as the API's: 0, 1 a failure, 128 + N a clean stop */
static int status_of_loop(int status) { return status == 0 ? APF_SUCCESS : status > 128 ? APF_ERR_STOPPED : APF_ERR_RUN; }

/* ------------------------------------------------------------------------------------ */
/* version, open, destroy                                                                */
/* ------------------------------------------------------------------------------------ */

APF_EXPORT const char *apf_version(int *major, int *minor, int *patch)
{
    if (major) *major = APF_VERSION_MAJOR;
    if (minor) *minor = APF_VERSION_MINOR;
    if (patch) *patch = APF_VERSION_PATCH;
    return APF_VERSION_STRING;
}

APF_EXPORT const char *apf_open_error_text(void) { return open_error ? open_error : nothing; }

static void set_open_error(const char *text)
{
    free(open_error);
    open_error = text ? strdup(text) : NULL;
    free(open_reason);
    open_reason = NULL;
    open_outcome = text ? failure_name(APF_FAIL_CONFIG) : NULL;
}

APF_EXPORT const char *apf_open_outcome(void) { return open_outcome ? open_outcome : nothing; }
APF_EXPORT const char *apf_open_reason(void)
{
    return open_reason ? open_reason : open_outcome ? apf_open_error_text() : nothing;
}

/* A setup's messages as a reason: "apfsim: error: " taken off each error line, the other
 * lines (warnings, notes) left out, one a line (owned by the caller; NULL: out of memory). */
static char *reason_of_messages(const char *text)
{
    static const char prefix[] = "apfsim: error: ";
    char *reason = calloc(strlen(text) + 1, 1);
    if (!reason) return NULL;
    for (const char *line = text; *line;) {
        const char *end = strchr(line, '\n');
        size_t length = end ? (size_t)(end - line) : strlen(line);
        if (strncmp(line, prefix, sizeof prefix - 1) == 0) {
            if (reason[0]) strcat(reason, "\n");
            strncat(reason, line + sizeof prefix - 1, length - (sizeof prefix - 1));
        }
        line += length + (end ? 1 : 0);
    }
    return reason;
}

/* A run on comm (the run's own duplicate, taken over; NULL: MPI failed) from the command
 * line's inputs (cli), its messages shown as they come or only kept, with a test program's
 * extra duty (NULL: none); exit_status (NULL: not asked) gets the executable's status of a
 * failed open (1, or 128 + N: stopped at its start). */
static int open_run(apf_comm *comm, const cli_options *cli, bool shown, const sim_hook *extra, void *extra_state,
                    apf_run **out, int *exit_status)
{
    *out = NULL;
    if (exit_status) *exit_status = 1;
    if (!comm) {
        set_open_error("apfsim: error: apf_open: MPI is not initialized, or the communicator could not be duplicated\n");
        return APF_ERR_MPI;
    }
    apf_run *run = calloc(1, sizeof *run);
    if (!run) {
        exchange_comm_free(comm);
        set_open_error("apfsim: error: apf_open: out of memory\n");
        return APF_ERR_MEMORY;
    }
    run->comm = comm;
    run->shown = shown;
    capture c;
    capture_begin(&c, run->shown);
    int status = run_build_from_options(&run->s, cli, run->comm) == 0 ? APF_SUCCESS : APF_ERR_CONFIG;
    if (status == APF_SUCCESS && extra && !exchange_all_ok(run->comm, sim_add_hook(&run->s, extra, extra_state) == 0))
        status = APF_ERR_CONFIG;
    int built = status;
    /* the advisor's refusal is a kind of its own (rank 0's verdict, shared) */
    apf_failure setup_failure = APF_FAIL_CONFIG;
    if (built != APF_SUCCESS && exchange_max(run->comm, (double)run->s.end.failure) == (double)APF_FAIL_UNSTABLE)
        setup_failure = APF_FAIL_UNSTABLE;
    if (status == APF_SUCCESS) status = status_of_loop(sim_begin(&run->s));
    /* the first step's look (its rows, its checks): the states are then readable */
    if (status == APF_SUCCESS) status = status_of_loop(sim_advance_to(&run->s, run->s.loop.n));
    char *error = capture_end(&c, run->comm, status != APF_SUCCESS);
    if (status == APF_SUCCESS) {
        *out = run;
        return status;
    }
    free(open_reason);
    open_reason = NULL;
    open_outcome = failure_name(setup_failure);
    if (built == APF_SUCCESS) { /* a run that failed at its start: its files closed */
        capture_begin(&c, run->shown);
        int ended = sim_finish(&run->s);
        if (exit_status) *exit_status = ended;
        free(capture_end(&c, run->comm, false));
        open_outcome = failure_name(run->s.end.failure); /* shared by the ranks at the finish */
        open_reason = strdup(run->s.end.reason);
    } else {
        open_reason = reason_of_messages(error ? error : nothing);
    }
    free(open_error);
    open_error = error;
    sim_destroy(&run->s);
    exchange_comm_free(run->comm);
    free(run);
    return status;
}

/* A run from a configuration file (path), a text, or a checkpoint (restart, with path or
 * the checkpoint's own configuration), as the executable's command line builds it. */
/* The run's own communicator: a duplicate of the caller's MPI communicator (mpi), or of
 * the program's (parent, when mpi is NULL). NULL: MPI failed. Collective. */
static apf_comm *own_comm(const MPI_Comm *mpi, const apf_comm *parent)
{
    return mpi ? exchange_adopt(mpi) : exchange_split(parent, 0, exchange_rank(parent));
}

static int run_open(const MPI_Comm *mpi, const apf_comm *parent, const char *path, const char *text,
                    const char *source_name, const char *restart, const char *const *overrides, int n_overrides,
                    const apf_open_options *options, apf_run **out)
{
    if (!out) return APF_ERR_ARGUMENT;
    *out = NULL;
    set_open_error(NULL);
    if ((!path && !text && !restart) || n_overrides < 0 || (n_overrides > 0 && !overrides)) {
        set_open_error("apfsim: error: apf_open: no configuration, or overrides missing\n");
        return APF_ERR_ARGUMENT;
    }
    apf_open_options defaults = {0};
    if (!options) options = &defaults;
    /* after the caller's: a program's controller (the plugin law, its functions in place
     * of a file), a run without files (no data, no budget's file, no checkpoints) */
    const char **all = NULL;
    if (options->controller || options->no_files) {
        all = calloc((size_t)n_overrides + 5, sizeof *all);
        if (!all) {
            set_open_error("apfsim: error: apf_open: out of memory\n");
            return APF_ERR_MEMORY;
        }
        for (int k = 0; k < n_overrides; ++k)
            all[k] = overrides[k];
        if (options->controller) {
            all[n_overrides++] = "control.law=plugin";
            all[n_overrides++] = "control.plugin=\"<program>\"";
        }
        if (options->no_files) {
            all[n_overrides++] = "simulation.output_format=none";
            all[n_overrides++] = "simulation.diagnostics=false";
            all[n_overrides++] = "simulation.checkpoint_every=0";
        }
        overrides = all;
    }
    cli_options cli = {.config_path = path,
                       .config_text = text,
                       .config_source = source_name ? source_name : "<text>",
                       .restart_path = restart,
                       .output_dir = options->output_dir,
                       .overrides = (const char **)overrides,
                       .n_overrides = n_overrides,
                       .quiet = options->quiet != 0,
                       .overwrite = options->overwrite != 0,
                       .no_files = options->no_files != 0,
                       .controller = options->controller};
    int status = open_run(own_comm(mpi, parent), &cli, options->quiet == 0, NULL, NULL, out, NULL);
    free(all);
    if (*out) (*out)->no_files = options->no_files != 0;
    return status;
}

APF_EXPORT int apf_open_args(MPI_Comm comm, int argc, char **argv, apf_run **run)
{
    if (!run) return APF_ERR_ARGUMENT;
    *run = NULL;
    set_open_error(NULL);
    if (argc < 1 || !argv) {
        set_open_error("apfsim: error: apf_open_args: no arguments (argv[0] is the program's name)\n");
        return APF_ERR_ARGUMENT;
    }
    /* getopt permutes what it parses, and the caller's argv stays as it was */
    char **copy = calloc((size_t)argc + 1, sizeof *copy);
    if (!copy) {
        set_open_error("apfsim: error: apf_open_args: out of memory\n");
        return APF_ERR_MEMORY;
    }
    memcpy(copy, argv, (size_t)argc * sizeof *copy);
    capture c;
    capture_begin(&c, false);
    cli_options options;
    cli_status parsed = cli_parse(argc, copy, &options, CLI_ERRORS);
    if (parsed == CLI_DONE) {
        fprintf(diagnostics_stream(), "apfsim: error: apf_open_args: --help and --version run nothing\n");
        parsed = CLI_USAGE_ERROR;
    } else if (parsed == CLI_RUN && (options.check || options.sweep_path)) {
        fprintf(diagnostics_stream(), "apfsim: error: apf_open_args: %s is the executable's, not a run "
                                      "(apfsim --check, apfsim --sweep)\n", options.check ? "--check" : "--sweep");
        parsed = CLI_USAGE_ERROR;
    }
    /* the arguments are the same on every rank: so is the verdict, and its message */
    char *text = capture_end(&c, NULL, parsed != CLI_RUN);
    int status = APF_ERR_ARGUMENT;
    if (parsed == CLI_RUN) {
        status = open_run(exchange_adopt(&comm), &options, true, NULL, NULL, run, NULL);
    } else {
        set_open_error(text && text[0] ? text : "apfsim: error: apf_open_args: bad arguments\n");
        apf_comm *shared = exchange_adopt(&comm); /* for the rank that shows it */
        if (!shared || exchange_rank(shared) == 0) {
            fputs(apf_open_error_text(), diagnostics_stream());
            fflush(diagnostics_stream());
        }
        exchange_comm_free(shared);
    }
    free(text);
    cli_destroy(&options);
    free(copy);
    return status;
}

int api_open_command_line(const apf_comm *comm, const cli_options *options, const sim_hook *extra, void *extra_state,
                          apf_run **run, int *exit_status)
{
    set_open_error(NULL);
    /* the run's own communicator: a duplicate of comm (a split of one color) */
    return open_run(exchange_split(comm, 0, exchange_rank(comm)), options, true, extra, extra_state, run, exit_status);
}

int api_exit_status(const apf_run *run) { return run->exit_status; }

int api_open_file_on(const apf_comm *comm, const char *config_path, const char *const *overrides, int n_overrides,
                     const apf_open_options *options, apf_run **run)
{
    if (!config_path) return run ? (*run = NULL, APF_ERR_ARGUMENT) : APF_ERR_ARGUMENT;
    return run_open(NULL, comm, config_path, NULL, NULL, NULL, overrides, n_overrides, options, run);
}

APF_EXPORT int apf_open_file(MPI_Comm comm, const char *config_path, const char *const *overrides, int n_overrides,
                             const apf_open_options *options, apf_run **run)
{
    if (!config_path) return run ? (*run = NULL, APF_ERR_ARGUMENT) : APF_ERR_ARGUMENT;
    return run_open(&comm, NULL, config_path, NULL, NULL, NULL, overrides, n_overrides, options, run);
}

APF_EXPORT int apf_open_text(MPI_Comm comm, const char *config_text, const char *source_name,
                             const char *const *overrides, int n_overrides, const apf_open_options *options,
                             apf_run **run)
{
    if (!config_text) return run ? (*run = NULL, APF_ERR_ARGUMENT) : APF_ERR_ARGUMENT;
    return run_open(&comm, NULL, NULL, config_text, source_name, NULL, overrides, n_overrides, options, run);
}

APF_EXPORT int apf_open_checkpoint(MPI_Comm comm, const char *checkpoint_path, const char *config_path,
                                   const char *const *overrides, int n_overrides, const apf_open_options *options,
                                   apf_run **run)
{
    if (!checkpoint_path) return run ? (*run = NULL, APF_ERR_ARGUMENT) : APF_ERR_ARGUMENT;
    return run_open(&comm, NULL, config_path, NULL, NULL, checkpoint_path, overrides, n_overrides, options, run);
}

APF_EXPORT int apf_finish(apf_run *run)
{
    if (!run) return APF_ERR_ARGUMENT;
    if (run->in_callback) return APF_ERR_STATE;
    if (run->finished) return run->finish_status;
    capture c;
    capture_begin(&c, run->shown);
    run->exit_status = sim_finish(&run->s);
    int status = status_of_loop(run->exit_status);
    run->finished = true;
    run->finish_status = status;
    keep_error(run, capture_end(&c, run->comm, status != APF_SUCCESS));
    return status;
}

APF_EXPORT void apf_destroy(apf_run *run)
{
    if (!run) return;
    apf_finish(run);
    capture c;
    capture_begin(&c, run->shown);
    sim_destroy(&run->s);
    free(capture_end(&c, run->comm, false));
    exchange_comm_free(run->comm);
    free(run->error);
    free(run);
}

APF_EXPORT const char *apf_error_text(const apf_run *run) { return run && run->error ? run->error : nothing; }

/* ------------------------------------------------------------------------------------ */
/* stepping                                                                              */
/* ------------------------------------------------------------------------------------ */

APF_EXPORT int apf_set_step_callback(apf_run *run, apf_step_callback callback, void *user)
{
    if (!run) return APF_ERR_ARGUMENT;
    if (run->in_callback) return APF_ERR_STATE;
    run->callback = callback;
    run->callback_user = callback ? user : NULL;
    return APF_SUCCESS;
}

/* To step, in one piece, or step by step with the caller's function after each. */
static int advance_with_callback(apf_run *run, long step)
{
    if (!run->callback) return sim_advance_to(&run->s, step);
    int status = 0;
    while (status == 0 && run->s.loop.n < step) {
        status = sim_advance_to(&run->s, run->s.loop.n + 1);
        if (status != 0) break;
        run->in_callback = true;
        int done = run->callback(run, run->s.loop.n, run->callback_user);
        run->in_callback = false;
        if (done) break;
    }
    return status;
}

static int advance_to(apf_run *run, long step)
{
    if (run->in_callback) return APF_ERR_STATE;
    if (run->finished) return APF_ERR_STATE;
    if (run->s.loop.status != 0) return status_of_loop(run->s.loop.status); /* it ended early */
    capture c;
    capture_begin(&c, run->shown);
    run->exit_status = advance_with_callback(run, step);
    int status = status_of_loop(run->exit_status);
    keep_error(run, capture_end(&c, run->comm, status != APF_SUCCESS));
    return status;
}

APF_EXPORT int apf_step(apf_run *run, long n)
{
    if (!run || n < 0) return APF_ERR_ARGUMENT;
    long now = run->s.loop.n, last = run->s.params.steps;
    return advance_to(run, n >= last - now ? last : now + n);
}

APF_EXPORT int apf_step_to_time(apf_run *run, double t)
{
    if (!run || isnan(t)) return APF_ERR_ARGUMENT;
    const apf_params *p = &run->s.params;
    long now = run->s.loop.n, last = p->steps;
    double steps = floor((t - p->t_start) / params_step(p) + 1e-9);
    long target = steps >= (double)last ? last : steps <= (double)now ? now : (long)steps;
    return advance_to(run, target);
}

APF_EXPORT long apf_current_step(const apf_run *run) { return run ? run->s.loop.n : -1; }
APF_EXPORT double apf_current_time(const apf_run *run)
{
    return run ? params_time(&run->s.params, run->s.loop.n) : NAN;
}
APF_EXPORT long apf_last_step(const apf_run *run) { return run ? run->s.params.steps : -1; }

/* ------------------------------------------------------------------------------------ */
/* the robots                                                                            */
/* ------------------------------------------------------------------------------------ */

APF_EXPORT int64_t apf_robot_count(const apf_run *run) { return run ? (int64_t)run->s.params.n_robots : -1; }
APF_EXPORT int apf_owned_count(const apf_run *run) { return run ? run->s.pt.n_owned : -1; }

/* The owned robots, in increasing global index in both partitions (partition.h), at
 * local offset .. offset + n_owned of the shared states: 2 d doubles a robot (q, v), d =
 * apf_dimension (4 in the plane, STATE_PER_ROBOT; 6 in 3-D, dyn->stride). */
APF_EXPORT int apf_dimension(const apf_run *run) { return run ? run->s.dyn.dimension : -1; }

APF_EXPORT const double *apf_owned_states(const apf_run *run)
{
    return run ? run->s.dyn.states + (size_t)run->s.dyn.stride * (size_t)run->s.pt.offset : NULL;
}

APF_EXPORT int apf_owned_indices(const apf_run *run, int64_t *indices, int capacity)
{
    if (!run || !indices || capacity < run->s.pt.n_owned) return APF_ERR_ARGUMENT;
    for (int k = 0; k < run->s.pt.n_owned; ++k)
        indices[k] = (int64_t)run->s.pt.global[run->s.pt.offset + k];
    return APF_SUCCESS;
}

/* d-vectors (q or v) from the states, d = the dimension, at first (0 or d) of each robot's 2 d */
static int copy_vectors(const apf_run *run, double *vectors, int capacity, bool velocity)
{
    if (!run || !vectors || capacity < run->s.pt.n_owned) return APF_ERR_ARGUMENT;
    const size_t d = (size_t)run->s.dyn.dimension, stride = (size_t)run->s.dyn.stride, first = velocity ? d : 0;
    const double *states = apf_owned_states(run);
    for (size_t k = 0; k < (size_t)run->s.pt.n_owned; ++k)
        for (size_t c = 0; c < d; ++c)
            vectors[d * k + c] = states[stride * k + first + c];
    return APF_SUCCESS;
}

APF_EXPORT int apf_owned_positions(const apf_run *run, double *positions, int capacity)
{
    return copy_vectors(run, positions, capacity, false);
}
APF_EXPORT int apf_owned_velocities(const apf_run *run, double *velocities, int capacity)
{
    return copy_vectors(run, velocities, capacity, true);
}

APF_EXPORT int apf_set_inputs(apf_run *run, const double *inputs, int capacity)
{
    if (!run || (inputs && capacity < run->s.pt.n_owned)) return APF_ERR_ARGUMENT;
    if (run->finished) return APF_ERR_STATE;
    const apf_params *p = &run->s.params;
    if (inputs && (p->coupling == COUPLING_STEP || (p->integrator == INTEGRATOR_ARKODE && p->arkode_imex))) {
        /* both evaluate u outside the right-hand side's pass */
        keep_error(run, strdup("apfsim: error: apf_set_inputs: robot-level inputs need the stage coupling and an "
                               "explicit method (not simulation.coupling = \"step\", not arkode.imex = true)\n"));
        return APF_ERR_STATE;
    }
    if (dynamics_set_inputs(&run->s.dyn, inputs) != 0) {
        keep_error(run, strdup("apfsim: error: apf_set_inputs: out of memory\n"));
        return APF_ERR_MEMORY;
    }
    return APF_SUCCESS;
}

/* ------------------------------------------------------------------------------------ */
/* metrics, checkpoint                                                                   */
/* ------------------------------------------------------------------------------------ */

APF_EXPORT int apf_get_metrics(apf_run *run, apf_metrics *metrics)
{
    if (!run || !metrics) return APF_ERR_ARGUMENT;
    const sim *s = &run->s;
    sim_metrics m;
    duty_checks_metrics(s, &m); /* collective */
    double centroid[2], z;
    sim_centroid(s, centroid);  /* collective */
    sim_centroid_z(s, &z);      /* collective; 0 in the plane */
    const double *goal = s->dyn.goal_centroid;
    const double dx = centroid[0] - goal[0], dy = centroid[1] - goal[1], dz = z - goal[2];
    *metrics = (apf_metrics){.step = s->loop.n,
                             .steps_done = s->steps_done,
                             .time = params_time(&s->params, s->loop.n),
                             .centroid = {centroid[0], centroid[1]},
                             /* to the goals' centroid, as summary.json's (potential.target
                                without goals of the robots' own) */
                             /* in R^3 as summary.json's (duty_summary.c) */
                             .centroid_distance = s->dyn.dimension == 3 ? sqrt(dx * dx + dy * dy + dz * dz)
                                                                        : hypot(dx, dy),
                             /* nothing to measure without edges: -HUGE_VAL, as documented */
                             .max_formation_error = s->params.n_edges > 0 ? m.max_edge_error : -HUGE_VAL,
                             .min_obstacle_clearance = m.min_obstacle_clearance,
                             .min_workspace_clearance = m.min_workspace_clearance,
                             .min_robot_separation = HUGE_VAL};
    contact_figures contact;
    duty_contact_figures(s, &contact); /* collective */
    if (contact.on) {
        metrics->robot_contacts = (int64_t)contact.contacts;
        metrics->min_robot_separation = contact.min_separation;
    }
    metrics->saturated_stages = (int64_t)exchange_sum_index(s->comm, (apf_index)s->dyn.saturated); /* collective */
    metrics->time_done = params_time(&s->params, s->steps_done);
    metrics->centroid_z = z;
    safety_ledger ledger;
    safety_filter_ledger(s->dyn.filter, s->comm, &ledger); /* collective */
    metrics->safety_on = ledger.on;
    metrics->safety_min_h = NAN;
    if (ledger.on) {
        metrics->safety_filtered_stages = (int64_t)ledger.filtered;
        metrics->safety_saturated_stages = (int64_t)ledger.saturated;
        metrics->safety_infeasible_stages = (int64_t)ledger.infeasible;
        metrics->safety_min_h = ledger.h_min;
    }
    return APF_SUCCESS;
}

APF_EXPORT const char *apf_outcome(const apf_run *run)
{
    if (!run) return "invalid";
    if (!run->finished) return run->s.loop.status == 0 ? "running" : "ended";
    return failure_name(run->s.end.failure); /* shared by the ranks at the finish */
}

APF_EXPORT const char *apf_end_reason(const apf_run *run)
{
    return run && run->finished ? run->s.end.reason : nothing; /* shared by the ranks at the finish */
}

APF_EXPORT int apf_write_checkpoint(apf_run *run)
{
    if (!run) return APF_ERR_ARGUMENT;
    if (run->in_callback || run->finished || run->s.loop.status != 0 || run->no_files) return APF_ERR_STATE;
    capture c;
    capture_begin(&c, run->shown);
    int status = sim_write_checkpoint(&run->s, run->s.loop.n) == 0 ? APF_SUCCESS : APF_ERR_RUN;
    keep_error(run, capture_end(&c, run->comm, status != APF_SUCCESS));
    return status;
}

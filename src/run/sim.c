/* The run (see sim.h).
 *
 * Setup: the configuration, the potential, the formation, the partition of the robots
 * over the ranks (simulation.exchange: blocks with every state everywhere, or Hilbert
 * chunks with ghosts), the exchange built from it, the dynamics, the integrator (which
 * shares the initial states), the output.
 *
 * Time loop, per look n = 0, k, 2k, .. steps (k = 1, or output_every when the integrator
 * picks its own steps; t_n = t_start + n h):
 *   - each rank checks its robots at t_n (finite, in free space); with Allgather every
 *     rank holds every state and checks all robots (no communication), otherwise its own
 *     and the ranks agree on the lowest failing robot (one reduction): its owner reports,
 *     all stop at the same step;
 *   - each rank adds its robots and edges to the run's metrics and keeps its rows;
 *   - the integrator advances to t_{n+k} (it shares the states it needs, and those at
 *     t_{n+k} at the end). */
#include "run/sim.h"

#include "config/config.h"
#include "base/diagnostics.h"
#include "analysis/rigidity.h"
#include "config/settings.h"
#include "run/sim_stop.h"
#include "analysis/stability.h"
#include "run/stop.h"
#include "io/summary.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#ifndef APFSIM_VERSION
#define APFSIM_VERSION "unknown"
#endif

/* The first rank that failed prints its problems; every rank learns that one failed. */
static int agree(const sim *s, bool ok, const diagnostics *diag)
{
    int failing = exchange_first_failure(s->comm, ok);
    if (failing < 0) return 0;
    if (s->rank == failing) {
        diagnostics_print(diag, stderr);
        fflush(stderr);
    }
    return 1;
}

int sim_auto_exchange(int n_robots, int size, long ghosts_total)
{
    if (n_robots < SIM_AUTO_MIN_ROBOTS) return EXCHANGE_ALLGATHER;
    return 2 * ghosts_total <= (long)(size - 1) * n_robots ? EXCHANGE_NEIGHBOR : EXCHANGE_ALLGATHER;
}

/* The partition of simulation.exchange (auto decided here: the same on every rank). */
static int build_partition(sim *s, int *chosen)
{
    const apf_params *p = &s->params;
    int kind = p->exchange;
    bool built = false;
    if (kind != EXCHANGE_ALLGATHER) {
        built = partition_build(&s->pt, p, &s->form, s->size, s->rank, false) == 0;
        /* collective: every rank takes part, a rank out of memory with no ghosts */
        s->ghosts_total = exchange_sum_long(s->comm, built ? partition_ghosts(&s->pt) : 0);
        if (!exchange_all_ok(s->comm, built)) return -1;
        if (kind == EXCHANGE_AUTO) kind = sim_auto_exchange(p->n_robots, s->size, s->ghosts_total);
    }
    if (kind == EXCHANGE_ALLGATHER) {
        if (built) partition_destroy(&s->pt);
        if (partition_build(&s->pt, p, &s->form, s->size, s->rank, true) != 0) return -1;
        s->ghosts_total = (long)(s->size - 1) * p->n_robots;
    }
    *chosen = kind;
    return 0;
}

/* ------------------------------------------------------------------------------------ */
/* numerics hook: stability advisor, rigidity, energy budget (stability.h, rigidity.h,   */
/* budget.h). Pure analyses of the parameters at t_start; the budget sums this rank's    */
/* owned robots and counted edges (local indices into dyn.states) and reduces on rows.   */
/* ------------------------------------------------------------------------------------ */

enum { NUMERICS_RIGIDITY_MAX = 20000 }; /* robots, for the pebble game */

/* --check: the advisor's and the rigidity's lines, as comments after the configuration. */
static void numerics_print_check(const sim *s)
{
    const apf_params *p = &s->params;
    stability_report report;
    if (stability_analyze(p, &report) == 0)
        stability_print(stdout, "# ", p, &report);
    else
        printf("# stability: the analysis failed (out of memory or LAPACK)\n");
    rigidity_report rigidity;
    if (p->n_robots > NUMERICS_RIGIDITY_MAX) {
        printf("# rigidity: not checked above %d robots (the pebble game is O(N E) at worst)\n",
               NUMERICS_RIGIDITY_MAX);
    } else if (rigidity_analyze_params(p, &rigidity) == 0) {
        rigidity_print(stdout, "# ", p, &rigidity);
        rigidity_destroy(&rigidity);
    } else {
        printf("# rigidity: the analysis failed (out of memory or LAPACK)\n");
    }
}

/* Before the first step: a step above the stability limit warns, or refuses (every rank
 * computes the same verdict from the same parameters). Returns 1 to refuse. */
static int numerics_advise(const sim *s, diagnostics *diag)
{
    const apf_params *p = &s->params;
    /* rank 0 alone analyses (at 10^6 robots the Lanczos basis is hundreds of MB); a refusal
     * reaches the other ranks through the caller's agreement */
    if (p->stability == STABILITY_IGNORE || s->rank != 0) return 0;
    stability_report report;
    if (stability_analyze(p, &report) != 0) {
        if (s->rank == 0) fprintf(stderr, "apfsim: warning: the stability advisor failed (out of memory or LAPACK)\n");
        return 0;
    }
    char message[1024];
    int verdict = stability_verdict(p, &report, message, sizeof message);
    if (verdict == 2) {
        diagnostics_add(diag, "%s", message);
        return 1;
    }
    if (verdict == 1 && s->rank == 0) fprintf(stderr, "apfsim: warning: %s\n", message);
    rigidity_report rigidity; /* a warning only: rank 0 alone looks, up to 20000 robots (the
                                 pebble game is O(N E) at worst; --check looks at any size) */
    if (p->n_edges > 0 && p->n_robots <= NUMERICS_RIGIDITY_MAX && rigidity_analyze_params(p, &rigidity) == 0) {
        if (!rigidity.rigid)
            fprintf(stderr,
                    "apfsim: warning: the formation graph is not rigid (rank %d of its rigidity matrix < 2N - 3 = "
                    "%d): it cannot hold its shape; apfsim --check names its rigid parts\n",
                    rigidity.rank, rigidity.expected);
        rigidity_destroy(&rigidity);
    }
    return 0;
}

/* A restart: each rank takes back its own budget state when the ranks are as many as
 * when the checkpoint was written (then diagnostics.dat continues byte for byte); else
 * the integrals summed over the old ranks go to rank 0 and the others start from zero
 * (the same to rounding, as between runs on different rank counts). */
static int numerics_budget_resume(sim *s, diagnostics *diag)
{
    const checkpoint *ck = &s->resume;
    if (ck->blob_doubles != BUDGET_STATE) {
        diagnostics_add(diag, "the checkpoint holds no energy-budget state (%ld values, expected %d)",
                        ck->blob_doubles, BUDGET_STATE);
        return -1;
    }
    if (ck->n_ranks == s->size)
        budget_restore(&s->bud, ck->blobs + (size_t)s->rank * BUDGET_STATE);
    else
        budget_restore_merged(&s->bud, ck->blobs, ck->n_ranks, s->rank == 0);
    return 0;
}

/* The energy budget over this rank's owned robots and the edges it counts (each edge on
 * exactly one rank), in local indices of the shared state array. Not for output "none":
 * a benchmark run samples nothing it does not report. */
static int numerics_budget_open(sim *s, diagnostics *diag)
{
    const apf_params *p = &s->params;
    const formation_part *part = &s->pt.part;
    int count = s->pt.n_owned, n_edges = 0;
    int *robots = calloc(count > 0 ? (size_t)count : 1, sizeof *robots);
    int(*edges)[2] = calloc(part->n_edges > 0 ? (size_t)part->n_edges : 1, sizeof *edges);
    double *rest = calloc(part->n_edges > 0 ? (size_t)part->n_edges : 1, sizeof *rest);
    int status = -1;
    if (robots && edges && rest) {
        for (int l = 0; l < count; ++l)
            robots[l] = s->pt.offset + l;
        for (int k = 0; k < part->n_edges; ++k)
            if (part->counted[k]) {
                edges[n_edges][0] = part->edge[k].i;
                edges[n_edges][1] = part->edge[k].j;
                rest[n_edges++] = part->edge[k].rest;
            }
        double h = params_step(p) * (double)s->integ->interval;
        status = budget_init(&s->bud, s->comm, p, &s->pot, robots, s->dyn.mass, count, (const int(*)[2])edges, rest,
                             n_edges, h, s->rank == 0, s->restarting ? s->resume.budget_rows : -1, diag);
        if (status == 0 && s->restarting) status = numerics_budget_resume(s, diag);
    } else {
        diagnostics_add(diag, "out of memory for the energy budget");
    }
    free(robots);
    free(edges);
    free(rest);
    return status;
}

int sim_build(sim *s)
{
    s->rank = exchange_rank(s->comm);
    s->size = exchange_size(s->comm);
    apf_params *p = &s->params;
    diagnostics diag;
    diagnostics_init(&diag);
    int status = 0;
    if (s->size > p->n_robots) {
        diagnostics_add(&diag,
                        "%d MPI ranks for %d robots: each rank needs at least one robot (run with "
                        "mpirun -np %d or fewer)",
                        s->size, p->n_robots, p->n_robots);
        status = -1;
    }
    if (agree(s, status == 0, &diag)) goto fail;

    status = potential_init(&s->pot, p);
    if (status == 0) s->built = 1;
    if (status == 0) status = formation_init(&s->form, p);
    if (status == 0) s->built = 2;
    if (!exchange_all_ok(s->comm, status == 0)) goto out_of_memory;
    int chosen = EXCHANGE_ALLGATHER;
    if (build_partition(s, &chosen) != 0) goto out_of_memory;
    s->exchange_kind = chosen;
    s->built = 3;
    s->ex = exchange_create(s->comm, &s->pt, STATE_PER_ROBOT);
    if (!exchange_all_ok(s->comm, s->ex != NULL)) goto out_of_memory;
    s->built = 4;
    status = dynamics_init(&s->dyn, p, &s->pot, &s->pt, s->ex);
    if (status == 0) s->built = 5;
    if (status == 0) {
        size_t n = STATE_PER_ROBOT * (size_t)s->pt.n_owned;
        s->y = calloc(n > 0 ? n : 1, sizeof *s->y);
        if (!s->y) status = -1;
    }
    if (!exchange_all_ok(s->comm, status == 0)) goto out_of_memory;
    s->built = 6;
    for (int l = 0; l < s->pt.n_owned; ++l) {
        int g = s->pt.global[s->pt.offset + l];
        const apf_robot *robot = &p->robots[g];
        double *y = s->y + STATE_PER_ROBOT * (size_t)l;
        if (s->restarting) {
            memcpy(y, s->resume.states + STATE_PER_ROBOT * (size_t)g, STATE_PER_ROBOT * sizeof *y);
            continue;
        }
        y[0] = robot->position[0];
        y[1] = robot->position[1];
        y[2] = robot->velocity[0];
        y[3] = robot->velocity[1];
    }
    s->metrics.min_obstacle_clearance = HUGE_VAL;
    s->metrics.min_workspace_clearance = HUGE_VAL;
    if (s->restarting && s->rank == 0) { /* the run's metrics so far; the other ranks add theirs */
        s->metrics.max_edge_error = s->resume.metrics[0];
        s->metrics.min_obstacle_clearance = s->resume.metrics[1];
        s->metrics.min_workspace_clearance = s->resume.metrics[2];
        memcpy(s->metrics.max_edge_error_at, s->resume.metrics_at[0], sizeof s->metrics.max_edge_error_at);
        memcpy(s->metrics.min_obstacle_clearance_at, s->resume.metrics_at[1],
               sizeof s->metrics.min_obstacle_clearance_at);
        memcpy(s->metrics.min_workspace_clearance_at, s->resume.metrics_at[2],
               sizeof s->metrics.min_workspace_clearance_at);
    }
    s->start_step = s->restarting ? s->resume.step : 0;
    /* the exchanges begin here: every rank creates it */
    s->integ = integrator_create(p, &s->dyn, s->y, &diag);
    if (agree(s, s->integ != NULL, &diag)) goto fail;
    if (s->restarting && agree(s, integrator_restart(s->integ, s->start_step, &diag) == 0, &diag)) goto fail;

    /* no lost results: an earlier run in the directory is refused, or replaced with
     * --overwrite, before any rank writes; a restart continues the run that is there */
    status = s->rank != 0 || s->no_files ? 0
                          : output_prepare_directory(p, !s->overwrite && !s->restarting,
                                                     s->overwrite && !s->restarting, &diag);
    if (agree(s, status == 0, &diag)) goto fail;
    status = output_open(&s->out, s->comm, p, &s->form, s->pt.global + s->pt.offset, s->pt.n_owned,
                         s->restarting ? s->resume.rows : -1, &diag);
    if (status == 0 && s->out.hdf5) output_hdf5_on_interrupt(s->out.hdf5, stop_requested);
    s->built = 7;
    /* a restart continues a directory that holds these already */
    if (status == 0 && s->rank == 0 && !s->restarting && !s->no_files) status = output_write_config(p, &diag);
    if (status == 0 && s->rank == 0 && p->output_format == OUTPUT_TEXT && !s->restarting)
        status = config_write_robots_edges(p, &diag);
    s->budget_open = status == 0 && p->output_format != OUTPUT_NONE;
    if (s->budget_open) status = numerics_budget_open(s, &diag); /* numerics hook */
    if (agree(s, status == 0, &diag)) goto fail;
    diagnostics_destroy(&diag);
    return 0;
out_of_memory:
    diagnostics_add(&diag, "out of memory building the run");
    agree(s, false, &diag);
fail:
    diagnostics_destroy(&diag);
    return 1;
}

int sim_init(sim *s, const cli_options *options, const apf_comm *comm)
{
    memset(s, 0, sizeof *s);
    s->comm = comm;
    s->rank = exchange_rank(s->comm);
    s->size = exchange_size(s->comm);
    s->quiet = options->quiet;
    stop_install();
    s->overwrite = options->overwrite;

    diagnostics diag;
    diagnostics_init(&diag);
    int status =
        config_load(options->config_path, options->overrides, options->n_overrides, &s->params, &diag);
    if (status == 0 && options->output_dir) {
        if (strlen(options->output_dir) >= sizeof s->params.output_dir || !options->output_dir[0]) {
            diagnostics_add(&diag, "-o %s: expected a directory name of 1 to %zu characters",
                            options->output_dir, sizeof s->params.output_dir - 1);
            status = -1;
        } else {
            snprintf(s->params.output_dir, sizeof s->params.output_dir, "%s", options->output_dir);
        }
    }
    if (status == 0) status = integrator_check_params(&s->params, &diag);
    if (status == 0 && options->restart_path) {
        status = checkpoint_read(options->restart_path, &s->params, &s->resume, &diag);
        s->restarting = status == 0;
    }
    if (status == 0 && s->size > s->params.n_robots) {
        diagnostics_add(&diag,
                        "%d MPI ranks for %d robots: each rank needs at least one robot (run with "
                        "mpirun -np %d or fewer)",
                        s->size, s->params.n_robots, s->params.n_robots);
        status = -1;
    }
    int failed = agree(s, status == 0, &diag);
    diagnostics_destroy(&diag);
    if (failed) return 1;
    if (options->check) {
        if (s->rank == 0) {
            config_write_resolved(stdout, &s->params);
            numerics_print_check(s); /* numerics hook */
            config_print_notes(stdout, &s->params);
        }
        return -1;
    }
    diagnostics_init(&diag);
    failed = agree(s, numerics_advise(s, &diag) == 0, &diag); /* numerics hook */
    diagnostics_destroy(&diag);
    if (failed) return 1;
    return sim_build(s);
}

int sim_add_hook(sim *s, const sim_hook *hook, void *state)
{
    if (s->n_hooks == SIM_HOOKS_MAX) return -1;
    s->hooks[s->n_hooks] = hook;
    s->hook_states[s->n_hooks++] = state;
    return 0;
}

void sim_destroy(sim *s)
{
    if (s->built >= 7) output_close(&s->out);
    if (s->budget_open) budget_close(&s->bud); /* numerics hook */
    integrator_destroy(s->integ);
    if (s->built >= 6) free(s->y);
    if (s->built >= 5) dynamics_destroy(&s->dyn);
    if (s->built >= 4) exchange_destroy(s->ex);
    if (s->built >= 3) partition_destroy(&s->pt);
    if (s->built >= 2) formation_destroy(&s->form);
    if (s->built >= 1) potential_destroy(&s->pot);
    params_destroy(&s->params);
    checkpoint_destroy(&s->resume);
    memset(s, 0, sizeof *s);
}

/* ------------------------------------------------------------------------------------ */
/* Checks and metrics                                                                    */
/* ------------------------------------------------------------------------------------ */

enum { REGION_NOT_FINITE = -2 };

/* The local index of the owned robot with global index robot (owned robots are in
 * increasing global order), or -1. */
static int owned_local(const sim *s, long robot)
{
    const int *global = s->pt.global + s->pt.offset;
    int low = 0, high = s->pt.n_owned - 1;
    while (low <= high) {
        int mid = low + (high - low) / 2;
        if (global[mid] == robot) return s->pt.offset + mid;
        if (global[mid] < robot) low = mid + 1;
        else high = mid - 1;
    }
    return -1;
}

/* The lowest robot (global index) whose state is not finite or not in free space, or
 * n_robots: of all robots with Allgather (each rank holds them all, and finds the same),
 * else agreed over the ranks' own robots. */
static long find_failure(const sim *s)
{
    const double *states = s->dyn.states;
    int from = s->pt.replicated ? 0 : s->pt.offset;
    int to = s->pt.replicated ? s->pt.n_local : s->pt.offset + s->pt.n_owned;
    long found = s->params.n_robots;
    const bool discs = s->pot.n_discs > 0;
    for (int l = from; l < to; ++l) {
        const double *y = states + STATE_PER_ROBOT * (size_t)l;
        if (!isfinite(y[0]) || !isfinite(y[1]) || !isfinite(y[2]) || !isfinite(y[3]) ||
            (discs && potential_locate(&s->pot, y) >= 0)) {
            found = s->pt.global[l];
            break;
        }
    }
    return s->pt.replicated ? found : exchange_min_long(s->comm, found);
}

/* s->stop_reason, cut at its size if it must be (the stderr line stays whole). */
static void set_reason(sim *s, const char *format, ...) __attribute__((format(printf, 2, 3)));
static void set_reason(sim *s, const char *format, ...)
{
    va_list args;
    va_start(args, format);
    vsnprintf(s->stop_reason, sizeof s->stop_reason, format, args);
    va_end(args);
}

/* The failure's message, by the owner of the robot; it is also the run's stop_reason there
 * (the summary's "reason"). */
static void report_failure(sim *s, long robot, long step)
{
    if (s->pt.owner[robot] != s->rank) return;
    const apf_params *p = &s->params;
    const double *y = s->dyn.states + STATE_PER_ROBOT * (size_t)owned_local(s, robot);
    bool finite = isfinite(y[0]) && isfinite(y[1]) && isfinite(y[2]) && isfinite(y[3]);
    int region = finite ? potential_locate(&s->pot, y) : REGION_NOT_FINITE;
    double t = params_time(p, step);
    const char *name = p->robots[robot].name;
    char *message = s->stop_reason;
    size_t size = sizeof s->stop_reason;
    if (region == REGION_NOT_FINITE)
        snprintf(message, size,
                 "robot %s: non-finite state (x = %g, y = %g, vx = %g, vy = %g) at t = %.10g "
                 "(step %ld of %ld): the integration is unstable at h = %g%s",
                 name, y[0], y[1], y[2], y[3], t, step, p->steps, params_step(p),
                 p->coupling == COUPLING_STEP ? " (the step coupling needs h < 2 c / omega_max^2; see README)"
                                              : "");
    else if (region == 0)
        snprintf(message, size,
                 "robot %s left the workspace (center (%g, %g), radius %g) at t = %.10g (step %ld "
                 "of %ld), position (%.10g, %.10g)",
                 name, p->workspace.center[0], p->workspace.center[1], p->workspace.radius, t, step, p->steps,
                 y[0], y[1]);
    else
        snprintf(message, size,
                 "robot %s hit obstacle %d (center (%g, %g), radius %g) at t = %.10g (step %ld of "
                 "%ld), position (%.10g, %.10g)",
                 name, region, p->obstacles[region - 1].center[0], p->obstacles[region - 1].center[1],
                 p->obstacles[region - 1].radius, t, step, p->steps, y[0], y[1]);
    fprintf(stderr, "apfsim: error: %s\n", message);
    fflush(stderr);
}

/* The edge metric after an evaluation that tracked it at step (k: the part index where the
 * maximum rose, or -1). */
static void edge_metric_at(sim *s, int k, long step)
{
    if (k < 0) return;
    s->metrics.max_edge_error_at[0] = s->pt.part.global[k];
    s->metrics.max_edge_error_at[1] = step;
}

/* The rank's edges (those whose first end it owns) and robots at step. The edges are left
 * to the next force evaluation when the integrator's advance begins with one from these
 * states (the same numbers, one pass fewer); *pending then says so. */
static void add_metrics(sim *s, long step, bool *pending)
{
    sim_metrics *m = &s->metrics;
    const double *states = s->dyn.states;
    *pending = step < s->params.steps && s->integ->forces_from_shared;
    if (*pending) {
        dynamics_track_edges(&s->dyn, &m->max_edge_error, &s->track_at);
    } else {
        int k;
        formation_part_track_errors(&s->pt.part, states, &m->max_edge_error, &k);
        edge_metric_at(s, k, step);
    }
    if (s->pot.n_discs == 0) return;
    for (int l = s->pt.offset; l < s->pt.offset + s->pt.n_owned; ++l) {
        double to_obstacles, to_workspace;
        potential_clearances(&s->pot, states + STATE_PER_ROBOT * (size_t)l, &to_obstacles, &to_workspace);
        if (to_obstacles < m->min_obstacle_clearance) {
            m->min_obstacle_clearance = to_obstacles;
            m->min_obstacle_clearance_at[0] = s->pt.global[l];
            m->min_obstacle_clearance_at[1] = step;
        }
        if (to_workspace < m->min_workspace_clearance) {
            m->min_workspace_clearance = to_workspace;
            m->min_workspace_clearance_at[0] = s->pt.global[l];
            m->min_workspace_clearance_at[1] = step;
        }
    }
}

/* ------------------------------------------------------------------------------------ */
/* Reporting                                                                             */
/* ------------------------------------------------------------------------------------ */

typedef struct progress {
    bool enabled, live;
    double started;
    long next_step;
} progress;

static void progress_update(progress *pr, const sim *s, long step)
{
    if (!pr->enabled || step < pr->next_step) return;
    long total = s->params.steps;
    double elapsed = timers_now() - pr->started;
    pr->next_step = step + (total / 20 > 0 ? total / 20 : 1);
    if (elapsed < 1.0) return; /* short runs stay silent */
    double fraction = (double)step / (double)total;
    double left = fraction > 0 ? elapsed * (1 - fraction) / fraction : 0;
    fprintf(stderr, "%sapfsim: %3.0f%%  t = %-10.6g  %.1f s elapsed, about %.1f s left%s",
            pr->live ? "\r" : "", 100 * fraction, params_time(&s->params, step), elapsed, left,
            pr->live ? "   " : "\n");
    fflush(stderr);
}

/* min / avg / max over ranks of a value. */
static void spread(const sim *s, double value, double out[3])
{
    out[0] = exchange_min(s->comm, value);
    out[1] = exchange_sum(s->comm, value) / s->size;
    out[2] = exchange_max(s->comm, value);
}

/* rank 0 receives each rank's value into all (ranks values there; NULL elsewhere) */
static void gather(const sim *s, double value, double *all) { exchange_gather_doubles(s->comm, &value, 1, all); }

/* Every figure of the summary (summary.h), reduced and gathered over the ranks (each
 * rank calls it: collectives); rank 0 prints the text (not with -q) and writes
 * DIR/summary.json (always). Returns 0, or 1 on every rank if summary.json could not be
 * written. */
static int print_summary(sim *s, const exchange_counters *loop)
{
    const apf_params *p = &s->params;
    sim_metrics m = s->metrics;
    exchange_max_with(s->comm, &m.max_edge_error, m.max_edge_error_at, 2);
    exchange_min_with(s->comm, &m.min_obstacle_clearance, m.min_obstacle_clearance_at, 2);
    exchange_min_with(s->comm, &m.min_workspace_clearance, m.min_workspace_clearance_at, 2);
    char checkpoint_file[APF_PATH_MAX + 32];
    checkpoint_path(p, checkpoint_file, sizeof checkpoint_file);
    summary sm = {.version = APFSIM_VERSION, .config_path = p->config_path, .robots = p->n_robots,
                  .ranks = s->size, .h = params_step(p), .exit_status = s->exit_status,
                  .reason = s->stop_reason, .start_step = s->start_step,
                  .checkpoint = s->checkpointed ? checkpoint_file : NULL, .steps_done = s->steps_done, .steps_planned = p->steps,
                  .t_start = p->t_start, .t_reached = params_time(p, s->steps_done), .t_end = p->t_end,
                  .budget = s->budget_open ? &s->bud : NULL, .replicated = s->pt.replicated,
                  .ghosts_total = s->ghosts_total, .integrator_name = integrator_name(s->integ),
                  .output_format = p->output_format, .output_dir = p->output_dir,
                  .rows_written = s->out.rows_written};

    /* per rank on rank 0 (allocated there; a rank 0 out of memory leaves them null) */
    enum { PER_RANK = TIMER_COUNT + 2 }; /* the timers' seconds, bytes per step, ghosts */
    double *per_rank = s->rank == 0 ? malloc((size_t)PER_RANK * (size_t)s->size * sizeof *per_rank) : NULL;
    long *calls = s->rank == 0 ? malloc((size_t)TIMER_COUNT * (size_t)s->size * sizeof *calls) : NULL;
    bool gathered = exchange_all_ok(s->comm, s->rank != 0 || (per_rank && calls));
    double *column[PER_RANK] = {0};
    for (int k = 0; gathered && s->rank == 0 && k < PER_RANK; ++k)
        column[k] = per_rank + (size_t)k * (size_t)s->size;

    long run_steps = s->steps_done - s->start_step; /* this run's: a restart's begin at its checkpoint */
    double steps = run_steps > 0 ? (double)run_steps : 1;
    double spread3[3];
    for (int i = 0; i < TIMER_COUNT; ++i) {
        spread(s, s->time.elapsed[i], spread3);
        sm.timer[i] = (summary_spread){spread3[0], spread3[1], spread3[2], column[i]};
        sm.timer_calls[i] = (long)exchange_max(s->comm, (double)s->time.calls[i]);
        if (gathered) {
            gather(s, s->time.elapsed[i], column[i]);
            long *mine = s->rank == 0 ? calls + (size_t)i * (size_t)s->size : NULL;
            exchange_gather_longs(s->comm, &s->time.calls[i], 1, mine);
            sm.timer_calls_per_rank[i] = mine;
        }
    }
    double bytes = (double)loop->bytes_sent / steps, ghosts = (double)partition_ghosts(&s->pt);
    spread(s, bytes, spread3);
    sm.bytes_per_step = (summary_spread){spread3[0], spread3[1], spread3[2], column[TIMER_COUNT]};
    spread(s, ghosts, spread3);
    sm.ghosts = (summary_spread){spread3[0], spread3[1], spread3[2], column[TIMER_COUNT + 1]};
    if (gathered) {
        gather(s, bytes, column[TIMER_COUNT]);
        gather(s, ghosts, column[TIMER_COUNT + 1]);
    }

    double cx = 0, cy = 0;
    for (int l = s->pt.offset; l < s->pt.offset + s->pt.n_owned; ++l) {
        cx += s->dyn.states[STATE_PER_ROBOT * (size_t)l];
        cy += s->dyn.states[STATE_PER_ROBOT * (size_t)l + 1];
    }
    sm.centroid[0] = exchange_sum(s->comm, cx) / p->n_robots;
    sm.centroid[1] = exchange_sum(s->comm, cy) / p->n_robots;
    sm.target[0] = p->target[0];
    sm.target[1] = p->target[1];
    sm.centroid_distance = hypot(sm.centroid[0] - p->target[0], sm.centroid[1] - p->target[1]);
    s->outcome = (sim_outcome){sm.centroid_distance, p->n_edges > 0 ? m.max_edge_error : NAN,
                               isfinite(m.min_obstacle_clearance) ? m.min_obstacle_clearance : NAN,
                               isfinite(m.min_workspace_clearance) ? m.min_workspace_clearance : NAN};
    integrator_get_stats(s->integ, &sm.stats);
    sm.rhs_evaluations = (long)exchange_max(s->comm, (double)sm.stats.rhs_explicit);

    int status = 0;
    if (s->rank == 0) {
        char name[32];
        sm.integrator = settings_choice_name_of("simulation.integrator", p->integrator, name, sizeof name);
        sm.coupling = p->coupling == COUPLING_STAGE ? "stage" : "step";
        double wall = sm.wall = sm.timer[TIMER_TOTAL].max;
        sm.steps_per_second = wall > 0 ? run_steps / wall : 0;
        sm.us_per_robot_step = run_steps > 0 ? 1e6 * wall * s->size / ((double)run_steps * p->n_robots) : 0;
        sm.robot_stages_per_second = wall > 0 ? (double)sm.rhs_evaluations * p->n_robots / wall : 0;
        if (p->n_edges > 0) {
            long k = m.max_edge_error_at[0];
            sm.edge_error = (summary_extreme){true, m.max_edge_error, k, NULL, m.max_edge_error_at[1],
                                              params_time(p, m.max_edge_error_at[1])};
            for (int end = 0; end < 2; ++end) {
                sm.edge_robots[end] = s->form.edges[k][end];
                sm.edge_names[end] = p->robots[s->form.edges[k][end]].name;
            }
            sm.rest_length = s->form.rest_length[k];
        }
        /* not finite: no obstacles (no workspace), or no step checked */
        const double clearance[2] = {m.min_obstacle_clearance, m.min_workspace_clearance};
        const long *at[2] = {m.min_obstacle_clearance_at, m.min_workspace_clearance_at};
        summary_extreme *extreme[2] = {&sm.obstacle_clearance, &sm.workspace_clearance};
        for (int c = 0; c < 2; ++c)
            if (isfinite(clearance[c]))
                *extreme[c] = (summary_extreme){true, clearance[c], at[c][0], p->robots[at[c][0]].name,
                                                at[c][1], params_time(p, at[c][1])};
        integrator_describe(s->integ, sm.integrator_line, sizeof sm.integrator_line);
        if (!s->quiet) summary_print_text(&sm, stdout);
        status = s->no_files ? 0 : summary_write_json(&sm) == 0 ? 0 : 1;
    }
    free(per_rank);
    free(calls);
    /* every rank waits for rank 0's file: a rank that exited early (status 1) would let
       mpirun kill rank 0 in the middle of writing it */
    return exchange_all_ok(s->comm, status == 0) ? 0 : 1;
}

/* ------------------------------------------------------------------------------------ */
/* The time loop                                                                         */
/* ------------------------------------------------------------------------------------ */

int sim_run(sim *s)
{
    const apf_params *p = &s->params;
    const long interval = s->integ->interval, agree_every = sim_stop_interval(p->n_robots);
    progress pr = {.enabled = s->rank == 0 && !s->quiet,
                   .live = isatty(STDERR_FILENO) != 0,
                   .started = timers_now(),
                   .next_step = s->start_step};
    int status = 0;
    s->stop_reason[0] = '\0'; /* set by the failure, on the rank that saw it (reason_from) */
    exchange_counters before, after;
    exchange_get_counters(s->ex, &before);
    integrator_stats initial;
    integrator_get_stats(s->integ, &initial);
    int reason_from = 0; /* the rank that holds the failure's message (stop_reason) */
    long evaluations_before = initial.rhs_explicit + initial.rhs_implicit;

    timers_start(&s->time, TIMER_TOTAL);
    /* a restart's first look was made before its checkpoint: only its metrics again */
    bool looked = s->restarting;
    for (long n = s->start_step, looks = 1;; ++looks) {
        timers_start(&s->time, TIMER_CHECK);
        long robot = find_failure(s);
        bool pending = false;
        if (robot == p->n_robots) add_metrics(s, n, &pending);
        timers_stop(&s->time, TIMER_CHECK);
        if (robot < p->n_robots) {
            report_failure(s, robot, n);
            reason_from = s->pt.owner[robot];
            status = 1;
            break;
        }
        s->steps_done = n;
        if (s->budget_open && !looked) { /* numerics hook: every look, reduced and written on rows; counted as checks */
            timers_start(&s->time, TIMER_CHECK);
            budget_sample(&s->bud, s->dyn.states, params_time(p, n), n % p->output_every == 0 || n == p->steps);
            timers_stop(&s->time, TIMER_CHECK);
        }

        if ((n % p->output_every == 0 || n == p->steps) && !looked) {
            timers_start(&s->time, TIMER_OUTPUT);
            output_rows(&s->out, params_time(p, n), s->y);
            timers_stop(&s->time, TIMER_OUTPUT);
        }
        looked = false;
        if (n == p->steps) break;

        /* every rank stops at the same step: on a signal (cleanly, with a checkpoint) or
         * after a write failure (the message comes at the end) */
        if (looks % agree_every == 0) {
            int signal_number = stop_requested();
            bool write_failed = output_failed(&s->out) || (s->budget_open && budget_failed(&s->bud));
            exchange_agree_stop(s->comm, &signal_number, &write_failed);
            if (write_failed) {
                status = 1;
                break;
            }
            if (signal_number) {
                status = sim_stop_cleanly(s, n, signal_number, &reason_from);
                break;
            }
        }
        if (p->checkpoint_every > 0 && n % p->checkpoint_every == 0 && n != s->start_step &&
            sim_write_checkpoint(s, n, &reason_from) != 0) {
            status = 1;
            break;
        }

        long next = n + interval < p->steps ? n + interval : p->steps;
        diagnostics diag;
        diagnostics_init(&diag);
        timers_start(&s->time, TIMER_COMPUTE);
        int advanced = integrator_advance(s->integ, next, &diag);
        timers_stop(&s->time, TIMER_COMPUTE);
        if (pending) edge_metric_at(s, s->track_at, n);
        if (diag.count > 0) {
            diagnostics_print(&diag, stderr);
            fflush(stderr);
        }
        for (int k = 0; advanced != 0 && k < diag.count; ++k) /* the messages, one a line */
            snprintf(s->stop_reason + strlen(s->stop_reason), sizeof s->stop_reason - strlen(s->stop_reason),
                     "%s%s", k ? "\n" : "", diag.messages[k]);
        diagnostics_destroy(&diag);
        if (advanced != 0) {
            reason_from = exchange_first_failure(s->comm, s->stop_reason[0] == '\0'); /* the lowest failing rank */
            if (reason_from < 0) reason_from = 0;
            status = 1;
            break;
        }
        n = next;
        for (int h = 0; h < s->n_hooks; ++h)
            if (s->hooks[h]->points & (1u << SIM_AT_STEP)) s->hooks[h]->call(s, s->hook_states[h], SIM_AT_STEP, n);
        progress_update(&pr, s, n);
    }
    timers_stop(&s->time, TIMER_TOTAL);
    if (pr.enabled && pr.live && timers_now() - pr.started >= 1.0) fputc('\n', stderr);

    timers_start(&s->time, TIMER_OUTPUT);
    bool written = output_close(&s->out) == 0;
    if (s->budget_open) { /* numerics hook */
        written = budget_close(&s->bud) == 0 && written;
    }
    timers_stop(&s->time, TIMER_OUTPUT);
    s->time.calls[TIMER_OUTPUT]--; /* calls count rows, not the close */
    /* one message, from the lowest rank that failed; every rank exits 1 */
    int failing = exchange_first_failure(s->comm, written);
    if (failing >= 0) {
        if (s->rank == failing) {
            fprintf(stderr, "apfsim: error: writing the output files in %s failed: %s\n", p->output_dir,
                    s->out.failed || !s->budget_open ? s->out.error : budget_error(&s->bud));
            fflush(stderr);
        }
        if (status == 0) { /* the first failure is the run's reason */
            if (s->rank == failing)
                set_reason(s, "writing the output files in %s failed: %s", p->output_dir,
                           s->out.failed || !s->budget_open ? s->out.error : budget_error(&s->bud));
            reason_from = failing;
        }
        status = 1;
    }
    /* the exchanges inside the steps are theirs; compute is the rest */
    exchange_get_counters(s->ex, &after);
    exchange_counters loop = {after.calls - before.calls, after.seconds - before.seconds,
                              after.bytes_sent - before.bytes_sent};
    s->time.elapsed[TIMER_EXCHANGE] = loop.seconds;
    s->time.calls[TIMER_EXCHANGE] = loop.calls;
    s->time.elapsed[TIMER_COMPUTE] -= loop.seconds;
    integrator_stats st;
    integrator_get_stats(s->integ, &st);
    s->time.calls[TIMER_COMPUTE] = st.rhs_explicit + st.rhs_implicit - evaluations_before;
    /* how the run ended, the same on every rank, for the summary (status is: every path
     * above agreed on it); a clean stop's reason is already everywhere */
    if (status == 0) snprintf(s->stop_reason, sizeof s->stop_reason, "completed");
    if (status == 1) {
        if (s->rank == reason_from && !s->stop_reason[0]) snprintf(s->stop_reason, sizeof s->stop_reason, "failed");
        exchange_share_text(s->comm, reason_from, s->stop_reason, sizeof s->stop_reason);
    }
    s->exit_status = status;
    if (print_summary(s, &loop) != 0) status = 1;
    return status;
}

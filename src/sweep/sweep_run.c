/* The sweep's groups and its dispatcher (see sweep_run.h).
 *
 *   - every rank reads the base case (CONFIG and the --sets) and the sweep file; a problem
 *     of either is reported by rank 0 and every rank exits 1 before any member runs;
 *   - rank 0 prepares DIR (an earlier sweep is refused without --overwrite or --resume;
 *     --resume reads its table), writes DIR/run.cfg, opens the table;
 *   - the world splits into groups of ranks_per_member (group g: world ranks g R ..
 *     g R + R - 1); each group's rank 0 (its leader) asks world rank 0 for a member, the
 *     group runs it on the group's communicator, the leader sends the row back with the
 *     next request. World rank 0 leads group 0 and runs members too: it answers the
 *     requests between its own members' steps (a SIM_AT_STEP hook that polls) and between
 *     members, so no rank sits idle as a dispatcher;
 *   - a member is CONFIG with the base --sets, then the member's values as --sets, run by
 *     sim_init / sim_run: the same figures as apfsim CONFIG --set ... run alone. It
 *     prints nothing (its messages are the reasons in the table);
 *   - a signal (SIGINT, SIGTERM) is held while members run: no new member is handed out,
 *     the members in flight finish, the table is written, every rank exits 128 + signal. */
#define _POSIX_C_SOURCE 200809L
#include "base/file_write.h"
#include "sweep/sweep_run.h"

#include "api/api_program.h"
#include "apfsim/apfsim.h"
#include "base/diagnostics.h"
#include "base/timers.h"
#include "config/config.h"
#include "io/failure.h"
#include "io/output.h"
#include "run/stop.h"
#include "sweep/sweep_file.h"
#include "sweep/sweep_table.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#ifndef APFSIM_VERSION
#define APFSIM_VERSION "unknown"
#endif

enum { TAG_RESULT = 7101, TAG_ASSIGN = 7102 };
enum { POLL_EVERY = 16 }; /* steps between rank 0's looks for requests */

/* What a rank knows of the sweep. */
typedef struct sweep_context {
    const cli_options *options;
    apf_comm *world, *group; /* the job; this rank's group (owned) */
    int rank, size;            /* in world */
    int group_rank, groups;    /* in its group; the number of groups */
    sweep_spec spec;
    const char **overrides;    /* base --sets, then a member's, then the output format's */
    int n_base;
    char (*sets)[SWEEP_SET_MAX];
    char dir[APF_PATH_MAX];
    /* rank 0: the dispatcher and the table */
    sweep_table table;
    long next;                 /* the lowest member not yet handed out (or held) */
    int signal_number;         /* the first signal seen (here or reported by a leader) */
    int leaders_running;       /* other groups' leaders not yet told to stop */
    long members_run, failed;  /* this invocation's */
    double started, last_progress;
    bool progress_live, progress_shown;
} sweep_context;

/* ------------------------------------------------------------------------------------ */
/* Rank 0: handing out members, keeping rows, progress                                   */
/* ------------------------------------------------------------------------------------ */

/* The next member to run, or -1 (none left, or stopping). */
static long take_next(sweep_context *c)
{
    int signal_number = stop_received();
    if (signal_number && !c->signal_number) c->signal_number = signal_number;
    if (c->signal_number) return -1;
    while (c->next < c->spec.members && c->table.status[c->next] >= 0)
        ++c->next;
    return c->next < c->spec.members ? c->next++ : -1;
}

static void keep_row(sweep_context *c, const sweep_result *r)
{
    if (r->member < 0) return;
    char *line = sweep_table_format(&c->spec, r);
    if (!line) return;
    sweep_table_add(&c->table, r->member, r->status, line);
    c->members_run++;
    if (r->status != APF_OK) c->failed++;
}

static void progress(sweep_context *c, bool last)
{
    double now = timers_now(), elapsed = now - c->started;
    double every = c->progress_live ? 1.0 : 10.0;
    if (elapsed < 1.0 || (!last && now - c->last_progress < every)) return;
    if (last && !c->progress_shown) return; /* a sweep of under a second stays silent */
    c->last_progress = now;
    c->progress_shown = true;
    long done = c->table.done, total = c->spec.members;
    double rate = elapsed > 0 ? (double)c->members_run / elapsed : 0;
    double left = rate > 0 ? (double)(total - done) / rate : 0;
    fprintf(stderr, "%sapfsim: sweep %ld/%ld members, %ld failed, %.1f members/s, about %.0f s left%s",
            c->progress_live ? "\r" : "", done, total, c->failed, rate, left,
            c->progress_live && !last ? "   " : "\n");
    fflush(stderr);
}

/* A leader's request (its last row, or member -1): keep the row, answer with a member. */
static void answer(sweep_context *c, int source, const sweep_result *r)
{
    keep_row(c, r);
    if (r->signal_number && !c->signal_number) c->signal_number = r->signal_number;
    long next = take_next(c);
    if (next < 0) c->leaders_running--;
    exchange_ensemble_send(c->world, source, TAG_ASSIGN, &next, sizeof next);
}

/* Every request waiting, answered (rank 0; between steps and between members). */
static void poll_requests(sweep_context *c)
{
    int source;
    while (c->leaders_running > 0 && exchange_ensemble_probe(c->world, TAG_RESULT, &source)) {
        sweep_result r;
        exchange_ensemble_recv(c->world, source, TAG_RESULT, &r, sizeof r);
        answer(c, source, &r);
    }
    progress(c, false);
}

/* ------------------------------------------------------------------------------------ */
/* One member, on the group's communicator                                               */
/* ------------------------------------------------------------------------------------ */

/* The member's watch, at every step (the library's step callback): the centroid's
 * arrival, and world rank 0's answers to the other groups' requests. */
typedef struct member_watch {
    sweep_context *c;
    double radius;
    bool inside;      /* the centroid within the radius at the last step seen */
    double entered_t; /* when it last came inside */
    bool poll;        /* world rank 0 with other groups: answer requests */
} member_watch;

/* A look at the run's step (collective: every rank of the member makes it). */
static void watch_look(member_watch *w, apf_run *run, long step)
{
    apf_metrics m;
    apf_get_metrics(run, &m);
    bool inside = m.centroid_distance <= w->radius;
    if (inside && !w->inside) w->entered_t = m.time;
    w->inside = inside;
    if (w->poll && step % POLL_EVERY == 0) poll_requests(w->c);
}

static int watch_step(apf_run *run, long step, void *user)
{
    watch_look(user, run, step);
    return 0;
}

/* The member's stderr goes nowhere while it runs: its messages are the row's reason. */
static int quiet_begin(void)
{
    fflush(stderr);
    int saved = dup(STDERR_FILENO);
    int null = open("/dev/null", O_WRONLY);
    if (saved >= 0 && null >= 0) dup2(null, STDERR_FILENO);
    if (null >= 0) close(null);
    return saved;
}

static void quiet_end(int saved)
{
    fflush(stderr);
    if (saved < 0) return;
    dup2(saved, STDERR_FILENO);
    close(saved);
}

/* A kind's name (apf_outcome's) as the table's status. */
static int status_of_outcome(const char *outcome)
{
    int kind = failure_of_name(outcome, strlen(outcome));
    return kind >= 0 ? kind : APF_FAIL_OTHER;
}

/* The row's figures of a run at its end (before apf_finish: collective). */
static void take_figures(apf_run *run, sweep_result *r)
{
    apf_metrics m;
    apf_get_metrics(run, &m);
    r->steps = m.steps_done;
    r->t = m.time_done;
    r->final_distance = m.centroid_distance;
    r->max_formation_error = isfinite(m.max_formation_error) ? m.max_formation_error : NAN;
    r->min_obstacle_clearance = isfinite(m.min_obstacle_clearance) ? m.min_obstacle_clearance : NAN;
    r->min_workspace_clearance = isfinite(m.min_workspace_clearance) ? m.min_workspace_clearance : NAN;
    r->min_robot_separation = isfinite(m.min_robot_separation) ? m.min_robot_separation : NAN;
    r->saturated_stages = m.saturated_stages;
    if (m.safety_on) {
        r->safety_filtered_stages = (double)m.safety_filtered_stages;
        r->safety_saturated_stages = (double)m.safety_saturated_stages;
        r->safety_infeasible_stages = (double)m.safety_infeasible_stages;
        r->safety_min_h = m.safety_min_h;
    }
}

/* One member: CONFIG with the base --sets and the member's, run through the library as
 * `apfsim CONFIG --set ...` runs alone, on the group's communicator, quiet. */
static void run_member(sweep_context *c, long member, sweep_result *r)
{
    memset(r, 0, sizeof *r);
    r->member = member;
    r->t = r->final_distance = r->t_arrival = r->max_formation_error = NAN;
    r->min_obstacle_clearance = r->min_workspace_clearance = r->min_robot_separation = NAN;
    r->safety_filtered_stages = r->safety_saturated_stages = r->safety_infeasible_stages = r->safety_min_h = NAN;
    double started = timers_now();
    const sweep_spec *spec = &c->spec;

    double values[2 * (SWEEP_AXES_MAX + 64)];
    sweep_member_values(spec, member, values);
    int n = c->n_base;
    int n_sets = sweep_member_sets(spec, values, c->sets);
    for (int i = 0; i < n_sets; ++i)
        c->overrides[n++] = c->sets[i];
    /* the table's figures need no trajectory: "none" and "summary" write none */
    if (spec->keep == SWEEP_KEEP_SUMMARY) c->overrides[n++] = "simulation.output_format=none";
    char dir[APF_PATH_MAX]; /* DIR is at most APF_PATH_MAX - 33 characters (read_inputs) */
    snprintf(dir, sizeof dir, "%.*s/members/%ld", (int)sizeof dir - 33, c->dir, member);
    /* DIR/members/<k> is this sweep's (the sweep refused an earlier one) */
    apf_open_options options = {.output_dir = spec->keep == SWEEP_KEEP_NONE ? c->dir : dir,
                                .overwrite = 1, .quiet = 1, .no_files = spec->keep == SWEEP_KEEP_NONE};

    int saved = quiet_begin();
    apf_run *run = NULL;
    if (api_open_file_on(c->group, c->options->config_path, c->overrides, n, &options, &run) != APF_SUCCESS) {
        /* refused (its kind: "invalid", "unstable"), or failed at its first look */
        r->status = status_of_outcome(apf_open_outcome());
        snprintf(r->reason, sizeof r->reason, "%s", apf_open_reason());
        quiet_end(saved);
        r->wall_s = timers_now() - started;
        return;
    }
    member_watch watch = {.c = c, .radius = spec->arrival_radius, .entered_t = NAN,
                          .poll = c->rank == 0 && c->groups > 1};
    watch_look(&watch, run, apf_current_step(run)); /* the first look's */
    apf_set_step_callback(run, watch_step, &watch);
    apf_step(run, apf_last_step(run)); /* a failure ends it early: the figures say where */
    take_figures(run, r);
    apf_finish(run);
    r->status = status_of_outcome(apf_outcome(run)); /* never stopped by a signal: held */
    snprintf(r->reason, sizeof r->reason, "%s", apf_end_reason(run));
    r->arrived = r->status == APF_OK && watch.inside;
    r->t_arrival = r->arrived ? watch.entered_t : NAN;
    apf_destroy(run);
    quiet_end(saved);
    r->wall_s = timers_now() - started;
}

/* ------------------------------------------------------------------------------------ */
/* The loops                                                                             */
/* ------------------------------------------------------------------------------------ */

/* A group's leader other than world rank 0, and its group: ask, run, send back. */
static void group_loop(sweep_context *c)
{
    sweep_result r;
    memset(&r, 0, sizeof r);
    r.member = -1;
    for (;;) {
        long next = -1;
        if (c->group_rank == 0) {
            r.signal_number = stop_received();
            exchange_ensemble_send(c->world, 0, TAG_RESULT, &r, sizeof r);
            exchange_ensemble_recv(c->world, 0, TAG_ASSIGN, &next, sizeof next);
        }
        exchange_ensemble_bcast(c->group, &next, sizeof next);
        if (next < 0) return;
        run_member(c, next, &r);
    }
}

/* World rank 0 (and its group): run members, answer the others, then wait for them. */
static void dispatch_loop(sweep_context *c)
{
    for (;;) {
        poll_requests(c);
        long next = take_next(c);
        exchange_ensemble_bcast(c->group, &next, sizeof next);
        if (next < 0) break;
        sweep_result r;
        run_member(c, next, &r);
        keep_row(c, &r);
    }
    while (c->leaders_running > 0) { /* the others finish what they run */
        sweep_result r;
        int source;
        exchange_ensemble_recv_any(c->world, TAG_RESULT, &r, sizeof r, &source);
        answer(c, source, &r);
        progress(c, false);
    }
}

/* ------------------------------------------------------------------------------------ */
/* Before the members: the base case, the sweep file, DIR                                */
/* ------------------------------------------------------------------------------------ */

/* Rank 0 prints diag; every rank learns whether any problem was found (ok everywhere). */
static bool all_fine(sweep_context *c, const diagnostics *diag)
{
    bool ok = exchange_all_ok(c->world, diag->count == 0);
    if (!ok && c->rank == 0) {
        diagnostics_print(diag, stderr);
        fflush(stderr);
    }
    return ok;
}

/* DIR: an earlier sweep refused (or removed with --overwrite; kept with --resume). */
static int prepare_directory(sweep_context *c, const apf_params *base, diagnostics *diag)
{
    static const char *const files[] = {"sweep.csv", "sweep.pending.csv", "sweep.json", "sweep.csv.tmp",
                                        "sweep.pending.csv.tmp", "sweep.json.tmp"};
    char path[APF_PATH_MAX + 64];
    snprintf(path, sizeof path, "%s/sweep.csv", c->dir);
    bool earlier = access(path, F_OK) == 0;
    if (c->options->resume) {
        if (!earlier) {
            diagnostics_add(diag, "%s: no table to resume (--resume continues a sweep in %s)", path, c->dir);
            return -1;
        }
    } else if (earlier && !c->options->overwrite) {
        diagnostics_add(diag, "%s holds an earlier sweep (sweep.csv); pass --overwrite to replace it, --resume "
                              "to run its missing members, or choose another -o DIR",
                        c->dir);
        return -1;
    } else if (earlier) {
        for (size_t i = 0; i < sizeof files / sizeof files[0]; ++i) {
            snprintf(path, sizeof path, "%s/%s", c->dir, files[i]);
            if (unlink(path) != 0 && errno != ENOENT) {
                diagnostics_add(diag, "%s: cannot remove the earlier sweep's file (--overwrite): %s", path,
                                strerror(errno));
                return -1;
            }
        }
    }
    /* DIR and DIR/members exist before any member: output_open makes no directory of ours */
    snprintf(path, sizeof path, "%s%s", c->dir, c->spec.keep != SWEEP_KEEP_NONE ? "/members" : "");
    if (file_make_directories(path) != 0) {
        diagnostics_add(diag, "%s: cannot create the directory: %s", path, strerror(errno));
        return -1;
    }
    apf_params config = *base; /* shallow: written, not changed */
    snprintf(config.output_dir, sizeof config.output_dir, "%s", c->dir);
    if (output_write_config(&config, diag) != 0) return -1;
    if (sweep_table_init(&c->table, &c->spec, c->dir) != 0) {
        diagnostics_add(diag, "out of memory for the table of %ld members", c->spec.members);
        return -1;
    }
    if (c->options->resume && sweep_table_resume(&c->table, diag) != 0) return -1;
    return sweep_table_open(&c->table, diag);
}

static int read_inputs(sweep_context *c, apf_params *base)
{
    diagnostics diag;
    diagnostics_init(&diag);
    const cli_options *o = c->options;
    if (o->restart_path)
        diagnostics_add(&diag, "--sweep with --restart: a sweep does not continue checkpoints (--resume runs the "
                               "members missing from its table)");
    else if (o->check)
        diagnostics_add(&diag, "--sweep with --check: check the base case alone (apfsim --check CONFIG)");
    if (diag.count == 0) config_load(o->config_path, o->overrides, o->n_overrides, base, &diag);
    if (diag.count == 0) sweep_read(o->sweep_path, base, &c->spec, &diag);
    if (diag.count == 0) {
        if (c->size % c->spec.ranks_per_member != 0)
            diagnostics_add_at(&diag, o->sweep_path, c->spec.ranks_per_member_line, "sweep.ranks_per_member",
                               "expected a divisor of the %d ranks (mpirun -np), got %ld", c->size,
                               c->spec.ranks_per_member);
        else if (c->spec.ranks_per_member > base->n_robots)
            diagnostics_add_at(&diag, o->sweep_path, c->spec.ranks_per_member_line, "sweep.ranks_per_member",
                               "expected at most the %" PRId64 " robots (a rank needs one), got %ld", base->n_robots,
                               c->spec.ranks_per_member);
    }
    const char *dir = o->output_dir ? o->output_dir : base->output_dir;
    if (diag.count == 0 && (!dir[0] || strlen(dir) >= sizeof c->dir - 32))
        diagnostics_add(&diag, "-o %s: expected a directory name of 1 to %zu characters", dir, sizeof c->dir - 33);
    snprintf(c->dir, sizeof c->dir, "%s", dir);
    if (!all_fine(c, &diag)) {
        diagnostics_destroy(&diag);
        return 1;
    }
    if (c->rank == 0) prepare_directory(c, base, &diag);
    bool ok = all_fine(c, &diag);
    diagnostics_destroy(&diag);
    return ok ? 0 : 1;
}

int sweep_main(const cli_options *options, apf_comm *world)
{
    sweep_context c = {.options = options, .world = world};
    c.rank = exchange_rank(world);
    c.size = exchange_size(world);
    c.started = timers_now();
    c.progress_live = isatty(STDERR_FILENO) != 0;
    stop_install();
    stop_hold(true); /* the members run on; the sweep stops between them */
    apf_params base;
    memset(&base, 0, sizeof base);
    int status = read_inputs(&c, &base);
    params_destroy(&base);
    if (status != 0) {
        if (c.rank == 0) sweep_table_destroy(&c.table);
        sweep_destroy(&c.spec);
        return status;
    }
    c.n_base = options->n_overrides;
    c.overrides = calloc((size_t)(options->n_overrides + SWEEP_AXES_MAX + 64 + 2), sizeof *c.overrides);
    c.sets = calloc(SWEEP_AXES_MAX + 64, sizeof *c.sets);
    bool ok = exchange_all_ok(world, c.overrides && c.sets);
    long rpm = c.spec.ranks_per_member;
    c.groups = (int)(c.size / rpm);
    c.group = ok ? exchange_split(world, (int)(c.rank / rpm), c.rank) : NULL;
    ok = exchange_all_ok(world, c.group != NULL) && ok;
    if (ok) {
        for (int i = 0; i < options->n_overrides; ++i)
            c.overrides[i] = options->overrides[i];
        c.group_rank = exchange_rank(c.group);
        c.leaders_running = c.groups - 1;
        if (c.rank == 0) dispatch_loop(&c);
        else group_loop(&c);
    }
    /* every rank learns how the sweep ended */
    int signal_number = (int)exchange_max(world, (double)(c.rank == 0 ? c.signal_number : 0));
    status = ok ? (signal_number ? 128 + signal_number : 0) : 1;
    if (c.rank == 0 && ok) {
        progress(&c, true);
        char stopped[64] = "";
        if (signal_number) snprintf(stopped, sizeof stopped, "interrupted by %s", stop_signal_name(signal_number));
        bool written = sweep_table_close(&c.table) == 0;
        sweep_summary sm = {.version = APFSIM_VERSION, .config_path = options->config_path,
                            .sweep_path = options->sweep_path, .base_sets = options->overrides,
                            .n_base_sets = options->n_overrides, .ranks = c.size, .groups = c.groups,
                            .wall_s = timers_now() - c.started, .members_run = c.members_run,
                            .exit_status = status, .stopped = signal_number ? stopped : NULL};
        written = sweep_table_write_json(&c.table, &sm) == 0 && written;
        if (!written) {
            fprintf(stderr, "apfsim: error: %s\n", c.table.error);
            status = 1;
        } else if (signal_number) {
            fprintf(stderr, "apfsim: sweep stopped by %s: %ld of %ld members in %s/sweep.csv (--resume runs the rest)\n",
                    stop_signal_name(signal_number), c.table.done, c.spec.members, c.dir);
        }
    }
    status = (int)exchange_max(world, (double)status);
    if (c.group) exchange_comm_free(c.group);
    if (c.rank == 0) sweep_table_destroy(&c.table);
    free(c.overrides);
    free(c.sets);
    sweep_destroy(&c.spec);
    return status;
}

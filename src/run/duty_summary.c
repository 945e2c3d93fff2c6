/* The summary duty, once the run's status and reason are settled: every figure of the
 * summary (io/summary.h), reduced and gathered over the ranks; rank 0 prints the text (not
 * with -q) and writes DIR/summary.json (always). */
#include "run/duties.h"

#include "config/settings.h"
#include "io/summary.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#ifndef APFSIM_VERSION
#define APFSIM_VERSION "unknown"
#endif

/* min / avg / max over ranks of a value. */
/* Edge k's ends and rest length (ends[2]): from the whole formation, or, for a spread
 * swarm, from the rank that counts it (a sum over ranks of one nonzero term: exact). */
static void edge_of(const sim *s, apf_index k, double ends[3])
{
    if (!s->params.spread) {
        ends[0] = s->form.edges[k][0]; /* a whole swarm's: int indices */
        ends[1] = s->form.edges[k][1];
        ends[2] = s->form.rest_length[k];
        return;
    }
    const formation_part *part = &s->pt.part;
    for (int e = 0; e < part->n_edges; ++e)
        if (formation_part_counts(part, e) && formation_part_global(part, e) == k) {
            ends[0] = (double)s->pt.global[part->edge[e].i]; /* < 2^53: exact */
            ends[1] = (double)s->pt.global[part->edge[e].j];
            ends[2] = part->edge[e].rest;
        }
    exchange_sum_many(s->comm, ends, 3);
}

/* Robot k's name into name, on every rank: computed or in the params, or (a spread file
 * layout) from its owner. Collective. */
static void name_of(const sim *s, apf_index k, char name[APF_NAME_MAX])
{
    char buffer[APF_NAME_MAX];
    const char *known = params_robot_name(&s->params, k, buffer);
    snprintf(name, APF_NAME_MAX, "%s", known ? known : "");
    if (!params_names_on_owners(&s->params)) return;
    int owner = (int)exchange_max(s->comm, known ? s->rank : -1);
    exchange_share_text(s->comm, owner, name, APF_NAME_MAX);
}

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
static int print_summary(sim *s)
{
    const apf_params *p = &s->params;
    sim_metrics m;
    duty_checks_metrics(s, &m);
    char checkpoint_file[APF_PATH_MAX + 32];
    checkpoint_path(p, checkpoint_file, sizeof checkpoint_file);
    summary sm = {.version = APFSIM_VERSION, .config_path = p->config_path, .robots = p->n_robots,
                  .ranks = s->size, .h = params_step(p), .exit_status = s->end.exit_status,
                  .failure = s->end.failure, .reason = s->end.reason, .start_step = s->start_step,
                  .checkpoint = s->checkpointed ? checkpoint_file : NULL, .steps_done = s->steps_done, .steps_planned = p->steps,
                  .t_start = p->t_start, .t_reached = params_time(p, s->steps_done), .t_end = p->t_end,
                  .budget = duty_budget_of(s), .replicated = s->pt.replicated,
                  .ghosts_total = s->ghosts_total, .integrator_name = integrator_name(s->integ),
                  .output_format = p->output_format, .output_dir = p->output_dir,
                  .rows_written = s->out.rows_written, .spread = p->spread,
                  .edges = p->n_edges};
    /* a whole swarm is on every rank at setup; a spread one's ranks count their records */
    sm.held_robots = p->spread ? (long)exchange_max(s->comm, (double)s->held.robots_peak) : p->n_robots;
    sm.held_edges = p->spread ? (long)exchange_max(s->comm, (double)s->held.edges_peak) : p->n_edges;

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
    double bytes = (double)s->loop_counters.bytes_sent / steps, ghosts = (double)partition_ghosts(&s->pt);
    spread(s, bytes, spread3);
    sm.bytes_per_step = (summary_spread){spread3[0], spread3[1], spread3[2], column[TIMER_COUNT]};
    spread(s, ghosts, spread3);
    sm.ghosts = (summary_spread){spread3[0], spread3[1], spread3[2], column[TIMER_COUNT + 1]};
    if (gathered) {
        gather(s, bytes, column[TIMER_COUNT]);
        gather(s, ghosts, column[TIMER_COUNT + 1]);
    }

    sim_centroid(s, sm.centroid);
    sm.target[0] = p->target[0];
    sm.target[1] = p->target[1];
    /* with goals of their own: the centroid's distance to the goals' centroid */
    sm.goals = s->dyn.goal != NULL;
    sm.goal_centroid[0] = s->dyn.goal_centroid[0];
    sm.goal_centroid[1] = s->dyn.goal_centroid[1];
    sm.centroid_distance = hypot(sm.centroid[0] - sm.goal_centroid[0], sm.centroid[1] - sm.goal_centroid[1]);
    sm.dimension = s->dyn.dimension;
    if (sm.dimension == 3) { /* the centroid's z (collective), the distance in R^3 */
        sim_centroid_z(s, &sm.centroid[2]);
        sm.target[2] = p->target[2];
        sm.goal_centroid[2] = s->dyn.goal_centroid[2];
        double dx = sm.centroid[0] - sm.goal_centroid[0], dy = sm.centroid[1] - sm.goal_centroid[1];
        double dz = sm.centroid[2] - sm.goal_centroid[2];
        sm.centroid_distance = sqrt(dx * dx + dy * dy + dz * dz);
    }
    sm.max_goal_distance = sim_max_goal_distance(s);
    integrator_get_stats(s->integ, &sm.stats);
    sm.rhs_evaluations = (long)exchange_max(s->comm, (double)sm.stats.rhs_explicit);
    sm.limited = s->dyn.limited;
    sm.max_acceleration = s->dyn.max_acceleration;
    sm.saturated_stages = exchange_sum_index(s->comm, (apf_index)s->dyn.saturated);
    safety_ledger ledger; /* the safety filter's (collective) */
    safety_filter_ledger(s->dyn.filter, s->comm, &ledger);
    sm.safety = ledger.on;
    sm.safety_distance = p->safety_distance_bodies ? NAN : p->safety_distance;
    sm.safety_gamma = p->safety_gamma;
    sm.safety_range = p->safety_range;
    sm.safety_right_hand = p->safety_deadlock == SAFETY_DEADLOCK_RIGHT_HAND;
    sm.safety_deflection = p->safety_deflection;
    sm.safety_filtered = ledger.filtered, sm.safety_saturated = ledger.saturated;
    sm.safety_infeasible = ledger.infeasible, sm.safety_h_min = ledger.h_min;

    double edge[3] = {0, 0, 0}; /* the worst edge's ends and rest length */
    if (p->n_edges > 0) edge_of(s, m.max_edge_error_at[0], edge);
    char edge_names[2][APF_NAME_MAX] = {"", ""}, clearance_names[2][APF_NAME_MAX] = {"", ""};
    for (int end = 0; end < 2 && p->n_edges > 0; ++end)
        name_of(s, (apf_index)edge[end], edge_names[end]);
    const double clearance[2] = {m.min_obstacle_clearance, m.min_workspace_clearance};
    const apf_index *at[2] = {m.min_obstacle_clearance_at, m.min_workspace_clearance_at};
    for (int c = 0; c < 2; ++c) /* not finite: no obstacles (no workspace), or no step checked */
        if (isfinite(clearance[c])) name_of(s, at[c][0], clearance_names[c]);
    contact_figures contact; /* robot-robot contact (duty_contact.c) */
    duty_contact_figures(s, &contact);
    char separation_names[2][APF_NAME_MAX] = {"", ""};
    bool separated = contact.on && contact.min_separation < HUGE_VAL;
    for (int end = 0; end < 2 && separated; ++end)
        name_of(s, contact.min_separation_at[end], separation_names[end]);
    int status = 0;
    if (s->rank == 0) {
        if (contact.on) {
            sm.contact_mode = contact.mode == CONTACT_STOP ? "stop" : "count";
            sm.contacts = contact.contacts;
            if (separated) {
                long step = (long)contact.min_separation_at[2];
                sm.min_separation = (summary_extreme){true, contact.min_separation, contact.min_separation_at[0],
                                                      separation_names[0], step, params_time(p, step)};
                for (int end = 0; end < 2; ++end) {
                    sm.separation_robots[end] = contact.min_separation_at[end];
                    sm.separation_names[end] = separation_names[end];
                }
            }
        }
        char name[32];
        sm.integrator = settings_choice_name_of("simulation.integrator", p->integrator, name, sizeof name);
        sm.coupling = p->coupling == COUPLING_STAGE ? "stage" : "step";
        double wall = sm.wall = sm.timer[TIMER_TOTAL].max;
        sm.steps_per_second = wall > 0 ? (double)run_steps / wall : 0;
        sm.us_per_robot_step =
            run_steps > 0 ? 1e6 * wall * s->size / ((double)run_steps * (double)p->n_robots) : 0;
        sm.robot_stages_per_second = wall > 0 ? (double)sm.rhs_evaluations * (double)p->n_robots / wall : 0;
        if (p->n_edges > 0) {
            apf_index k = m.max_edge_error_at[0];
            sm.edge_error = (summary_extreme){true, m.max_edge_error, k, NULL, m.max_edge_error_at[1],
                                              params_time(p, m.max_edge_error_at[1])};
            for (int end = 0; end < 2; ++end) {
                sm.edge_robots[end] = (apf_index)edge[end]; /* < 2^53: exact in the doubles summed */
                sm.edge_names[end] = edge_names[end];
            }
            sm.rest_length = edge[2];
        }
        summary_extreme *extreme[2] = {&sm.obstacle_clearance, &sm.workspace_clearance};
        for (int c = 0; c < 2; ++c)
            if (isfinite(clearance[c]))
                *extreme[c] = (summary_extreme){true, clearance[c], at[c][0],
                                                clearance_names[c],
                                                at[c][1], params_time(p, at[c][1])};
        integrator_describe(s->integ, sm.integrator_line, sizeof sm.integrator_line);
        if (!s->options.quiet) summary_print_text(&sm, stdout);
        status = s->options.no_files ? 0 : summary_write_json(&sm) == 0 ? 0 : 1; /* a sweep member's may be none */
    }
    free(per_rank);
    free(calls);
    /* every rank waits for rank 0's file: a rank that exited early (status 1) would let
       mpirun kill rank 0 in the middle of writing it */
    return exchange_all_ok(s->comm, status == 0) ? 0 : 1;
}

static int summary_call(sim *s, void *state, sim_point point, long step)
{
    (void)state;
    (void)point;
    (void)step;
    return print_summary(s);
}

static const sim_hook summary_hook = {
    .name = "summary",
    .points = SIM_POINT(SIM_AT_FINISH),
    .call = summary_call,
};

int duty_summary_register(sim *s) { return sim_add_hook(s, &summary_hook, NULL); }

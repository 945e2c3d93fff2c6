/* The checks and metrics duty: at every look each rank checks its robots (finite, in free
 * space; with Allgather every rank holds every state and checks all robots, without
 * communication, else its own, and the ranks agree on the lowest failing robot: its owner
 * reports, all stop at the same step), then adds its robots and edges to the run's
 * metrics (the largest formation error, the smallest clearances, with where and when),
 * which it keeps in its state and its checkpoint section "metrics". */
#include "run/duties.h"

#include "base/diagnostics.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

enum { REGION_NOT_FINITE = -2 };

typedef struct checks {
    sim_metrics metrics; /* this rank's part (rank 0's holds a restart's figures so far) */
    bool pending;        /* the edge metric of step pending_step is tracked by the next force evaluation */
    long pending_step;
    int track_at; /* where the edge metric rose in that evaluation (a part index), or -1 */
    const sim *s; /* for the checkpoint section's reduction */
    bool bodies;  /* some robot has a body_radius > 0: the checks and clearances use the bodies */
} checks;

static const sim_hook checks_hook;

/* The lowest robot (global index) whose state is not finite or not in free space, or
 * n_robots: of all robots with Allgather (each rank holds them all, and finds the same),
 * else agreed over the ranks' own robots. */
/* find_failure in 3-D: balls of the robots' body radii (0: points) against the balls. */
static apf_index find_failure_3d(const sim *s, bool bodies)
{
    int from = s->pt.replicated ? 0 : s->pt.offset;
    int to = s->pt.replicated ? s->pt.n_local : s->pt.offset + s->pt.n_owned;
    apf_index found = s->params.n_robots;
    for (int l = from; l < to; ++l) {
        const double *y = s->dyn.states + 6 * (size_t)l;
        bool finite = true;
        for (int c = 0; c < 6; ++c)
            finite = finite && isfinite(y[c]);
        if (!finite ||
            (s->pot.n_discs > 0 &&
             potential_locate_body_3d(&s->pot, y, bodies ? params_robot_radius(&s->params, s->pt.global[l]) : 0) >= 0)) {
            found = s->pt.global[l];
            break;
        }
    }
    return s->pt.replicated ? found : exchange_min_long(s->comm, found);
}

static apf_index find_failure(const sim *s, bool bodies)
{
    if (s->dyn.dimension == 3) return find_failure_3d(s, bodies);
    const double *states = s->dyn.states;
    int from = s->pt.replicated ? 0 : s->pt.offset;
    int to = s->pt.replicated ? s->pt.n_local : s->pt.offset + s->pt.n_owned;
    apf_index found = s->params.n_robots;
    const bool discs = s->pot.n_discs > 0;
    for (int l = from; l < to; ++l) {
        const double *y = states + STATE_PER_ROBOT * (size_t)l;
        if (!isfinite(y[0]) || !isfinite(y[1]) || !isfinite(y[2]) || !isfinite(y[3]) ||
            (discs && potential_locate_body(&s->pot, y, bodies ? params_robot_radius(&s->params, s->pt.global[l]) : 0) >= 0)) {
            found = s->pt.global[l];
            break;
        }
    }
    return s->pt.replicated ? found : exchange_min_long(s->comm, found); /* long: 64 bits */
}

/* The failure's kind and message, by the owner of the robot; they are also the run's end
 * there (the summary's "failure" and "reason"). */
/* report_failure in 3-D. */
static void report_failure_3d(sim *s, apf_index robot, long step)
{
    const apf_params *p = &s->params;
    const double *y = s->dyn.states + 6 * (size_t)partition_owned_local(&s->pt, robot);
    bool finite = true;
    for (int c = 0; c < 6; ++c)
        finite = finite && isfinite(y[c]);
    double body = params_robot_radius(p, robot);
    int region = finite ? potential_locate_body_3d(&s->pot, y, body) : REGION_NOT_FINITE;
    double t = params_time(p, step);
    char buffer[APF_NAME_MAX];
    const char *name = params_robot_name(p, robot, buffer);
    if (region == REGION_NOT_FINITE)
        sim_fail(s, APF_FAIL_NON_FINITE,
                 "robot %s: non-finite state (x = %g, y = %g, z = %g, vx = %g, vy = %g, vz = %g) at t = %.10g "
                 "(step %ld of %ld): the integration is unstable at h = %g",
                 name, y[0], y[1], y[2], y[3], y[4], y[5], t, step, p->steps, params_step(p));
    else if (region == 0)
        sim_fail(s, APF_FAIL_LEFT_WORKSPACE,
                 "robot %s%s left the workspace (center (%g, %g, %g), radius %g) at t = %.10g (step %ld of %ld), "
                 "position (%.10g, %.10g, %.10g)",
                 name, body > 0 ? "'s body" : "", p->workspace.center[0], p->workspace.center[1], p->workspace.center[2], p->workspace.radius,
                 t, step, p->steps, y[0], y[1], y[2]);
    else
        sim_fail(s, APF_FAIL_COLLISION,
                 "robot %s%s hit obstacle %d (center (%g, %g, %g), radius %g) at t = %.10g (step %ld of %ld), "
                 "position (%.10g, %.10g, %.10g)",
                 name, body > 0 ? "'s body" : "", region, p->obstacles[region - 1].center[0], p->obstacles[region - 1].center[1],
                 p->obstacles[region - 1].center[2], p->obstacles[region - 1].radius, t, step, p->steps, y[0], y[1],
                 y[2]);
    fprintf(diagnostics_stream(), "apfsim: error: %s\n", s->end.reason);
    fflush(diagnostics_stream());
}

static void report_failure(sim *s, apf_index robot, long step)
{
    if (!partition_owns(&s->pt, robot)) return;
    if (s->dyn.dimension == 3) {
        report_failure_3d(s, robot, step);
        return;
    }
    const apf_params *p = &s->params;
    const double *y = s->dyn.states + STATE_PER_ROBOT * (size_t)partition_owned_local(&s->pt, robot);
    bool finite = isfinite(y[0]) && isfinite(y[1]) && isfinite(y[2]) && isfinite(y[3]);
    double body = params_robot_radius(p, robot);
    int region = finite ? potential_locate_body(&s->pot, y, body) : REGION_NOT_FINITE;
    double t = params_time(p, step);
    char buffer[APF_NAME_MAX];
    const char *name = params_robot_name(p, robot, buffer);
    if (region == REGION_NOT_FINITE && s->dyn.controller && s->dyn.controller->reported)
        sim_fail(s, APF_FAIL_NON_FINITE,
                 "robot %s: non-finite state at t = %.10g (step %ld of %ld): the controller plugin's compute "
                 "failed (its message above), its u are NaN",
                 name, t, step, p->steps);
    else if (region == REGION_NOT_FINITE)
        sim_fail(s, APF_FAIL_NON_FINITE,
                 "robot %s: non-finite state (x = %g, y = %g, vx = %g, vy = %g) at t = %.10g "
                 "(step %ld of %ld): the integration is unstable at h = %g%s",
                 name, y[0], y[1], y[2], y[3], t, step, p->steps, params_step(p),
                 p->coupling == COUPLING_STEP ? " (the step coupling needs h < 2 c / omega_max^2; see README)"
                                              : "");
    else if (region == 0)
        sim_fail(s, APF_FAIL_LEFT_WORKSPACE,
                 "robot %s%s left the workspace (center (%g, %g), radius %g) at t = %.10g (step %ld "
                 "of %ld), position (%.10g, %.10g)",
                 name, body > 0 ? "'s body" : "", p->workspace.center[0], p->workspace.center[1], p->workspace.radius, t, step, p->steps,
                 y[0], y[1]);
    else
        sim_fail(s, APF_FAIL_COLLISION,
                 "robot %s%s hit obstacle %d (center (%g, %g), radius %g) at t = %.10g (step %ld of "
                 "%ld), position (%.10g, %.10g)",
                 name, body > 0 ? "'s body" : "", region, p->obstacles[region - 1].center[0], p->obstacles[region - 1].center[1],
                 p->obstacles[region - 1].radius, t, step, p->steps, y[0], y[1]);
    fprintf(diagnostics_stream(), "apfsim: error: %s\n", s->end.reason);
    fflush(diagnostics_stream());
}

/* The edge metric after an evaluation that tracked it at step (k: the part index where the
 * maximum rose, or -1). */
static void edge_metric_at(const sim *s, checks *c, int k, long step)
{
    if (k < 0) return;
    c->metrics.max_edge_error_at[0] = formation_part_global(&s->pt.part, k);
    c->metrics.max_edge_error_at[1] = step;
}

/* A robot's clearances into the smallest so far, with the robot and the step. */
static inline void keep_clearances(sim_metrics *m, double to_obstacles, double to_workspace, apf_index robot,
                                   long step)
{
    if (to_obstacles < m->min_obstacle_clearance) {
        m->min_obstacle_clearance = to_obstacles;
        m->min_obstacle_clearance_at[0] = robot;
        m->min_obstacle_clearance_at[1] = step;
    }
    if (to_workspace < m->min_workspace_clearance) {
        m->min_workspace_clearance = to_workspace;
        m->min_workspace_clearance_at[0] = robot;
        m->min_workspace_clearance_at[1] = step;
    }
}

/* The clearances of a 3-D run's owned robots (their bodies' with bodies, as the plane's). */
static void add_clearances_3d(const sim *s, checks *c, long step)
{
    sim_metrics *m = &c->metrics;
    for (int l = s->pt.offset; l < s->pt.offset + s->pt.n_owned; ++l) {
        double to_obstacles, to_workspace;
        potential_clearances_3d(&s->pot, s->dyn.states + 6 * (size_t)l, &to_obstacles, &to_workspace);
        if (c->bodies) {
            double body = params_robot_radius(&s->params, s->pt.global[l]);
            to_obstacles -= body;
            to_workspace -= body;
        }
        keep_clearances(m, to_obstacles, to_workspace, s->pt.global[l], step);
    }
}

/* The rank's edges (those whose first end it owns) and robots at step. The edges are left
 * to the next force evaluation when the integrator's advance begins with one from these
 * states (the same numbers, one pass fewer); c->pending then says so. */
static void add_metrics(sim *s, checks *c, long step)
{
    sim_metrics *m = &c->metrics;
    const double *states = s->dyn.states;
    c->pending = step < s->params.steps && s->integ->forces_from_shared;
    c->pending_step = step;
    if (c->pending) {
        dynamics_track_edges(&s->dyn, &m->max_edge_error, &c->track_at);
    } else {
        int k;
        if (s->dyn.dimension == 3)
            formation_part_track_errors_3d(&s->pt.part, states, &m->max_edge_error, &k);
        else
            formation_part_track_errors(&s->pt.part, states, &m->max_edge_error, &k);
        edge_metric_at(s, c, k, step);
    }
    if (s->pot.n_discs == 0) return;
    if (s->dyn.dimension == 3) {
        add_clearances_3d(s, c, step);
        return;
    }
    for (int l = s->pt.offset; l < s->pt.offset + s->pt.n_owned; ++l) {
        double to_obstacles, to_workspace;
        potential_clearances(&s->pot, states + STATE_PER_ROBOT * (size_t)l, &to_obstacles, &to_workspace);
        if (c->bodies) { /* the body's clearance: its distance less its radius */
            double body = params_robot_radius(&s->params, s->pt.global[l]);
            to_obstacles -= body;
            to_workspace -= body;
        }
        keep_clearances(m, to_obstacles, to_workspace, s->pt.global[l], step);
    }
}

static int checks_call(sim *s, void *state, sim_point point, long step)
{
    checks *c = state;
    if (point == SIM_AFTER_ADVANCE) {
        if (c->pending) edge_metric_at(s, c, c->track_at, c->pending_step);
        c->pending = false;
        return 0;
    }
    timers_start(&s->time, TIMER_CHECK);
    apf_index robot = find_failure(s, c->bodies);
    if (robot == s->params.n_robots) add_metrics(s, c, step);
    timers_stop(&s->time, TIMER_CHECK);
    if (robot < s->params.n_robots) {
        report_failure(s, robot, step);
        return 1;
    }
    s->steps_done = step;
    return 0;
}

static const sim_hook checks_hook = {
    .name = "checks",
    .points = SIM_POINT(SIM_AT_STEP) | SIM_POINT(SIM_AFTER_ADVANCE),
    .call = checks_call,
    .destroy = free,
};

void duty_checks_metrics(const sim *s, sim_metrics *metrics)
{
    const checks *c = hooks_state_of(&s->hooks, &checks_hook);
    *metrics = c->metrics;
    exchange_max_with(s->comm, &metrics->max_edge_error, metrics->max_edge_error_at, 2);
    exchange_min_with(s->comm, &metrics->min_obstacle_clearance, metrics->min_obstacle_clearance_at, 2);
    exchange_min_with(s->comm, &metrics->min_workspace_clearance, metrics->min_workspace_clearance_at, 2);
}

/* The checkpoint section "metrics": the run's metrics combined over the ranks (its pack
 * reduces: every rank packs), each figure with its edge or robot and its step. */
enum { METRICS = 3, METRICS_WORDS = 3 * METRICS };

static void metrics_pack(void *owner, unsigned char *out)
{
    const checks *c = owner;
    sim_metrics m;
    duty_checks_metrics(c->s, &m);
    const double value[METRICS] = {m.max_edge_error, m.min_obstacle_clearance, m.min_workspace_clearance};
    const apf_index *at[METRICS] = {m.max_edge_error_at, m.min_obstacle_clearance_at, m.min_workspace_clearance_at};
    for (int k = 0; k < METRICS; ++k) {
        checkpoint_put_double(out, 3 * k, value[k]);
        checkpoint_put_long(out, 3 * k + 1, at[k][0]);
        checkpoint_put_long(out, 3 * k + 2, at[k][1]);
    }
}

/* Rank 0 takes the run's metrics so far; the other ranks add theirs from the restart on. */
static int metrics_unpack(void *owner, const checkpoint_data *data, int rank, int ranks, diagnostics *diag)
{
    (void)ranks, (void)diag;
    if (rank != 0) return 0;
    sim_metrics *m = &((checks *)owner)->metrics;
    double *value[METRICS] = {&m->max_edge_error, &m->min_obstacle_clearance, &m->min_workspace_clearance};
    apf_index *at[METRICS] = {m->max_edge_error_at, m->min_obstacle_clearance_at, m->min_workspace_clearance_at};
    for (int k = 0; k < METRICS; ++k) {
        *value[k] = checkpoint_get_double(data->bytes, 3 * k);
        at[k][0] = checkpoint_get_long(data->bytes, 3 * k + 1);
        at[k][1] = checkpoint_get_long(data->bytes, 3 * k + 2);
    }
    return 0;
}

static const checkpoint_section metrics_section = {
    .name = "metrics", .size = 8 * METRICS_WORDS, .pack = metrics_pack, .unpack = metrics_unpack};

int duty_checks_register(sim *s)
{
    checks *c = calloc(1, sizeof *c);
    if (!c) return -1;
    c->s = s;
    c->track_at = -1;
    c->bodies = params_body_radius_max(&s->params) > 0;
    c->metrics.min_obstacle_clearance = HUGE_VAL;
    c->metrics.min_workspace_clearance = HUGE_VAL;
    if (sim_add_hook(s, &checks_hook, c) != 0) {
        free(c);
        return -1;
    }
    diagnostics diag; /* a restart's metrics so far (the same message on every rank) */
    diagnostics_init(&diag);
    int status = sim_add_section(s, &metrics_section, c, &diag);
    if (status != 0 && s->rank == 0) diagnostics_print(&diag, diagnostics_stream());
    diagnostics_destroy(&diag);
    return status;
}

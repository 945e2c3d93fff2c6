/* The checks and metrics duty: at every look each rank checks its robots (finite, in free
 * space; with Allgather every rank holds every state and checks all robots, without
 * communication, else its own, and the ranks agree on the lowest failing robot: its owner
 * reports, all stop at the same step), then adds its robots and edges to the run's
 * metrics (the largest formation error, the smallest clearances, with where and when). */
#include "run/duties.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

enum { REGION_NOT_FINITE = -2 };

typedef struct checks {
    bool pending; /* the edge metric of step pending_step is tracked by the next force evaluation */
    long pending_step;
} checks;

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

/* The failure's message, by the owner of the robot; it is also the run's stop_reason there
 * (the summary's "reason"). */
static void report_failure(sim *s, long robot, long step)
{
    if (!partition_owns(&s->pt, (int)robot)) return;
    const apf_params *p = &s->params;
    const double *y = s->dyn.states + STATE_PER_ROBOT * (size_t)partition_owned_local(&s->pt, (int)robot);
    bool finite = isfinite(y[0]) && isfinite(y[1]) && isfinite(y[2]) && isfinite(y[3]);
    int region = finite ? potential_locate(&s->pot, y) : REGION_NOT_FINITE;
    double t = params_time(p, step);
    char buffer[APF_NAME_MAX];
    const char *name = params_robot_name(p, robot, buffer);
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
    s->metrics.max_edge_error_at[0] = formation_part_global(&s->pt.part, k);
    s->metrics.max_edge_error_at[1] = step;
}

/* The rank's edges (those whose first end it owns) and robots at step. The edges are left
 * to the next force evaluation when the integrator's advance begins with one from these
 * states (the same numbers, one pass fewer); c->pending then says so. */
static void add_metrics(sim *s, checks *c, long step)
{
    sim_metrics *m = &s->metrics;
    const double *states = s->dyn.states;
    c->pending = step < s->params.steps && s->integ->forces_from_shared;
    c->pending_step = step;
    if (c->pending) {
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

static int checks_call(sim *s, void *state, sim_point point, long step)
{
    checks *c = state;
    if (point == SIM_AFTER_ADVANCE) {
        if (c->pending) edge_metric_at(s, s->track_at, c->pending_step);
        c->pending = false;
        return 0;
    }
    timers_start(&s->time, TIMER_CHECK);
    long robot = find_failure(s);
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

int duty_checks_register(sim *s)
{
    checks *c = calloc(1, sizeof *c);
    if (!c || sim_add_hook(s, &checks_hook, c) != 0) {
        free(c);
        return -1;
    }
    return 0;
}

/* The run (see sim.h).
 *
 * Time loop, per step n = 0 .. steps (t_n = t_start + n h):
 *   - every rank holds every robot's state at t_n (gathered at the end of the last step);
 *   - every rank checks every robot (finite, in free space): all ranks find the same
 *     failure at the same step, so they stop together without another message;
 *   - each rank adds its robots and edges to the run's metrics and writes its rows;
 *   - one RK4 step (k1 from the gathered states; stage coupling gathers 3 more times),
 *     then the gather of t_{n+1}. */
#include "apfsim/sim.h"

#include "apfsim/config.h"
#include "apfsim/diagnostics.h"
#include "apfsim/settings.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* The first rank that failed prints its problems; every rank learns that one failed. */
static int agree(const sim *s, bool ok, const diagnostics *diag)
{
    int failing = exchange_first_failure(ok);
    if (failing < 0) return 0;
    if (s->rank == failing) {
        diagnostics_print(diag, stderr);
        fflush(stderr);
    }
    return 1;
}

static int build_parts(sim *s)
{
    const apf_params *p = &s->params;
    if (potential_init(&s->pot, p) != 0) return -1;
    s->built = 1;
    if (formation_init(&s->form, p) != 0) return -1;
    s->built = 2;
    s->ex = exchange_create(p->n_robots, STATE_PER_ROBOT);
    if (!s->ex) return -1;
    s->built = 3;
    if (dynamics_init(&s->dyn, p, &s->pot, &s->form, s->ex) != 0) return -1;
    s->built = 4;
    int n_local = STATE_PER_ROBOT * exchange_count(s->ex);
    if (rk4_init(&s->rk, n_local) != 0) return -1;
    s->built = 5;
    s->y_local = calloc(n_local > 0 ? (size_t)n_local : 1, sizeof *s->y_local);
    if (!s->y_local) return -1;
    s->built = 6;
    for (int l = 0; l < exchange_count(s->ex); ++l) {
        const apf_robot *robot = &p->robots[exchange_first(s->ex) + l];
        double *y = s->y_local + STATE_PER_ROBOT * (size_t)l;
        y[0] = robot->position[0];
        y[1] = robot->position[1];
        y[2] = robot->velocity[0];
        y[3] = robot->velocity[1];
    }
    return 0;
}

int sim_init(sim *s, const cli_options *options)
{
    memset(s, 0, sizeof *s);
    s->rank = exchange_rank();
    s->size = exchange_size();
    s->quiet = options->quiet;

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
    if (status == 0 && s->params.integrator == INTEGRATOR_ARKODE)
        status = arkode_check_params(&s->params, &diag);
    if (status == 0 && s->size > s->params.n_robots) {
        diagnostics_add(&diag,
                        "%d MPI ranks for %d robots: each rank needs at least one robot (run with "
                        "mpirun -np %d or fewer)",
                        s->size, s->params.n_robots, s->params.n_robots);
        status = -1;
    }
    if (agree(s, status == 0, &diag)) goto fail;

    if (options->check) {
        if (s->rank == 0) {
            config_write_resolved(stdout, &s->params);
            config_print_notes(stdout, &s->params);
        }
        diagnostics_destroy(&diag);
        return -1;
    }

    status = build_parts(s);
    if (status != 0) diagnostics_add(&diag, "out of memory building the run");
    if (agree(s, status == 0, &diag)) goto fail;
    if (s->params.integrator == INTEGRATOR_ARKODE) {
        /* the collectives in its right-hand side begin here: every rank creates it */
        s->ark =
            arkode_create(&s->params, &s->dyn, s->y_local, STATE_PER_ROBOT * exchange_count(s->ex), &diag);
        if (agree(s, s->ark != NULL, &diag)) goto fail;
    }

    status = output_open(&s->out, &s->params, exchange_first(s->ex), exchange_count(s->ex), &diag);
    if (status == 0 && s->rank == 0) status = output_write_config(&s->params, &diag);
    if (status == 0 && s->rank == 0 && s->params.output_format == OUTPUT_TEXT)
        status = config_write_robots_edges(&s->params, &diag);
    s->built = 7;
    if (agree(s, status == 0, &diag)) goto fail;

    diagnostics_destroy(&diag);
    return 0;
fail:
    diagnostics_destroy(&diag);
    return 1;
}

void sim_destroy(sim *s)
{
    if (s->built >= 7) output_close(&s->out);
    if (s->ark) arkode_destroy(s->ark);
    if (s->built >= 6) free(s->y_local);
    if (s->built >= 5) rk4_destroy(&s->rk);
    if (s->built >= 4) dynamics_destroy(&s->dyn);
    if (s->built >= 3) exchange_destroy(s->ex);
    if (s->built >= 2) formation_destroy(&s->form);
    if (s->built >= 1) potential_destroy(&s->pot);
    params_destroy(&s->params);
    memset(s, 0, sizeof *s);
}

/* ------------------------------------------------------------------------------------ */
/* Checks and metrics                                                                    */
/* ------------------------------------------------------------------------------------ */

enum { REGION_NOT_FINITE = -2 };

/* The first robot whose gathered state is not finite or not in free space, or -1. */
static int find_failure(const sim *s, int *region)
{
    const double *states = s->dyn.states;
    for (int i = 0; i < s->params.n_robots; ++i) {
        const double *y = states + STATE_PER_ROBOT * (size_t)i;
        if (!isfinite(y[0]) || !isfinite(y[1]) || !isfinite(y[2]) || !isfinite(y[3])) {
            *region = REGION_NOT_FINITE;
            return i;
        }
        int where = potential_locate(&s->pot, y);
        if (where >= 0) {
            *region = where;
            return i;
        }
    }
    return -1;
}

static void report_failure(const sim *s, int robot, int region, long step)
{
    if (s->rank != 0) return;
    const apf_params *p = &s->params;
    const double *y = s->dyn.states + STATE_PER_ROBOT * (size_t)robot;
    double t = params_time(p, step);
    const char *name = p->robots[robot].name;
    if (region == REGION_NOT_FINITE)
        fprintf(stderr,
                "apfsim: error: robot %s: non-finite state (x = %g, y = %g, vx = %g, vy = %g) at t = %.10g "
                "(step %ld of %ld): the integration is unstable at h = %g%s\n",
                name, y[0], y[1], y[2], y[3], t, step, p->steps, params_step(p),
                p->coupling == COUPLING_STEP ? " (the step coupling needs h < 2 c / omega_max^2; see README)"
                                             : "");
    else if (region == 0)
        fprintf(
            stderr,
            "apfsim: error: robot %s left the workspace (center (%g, %g), radius %g) at t = %.10g (step %ld "
            "of %ld), position (%.10g, %.10g)\n",
            name, p->workspace.center[0], p->workspace.center[1], p->workspace.radius, t, step, p->steps,
            y[0], y[1]);
    else
        fprintf(
            stderr,
            "apfsim: error: robot %s hit obstacle %d (center (%g, %g), radius %g) at t = %.10g (step %ld of "
            "%ld), position (%.10g, %.10g)\n",
            name, region, p->obstacles[region - 1].center[0], p->obstacles[region - 1].center[1],
            p->obstacles[region - 1].radius, t, step, p->steps, y[0], y[1]);
    fflush(stderr);
}

static void add_metrics(sim *s, long step)
{
    const formation *form = &s->form;
    int first = exchange_first(s->ex), last = first + exchange_count(s->ex);
    sim_metrics *m = &s->metrics;
    for (int e = 0; e < form->n_edges; ++e) {
        int owner = form->edges[e][0];
        if (owner < first || owner >= last) continue;
        double error = fabs(formation_edge_error(form, s->dyn.states, e));
        if (error > m->max_edge_error) {
            m->max_edge_error = error;
            m->max_edge_error_at[0] = e;
            m->max_edge_error_at[1] = step;
        }
    }
    for (int i = first; i < last; ++i) {
        double to_obstacles, to_workspace;
        potential_clearances(&s->pot, s->dyn.states + STATE_PER_ROBOT * (size_t)i, &to_obstacles,
                             &to_workspace);
        if (to_obstacles < m->min_obstacle_clearance) {
            m->min_obstacle_clearance = to_obstacles;
            m->min_obstacle_clearance_at[0] = i;
            m->min_obstacle_clearance_at[1] = step;
        }
        if (to_workspace < m->min_workspace_clearance) {
            m->min_workspace_clearance = to_workspace;
            m->min_workspace_clearance_at[0] = i;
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

static void print_summary(sim *s)
{
    const apf_params *p = &s->params;
    sim_metrics m = s->metrics;
    exchange_max_with(&m.max_edge_error, m.max_edge_error_at, 2);
    exchange_min_with(&m.min_obstacle_clearance, m.min_obstacle_clearance_at, 2);
    exchange_min_with(&m.min_workspace_clearance, m.min_workspace_clearance_at, 2);
    double t_min[TIMER_COUNT], t_max[TIMER_COUNT], t_avg[TIMER_COUNT];
    for (int i = 0; i < TIMER_COUNT; ++i) {
        t_min[i] = exchange_min(s->time.elapsed[i]);
        t_max[i] = exchange_max(s->time.elapsed[i]);
        t_avg[i] = exchange_sum(s->time.elapsed[i]) / s->size;
    }
    if (s->rank != 0 || s->quiet) return;

    double cx = 0, cy = 0;
    for (int i = 0; i < p->n_robots; ++i) {
        cx += s->dyn.states[STATE_PER_ROBOT * (size_t)i];
        cy += s->dyn.states[STATE_PER_ROBOT * (size_t)i + 1];
    }
    cx /= p->n_robots;
    cy /= p->n_robots;
    char name[32];
    const char *integrator =
        settings_choice_name_of("simulation.integrator", p->integrator, name, sizeof name);
    double wall = t_max[TIMER_TOTAL];
    printf("apfsim %s: %d robot%s on %d rank%s, %s, %s coupling, h = %g\n", p->config_path, p->n_robots,
           p->n_robots == 1 ? "" : "s", s->size, s->size == 1 ? "" : "s", integrator,
           p->coupling == COUPLING_STAGE ? "stage" : "step", params_step(p));
    printf("  steps            %ld to t = %.10g in %.3f s (%.0f steps/s, %.3g us per robot-step)\n",
           s->steps_done, params_time(p, s->steps_done), wall, wall > 0 ? s->steps_done / wall : 0,
           s->steps_done > 0 ? 1e6 * wall * s->size / ((double)s->steps_done * p->n_robots) : 0);
    printf("  final centroid   (%.10g, %.10g), distance to target %.6g\n", cx, cy,
           hypot(cx - p->target[0], cy - p->target[1]));
    if (p->n_edges > 0) {
        const int *edge = s->form.edges[m.max_edge_error_at[0]];
        printf("  formation error  max | |r_ij| - d_ij | = %.6g (edge %s-%s at t = %.6g; %.3g%% of its rest "
               "length)\n",
               m.max_edge_error, p->robots[edge[0]].name, p->robots[edge[1]].name,
               params_time(p, m.max_edge_error_at[1]),
               s->form.rest_length[m.max_edge_error_at[0]] > 0
                   ? 100 * m.max_edge_error / s->form.rest_length[m.max_edge_error_at[0]]
                   : 0.0);
    } else {
        printf("  formation error  no edges\n");
    }
    if (isfinite(m.min_obstacle_clearance))
        printf("  clearance        obstacles min %.6g (robot %s at t = %.6g)", m.min_obstacle_clearance,
               p->robots[m.min_obstacle_clearance_at[0]].name,
               params_time(p, m.min_obstacle_clearance_at[1]));
    else
        printf("  clearance        no obstacles");
    if (isfinite(m.min_workspace_clearance))
        printf(", workspace boundary min %.6g (robot %s at t = %.6g)\n", m.min_workspace_clearance,
               p->robots[m.min_workspace_clearance_at[0]].name,
               params_time(p, m.min_workspace_clearance_at[1]));
    else
        printf(", no workspace boundary\n");
    printf("  exchanges        %ld state gathers per rank\n", exchange_calls(s->ex));
    if (s->ark) {
        arkode_stats st;
        arkode_get_stats(s->ark, &st);
        printf("  arkode           %ld steps, %ld explicit + %ld implicit RHS evaluations, %ld error-test "
               "failures, %ld nonlinear and %ld linear iterations\n",
               st.steps, st.rhs_explicit, st.rhs_implicit, st.error_test_failures, st.nonlinear_iterations,
               st.linear_iterations);
    }
    printf("  time per rank    min / avg / max:");
    for (int i = 0; i < TIMER_COUNT; ++i)
        printf("%s %s %.3f / %.3f / %.3f s", i ? "," : "", timer_names[i] + strspn(timer_names[i], " "),
               t_min[i], t_avg[i], t_max[i]);
    printf("\n  output           %s/Robot<name>.dat (%ld rows each), %s/run.cfg\n", p->output_dir,
           s->out.rows, p->output_dir);
    fflush(stdout);
}

/* ------------------------------------------------------------------------------------ */
/* The time loop                                                                         */
/* ------------------------------------------------------------------------------------ */

int sim_run(sim *s)
{
    const apf_params *p = &s->params;
    const double h = params_step(p);
    /* adaptive ARKode chooses its own steps: apfsim looks at the state at output times */
    const bool adaptive = p->integrator == INTEGRATOR_ARKODE && p->arkode_adaptive;
    const long stride = adaptive ? p->output_every : 1;
    progress pr = {.enabled = s->rank == 0 && !s->quiet,
                   .live = isatty(STDERR_FILENO) != 0,
                   .started = timers_now(),
                   .next_step = 0};
    s->metrics.min_obstacle_clearance = HUGE_VAL;
    s->metrics.min_workspace_clearance = HUGE_VAL;
    int status = 0;

    timers_start(&s->time, TIMER_TOTAL);
    dynamics_gather(&s->dyn, s->y_local);
    for (long n = 0;;) {
        timers_start(&s->time, TIMER_CHECK);
        int region = -1;
        int robot = find_failure(s, &region);
        if (robot < 0) add_metrics(s, n);
        timers_stop(&s->time, TIMER_CHECK);
        if (robot >= 0) {
            report_failure(s, robot, region, n);
            status = 1;
            break;
        }
        s->steps_done = n;

        if (n % p->output_every == 0 || n == p->steps) {
            timers_start(&s->time, TIMER_OUTPUT);
            output_rows(&s->out, params_time(p, n), s->y_local);
            timers_stop(&s->time, TIMER_OUTPUT);
        }
        if (n == p->steps) break;

        long next = n + stride < p->steps ? n + stride : p->steps;
        timers_start(&s->time, TIMER_STEP);
        if (s->ark) {
            diagnostics diag;
            diagnostics_init(&diag);
            bool ok = arkode_advance(s->ark, params_time(p, next), &diag) == 0;
            int failed = agree(s, ok, &diag);
            diagnostics_destroy(&diag);
            if (failed) {
                timers_stop(&s->time, TIMER_STEP);
                status = 1;
                break;
            }
        } else {
            rk4_step(&s->rk, &s->dyn, p->coupling, h, s->y_local);
        }
        dynamics_gather(&s->dyn, s->y_local);
        timers_stop(&s->time, TIMER_STEP);
        n = next;
        progress_update(&pr, s, n);
    }
    timers_stop(&s->time, TIMER_TOTAL);
    if (pr.enabled && pr.live && timers_now() - pr.started >= 1.0) fputc('\n', stderr);

    bool written = output_close(&s->out) == 0;
    if (!exchange_all_ok(written)) {
        if (!written)
            fprintf(stderr, "apfsim: error: writing the output files in %s failed\n", p->output_dir);
        status = 1;
    }
    print_summary(s);
    return status;
}

/* The end-of-run summary as text and as DIR/summary.json (see summary.h; keys in
 * docs/output.md). Times in seconds, rates per second of wall time. */
#define _POSIX_C_SOURCE 200809L
#include "io/summary.h"

#include "base/diagnostics.h"
#include "base/file_write.h"
#include "base/text_buffer.h"
#include "base/params.h"

#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------------------------------ */
/* Text                                                                                  */
/* ------------------------------------------------------------------------------------ */

void summary_print_text(const summary *sm, FILE *out)
{
    fprintf(out, "apfsim %s: %" PRId64 " robot%s on %d rank%s, %s, %s coupling, h = %g\n", sm->config_path, sm->robots,
            sm->robots == 1 ? "" : "s", sm->ranks, sm->ranks == 1 ? "" : "s", sm->integrator, sm->coupling,
            sm->h);
    fprintf(out,
            "  steps            %ld to t = %.10g in %.3f s (%.0f steps/s, %.3g us per robot-step, %.4g M "
            "robot-stages/s)\n",
            sm->steps_done, sm->t_reached, sm->wall, sm->steps_per_second, sm->us_per_robot_step,
            1e-6 * sm->robot_stages_per_second);
    if (sm->exit_status != 0 && sm->reason && sm->reason[0]) /* the first line of the reason */
        fprintf(out, "  stopped          %.*s\n", (int)strcspn(sm->reason, "\n"), sm->reason);
    if (sm->dimension == 3)
        fprintf(out, "  final centroid   (%.10g, %.10g, %.10g), distance to the goals' centroid (%.10g, %.10g, %.10g) "
                     "%.6g\n",
                sm->centroid[0], sm->centroid[1], sm->centroid[2], sm->goal_centroid[0], sm->goal_centroid[1],
                sm->goal_centroid[2], sm->centroid_distance);
    else if (sm->goals)
        fprintf(out, "  final centroid   (%.10g, %.10g), distance to the goals' centroid (%.10g, %.10g) %.6g\n",
                sm->centroid[0], sm->centroid[1], sm->goal_centroid[0], sm->goal_centroid[1], sm->centroid_distance);
    else
        fprintf(out, "  final centroid   (%.10g, %.10g), distance to target %.6g\n", sm->centroid[0],
                sm->centroid[1], sm->centroid_distance);
    fprintf(out, "  goals            largest final distance of a robot from its goal %.6g%s\n", sm->max_goal_distance,
            sm->goals ? " (per-robot goals)" : "");
    const summary_extreme *e = &sm->edge_error;
    if (e->present)
        fprintf(out,
                "  formation error  max | |r_ij| - d_ij | = %.6g (edge %s-%s at t = %.6g; %.3g%% of its rest "
                "length)\n",
                e->value, sm->edge_names[0], sm->edge_names[1], e->t,
                sm->rest_length > 0 ? 100 * e->value / sm->rest_length : 0.0);
    else
        fprintf(out, "  formation error  no edges\n");
    const summary_extreme *o = &sm->obstacle_clearance, *w = &sm->workspace_clearance;
    if (o->present)
        fprintf(out, "  clearance        obstacles min %.6g (robot %s at t = %.6g)", o->value, o->name, o->t);
    else
        fprintf(out, "  clearance        no obstacles");
    if (w->present)
        fprintf(out, ", workspace boundary min %.6g (robot %s at t = %.6g)\n", w->value, w->name, w->t);
    else
        fprintf(out, ", no workspace boundary\n");
    if (sm->contact_mode) {
        const summary_extreme *c = &sm->min_separation;
        fprintf(out, "  robot contact    %s: %" PRId64 " contact%s", sm->contact_mode, sm->contacts,
                sm->contacts == 1 ? "" : "s");
        if (c->present)
            fprintf(out, ", min separation %.6g (robots %s-%s at t = %.6g)\n", c->value, sm->separation_names[0],
                    sm->separation_names[1], c->t);
        else
            fprintf(out, ", no pair closer than the skin\n");
    }
    if (sm->limited)
        fprintf(out, "  actuator limit   |a| <= %g: saturated in %" PRId64 " robot-stages\n", sm->max_acceleration,
                sm->saturated_stages);
    if (sm->safety) {
        fprintf(out, "  safety filter    barrier (D_s ");
        if (isnan(sm->safety_distance))
            fprintf(out, "r_i + r_j");
        else
            fprintf(out, "%g", sm->safety_distance);
        fprintf(out, ", gamma %g, range %g", sm->safety_gamma, sm->safety_range);
        if (sm->safety_right_hand) fprintf(out, ", right-hand rule up to %g rad", sm->safety_deflection);
        fprintf(out, "): %" PRId64 " robot-stages filtered, %" PRId64 " saturated, %" PRId64
                " infeasible, smallest h %.6g\n",
                sm->safety_filtered, sm->safety_saturated, sm->safety_infeasible, sm->safety_h_min);
    }
    if (sm->budget) budget_summary(sm->budget, out); /* numerics hook */
    if (sm->replicated)
        fprintf(out, "  exchange         allgather: every rank holds all %" PRId64 " robots\n", sm->robots);
    else
        fprintf(out,
                "  exchange         neighbor: ghosts per rank min / avg / max %.0f / %.1f / %.0f "
                "(%ld in all)\n",
                sm->ghosts.min, sm->ghosts.avg, sm->ghosts.max, sm->ghosts_total);
    fprintf(out, "  bytes sent       per rank per step min / avg / max %.0f / %.1f / %.0f\n",
            sm->bytes_per_step.min, sm->bytes_per_step.avg, sm->bytes_per_step.max);
    fprintf(out, "  %-16s %s\n", sm->integrator_name, sm->integrator_line);
    fprintf(out, "  timers           %12s %10s %10s %10s   (seconds per rank)\n", "calls", "min", "avg",
            "max");
    for (int i = 0; i < TIMER_COUNT; ++i)
        fprintf(out, "    %-14s %12ld %10.4f %10.4f %10.4f\n", timer_names[i], sm->timer_calls[i],
                sm->timer[i].min, sm->timer[i].avg, sm->timer[i].max);
    const char *dir = sm->output_dir;
    if (sm->output_format == OUTPUT_TEXT)
        fprintf(out, "  output           %s/Robot<name>.dat (%ld rows each), %s/run.cfg", dir, sm->rows_written, dir);
    else if (sm->output_format == OUTPUT_HDF5)
        fprintf(out, "  output           %s/trajectory.h5 (%ld rows), %s/trajectory.xdmf, %s/run.cfg", dir,
                sm->rows_written, dir, dir);
    else
        fprintf(out, "  output           none (simulation.output_format), %s/run.cfg", dir);
    /* the duties' files, as summary.json's "files" lists them */
    if (sm->budget) fprintf(out, ", %s/diagnostics.dat", dir);
    if (sm->safety) fprintf(out, ", %s/safety.dat", dir);
    fprintf(out, "\n");
    fflush(out);
}

/* ------------------------------------------------------------------------------------ */
/* A small JSON writer into memory (one write to the file at the end, so that every      */
/* failure of the file has one errno)                                                     */
/* ------------------------------------------------------------------------------------ */

enum { JSON_DEPTH = 8 };

typedef struct json {
    text_buffer out;         /* the file's text */
    int depth;               /* open objects */
    bool first[JSON_DEPTH];  /* no member yet in the object at each depth */
} json;

static void put(json *j, const char *format, ...) __attribute__((format(printf, 2, 3)));
static void put(json *j, const char *format, ...)
{
    va_list args;
    va_start(args, format);
    text_vput(&j->out, format, args);
    va_end(args);
}

/* The length of a valid UTF-8 sequence at s (1 to 4), or 0 if it is not one. */
static int utf8_length(const unsigned char *s)
{
    unsigned c = s[0];
    int n;
    unsigned low = 0x80, high = 0xBF; /* bounds of the second byte */
    if (c >= 0xC2 && c <= 0xDF) n = 2;
    else if (c >= 0xE0 && c <= 0xEF) n = 3, low = c == 0xE0 ? 0xA0 : 0x80, high = c == 0xED ? 0x9F : 0xBF;
    else if (c >= 0xF0 && c <= 0xF4) n = 4, low = c == 0xF0 ? 0x90 : 0x80, high = c == 0xF4 ? 0x8F : 0xBF;
    else return 0;
    if (s[1] < low || s[1] > high) return 0;
    for (int k = 2; k < n; ++k)
        if (s[k] < 0x80 || s[k] > 0xBF) return 0; /* the terminating NUL fails here too */
    return n;
}

/* A JSON string: quotes, backslashes and control characters escaped; bytes that are not
 * UTF-8 (a path may hold any) become U+FFFD, so the file always parses. */
static void string(json *j, const char *text)
{
    if (!text) {
        put(j, "null");
        return;
    }
    put(j, "\"");
    for (const unsigned char *s = (const unsigned char *)text; *s;) {
        unsigned c = *s;
        if (c == '"' || c == '\\') put(j, "\\%c", (char)c);
        else if (c == '\n') put(j, "\\n");
        else if (c == '\t') put(j, "\\t");
        else if (c == '\r') put(j, "\\r");
        else if (c < 0x20 || c == 0x7F) put(j, "\\u%04x", c);
        else if (c < 0x80) put(j, "%c", (char)c);
        else {
            int n = utf8_length(s);
            if (n == 0) {
                put(j, "\\ufffd");
                ++s;
                continue;
            }
            put(j, "%.*s", n, (const char *)s);
            s += n;
            continue;
        }
        ++s;
    }
    put(j, "\"");
}

/* Numbers read back exactly (%.17g; -0 as -0.0, which readers keep as a double, not the
 * integer 0); JSON has no NaN or infinity: null. */
static void number(json *j, double value)
{
    if (value == 0 && signbit(value)) put(j, "-0.0");
    else if (isfinite(value)) put(j, "%.17g", value);
    else put(j, "null");
}

static void key(json *j, const char *name)
{
    put(j, "%s\n%*s", j->first[j->depth] ? "" : ",", 2 * j->depth, "");
    j->first[j->depth] = false;
    string(j, name);
    put(j, ": ");
}

static void begin(json *j)
{
    put(j, "{");
    if (j->depth + 1 >= JSON_DEPTH) {
        j->out.failed = true; /* a bug, not an input: the layout below is fixed */
        return;
    }
    j->first[++j->depth] = true;
}

static void end(json *j)
{
    --j->depth;
    put(j, "\n%*s}", 2 * j->depth, "");
}

static void key_number(json *j, const char *name, double value)
{
    key(j, name);
    number(j, value);
}

/* "name": [x, y] */
/* [x, y], or [x, y, z] in 3-D (dimension 3) */
static void key_point(json *j, const char *name, const double point[3], int dimension)
{
    key(j, name);
    put(j, "[");
    number(j, point[0]);
    put(j, ", ");
    number(j, point[1]);
    if (dimension == 3) {
        put(j, ", ");
        number(j, point[2]);
    }
    put(j, "]");
}

static void key_long(json *j, const char *name, long value)
{
    key(j, name);
    put(j, "%ld", value);
}

static void key_bool(json *j, const char *name, bool value)
{
    key(j, name);
    put(j, "%s", value ? "true" : "false");
}

static void key_index(json *j, const char *name, apf_index value)
{
    key(j, name);
    put(j, "%" PRId64, value);
}

static void key_string(json *j, const char *name, const char *value)
{
    key(j, name);
    string(j, value);
}

/* "robots": [names], "robot_indices": [indices] of a pair (an edge's ends, a contact). */
static void key_robot_pair(json *j, const char *const names[2], const apf_index robots[2])
{
    key(j, "robots");
    put(j, "[");
    string(j, names[0]);
    put(j, ", ");
    string(j, names[1]);
    put(j, "]");
    key(j, "robot_indices");
    put(j, "[%" PRId64 ", %" PRId64 "]", robots[0], robots[1]);
}

static void key_null(json *j, const char *name)
{
    key(j, name);
    put(j, "null");
}

/* A spread's members: "per_rank": [...] (null when it could not be gathered), "min",
 * "avg", "max". */
static void spread_members(json *j, const summary_spread *spread, int ranks)
{
    key(j, "per_rank");
    if (spread->per_rank) {
        put(j, "[");
        for (int r = 0; r < ranks; ++r) {
            put(j, r ? ", " : "");
            number(j, spread->per_rank[r]);
        }
        put(j, "]");
    } else {
        put(j, "null");
    }
    key_number(j, "min", spread->min);
    key_number(j, "avg", spread->avg);
    key_number(j, "max", spread->max);
}

static void key_spread(json *j, const char *name, const summary_spread *spread, int ranks)
{
    key(j, name);
    begin(j);
    spread_members(j, spread, ranks);
    end(j);
}

/* An extreme of the run: null (returns false), or an object left open for more members
 * (returns true; the caller ends it). robot: a robot's clearance (min), else an edge's
 * error (max). */
static bool extreme_begin(json *j, const char *name, const summary_extreme *e, bool robot)
{
    if (!e->present || !isfinite(e->value)) { /* none, or no step was checked */
        key_null(j, name);
        return false;
    }
    key(j, name);
    begin(j);
    key_number(j, robot ? "min" : "max", e->value);
    if (robot) {
        key_string(j, "robot", e->name);
        key_index(j, "robot_index", e->index);
    }
    key_number(j, "t", e->t);
    key_long(j, "step", e->step);
    return true;
}

static const char *status_word(int exit_status)
{
    if (exit_status == 0) return "completed";
    if (exit_status >= 128) return "interrupted";
    return "failed";
}

/* The whole document (docs/output.md, "summary.json"; keys in that order). */
static void summary_json(json *j, const summary *sm)
{
    begin(j);
    key_string(j, "apfsim_version", sm->version);
    key_string(j, "config", sm->config_path);
    key_index(j, "robots", sm->robots);
    key_long(j, "ranks", sm->ranks);
    key_string(j, "integrator", sm->integrator);
    key_string(j, "coupling", sm->coupling);
    key_number(j, "h", sm->h);

    key_string(j, "status", status_word(sm->exit_status));
    key_string(j, "failure", failure_name(sm->failure));
    key_long(j, "exit_status", sm->exit_status);
    key_string(j, "reason", sm->reason && sm->reason[0] ? sm->reason : status_word(sm->exit_status));

    key_long(j, "start_step", sm->start_step);
    if (sm->checkpoint) key_string(j, "checkpoint", sm->checkpoint);
    else key_null(j, "checkpoint");
    key_long(j, "steps_done", sm->steps_done);
    key_long(j, "steps_planned", sm->steps_planned);
    key_number(j, "t_start", sm->t_start);
    key_number(j, "t_reached", sm->t_reached);
    key_number(j, "t_end", sm->t_end);
    key_number(j, "wall_seconds", sm->wall);
    key_number(j, "steps_per_second", sm->steps_per_second);
    key_number(j, "us_per_robot_step", sm->us_per_robot_step);
    key_number(j, "robot_stages_per_second", sm->robot_stages_per_second);
    key_long(j, "rhs_evaluations", sm->rhs_evaluations);

    key(j, "timers");
    begin(j);
    for (int i = 0; i < TIMER_COUNT; ++i) {
        const char *name = timer_names[i];
        while (*name == ' ') /* the text's indentation shows the hierarchy; keys are bare */
            ++name;
        key(j, name);
        begin(j);
        spread_members(j, &sm->timer[i], sm->ranks);
        key_long(j, "calls", sm->timer_calls[i]);
        key(j, "calls_per_rank");
        if (sm->timer_calls_per_rank[i]) {
            put(j, "[");
            for (int r = 0; r < sm->ranks; ++r)
                put(j, "%s%ld", r ? ", " : "", sm->timer_calls_per_rank[i][r]);
            put(j, "]");
        } else {
            put(j, "null");
        }
        end(j);
    }
    end(j);

    key_point(j, "centroid", sm->centroid, sm->dimension);
    key_point(j, "target", sm->target, sm->dimension);
    key_number(j, "centroid_distance", sm->centroid_distance);
    key_bool(j, "per_robot_goals", sm->goals);
    key_point(j, "goal_centroid", sm->goal_centroid, sm->dimension);
    key_number(j, "max_goal_distance", sm->max_goal_distance);
    if (sm->limited) key_number(j, "max_acceleration", sm->max_acceleration);
    else key_null(j, "max_acceleration");
    key_index(j, "saturated_stages", sm->saturated_stages);
    if (sm->safety) { /* the safety filter's ledger */
        key(j, "safety");
        begin(j);
        key_string(j, "type", "barrier");
        if (isnan(sm->safety_distance)) key_string(j, "distance", "bodies");
        else key_number(j, "distance", sm->safety_distance);
        key_number(j, "gamma", sm->safety_gamma);
        key_number(j, "range", sm->safety_range);
        key_string(j, "deadlock", sm->safety_right_hand ? "right_hand" : "none");
        if (sm->safety_right_hand) key_number(j, "deflection", sm->safety_deflection);
        else key_null(j, "deflection");
        key_index(j, "filtered_stages", sm->safety_filtered);
        key_index(j, "saturated_stages", sm->safety_saturated);
        key_index(j, "infeasible_stages", sm->safety_infeasible);
        key_number(j, "min_h", sm->safety_h_min);
        end(j);
    } else {
        key_null(j, "safety");
    }

    const summary_extreme *e = &sm->edge_error;
    if (extreme_begin(j, "formation_error", e, false)) {
        key_index(j, "edge", e->index);
        key_robot_pair(j, sm->edge_names, sm->edge_robots);
        key_number(j, "rest_length", sm->rest_length);
        key_number(j, "relative", sm->rest_length > 0 ? e->value / sm->rest_length : NAN);
        end(j);
    }
    if (extreme_begin(j, "obstacle_clearance", &sm->obstacle_clearance, true)) end(j);
    if (extreme_begin(j, "workspace_clearance", &sm->workspace_clearance, true)) end(j);
    if (sm->contact_mode) { /* robot-robot contact */
        key(j, "robot_contact");
        begin(j);
        key_string(j, "mode", sm->contact_mode);
        key_index(j, "contacts", sm->contacts);
        const summary_extreme *c = &sm->min_separation;
        if (c->present && isfinite(c->value)) {
            key(j, "min_separation");
            begin(j);
            key_number(j, "min", c->value);
            key_robot_pair(j, sm->separation_names, sm->separation_robots);
            key_number(j, "t", c->t);
            key_long(j, "step", c->step);
            end(j);
        } else
            key_null(j, "min_separation");
        end(j);
    } else
        key_null(j, "robot_contact");

    const budget *b = sm->budget;
    if (b && b->rows > 0) { /* the figures budget_summary prints */
        bool normalized = b->model.law != LAW_GRADIENT; /* an input power: normalized, plugin */
        key(j, "energy_budget");
        begin(j);
        key_string(j, "law", b->model.law == LAW_PLUGIN ? "plugin" : normalized ? "normalized" : "gradient");
        key_number(j, "E_start", b->e_start);
        key_number(j, "t_last", b->t_last);
        key_number(j, "E_last", b->e_last);
        if (normalized) key_number(j, "input_work", b->input_last);
        else key_null(j, "input_work");
        key_number(j, "dissipated", b->dissipated_last);
        key_number(j, "max_relative_residual", b->max_violation);
        key_number(j, "max_relative_residual_t", b->max_violation_t);
        key_long(j, "rows", b->rows);
        end(j);
    } else {
        key_null(j, "energy_budget");
    }

    key(j, "exchange");
    begin(j);
    key_string(j, "kind", sm->replicated ? "allgather" : "neighbor");
    key_spread(j, "ghosts", &sm->ghosts, sm->ranks);
    key_long(j, "ghosts_total", sm->ghosts_total);
    key_spread(j, "bytes_sent_per_step", &sm->bytes_per_step, sm->ranks);
    end(j);

    key(j, "setup");
    begin(j);
    key_string(j, "swarm", sm->spread ? "spread" : "whole");
    key_index(j, "edges", sm->edges);
    key_long(j, "robots_held_max", sm->held_robots);
    key_long(j, "edges_held_max", sm->held_edges);
    end(j);

    key(j, "integrator_stats");
    begin(j);
    key_string(j, "name", sm->integrator_name);
    key_long(j, "steps", sm->stats.steps);
    key_long(j, "rhs_explicit", sm->stats.rhs_explicit);
    key_long(j, "rhs_implicit", sm->stats.rhs_implicit);
    key_long(j, "error_test_failures", sm->stats.error_test_failures);
    key_long(j, "nonlinear_iterations", sm->stats.nonlinear_iterations);
    key_long(j, "linear_iterations", sm->stats.linear_iterations);
    key_string(j, "description", sm->integrator_line);
    end(j);

    key(j, "output");
    begin(j);
    static const char *const formats[] = {
        [OUTPUT_TEXT] = "text", [OUTPUT_NONE] = "none", [OUTPUT_HDF5] = "hdf5"};
    key_string(j, "format", formats[sm->output_format]);
    key_string(j, "directory", sm->output_dir);
    const char *files[8];
    int n_files = 0;
    if (sm->output_format == OUTPUT_TEXT) {
        files[n_files++] = "Robot<name>.dat";
        files[n_files++] = "robots.dat";
        files[n_files++] = "edges.dat";
    } else if (sm->output_format == OUTPUT_HDF5) {
        files[n_files++] = "trajectory.h5";
        files[n_files++] = "trajectory.xdmf";
    }
    files[n_files++] = "run.cfg";
    if (sm->budget) files[n_files++] = "diagnostics.dat";
    if (sm->safety) files[n_files++] = "safety.dat";
    files[n_files++] = "summary.json";
    key(j, "files");
    put(j, "[");
    for (int k = 0; k < n_files; ++k) {
        put(j, k ? ", " : "");
        string(j, files[k]);
    }
    put(j, "]");
    if (sm->output_format == OUTPUT_TEXT) key_index(j, "robot_files", sm->robots);
    if (sm->output_format == OUTPUT_NONE) key_null(j, "rows_written");
    else key_long(j, "rows_written", sm->rows_written);
    if (sm->budget) key_long(j, "diagnostics_rows", sm->budget->rows);
    end(j);
    end(j);
    put(j, "\n");
}

/* ------------------------------------------------------------------------------------ */
/* The file: written whole to DIR/summary.json.tmp, synced, renamed over summary.json    */
/* (a reader sees the old file or the new one, never a part)                             */
/* ------------------------------------------------------------------------------------ */

/* A run that failed or stopped has reported that already: its summary's own failure (the
 * same full disk, most likely) is then a note, so that the run's message stays the one. */
static const char *severity(const summary *sm) { return sm->exit_status == 0 ? "error" : "note"; }

int summary_write_json(const summary *sm)
{
    char path[APF_PATH_MAX + 32];
    snprintf(path, sizeof path, "%s/summary.json", sm->output_dir);
    json j = {0};
    summary_json(&j, sm);
    if (j.out.failed) {
        fprintf(diagnostics_stream(), "apfsim: %s: %s: out of memory writing the summary\n", severity(sm), path);
        free(j.out.data);
        return -1;
    }
    char error[2 * APF_PATH_MAX + 128];
    int status = file_replace(path, j.out.data, j.out.length, error, sizeof error);
    free(j.out.data);
    if (status != 0) {
        fprintf(diagnostics_stream(), "apfsim: %s: %s\n", severity(sm), error);
        fflush(diagnostics_stream());
        return -1;
    }
    return 0;
}

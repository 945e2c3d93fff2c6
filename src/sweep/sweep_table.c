/* The rows of a sweep and its files (see sweep_table.h). Numbers as %.17g (they read back
 * to the same doubles, the figures of the members' summary.json exactly), an unknown one
 * as an empty field; the reason quoted as CSV does (RFC 4180), its line breaks as "; ". */
#define _POSIX_C_SOURCE 200809L
#include "sweep/sweep_table.h"

#include "config/config.h"
#include "base/file_write.h"
#include "base/text_buffer.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>


/* ------------------------------------------------------------------------------------ */
/* Rows and values, into a text_buffer (base/text_buffer.h)                              */
/* ------------------------------------------------------------------------------------ */

static void put_number(text_buffer *t, double value)
{
    if (isfinite(value)) text_put(t, "%.17g", value);
}

/* the member and its varied values: the start of its row, the same text on a resume */
static void put_member(text_buffer *t, const sweep_spec *spec, long member)
{
    double values[3 * (SWEEP_AXES_MAX + 64)]; /* vectors of up to 3 components */
    double *v = spec->columns <= (int)(sizeof values / sizeof values[0]) ? values : NULL;
    if (!v) {
        t->failed = true;
        return;
    }
    sweep_member_values(spec, member, v);
    text_put(t, "%ld", member);
    int column = 0;
    for (int a = 0; a < spec->n_axes + spec->n_random; ++a) {
        const sweep_key *k = a < spec->n_axes ? &spec->axes[a].k : &spec->random[a - spec->n_axes].k;
        for (int c = 0; c < k->width; ++c) {
            char number[40];
            sweep_format_number(v[column++], k->kind == CONFIG_KEY_WHOLE, number, sizeof number);
            text_put(t, ",%s", number);
        }
    }
}

void sweep_table_header(const sweep_spec *spec, char *buffer, size_t size)
{
    size_t used = (size_t)snprintf(buffer, size, "member");
    for (int c = 0; c < spec->columns && used < size; ++c) {
        char name[SWEEP_KEY_MAX + 8];
        sweep_column_name(spec, c, name, sizeof name);
        used += (size_t)snprintf(buffer + used, size - used, ",%s", name);
    }
    if (used < size)
        snprintf(buffer + used, size - used,
                 ",status,reason,steps,t,final_distance,arrived,t_arrival,max_formation_error,"
                 "min_obstacle_clearance,min_workspace_clearance,min_robot_separation,saturated_stages,wall_s,"
                 "safety_filtered_stages,safety_saturated_stages,safety_infeasible_stages,safety_min_h\n");
}

char *sweep_table_format(const sweep_spec *spec, const sweep_result *r)
{
    text_buffer t = {0};
    put_member(&t, spec, r->member);
    text_put(&t, ",%s,\"", failure_name((apf_failure)r->status));
    for (const char *p = r->reason; *p && p < r->reason + sizeof r->reason; ++p) {
        if (*p == '"') text_put(&t, "\"\"");
        else if (*p == '\n') text_put(&t, "; ");
        else if (*p != '\r') text_put(&t, "%c", *p);
    }
    text_put(&t, "\",%ld,", r->steps);
    put_number(&t, r->t);
    text_put(&t, ",");
    put_number(&t, r->final_distance);
    text_put(&t, ",%s,", r->arrived ? "true" : "false");
    if (r->arrived) put_number(&t, r->t_arrival);
    const double rest[] = {r->max_formation_error, r->min_obstacle_clearance, r->min_workspace_clearance,
                           r->min_robot_separation};
    for (size_t i = 0; i < sizeof rest / sizeof rest[0]; ++i) {
        text_put(&t, ",");
        put_number(&t, rest[i]);
    }
    text_put(&t, ",%" PRId64 ",", r->saturated_stages);
    put_number(&t, r->wall_s);
    const double safety[] = {r->safety_filtered_stages, r->safety_saturated_stages, r->safety_infeasible_stages,
                             r->safety_min_h};
    for (size_t i = 0; i < sizeof safety / sizeof safety[0]; ++i) {
        text_put(&t, ",");
        put_number(&t, safety[i]);
    }
    text_put(&t, "\n");
    if (t.failed) {
        free(t.data);
        return NULL;
    }
    return t.data;
}

/* ------------------------------------------------------------------------------------ */
/* The table                                                                             */
/* ------------------------------------------------------------------------------------ */

static void path_of(const sweep_table *table, const char *name, char *buffer, size_t size)
{
    snprintf(buffer, size, "%s/%s", table->dir, name);
}

int sweep_table_init(sweep_table *table, const sweep_spec *spec, const char *dir)
{
    memset(table, 0, sizeof *table);
    table->spec = spec;
    snprintf(table->dir, sizeof table->dir, "%s", dir);
    size_t n = spec->members > 0 ? (size_t)spec->members : 1;
    table->lines = calloc(n, sizeof *table->lines);
    table->status = malloc(n * sizeof *table->status);
    if (!table->lines || !table->status) return -1;
    for (size_t k = 0; k < n; ++k)
        table->status[k] = -1;
    return 0;
}

static void fail(sweep_table *table, const char *format, ...) __attribute__((format(printf, 2, 3)));
static void fail(sweep_table *table, const char *format, ...)
{
    if (table->failed) return;
    va_list args;
    va_start(args, format);
    vsnprintf(table->error, sizeof table->error, format, args);
    va_end(args);
    table->failed = true;
}

/* one whole row, in one write */
static void write_row(sweep_table *table, FILE *file, const char *name, const char *line)
{
    if (!file || table->failed) return;
    if (fputs(line, file) == EOF || fflush(file) != 0) fail(table, "%s/%s: write failed: %s", table->dir, name, strerror(errno));
}

static void hold(sweep_table *table, long member, int status, char *line)
{
    free(table->lines[member]);
    if (table->status[member] >= 0) {
        table->counts[table->status[member]]--;
        table->done--;
    }
    table->lines[member] = line;
    table->status[member] = status;
    table->counts[status]++;
    table->done++;
}

/* the status word of a row: the field after the varied values */
static int status_of_line(const sweep_spec *spec, const char *line)
{
    const char *p = line;
    for (int c = 0; c <= spec->columns; ++c) {
        p = strchr(p, ',');
        if (!p) return -1;
        ++p;
    }
    size_t length = strcspn(p, ",");
    int kind = failure_of_name(p, length);
    return kind == APF_STOP_SIGNAL ? -1 : kind; /* no member is stopped by a signal */
}

static int read_rows(sweep_table *table, const char *name, bool required, diagnostics *diag)
{
    char path[APF_PATH_MAX + 64], header[8192];
    path_of(table, name, path, sizeof path);
    FILE *file = fopen(path, "r");
    if (!file) {
        if (!required && errno == ENOENT) return 0;
        diagnostics_add(diag, "%s: cannot read the table to resume (--resume): %s", path, strerror(errno));
        return -1;
    }
    sweep_table_header(table->spec, header, sizeof header);
    char *line = NULL;
    size_t capacity = 0;
    ssize_t length;
    long number = 0;
    int status = 0;
    while ((length = getline(&line, &capacity, file)) > 0) {
        ++number;
        if (line[length - 1] != '\n') break; /* cut by a kill: run again */
        if (number == 1) {
            if (strcmp(line, header) != 0) {
                diagnostics_add(diag,
                                "%s:1: the table's columns are not this sweep's (another sweep file?): expected %.*s",
                                path, (int)strlen(header) - 1, header);
                status = -1;
                break;
            }
            continue;
        }
        char *end;
        long member = strtol(line, &end, 10);
        text_buffer start = {0};
        if (end != line && member >= 0 && member < table->spec->members) put_member(&start, table->spec, member);
        int row_status = status_of_line(table->spec, line);
        if (!start.data || strncmp(line, start.data, start.length) != 0 || line[start.length] != ',' ||
            row_status < 0) {
            diagnostics_add(diag, "%s:%ld: not a row of this sweep (member %ld has other values, or the row is "
                                  "damaged): %.80s",
                            path, number, member, line);
            free(start.data);
            status = -1;
            break;
        }
        free(start.data);
        char *copy = strdup(line);
        if (!copy) {
            diagnostics_add(diag, "%s: out of memory", path);
            status = -1;
            break;
        }
        hold(table, member, row_status, copy);
    }
    free(line);
    fclose(file);
    return status;
}

int sweep_table_resume(sweep_table *table, diagnostics *diag)
{
    if (read_rows(table, "sweep.csv", true, diag) != 0) return -1;
    return read_rows(table, "sweep.pending.csv", false, diag);
}

/* name replaced whole (through NAME.tmp): the header and the rows held, of the prefix
 * (part 0), past it (part 1, no header: sweep.pending.csv) or all (part 2) */
static int write_whole(sweep_table *table, const char *name, int part)
{
    text_buffer t = {0};
    char header[8192];
    sweep_table_header(table->spec, header, sizeof header);
    if (part != 1) text_put(&t, "%s", header);
    long prefix = 0;
    while (prefix < table->spec->members && table->lines[prefix])
        ++prefix;
    for (long k = part == 1 ? prefix : 0; k < (part == 0 ? prefix : table->spec->members); ++k)
        if (table->lines[k]) text_put(&t, "%s", table->lines[k]);
    char path[APF_PATH_MAX + 64], error[APF_PATH_MAX + 256];
    path_of(table, name, path, sizeof path);
    if (t.failed) {
        fail(table, "%s: out of memory", path);
        free(t.data);
        return -1;
    }
    int status = file_replace(path, t.data ? t.data : "", t.length, error, sizeof error);
    free(t.data);
    if (status != 0) {
        fail(table, "%s", error);
        return -1;
    }
    table->prefix = prefix;
    return 0;
}

static FILE *open_append(sweep_table *table, const char *name, diagnostics *diag)
{
    char path[APF_PATH_MAX + 64];
    path_of(table, name, path, sizeof path);
    FILE *file = fopen(path, "a");
    if (!file) {
        diagnostics_add(diag, "%s: cannot open for writing: %s", path, strerror(errno));
        return NULL;
    }
    setvbuf(file, NULL, _IOFBF, 1 << 16); /* a row is one write: the buffer holds the longest */
    return file;
}

int sweep_table_open(sweep_table *table, diagnostics *diag)
{
    if (write_whole(table, "sweep.csv", 0) != 0 || write_whole(table, "sweep.pending.csv", 1) != 0) {
        diagnostics_add(diag, "%s", table->error);
        return -1;
    }
    table->csv = open_append(table, "sweep.csv", diag);
    table->pending = table->csv ? open_append(table, "sweep.pending.csv", diag) : NULL;
    return table->pending ? 0 : -1;
}

void sweep_table_add(sweep_table *table, long member, int status, char *line)
{
    if (member < 0 || member >= table->spec->members) {
        free(line);
        return;
    }
    hold(table, member, status, line);
    if (member != table->prefix) {
        if (member < table->prefix) return; /* rewritten at the end */
        write_row(table, table->pending, "sweep.pending.csv", line);
        return;
    }
    while (table->prefix < table->spec->members && table->lines[table->prefix])
        write_row(table, table->csv, "sweep.csv", table->lines[table->prefix++]);
}

int sweep_table_close(sweep_table *table)
{
    if (table->csv && fclose(table->csv) != 0) fail(table, "%s/sweep.csv: write failed: %s", table->dir, strerror(errno));
    if (table->pending) fclose(table->pending);
    table->csv = table->pending = NULL;
    if (write_whole(table, "sweep.csv", 2) != 0) return -1;
    char path[APF_PATH_MAX + 64];
    path_of(table, "sweep.pending.csv", path, sizeof path);
    if (unlink(path) != 0 && errno != ENOENT) fail(table, "%s: cannot remove: %s", path, strerror(errno));
    return table->failed ? -1 : 0;
}

void sweep_table_destroy(sweep_table *table)
{
    if (table->csv) fclose(table->csv);
    if (table->pending) fclose(table->pending);
    for (long k = 0; table->lines && k < table->spec->members; ++k)
        free(table->lines[k]);
    free(table->lines);
    free(table->status);
    memset(table, 0, sizeof *table);
}

/* ------------------------------------------------------------------------------------ */
/* sweep.json                                                                            */
/* ------------------------------------------------------------------------------------ */

static void put_string(text_buffer *t, const char *s)
{
    text_put(t, "\"");
    for (const unsigned char *p = (const unsigned char *)(s ? s : ""); *p; ++p) {
        if (*p == '"' || *p == '\\') text_put(t, "\\%c", *p);
        else if (*p < 0x20) text_put(t, "\\u%04x", *p);
        else text_put(t, "%c", *p);
    }
    text_put(t, "\"");
}

static void put_json_number(text_buffer *t, double value)
{
    if (isfinite(value)) text_put(t, "%.17g", value);
    else text_put(t, "null");
}

static void put_key(text_buffer *t, const sweep_key *k)
{
    text_put(t, "\"key\": ");
    put_string(t, k->key);
    text_put(t, ", \"kind\": \"%s\"", k->kind == CONFIG_KEY_PAIR ? (k->width == 3 ? "triple" : "pair")
                                      : k->kind == CONFIG_KEY_WHOLE ? "whole" : "number");
}

static void put_value(text_buffer *t, const double *v, int width)
{
    if (width > 1) { /* a vector: [x, y] or [x, y, z] */
        text_put(t, "[");
        for (int c = 0; c < width; ++c) {
            if (c > 0) text_put(t, ", ");
            put_json_number(t, v[c]);
        }
        text_put(t, "]");
    } else {
        put_json_number(t, v[0]);
    }
}

int sweep_table_write_json(sweep_table *table, const sweep_summary *sm)
{
    const sweep_spec *spec = table->spec;
    static const char *const combine[] = {"product", "zip"}, *const keep[] = {"none", "summary", "all"},
                             *const spacing[] = {"list", "linear", "log"};
    text_buffer t = {0};
    text_put(&t, "{\n  \"apfsim_version\": ");
    put_string(&t, sm->version);
    text_put(&t, ",\n  \"config\": ");
    put_string(&t, sm->config_path);
    text_put(&t, ",\n  \"sweep\": ");
    put_string(&t, sm->sweep_path);
    text_put(&t, ",\n  \"set\": [");
    for (int i = 0; i < sm->n_base_sets; ++i) {
        text_put(&t, "%s", i ? ", " : "");
        put_string(&t, sm->base_sets[i]);
    }
    text_put(&t, "],\n  \"status\": \"%s\",\n  \"exit_status\": %d,\n  \"stopped\": ",
        sm->exit_status == 0 ? "completed" : "interrupted", sm->exit_status);
    if (sm->stopped) put_string(&t, sm->stopped);
    else text_put(&t, "null");
    text_put(&t, ",\n  \"members\": %ld,\n  \"members_done\": %ld,\n  \"counts\": {", spec->members, table->done);
    for (int s = 0; s < APF_FAILURE_COUNT; ++s) /* no member is stopped by a signal */
        if (s != APF_STOP_SIGNAL) text_put(&t, "%s\"%s\": %ld", s ? ", " : "", failure_name((apf_failure)s), table->counts[s]);
    text_put(&t, "},\n  \"members_run\": %ld,\n  \"wall_s\": ", sm->members_run);
    put_json_number(&t, sm->wall_s);
    text_put(&t, ",\n  \"members_per_second\": ");
    put_json_number(&t, sm->wall_s > 0 ? (double)sm->members_run / sm->wall_s : NAN);
    text_put(&t, ",\n  \"ranks\": %d,\n  \"groups\": %d,\n  \"ranks_per_member\": %ld,\n", sm->ranks, sm->groups,
        spec->ranks_per_member);
    text_put(&t, "  \"resolved\": {\n    \"combine\": \"%s\", \"samples\": %ld, \"seed\": %ld, \"keep\": \"%s\", "
            "\"arrival_radius\": ",
        combine[spec->combine], spec->samples, spec->seed, keep[spec->keep]);
    put_json_number(&t, spec->arrival_radius);
    text_put(&t, ", \"points\": %ld,\n    \"axes\": [", spec->points);
    for (int a = 0; a < spec->n_axes; ++a) {
        const sweep_axis *axis = &spec->axes[a];
        text_put(&t, "%s\n      {", a ? "," : "");
        put_key(&t, &axis->k);
        text_put(&t, ", \"spacing\": \"%s\", \"values\": [", spacing[axis->spacing]);
        for (long i = 0; i < axis->count; ++i) {
            text_put(&t, "%s", i ? ", " : "");
            put_value(&t, axis->values + (size_t)i * (size_t)axis->k.width, axis->k.width);
        }
        text_put(&t, "]}");
    }
    text_put(&t, "%s],\n    \"random\": [", spec->n_axes ? "\n    " : "");
    for (int r = 0; r < spec->n_random; ++r) {
        const sweep_random *random = &spec->random[r];
        text_put(&t, "%s\n      {", r ? "," : "");
        put_key(&t, &random->k);
        text_put(&t, ", \"lower\": ");
        put_value(&t, random->lower, random->k.width);
        text_put(&t, ", \"upper\": ");
        put_value(&t, random->upper, random->k.width);
        text_put(&t, "}");
    }
    text_put(&t, "%s],\n    \"prng\": \"SplitMix64 from mix(seed ^ mix(member + 1)); u = (z >> 11) 2^-53\"\n  }\n}\n",
        spec->n_random ? "\n    " : "");
    char path[APF_PATH_MAX + 64], error[APF_PATH_MAX + 256];
    path_of(table, "sweep.json", path, sizeof path);
    if (t.failed) {
        free(t.data);
        fail(table, "%s: out of memory", path);
        return -1;
    }
    int status = file_replace(path, t.data, t.length, error, sizeof error);
    free(t.data);
    if (status != 0) fail(table, "%s", error);
    return status;
}

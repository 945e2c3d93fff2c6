/* Writing the configuration: run.cfg (the resolved run, from the settings table with one
 * write operation per setting type), --help's schema, and what robots.dat and edges.dat
 * (io/robot_tables.c) write of a robot: its name and its numbers. Generator groups are
 * written as groups, so that a rerun of run.cfg regenerates the same robots and edges and
 * --check stays short at any N. */
#include "config/config.h"

#include "config/config_internal.h"

#include <stdlib.h>
#include <string.h>

void config_format_double(double x, char *buffer, size_t size)
{
    for (int digits = 15; digits <= 17; ++digits) {
        snprintf(buffer, size, "%.*g", digits, x);
        if (strtod(buffer, NULL) == x) break;
    }
    if (!strpbrk(buffer, ".eEn")) {
        size_t length = strlen(buffer);
        if (length + 2 < size) memcpy(buffer + length, ".0", 3);
    }
}

static void write_number(FILE *stream, double x)
{
    char number[64];
    config_format_double(x, number, sizeof number);
    fputs(number, stream);
}

static void write_quoted(FILE *stream, const char *text)
{
    fputc('"', stream);
    for (const char *p = text; *p; ++p) {
        if (*p == '"' || *p == '\\') fputc('\\', stream);
        fputc(*p, stream);
    }
    fputc('"', stream);
}

/* ------------------------------------------------------------------------------------ */
/* The per-type write operations: the value of spec at base                              */
/* ------------------------------------------------------------------------------------ */

typedef void (*write_op)(FILE *stream, const setting_spec *spec, const void *base, const char *indent);

static const void *field_of(const setting_spec *spec, const void *base)
{
    return (const char *)base + spec->offset;
}

static void write_float(FILE *stream, const setting_spec *spec, const void *base, const char *indent)
{
    (void)indent;
    double x;
    memcpy(&x, field_of(spec, base), sizeof x);
    write_number(stream, x);
}

static void write_int(FILE *stream, const setting_spec *spec, const void *base, const char *indent)
{
    (void)indent;
    long x;
    memcpy(&x, field_of(spec, base), sizeof x);
    fprintf(stream, "%ld", x);
}

static void write_bool(FILE *stream, const setting_spec *spec, const void *base, const char *indent)
{
    (void)indent;
    bool x;
    memcpy(&x, field_of(spec, base), sizeof x);
    fputs(x ? "true" : "false", stream);
}

static void write_string(FILE *stream, const setting_spec *spec, const void *base, const char *indent)
{
    (void)indent;
    write_quoted(stream, field_of(spec, base));
}

static void write_choice(FILE *stream, const setting_spec *spec, const void *base, const char *indent)
{
    (void)indent;
    int index;
    char name[64];
    memcpy(&index, field_of(spec, base), sizeof index);
    write_quoted(stream, settings_choice_name(spec->choices, index, name, sizeof name));
}

/* The run config_write_resolved writes (NULL: --help's defaults): a 3-D run's vectors
 * take their z, a list robot's from params->robots_z. */
static const apf_params *writing;

static void write_vec2(FILE *stream, const setting_spec *spec, const void *base, const char *indent)
{
    (void)indent;
    double x[3] = {0, 0, 0};
    memcpy(x, field_of(spec, base), 2 * sizeof *x);
    bool space = writing && writing->dimension == 3;
    if (space && spec->scope != SCOPE_ROBOT) {
        memcpy(&x[2], (const char *)field_of(spec, base) + 2 * sizeof *x, sizeof *x);
    } else if (space && writing->robots) {
        apf_robot_z z = params_robot_z(writing, (const apf_robot *)base - writing->robots);
        memcpy(&x[2], (const char *)&z + spec->z_offset, sizeof *x);
    }
    fputc('[', stream);
    write_number(stream, x[0]);
    fputs(", ", stream);
    write_number(stream, x[1]);
    if (space) {
        fputs(", ", stream);
        write_number(stream, x[2]);
    }
    fputc(']', stream);
}

static void write_length(FILE *stream, const setting_spec *spec, const void *base, const char *indent)
{
    bool word;
    memcpy(&word, (const char *)base + spec->flag_offset, sizeof word);
    if (word)
        write_quoted(stream, spec->word);
    else
        write_float(stream, spec, base, indent);
}

static void write_keys(FILE *stream, setting_scope scope, const void *base, int kind, const char *separator);

/* A generator group: its keys (those of its kind), defaults filled in. */
static bool write_generator_group(FILE *stream, const setting_spec *spec, const void *params)
{
    if (spec->group_scope == SCOPE_RUN) return false;
    const char *group = (const char *)params + spec->group_offset;
    apf_group_head head;
    memcpy(&head, group, sizeof head);
    if (!head.given) return false;
    const setting_spec *selector = settings_selector(spec->group_scope);
    int kind = 0;
    if (selector) memcpy(&kind, group + selector->offset, sizeof kind);
    fputs("{ ", stream);
    write_keys(stream, spec->group_scope, group, kind, " ");
    fputs("}", stream);
    return true;
}

static void write_list(FILE *stream, const setting_spec *spec, const void *params, const char *indent)
{
    if (write_generator_group(stream, spec, params)) return;
    const char *items;
    memcpy(&items, field_of(spec, params), sizeof items);
    apf_index n;
    memcpy(&n, (const char *)params + spec->count_offset, sizeof n);
    fputs("(", stream);
    for (apf_index i = 0; i < n; ++i) {
        fprintf(stream, "%s\n%s  { ", i ? "," : "", indent);
        write_keys(stream, spec->item_scope, items + (size_t)i * spec->item_size, 0, " ");
        fputs("}", stream);
    }
    if (n)
        fprintf(stream, "\n%s)", indent);
    else
        fputs(")", stream);
}

static void write_edges(FILE *stream, const setting_spec *spec, const void *base, const char *indent)
{
    (void)indent;
    const apf_params *params = base;
    if (params->edges_kind == EDGES_COMPLETE) {
        write_quoted(stream, spec->word);
        return;
    }
    if (write_generator_group(stream, spec, params)) return;
    fputs("(", stream);
    for (int e = 0; e < params->n_edges; ++e)
        fprintf(stream, "%s[\"%s\", \"%s\"]", e ? ", " : " ", params->robots[params->edges[e][0]].name,
                params->robots[params->edges[e][1]].name);
    fputs(params->n_edges ? " )" : ")", stream);
}

/* A passed-through group: its keys as read, one a line. */
static void write_passthrough(FILE *stream, const setting_spec *spec, const void *base, const char *indent)
{
    const apf_plugin_settings *settings = field_of(spec, base);
    fputs("{", stream);
    for (int k = 0; k < settings->count; ++k) {
        const apf_plugin_setting *item = &settings->item[k];
        fprintf(stream, "\n%s  %s = ", indent, item->name);
        switch (item->kind) {
        case PLUGIN_VALUE_INT: fprintf(stream, "%ld%s", item->integer, item->integer != (int)item->integer ? "L" : ""); break;
        case PLUGIN_VALUE_BOOL: fputs(item->integer ? "true" : "false", stream); break;
        case PLUGIN_VALUE_STRING: write_quoted(stream, item->text); break;
        case PLUGIN_VALUE_VECTOR:
            fputs("[", stream);
            for (int i = 0; i < item->count; ++i) {
                if (i) fputs(", ", stream);
                write_number(stream, item->number[i]);
            }
            fputs("]", stream);
            break;
        default: write_number(stream, item->number[0]); break;
        }
        fputs(";", stream);
    }
    if (settings->count) fprintf(stream, "\n%s", indent);
    fputs("}", stream);
}

static const write_op write_ops[SETTING_TYPE_COUNT] = {
    [SETTING_FLOAT] = write_float, [SETTING_INT] = write_int,       [SETTING_BOOL] = write_bool,
    [SETTING_STRING] = write_string, [SETTING_CHOICE] = write_choice, [SETTING_VEC2] = write_vec2,
    [SETTING_LENGTH] = write_length, [SETTING_EDGES] = write_edges,   [SETTING_LIST] = write_list,
    [SETTING_PASSTHROUGH] = write_passthrough,
};

/* "key = value;" for every key of a flat scope (a list item, a generator group of kind). */
static void write_keys(FILE *stream, setting_scope scope, const void *base, int kind, const char *separator)
{
    for (size_t k = 0; k < settings_count; ++k) {
        const setting_spec *spec = &settings_table[k];
        if (spec->scope != scope || !settings_applies(spec, kind)) continue;
        if (spec->scope != SCOPE_RUN && spec->need == SETTING_NO_DEFAULT) { /* written only when given */
            bool present;
            memcpy(&present, (const char *)base + spec->given_offset, sizeof present);
            if (!present) continue;
        }
        fprintf(stream, "%s = ", spec->key);
        write_ops[spec->type](stream, spec, base, "");
        fprintf(stream, ";%s", separator);
    }
}

/* ------------------------------------------------------------------------------------ */
/* run.cfg                                                                               */
/* ------------------------------------------------------------------------------------ */

/* Number of leading components two dotted paths share. */
static int common_depth(const char *a, const char *b, int max_depth)
{
    int depth = 0;
    while (depth < max_depth) {
        size_t la = strcspn(a, "."), lb = strcspn(b, ".");
        if (la != lb || strncmp(a, b, la) != 0 || !a[la] || !b[lb]) break;
        a += la + 1;
        b += lb + 1;
        ++depth;
    }
    return depth;
}

static int depth_of(const char *key)
{
    int depth = 0;
    for (const char *p = key; *p; ++p)
        depth += *p == '.';
    return depth;
}

/* Whether run.cfg leaves the key out: a key saying what an earlier key of the table says
 * (dt after steps, resolved), or a key of an optional group that was not given. */
static bool left_out(const setting_spec *spec, const apf_params *params)
{
    if (spec->exclusive_with) {
        const setting_spec *twin = settings_find(spec->exclusive_with, SCOPE_RUN);
        if (twin && twin < spec) return true;
    }
    if (spec->optional_group) {
        bool present;
        memcpy(&present, (const char *)params + spec->presence_offset, sizeof present);
        if (!present) return true;
    }
    return false;
}

void config_write_resolved(FILE *stream, const apf_params *given)
{
    fprintf(stream, "# Resolved configuration of an apfsim run (read from %s).\n", given->config_path);
    /* listed robots are written where they start (start = { ... } applied): the start
     * group then reads back as no change; a generator is written as such, with its start */
    apf_params resolved = *given; /* shallow: only read below */
    if (!given->layout.head.given) {
        resolved.start_offset[0] = resolved.start_offset[1] = resolved.start_offset[2] = 0.0;
        resolved.start_rotation = 0.0;
    }
    const apf_params *params = &resolved;
    writing = params;
    const char *open = ""; /* the key whose groups are open */
    int open_depth = 0;
    for (size_t i = 0; i < settings_count; ++i) {
        const setting_spec *spec = &settings_table[i];
        if (spec->scope != SCOPE_RUN || left_out(spec, params)) continue;
        int depth = depth_of(spec->key);
        int keep = common_depth(open, spec->key, open_depth < depth ? open_depth : depth);
        for (int d = open_depth; d > keep; --d)
            fprintf(stream, "%*s};\n", 2 * (d - 1), "");
        const char *p = spec->key;
        for (int d = 0; d < depth; ++d) {
            size_t length = strcspn(p, ".");
            if (d >= keep) fprintf(stream, "%*s%.*s = {\n", 2 * d, "", (int)length, p);
            p += length + 1;
        }
        char indent[64];
        snprintf(indent, sizeof indent, "%*s", 2 * depth, "");
        fprintf(stream, "%s%s = ", indent, p);
        write_ops[spec->type](stream, spec, params, indent);
        fputs(";\n", stream);
        open = spec->key;
        open_depth = depth;
    }
    for (int d = open_depth; d > 0; --d)
        fprintf(stream, "%*s};\n", 2 * (d - 1), "");
    writing = NULL;
}

/* ------------------------------------------------------------------------------------ */
/* --help                                                                                */
/* ------------------------------------------------------------------------------------ */

void config_print_schema(FILE *stream)
{
    int scope = -1;
    char expected[256];
    for (size_t i = 0; i < settings_count; ++i) {
        const setting_spec *spec = &settings_table[i];
        if ((int)spec->scope != scope) {
            scope = (int)spec->scope;
            const setting_spec *owner = settings_owner(spec->scope);
            if (owner && owner->item_scope == spec->scope)
                fprintf(stream, "  each item of %s = ( { ... }, ... ):\n", owner->key);
            else if (owner)
                fprintf(stream, "  %s = { ... } (a generator; keys marked [kinds] belong to those kinds):\n",
                        owner->key);
        }
        settings_describe(spec, expected, sizeof expected);
        bool nested = spec->scope == SCOPE_RUN && strchr(spec->key, '.') != strrchr(spec->key, '.');
        const char *need = spec->need == SETTING_REQUIRED ? (nested ? "required in its group" : "required")
                           : spec->default_value          ? spec->default_value
                                                          : "see meaning";
        bool self_described = spec->type == SETTING_EDGES || spec->type == SETTING_LIST;
        char applies[80] = "";
        if (spec->applies) snprintf(applies, sizeof applies, "[%s] ", spec->applies);
        fprintf(stream, "  %-28s %-12s %s%s%s%s%s\n", spec->key, need, applies, spec->meaning,
                self_described ? "" : " (", self_described ? "" : expected, self_described ? "" : ")");
    }
}


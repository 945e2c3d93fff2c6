/* Configuration: libconfig file + --set overrides -> validated apf_params.
 * Every key is looked up in the settings table; values are converted and range-checked
 * by one function (assign_value) whether they come from the file, a default or --set. */
#include "apfsim/config.h"

#include "apfsim/potential.h"
#include "apfsim/settings.h"

#include <ctype.h>
#include <libconfig.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

enum { KEY_MAX = 256, MAX_PRESENT_GROUPS = 32 };

typedef struct edge_names {
    char a[APF_NAME_MAX], b[APF_NAME_MAX];
    int line;
} edge_names;

/* What one parse has seen so far. */
typedef struct parse_context {
    const char *source; /* the file name, or "--set" */
    bool no_lines;      /* --set values: their scratch line numbers mean nothing */
    diagnostics *diag;
    apf_params *params;
    bool seen[64]; /* per RUN-scope spec: given by the file or --set */
    int seen_line[64];
    char present_groups[MAX_PRESENT_GROUPS][KEY_MAX];
    int n_present_groups;
    edge_names *edges; /* formation.edges as names, resolved after robots */
    int n_edges;
    int edges_line;
} parse_context;

/* ------------------------------------------------------------------------------------ */
/* Reporting                                                                             */
/* ------------------------------------------------------------------------------------ */

static void report(parse_context *ctx, int line, const char *key, const char *format, ...)
    __attribute__((format(printf, 4, 5)));

static void report(parse_context *ctx, int line, const char *key, const char *format, ...)
{
    char message[1024];
    va_list args;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    if (line > 0 && !ctx->no_lines)
        diagnostics_add(ctx->diag, "%s:%d: %s: %s", ctx->source, line, key, message);
    else
        diagnostics_add(ctx->diag, "%s: %s: %s", ctx->source, key, message);
}

static int line_of(const config_setting_t *setting)
{
    return setting ? (int)config_setting_source_line(setting) : 0;
}

/* A short account of what a setting holds, for "got ..." in messages. */
static void describe_value(const config_setting_t *setting, char *buffer, size_t size)
{
    switch (config_setting_type(setting)) {
    case CONFIG_TYPE_INT:
    case CONFIG_TYPE_INT64:
        snprintf(buffer, size, "%lld", config_setting_get_int64(setting));
        break;
    case CONFIG_TYPE_FLOAT:
        snprintf(buffer, size, "%.17g", config_setting_get_float(setting));
        break;
    case CONFIG_TYPE_STRING:
        snprintf(buffer, size, "\"%s\"", config_setting_get_string(setting));
        break;
    case CONFIG_TYPE_BOOL:
        snprintf(buffer, size, "%s", config_setting_get_bool(setting) ? "true" : "false");
        break;
    case CONFIG_TYPE_ARRAY:
        snprintf(buffer, size, "an array of %d", config_setting_length(setting));
        break;
    case CONFIG_TYPE_LIST:
        snprintf(buffer, size, "a list of %d", config_setting_length(setting));
        break;
    case CONFIG_TYPE_GROUP:
        snprintf(buffer, size, "a group");
        break;
    default:
        snprintf(buffer, size, "nothing");
        break;
    }
}

static void report_expected(parse_context *ctx, const config_setting_t *setting, const char *key,
                            const setting_spec *spec)
{
    char expected[256], got[256];
    settings_describe(spec, expected, sizeof expected);
    describe_value(setting, got, sizeof got);
    report(ctx, line_of(setting), key, "expected %s, got %s", expected, got);
}

/* ------------------------------------------------------------------------------------ */
/* Values                                                                                */
/* ------------------------------------------------------------------------------------ */

static bool is_number(const config_setting_t *setting)
{
    int type = config_setting_type(setting);
    return type == CONFIG_TYPE_INT || type == CONFIG_TYPE_INT64 || type == CONFIG_TYPE_FLOAT;
}

static double number_of(const config_setting_t *setting)
{
    return config_setting_type(setting) == CONFIG_TYPE_FLOAT ? config_setting_get_float(setting)
                                                             : (double)config_setting_get_int64(setting);
}

static bool in_bounds(const setting_spec *spec, double value)
{
    return spec->min_exclusive ? value > spec->min : value >= spec->min;
}

static bool name_is_safe(const char *name)
{
    if (!*name) return false;
    for (const char *p = name; *p; ++p)
        if (!isalnum((unsigned char)*p) && *p != '_' && *p != '-' && *p != '.') return false;
    return true;
}

static void parse_group(parse_context *ctx, const config_setting_t *group, const char *spec_prefix,
                        const char *display_prefix, setting_scope scope, void *base, bool *item_seen);
static void apply_defaults(parse_context *ctx, setting_scope scope, void *base);

static void assign_edges(parse_context *ctx, const config_setting_t *setting, const char *key,
                         const setting_spec *spec)
{
    apf_params *params = ctx->params;
    ctx->edges_line = line_of(setting);
    if (config_setting_type(setting) == CONFIG_TYPE_STRING) {
        if (strcmp(config_setting_get_string(setting), "complete") != 0) {
            report_expected(ctx, setting, key, spec);
            return;
        }
        params->edges_complete = true;
        ctx->n_edges = 0;
        return;
    }
    int type = config_setting_type(setting);
    if (type != CONFIG_TYPE_LIST && type != CONFIG_TYPE_ARRAY) {
        report_expected(ctx, setting, key, spec);
        return;
    }
    int n = config_setting_length(setting);
    edge_names *edges = calloc(n > 0 ? (size_t)n : 1, sizeof *edges);
    if (!edges) {
        report(ctx, line_of(setting), key, "out of memory");
        return;
    }
    int count = 0;
    for (int i = 0; i < n; ++i) {
        const config_setting_t *pair = config_setting_get_elem(setting, (unsigned)i);
        const char *a = NULL, *b = NULL;
        if (config_setting_is_aggregate(pair) && config_setting_length(pair) == 2) {
            a = config_setting_get_string_elem(pair, 0);
            b = config_setting_get_string_elem(pair, 1);
        }
        if (!a || !b) {
            char got[256];
            describe_value(pair, got, sizeof got);
            report(ctx, line_of(pair), key, "edge %d: expected a pair of robot names [\"A\", \"B\"], got %s",
                   i + 1, got);
            continue;
        }
        snprintf(edges[count].a, sizeof edges[count].a, "%s", a);
        snprintf(edges[count].b, sizeof edges[count].b, "%s", b);
        edges[count].line = line_of(pair);
        ++count;
    }
    free(ctx->edges);
    ctx->edges = edges;
    ctx->n_edges = count;
    params->edges_complete = false;
}

static void assign_group_list(parse_context *ctx, const config_setting_t *setting, const char *key,
                              const setting_spec *spec)
{
    int type = config_setting_type(setting);
    int n = config_setting_length(setting);
    if ((type != CONFIG_TYPE_LIST && type != CONFIG_TYPE_ARRAY) || (type == CONFIG_TYPE_ARRAY && n > 0)) {
        report_expected(ctx, setting, key, spec);
        return;
    }
    bool robots = strcmp(spec->key, "robots") == 0;
    setting_scope scope = robots ? SCOPE_ROBOT : SCOPE_OBSTACLE;
    size_t item_size = robots ? sizeof(apf_robot) : sizeof(apf_disc);
    char *items = calloc(n > 0 ? (size_t)n : 1, item_size);
    if (!items) {
        report(ctx, line_of(setting), key, "out of memory");
        return;
    }
    for (int i = 0; i < n; ++i) {
        const config_setting_t *item = config_setting_get_elem(setting, (unsigned)i);
        char display[KEY_MAX];
        snprintf(display, sizeof display, "%s[%d]", key, i);
        void *base = items + (size_t)i * item_size;
        if (robots) ((apf_robot *)base)->line = line_of(item);
        if (config_setting_type(item) != CONFIG_TYPE_GROUP) {
            char got[256];
            describe_value(item, got, sizeof got);
            report(ctx, line_of(item), display, "expected a group { ... }, got %s", got);
            continue;
        }
        bool item_seen[64] = {false};
        apply_defaults(ctx, scope, base);
        parse_group(ctx, item, NULL, display, scope, base, item_seen);
    }
    if (robots) {
        free(ctx->params->robots);
        ctx->params->robots = (apf_robot *)items;
        ctx->params->n_robots = n;
    } else {
        free(ctx->params->obstacles);
        ctx->params->obstacles = (apf_disc *)items;
        ctx->params->n_obstacles = n;
    }
}

/* Converts a setting to the spec's type, checks it and stores it at base + offset.
 * Returns false (having reported why) when the value is not acceptable. */
static bool assign_value(parse_context *ctx, const setting_spec *spec, const config_setting_t *setting,
                         void *base, const char *key)
{
    char *field = (char *)base + spec->offset;
    switch (spec->type) {
    case SETTING_FLOAT: {
        if (!is_number(setting) || !isfinite(number_of(setting)) || !in_bounds(spec, number_of(setting)))
            break;
        *(double *)field = number_of(setting);
        return true;
    }
    case SETTING_INT: {
        int type = config_setting_type(setting);
        if (type != CONFIG_TYPE_INT && type != CONFIG_TYPE_INT64) break;
        long long value = config_setting_get_int64(setting);
        if (!in_bounds(spec, (double)value)) break;
        *(long *)field = (long)value;
        return true;
    }
    case SETTING_BOOL:
        if (config_setting_type(setting) != CONFIG_TYPE_BOOL) break;
        *(bool *)field = config_setting_get_bool(setting);
        return true;
    case SETTING_STRING: {
        if (config_setting_type(setting) != CONFIG_TYPE_STRING) break;
        const char *value = config_setting_get_string(setting);
        if (!*value) break;
        if (strlen(value) >= spec->size) {
            report(ctx, line_of(setting), key, "too long (at most %zu characters)", spec->size - 1);
            return false;
        }
        memcpy(field, value, strlen(value) + 1);
        return true;
    }
    case SETTING_CHOICE: {
        if (config_setting_type(setting) != CONFIG_TYPE_STRING) break;
        int index = settings_choice_index(spec->choices, config_setting_get_string(setting));
        if (index < 0) break;
        *(int *)field = index;
        return true;
    }
    case SETTING_VEC2: {
        if (!config_setting_is_aggregate(setting) || config_setting_length(setting) != 2) break;
        const config_setting_t *x = config_setting_get_elem(setting, 0);
        const config_setting_t *y = config_setting_get_elem(setting, 1);
        if (!is_number(x) || !is_number(y) || !isfinite(number_of(x)) || !isfinite(number_of(y))) break;
        ((double *)field)[0] = number_of(x);
        ((double *)field)[1] = number_of(y);
        return true;
    }
    case SETTING_LENGTH: {
        apf_params *params = ctx->params;
        if (config_setting_type(setting) == CONFIG_TYPE_STRING) {
            if (strcmp(config_setting_get_string(setting), "initial") != 0) break;
            params->rest_initial = true;
            return true;
        }
        if (!is_number(setting) || !isfinite(number_of(setting)) || !in_bounds(spec, number_of(setting)))
            break;
        params->rest_initial = false;
        params->rest_length = number_of(setting);
        return true;
    }
    case SETTING_EDGES:
        assign_edges(ctx, setting, key, spec);
        return true;
    case SETTING_GROUP_LIST:
        assign_group_list(ctx, setting, key, spec);
        return true;
    }
    report_expected(ctx, setting, key, spec);
    return false;
}

/* Parses "value = TEXT;" with libconfig, so that defaults and --set values follow the
 * file's own syntax. Returns the setting, or NULL if TEXT is not a value. */
static config_setting_t *parse_value_text(config_t *scratch, const char *text)
{
    size_t length = strlen(text) + 16;
    char *source = malloc(length);
    if (!source) return NULL;
    snprintf(source, length, "value = %s;", text);
    int ok = config_read_string(scratch, source);
    free(source);
    return ok == CONFIG_TRUE ? config_lookup(scratch, "value") : NULL;
}

static void apply_defaults(parse_context *ctx, setting_scope scope, void *base)
{
    for (size_t i = 0; i < settings_count; ++i) {
        const setting_spec *spec = &settings_table[i];
        if (spec->scope != scope || !spec->default_value) continue;
        config_t scratch;
        config_init(&scratch);
        config_setting_t *value = parse_value_text(&scratch, spec->default_value);
        if (value) assign_value(ctx, spec, value, base, spec->key);
        config_destroy(&scratch);
    }
}

/* ------------------------------------------------------------------------------------ */
/* Groups                                                                                */
/* ------------------------------------------------------------------------------------ */

static size_t spec_index(const setting_spec *spec) { return (size_t)(spec - settings_table); }

static bool group_present(const parse_context *ctx, const char *group)
{
    for (int i = 0; i < ctx->n_present_groups; ++i)
        if (strcmp(ctx->present_groups[i], group) == 0) return true;
    return false;
}

static void mark_group_present(parse_context *ctx, const char *group)
{
    if (group_present(ctx, group) || ctx->n_present_groups == MAX_PRESENT_GROUPS) return;
    snprintf(ctx->present_groups[ctx->n_present_groups++], KEY_MAX, "%s", group);
    if (strcmp(group, "potential.workspace") == 0) ctx->params->has_workspace = true;
}

/* The keys a group may hold, for the "unknown key" message. */
static void known_keys(const char *prefix, setting_scope scope, char *buffer, size_t size)
{
    size_t used = 0, prefix_length = prefix ? strlen(prefix) : 0;
    buffer[0] = '\0';
    char last[KEY_MAX] = "";
    for (size_t i = 0; i < settings_count && used < size; ++i) {
        const setting_spec *spec = &settings_table[i];
        if (spec->scope != scope) continue;
        const char *rest = spec->key;
        if (prefix) {
            if (strncmp(spec->key, prefix, prefix_length) != 0 || spec->key[prefix_length] != '.') continue;
            rest = spec->key + prefix_length + 1;
        }
        char child[KEY_MAX];
        size_t length = strcspn(rest, ".");
        snprintf(child, sizeof child, "%.*s", (int)length, rest);
        if (strcmp(child, last) == 0) continue;
        snprintf(last, sizeof last, "%s", child);
        used += (size_t)snprintf(buffer + used, size - used, "%s%s", used ? ", " : "", child);
    }
}

static void parse_group(parse_context *ctx, const config_setting_t *group, const char *spec_prefix,
                        const char *display_prefix, setting_scope scope, void *base, bool *item_seen)
{
    int n = config_setting_length(group);
    for (int i = 0; i < n; ++i) {
        const config_setting_t *member = config_setting_get_elem(group, (unsigned)i);
        const char *name = config_setting_name(member);
        char key[KEY_MAX], display[KEY_MAX];
        snprintf(key, sizeof key, "%s%s%s", spec_prefix ? spec_prefix : "", spec_prefix ? "." : "", name);
        snprintf(display, sizeof display, "%s%s%s", display_prefix ? display_prefix : "",
                 display_prefix ? "." : "", name);

        const setting_spec *spec = settings_find(key, scope);
        if (spec) {
            assign_value(ctx, spec, member, base, display);
            /* seen even when rejected: it was reported, it is not missing too */
            if (scope == SCOPE_RUN) {
                ctx->seen[spec_index(spec)] = true;
                ctx->seen_line[spec_index(spec)] = line_of(member);
            } else {
                item_seen[spec_index(spec)] = true;
            }
        } else if (settings_is_group(key, scope)) {
            if (config_setting_type(member) != CONFIG_TYPE_GROUP) {
                char got[256];
                describe_value(member, got, sizeof got);
                report(ctx, line_of(member), display, "expected a group { ... }, got %s", got);
                continue;
            }
            if (scope == SCOPE_RUN) mark_group_present(ctx, key);
            parse_group(ctx, member, key, display, scope, base, item_seen);
        } else {
            char known[512];
            known_keys(spec_prefix, scope, known, sizeof known);
            report(ctx, line_of(member), display, "unknown key (known here: %s)", known);
        }
    }

    /* required keys of a list item */
    if (scope != SCOPE_RUN) {
        for (size_t i = 0; i < settings_count; ++i) {
            const setting_spec *spec = &settings_table[i];
            if (spec->scope == scope && spec->need == SETTING_REQUIRED && !item_seen[i]) {
                char display[KEY_MAX], expected[256];
                snprintf(display, sizeof display, "%s.%s", display_prefix, spec->key);
                settings_describe(spec, expected, sizeof expected);
                report(ctx, line_of(group), display, "missing required key (%s: %s)", spec->meaning,
                       expected);
            }
        }
    }
}

static void check_required(parse_context *ctx)
{
    for (size_t i = 0; i < settings_count; ++i) {
        const setting_spec *spec = &settings_table[i];
        if (spec->scope != SCOPE_RUN || spec->need != SETTING_REQUIRED || ctx->seen[i]) continue;
        /* a key of a nested group (potential.workspace.radius) is required only in it */
        const char *last_dot = strrchr(spec->key, '.');
        const char *first_dot = strchr(spec->key, '.');
        if (last_dot && last_dot != first_dot) {
            char group[KEY_MAX];
            snprintf(group, sizeof group, "%.*s", (int)(last_dot - spec->key), spec->key);
            if (!group_present(ctx, group)) continue;
        }
        char expected[256];
        settings_describe(spec, expected, sizeof expected);
        report(ctx, 0, spec->key, "missing required key (%s: %s)", spec->meaning, expected);
    }
}

/* ------------------------------------------------------------------------------------ */
/* --set overrides                                                                       */
/* ------------------------------------------------------------------------------------ */

/* A key of one list item, "robots[1].mass" or libconfig's "robots.[1].mass" (likewise
 * potential.obstacles): its spec and the item. Returns 1 found, 0 not such a key, -1 an
 * index out of range (reported). */
static int find_list_item(parse_context *ctx, const char *key, const setting_spec **spec, void **base)
{
    static const struct {
        const char *list;
        setting_scope scope;
    } lists[] = {{"robots", SCOPE_ROBOT}, {"potential.obstacles", SCOPE_OBSTACLE}};
    for (size_t i = 0; i < sizeof lists / sizeof lists[0]; ++i) {
        size_t length = strlen(lists[i].list);
        if (strncmp(key, lists[i].list, length) != 0) continue;
        const char *p = key + length;
        if (*p == '.') ++p;
        if (*p != '[') continue;
        char *end;
        long index = strtol(p + 1, &end, 10);
        if (end == p + 1 || *end != ']' || end[1] != '.') continue;
        const setting_spec *item_spec = settings_find(end + 2, lists[i].scope);
        if (!item_spec) continue;
        apf_params *params = ctx->params;
        bool robots = lists[i].scope == SCOPE_ROBOT;
        long count = robots ? params->n_robots : params->n_obstacles;
        if (index < 0 || index >= count) {
            diagnostics_add(ctx->diag, "--set %s: no item [%ld] in %s (it has %ld, numbered from 0)", key,
                            index, lists[i].list, count);
            return -1;
        }
        *spec = item_spec;
        *base = robots ? (void *)&params->robots[index] : (void *)&params->obstacles[index];
        return 1;
    }
    return 0;
}

static void apply_override(parse_context *ctx, const char *override)
{
    const char *equals = strchr(override, '=');
    if (!equals || equals == override) {
        diagnostics_add(ctx->diag, "--set %s: expected KEY=VALUE", override);
        return;
    }
    char key[KEY_MAX];
    snprintf(key, sizeof key, "%.*s", (int)(equals - override), override);
    const char *text = equals + 1;
    const setting_spec *spec = settings_find(key, SCOPE_RUN);
    void *base = ctx->params;
    if (!spec) {
        int found = find_list_item(ctx, key, &spec, &base);
        if (found < 0) return; /* reported */
    }
    if (!spec || spec->type == SETTING_GROUP_LIST) {
        diagnostics_add(ctx->diag, "--set %s: unknown setting (scalar settings only; see --help)", key);
        return;
    }

    config_t scratch;
    config_init(&scratch);
    config_setting_t *value = parse_value_text(&scratch, text);
    if (!value) {
        /* a bare word is taken as a string: --set simulation.integrator=arkode */
        size_t length = 2 * strlen(text) + 3;
        char *quoted = malloc(length);
        if (quoted) {
            size_t used = 0;
            quoted[used++] = '"';
            for (const char *p = text; *p; ++p) {
                if (*p == '"' || *p == '\\') quoted[used++] = '\\';
                quoted[used++] = *p;
            }
            quoted[used++] = '"';
            quoted[used] = '\0';
            value = parse_value_text(&scratch, quoted);
            free(quoted);
        }
    }
    const char *source = ctx->source;
    ctx->source = "--set";
    ctx->no_lines = true;
    if (!value)
        report(ctx, 0, key, "cannot read the value \"%s\"", text);
    else if (assign_value(ctx, spec, value, base, key) && spec->scope == SCOPE_RUN) {
        ctx->seen[spec_index(spec)] = true;
        ctx->seen_line[spec_index(spec)] = 0;
        /* steps and dt are two ways of saying one thing: the later one wins */
        const setting_spec *twin =
            strcmp(key, "simulation.steps") == 0 ? settings_find("simulation.dt", SCOPE_RUN)
            : strcmp(key, "simulation.dt") == 0  ? settings_find("simulation.steps", SCOPE_RUN)
                                                 : NULL;
        if (twin) ctx->seen[spec_index(twin)] = false;
        const char *dot = strrchr(key, '.');
        if (dot && dot != strchr(key, '.')) {
            char group[KEY_MAX];
            snprintf(group, sizeof group, "%.*s", (int)(dot - key), key);
            mark_group_present(ctx, group);
        }
    }
    ctx->source = source;
    ctx->no_lines = false;
    config_destroy(&scratch);
}

/* ------------------------------------------------------------------------------------ */
/* Checks across keys                                                                    */
/* ------------------------------------------------------------------------------------ */

static int seen_line(const parse_context *ctx, const char *key)
{
    return ctx->seen_line[spec_index(settings_find(key, SCOPE_RUN))];
}

static bool was_seen(const parse_context *ctx, const char *key)
{
    return ctx->seen[spec_index(settings_find(key, SCOPE_RUN))];
}

static void check_time(parse_context *ctx)
{
    apf_params *p = ctx->params;
    bool has_steps = was_seen(ctx, "simulation.steps"), has_dt = was_seen(ctx, "simulation.dt");
    bool has_end = was_seen(ctx, "simulation.t_end");
    if (has_end && !(p->t_end > p->t_start))
        report(ctx, seen_line(ctx, "simulation.t_end"), "simulation.t_end",
               "expected a number > t_start = %g, got %.17g", p->t_start, p->t_end);
    if (has_steps && has_dt)
        report(ctx, seen_line(ctx, "simulation.dt"), "simulation.dt",
               "give simulation.steps or simulation.dt, not both");
    else if (!has_steps && !has_dt)
        report(ctx, 0, "simulation.steps", "missing required key (give simulation.steps or simulation.dt)");
    else if (has_dt && p->dt > 0 && has_end && p->t_end > p->t_start) {
        double span = p->t_end - p->t_start;
        double steps = nearbyint(span / p->dt);
        if (steps < 1 || fabs(steps * p->dt - span) > 1e-9 * span || steps > 1e15)
            report(ctx, seen_line(ctx, "simulation.dt"), "simulation.dt",
                   "expected a step that divides t_end - t_start = %.17g, got %.17g (%.6f steps)", span,
                   p->dt, span / p->dt);
        else
            p->steps = (long)steps;
    }
}

static int robot_index(const apf_params *p, const char *name)
{
    for (int i = 0; i < p->n_robots; ++i)
        if (strcmp(p->robots[i].name, name) == 0) return i;
    return -1;
}

static void check_robots(parse_context *ctx)
{
    apf_params *p = ctx->params;
    if (was_seen(ctx, "robots") && p->n_robots == 0)
        report(ctx, seen_line(ctx, "robots"), "robots", "expected at least one robot, got an empty list");
    for (int i = 0; i < p->n_robots; ++i) {
        const apf_robot *robot = &p->robots[i];
        char key[KEY_MAX];
        snprintf(key, sizeof key, "robots[%d].name", i);
        if (!robot->name[0]) continue; /* missing: reported already */
        if (!name_is_safe(robot->name))
            report(ctx, robot->line, key, "expected letters, digits, '_', '-' or '.' only, got \"%s\"",
                   robot->name);
        for (int j = 0; j < i; ++j)
            if (strcmp(p->robots[j].name, robot->name) == 0)
                report(ctx, robot->line, key, "duplicate robot name \"%s\" (also robots[%d])", robot->name,
                       j);
    }
}

static void check_edges(parse_context *ctx)
{
    apf_params *p = ctx->params;
    if (p->edges_complete) {
        long n = p->n_robots;
        p->n_edges = (int)(n * (n - 1) / 2);
        p->edges = calloc(p->n_edges > 0 ? (size_t)p->n_edges : 1, sizeof *p->edges);
        if (!p->edges) {
            report(ctx, ctx->edges_line, "formation.edges", "out of memory");
            return;
        }
        int e = 0;
        for (int i = 0; i < p->n_robots; ++i)
            for (int j = i + 1; j < p->n_robots; ++j) {
                p->edges[e][0] = i;
                p->edges[e][1] = j;
                ++e;
            }
        return;
    }
    p->edges = calloc(ctx->n_edges > 0 ? (size_t)ctx->n_edges : 1, sizeof *p->edges);
    if (!p->edges) {
        report(ctx, ctx->edges_line, "formation.edges", "out of memory");
        return;
    }
    p->n_edges = 0;
    for (int e = 0; e < ctx->n_edges; ++e) {
        const edge_names *names = &ctx->edges[e];
        int a = robot_index(p, names->a), b = robot_index(p, names->b);
        if (a < 0 || b < 0) {
            report(ctx, names->line, "formation.edges", "edge %d: unknown robot name \"%s\"", e + 1,
                   a < 0 ? names->a : names->b);
            continue;
        }
        if (a == b) {
            report(ctx, names->line, "formation.edges", "edge %d: an edge from robot \"%s\" to itself", e + 1,
                   names->a);
            continue;
        }
        bool duplicate = false;
        for (int f = 0; f < p->n_edges; ++f)
            if ((p->edges[f][0] == a && p->edges[f][1] == b) || (p->edges[f][0] == b && p->edges[f][1] == a))
                duplicate = true;
        if (duplicate) {
            report(ctx, names->line, "formation.edges", "edge %d: duplicate edge \"%s\"-\"%s\"", e + 1,
                   names->a, names->b);
            continue;
        }
        p->edges[p->n_edges][0] = a;
        p->edges[p->n_edges][1] = b;
        ++p->n_edges;
    }
}

static void describe_region(const apf_params *p, int region, char *buffer, size_t size)
{
    if (region == 0)
        snprintf(buffer, size, "outside the workspace (center (%g, %g), radius %g)", p->workspace.center[0],
                 p->workspace.center[1], p->workspace.radius);
    else
        snprintf(buffer, size, "inside obstacle %d (center (%g, %g), radius %g)", region,
                 p->obstacles[region - 1].center[0], p->obstacles[region - 1].center[1],
                 p->obstacles[region - 1].radius);
}

static void check_free_space(parse_context *ctx)
{
    apf_params *p = ctx->params;
    char where[256];
    for (int i = 0; i < p->n_robots; ++i) {
        int region = potential_locate_params(p, p->robots[i].position);
        if (region < 0) continue;
        describe_region(p, region, where, sizeof where);
        char key[KEY_MAX];
        snprintf(key, sizeof key, "robots[%d].position", i);
        report(ctx, p->robots[i].line, key,
               "robot \"%s\" starts at (%g, %g), %s: expected a position in free space", p->robots[i].name,
               p->robots[i].position[0], p->robots[i].position[1], where);
    }
    if (p->potential_type == POTENTIAL_NAVIGATION) {
        int region = potential_locate_params(p, p->target);
        if (region >= 0) {
            describe_region(p, region, where, sizeof where);
            report(ctx, seen_line(ctx, "potential.target"), "potential.target",
                   "the target (%g, %g) is %s: expected a point in free space", p->target[0], p->target[1],
                   where);
        }
    }
}

static void check_combinations(parse_context *ctx)
{
    apf_params *p = ctx->params;
    if (p->gradient == GRADIENT_PROBE && p->law != LAW_NORMALIZED)
        report(ctx, seen_line(ctx, "potential.gradient"), "potential.gradient",
               "\"probe\" gives a direction, not a gradient: it needs control.law = \"normalized\"");
    if (p->integrator == INTEGRATOR_ARKODE && p->coupling == COUPLING_STEP)
        report(ctx, seen_line(ctx, "simulation.coupling"), "simulation.coupling",
               "\"step\" is the hand-written RK4's sampled-data scheme: ARKode is stage-coupled; use "
               "integrator = \"rk4\" or coupling = \"stage\"");
}

/* ------------------------------------------------------------------------------------ */
/* Loading                                                                               */
/* ------------------------------------------------------------------------------------ */

/* The body of config_load and config_load_text: reads text when it is not NULL (path then
 * only names it), else the file at path. */
static int load(const char *path, const char *text, const char *const *overrides, int n_overrides,
                apf_params *params, diagnostics *diag)
{
    memset(params, 0, sizeof *params);
    snprintf(params->config_path, sizeof params->config_path, "%s", path);
    parse_context ctx = {.source = path, .diag = diag, .params = params};
    int errors_before = diag->count;
    if (settings_count > sizeof ctx.seen / sizeof ctx.seen[0]) {
        diagnostics_add(diag, "internal: settings table larger than the parser's bookkeeping");
        return -1;
    }

    apply_defaults(&ctx, SCOPE_RUN, params);
    params->edges_complete = true;

    config_t file;
    config_init(&file);
    /* text from memory includes nothing: libconfig opens include_dir/NAME, and /dev/null/NAME is
     * never a file (libconfig 1.5 cannot switch @include off) */
    if (text) config_set_include_dir(&file, "/dev/null");
    if ((text ? config_read_string(&file, text) : config_read_file(&file, path)) != CONFIG_TRUE) {
        if (config_error_type(&file) == CONFIG_ERR_FILE_IO)
            diagnostics_add(diag, "%s: cannot read the configuration file", path);
        else
            diagnostics_add(diag, "%s:%d: %s", config_error_file(&file) ? config_error_file(&file) : path,
                            config_error_line(&file), config_error_text(&file));
        config_destroy(&file);
        return -1;
    }
    parse_group(&ctx, config_root_setting(&file), NULL, NULL, SCOPE_RUN, params, NULL);
    for (int i = 0; i < n_overrides; ++i)
        apply_override(&ctx, overrides[i]);

    check_required(&ctx);
    check_time(&ctx);
    check_robots(&ctx);
    check_edges(&ctx);
    check_free_space(&ctx);
    check_combinations(&ctx);

    free(ctx.edges);
    config_destroy(&file);
    return diag->count > errors_before ? -1 : 0;
}

int config_load(const char *path, const char *const *overrides, int n_overrides, apf_params *params,
                diagnostics *diag)
{
    return load(path, NULL, overrides, n_overrides, params, diag);
}

int config_load_text(const char *text, const char *source_name, const char *const *overrides, int n_overrides,
                     apf_params *params, diagnostics *diag)
{
    return load(source_name, text, overrides, n_overrides, params, diag);
}

/* ------------------------------------------------------------------------------------ */
/* Writing the resolved configuration                                                    */
/* ------------------------------------------------------------------------------------ */

/* The shortest decimal that reads back to x, always with a '.' or an exponent so that
 * libconfig reads it as a float. */
static void format_double(double x, char *buffer, size_t size)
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

static void write_value(FILE *stream, const setting_spec *spec, const void *base, const apf_params *params);

static void write_group_list(FILE *stream, const void *items, int n, setting_scope scope, size_t item_size,
                             const apf_params *params, const char *indent)
{
    fputs("(", stream);
    for (int i = 0; i < n; ++i) {
        const void *item = (const char *)items + (size_t)i * item_size;
        fprintf(stream, "%s\n%s  { ", i ? "," : "", indent);
        for (size_t k = 0; k < settings_count; ++k) {
            const setting_spec *spec = &settings_table[k];
            if (spec->scope != scope) continue;
            fprintf(stream, "%s = ", spec->key);
            write_value(stream, spec, item, params);
            fputs("; ", stream);
        }
        fputs("}", stream);
    }
    if (n)
        fprintf(stream, "\n%.*s)", (int)strlen(indent) - 2, indent);
    else
        fputs(")", stream);
}

static void write_value(FILE *stream, const setting_spec *spec, const void *base, const apf_params *params)
{
    const char *field = (const char *)base + spec->offset;
    char number[64], other[64], name[64];
    switch (spec->type) {
    case SETTING_FLOAT:
        format_double(*(const double *)field, number, sizeof number);
        fputs(number, stream);
        break;
    case SETTING_INT:
        fprintf(stream, "%ld", *(const long *)field);
        break;
    case SETTING_BOOL:
        fputs(*(const bool *)field ? "true" : "false", stream);
        break;
    case SETTING_STRING: {
        fputc('"', stream);
        for (const char *p = field; *p; ++p) {
            if (*p == '"' || *p == '\\') fputc('\\', stream);
            fputc(*p, stream);
        }
        fputc('"', stream);
        break;
    }
    case SETTING_CHOICE:
        fprintf(stream, "\"%s\"",
                settings_choice_name(spec->choices, *(const int *)field, name, sizeof name));
        break;
    case SETTING_VEC2:
        format_double(((const double *)field)[0], number, sizeof number);
        format_double(((const double *)field)[1], other, sizeof other);
        fprintf(stream, "[%s, %s]", number, other);
        break;
    case SETTING_LENGTH:
        if (params->rest_initial) {
            fputs("\"initial\"", stream);
        } else {
            format_double(params->rest_length, number, sizeof number);
            fputs(number, stream);
        }
        break;
    case SETTING_EDGES:
        if (params->edges_complete) {
            fputs("\"complete\"", stream);
            break;
        }
        fputs("(", stream);
        for (int e = 0; e < params->n_edges; ++e)
            fprintf(stream, "%s[\"%s\", \"%s\"]", e ? ", " : " ", params->robots[params->edges[e][0]].name,
                    params->robots[params->edges[e][1]].name);
        fputs(params->n_edges ? " )" : ")", stream);
        break;
    case SETTING_GROUP_LIST:
        if (strcmp(spec->key, "robots") == 0)
            write_group_list(stream, params->robots, params->n_robots, SCOPE_ROBOT, sizeof(apf_robot), params,
                             "  ");
        else
            write_group_list(stream, params->obstacles, params->n_obstacles, SCOPE_OBSTACLE, sizeof(apf_disc),
                             params, "    ");
        break;
    }
}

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

void config_write_resolved(FILE *stream, const apf_params *params)
{
    fprintf(stream, "# Resolved configuration of an apfsim run (read from %s).\n", params->config_path);
    const char *open = ""; /* the key whose groups are open */
    int open_depth = 0;
    for (size_t i = 0; i < settings_count; ++i) {
        const setting_spec *spec = &settings_table[i];
        if (spec->scope != SCOPE_RUN) continue;
        if (strcmp(spec->key, "simulation.dt") == 0) continue; /* steps says it */
        if (strncmp(spec->key, "potential.workspace.", 20) == 0 && !params->has_workspace) continue;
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
        fprintf(stream, "%*s%s = ", 2 * depth, "", p);
        write_value(stream, spec, params, params);
        fputs(";\n", stream);
        open = spec->key;
        open_depth = depth;
    }
    for (int d = open_depth; d > 0; --d)
        fprintf(stream, "%*s};\n", 2 * (d - 1), "");
}

void config_print_schema(FILE *stream)
{
    const char *scope_title[] = {"", "  each robot in robots = ( { ... } ):\n",
                                 "  each obstacle in potential.obstacles = ( { ... } ):\n"};
    int scope = -1;
    char expected[256];
    for (size_t i = 0; i < settings_count; ++i) {
        const setting_spec *spec = &settings_table[i];
        if ((int)spec->scope != scope) {
            scope = (int)spec->scope;
            fputs(scope_title[scope], stream);
        }
        settings_describe(spec, expected, sizeof expected);
        bool nested = spec->scope == SCOPE_RUN && strchr(spec->key, '.') != strrchr(spec->key, '.');
        const char *need = spec->need == SETTING_REQUIRED ? (nested ? "required in its group" : "required")
                           : spec->default_value          ? spec->default_value
                                                          : "see meaning";
        bool self_described = spec->type == SETTING_EDGES || spec->type == SETTING_GROUP_LIST;
        fprintf(stream, "  %-28s %-12s %s%s%s%s\n", spec->key, need, spec->meaning,
                self_described ? "" : " (", self_described ? "" : expected, self_described ? "" : ")");
    }
}

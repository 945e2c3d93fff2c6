/* Reading the configuration: a libconfig file (or text in memory) plus --set overrides
 * -> apf_params, through the settings table. One set of operations per setting type
 * (read_ops below) converts a value, checks its bounds and stores it, whether it comes
 * from the file, a default or --set. Checks across keys follow in config_check.c. */
#include "config/config.h"

#include "config/config_internal.h"

#include <ctype.h>
#include <libconfig.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

enum { MAX_PRESENT_GROUPS = 32 };

/* What one parse has seen so far. */
typedef struct parse_context {
    const char *source; /* the file name, or "--set" */
    bool no_lines;      /* --set values: their scratch line numbers mean nothing */
    diagnostics *diag;
    apf_params *params;
    config_given given; /* per spec of the table, settings_count each */
    char present_groups[MAX_PRESENT_GROUPS][CONFIG_KEY_MAX];
    int n_present_groups;
    /* the run's simulation.dimension as given (read ahead of the other keys: a vector's
     * components are checked against it as it is read); 0 while the defaults are applied,
     * whose vectors take either */
    int dimension;
    /* the robot list being read (its z components go to robots_z, allocated at the first) */
    char *robot_items;
    int robot_count;
    apf_robot_z *robots_z;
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
    diagnostics_add_at(ctx->diag, ctx->source, ctx->no_lines ? 0 : line, key, "%s", message);
}

static int line_of(const config_setting_t *setting)
{
    return setting ? (int)config_setting_source_line(setting) : 0;
}

void config_describe_value(const config_setting_t *setting, char *buffer, size_t size)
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
    if (spec->type == SETTING_VEC2 && ctx->dimension == 3) /* the 3-D run's vectors */
        snprintf(expected, sizeof expected, "three numbers [x, y, z] (simulation.dimension = 3)");
    config_describe_value(setting, got, sizeof got);
    report(ctx, line_of(setting), key, "expected %s, got %s", expected, got);
}

/* ------------------------------------------------------------------------------------ */
/* The per-type operations                                                               */
/* ------------------------------------------------------------------------------------ */

/* A value read from the config, before it is stored. */
typedef struct setting_value {
    double number[3]; /* FLOAT, VEC2 (x, y, z), LENGTH */
    int components;   /* VEC2: 2 or 3 given */
    long long whole;  /* INT */
    bool flag;        /* BOOL; LENGTH: the word was given */
    const char *text; /* STRING */
    int index;        /* CHOICE */
} setting_value;

typedef struct read_ops {
    /* the setting in the type's shape -> value; false: not of this shape */
    bool (*convert)(const setting_spec *spec, const config_setting_t *setting, setting_value *value);
    /* whether the value is within the spec's bounds */
    bool (*check)(const setting_spec *spec, const setting_value *value);
    /* value -> the field of base */
    void (*store)(const setting_spec *spec, const setting_value *value, void *base);
} read_ops;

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
    if (spec->max > 0 && value > spec->max) return false;
    return spec->min_exclusive ? value > spec->min : value >= spec->min;
}

static bool convert_float(const setting_spec *spec, const config_setting_t *setting, setting_value *value)
{
    (void)spec;
    if (!is_number(setting) || !isfinite(number_of(setting))) return false;
    value->number[0] = number_of(setting);
    return true;
}
static bool check_number(const setting_spec *spec, const setting_value *value)
{
    return value->flag || in_bounds(spec, value->number[0]);
}
static void store_float(const setting_spec *spec, const setting_value *value, void *base)
{
    memcpy((char *)base + spec->offset, &value->number[0], sizeof(double));
}

static bool convert_int(const setting_spec *spec, const config_setting_t *setting, setting_value *value)
{
    (void)spec;
    int type = config_setting_type(setting);
    if (type != CONFIG_TYPE_INT && type != CONFIG_TYPE_INT64) return false;
    value->whole = config_setting_get_int64(setting);
    return true;
}
static bool check_int(const setting_spec *spec, const setting_value *value)
{
    return in_bounds(spec, (double)value->whole);
}
static void store_int(const setting_spec *spec, const setting_value *value, void *base)
{
    long whole = (long)value->whole;
    memcpy((char *)base + spec->offset, &whole, sizeof whole);
}

static bool convert_bool(const setting_spec *spec, const config_setting_t *setting, setting_value *value)
{
    (void)spec;
    if (config_setting_type(setting) != CONFIG_TYPE_BOOL) return false;
    value->flag = config_setting_get_bool(setting);
    return true;
}
static void store_bool(const setting_spec *spec, const setting_value *value, void *base)
{
    memcpy((char *)base + spec->offset, &value->flag, sizeof(bool));
}

static bool convert_string(const setting_spec *spec, const config_setting_t *setting, setting_value *value)
{
    (void)spec;
    if (config_setting_type(setting) != CONFIG_TYPE_STRING) return false;
    value->text = config_setting_get_string(setting);
    return *value->text != '\0';
}
static bool check_string(const setting_spec *spec, const setting_value *value)
{
    return strlen(value->text) < spec->size;
}
static void store_string(const setting_spec *spec, const setting_value *value, void *base)
{
    memcpy((char *)base + spec->offset, value->text, strlen(value->text) + 1);
}

static bool convert_choice(const setting_spec *spec, const config_setting_t *setting, setting_value *value)
{
    if (config_setting_type(setting) != CONFIG_TYPE_STRING) return false;
    value->index = settings_choice_index(spec->choices, config_setting_get_string(setting));
    return value->index >= 0;
}
static void store_choice(const setting_spec *spec, const setting_value *value, void *base)
{
    memcpy((char *)base + spec->offset, &value->index, sizeof(int));
}

static bool convert_vec2(const setting_spec *spec, const config_setting_t *setting, setting_value *value)
{
    (void)spec;
    if (!config_setting_is_aggregate(setting)) return false;
    int n = config_setting_length(setting);
    if (n != 2 && n != 3) return false;
    for (int c = 0; c < n; ++c) {
        const config_setting_t *x = config_setting_get_elem(setting, (unsigned)c);
        if (!is_number(x) || !isfinite(number_of(x))) return false;
        value->number[c] = number_of(x);
    }
    value->components = n;
    return true;
}
/* x, y (and z: a robot's goes to its robots_z slot, store_vector_z) */
static void store_vec2(const setting_spec *spec, const setting_value *value, void *base)
{
    size_t count = spec->scope == SCOPE_ROBOT ? 2 : 3;
    memcpy((char *)base + spec->offset, value->number, count * sizeof(double));
}

static bool convert_length(const setting_spec *spec, const config_setting_t *setting, setting_value *value)
{
    if (config_setting_type(setting) == CONFIG_TYPE_STRING) {
        value->flag = strcmp(config_setting_get_string(setting), spec->word) == 0;
        return value->flag;
    }
    value->flag = false;
    return convert_float(spec, setting, value);
}
static void store_length(const setting_spec *spec, const setting_value *value, void *base)
{
    memcpy((char *)base + spec->flag_offset, &value->flag, sizeof(bool));
    if (!value->flag) store_float(spec, value, base);
}

static const read_ops scalar_ops[SETTING_TYPE_COUNT] = {
    [SETTING_FLOAT] = {convert_float, check_number, store_float},
    [SETTING_INT] = {convert_int, check_int, store_int},
    [SETTING_BOOL] = {convert_bool, NULL, store_bool},
    [SETTING_STRING] = {convert_string, check_string, store_string},
    [SETTING_CHOICE] = {convert_choice, NULL, store_choice},
    [SETTING_VEC2] = {convert_vec2, NULL, store_vec2},
    [SETTING_LENGTH] = {convert_length, check_number, store_length},
};

/* ------------------------------------------------------------------------------------ */
/* Aggregates: lists of groups, generator groups, edges                                  */
/* ------------------------------------------------------------------------------------ */

static bool assign_value(parse_context *ctx, const setting_spec *spec, const config_setting_t *setting,
                         void *base, const char *key);
static void parse_group(parse_context *ctx, const config_setting_t *group, const char *spec_prefix,
                        const char *display_prefix, setting_scope scope, void *base, config_given *given);
static void apply_defaults(parse_context *ctx, setting_scope scope, void *base);

static void *pointer_at(const void *base, size_t offset)
{
    void *pointer;
    memcpy(&pointer, (const char *)base + offset, sizeof pointer);
    return pointer;
}

static void set_pointer_at(void *base, size_t offset, void *pointer)
{
    memcpy((char *)base + offset, &pointer, sizeof pointer);
}

static void *pointer_at_field(void *base, size_t offset) { return (char *)base + offset; }
static apf_index *count_at(void *base, size_t offset) { return (apf_index *)(void *)((char *)base + offset); }

/* The item keys without a default (setting_spec.given_offset): whether each was given. */
static void mark_item_keys_given(setting_scope scope, void *base, const bool *given)
{
    for (size_t k = 0; k < settings_count; ++k) {
        const setting_spec *spec = &settings_table[k];
        if (spec->scope != scope || spec->need != SETTING_NO_DEFAULT) continue;
        bool present = given[k];
        memcpy((char *)base + spec->given_offset, &present, sizeof present);
    }
}

/* One group given for a key that takes a group alternative: defaults, then its keys. */
static void read_generator_group(parse_context *ctx, const setting_spec *spec,
                                 const config_setting_t *setting, const char *key)
{
    apf_params *params = ctx->params;
    char *group = (char *)params + spec->group_offset;
    apply_defaults(ctx, spec->group_scope, group);
    const setting_spec *selector = settings_selector(spec->group_scope);
    if (selector) { /* no kind until one is read: -1 */
        int none = -1;
        memcpy(group + selector->offset, &none, sizeof none);
    }
    apf_group_head head = {.given = true, .line = line_of(setting)};
    memcpy(group, &head, sizeof head);
    for (size_t i = 0; i < settings_count; ++i)
        if (settings_table[i].scope == spec->group_scope) ctx->given.given[i] = false;
    parse_group(ctx, setting, NULL, key, spec->group_scope, group, &ctx->given);
}

static void clear_generator_group(const setting_spec *spec, apf_params *params)
{
    if (spec->group_scope == SCOPE_RUN) return;
    apf_group_head head = {0};
    memcpy((char *)params + spec->group_offset, &head, sizeof head);
}

static bool read_list(parse_context *ctx, const setting_spec *spec, const config_setting_t *setting,
                      const char *key)
{
    apf_params *params = ctx->params;
    int type = config_setting_type(setting);
    int n = config_setting_length(setting);
    if (type == CONFIG_TYPE_GROUP && spec->group_scope != SCOPE_RUN) {
        free(pointer_at(params, spec->offset));
        set_pointer_at(params, spec->offset, NULL);
        *count_at(params, spec->count_offset) = 0;
        if (spec->item_scope == SCOPE_ROBOT) {
            free(params->robots_z);
            params->robots_z = NULL;
        }
        read_generator_group(ctx, spec, setting, key);
        return true;
    }
    if ((type != CONFIG_TYPE_LIST && type != CONFIG_TYPE_ARRAY) || (type == CONFIG_TYPE_ARRAY && n > 0)) {
        report_expected(ctx, setting, key, spec);
        return false;
    }
    char *items = calloc(n > 0 ? (size_t)n : 1, spec->item_size);
    config_given item_given = {.given = calloc(settings_count, sizeof(bool)),
                               .line = calloc(settings_count, sizeof(int)),
                               .group_given = calloc(settings_count, sizeof(bool))};
    if (!items || !item_given.given || !item_given.line || !item_given.group_given) {
        report(ctx, line_of(setting), key, "out of memory");
        free(items);
        free(item_given.given);
        free(item_given.line);
        free(item_given.group_given);
        return false;
    }
    bool robots = spec->item_scope == SCOPE_ROBOT;
    if (robots) {
        ctx->robot_items = items;
        ctx->robot_count = n;
        ctx->robots_z = NULL;
    }
    for (int i = 0; i < n; ++i) {
        const config_setting_t *item = config_setting_get_elem(setting, (unsigned)i);
        char display[CONFIG_KEY_MAX];
        snprintf(display, sizeof display, "%s[%d]", key, i);
        void *base = items + (size_t)i * spec->item_size;
        if (spec->item_has_line) {
            int line = line_of(item);
            memcpy((char *)base + spec->item_line_offset, &line, sizeof line);
        }
        if (config_setting_type(item) != CONFIG_TYPE_GROUP) {
            char got[256];
            config_describe_value(item, got, sizeof got);
            report(ctx, line_of(item), display, "expected a group { ... }, got %s", got);
            continue;
        }
        memset(item_given.given, 0, settings_count * sizeof(bool));
        apply_defaults(ctx, spec->item_scope, base);
        parse_group(ctx, item, NULL, display, spec->item_scope, base, &item_given);
        mark_item_keys_given(spec->item_scope, base, item_given.given);
        /* required keys of a list item */
        for (size_t k = 0; k < settings_count; ++k) {
            const setting_spec *item_spec = &settings_table[k];
            if (item_spec->scope != spec->item_scope || item_spec->need != SETTING_REQUIRED ||
                item_given.given[k])
                continue;
            char member[2 * CONFIG_KEY_MAX], expected[256];
            snprintf(member, sizeof member, "%s.%s", display, item_spec->key);
            settings_describe(item_spec, expected, sizeof expected);
            report(ctx, line_of(item), member, "missing required key (%s: %s)", item_spec->meaning, expected);
        }
    }
    free(item_given.given);
    free(item_given.line);
    free(item_given.group_given);
    free(pointer_at(params, spec->offset));
    set_pointer_at(params, spec->offset, items);
    *count_at(params, spec->count_offset) = n;
    if (robots) {
        free(params->robots_z);
        params->robots_z = ctx->robots_z;
        ctx->robot_items = NULL;
        ctx->robots_z = NULL;
    }
    clear_generator_group(spec, params);
    return true;
}

static bool read_edges(parse_context *ctx, const setting_spec *spec, const config_setting_t *setting,
                       const char *key)
{
    apf_params *params = ctx->params;
    int type = config_setting_type(setting);
    if (type == CONFIG_TYPE_STRING) {
        if (strcmp(config_setting_get_string(setting), spec->word) != 0) {
            report_expected(ctx, setting, key, spec);
            return false;
        }
        params->edges_kind = EDGES_COMPLETE;
        params->edges_complete = true;
        free(params->edge_names);
        params->edge_names = NULL;
        params->n_edge_names = 0;
        clear_generator_group(spec, params);
        return true;
    }
    if (type == CONFIG_TYPE_GROUP) {
        read_generator_group(ctx, spec, setting, key);
        params->edges_kind = EDGES_GENERATED;
        params->edges_complete = false;
        return true;
    }
    if (type != CONFIG_TYPE_LIST && type != CONFIG_TYPE_ARRAY) {
        report_expected(ctx, setting, key, spec);
        return false;
    }
    int n = config_setting_length(setting);
    apf_edge_names *edges = calloc(n > 0 ? (size_t)n : 1, sizeof *edges);
    if (!edges) {
        report(ctx, line_of(setting), key, "out of memory");
        return false;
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
            config_describe_value(pair, got, sizeof got);
            report(ctx, line_of(pair), key, "edge %d: expected a pair of robot names [\"A\", \"B\"], got %s",
                   i + 1, got);
            continue;
        }
        snprintf(edges[count].a, sizeof edges[count].a, "%s", a);
        snprintf(edges[count].b, sizeof edges[count].b, "%s", b);
        edges[count].line = ctx->no_lines ? -1 : line_of(pair); /* -1: given by --set */
        ++count;
    }
    free(params->edge_names);
    params->edge_names = edges;
    params->n_edge_names = count;
    params->edges_kind = EDGES_LIST;
    params->edges_complete = false;
    clear_generator_group(spec, params);
    return true;
}

/* ------------------------------------------------------------------------------------ */
/* A group passed through (control.plugin_settings): the plugin's own keys                */
/* ------------------------------------------------------------------------------------ */

/* One value of the group into item (its name already set): true, or false reported. */
static bool read_passthrough_value(parse_context *ctx, const config_setting_t *setting, const char *key,
                                   apf_plugin_setting *item)
{
    item->line = ctx->no_lines ? 0 : line_of(setting);
    switch (config_setting_type(setting)) {
    case CONFIG_TYPE_INT:
    case CONFIG_TYPE_INT64:
        item->kind = PLUGIN_VALUE_INT;
        item->integer = (long)config_setting_get_int64(setting);
        item->number[0] = (double)item->integer;
        return true;
    case CONFIG_TYPE_FLOAT:
        item->kind = PLUGIN_VALUE_FLOAT;
        item->number[0] = config_setting_get_float(setting);
        return true;
    case CONFIG_TYPE_BOOL:
        item->kind = PLUGIN_VALUE_BOOL;
        item->integer = config_setting_get_bool(setting);
        return true;
    case CONFIG_TYPE_STRING: {
        const char *text = config_setting_get_string(setting);
        if (strlen(text) >= sizeof item->text) {
            report(ctx, line_of(setting), key, "too long (at most %zu characters)", sizeof item->text - 1);
            return false;
        }
        item->kind = PLUGIN_VALUE_STRING;
        snprintf(item->text, sizeof item->text, "%s", text);
        return true;
    }
    case CONFIG_TYPE_ARRAY:
    case CONFIG_TYPE_LIST: {
        int n = config_setting_length(setting);
        bool numbers = n <= APF_PLUGIN_VECTOR_MAX;
        for (int k = 0; k < n && numbers; ++k)
            numbers = is_number(config_setting_get_elem(setting, (unsigned)k));
        if (!numbers) break;
        item->kind = PLUGIN_VALUE_VECTOR;
        item->count = n;
        for (int k = 0; k < n; ++k)
            item->number[k] = number_of(config_setting_get_elem(setting, (unsigned)k));
        return true;
    }
    default:
        break;
    }
    char got[256];
    config_describe_value(setting, got, sizeof got);
    report(ctx, line_of(setting), key,
           "expected a number, true or false, a string or a list of at most %d numbers, got %s",
           APF_PLUGIN_VECTOR_MAX, got);
    return false;
}

/* The item of name in settings, added if new (NULL: full, reported). */
static apf_plugin_setting *passthrough_item(parse_context *ctx, apf_plugin_settings *settings, const char *name,
                                            int line, const char *key)
{
    for (int k = 0; k < settings->count; ++k)
        if (strcmp(settings->item[k].name, name) == 0) return &settings->item[k];
    if (settings->count == APF_PLUGIN_SETTINGS_MAX || strlen(name) >= APF_NAME_MAX) {
        report(ctx, line, key, "at most %d keys of at most %d characters", APF_PLUGIN_SETTINGS_MAX,
               APF_NAME_MAX - 1);
        return NULL;
    }
    apf_plugin_setting *item = &settings->item[settings->count++];
    memset(item, 0, sizeof *item);
    snprintf(item->name, sizeof item->name, "%s", name);
    return item;
}

static bool read_passthrough(parse_context *ctx, const setting_spec *spec, const config_setting_t *setting,
                             void *base, const char *key)
{
    apf_plugin_settings *settings = pointer_at_field(base, spec->offset);
    if (config_setting_type(setting) != CONFIG_TYPE_GROUP) {
        report_expected(ctx, setting, key, spec);
        return false;
    }
    memset(settings, 0, sizeof *settings);
    settings->line = line_of(setting);
    bool ok = true;
    for (int k = 0; k < config_setting_length(setting); ++k) {
        const config_setting_t *member = config_setting_get_elem(setting, (unsigned)k);
        char member_key[CONFIG_KEY_MAX];
        snprintf(member_key, sizeof member_key, "%s.%s", key, config_setting_name(member));
        apf_plugin_setting *item =
            passthrough_item(ctx, settings, config_setting_name(member), line_of(member), member_key);
        if (!item || !read_passthrough_value(ctx, member, member_key, item)) ok = false;
    }
    return ok;
}

/* Converts a setting to the spec's type, checks it and stores it at base + offset.
 * Returns false (having reported why) when the value is not acceptable. */
/* A list robot's z component into its robots_z slot (the list being read, or the list read
 * for an override's robots[i]): the slots are allocated at the first z other than 0. */
static void store_robot_z(parse_context *ctx, const setting_spec *spec, const void *base, double z)
{
    char *items = ctx->robot_items ? ctx->robot_items : (char *)ctx->params->robots;
    int count = ctx->robot_items ? ctx->robot_count : (int)ctx->params->n_robots;
    apf_robot_z **slots = ctx->robot_items ? &ctx->robots_z : &ctx->params->robots_z;
    if (!items || count <= 0) return;
    if (!*slots) {
        if (z == 0) return;
        *slots = calloc((size_t)count, sizeof **slots);
        if (!*slots) {
            diagnostics_add(ctx->diag, "%s: out of memory", ctx->source);
            return;
        }
    }
    size_t index = (size_t)((const char *)base - items) / sizeof(apf_robot);
    if (index < (size_t)count) memcpy((char *)&(*slots)[index] + spec->z_offset, &z, sizeof z);
}

static bool assign_value(parse_context *ctx, const setting_spec *spec, const config_setting_t *setting,
                         void *base, const char *key)
{
    if (spec->type == SETTING_LIST) return read_list(ctx, spec, setting, key);
    if (spec->type == SETTING_EDGES) return read_edges(ctx, spec, setting, key);
    if (spec->type == SETTING_PASSTHROUGH) return read_passthrough(ctx, spec, setting, base, key);
    const read_ops *ops = &scalar_ops[spec->type];
    setting_value value = {0};
    if (!ops->convert(spec, setting, &value)) {
        report_expected(ctx, setting, key, spec);
        /* a rejected point is stored as NaN, so the free-space checks skip what is reported */
        if (spec->type == SETTING_VEC2) {
            value.number[0] = value.number[1] = value.number[2] = NAN;
            ops->store(spec, &value, base);
        }
        return false;
    }
    if (ops->check && !ops->check(spec, &value)) {
        if (spec->type == SETTING_STRING)
            report(ctx, line_of(setting), key, "too long (at most %zu characters)", spec->size - 1);
        else
            report_expected(ctx, setting, key, spec);
        return false;
    }
    if (spec->type == SETTING_VEC2 && ctx->dimension != 3 && value.components == 3) { /* the plane's message */
        report_expected(ctx, setting, key, spec);
        value.number[0] = value.number[1] = value.number[2] = NAN;
        ops->store(spec, &value, base);
        return false;
    }
    if (spec->type == SETTING_VEC2 && ctx->dimension != 0 && value.components != ctx->dimension) {
        report(ctx, line_of(setting), key, "expected %s (simulation.dimension = %d), got %d components",
               ctx->dimension == 3 ? "[x, y, z]" : "[x, y]", ctx->dimension, value.components);
        value.number[0] = value.number[1] = value.number[2] = NAN;
        ops->store(spec, &value, base);
        return false;
    }
    ops->store(spec, &value, base);
    if (spec->type == SETTING_VEC2 && spec->scope == SCOPE_ROBOT) store_robot_z(ctx, spec, base, value.number[2]);
    return true;
}

/* libconfig (1.5) reads an integer literal beyond 32 bits without its L suffix wrapped
 * round (5000000000 as 705032704): a cluster-sized count would change silently. The
 * length of the digits at c if they are such a literal (no '.', exponent or L after
 * them, above 2^31 - 1), else 0. */
static size_t wide_literal(const char *c)
{
    size_t n = strspn(c, "0123456789");
    if (n == 0 || c[n] == '.' || c[n] == 'e' || c[n] == 'E' || c[n] == 'L' || c[n] == 'x' || c[n] == 'X') return 0;
    size_t skip = strspn(c, "0");
    return n - skip > 10 || (n - skip == 10 && strncmp(c + skip, "2147483647", 10) > 0) ? n : 0;
}

/* The whole of the file at path, NUL-terminated, to free; NULL if unreadable. */
static char *read_whole(const char *path)
{
    FILE *file = fopen(path, "rb");
    if (!file) return NULL;
    char *text = NULL;
    size_t used = 0, size = 0, got;
    do {
        if (used + 4096 + 1 > size) {
            char *grown = realloc(text, size = 2 * size + 4096 + 1);
            if (!grown) {
                free(text);
                fclose(file);
                return NULL;
            }
            text = grown;
        }
        got = fread(text + used, 1, size - used - 1, file);
        used += got;
    } while (got > 0);
    text[used] = '\0';
    fclose(file);
    return text;
}

/* How deep libconfig 1.5 nests @include files (its MAX_INCLUDE_DEPTH; deeper, it reports
 * "include file nesting too deep" itself). */
enum { INCLUDE_DEPTH_MAX = 10 };

/* libconfig's @include directive at c, which only blanks precede on its line (1.5's scanner:
 * ^[ \t]*@include[ \t]+"NAME", \\ and \" in NAME undone): the length of the directive up
 * to its closing quote, with NAME (malloc'd) in name; 0 if c starts none. */
static size_t include_directive(const char *c, const char *line_start, char **name)
{
    for (const char *b = line_start; b < c; ++b)
        if (*b != ' ' && *b != '\t') return 0;
    if (strncmp(c, "@include", 8) != 0 || (c[8] != ' ' && c[8] != '\t')) return 0;
    const char *open = c + 8 + strspn(c + 8, " \t");
    if (*open != '"') return 0;
    const char *close = open + 1;
    while (*close && *close != '"')
        close += close[0] == '\\' && (close[1] == '\\' || close[1] == '"') ? 2 : 1;
    if (!*close) return 0;
    char *out = malloc((size_t)(close - open));
    if (!out) return 0;
    size_t n = 0;
    for (const char *t = open + 1; t < close; ++t) {
        if (t[0] == '\\' && (t[1] == '\\' || t[1] == '"')) ++t;
        out[n++] = *t;
    }
    out[n] = '\0';
    *name = out;
    return (size_t)(close - c) + 1;
}

static int refuse_wide_literals(const char *text, const char *source, const char *from, const char *include_dir,
                                int depth, diagnostics *diag);

/* The wide-literal check of the file an @include at source:line names, opened as libconfig
 * opens it (include_dir/NAME when apfsim set an include directory, else NAME itself). An
 * unreadable file is left to libconfig's own report ("cannot open include file"). */
static int refuse_included(const char *name, const char *source, int line, const char *include_dir, int depth,
                           diagnostics *diag)
{
    size_t length = strlen(name) + (include_dir ? strlen(include_dir) + 1 : 0) + 1;
    char *path = malloc(length);
    if (!path) return 0;
    snprintf(path, length, "%s%s%s", include_dir ? include_dir : "", include_dir ? "/" : "", name);
    char *text = depth <= INCLUDE_DEPTH_MAX ? read_whole(path) : NULL;
    int status = 0;
    if (text) {
        char from[FILENAME_MAX + 32];
        snprintf(from, sizeof from, "%s:%d", source, line);
        status = refuse_wide_literals(text, path, from, include_dir, depth + 1, diag);
    }
    free(text);
    free(path);
    return status;
}

/* The first such literal of a configuration's text and of the files it includes, at any
 * depth (strings and comments skipped): 0 or -1 with "FILE:LINE: ..." in diag, FILE the
 * file that holds the literal (from: "FILE:LINE" of the @include that read it, NULL in
 * the configuration itself). */
static int refuse_wide_literals(const char *text, const char *source, const char *from, const char *include_dir,
                                int depth, diagnostics *diag)
{
    int line = 1;
    const char *line_start = text;
    for (const char *c = text; *c; ++c) {
        if (*c == '\n') {
            ++line;
            line_start = c + 1;
        } else if (*c == '"') { /* a string, escapes and all */
            for (++c; *c && *c != '"'; ++c) {
                if (*c == '\\' && c[1]) ++c;
                line += *c == '\n';
            }
            if (!*c) break;
        } else if (*c == '#' || (c[0] == '/' && c[1] == '/')) {
            c += strcspn(c, "\n") - 1;
        } else if (c[0] == '/' && c[1] == '*') {
            const char *end = strstr(c + 2, "*/");
            for (const char *t = c; t < (end ? end : c + strlen(c)); ++t)
                line += *t == '\n';
            if (!end) break;
            c = end + 1;
        } else if (*c == '@') {
            char *name = NULL;
            size_t n = include_directive(c, line_start, &name);
            if (n > 0) {
                int status = refuse_included(name, source, line, include_dir, depth, diag);
                free(name);
                if (status != 0) return status;
                c += n - 1;
            }
        } else if (isdigit((unsigned char)*c) && (c == text || !(isalnum((unsigned char)c[-1]) || c[-1] == '_' ||
                                                               c[-1] == '.'))) {
            size_t n = wide_literal(c);
            if (n > 0) {
                diagnostics_add(diag,
                                "%s:%d: the integer %.*s is beyond 32 bits, which libconfig reads wrapped round "
                                "without its suffix: expected %.*sL%s%s%s",
                                source, line, (int)n, c, (int)n, c, from ? " (in the file @include'd at " : "",
                                from ? from : "", from ? ")" : "");
                return -1;
            }
            c += strspn(c, "0123456789xXabcdefABCDEF") - 1;
        }
    }
    return 0;
}

/* Parses "value = TEXT;" with libconfig, so that defaults and --set values follow the
 * file's own syntax (a bare integer beyond 32 bits, libconfig's L added: --set takes the
 * number as written). Returns the setting, or NULL if TEXT is not a value. */
static config_setting_t *parse_value_text(config_t *scratch, const char *text)
{
    size_t length = strlen(text) + 16;
    char *source = malloc(length);
    if (!source) return NULL;
    bool wide = wide_literal(text + (text[0] == '-')) == strlen(text) - (text[0] == '-');
    snprintf(source, length, "value = %s%s;", text, wide ? "L" : "");
    int ok = config_read_string(scratch, source);
    free(source);
    return ok == CONFIG_TRUE ? config_lookup(scratch, "value") : NULL;
}

static void apply_defaults(parse_context *ctx, setting_scope scope, void *base)
{
    int dimension = ctx->dimension; /* a default vector [0, 0] is every dimension's zero */
    ctx->dimension = 0;
    for (size_t i = 0; i < settings_count; ++i) {
        const setting_spec *spec = &settings_table[i];
        if (spec->scope != scope || !spec->default_value) continue;
        config_t scratch;
        config_init(&scratch);
        config_setting_t *value = parse_value_text(&scratch, spec->default_value);
        if (value) assign_value(ctx, spec, value, base, spec->key);
        config_destroy(&scratch);
    }
    ctx->dimension = dimension;
}

/* ------------------------------------------------------------------------------------ */
/* Groups                                                                                */
/* ------------------------------------------------------------------------------------ */

static bool group_present(const parse_context *ctx, const char *group)
{
    for (int i = 0; i < ctx->n_present_groups; ++i)
        if (strcmp(ctx->present_groups[i], group) == 0) return true;
    return false;
}

static void mark_group_present(parse_context *ctx, const char *group)
{
    if (group_present(ctx, group) || ctx->n_present_groups == MAX_PRESENT_GROUPS) return;
    snprintf(ctx->present_groups[ctx->n_present_groups++], CONFIG_KEY_MAX, "%s", group);
}

/* The keys a group may hold, for the "unknown key" message. */
static void known_keys(const char *prefix, setting_scope scope, char *buffer, size_t size)
{
    size_t used = 0, prefix_length = prefix ? strlen(prefix) : 0;
    buffer[0] = '\0';
    char last[CONFIG_KEY_MAX] = "";
    for (size_t i = 0; i < settings_count && used < size; ++i) {
        const setting_spec *spec = &settings_table[i];
        if (spec->scope != scope) continue;
        const char *rest = spec->key;
        if (prefix) {
            if (strncmp(spec->key, prefix, prefix_length) != 0 || spec->key[prefix_length] != '.') continue;
            rest = spec->key + prefix_length + 1;
        }
        char child[CONFIG_KEY_MAX];
        size_t length = strcspn(rest, ".");
        snprintf(child, sizeof child, "%.*s", (int)length, rest);
        if (strcmp(child, last) == 0) continue;
        snprintf(last, sizeof last, "%s", child);
        used += (size_t)snprintf(buffer + used, size - used, "%s%s", used ? ", " : "", child);
    }
}

static void parse_group(parse_context *ctx, const config_setting_t *group, const char *spec_prefix,
                        const char *display_prefix, setting_scope scope, void *base, config_given *given)
{
    int n = config_setting_length(group);
    for (int i = 0; i < n; ++i) {
        const config_setting_t *member = config_setting_get_elem(group, (unsigned)i);
        const char *name = config_setting_name(member);
        char key[CONFIG_KEY_MAX], display[CONFIG_KEY_MAX];
        snprintf(key, sizeof key, "%s%s%s", spec_prefix ? spec_prefix : "", spec_prefix ? "." : "", name);
        snprintf(display, sizeof display, "%s%s%s", display_prefix ? display_prefix : "",
                 display_prefix ? "." : "", name);

        const setting_spec *spec = settings_find(key, scope);
        if (spec) {
            assign_value(ctx, spec, member, base, display);
            /* given even when rejected: it was reported, it is not missing too */
            given->given[settings_index(spec)] = true;
            given->line[settings_index(spec)] = line_of(member);
        } else if (settings_is_group(key, scope)) {
            if (config_setting_type(member) != CONFIG_TYPE_GROUP) {
                char got[256];
                config_describe_value(member, got, sizeof got);
                report(ctx, line_of(member), display, "expected a group { ... }, got %s", got);
                continue;
            }
            if (scope == SCOPE_RUN) mark_group_present(ctx, key);
            parse_group(ctx, member, key, display, scope, base, given);
        } else {
            char known[512];
            known_keys(spec_prefix, scope, known, sizeof known);
            report(ctx, line_of(member), display, "unknown key (known here: %s)", known);
        }
    }
}

/* ------------------------------------------------------------------------------------ */
/* --set overrides                                                                       */
/* ------------------------------------------------------------------------------------ */

/* A key of one list item, "robots[1].mass" or libconfig's "robots.[1].mass" (likewise
 * potential.obstacles), or of a generator group, "robots.rows": its spec and where it is
 * stored. Returns 1 found, 0 not such a key, -1 a key that cannot be set (reported). */
static int find_nested_key(parse_context *ctx, const char *key, const setting_spec **spec, void **base)
{
    apf_params *params = ctx->params;
    for (size_t i = 0; i < settings_count; ++i) {
        const setting_spec *owner = &settings_table[i];
        if (owner->scope != SCOPE_RUN || (owner->item_scope == SCOPE_RUN && owner->group_scope == SCOPE_RUN))
            continue;
        size_t length = strlen(owner->key);
        if (strncmp(key, owner->key, length) != 0) continue;
        const char *p = key + length;
        if (*p == '.') ++p;
        if (*p == '[' && owner->item_scope != SCOPE_RUN) {
            char *end;
            long index = strtol(p + 1, &end, 10);
            if (end == p + 1 || *end != ']' || end[1] != '.') continue;
            const setting_spec *item_spec = settings_find(end + 2, owner->item_scope);
            if (!item_spec) continue;
            long count = *count_at(params, owner->count_offset);
            if (index < 0 || index >= count) {
                diagnostics_add(ctx->diag, "--set %s: no item [%ld] in %s (it has %ld, numbered from 0)", key,
                                index, owner->key, count);
                return -1;
            }
            *spec = item_spec;
            *base = (char *)pointer_at(params, owner->offset) + (size_t)index * owner->item_size;
            return 1;
        }
        if (p != key + length + 1 || owner->group_scope == SCOPE_RUN) continue;
        const setting_spec *group_spec = settings_find(p, owner->group_scope);
        if (!group_spec) continue;
        apf_group_head head;
        memcpy(&head, (char *)params + owner->group_offset, sizeof head);
        if (!head.given) {
            diagnostics_add(ctx->diag, "--set %s: %s is not a generator group { ... } in %s", key, owner->key,
                            ctx->source);
            return -1;
        }
        *spec = group_spec;
        *base = (char *)params + owner->group_offset;
        return 1;
    }
    return 0;
}

/* --set GROUP.NAME=VALUE of a passed-through group (control.plugin_settings.gain=2): true
 * when key is one (set, or reported). */
static bool override_passthrough(parse_context *ctx, const char *key, const char *text)
{
    for (size_t i = 0; i < settings_count; ++i) {
        const setting_spec *spec = &settings_table[i];
        size_t length = strlen(spec->key);
        if (spec->type != SETTING_PASSTHROUGH || strncmp(key, spec->key, length) != 0 || key[length] != '.' ||
            !key[length + 1] || strchr(key + length + 1, '.'))
            continue;
        apf_plugin_settings *settings = pointer_at_field(ctx->params, spec->offset);
        config_t scratch;
        config_init(&scratch);
        config_setting_t *value = parse_value_text(&scratch, text);
        const char *source = ctx->source;
        ctx->source = "--set";
        ctx->no_lines = true;
        if (!value) {
            report(ctx, 0, key, "cannot read the value \"%s\" (strings in quotes)", text);
        } else {
            apf_plugin_setting *item = passthrough_item(ctx, settings, key + length + 1, 0, key);
            if (item) read_passthrough_value(ctx, value, key, item);
        }
        ctx->source = source;
        ctx->no_lines = false;
        config_destroy(&scratch);
        return true;
    }
    return false;
}

static void apply_override(parse_context *ctx, const char *override)
{
    const char *equals = strchr(override, '=');
    if (!equals || equals == override) {
        diagnostics_add(ctx->diag, "--set %s: expected KEY=VALUE", override);
        return;
    }
    char key[CONFIG_KEY_MAX];
    snprintf(key, sizeof key, "%.*s", (int)(equals - override), override);
    const char *text = equals + 1;
    const setting_spec *spec = settings_find(key, SCOPE_RUN);
    void *base = ctx->params;
    if (!spec) {
        int found = find_nested_key(ctx, key, &spec, &base);
        if (found < 0) return; /* reported */
    }
    if (!spec && override_passthrough(ctx, key, equals + 1)) return;
    if (!spec || spec->type == SETTING_LIST) {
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
    if (!value) {
        report(ctx, 0, key, "cannot read the value \"%s\"", text);
    } else if (!assign_value(ctx, spec, value, base, key)) {
        /* reported */
    } else if (spec->scope == SCOPE_ROBOT || spec->scope == SCOPE_OBSTACLE) {
        if (spec->need == SETTING_NO_DEFAULT) { /* an item key without a default: now given */
            bool present = true;
            memcpy((char *)base + spec->given_offset, &present, sizeof present);
        }
    } else {
        ctx->given.given[settings_index(spec)] = true;
        ctx->given.line[settings_index(spec)] = 0;
        if (spec->exclusive_with) {
            const setting_spec *twin = settings_find(spec->exclusive_with, SCOPE_RUN);
            if (twin) ctx->given.given[settings_index(twin)] = false;
        }
        const char *dot = strrchr(key, '.');
        if (spec->scope == SCOPE_RUN && dot && dot != strchr(key, '.')) {
            char group[CONFIG_KEY_MAX];
            snprintf(group, sizeof group, "%.*s", (int)(dot - key), key);
            mark_group_present(ctx, group);
        }
    }
    ctx->source = source;
    ctx->no_lines = false;
    config_destroy(&scratch);
}

int config_key_kind(const apf_params *params, const char *key, char *reason, size_t size)
{
    diagnostics diag;
    diagnostics_init(&diag);
    parse_context ctx = {.source = params->config_path, .diag = &diag, .params = (apf_params *)params};
    const setting_spec *spec = settings_find(key, SCOPE_RUN);
    void *base = NULL;
    int found = spec ? 1 : find_nested_key(&ctx, key, &spec, &base);
    int kind = CONFIG_KEY_OTHER;
    if (found <= 0) {
        snprintf(reason, size, "%s", found < 0 && diag.count > 0 ? diag.messages[0] : "unknown setting (see --help)");
        kind = CONFIG_KEY_UNKNOWN;
    } else if (spec->type == SETTING_FLOAT || spec->type == SETTING_LENGTH) {
        kind = CONFIG_KEY_NUMBER;
    } else if (spec->type == SETTING_INT) {
        kind = CONFIG_KEY_WHOLE;
    } else if (spec->type == SETTING_VEC2) {
        kind = CONFIG_KEY_PAIR;
    }
    diagnostics_destroy(&diag);
    return kind;
}

/* ------------------------------------------------------------------------------------ */
/* Loading                                                                               */
/* ------------------------------------------------------------------------------------ */

/* simulation.dimension as the file and the overrides (the last wins) give it, read before
 * any vector so that each is checked as it is read: 2 or 3, or 2 for anything else (the
 * key's own reading reports a bad value). */
static int given_dimension(const config_t *file, const char *const *overrides, int n_overrides)
{
    long long value = 2;
    const config_setting_t *setting = config_lookup(file, "simulation.dimension");
    if (setting && (config_setting_type(setting) == CONFIG_TYPE_INT || config_setting_type(setting) == CONFIG_TYPE_INT64))
        value = config_setting_get_int64(setting);
    const char *key = "simulation.dimension=";
    for (int i = 0; i < n_overrides; ++i)
        if (strncmp(overrides[i], key, strlen(key)) == 0) {
            char *end;
            long long given = strtoll(overrides[i] + strlen(key), &end, 10);
            if (end != overrides[i] + strlen(key) && *end == '\0') value = given;
        }
    return value == 3 ? 3 : 2;
}

/* Reads what libconfig parsed (file or text), applies overrides, checks. */
static int load_parsed(config_t *file, const char *source, const char *const *overrides, int n_overrides,
                       apf_params *params, diagnostics *diag)
{
    parse_context ctx = {.source = source, .diag = diag, .params = params};
    int errors_before = diag->count;
    ctx.given.given = calloc(settings_count, sizeof(bool));
    ctx.given.line = calloc(settings_count, sizeof(int));
    ctx.given.group_given = calloc(settings_count, sizeof(bool));
    ctx.dimension = given_dimension(file, overrides, n_overrides);
    if (!ctx.given.given || !ctx.given.line || !ctx.given.group_given) {
        diagnostics_add(diag, "%s: out of memory", source);
    } else {
        parse_group(&ctx, config_root_setting(file), NULL, NULL, SCOPE_RUN, params, &ctx.given);
        for (int i = 0; i < n_overrides; ++i)
            apply_override(&ctx, overrides[i]);
        /* the group of each key (its path without the last component) */
        for (size_t i = 0; i < settings_count; ++i) {
            const setting_spec *spec = &settings_table[i];
            const char *dot = strrchr(spec->key, '.');
            if (spec->scope != SCOPE_RUN || !dot) continue;
            char group[CONFIG_KEY_MAX];
            snprintf(group, sizeof group, "%.*s", (int)(dot - spec->key), spec->key);
            ctx.given.group_given[i] = group_present(&ctx, group) || strchr(spec->key, '.') == dot;
        }
        ctx.given.read_errors = diag->count - errors_before;
        config_check(params, &ctx.given, source, diag);
    }
    free(ctx.given.given);
    free(ctx.given.line);
    free(ctx.given.group_given);
    return diag->count > errors_before ? -1 : 0;
}

static void start_params(apf_params *params, const char *path, parse_context *ctx)
{
    memset(params, 0, sizeof *params);
    snprintf(params->config_path, sizeof params->config_path, "%s", path);
    apply_defaults(ctx, SCOPE_RUN, params);
}

static void report_syntax(config_t *file, const char *source, diagnostics *diag)
{
    if (config_error_type(file) == CONFIG_ERR_FILE_IO)
        diagnostics_add(diag, "%s: cannot read the configuration file", source);
    else
        diagnostics_add(diag, "%s:%d: %s", config_error_file(file) ? config_error_file(file) : source,
                        config_error_line(file), config_error_text(file));
}

/* libconfig's parse of the file at path (NULL: of text) into file, after the wide-literal
 * check of its text and of every file it includes, opened by file's include rule (when
 * read; NULL: libconfig reports the unreadable file): true, or false with the message in
 * diag. */
static bool parse_checked(config_t *file, const char *text, const char *path, const char *source,
                          diagnostics *diag)
{
    if (text && refuse_wide_literals(text, source, NULL, config_get_include_dir(file), 0, diag) != 0) return false;
    if ((path ? config_read_file(file, path) : config_read_string(file, text)) == CONFIG_TRUE) return true;
    report_syntax(file, source, diag);
    return false;
}

int config_load(const char *path, const char *const *overrides, int n_overrides, apf_params *params,
                diagnostics *diag)
{
    parse_context defaults = {.source = path, .diag = diag, .params = params};
    start_params(params, path, &defaults);
    config_t file;
    config_init(&file);
    int status = -1;
    char *text = read_whole(path); /* for its literals; NULL: libconfig says why */
    if (parse_checked(&file, text, path, path, diag))
        status = load_parsed(&file, path, overrides, n_overrides, params, diag);
    free(text);
    config_destroy(&file);
    return status;
}

int config_load_text(const char *text, const char *source_name, const char *const *overrides, int n_overrides,
                     apf_params *params, diagnostics *diag)
{
    parse_context defaults = {.source = source_name, .diag = diag, .params = params};
    start_params(params, source_name, &defaults);
    config_t file;
    config_init(&file);
    /* text from memory reads no file: libconfig opens include_dir/NAME for @include, and
     * /dev/null/NAME never opens; a robots file layout is refused below */
    config_set_include_dir(&file, "/dev/null");
    int status = -1;
    bool reads_file = false;
    const char *layout = NULL;
    for (int i = 0; i < n_overrides; ++i)
        if (strncmp(overrides[i], "robots.layout", 13) == 0) reads_file = true;
    if (!parse_checked(&file, text, NULL, source_name, diag)) {
        /* reported */
    } else if ((config_lookup_string(&file, "robots.layout", &layout) == CONFIG_TRUE &&
                strcmp(layout, "file") == 0) ||
               reads_file) {
        diagnostics_add(diag, "%s: robots.layout: a configuration given as text reads no file: expected a layout "
                              "other than \"file\" (and no --set of robots.layout)",
                        source_name);
    } else {
        status = load_parsed(&file, source_name, overrides, n_overrides, params, diag);
    }
    config_destroy(&file);
    return status;
}

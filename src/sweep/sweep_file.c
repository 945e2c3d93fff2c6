/* Reading and checking a sweep file (see sweep_file.h): a libconfig file holding one group
 * sweep = { axes; combine; samples; seed; random; ranks_per_member; keep; arrival_radius; }.
 * Every problem is collected (file, line, key, what was expected) before anything runs;
 * the checks that need the rank count (ranks_per_member divides P) are sweep_run.c's. */
#include "sweep/sweep_file.h"

#include "config/config.h"

#include <libconfig.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct reader {
    const char *path;
    const apf_params *base;
    diagnostics *diag;
    int errors;
} reader;

#define problem(rd, setting, key, ...)                                                                     \
    do {                                                                                                   \
        diagnostics_add_at((rd)->diag, (rd)->path, line_of(setting), key, __VA_ARGS__);                   \
        ++(rd)->errors;                                                                                    \
    } while (0)

static int line_of(const config_setting_t *setting)
{
    return setting ? (int)config_setting_source_line(setting) : 0;
}

static bool is_number(const config_setting_t *s)
{
    int type = s ? config_setting_type(s) : CONFIG_TYPE_NONE;
    return type == CONFIG_TYPE_INT || type == CONFIG_TYPE_INT64 || type == CONFIG_TYPE_FLOAT;
}

static double number_of(const config_setting_t *s)
{
    return config_setting_type(s) == CONFIG_TYPE_FLOAT ? config_setting_get_float(s)
                                                       : (double)config_setting_get_int64(s);
}

static bool is_whole_setting(const config_setting_t *s)
{
    int type = s ? config_setting_type(s) : CONFIG_TYPE_NONE;
    return type == CONFIG_TYPE_INT || type == CONFIG_TYPE_INT64;
}

#define expected(rd, setting, key, what)                                                                   \
    do {                                                                                                   \
        char got_[256];                                                                                    \
        config_describe_value(setting, got_, sizeof got_);                                                              \
        problem(rd, setting, key, "expected %s, got %s", what, got_);                                      \
    } while (0)

/* Only the keys in known (a "|" list) in group; the others are reported. */
static void check_known(reader *rd, const config_setting_t *group, const char *display, const char *known)
{
    for (int i = 0; i < config_setting_length(group); ++i) {
        const config_setting_t *member = config_setting_get_elem(group, (unsigned)i);
        const char *name = config_setting_name(member);
        char key[SWEEP_KEY_MAX + 64], list[256];
        size_t length = strlen(name);
        bool ok = false;
        for (const char *p = known; *p;) {
            size_t item = strcspn(p, "|");
            if (item == length && strncmp(p, name, length) == 0) ok = true;
            p += item + (p[item] == '|');
        }
        if (ok) continue;
        snprintf(key, sizeof key, "%s%s%s", display, display[0] ? "." : "", name);
        size_t used = 0;
        for (const char *p = known; *p && used + 3 < sizeof list; ++p) {
            if (*p == '|') list[used++] = ',', list[used++] = ' ';
            else list[used++] = *p;
        }
        list[used] = '\0';
        problem(rd, member, key, "unknown key (known here: %s)", list);
    }
}

/* A number of the group, or fallback when absent; *ok false after a report. */
static double read_number(reader *rd, const config_setting_t *group, const char *name, const char *display,
                          double fallback, double min, bool exclusive, bool whole, bool *ok)
{
    const config_setting_t *s = config_setting_get_member(group, name);
    if (!s) return fallback;
    char key[SWEEP_KEY_MAX + 64], what[96];
    snprintf(key, sizeof key, "%s.%s", display, name);
    snprintf(what, sizeof what, "%s %s %g", whole ? "a whole number" : "a number", exclusive ? ">" : ">=", min);
    if (!(whole ? is_whole_setting(s) : is_number(s)) || !isfinite(number_of(s)) ||
        (exclusive ? !(number_of(s) > min) : !(number_of(s) >= min))) {
        expected(rd, s, key, what);
        *ok = false;
        return fallback;
    }
    return number_of(s);
}

static const char *read_choice(reader *rd, const config_setting_t *group, const char *name, const char *display,
                               const char *choices, const char *fallback, int *index)
{
    const config_setting_t *s = config_setting_get_member(group, name);
    *index = 0;
    if (!s) return fallback;
    char key[SWEEP_KEY_MAX + 64], what[128];
    snprintf(key, sizeof key, "%s.%s", display, name);
    const char *text = config_setting_type(s) == CONFIG_TYPE_STRING ? config_setting_get_string(s) : NULL;
    int i = 0;
    for (const char *p = choices; text && *p; ++i) {
        size_t item = strcspn(p, "|");
        if (item == strlen(text) && strncmp(p, text, item) == 0) {
            *index = i;
            return text;
        }
        p += item + (p[item] == '|');
    }
    snprintf(what, sizeof what, "one of \"%s\"", choices);
    for (char *c = what; *c; ++c)
        if (*c == '|') *c = '/';
    expected(rd, s, key, what);
    return NULL;
}

/* A value of the key's kind: a number (whole for whole settings) or a vector of the
 * base's dimension (a pair in the plane, a triple in 3-D). */
static bool read_value(reader *rd, const config_setting_t *s, const sweep_key *k, const char *key, double *out)
{
    if (k->kind == CONFIG_KEY_PAIR) {
        bool numbers = s && config_setting_is_aggregate(s) && config_setting_length(s) == k->width;
        for (int c = 0; numbers && c < k->width; ++c)
            numbers = is_number(config_setting_get_elem(s, (unsigned)c));
        if (!numbers) {
            expected(rd, s, key, k->width == 3 ? "three numbers [x, y, z] (the key is a vector; simulation.dimension = 3)"
                                               : "a pair of numbers [x, y] (the key is a pair)");
            return false;
        }
        bool finite = true;
        for (int c = 0; c < k->width; ++c) {
            out[c] = number_of(config_setting_get_elem(s, (unsigned)c));
            finite = finite && isfinite(out[c]);
        }
        if (!finite) {
            expected(rd, s, key, "finite numbers");
            return false;
        }
        return true;
    }
    if (!is_number(s) || !isfinite(number_of(s)) ||
        (k->kind == CONFIG_KEY_WHOLE && number_of(s) != nearbyint(number_of(s)))) {
        expected(rd, s, key, k->kind == CONFIG_KEY_WHOLE ? "a whole number (the setting is one)" : "a number");
        return false;
    }
    out[0] = number_of(s);
    return true;
}

/* key = "..."; of an axis or a random key: a numeric setting, list item or pair of the base. */
static bool read_key(reader *rd, const config_setting_t *group, const char *display, sweep_key *k)
{
    const config_setting_t *s = config_setting_get_member(group, "key");
    char key[SWEEP_KEY_MAX + 64];
    snprintf(key, sizeof key, "%s.key", display);
    k->line = line_of(group);
    if (!s) {
        problem(rd, group, key, "missing required key (the setting that varies, e.g. \"control.gain\")");
        return false;
    }
    if (config_setting_type(s) != CONFIG_TYPE_STRING) {
        expected(rd, s, key, "a setting's name as a string, e.g. \"control.gain\"");
        return false;
    }
    const char *name = config_setting_get_string(s);
    if (strlen(name) >= sizeof k->key) {
        problem(rd, s, key, "too long (at most %zu characters)", sizeof k->key - 1);
        return false;
    }
    snprintf(k->key, sizeof k->key, "%s", name);
    char reason[512];
    k->kind = config_key_kind(rd->base, name, reason, sizeof reason);
    if (k->kind == CONFIG_KEY_UNKNOWN) {
        problem(rd, s, key, "\"%s\": %s", name, reason);
        return false;
    }
    if (k->kind == CONFIG_KEY_OTHER) {
        problem(rd, s, key, "\"%s\": expected a numeric setting, list item or pair (not a string, choice or list)",
                name);
        return false;
    }
    k->width = k->kind == CONFIG_KEY_PAIR ? rd->base->dimension : 1; /* a vector has the run's components */
    return true;
}

static void read_axis(reader *rd, const config_setting_t *group, const char *display, sweep_axis *axis)
{
    check_known(rd, group, display, "key|values|from|to|count|spacing");
    if (!read_key(rd, group, display, &axis->k)) return;
    const config_setting_t *values = config_setting_get_member(group, "values");
    const config_setting_t *from = config_setting_get_member(group, "from");
    char key[SWEEP_KEY_MAX + 64];
    int w = axis->k.width;
    if (values && (from || config_setting_get_member(group, "to") || config_setting_get_member(group, "count"))) {
        snprintf(key, sizeof key, "%s.values", display);
        problem(rd, values, key, "give values = [ ... ] or from, to and count, not both");
        return;
    }
    if (values) {
        snprintf(key, sizeof key, "%s.values", display);
        if (!config_setting_is_aggregate(values)) {
            expected(rd, values, key, w == 3   ? "a list of vectors ( [x, y, z], ... )"
                                      : w == 2 ? "a list of pairs ( [x, y], ... )"
                                               : "a list of numbers [a, b, ...]");
            return;
        }
        int n = config_setting_length(values);
        if (n == 0) {
            problem(rd, values, key, "an empty axis: expected at least one value");
            return;
        }
        axis->spacing = SWEEP_LIST;
        axis->count = n;
        axis->values = calloc((size_t)n * (size_t)w, sizeof *axis->values);
        if (!axis->values) {
            problem(rd, values, key, "out of memory");
            return;
        }
        for (int i = 0; i < n; ++i) {
            char item[SWEEP_KEY_MAX + 96];
            snprintf(item, sizeof item, "%s[%d]", key, i);
            const config_setting_t *v = config_setting_get_elem(values, (unsigned)i);
            if (!read_value(rd, v, &axis->k, item, axis->values + (size_t)i * (size_t)w)) return;
        }
        return;
    }
    if (!from) {
        problem(rd, group, display, "expected values = [ ... ] or from, to and count");
        return;
    }
    if (w > 1) {
        snprintf(key, sizeof key, "%s.from", display);
        problem(rd, from, key, w == 3 ? "\"%s\" is a vector: give its values = ( [x, y, z], ... )"
                                      : "\"%s\" is a pair: give its values = ( [x, y], ... )", axis->k.key);
        return;
    }
    bool ok = true;
    int spacing;
    const char *spacing_name = read_choice(rd, group, "spacing", display, "linear|log", "linear", &spacing);
    if (!spacing_name) ok = false;
    axis->spacing = spacing == 1 ? SWEEP_LOG : SWEEP_LINEAR;
    const config_setting_t *to = config_setting_get_member(group, "to");
    const config_setting_t *count = config_setting_get_member(group, "count");
    if (!to || !count) {
        snprintf(key, sizeof key, "%s.%s", display, !to ? "to" : "count");
        problem(rd, group, key, "missing required key (from, to and count go together)");
        return;
    }
    axis->from = read_number(rd, group, "from", display, 0, -HUGE_VAL, false, false, &ok);
    axis->to = read_number(rd, group, "to", display, 0, -HUGE_VAL, false, false, &ok);
    axis->count = (long)read_number(rd, group, "count", display, 1, 1, false, true, &ok);
    if (!ok) return;
    if (axis->count > SWEEP_MEMBERS_MAX) {
        snprintf(key, sizeof key, "%s.count", display);
        problem(rd, count, key, "expected at most %ld values, got %ld", SWEEP_MEMBERS_MAX, axis->count);
        return;
    }
    if (axis->spacing == SWEEP_LOG && !(axis->from * axis->to > 0)) {
        snprintf(key, sizeof key, "%s.spacing", display);
        problem(rd, from, key,
                "\"log\" needs from and to of one sign, neither 0 (the range [%g, %g] includes 0)", axis->from,
                axis->to);
        return;
    }
    axis->values = calloc((size_t)axis->count, sizeof *axis->values);
    if (!axis->values) {
        problem(rd, group, display, "out of memory");
        return;
    }
    /* value i from the ends, never accumulated; the ends exact */
    for (long i = 0; i < axis->count; ++i) {
        double f = axis->count > 1 ? (double)i / (double)(axis->count - 1) : 0;
        double v = axis->spacing == SWEEP_LOG ? axis->from * pow(axis->to / axis->from, f)
                                              : axis->from + (axis->to - axis->from) * f;
        if (i == 0) v = axis->from;
        if (i == axis->count - 1 && axis->count > 1) v = axis->to;
        axis->values[i] = v;
    }
    if (axis->k.kind == CONFIG_KEY_WHOLE)
        for (long i = 0; i < axis->count; ++i)
            if (axis->values[i] != nearbyint(axis->values[i])) {
                snprintf(key, sizeof key, "%s.count", display);
                problem(rd, count, key, "\"%s\" is a whole number: value %ld of the range is %.17g", axis->k.key,
                        i, axis->values[i]);
                return;
            }
}

static void read_random(reader *rd, const config_setting_t *group, const char *display, sweep_random *r)
{
    check_known(rd, group, display, "key|lower|upper");
    if (!read_key(rd, group, display, &r->k)) return;
    char key[SWEEP_KEY_MAX + 64];
    if (r->k.kind == CONFIG_KEY_WHOLE) {
        snprintf(key, sizeof key, "%s.key", display);
        problem(rd, config_setting_get_member(group, "key"), key,
                "\"%s\" is a whole number: random keys are numbers or pairs of numbers", r->k.key);
        return;
    }
    const char *names[2] = {"lower", "upper"};
    double *ends[2] = {r->lower, r->upper};
    for (int e = 0; e < 2; ++e) {
        const config_setting_t *s = config_setting_get_member(group, names[e]);
        snprintf(key, sizeof key, "%s.%s", display, names[e]);
        if (!s) {
            problem(rd, group, key, "missing required key");
            return;
        }
        if (!read_value(rd, s, &r->k, key, ends[e])) return;
    }
    for (int c = 0; c < r->k.width; ++c)
        if (!(r->lower[c] <= r->upper[c])) {
            snprintf(key, sizeof key, "%s.upper", display);
            problem(rd, config_setting_get_member(group, "upper"), key, "expected upper >= lower (%.17g), got %.17g",
                    r->lower[c], r->upper[c]);
            return;
        }
}

/* a list of groups: ( { ... }, ... ) */
static int read_groups(reader *rd, const config_setting_t *list, const char *display)
{
    if (!list) return 0;
    if (!config_setting_is_aggregate(list) || config_setting_type(list) == CONFIG_TYPE_GROUP ||
        (config_setting_type(list) == CONFIG_TYPE_ARRAY && config_setting_length(list) > 0)) {
        expected(rd, list, display, "a list of groups ( { key = \"...\"; ... }, ... )");
        return -1;
    }
    for (int i = 0; i < config_setting_length(list); ++i) {
        const config_setting_t *item = config_setting_get_elem(list, (unsigned)i);
        if (config_setting_type(item) != CONFIG_TYPE_GROUP) {
            char key[SWEEP_KEY_MAX];
            snprintf(key, sizeof key, "%s[%d]", display, i);
            expected(rd, item, key, "a group { key = \"...\"; ... }");
            return -1;
        }
    }
    return config_setting_length(list);
}

static void read_sweep(reader *rd, const config_setting_t *sweep, sweep_spec *spec)
{
    check_known(rd, sweep, "sweep", "axes|combine|samples|seed|random|ranks_per_member|keep|arrival_radius");
    bool ok = true;
    const config_setting_t *axes = config_setting_get_member(sweep, "axes");
    const config_setting_t *random = config_setting_get_member(sweep, "random");
    int n_axes = read_groups(rd, axes, "sweep.axes"), n_random = read_groups(rd, random, "sweep.random");
    if (n_axes < 0 || n_random < 0) return;
    if (n_axes > SWEEP_AXES_MAX) {
        problem(rd, axes, "sweep.axes", "expected at most %d axes, got %d", SWEEP_AXES_MAX, n_axes);
        return;
    }
    spec->axes = calloc(n_axes > 0 ? (size_t)n_axes : 1, sizeof *spec->axes);
    spec->random = calloc(n_random > 0 ? (size_t)n_random : 1, sizeof *spec->random);
    if (!spec->axes || !spec->random) {
        problem(rd, sweep, "sweep", "out of memory");
        return;
    }
    spec->n_axes = n_axes;
    spec->n_random = n_random;
    int errors = rd->errors;
    for (int i = 0; i < n_axes; ++i) {
        char display[64];
        snprintf(display, sizeof display, "sweep.axes[%d]", i);
        read_axis(rd, config_setting_get_elem(axes, (unsigned)i), display, &spec->axes[i]);
    }
    for (int i = 0; i < n_random; ++i) {
        char display[64];
        snprintf(display, sizeof display, "sweep.random[%d]", i);
        read_random(rd, config_setting_get_elem(random, (unsigned)i), display, &spec->random[i]);
    }
    int combine;
    if (!read_choice(rd, sweep, "combine", "sweep", "product|zip", "product", &combine)) ok = false;
    spec->combine = combine == 1 ? SWEEP_ZIP : SWEEP_PRODUCT;
    int keep;
    if (!read_choice(rd, sweep, "keep", "sweep", "none|summary|all", "none", &keep)) ok = false;
    spec->keep = keep;
    spec->samples = (long)read_number(rd, sweep, "samples", "sweep", 1, 1, false, true, &ok);
    spec->seed = (long)read_number(rd, sweep, "seed", "sweep", 1, 0, false, true, &ok);
    spec->ranks_per_member = (long)read_number(rd, sweep, "ranks_per_member", "sweep", 1, 1, false, true, &ok);
    spec->ranks_per_member_line = line_of(config_setting_get_member(sweep, "ranks_per_member"));
    spec->arrival_radius = read_number(rd, sweep, "arrival_radius", "sweep", 0.05, 0, true, false, &ok);
    if (!ok || rd->errors > errors) return;

    /* one key varies once */
    for (int a = 0; a < n_axes + n_random; ++a)
        for (int b = 0; b < a; ++b) {
            const sweep_key *ka = a < n_axes ? &spec->axes[a].k : &spec->random[a - n_axes].k;
            const sweep_key *kb = b < n_axes ? &spec->axes[b].k : &spec->random[b - n_axes].k;
            if (strcmp(ka->key, kb->key) == 0) {
                diagnostics_add_at(rd->diag, rd->path, ka->line, ka->key, "varied twice (also line %d)", kb->line);
                ++rd->errors;
            }
        }
    if (n_axes == 0 && n_random == 0) {
        problem(rd, sweep, "sweep", "nothing varies: expected axes = ( ... ) or random = ( ... )");
        return;
    }
    /* the members */
    double points = 1;
    if (spec->combine == SWEEP_ZIP) {
        for (int i = 1; i < n_axes; ++i)
            if (spec->axes[i].count != spec->axes[0].count) {
                char key[64];
                snprintf(key, sizeof key, "sweep.axes[%d]", i);
                diagnostics_add_at(rd->diag, rd->path, spec->axes[i].k.line, key,
                                   "combine = \"zip\" needs axes of equal length: \"%s\" has %ld values, \"%s\" %ld",
                                   spec->axes[i].k.key, spec->axes[i].count, spec->axes[0].k.key,
                                   spec->axes[0].count);
                ++rd->errors;
                return;
            }
        points = n_axes > 0 ? (double)spec->axes[0].count : 1;
    } else {
        for (int i = 0; i < n_axes; ++i)
            points *= (double)spec->axes[i].count;
    }
    double members = points * (double)spec->samples;
    if (members > (double)SWEEP_MEMBERS_MAX) {
        problem(rd, sweep, "sweep", "%.0f members, more than the %ld allowed (SWEEP_MEMBERS_MAX)", members,
                SWEEP_MEMBERS_MAX);
        return;
    }
    spec->points = (long)points;
    spec->members = (long)members;
    spec->columns = 0;
    for (int i = 0; i < n_axes; ++i)
        spec->columns += spec->axes[i].k.width;
    for (int i = 0; i < n_random; ++i)
        spec->columns += spec->random[i].k.width;
}

int sweep_read(const char *path, const apf_params *base, sweep_spec *spec, diagnostics *diag)
{
    memset(spec, 0, sizeof *spec);
    snprintf(spec->path, sizeof spec->path, "%s", path);
    reader rd = {.path = path, .base = base, .diag = diag};
    config_t file;
    config_init(&file);
    if (config_read_file(&file, path) != CONFIG_TRUE) {
        if (config_error_type(&file) == CONFIG_ERR_FILE_IO)
            diagnostics_add(diag, "%s: cannot read the sweep file", path);
        else
            diagnostics_add(diag, "%s:%d: %s", config_error_file(&file) ? config_error_file(&file) : path,
                            config_error_line(&file), config_error_text(&file));
        config_destroy(&file);
        return -1;
    }
    const config_setting_t *root = config_root_setting(&file);
    check_known(&rd, root, "", "sweep");
    const config_setting_t *sweep = config_setting_get_member(root, "sweep");
    if (!sweep)
        problem(&rd, root, "sweep", "missing required key (sweep = { axes = ( ... ); ... };)");
    else if (config_setting_type(sweep) != CONFIG_TYPE_GROUP)
        expected(&rd, sweep, "sweep", "a group { ... }");
    else
        read_sweep(&rd, sweep, spec);
    config_destroy(&file);
    return rd.errors > 0 ? -1 : 0;
}

void sweep_destroy(sweep_spec *spec)
{
    for (int i = 0; spec->axes && i < spec->n_axes; ++i)
        free(spec->axes[i].values);
    free(spec->axes);
    free(spec->random);
    memset(spec, 0, sizeof *spec);
}

/* A controller plugin (see controller.h): loading, the context's helpers, the calls. */
#include "integrate/controller.h"

#include <dlfcn.h>
#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

/* The rank's formation edges are handed to the plugin as they are stored: the ABI's edge
 * is the formation's, field for field. */
_Static_assert(sizeof(apf_controller_edge) == sizeof(formation_edge), "apf_controller_edge is formation_edge");
_Static_assert(offsetof(apf_controller_edge, i) == offsetof(formation_edge, i), "apf_controller_edge.i");
_Static_assert(offsetof(apf_controller_edge, j) == offsetof(formation_edge, j), "apf_controller_edge.j");
_Static_assert(offsetof(apf_controller_edge, rest_length) == offsetof(formation_edge, rest),
               "apf_controller_edge.rest_length");
_Static_assert(sizeof(apf_index) == sizeof(int64_t), "global indices are int64_t");

/* ------------------------------------------------------------------------------------ */
/* The helpers of the context                                                            */
/* ------------------------------------------------------------------------------------ */

static controller *host_of(const apf_controller_context *ctx) { return ctx->host; }

static const apf_plugin_setting *find_setting(const controller *c, const char *name)
{
    for (int k = 0; name && k < c->settings->count; ++k)
        if (strcmp(c->settings->item[k].name, name) == 0) return &c->settings->item[k];
    return NULL;
}

/* "FILE:LINE: control.plugin_settings.NAME: expected WHAT, got ..." into ctx->message. */
static int wrong(apf_controller_context *ctx, const apf_plugin_setting *item, const char *expected)
{
    static const char *const kinds[] = {"a number", "a whole number", "true or false", "a string",
                                        "a list of numbers"};
    const char *got = item->kind >= 0 && item->kind <= PLUGIN_VALUE_VECTOR ? kinds[item->kind] : "another value";
    if (item->line > 0)
        snprintf(ctx->message, sizeof ctx->message, "%s:%d: %s.%s: expected %s, got %s", ctx->settings_file,
                 item->line, host_of(ctx)->settings_key, item->name, expected, got);
    else
        snprintf(ctx->message, sizeof ctx->message, "--set %s.%s: expected %s, got %s", host_of(ctx)->settings_key,
                 item->name, expected, got);
    return APF_CONTROLLER_WRONG;
}

static int get_double(apf_controller_context *ctx, const char *name, double *value)
{
    const apf_plugin_setting *item = find_setting(host_of(ctx), name);
    if (!item) return APF_CONTROLLER_ABSENT;
    if (item->kind != PLUGIN_VALUE_FLOAT && item->kind != PLUGIN_VALUE_INT) return wrong(ctx, item, "a number");
    *value = item->number[0];
    return APF_CONTROLLER_FOUND;
}

static int get_int(apf_controller_context *ctx, const char *name, long *value)
{
    const apf_plugin_setting *item = find_setting(host_of(ctx), name);
    if (!item) return APF_CONTROLLER_ABSENT;
    if (item->kind != PLUGIN_VALUE_INT && item->kind != PLUGIN_VALUE_BOOL) return wrong(ctx, item, "a whole number");
    *value = item->integer;
    return APF_CONTROLLER_FOUND;
}

static int get_string(apf_controller_context *ctx, const char *name, const char **value)
{
    const apf_plugin_setting *item = find_setting(host_of(ctx), name);
    if (!item) return APF_CONTROLLER_ABSENT;
    if (item->kind != PLUGIN_VALUE_STRING) return wrong(ctx, item, "a string");
    *value = item->text;
    return APF_CONTROLLER_FOUND;
}

static int get_vector(apf_controller_context *ctx, const char *name, double *values, int capacity, int *count)
{
    const apf_plugin_setting *item = find_setting(host_of(ctx), name);
    if (!item) return APF_CONTROLLER_ABSENT;
    if (item->kind != PLUGIN_VALUE_VECTOR) return wrong(ctx, item, "a list of numbers [a, b, ...]");
    if (item->count > capacity) {
        char expected[64];
        snprintf(expected, sizeof expected, "at most %d numbers (it has %d)", capacity, item->count);
        return wrong(ctx, item, expected);
    }
    for (int k = 0; k < item->count; ++k)
        values[k] = item->number[k];
    if (count) *count = item->count;
    return APF_CONTROLLER_FOUND;
}

/* Owned robot l's goal (dynamics_goal_any's rule). */
static const double *goal_of(const controller_share *share, int l)
{
    return share->goal ? share->goal + (size_t)share->dimension * (size_t)l : share->pot->target;
}

static int gradient(const apf_controller_context *ctx, int l, const double *q, double *grad)
{
    const controller_share *share = &host_of(ctx)->share;
    if (l < 0 || l >= share->n_owned) return -1;
    if (share->dimension == 3)
        potential_gradient_3d(share->pot, q, goal_of(share, l), grad);
    else
        potential_gradient_to(share->pot, q, goal_of(share, l), grad);
    return 0;
}

static double potential_value(const apf_controller_context *ctx, int l, const double *q)
{
    const controller_share *share = &host_of(ctx)->share;
    if (l < 0 || l >= share->n_owned) return NAN;
    if (share->dimension == 3) return potential_phi_3d(share->pot, q, goal_of(share, l));
    return potential_phi_to(share->pot, q, goal_of(share, l));
}

/* ------------------------------------------------------------------------------------ */
/* Loading                                                                               */
/* ------------------------------------------------------------------------------------ */

/* control.plugin relative to the config file's directory ("./" before a bare name, so
 * that dlopen takes it as a path, not a library to search for). */
static void resolve_path(const apf_params *p, char *path, size_t size)
{
    const char *given = p->plugin, *slash = strrchr(p->config_path, '/');
    int length;
    if (given[0] == '/')
        length = snprintf(path, size, "%s", given);
    else if (slash)
        length = snprintf(path, size, "%.*s/%s", (int)(slash - p->config_path), p->config_path, given);
    else
        length = snprintf(path, size, "./%s", given);
    if (length < 0 || (size_t)length >= size) path[0] = '\0'; /* too long: stat reports it missing */
}

/* A symbol of the plugin, or NULL (reported). */
static void *symbol(controller *c, const apf_params *p, const char *name, diagnostics *diag)
{
    dlerror();
    void *address = dlsym(c->handle, name);
    if (!address)
        diagnostics_add_at(diag, p->config_path, p->plugin_line, "control.plugin",
                           "%s: the plugin does not export %s (include/apfsim/controller.h: a plugin exports "
                           "apf_controller_abi_version, apf_controller_init, apf_controller_compute and "
                           "apf_controller_destroy)",
                           c->path, name);
    return address;
}

static int load_file(controller *c, const apf_params *p, diagnostics *diag)
{
    resolve_path(p, c->path, sizeof c->path);
    struct stat st;
    if (stat(c->path, &st) != 0) {
        diagnostics_add_at(diag, p->config_path, p->plugin_line, "control.plugin",
                           "%s: %s (a relative path is taken from the config file's directory)", c->path,
                           strerror(errno));
        return -1;
    }
    c->handle = dlopen(c->path, RTLD_NOW | RTLD_LOCAL);
    if (!c->handle) {
        const char *why = dlerror();
        diagnostics_add_at(diag, p->config_path, p->plugin_line, "control.plugin",
                           "%s: cannot load the plugin: %s", c->path, why ? why : "dlopen failed");
        return -1;
    }
    /* the object's functions through the table: void * to function pointer via memcpy (ISO C) */
    void *version = symbol(c, p, "apf_controller_abi_version", diag), *init = symbol(c, p, "apf_controller_init", diag),
         *compute = symbol(c, p, "apf_controller_compute", diag), *destroy = symbol(c, p, "apf_controller_destroy", diag);
    if (!version || !init || !compute || !destroy) return -1;
    int (*abi_version)(void);
    memcpy(&abi_version, &version, sizeof abi_version);
    memcpy(&c->fn.init, &init, sizeof c->fn.init);
    memcpy(&c->fn.compute, &compute, sizeof c->fn.compute);
    memcpy(&c->fn.destroy, &destroy, sizeof c->fn.destroy);
    c->fn.abi_version = abi_version();
    return 0;
}

controller *controller_open(const apf_params *params, const apf_controller_plugin *given,
                            const controller_share *share, int rank, int n_ranks, diagnostics *diag)
{
    controller *c = calloc(1, sizeof *c);
    if (!c) {
        diagnostics_add(diag, "out of memory for the controller plugin");
        return NULL;
    }
    c->share = *share;
    c->settings = &params->plugin_settings;
    snprintf(c->settings_key, sizeof c->settings_key, "control.plugin_settings");
    if (given) {
        c->fn = *given;
        snprintf(c->path, sizeof c->path, "%s", "<the program's controller>");
    } else if (load_file(c, params, diag) != 0) {
        controller_destroy(c);
        return NULL;
    }
    /* a version-1 plugin reads the context's first fields only, as they were, and the
     * plane's states: it runs in 2-D */
    const bool runs = c->fn.abi_version == APF_CONTROLLER_ABI_VERSION ||
                      (c->fn.abi_version >= APF_CONTROLLER_ABI_OLDEST && c->fn.abi_version < APF_CONTROLLER_ABI_VERSION &&
                       share->dimension == 2);
    if (!runs || !c->fn.init || !c->fn.compute) {
        if (runs || c->fn.abi_version != APF_CONTROLLER_ABI_OLDEST)
            diagnostics_add_at(diag, params->config_path, params->plugin_line, "control.plugin",
                               "%s: the plugin was built for controller ABI version %d, apfsim's is %d (rebuild it "
                               "against this apfsim's include/apfsim/controller.h)%s",
                               c->path, c->fn.abi_version, APF_CONTROLLER_ABI_VERSION,
                               c->fn.init && c->fn.compute ? "" : "; its table lacks init or compute");
        else
            diagnostics_add_at(diag, params->config_path, params->plugin_line, "control.plugin",
                               "%s: the plugin was built for controller ABI version %d, which knows the plane only: "
                               "a 3-D run (simulation.dimension = 3) needs version %d (ctx->dimension, states of 6 "
                               "doubles, u of 3 a robot): rebuild it against this apfsim's "
                               "include/apfsim/controller.h",
                               c->path, c->fn.abi_version, APF_CONTROLLER_ABI_VERSION);
        controller_destroy(c);
        return NULL;
    }
    apf_controller_context *ctx = &c->ctx;
    *ctx = (apf_controller_context){.abi_version = APF_CONTROLLER_ABI_VERSION,
                                    .user = given ? given->user : NULL,
                                    .plugin = c->path,
                                    .rank = rank,
                                    .n_ranks = n_ranks,
                                    .n_robots = params->n_robots,
                                    .gain = params->gain,
                                    .friction = params->damping,
                                    .t_start = params->t_start,
                                    .t_end = params->t_end,
                                    .step = params_step(params),
                                    .settings_file = params->config_path,
                                    .settings_line = params->plugin_settings.line,
                                    .get_double = get_double,
                                    .get_int = get_int,
                                    .get_string = get_string,
                                    .get_vector = get_vector,
                                    .gradient = gradient,
                                    .potential = potential_value,
                                    .host = c,
                                    .dimension = share->dimension};
    const formation_part *part = share->part;
    c->state = (apf_controller_state){.n_owned = share->n_owned,
                                      .n_local = share->n_local,
                                      .owned_offset = share->offset,
                                      .global = share->global,
                                      .mass = share->mass,
                                      .n_edges = part->n_edges,
                                      .edges = (const apf_controller_edge *)(const void *)part->edge,
                                      .stiffness = part->stiffness,
                                      .damping = part->damping};
    if (c->fn.init(ctx) != 0) {
        diagnostics_add_at(diag, params->config_path, params->plugin_line, "control.plugin",
                           "%s: the plugin's init failed: %s", c->path,
                           ctx->message[0] ? ctx->message : "(it gave no message)");
        controller_destroy(c);
        return NULL;
    }
    c->initialized = true;
    return c;
}

int controller_compute(controller *c, const double *states, double t, double *u)
{
    c->state.time = t;
    c->state.states = states;
    if (c->fn.compute(&c->ctx, &c->state, u) == 0) return 0;
    for (int k = 0; k < c->share.dimension * c->state.n_owned; ++k)
        u[k] = NAN;
    if (!c->reported) {
        FILE *stream = diagnostics_stream();
        fprintf(stream, "apfsim: error: control.plugin %s: compute failed at t = %.17g on rank %d: %s\n", c->path, t,
                c->ctx.rank, c->ctx.message[0] ? c->ctx.message : "(it gave no message)");
        fflush(stream);
        c->reported = true;
    }
    return -1;
}

void controller_destroy(controller *c)
{
    if (!c) return;
    if (c->initialized && c->fn.destroy) c->fn.destroy(&c->ctx);
    if (c->handle) dlclose(c->handle);
    free(c);
}

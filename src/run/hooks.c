/* The list of the time loop's hooks (see hooks.h). */
#include "run/hooks.h"

#include <string.h>

int hooks_add(sim_hooks *hooks, const sim_hook *hook, void *state)
{
    if (hooks->count >= SIM_HOOKS_MAX) return -1;
    hooks->hook[hooks->count] = hook;
    hooks->state[hooks->count] = state;
    hooks->count++;
    return 0;
}

int hooks_call(sim_hooks *hooks, struct sim *s, sim_point point, long step)
{
    for (int k = 0; k < hooks->count; ++k) {
        const sim_hook *hook = hooks->hook[k];
        if (!(hook->points & SIM_POINT(point))) continue;
        int status = hook->call(s, hooks->state[k], point, step);
        if (status != 0) return status;
    }
    return 0;
}

int hooks_flush(sim_hooks *hooks, struct sim *s)
{
    int status = 0;
    for (int k = 0; k < hooks->count; ++k)
        if (hooks->hook[k]->flush && hooks->hook[k]->flush(s, hooks->state[k]) != 0) status = -1;
    return status;
}

const char *hooks_write_error(const sim_hooks *hooks, const struct sim *s)
{
    for (int k = 0; k < hooks->count; ++k) {
        const sim_hook *hook = hooks->hook[k];
        const char *error = hook->write_error ? hook->write_error(s, hooks->state[k]) : NULL;
        if (error) return error;
    }
    return NULL;
}

void *hooks_state_of(const sim_hooks *hooks, const sim_hook *hook)
{
    for (int k = 0; k < hooks->count; ++k)
        if (hooks->hook[k] == hook) return hooks->state[k];
    return NULL;
}

void hooks_destroy(sim_hooks *hooks)
{
    for (int k = 0; k < hooks->count; ++k)
        if (hooks->hook[k]->destroy) hooks->hook[k]->destroy(hooks->state[k]);
    memset(hooks, 0, sizeof *hooks);
}

/* The members of a sweep (see sweep_file.h). Member k is point k / samples of the axes
 * (product: the last axis varies fastest, as nested loops in the order written; zip:
 * value p of every axis) and sample k % samples, whose random keys are drawn from a
 * stream of member k's own: a member's values depend on nothing but the sweep file and k. */
#include "sweep/sweep_file.h"

#include "config/config.h"
#include "base/util.h"

#include <inttypes.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

double sweep_uniform(long seed, long member, int draw)
{
    uint64_t state = apf_mix64((uint64_t)seed ^ apf_mix64((uint64_t)member + 1));
    state += APF_SPLITMIX_GAMMA * ((uint64_t)draw + 1); /* SplitMix64's state after draw + 1 steps */
    return (double)(apf_mix64(state) >> 11) * 0x1.0p-53;
}

void sweep_member_values(const sweep_spec *spec, long member, double *values)
{
    long point = member / spec->samples;
    int column = 0;
    long rest = point;
    /* product: mixed radix, the last axis the fastest digit */
    long index[SWEEP_AXES_MAX] = {0};
    for (int a = spec->n_axes - 1; a >= 0; --a) {
        if (spec->combine == SWEEP_ZIP) {
            index[a] = point;
            continue;
        }
        index[a] = rest % spec->axes[a].count;
        rest /= spec->axes[a].count;
    }
    for (int a = 0; a < spec->n_axes; ++a) {
        const sweep_axis *axis = &spec->axes[a];
        long i = index[a];
        for (int c = 0; c < axis->k.width; ++c)
            values[column++] = axis->values[(size_t)i * (size_t)axis->k.width + (size_t)c];
    }
    int draw = 0;
    for (int r = 0; r < spec->n_random; ++r) {
        const sweep_random *random = &spec->random[r];
        for (int c = 0; c < random->k.width; ++c) {
            double u = sweep_uniform(spec->seed, member, draw++);
            double span = random->upper[c] - random->lower[c];
            values[column++] = span > 0 ? random->lower[c] + span * u : random->lower[c];
        }
    }
}

/* the key of column c, and which component (-1: a number) */
static const sweep_key *column_key(const sweep_spec *spec, int column, int *component)
{
    for (int a = 0; a < spec->n_axes + spec->n_random; ++a) {
        const sweep_key *k = a < spec->n_axes ? &spec->axes[a].k : &spec->random[a - spec->n_axes].k;
        if (column < k->width) {
            *component = k->kind == CONFIG_KEY_PAIR ? column : -1;
            return k;
        }
        column -= k->width;
    }
    *component = -1;
    return NULL;
}

void sweep_column_name(const sweep_spec *spec, int column, char *buffer, size_t size)
{
    int component;
    const sweep_key *k = column_key(spec, column, &component);
    if (!k) snprintf(buffer, size, "?");
    else if (component < 0) snprintf(buffer, size, "%s", k->key);
    else snprintf(buffer, size, "%s[%d]", k->key, component);
}

void sweep_format_number(double value, bool whole, char *buffer, size_t size)
{
    if (whole) {
        snprintf(buffer, size, "%.0f", value);
        return;
    }
    snprintf(buffer, size, "%.17g", value);
    if (isfinite(value) && !strpbrk(buffer, ".eEn")) snprintf(buffer + strlen(buffer), size - strlen(buffer), ".0");
}

int sweep_member_sets(const sweep_spec *spec, const double *values, char (*sets)[SWEEP_SET_MAX])
{
    int column = 0, n = 0;
    for (int a = 0; a < spec->n_axes + spec->n_random; ++a) {
        const sweep_key *k = a < spec->n_axes ? &spec->axes[a].k : &spec->random[a - spec->n_axes].k;
        char x[40], y[40], z[40];
        sweep_format_number(values[column], k->kind == CONFIG_KEY_WHOLE, x, sizeof x);
        if (k->width == 2) {
            sweep_format_number(values[column + 1], false, y, sizeof y);
            snprintf(sets[n++], SWEEP_SET_MAX, "%s=[%s, %s]", k->key, x, y);
        } else if (k->width == 3) {
            sweep_format_number(values[column + 1], false, y, sizeof y);
            sweep_format_number(values[column + 2], false, z, sizeof z);
            snprintf(sets[n++], SWEEP_SET_MAX, "%s=[%s, %s, %s]", k->key, x, y, z);
        } else {
            snprintf(sets[n++], SWEEP_SET_MAX, "%s=%s", k->key, x);
        }
        column += k->width;
    }
    return n;
}

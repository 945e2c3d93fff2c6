/* The settings table (see settings.h). The order of the table is the order of --help and
 * of the resolved configuration; keys of one group stay together. */
#include "apfsim/settings.h"

#include "apfsim/params.h"

#include <stdio.h>
#include <string.h>

#define RUN(field) offsetof(apf_params, field)
#define ROBOT(field) offsetof(apf_robot, field)
#define DISC(field) offsetof(apf_disc, field)
#define ANY -1.0e308

const setting_spec settings_table[] = {
    {"simulation.t_start", SETTING_FLOAT, SCOPE_RUN, SETTING_OPTIONAL, "0.0", ANY, false, NULL, RUN(t_start),
     0, "start time"},
    {"simulation.t_end", SETTING_FLOAT, SCOPE_RUN, SETTING_REQUIRED, NULL, ANY, false, NULL, RUN(t_end), 0,
     "end time, > t_start"},
    {"simulation.steps", SETTING_INT, SCOPE_RUN, SETTING_NO_DEFAULT, NULL, 1, false, NULL, RUN(steps), 0,
     "number of fixed steps over [t_start, t_end] (give steps or dt)"},
    {"simulation.dt", SETTING_FLOAT, SCOPE_RUN, SETTING_NO_DEFAULT, NULL, 0, true, NULL, RUN(dt), 0,
     "fixed step; must divide t_end - t_start (give steps or dt)"},
    {"simulation.integrator", SETTING_CHOICE, SCOPE_RUN, SETTING_OPTIONAL, "\"rk4\"", ANY, false,
     "rk4|arkode", RUN(integrator), 0, "hand-written classic RK4, or SUNDIALS ARKode"},
    {"simulation.coupling", SETTING_CHOICE, SCOPE_RUN, SETTING_OPTIONAL, "\"stage\"", ANY, false,
     "stage|step", RUN(coupling), 0,
     "stage: robots exchange states at every RK stage; step: the 2005 scheme, forces held over a step"},
    {"simulation.output_dir", SETTING_STRING, SCOPE_RUN, SETTING_OPTIONAL, "\"out\"", ANY, false, NULL,
     RUN(output_dir), APF_PATH_MAX, "directory of the Robot<name>.dat files (-o overrides)"},
    {"simulation.output_every", SETTING_INT, SCOPE_RUN, SETTING_OPTIONAL, "1", 1, false, NULL,
     RUN(output_every), 0, "write a row every this many steps (t_start and t_end always)"},
    {"simulation.output_format", SETTING_CHOICE, SCOPE_RUN, SETTING_OPTIONAL, "\"text\"", ANY, false,
     "text|none", RUN(output_format), 0,
     "text: Robot<name>.dat per robot; none: only run.cfg and the summary (benchmarks)"},
    {"simulation.exchange", SETTING_CHOICE, SCOPE_RUN, SETTING_OPTIONAL, "\"auto\"", ANY, false,
     "auto|allgather|neighbor", RUN(exchange), 0,
     "allgather: every rank gets every state; neighbor: ghosts of the robots its edges reach; auto: the "
     "cheaper"},
    {"simulation.stability", SETTING_CHOICE, SCOPE_RUN, SETTING_OPTIONAL, "\"warn\"", ANY, false,
     "warn|refuse|ignore", RUN(stability), 0,
     "a step above the estimated stability limit: warn before the first step, refuse to run, or ignore"},

    {"potential.type", SETTING_CHOICE, SCOPE_RUN, SETTING_REQUIRED, NULL, ANY, false, "quadratic|navigation",
     RUN(potential_type), 0, "quadratic: |q - target|^2 / 2; navigation: Koditschek-Rimon function"},
    {"potential.target", SETTING_VEC2, SCOPE_RUN, SETTING_OPTIONAL, "[0.0, 0.0]", ANY, false, NULL,
     RUN(target), 0, "target position q_T"},
    {"potential.kappa", SETTING_FLOAT, SCOPE_RUN, SETTING_OPTIONAL, "2.0", 0, true, NULL, RUN(kappa), 0,
     "navigation function exponent"},
    {"potential.workspace.center", SETTING_VEC2, SCOPE_RUN, SETTING_OPTIONAL, "[0.0, 0.0]", ANY, false, NULL,
     RUN(workspace.center), 0, "workspace disc center (navigation)"},
    {"potential.workspace.radius", SETTING_FLOAT, SCOPE_RUN, SETTING_REQUIRED, NULL, 0, true, NULL,
     RUN(workspace.radius), 0, "workspace disc radius; no workspace group: unbounded"},
    {"potential.obstacles", SETTING_GROUP_LIST, SCOPE_RUN, SETTING_OPTIONAL, "()", ANY, false, NULL,
     RUN(obstacles), 0, "obstacle discs ( { center = [x, y]; radius = r; }, ... )"},
    {"potential.gradient", SETTING_CHOICE, SCOPE_RUN, SETTING_OPTIONAL, "\"analytic\"", ANY, false,
     "analytic|central|probe", RUN(gradient), 0,
     "how grad phi is found: exact, central differences, or the 2005 program's direction probe"},
    {"potential.central.step", SETTING_FLOAT, SCOPE_RUN, SETTING_OPTIONAL, "1.0e-6", 0, true, NULL,
     RUN(central_step), 0, "central differences: step"},
    {"potential.probe.radius", SETTING_FLOAT, SCOPE_RUN, SETTING_OPTIONAL, "0.1", 0, true, NULL,
     RUN(probe_radius), 0, "probe: radius delta of the probe circle"},
    {"potential.probe.directions", SETTING_INT, SCOPE_RUN, SETTING_OPTIONAL, "360", 1, false, NULL,
     RUN(probe_directions), 0, "probe: number of directions D, at angles 2 pi m / D"},

    {"control.law", SETTING_CHOICE, SCOPE_RUN, SETTING_OPTIONAL, "\"gradient\"", ANY, false,
     "gradient|normalized", RUN(law), 0,
     "u = -gain grad phi, or u = -gain grad phi / |grad phi| (the 2005 program's)"},
    {"control.gain", SETTING_FLOAT, SCOPE_RUN, SETTING_OPTIONAL, "1.0", 0, false, NULL, RUN(gain), 0, "k_f"},
    {"control.damping", SETTING_FLOAT, SCOPE_RUN, SETTING_OPTIONAL, "0.0", 0, false, NULL, RUN(damping), 0,
     "c: viscous friction -c v on each robot"},

    {"formation.stiffness", SETTING_FLOAT, SCOPE_RUN, SETTING_OPTIONAL, "0.0", 0, false, NULL, RUN(stiffness),
     0, "k_s of the penalty (|r|^2 - d^2) r"},
    {"formation.damping", SETTING_FLOAT, SCOPE_RUN, SETTING_OPTIONAL, "0.0", 0, false, NULL,
     RUN(formation_damping), 0, "k_d of the penalty 2 (r . dv) r"},
    {"formation.edges", SETTING_EDGES, SCOPE_RUN, SETTING_OPTIONAL, "\"complete\"", ANY, false, NULL,
     RUN(edges), 0, "\"complete\" or a list of robot name pairs ( [\"A\", \"B\"], ... )"},
    {"formation.rest_length", SETTING_LENGTH, SCOPE_RUN, SETTING_OPTIONAL, "\"initial\"", 0, true, NULL,
     RUN(rest_length), 0, "d of every edge, or \"initial\": each edge's initial length"},

    {"robots", SETTING_GROUP_LIST, SCOPE_RUN, SETTING_REQUIRED, NULL, ANY, false, NULL, RUN(robots), 0,
     "the robots ( { name; position; velocity; mass; }, ... ), at least one"},

    {"arkode.method", SETTING_STRING, SCOPE_RUN, SETTING_OPTIONAL, "\"rk4\"", ANY, false, NULL,
     RUN(arkode_method), APF_NAME_MAX,
     "\"rk4\" or a SUNDIALS ERK table name, e.g. \"ARKODE_DORMAND_PRINCE_7_4_5\""},
    {"arkode.adaptive", SETTING_BOOL, SCOPE_RUN, SETTING_OPTIONAL, "false", ANY, false, NULL,
     RUN(arkode_adaptive), 0, "error-controlled steps (needs a table with an embedding)"},
    {"arkode.rtol", SETTING_FLOAT, SCOPE_RUN, SETTING_OPTIONAL, "1.0e-8", 0, true, NULL, RUN(arkode_rtol), 0,
     "relative tolerance (adaptive)"},
    {"arkode.atol", SETTING_FLOAT, SCOPE_RUN, SETTING_OPTIONAL, "1.0e-10", 0, true, NULL, RUN(arkode_atol), 0,
     "absolute tolerance (adaptive)"},
    {"arkode.max_steps", SETTING_INT, SCOPE_RUN, SETTING_OPTIONAL, "100000", 1, false, NULL,
     RUN(arkode_max_steps), 0, "most internal steps per output interval"},
    {"arkode.imex", SETTING_BOOL, SCOPE_RUN, SETTING_OPTIONAL, "false", ANY, false, NULL, RUN(arkode_imex), 0,
     "ARKStep IMEX: formation forces implicit, the rest explicit"},

    {"name", SETTING_STRING, SCOPE_ROBOT, SETTING_REQUIRED, NULL, ANY, false, NULL, ROBOT(name), APF_NAME_MAX,
     "unique name (letters, digits, _ - .); output file Robot<name>.dat"},
    {"position", SETTING_VEC2, SCOPE_ROBOT, SETTING_REQUIRED, NULL, ANY, false, NULL, ROBOT(position), 0,
     "position at t_start"},
    {"velocity", SETTING_VEC2, SCOPE_ROBOT, SETTING_OPTIONAL, "[0.0, 0.0]", ANY, false, NULL, ROBOT(velocity),
     0, "velocity at t_start"},
    {"mass", SETTING_FLOAT, SCOPE_ROBOT, SETTING_OPTIONAL, "1.0", 0, true, NULL, ROBOT(mass), 0, "mass"},

    {"center", SETTING_VEC2, SCOPE_OBSTACLE, SETTING_REQUIRED, NULL, ANY, false, NULL, DISC(center), 0,
     "obstacle center"},
    {"radius", SETTING_FLOAT, SCOPE_OBSTACLE, SETTING_REQUIRED, NULL, 0, true, NULL, DISC(radius), 0,
     "obstacle radius"},
};

const size_t settings_count = sizeof settings_table / sizeof settings_table[0];

const setting_spec *settings_find(const char *key, setting_scope scope)
{
    for (size_t i = 0; i < settings_count; ++i)
        if (settings_table[i].scope == scope && strcmp(settings_table[i].key, key) == 0)
            return &settings_table[i];
    return NULL;
}

bool settings_is_group(const char *key, setting_scope scope)
{
    size_t length = strlen(key);
    for (size_t i = 0; i < settings_count; ++i) {
        const setting_spec *spec = &settings_table[i];
        if (spec->scope == scope && strncmp(spec->key, key, length) == 0 && spec->key[length] == '.')
            return true;
    }
    return false;
}

int settings_choice_index(const char *choices, const char *name)
{
    size_t length = strlen(name);
    int index = 0;
    for (const char *p = choices; *p; ++index) {
        const char *end = strchr(p, '|');
        size_t item = end ? (size_t)(end - p) : strlen(p);
        if (item == length && strncmp(p, name, length) == 0) return index;
        if (!end) break;
        p = end + 1;
    }
    return -1;
}

const char *settings_choice_name(const char *choices, int index, char *buffer, size_t size)
{
    const char *p = choices;
    for (int i = 0; i < index && p; ++i) {
        p = strchr(p, '|');
        if (p) ++p;
    }
    if (!p || size == 0) return "";
    size_t item = strcspn(p, "|");
    if (item >= size) item = size - 1;
    memcpy(buffer, p, item);
    buffer[item] = '\0';
    return buffer;
}

const char *settings_choice_name_of(const char *key, int index, char *buffer, size_t size)
{
    const setting_spec *spec = settings_find(key, SCOPE_RUN);
    return spec && spec->choices ? settings_choice_name(spec->choices, index, buffer, size) : "";
}

void settings_describe(const setting_spec *spec, char *buffer, size_t size)
{
    char bound[64] = "";
    if (spec->min > ANY) snprintf(bound, sizeof bound, " %s %g", spec->min_exclusive ? ">" : ">=", spec->min);
    switch (spec->type) {
    case SETTING_FLOAT:
        snprintf(buffer, size, "a number%s", bound);
        break;
    case SETTING_INT:
        snprintf(buffer, size, "a whole number%s", bound);
        break;
    case SETTING_BOOL:
        snprintf(buffer, size, "true or false");
        break;
    case SETTING_STRING:
        snprintf(buffer, size, "a non-empty string");
        break;
    case SETTING_CHOICE: {
        /* "one of \"a\", \"b\"" */
        size_t used = (size_t)snprintf(buffer, size, "one of");
        char name[64];
        for (int i = 0; used < size; ++i) {
            const char *item = settings_choice_name(spec->choices, i, name, sizeof name);
            if (!*item) break;
            used += (size_t)snprintf(buffer + used, size - used, "%s \"%s\"", i ? "," : "", item);
        }
        break;
    }
    case SETTING_VEC2:
        snprintf(buffer, size, "a pair of numbers [x, y]");
        break;
    case SETTING_LENGTH:
        snprintf(buffer, size, "a number > 0 or \"initial\"");
        break;
    case SETTING_EDGES:
        snprintf(buffer, size, "\"complete\" or a list of robot name pairs ( [\"A\", \"B\"], ... )");
        break;
    case SETTING_GROUP_LIST:
        snprintf(buffer, size, "a list of groups ( { ... }, ... )");
        break;
    }
}

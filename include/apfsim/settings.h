/* The settings table: every key of the configuration schema with its type, default,
 * bounds and meaning. It drives parsing and validation (config.c), --set, --help and the
 * echo of the resolved run (run.cfg). */
#ifndef APFSIM_SETTINGS_H
#define APFSIM_SETTINGS_H

#include <stdbool.h>
#include <stddef.h>

typedef enum {
    SETTING_FLOAT,      /* a number (integers accepted) */
    SETTING_INT,        /* a whole number */
    SETTING_BOOL,       /* true | false */
    SETTING_STRING,     /* any non-empty string */
    SETTING_CHOICE,     /* one of the strings in choices, stored as its index */
    SETTING_VEC2,       /* [x, y] */
    SETTING_LENGTH,     /* formation.rest_length: a number > 0 or "initial" */
    SETTING_EDGES,      /* formation.edges: "complete" or a list of name pairs */
    SETTING_GROUP_LIST, /* a list of groups: robots, potential.obstacles */
} setting_type;

/* Where a key lives: in the run's parameters, or in one item of a list. */
typedef enum { SCOPE_RUN, SCOPE_ROBOT, SCOPE_OBSTACLE } setting_scope;

typedef enum {
    SETTING_OPTIONAL = 0, /* has a default */
    SETTING_REQUIRED,     /* must be given (inside its group, for keys of nested groups) */
    SETTING_NO_DEFAULT,   /* may be absent; cross-checked with others (steps or dt) */
} setting_need;

typedef struct setting_spec {
    const char *key; /* path from the root, or from the list item */
    setting_type type;
    setting_scope scope;
    setting_need need;
    const char *default_value; /* in config syntax, for the reader of --help */
    double min;                /* numbers: lower bound */
    bool min_exclusive;        /* value must be > min rather than >= min */
    const char *choices;       /* SETTING_CHOICE: "a|b|c" */
    size_t offset;             /* into apf_params, apf_robot or apf_disc */
    size_t size;               /* SETTING_STRING: capacity of the char array */
    const char *meaning;
} setting_spec;

extern const setting_spec settings_table[];
extern const size_t settings_count;

/* The spec of a key in a scope, or NULL. */
const setting_spec *settings_find(const char *key, setting_scope scope);
/* Whether key names a group that holds keys of the table (e.g. "potential.workspace"). */
bool settings_is_group(const char *key, setting_scope scope);
/* The index of name in a "a|b|c" choice list, or -1. */
int settings_choice_index(const char *choices, const char *name);
/* The n-th name of a choice list, copied into buffer. */
const char *settings_choice_name(const char *choices, int index, char *buffer, size_t size);
/* The n-th choice of the table's key, e.g. ("simulation.integrator", 0) -> "rk4". */
const char *settings_choice_name_of(const char *key, int index, char *buffer, size_t size);
/* A short description of what a spec expects, e.g. "a number > 0". */
void settings_describe(const setting_spec *spec, char *buffer, size_t size);

#endif

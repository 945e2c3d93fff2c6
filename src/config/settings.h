/* The settings table: every key of the configuration schema with its type, default,
 * bounds and meaning. One set of per-type operations drives it: reading and bound checks
 * (config_read.c), writing run.cfg and --help (config_write.c), and the description of
 * what a type expects (settings_describe, here). No key is special-cased by name. */
#ifndef APFSIM_SETTINGS_H
#define APFSIM_SETTINGS_H

#include <stdbool.h>
#include <stddef.h>

typedef enum {
    SETTING_FLOAT,  /* a number (integers accepted) */
    SETTING_INT,    /* a whole number (stored as long) */
    SETTING_BOOL,   /* true | false */
    SETTING_STRING, /* any non-empty string (stored in a char array of size) */
    SETTING_CHOICE, /* one of the strings in choices, stored as its index (int) */
    SETTING_VEC2,   /* [x, y] (double[3], z 0), or [x, y, z] in a 3-D run (simulation.dimension):
                       the z at offset + 2 doubles; a robot's in params->robots_z (z_offset) */
    SETTING_LENGTH, /* a number (double at offset) or the word (bool at flag_offset) */
    SETTING_EDGES,  /* the word ("complete"), a list of name pairs, or a group of group_scope */
    SETTING_LIST,   /* a list of groups of item_scope, or one group of group_scope */
    SETTING_PASSTHROUGH, /* a group of keys apfsim does not read (apf_plugin_settings at offset):
                            numbers, booleans, strings, lists of numbers */
    SETTING_TYPE_COUNT
} setting_type;

/* Where a key lives: in the run's parameters, in one item of a list, or in the group of
 * a generator. Scopes other than SCOPE_RUN belong to the one SCOPE_RUN key that names
 * them as its item_scope or group_scope. */
typedef enum {
    SCOPE_RUN,      /* apf_params */
    SCOPE_ROBOT,    /* apf_robot: an item of robots = ( ... ) */
    SCOPE_OBSTACLE, /* apf_disc: an item of potential.obstacles = ( ... ) */
    SCOPE_LAYOUT,   /* apf_layout: robots = { layout = ...; } */
    SCOPE_GRAPH,    /* apf_graph: formation.edges = { type = ...; } */
    SCOPE_COUNT
} setting_scope;

typedef enum {
    SETTING_OPTIONAL = 0, /* has a default */
    SETTING_REQUIRED,     /* must be given (inside its group, for keys of nested groups) */
    SETTING_NO_DEFAULT,   /* may be absent; cross-checked with others (steps or dt) */
} setting_need;

typedef struct setting_spec {
    /* the first eleven fields keep the order of the original table, so that positional
     * entries { key, type, scope, need, default, min, exclusive, choices, offset, size,
     * meaning } still read right; the fields after them are for the aggregate types */
    const char *key;           /* path from the root, or from the list item / group */
    setting_type type;
    setting_scope scope;
    setting_need need;
    const char *default_value; /* in config syntax; applied before reading, shown by --help */
    double min;                /* numbers: lower bound (SETTING_NO_MIN: none) */
    bool min_exclusive;        /* value must be > min rather than >= min */
    const char *choices;       /* SETTING_CHOICE: "a|b|c" */
    size_t offset;             /* of the value in the scope's struct */
    size_t size;               /* SETTING_STRING: capacity of the char array */
    const char *meaning;
    double max;                /* numbers: upper bound, inclusive (0: none) */
    /* generator scopes: the key selecting the kind (a SETTING_CHOICE), and the kinds
     * ("grid|random", names of the selector's choices) a key belongs to; NULL: all */
    bool selector;
    const char *applies;
    /* SETTING_LENGTH, SETTING_EDGES: the word it also takes, and for LENGTH the bool set
     * when the word is given */
    const char *word;
    size_t flag_offset;
    /* SETTING_LIST: its items; SETTING_LIST and SETTING_EDGES: the group alternative */
    setting_scope item_scope; /* SCOPE_RUN: no list of groups */
    size_t item_size;         /* bytes of one item */
    size_t count_offset;      /* apf_index count of items in apf_params */
    bool item_has_line;       /* items hold their config line (an int at item_line_offset) */
    size_t item_line_offset;
    setting_scope group_scope; /* SCOPE_RUN: no group alternative */
    size_t group_offset;       /* of the group's struct (apf_group_head first) in apf_params */
    /* a key of an optional nested group (potential.workspace): the bool at presence_offset
     * in apf_params says whether the group was given; run.cfg writes the key only then */
    bool optional_group;
    size_t presence_offset;
    /* another SCOPE_RUN key saying the same thing another way: given both, --set's later
     * one wins (simulation.steps and simulation.dt) */
    const char *exclusive_with;
    /* a key of a list item with no default (need SETTING_NO_DEFAULT, robots[i].target): the
     * bool in the item set when the key was given; run.cfg writes the key only then */
    size_t given_offset;
    /* SETTING_VEC2 of SCOPE_ROBOT: the z's offset in apf_robot_z (params->robots_z) */
    size_t z_offset;
} setting_spec;

#define SETTING_NO_MIN (-1.0e308)

extern const setting_spec settings_table[];
extern const size_t settings_count;

/* The spec of a key in a scope, or NULL. */
const setting_spec *settings_find(const char *key, setting_scope scope);
/* The index of a spec in the table. */
size_t settings_index(const setting_spec *spec);
/* Whether key names a group that holds keys of the table (e.g. "potential.workspace"). */
bool settings_is_group(const char *key, setting_scope scope);
/* The SCOPE_RUN key whose items or group a scope holds (robots for SCOPE_ROBOT), or NULL. */
const setting_spec *settings_owner(setting_scope scope);
/* The selector key of a generator scope (robots: layout), or NULL. */
const setting_spec *settings_selector(setting_scope scope);
/* Whether a key of a generator scope belongs to the kind chosen (selector's index). */
bool settings_applies(const setting_spec *spec, int kind);
/* The index of name in a "a|b|c" choice list, or -1. */
int settings_choice_index(const char *choices, const char *name);
/* The n-th name of a choice list, copied into buffer. */
const char *settings_choice_name(const char *choices, int index, char *buffer, size_t size);
/* The n-th choice of the table's key, e.g. ("simulation.integrator", 0) -> "rk4". */
const char *settings_choice_name_of(const char *key, int index, char *buffer, size_t size);
/* A short description of what a spec expects, e.g. "a number > 0". */
void settings_describe(const setting_spec *spec, char *buffer, size_t size);

#endif

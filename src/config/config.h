/* The configuration: a libconfig file plus --set overrides, validated against the
 * settings table into apf_params, robots and edges generated. Every problem is reported
 * (file, line, key, what was expected) before anything runs. Reading: config_read.c;
 * checks across keys: config_check.c; run.cfg, --help, robot names and numbers as written:
 * config_write.c. */
#ifndef APFSIM_CONFIG_H
#define APFSIM_CONFIG_H

#include "base/diagnostics.h"
#include "base/params.h"

#include <stddef.h>
#include <stdio.h>

/* Reads path, applies the overrides ("key=value", in order) and checks everything.
 * Returns 0 with params filled, or -1 with every problem added to diag (params is then
 * still safe to destroy). */
int config_load(const char *path, const char *const *overrides, int n_overrides, apf_params *params,
                diagnostics *diag);
/* The same from text in memory; source_name stands for the file in messages and in
 * params->config_path (a file layout's path is relative to its directory). @include
 * directives in text open nothing (they are errors). */
int config_load_text(const char *text, const char *source_name, const char *const *overrides, int n_overrides,
                     apf_params *params, diagnostics *diag);


/* What --set KEY=VALUE takes for a key of the run in params (a loaded configuration: list
 * items are looked up in it): CONFIG_KEY_NUMBER, CONFIG_KEY_WHOLE (an integer setting),
 * CONFIG_KEY_PAIR ([x, y]), CONFIG_KEY_OTHER (strings, choices, lists); or
 * CONFIG_KEY_UNKNOWN with the reason in reason (no such setting, no such item). For the
 * sweeps, which vary numbers through --set. */
enum { CONFIG_KEY_UNKNOWN = -1, CONFIG_KEY_OTHER, CONFIG_KEY_NUMBER, CONFIG_KEY_WHOLE, CONFIG_KEY_PAIR };
int config_key_kind(const apf_params *params, const char *key, char *reason, size_t size);

/* Writes params in libconfig syntax: every key of the schema, defaults filled in, numbers
 * in the shortest form that reads back to the same double. Reading it back gives the
 * same run. */
void config_write_resolved(FILE *stream, const apf_params *params);

/* Prints the schema (keys, types, defaults, meanings) for --help. */
void config_print_schema(FILE *stream);

/* Notes for --check that are not errors: robots without any formation edge (how many,
 * and the first few names). Prints nothing when there is nothing to say. */
void config_print_notes(FILE *stream, const apf_params *params);

/* A spread swarm (params->spread) made whole on this rank, as a small swarm is at load:
 * the robots, start = { ... }, the edges and the start-position checks (--check, tests).
 * Returns 0 (also when not spread), or -1 with the problems in diag. */
int config_make_whole(apf_params *params, diagnostics *diag);
/* The start-position check of robot i (name; line: its line in a robots file or list) at
 * q (free space; q[2] its z in 3-D), as the load makes it: the first 20 outside are reported, all counted in
 * *outside; then the total (if more than 20). */
void config_check_start_position(const apf_params *params, const char *source, long i, const char *name, int line,
                                 const double *q, long *outside, diagnostics *diag);
void config_check_outside_total(const char *source, long outside, diagnostics *diag);

/* The shortest decimal that reads back to x, always with a '.' or an exponent so that
 * libconfig reads it as a float (run.cfg, robots.dat, edges.dat). */
void config_format_double(double x, char *buffer, size_t size);

/* A short account of what a libconfig setting holds ("2.5", "a list of 3", ...), for the
 * "got ..." of messages; also for files read with libconfig above this layer (sweeps). */
struct config_setting_t;
void config_describe_value(const struct config_setting_t *setting, char *buffer, size_t size);

#endif

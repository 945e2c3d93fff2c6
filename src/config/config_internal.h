/* What the three parts of the configuration layer share (not a public header):
 * config_read.c fills apf_params and records which keys were given where;
 * config_check.c checks across keys and resolves robots and edges (on apf_params only);
 * config_write.c writes run.cfg, --help and the generated robots and edges. */
#ifndef APFSIM_CONFIG_INTERNAL_H
#define APFSIM_CONFIG_INTERNAL_H

#include "base/diagnostics.h"
#include "base/params.h"
#include "config/settings.h"

#include <stdbool.h>

enum { CONFIG_KEY_MAX = 256 };

/* Per spec of the table (indexed by settings_index): whether the file or --set gave the
 * key, its line (0: --set), and whether the group holding it (potential.workspace for
 * potential.workspace.radius) was given, even empty. Keys of list items are not recorded
 * here (each item has its own bookkeeping while it is read). */
typedef struct config_given {
    bool *given;
    int *line;
    bool *group_given;
    int read_errors; /* problems found while reading: generators do not run on them */
} config_given;

/* Checks across keys, generates the robots and the edges, checks them. Returns the number
 * of problems added to diag. */
int config_check(apf_params *params, const config_given *given, const char *source, diagnostics *diag);

#endif

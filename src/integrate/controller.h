/* A controller plugin (control.law = "plugin"; include/apfsim/controller.h, docs/api.md):
 * the shared object loaded on this rank (dlopen) or a table of functions handed in by a
 * program (the library's apf_open_options.controller, the Python callback), its context
 * and the state view it is handed at each right-hand-side evaluation. Owned by the
 * dynamics (dynamics_set_controller). */
#ifndef APFSIM_CONTROLLER_INTERNAL_H
#define APFSIM_CONTROLLER_INTERNAL_H

#include "apfsim/controller.h"
#include "base/diagnostics.h"
#include "base/params.h"
#include "model/formation.h"
#include "model/potential.h"

/* What the plugin sees of the rank's robots and what its helpers need: the dynamics'
 * arrays, lent (no copy; they live as long as the run). */
typedef struct controller_share {
    const potential *pot;
    const double *goal;       /* dimension n_owned: the owned robots' goals, or NULL: pot->target */
    int n_owned, n_local, offset; /* as in the partition */
    const apf_index *global;  /* n_local global indices */
    const double *mass;       /* n_owned */
    const formation_part *part; /* the rank's edges */
    int dimension;              /* simulation.dimension: 2 or 3 (states of 2 dimension doubles a robot) */
} controller_share;

typedef struct controller {
    apf_controller_plugin fn;      /* the plugin's functions */
    void *handle;                  /* dlopen's, or NULL for a table handed in */
    apf_controller_context ctx;    /* handed to every call */
    apf_controller_state state;    /* the view compute gets: the dynamics' arrays, no copy */
    const apf_plugin_settings *settings; /* control.plugin_settings (the run's params) */
    controller_share share;        /* the potential and the owned robots' goals, for the helpers */
    char path[APF_PATH_MAX];       /* the plugin as resolved */
    char settings_key[64];         /* "control.plugin_settings", for the helpers' messages */
    bool initialized;              /* init returned 0: destroy is due */
    bool reported;                 /* a failed compute was reported on this rank */
} controller;

/* The plugin of params (control.plugin, relative to the config file's directory), or the
 * table given (non-NULL: no file is loaded), initialized for the share's owned robots. Returns
 * the controller, or NULL with the reason in diag ("FILE:LINE: control.plugin: PATH: ...":
 * no such file, a missing symbol, another ABI version, a failing init). Local: the caller
 * agrees over the ranks. */
controller *controller_open(const apf_params *params, const apf_controller_plugin *given,
                            const controller_share *share, int rank, int n_ranks, diagnostics *diag);
/* The controls u (dimension per owned robot) at the local states (2 dimension per local robot) at time t.
 * Returns 0, or -1 when the plugin failed: u is then NaN (the time loop's finiteness check
 * stops the run) and the plugin's message is printed once on this rank. */
int controller_compute(controller *c, const double *states, double t, double *u);
/* destroy (when init succeeded), dlclose, free. NULL: nothing. */
void controller_destroy(controller *c);

#endif

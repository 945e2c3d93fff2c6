/* apfsim's controller plugin ABI (docs/api.md, "Controller plugins").
 *
 * A controller replaces the built-in control law u_i = -k_f grad phi(q_i) of
 * docs/model.md: with control.law = "plugin" and control.plugin = "path/to/lib.so" the
 * run loads the shared object on every rank and, at every evaluation of the right-hand
 * side (each RK4 stage, each ARKode right-hand side), asks it for the control u of each
 * robot the rank owns. The equations stay those of the model:
 *     dq_i/dt = v_i,   m_i dv_i/dt = u_i - c v_i - f_i
 * (c = control.damping, f_i the formation's springs and dampers, computed by apfsim),
 * in the plane or in R^3 (ctx->dimension: 2 or 3; ABI version 2).
 *
 * This header is all a plugin needs: it includes only <stdint.h>, and everything of
 * apfsim a plugin may call (the potential's gradient, its settings) is a function pointer
 * of the context it is handed, so
 *     cc -shared -fPIC -I PREFIX/include gradient.c -o gradient.so
 * builds one (examples/controllers/gradient.c), with no link against libapfsim.
 *
 * A plugin exports four functions with C linkage (declared below):
 *     int  apf_controller_abi_version(void);    return APF_CONTROLLER_ABI_VERSION
 *     int  apf_controller_init(apf_controller_context *ctx);
 *     int  apf_controller_compute(apf_controller_context *ctx, const apf_controller_state *state, double *u);
 *     void apf_controller_destroy(apf_controller_context *ctx);
 * init and compute return 0, or nonzero with a message in ctx->message: the run stops
 * with it (init: before any step, on every rank; compute: at that step).
 *
 * Versioning: APF_CONTROLLER_ABI_VERSION is raised whenever a struct below changes its
 * layout or a call its meaning; fields are only ever appended. apfsim refuses a plugin
 * whose apf_controller_abi_version() is not one it runs (rebuild the plugin against the
 * installed header). Version 2 appended apf_controller_context.dimension (3-D runs); a
 * plugin of version 1 still runs in the plane (what it reads of the context is as it
 * was), and is refused in 3-D, whose states it would read as the plane's.
 *
 * Ranks and threads: every rank of the run loads its own copy of the plugin and calls
 * init, compute and destroy on one thread; ranks never share a context. A plugin must
 * not call MPI (compute is called between apfsim's exchanges); whatever it needs of other
 * robots is in the state: the owned robots and their formation neighbours (the ghosts).
 * For the same result on any number of ranks, u_i must depend only on robot i's own state,
 * its neighbours' and the time, not on which rank owns it. */
#ifndef APFSIM_CONTROLLER_H
#define APFSIM_CONTROLLER_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define APF_CONTROLLER_ABI_VERSION 2
/* the oldest version apfsim still runs (in the plane only) */
#define APF_CONTROLLER_ABI_OLDEST 1

/* A formation edge (i, j) of the rank's part: local indices into the state's arrays,
 * its rest length d_ij. The gains k_s, k_d are the state's stiffness and damping. */
typedef struct apf_controller_edge {
    int i, j;
    double rest_length;
} apf_controller_edge;

/* What compute sees: the rank's local robots, owned ones and ghosts. Local index k runs
 * over [0, n_local); the owned robots are k = owned_offset + l for l in [0, n_owned), in
 * increasing global index, and u[2 l], u[2 l + 1] is owned robot l's control (in 3-D,
 * ctx->dimension = 3: u[3 l], u[3 l + 1], u[3 l + 2]). Read only; the pointers are valid
 * during the call only. */
typedef struct apf_controller_state {
    double time;          /* t of this evaluation (an RK4 stage: t_n + c_s h) */
    int n_owned;          /* robots this rank integrates */
    int n_local;          /* owned robots + ghosts */
    int owned_offset;     /* local index of owned robot 0 */
    const int64_t *global; /* n_local: each local robot's global index (0-based, configuration order) */
    const double *states; /* 4 n_local: x, y, vx, vy of each local robot (3-D: 6 n_local, x, y, z, vx, vy, vz) */
    const double *mass;   /* n_owned: the owned robots' masses */
    int n_edges;          /* the rank's formation edges: every edge with an owned end */
    const apf_controller_edge *edges; /* n_edges */
    double stiffness;     /* k_s of every edge (formation.stiffness) */
    double damping;       /* k_d of every edge (formation.damping) */
} apf_controller_state;

typedef struct apf_controller_context apf_controller_context;

/* The settings helpers' results. */
enum {
    APF_CONTROLLER_FOUND = 0,   /* the value is stored */
    APF_CONTROLLER_ABSENT = 1,  /* control.plugin_settings has no such key: *value untouched (a default stays) */
    APF_CONTROLLER_WRONG = -1   /* the key holds another type: ctx->message says so, with file, line and key */
};

/* Handed to every call; filled by apfsim before init. */
struct apf_controller_context {
    int abi_version;        /* the host's APF_CONTROLLER_ABI_VERSION */
    void *user;             /* the plugin's own: set it in init, free it in destroy */
    const char *plugin;     /* the plugin's path as resolved (the Python callback: "<python>") */
    int rank, n_ranks;      /* this rank in the run, and the run's ranks */
    int64_t n_robots;       /* robots in the whole run */
    double gain;            /* control.gain (k_f) */
    double friction;        /* control.damping (c): apfsim applies -c v itself */
    double t_start, t_end, step; /* the run's interval and its fixed step h */
    const char *settings_file; /* the configuration file, for messages */
    int settings_line;      /* the line of control.plugin_settings (0: not given) */
    /* control.plugin_settings = { name = value; ... }: the value of name, converted.
     * get_double takes integers too; get_vector takes a list or array of numbers and stores
     * up to capacity of them, *count the number given (more than capacity: WRONG). */
    int (*get_double)(apf_controller_context *ctx, const char *name, double *value);
    int (*get_int)(apf_controller_context *ctx, const char *name, long *value);
    int (*get_string)(apf_controller_context *ctx, const char *name, const char **value);
    int (*get_vector)(apf_controller_context *ctx, const char *name, double *values, int capacity, int *count);
    /* The potential of docs/model.md for owned robot l (its own goal), at any point q:
     * grad phi(q) (potential.gradient: analytic or central differences), and phi(q), q
     * and grad of `dimension` components (2; 3-D: 3). gradient returns 0, or -1 for an l
     * outside [0, n_owned). */
    int (*gradient)(const apf_controller_context *ctx, int l, const double *q, double *grad);
    double (*potential)(const apf_controller_context *ctx, int l, const double *q);
    char message[1024];     /* the plugin's error message when init or compute fails */
    void *host;             /* apfsim's own: do not touch */
    /* version 2: */
    int dimension;          /* simulation.dimension: 2, or 3 (states of 6 doubles, u and q of 3) */
};

/* A controller as a table of functions: what apfsim makes of a plugin's four symbols,
 * and what a program hands to the library directly (apf_open_options.controller; the
 * Python package's callback), with the initial ctx->user. */
typedef struct apf_controller_plugin {
    int abi_version; /* APF_CONTROLLER_ABI_VERSION of the code behind the functions */
    int (*init)(apf_controller_context *ctx);
    int (*compute)(apf_controller_context *ctx, const apf_controller_state *state, double *u);
    void (*destroy)(apf_controller_context *ctx);
    void *user;
} apf_controller_plugin;

/* The symbols a plugin exports (defined by the plugin, not by apfsim). */
int apf_controller_abi_version(void);
int apf_controller_init(apf_controller_context *ctx);
int apf_controller_compute(apf_controller_context *ctx, const apf_controller_state *state, double *u);
void apf_controller_destroy(apf_controller_context *ctx);

#ifdef __cplusplus
}
#endif

#endif

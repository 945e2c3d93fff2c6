/* The resolved parameters of one run: what the configuration file, the defaults and the
 * command line amount to. Filled by config.c through the settings table (settings.c);
 * read by every other module. Units are the user's (consistent) units. */
#ifndef APFSIM_PARAMS_H
#define APFSIM_PARAMS_H

#include <stdbool.h>

enum { APF_NAME_MAX = 64, APF_PATH_MAX = 4096 };

typedef enum { INTEGRATOR_RK4, INTEGRATOR_ARKODE } integrator_kind;
typedef enum { COUPLING_STAGE, COUPLING_STEP } coupling_kind;
typedef enum { POTENTIAL_QUADRATIC, POTENTIAL_NAVIGATION } potential_kind;
typedef enum { GRADIENT_ANALYTIC, GRADIENT_CENTRAL, GRADIENT_PROBE } gradient_kind;
typedef enum { LAW_GRADIENT, LAW_NORMALIZED } law_kind;
typedef enum { OUTPUT_TEXT, OUTPUT_NONE } output_format_kind;
typedef enum { EXCHANGE_AUTO, EXCHANGE_ALLGATHER, EXCHANGE_NEIGHBOR } exchange_kind;
typedef enum { STABILITY_WARN, STABILITY_REFUSE, STABILITY_IGNORE } stability_kind;

/* A disc: an obstacle, or the workspace. */
typedef struct apf_disc {
    double center[2];
    double radius;
} apf_disc;

typedef struct apf_robot {
    char name[APF_NAME_MAX]; /* unique; names the output file Robot<name>.dat */
    double position[2];      /* at t_start */
    double velocity[2];      /* at t_start */
    double mass;             /* > 0 */
    int line;                /* line of its group in the config file, for messages */
} apf_robot;

typedef struct apf_params {
    char config_path[APF_PATH_MAX]; /* the file the run was read from */

    /* simulation */
    double t_start, t_end;
    long steps;     /* fixed steps over [t_start, t_end] */
    double dt;      /* as given; the step used is (t_end - t_start) / steps */
    int integrator; /* integrator_kind */
    int coupling;   /* coupling_kind */
    char output_dir[APF_PATH_MAX];
    long output_every; /* write a row every this many steps (and at t_end) */
    int output_format; /* output_format_kind */
    int exchange;      /* exchange_kind: how ranks share robot states */
    int stability;     /* stability_kind: what a step above the stability limit does */

    /* potential */
    int potential_type; /* potential_kind */
    double target[2];
    double kappa; /* navigation function exponent, > 0 */
    bool has_workspace;
    apf_disc workspace;
    int n_obstacles;
    apf_disc *obstacles;   /* n_obstacles, owned */
    int gradient;          /* gradient_kind */
    double central_step;   /* central differences: step in x and y */
    double probe_radius;   /* probe: radius delta */
    long probe_directions; /* probe: number of directions D */

    /* control */
    int law;        /* law_kind */
    double gain;    /* k_f */
    double damping; /* c: viscous friction of each robot */

    /* formation */
    double stiffness;         /* k_s */
    double formation_damping; /* k_d */
    bool edges_complete;      /* "complete": every pair i < j */
    int n_edges;
    int (*edges)[2];    /* n_edges robot index pairs, owned */
    bool rest_initial;  /* rest lengths = initial edge lengths */
    double rest_length; /* otherwise, one rest length for every edge */

    /* robots */
    int n_robots;
    apf_robot *robots; /* n_robots, owned */

    /* arkode (simulation.integrator = "arkode") */
    char arkode_method[APF_NAME_MAX];
    bool arkode_adaptive;
    double arkode_rtol, arkode_atol;
    long arkode_max_steps;
    bool arkode_imex;
} apf_params;

void params_destroy(apf_params *params);

/* The fixed step h = (t_end - t_start) / steps and the time of step n, computed so that
 * time is never accumulated. */
double params_step(const apf_params *params);
double params_time(const apf_params *params, long n);

#endif

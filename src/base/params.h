/* The resolved parameters of one run: what the configuration file, the defaults and the
 * command line amount to. Filled by config/config_read.c through the settings table (settings.c);
 * read by every other module. Units are the user's (consistent) units. */
#ifndef APFSIM_PARAMS_H
#define APFSIM_PARAMS_H

#include <stdbool.h>
#include <inttypes.h> /* apf_index, printed with PRId64 */

enum { APF_NAME_MAX = 64, APF_PATH_MAX = 4096 };

/* A global robot or edge index, or a count of them over the whole run (LAMMPS' tagint and
 * bigint): 64 bits, since a spread swarm's edges pass 2^31 long before its robots do (4 x
 * 10^9 edges at 10^9 robots). Indices into one rank's arrays (its owned robots and ghosts,
 * its formation part: formation_edge) stay int, checked at setup; so do whole swarms'. */
typedef int64_t apf_index;

/* Sizes apfsim refuses beyond. A spread swarm (each rank makes its share): 10^12 robots,
 * under the 2^40 = 1.1 x 10^12 cells of the Hilbert grid (partition.c: an even swarm keeps
 * about a robot a cell), and 10^13 edges; both far under 2^53, below which the setup's
 * sample sort carries keys and indices exactly in doubles, and every product of them (4 N
 * state entries, 32 N checkpoint bytes, a robots.dat or edges.dat offset) fits in 64
 * bits. */
#ifndef APF_ROBOTS_MAX /* the fuzz build lowers it: a generated swarm there must stay quick */
#define APF_ROBOTS_MAX ((apf_index)1000000000000) /* 10^12 robots */
#endif
#define APF_EDGES_MAX ((apf_index)10000000000000) /* 10^13 edges */
/* A whole swarm (held by every rank: robot lists, "complete", Delaunay, allgather, files
 * and layouts below APF_SPREAD_MIN_ROBOTS) is indexed in int: up to 10^8 robots and 10^9
 * edges (2 E fits an int: the incidence lists). */
#define APF_WHOLE_ROBOTS_MAX (APF_ROBOTS_MAX < 100000000 ? APF_ROBOTS_MAX : (apf_index)100000000)
#define APF_WHOLE_EDGES_MAX ((apf_index)1000000000)
#define APF_COMPLETE_EDGES_MAX ((apf_index)10000000)  /* "complete": 10^7 edges, N <= 4472 */
/* From this many robots, a grid, polygon, random or file layout with radius or nearest
 * edges and a ghosted exchange is spread: each rank makes its own share (parallel/spread.c;
 * a file's rows are counted up to this many at load). Below it (and for lists,
 * "complete", Delaunay, allgather) every rank holds the whole swarm, which is small or
 * must be whole to be made. */
#define APF_SPREAD_MIN_ROBOTS 65L
/* Delaunay edges are made from the whole swarm (Qhull), on every rank: up to this many. */
#define APF_DELAUNAY_MAX_ROBOTS 1000000L

typedef enum { INTEGRATOR_RK4, INTEGRATOR_ARKODE } integrator_kind;
typedef enum { COUPLING_STAGE, COUPLING_STEP } coupling_kind;
typedef enum { POTENTIAL_QUADRATIC, POTENTIAL_NAVIGATION } potential_kind;
typedef enum { GRADIENT_ANALYTIC, GRADIENT_CENTRAL, GRADIENT_PROBE } gradient_kind;
typedef enum { LAW_GRADIENT, LAW_NORMALIZED, LAW_PLUGIN } law_kind;
typedef enum { OUTPUT_TEXT, OUTPUT_NONE, OUTPUT_HDF5 } output_format_kind;
typedef enum { EXCHANGE_AUTO, EXCHANGE_ALLGATHER, EXCHANGE_NEIGHBOR } exchange_kind;
typedef enum { STABILITY_WARN, STABILITY_REFUSE, STABILITY_IGNORE } stability_kind;
typedef enum { LAYOUT_GRID, LAYOUT_POLYGON, LAYOUT_RANDOM, LAYOUT_FILE } layout_kind;
/* The random layout's region: the ball (2-D: the disc) or, in 3-D, the cube around it. */
typedef enum { REGION_BALL, REGION_BOX } layout_region;
typedef enum { GRAPH_RADIUS, GRAPH_NEAREST, GRAPH_DELAUNAY } graph_kind;
typedef enum { EDGES_COMPLETE, EDGES_LIST, EDGES_GENERATED } edges_kind;
/* simulation.contact: auto resolves to stop when some body_radius > 0, else ignore
 * (params_contact_mode). */
typedef enum { CONTACT_AUTO, CONTACT_STOP, CONTACT_COUNT, CONTACT_IGNORE } contact_kind;
/* control.safety.type: no filter, or the barrier certificate's QP (docs/model.md). */
typedef enum { SAFETY_NONE, SAFETY_BARRIER } safety_kind;
/* control.safety.deadlock: the nominal acceleration as given, or turned to the right of the
 * robots ahead (integrate/safety_filter.c; docs/model.md, "Deadlocks"). */
typedef enum { SAFETY_DEADLOCK_NONE, SAFETY_DEADLOCK_RIGHT_HAND } safety_deadlock_kind;
/* robots[i].model / robots.model (docs/model.md, "Robot models"): today's point masses, or
 * the kinematic single integrator and unicycle. */
typedef enum { MODEL_DOUBLE_INTEGRATOR, MODEL_SINGLE_INTEGRATOR, MODEL_UNICYCLE } robot_model_kind;

/* A robot's model and its keys (robot keys: per robot in lists, once in layouts). The
 * unicycle's keys mean nothing to the other models. */
typedef struct apf_model_keys {
    int model;             /* robot_model_kind */
    double lookahead;      /* unicycle: l > 0, the look-ahead point p = q + l (cos theta, sin theta) */
    double heading;        /* unicycle: theta at t_start, radians */
    double max_speed;      /* unicycle: |v| <= this (unlimited_speed: no limit) */
    double max_turn_rate;  /* unicycle: |omega| <= this (unlimited_turn: no limit) */
    bool unlimited_speed, unlimited_turn;
    /* a list item's keys as given (run.cfg writes a robot's model keys only then, so that a
     * list without them reads as it did before the models) */
    bool given_model, given_lookahead, given_heading, given_speed, given_turn;
} apf_model_keys;

/* The head of a group a setting may take instead of a list (robots = { layout = ...; },
 * formation.edges = { type = ...; }): whether it was given, and where. */
typedef struct apf_group_head {
    bool given; /* the setting was given as this group */
    int line;   /* its line in the config file */
} apf_group_head;

/* robots = { layout = ...; }: the generator of the robots (layout.c). */
typedef struct apf_layout {
    apf_group_head head;
    int kind;                /* layout_kind */
    long rows, cols;         /* grid */
    long layers;             /* grid, 3-D: layers of rows x cols, spacing apart in z (1 in 2-D) */
    double spacing;          /* grid: distance of neighbouring rows and columns */
    double origin[3];        /* grid: robot r0 (z: 3-D runs) */
    long count;              /* polygon, random: number of robots */
    double radius;           /* polygon: circumradius; random: disc radius */
    double center[3];        /* polygon, random (z: 3-D runs) */
    double angle;            /* polygon: angle of vertex 0, radians */
    double min_separation;   /* random: least distance between two robots */
    int region;              /* random: layout_region (box: 3-D runs) */
    long seed;               /* random: seed of the generator (xoshiro256**) */
    char path[APF_PATH_MAX]; /* file: CSV, relative to the config file */
    double velocity[3];      /* every robot's initial velocity (file: unless a column; z: 3-D runs) */
    double mass;             /* every robot's mass (file: unless a column) */
    double body_radius;      /* every robot's body radius (robots.body_radius), >= 0 */
    /* per-robot goals: robot i's goal is potential.target + (its layout position - the
     * layout's centre) (params_robot_goal; grid, polygon, random) */
    bool target_offset;
    apf_model_keys model; /* every robot's model (robots.model, robots.lookahead, ...) */
} apf_layout;

/* formation.edges = { type = ...; }: the generator of the edges (graph.c). */
typedef struct apf_graph {
    apf_group_head head;
    int kind;      /* graph_kind */
    double radius; /* radius: pairs closer than this at t_start */
    long k;        /* nearest: each robot's k nearest */
} apf_graph;

/* formation.edges given as name pairs, resolved to indices once the robots are known. */
typedef struct apf_edge_names {
    char a[APF_NAME_MAX], b[APF_NAME_MAX];
    int line;
} apf_edge_names;

/* control.plugin_settings = { name = value; ... }: the plugin's own keys, passed through
 * unread by apfsim (numbers, integers, booleans, strings, lists of numbers), for the
 * plugin's helpers (integrate/controller.c). */
enum { APF_PLUGIN_SETTINGS_MAX = 32, APF_PLUGIN_VECTOR_MAX = 16, APF_PLUGIN_TEXT_MAX = 256 };
typedef enum { PLUGIN_VALUE_FLOAT, PLUGIN_VALUE_INT, PLUGIN_VALUE_BOOL, PLUGIN_VALUE_STRING,
               PLUGIN_VALUE_VECTOR } plugin_value_kind;
typedef struct apf_plugin_setting {
    char name[APF_NAME_MAX];
    int kind;                              /* plugin_value_kind */
    int line;                              /* in the config file (0: --set) */
    long integer;                          /* INT, BOOL */
    int count;                             /* VECTOR: numbers given */
    double number[APF_PLUGIN_VECTOR_MAX];  /* FLOAT: number[0]; VECTOR: count of them */
    char text[APF_PLUGIN_TEXT_MAX];        /* STRING */
} apf_plugin_setting;
typedef struct apf_plugin_settings {
    int line;  /* of the group (0: not given) */
    int count;
    apf_plugin_setting item[APF_PLUGIN_SETTINGS_MAX];
} apf_plugin_settings;

/* A disc: an obstacle, or the workspace (a ball in a 3-D run: center[2] is its z, 0 in 2-D). */
typedef struct apf_disc {
    double center[3];
    double radius;
} apf_disc;

typedef struct apf_robot {
    char name[APF_NAME_MAX]; /* unique; names the output file Robot<name>.dat */
    double position[2];      /* at t_start */
    double velocity[2];      /* at t_start */
    double mass;             /* > 0 */
    double body_radius;      /* >= 0: the robot is a disc of this radius (0: a point) */
    int line;                /* line of its group in the config file, for messages */
    /* per-robot goal (robots[i].target): q_T,i; potential.target when not given */
    double target[2];
    bool has_target; /* target was given */
    apf_model_keys model; /* robots[i].model, robots[i].lookahead, ... */
} apf_robot;

/* The third components of a list robot's vectors in a 3-D run (simulation.dimension = 3),
 * apart from apf_robot so that a 2-D swarm's robots take no byte more: params->robots_z,
 * one per robot, or NULL (every z 0). */
typedef struct apf_robot_z {
    double position, velocity, target;
} apf_robot_z;

/* The names and masses of this rank's owned robots of a spread file layout (from the
 * file, set at setup by parallel/spread.c), by global index ascending; every other swarm
 * has none (params->robots holds them, or they are computed). Owned by the params. */
typedef struct apf_owned_robots {
    long count;
    apf_index *index;
    char (*name)[APF_NAME_MAX];
    double *mass;
} apf_owned_robots;

typedef struct apf_params {
    char config_path[APF_PATH_MAX]; /* the file the run was read from */

    /* simulation */
    int dimension; /* 2 or 3 (simulation.dimension): the space the robots move in */
    double t_start, t_end;
    long steps;     /* fixed steps over [t_start, t_end] */
    double dt;      /* as given; the step used is (t_end - t_start) / steps */
    int integrator; /* integrator_kind */
    int coupling;   /* coupling_kind */
    char output_dir[APF_PATH_MAX];
    long output_every; /* write a row every this many steps (and at t_end) */
    long checkpoint_every; /* write DIR/checkpoint.bin every this many steps (0: at clean stops only) */
    int output_format; /* output_format_kind */
    bool diagnostics;  /* DIR/diagnostics.dat and the energy budget, with any output_format */
    int exchange;      /* exchange_kind: how ranks share robot states */
    int stability;     /* stability_kind: what a step above the stability limit does */
    /* robot-robot contact (run/duty_contact.c, docs/model.md "Bodies and contact") */
    int contact;         /* contact_kind as given (params_contact_mode resolves auto) */
    double contact_skin; /* the search's skin (0: the largest body radius) */

    /* potential */
    int potential_type; /* potential_kind */
    double target[3];   /* z: 3-D runs */
    double kappa; /* navigation function exponent, > 0 */
    bool has_workspace;
    apf_disc workspace;
    apf_index n_obstacles; /* a list's count, as every list's (settings.c) */
    apf_disc *obstacles;   /* n_obstacles, owned */
    int gradient;          /* gradient_kind */
    double central_step;   /* central differences: step in x and y */
    double probe_radius;   /* probe: radius delta */
    long probe_directions; /* probe: number of directions D */

    /* control */
    int law;        /* law_kind */
    double gain;    /* k_f */
    double damping; /* c: viscous friction of each robot */
    /* control.max_acceleration: |a_i| <= alpha for the commanded a_i = (u_i - f_i) / m_i
     * (Euclidean norm; docs/model.md, "Actuator limits"); "none" (the default): no limit */
    double max_acceleration;  /* alpha > 0 when limited */
    bool unlimited_acceleration; /* "none": the word was given (or defaulted) */
    /* control.law = "plugin" (integrate/controller.c, include/apfsim/controller.h) */
    char plugin[APF_PATH_MAX];           /* control.plugin as given: relative to the config file's directory */
    int plugin_line;                     /* its line, for messages */
    bool has_plugin;                     /* law is "plugin": run.cfg writes the plugin's keys */
    apf_plugin_settings plugin_settings; /* control.plugin_settings */
    /* control.safety (docs/model.md, "Safety filter"): the barrier filter of every
     * right-hand-side evaluation (integrate/safety_filter.c); absent: "none" */
    bool has_safety;              /* the group was given */
    int safety_type;              /* safety_kind */
    double safety_distance;       /* D_s, when given */
    bool safety_distance_bodies;  /* "bodies": D_s = r_i + r_j of each pair (obstacles: rho_k + r_i) */
    double safety_gamma;          /* gamma > 0: h_dot >= -gamma h^3 */
    double safety_range;          /* robots closer than this (centre to centre) give rows */
    int safety_deadlock;          /* safety_deadlock_kind */
    double safety_deflection;     /* "right_hand": the largest turn of the nominal acceleration, radians */

    /* formation */
    double stiffness;         /* k_s */
    double formation_damping; /* k_d */
    int edges_kind;           /* edges_kind: "complete", a list of names, or a generator */
    bool edges_complete;      /* edges_kind == EDGES_COMPLETE: every pair i < j */
    apf_graph graph;          /* edges_kind == EDGES_GENERATED */
    int n_edge_names;
    apf_edge_names *edge_names; /* EDGES_LIST as read; owned, freed once resolved */
    int edges_line;             /* line of formation.edges, for messages */
    apf_index n_edges;
    int (*edges)[2];    /* n_edges robot index pairs (a whole swarm's), owned; generated and complete graphs
                           in sorted (i, j), i < j, order, lists in the order given */
    bool rest_initial;  /* rest lengths = initial edge lengths */
    double rest_length; /* otherwise, one rest length for every edge */

    /* robots */
    apf_layout layout; /* robots given as a generator group (layout.head.given) */
    int robots_line;   /* line of robots, for messages */
    apf_index n_robots;
    apf_robot *robots; /* n_robots, owned: as listed or as generated, in index order; NULL
                          when spread */
    apf_robot_z *robots_z; /* a list's z components (3-D, when some was given), n_robots, owned; or NULL */
    /* the swarm is spread (APF_SPREAD_MIN_ROBOTS): robots and edges stay NULL here, each
     * rank makes its share at setup (parallel/spread.c); n_robots is the layout's count,
     * n_edges the run's once made; config_make_whole makes them here instead. A spread
     * file layout's n_robots is 0 until the ranks have counted its rows (spread_read_file) */
    bool spread;
    apf_owned_robots owned; /* a spread file layout's: this rank's robots' names and masses */
    /* start = { offset; rotation; }: every robot's initial position is turned by
     * start_rotation (radians, about the robots' centroid), then moved by start_offset
     * (config_check.c, once the robots are made); both zero: left as they are */
    double start_offset[3]; /* z: 3-D runs */
    double start_rotation;

    /* arkode (simulation.integrator = "arkode") */
    char arkode_method[APF_NAME_MAX];
    bool arkode_adaptive;
    double arkode_rtol, arkode_atol;
    long arkode_max_steps;
    bool arkode_imex;
} apf_params;

void params_destroy(apf_params *params);
/* Robot k's name (buffer holds the computed r<k> of a spread grid or polygon) and mass.
 * A spread file layout's robots are known to their owners only: NULL and NaN elsewhere
 * (params_names_on_owners; the summary fetches them from the owner). */
const char *params_robot_name(const apf_params *params, apf_index k, char buffer[APF_NAME_MAX]);
double params_robot_mass(const apf_params *params, apf_index k);
/* Per-robot goals (docs/model.md, "Per-robot goals"): whether any robot has a goal of its
 * own (robots[i].target in a list, robots.target_offset in a layout; the same answer on
 * every rank), and robot k's goal q_T,k from its position q0 at t_start (as the run
 * starts it, start.offset applied): potential.target when it has none of its own. */
bool params_has_goals(const apf_params *params);
void params_robot_goal(const apf_params *params, apf_index k, const double q0[2], double goal[2]);
/* The centre of a layout (grid: the middle of its rows and columns; polygon, random: its
 * center), moved by start.offset: the point the robots' goal offsets are taken from. */
void params_layout_centre(const apf_params *params, double centre[2]);
/* Whether robot names and masses are on their owners only (a spread file layout): the
 * same answer on every rank. */
bool params_names_on_owners(const apf_params *params);
/* Robot k's body radius (a list's, or the layout's for every robot), and the largest over
 * the swarm (a whole swarm's loop over its robots; a spread swarm's layout radius). */
double params_robot_radius(const apf_params *params, apf_index k);
/* Whether every robot has the same body radius (a layout's): then *radius is it, and a
 * per-robot array of radii is not needed. */
bool params_uniform_radius(const apf_params *params, double *radius);
double params_body_radius_max(const apf_params *params);
/* Whether the safety filter is on (control.safety.type = "barrier"). */
bool params_safety_on(const apf_params *params);
/* simulation.contact resolved: auto is stop when some body radius > 0, else ignore. */
int params_contact_mode(const apf_params *params);
/* The contact search's skin: simulation.contact_skin, or the largest body radius. */
double params_contact_skin(const apf_params *params);
/* Robot k's model keys (a list's, or the layout's for every robot), and the run's model:
 * every robot's (config_check refuses a list of mixed models). */
const apf_model_keys *params_robot_model(const apf_params *params, apf_index k);
int params_model(const apf_params *params);
/* The hash of a robot name (FNV-1a): the names' tables, the spread duplicate check. */
uint64_t params_name_hash(const char *name);
/* Robot names are letters, digits, '_', '-', '.' (they name files). */
bool params_name_is_safe(const char *name);

/* A list robot k's z components (3-D runs; all 0 without robots_z). */
apf_robot_z params_robot_z(const apf_params *params, apf_index k);

/* The fixed step h = (t_end - t_start) / steps and the time of step n, computed so that
 * time is never accumulated. */
double params_step(const apf_params *params);
double params_time(const apf_params *params, long n);

#endif

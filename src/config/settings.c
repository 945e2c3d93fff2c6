/* The settings table (see settings.h). The order of the table is the order of --help and
 * of the resolved configuration; keys of one group stay together, and the keys of a list
 * item or of a generator group follow the SCOPE_RUN keys. */
#include "config/settings.h"

#include "base/params.h"

#include <stdio.h>
#include <string.h>

#define RUN(field) offsetof(apf_params, field)
#define ROBOT(field) offsetof(apf_robot, field)
#define ROBOT_Z(field) offsetof(apf_robot_z, field)
#define DISC(field) offsetof(apf_disc, field)
#define LAYOUT(field) offsetof(apf_layout, field)
#define GRAPH(field) offsetof(apf_graph, field)
#define ANY SETTING_NO_MIN /* for entries written positionally */

const setting_spec settings_table[] = {
    {.key = "simulation.dimension", .type = SETTING_INT, .scope = SCOPE_RUN, .default_value = "2", .min = 2,
     .max = 3, .offset = RUN(dimension),
     .meaning = "2 or 3: the space the robots move in; in 3-D every vector takes [x, y, z] (docs/model.md, \"3-D\")"},
    {.key = "simulation.t_start", .type = SETTING_FLOAT, .scope = SCOPE_RUN, .default_value = "0.0",
     .min = SETTING_NO_MIN, .offset = RUN(t_start), .meaning = "start time"},
    {.key = "simulation.t_end", .type = SETTING_FLOAT, .scope = SCOPE_RUN, .need = SETTING_REQUIRED,
     .min = SETTING_NO_MIN, .offset = RUN(t_end), .meaning = "end time, > t_start"},
    {.key = "simulation.steps", .type = SETTING_INT, .scope = SCOPE_RUN, .need = SETTING_NO_DEFAULT, .min = 1,
     .offset = RUN(steps), .exclusive_with = "simulation.dt",
     .meaning = "number of fixed steps over [t_start, t_end] (give steps or dt)"},
    {.key = "simulation.dt", .type = SETTING_FLOAT, .scope = SCOPE_RUN, .need = SETTING_NO_DEFAULT, .min = 0,
     .min_exclusive = true, .offset = RUN(dt), .exclusive_with = "simulation.steps",
     .meaning = "fixed step; must divide t_end - t_start (give steps or dt)"},
    {.key = "simulation.integrator", .type = SETTING_CHOICE, .scope = SCOPE_RUN, .default_value = "\"rk4\"",
     .min = SETTING_NO_MIN, .choices = "rk4|arkode", .offset = RUN(integrator),
     .meaning = "hand-written classic RK4, or SUNDIALS ARKode"},
    {.key = "simulation.coupling", .type = SETTING_CHOICE, .scope = SCOPE_RUN, .default_value = "\"stage\"",
     .min = SETTING_NO_MIN, .choices = "stage|step", .offset = RUN(coupling),
     .meaning = "stage: robots exchange states at every RK stage; step: the 2005 scheme, forces held over a step"},
    {.key = "simulation.output_dir", .type = SETTING_STRING, .scope = SCOPE_RUN, .default_value = "\"out\"",
     .min = SETTING_NO_MIN, .offset = RUN(output_dir), .size = APF_PATH_MAX,
     .meaning = "directory of the Robot<name>.dat files (-o overrides)"},
    {.key = "simulation.output_every", .type = SETTING_INT, .scope = SCOPE_RUN, .default_value = "1",
     .min = 1,
     .offset = RUN(output_every), .meaning = "write a row every this many steps (t_start and t_end always)"},
    {.key = "simulation.checkpoint_every", .type = SETTING_INT, .scope = SCOPE_RUN, .default_value = "0",
     .min = 0, .offset = RUN(checkpoint_every),
     .meaning = "write DIR/checkpoint.bin every this many steps (0: only at a clean stop); apfsim --restart "
                "continues from it"},
    {.key = "simulation.output_format", .type = SETTING_CHOICE, .scope = SCOPE_RUN,
     .default_value = "\"text\"", .min = SETTING_NO_MIN, .choices = "text|none|hdf5",
     .offset = RUN(output_format),
     .meaning = "text: Robot<name>.dat per robot; hdf5: DIR/trajectory.h5 (parallel HDF5) and its XDMF; none: "
                "no trajectories (benchmarks)"},
    {.key = "simulation.diagnostics", .type = SETTING_BOOL, .scope = SCOPE_RUN, .default_value = "true",
     .min = SETTING_NO_MIN, .offset = RUN(diagnostics),
     .meaning = "DIR/diagnostics.dat and the energy budget (with any output_format, \"none\" too)"},
    {.key = "simulation.exchange", .type = SETTING_CHOICE, .scope = SCOPE_RUN, .default_value = "\"auto\"",
     .min = SETTING_NO_MIN, .choices = "auto|allgather|neighbor", .offset = RUN(exchange),
     .meaning = "allgather: every rank gets every state; neighbor: ghosts of the robots its edges reach; auto: the "
     "cheaper"},
    {.key = "simulation.stability", .type = SETTING_CHOICE, .scope = SCOPE_RUN, .default_value = "\"warn\"",
     .min = SETTING_NO_MIN, .choices = "warn|refuse|ignore", .offset = RUN(stability),
     .meaning = "a step above the estimated stability limit: warn before the first step, refuse to run, or ignore"},
    /* robot-robot contact (run/duty_contact.c; docs/model.md, "Bodies and contact") */
    {.key = "simulation.contact", .type = SETTING_CHOICE, .scope = SCOPE_RUN, .default_value = "\"auto\"",
     .min = SETTING_NO_MIN, .choices = "auto|stop|count|ignore", .offset = RUN(contact),
     .meaning = "two robots' bodies touching (|q_i - q_j| < r_i + r_j): stop the run, count the contacts, or "
     "ignore them; auto: stop when some body_radius > 0, else ignore"},
    {.key = "simulation.contact_skin", .type = SETTING_FLOAT, .scope = SCOPE_RUN, .default_value = "0.0",
     .min = 0, .offset = RUN(contact_skin),
     .meaning = "the contact search's skin: pairs closer than it are watched for the smallest separation, "
     "its lists rebuilt when a robot moved half of it (0: the largest body_radius)"},
    {.key = "potential.type", .type = SETTING_CHOICE, .scope = SCOPE_RUN, .need = SETTING_REQUIRED,
     .min = SETTING_NO_MIN, .choices = "quadratic|navigation", .offset = RUN(potential_type),
     .meaning = "quadratic: |q - target|^2 / 2; navigation: Koditschek-Rimon function"},
    {.key = "potential.target", .type = SETTING_VEC2, .scope = SCOPE_RUN, .default_value = "[0.0, 0.0]",
     .min = SETTING_NO_MIN, .offset = RUN(target), .meaning = "target position q_T"},
    {.key = "potential.kappa", .type = SETTING_FLOAT, .scope = SCOPE_RUN, .default_value = "2.0", .min = 0,
     .min_exclusive = true, .offset = RUN(kappa), .meaning = "navigation function exponent"},
    {.key = "potential.workspace.center", .type = SETTING_VEC2, .scope = SCOPE_RUN,
     .default_value = "[0.0, 0.0]", .min = SETTING_NO_MIN, .offset = RUN(workspace.center),
     .optional_group = true, .presence_offset = RUN(has_workspace),
     .meaning = "workspace disc center (navigation)"},
    {.key = "potential.workspace.radius", .type = SETTING_FLOAT, .scope = SCOPE_RUN, .need = SETTING_REQUIRED,
     .min = 0, .min_exclusive = true, .offset = RUN(workspace.radius), .optional_group = true,
     .presence_offset = RUN(has_workspace),
     .meaning = "workspace disc radius; no workspace group: unbounded"},
    {.key = "potential.obstacles", .type = SETTING_LIST, .scope = SCOPE_RUN, .default_value = "()",
     .min = SETTING_NO_MIN, .offset = RUN(obstacles), .item_scope = SCOPE_OBSTACLE,
     .item_size = sizeof(apf_disc), .count_offset = RUN(n_obstacles),
     .meaning = "obstacle discs ( { center = [x, y]; radius = r; }, ... )"},
    {.key = "potential.gradient", .type = SETTING_CHOICE, .scope = SCOPE_RUN, .default_value = "\"analytic\"",
     .min = SETTING_NO_MIN, .choices = "analytic|central|probe", .offset = RUN(gradient),
     .meaning = "how grad phi is found: exact, central differences, or the 2005 program's direction probe"},
    {.key = "potential.central.step", .type = SETTING_FLOAT, .scope = SCOPE_RUN, .default_value = "1.0e-6",
     .min = 0, .min_exclusive = true, .offset = RUN(central_step), .meaning = "central differences: step"},
    {.key = "potential.probe.radius", .type = SETTING_FLOAT, .scope = SCOPE_RUN, .default_value = "0.1",
     .min = 0, .min_exclusive = true, .offset = RUN(probe_radius),
     .meaning = "probe: radius delta of the probe circle"},
    {.key = "potential.probe.directions", .type = SETTING_INT, .scope = SCOPE_RUN, .default_value = "360",
     .min = 1, .offset = RUN(probe_directions),
     .meaning = "probe: number of directions D, at angles 2 pi m / D"},
    {.key = "control.law", .type = SETTING_CHOICE, .scope = SCOPE_RUN, .default_value = "\"gradient\"",
     .min = SETTING_NO_MIN, .choices = "gradient|normalized|plugin", .offset = RUN(law),
     .meaning = "u = -gain grad phi, or u = -gain grad phi / |grad phi| (the 2005 program's), or u from "
                "control.plugin (include/apfsim/controller.h)"},
    /* controller plugins (issue 25 item 3; integrate/controller.c): written to run.cfg with the
     * plugin law only */
    {.key = "control.plugin", .type = SETTING_STRING, .scope = SCOPE_RUN, .default_value = "\"none\"",
     .min = SETTING_NO_MIN, .offset = RUN(plugin), .size = APF_PATH_MAX, .optional_group = true,
     .presence_offset = RUN(has_plugin),
     .meaning = "control.law = \"plugin\": the controller's shared object, relative to the config file's "
                "directory"},
    {.key = "control.plugin_settings", .type = SETTING_PASSTHROUGH, .scope = SCOPE_RUN, .min = SETTING_NO_MIN,
     .offset = RUN(plugin_settings), .optional_group = true, .presence_offset = RUN(has_plugin),
     .meaning = "the plugin's own keys { name = value; ... }, passed to it unread (numbers, booleans, strings, "
                "lists of numbers; --set control.plugin_settings.NAME=VALUE)"},
    {.key = "control.gain", .type = SETTING_FLOAT, .scope = SCOPE_RUN, .default_value = "1.0", .min = 0,
     .offset = RUN(gain), .meaning = "k_f"},
    {.key = "control.damping", .type = SETTING_FLOAT, .scope = SCOPE_RUN, .default_value = "0.0", .min = 0,
     .offset = RUN(damping), .meaning = "c: viscous friction -c v on each robot"},
    /* actuator limits (issue 23 item 4) */
    {.key = "control.max_acceleration", .type = SETTING_LENGTH, .scope = SCOPE_RUN, .default_value = "\"none\"",
     .min = 0, .min_exclusive = true, .offset = RUN(max_acceleration), .word = "none",
     .flag_offset = RUN(unlimited_acceleration),
     .meaning = "alpha: the commanded acceleration (u_i - f_i) / m_i is scaled down to |a_i| <= alpha "
                "(Euclidean norm), or \"none\": no limit"},
    /* the safety filter (issue 23 item 5; integrate/safety_filter.c, docs/model.md) */
    {.key = "control.safety.type", .type = SETTING_CHOICE, .scope = SCOPE_RUN, .default_value = "\"none\"",
     .min = SETTING_NO_MIN, .choices = "none|barrier", .offset = RUN(safety_type), .optional_group = true,
     .presence_offset = RUN(has_safety),
     .meaning = "barrier: each robot's commanded acceleration replaced at every right-hand-side evaluation by "
                "the closest one that keeps the Wang-Ames-Egerstedt barriers (needs control.max_acceleration); "
                "none: no filter"},
    {.key = "control.safety.distance", .type = SETTING_LENGTH, .scope = SCOPE_RUN, .default_value = "\"bodies\"",
     .min = 0, .min_exclusive = true, .offset = RUN(safety_distance), .word = "bodies",
     .flag_offset = RUN(safety_distance_bodies), .optional_group = true, .presence_offset = RUN(has_safety),
     .meaning = "D_s: the least distance of two robots' centres (>= r_i + r_j), or \"bodies\": r_i + r_j of each pair"},
    {.key = "control.safety.gamma", .type = SETTING_FLOAT, .scope = SCOPE_RUN, .default_value = "1.0", .min = 0,
     .min_exclusive = true, .offset = RUN(safety_gamma), .optional_group = true, .presence_offset = RUN(has_safety),
     .meaning = "gamma: the barrier's rate, dh/dt >= -gamma h^3"},
    {.key = "control.safety.range", .type = SETTING_FLOAT, .scope = SCOPE_RUN, .need = SETTING_REQUIRED, .min = 0,
     .min_exclusive = true, .offset = RUN(safety_range), .optional_group = true, .presence_offset = RUN(has_safety),
     .meaning = "robots whose centres are closer than this give a robot rows (>= D_s); obstacles whose surface "
                "is closer than this to its centre"},
    {.key = "control.safety.deadlock", .type = SETTING_CHOICE, .scope = SCOPE_RUN, .default_value = "\"none\"",
     .min = SETTING_NO_MIN, .choices = "none|right_hand", .offset = RUN(safety_deadlock), .optional_group = true,
     .presence_offset = RUN(has_safety),
     .meaning = "right_hand: before the QP each robot's nominal acceleration is turned clockwise (in 3-D about z), by up to "
                "control.safety.deflection, the more the closer a robot ahead of it is (symmetric deadlocks "
                "become a roundabout; the rows stay hard); none: the nominal acceleration as given"},
    {.key = "control.safety.deflection", .type = SETTING_FLOAT, .scope = SCOPE_RUN, .default_value = "1.0",
     .min = 0, .min_exclusive = true, .max = 1.5, .offset = RUN(safety_deflection), .optional_group = true,
     .presence_offset = RUN(has_safety),
     .meaning = "right_hand: the largest turn of the nominal acceleration, radians"},
    {.key = "formation.stiffness", .type = SETTING_FLOAT, .scope = SCOPE_RUN, .default_value = "0.0",
     .min = 0,
     .offset = RUN(stiffness), .meaning = "k_s of the penalty (|r|^2 - d^2) r"},
    {.key = "formation.damping", .type = SETTING_FLOAT, .scope = SCOPE_RUN, .default_value = "0.0", .min = 0,
     .offset = RUN(formation_damping), .meaning = "k_d of the penalty 2 (r . dv) r"},
    {.key = "formation.edges", .type = SETTING_EDGES, .scope = SCOPE_RUN, .default_value = "\"complete\"",
     .min = SETTING_NO_MIN, .offset = RUN(edges), .word = "complete", .group_scope = SCOPE_GRAPH,
     .group_offset = RUN(graph),
     .meaning = "\"complete\", a list of robot name pairs ( [\"A\", \"B\"], ... ), or a generator "
                "{ type = \"radius\" | \"nearest\" | \"delaunay\"; ... }"},
    {.key = "formation.rest_length", .type = SETTING_LENGTH, .scope = SCOPE_RUN,
     .default_value = "\"initial\"",
     .min = 0, .min_exclusive = true, .offset = RUN(rest_length), .word = "initial",
     .flag_offset = RUN(rest_initial),
     .meaning = "d of every edge, or \"initial\": each edge's initial length"},

    {.key = "robots", .type = SETTING_LIST, .scope = SCOPE_RUN, .need = SETTING_REQUIRED,
     .min = SETTING_NO_MIN,
     .offset = RUN(robots), .item_scope = SCOPE_ROBOT, .item_size = sizeof(apf_robot),
     .count_offset = RUN(n_robots), .item_has_line = true, .item_line_offset = ROBOT(line),
     .group_scope = SCOPE_LAYOUT, .group_offset = RUN(layout),
     .meaning = "the robots: a list ( { name; position; velocity; mass; }, ... ), at least one, or a generator "
                "{ layout = \"grid\" | \"polygon\" | \"random\" | \"file\"; ... }"},

    {.key = "start.offset", .type = SETTING_VEC2, .scope = SCOPE_RUN, .default_value = "[0.0, 0.0]",
     .min = SETTING_NO_MIN, .offset = RUN(start_offset),
     .meaning = "moves every robot's initial position by [dx, dy] (after start.rotation; starting-point studies)"},
    {.key = "start.rotation", .type = SETTING_FLOAT, .scope = SCOPE_RUN, .default_value = "0.0",
     .min = SETTING_NO_MIN, .offset = RUN(start_rotation),
     .meaning = "turns the robots' initial positions by this angle (radians, counter-clockwise) about their "
                "centroid"},

    {.key = "arkode.method", .type = SETTING_STRING, .scope = SCOPE_RUN, .default_value = "\"rk4\"",
     .min = SETTING_NO_MIN, .offset = RUN(arkode_method), .size = APF_NAME_MAX,
     .meaning = "\"rk4\" or a SUNDIALS ERK table name, e.g. \"ARKODE_DORMAND_PRINCE_7_4_5\""},
    {.key = "arkode.adaptive", .type = SETTING_BOOL, .scope = SCOPE_RUN, .default_value = "false",
     .min = SETTING_NO_MIN, .offset = RUN(arkode_adaptive),
     .meaning = "error-controlled steps (needs a table with an embedding)"},
    {.key = "arkode.rtol", .type = SETTING_FLOAT, .scope = SCOPE_RUN, .default_value = "1.0e-8", .min = 0,
     .min_exclusive = true, .offset = RUN(arkode_rtol), .meaning = "relative tolerance (adaptive)"},
    {.key = "arkode.atol", .type = SETTING_FLOAT, .scope = SCOPE_RUN, .default_value = "1.0e-10", .min = 0,
     .min_exclusive = true, .offset = RUN(arkode_atol), .meaning = "absolute tolerance (adaptive)"},
    {.key = "arkode.max_steps", .type = SETTING_INT, .scope = SCOPE_RUN, .default_value = "100000", .min = 1,
     .offset = RUN(arkode_max_steps), .meaning = "most internal steps per output interval"},
    {.key = "arkode.imex", .type = SETTING_BOOL, .scope = SCOPE_RUN, .default_value = "false",
     .min = SETTING_NO_MIN, .offset = RUN(arkode_imex),
     .meaning = "ARKStep IMEX: formation forces implicit, the rest explicit"},
    {.key = "name", .type = SETTING_STRING, .scope = SCOPE_ROBOT, .need = SETTING_REQUIRED,
     .min = SETTING_NO_MIN, .offset = ROBOT(name), .size = APF_NAME_MAX,
     .meaning = "unique name (letters, digits, _ - .); output file Robot<name>.dat"},
    {.key = "position", .type = SETTING_VEC2, .scope = SCOPE_ROBOT, .need = SETTING_REQUIRED,
     .min = SETTING_NO_MIN, .offset = ROBOT(position), .z_offset = ROBOT_Z(position), .meaning = "position at t_start"},
    {.key = "velocity", .type = SETTING_VEC2, .scope = SCOPE_ROBOT, .default_value = "[0.0, 0.0]",
     .min = SETTING_NO_MIN, .offset = ROBOT(velocity), .z_offset = ROBOT_Z(velocity), .meaning = "velocity at t_start"},
    {.key = "mass", .type = SETTING_FLOAT, .scope = SCOPE_ROBOT, .default_value = "1.0", .min = 0,
     .min_exclusive = true, .offset = ROBOT(mass), .meaning = "mass"},
    {.key = "body_radius", .type = SETTING_FLOAT, .scope = SCOPE_ROBOT, .default_value = "0.0", .min = 0,
     .offset = ROBOT(body_radius), .meaning = "radius of the robot's body, a disc (0: a point)"},
    /* per-robot goals (issue 23 item 2) */
    {.key = "target", .type = SETTING_VEC2, .scope = SCOPE_ROBOT, .need = SETTING_NO_DEFAULT,
     .min = SETTING_NO_MIN, .offset = ROBOT(target), .z_offset = ROBOT_Z(target), .given_offset = ROBOT(has_target),
     .meaning = "this robot's goal q_T,i (default: potential.target), in both potentials and the metrics"},
    /* robot models (issue 24 item 2; docs/model.md, "Robot models"); in a list item written to
     * run.cfg only when given (their defaults still apply) */
    {.key = "model", .type = SETTING_CHOICE, .scope = SCOPE_ROBOT,
     .need = SETTING_NO_DEFAULT, .given_offset = ROBOT(model.given_model),
     .default_value = "\"double_integrator\"",
     .min = SETTING_NO_MIN, .choices = "double_integrator|single_integrator|unicycle", .offset = ROBOT(model.model),
     .meaning = "double_integrator: m dv/dt = u - c v - f; single_integrator: dq/dt = (u - f) / c; "
                "unicycle: (x, y, theta) driven through its look-ahead point"},
    {.key = "lookahead", .type = SETTING_FLOAT, .scope = SCOPE_ROBOT,
     .need = SETTING_NO_DEFAULT, .given_offset = ROBOT(model.given_lookahead),
     .default_value = "0.1", .min = 0,
     .min_exclusive = true, .offset = ROBOT(model.lookahead),
     .meaning = "unicycle: l, the look-ahead point p = q + l (cos theta, sin theta) that the formation and the "
                "potential act on"},
    {.key = "heading", .type = SETTING_FLOAT, .scope = SCOPE_ROBOT,
     .need = SETTING_NO_DEFAULT, .given_offset = ROBOT(model.given_heading),
     .default_value = "0.0", .min = SETTING_NO_MIN,
     .offset = ROBOT(model.heading), .meaning = "unicycle: heading theta at t_start (radians)"},
    {.key = "max_speed", .type = SETTING_LENGTH, .scope = SCOPE_ROBOT,
     .need = SETTING_NO_DEFAULT, .given_offset = ROBOT(model.given_speed),
     .default_value = "\"none\"", .min = 0,
     .min_exclusive = true, .offset = ROBOT(model.max_speed), .word = "none", .flag_offset = ROBOT(model.unlimited_speed),
     .meaning = "unicycle: |v| <= this, or \"none\""},
    {.key = "max_turn_rate", .type = SETTING_LENGTH, .scope = SCOPE_ROBOT,
     .need = SETTING_NO_DEFAULT, .given_offset = ROBOT(model.given_turn),
     .default_value = "\"none\"", .min = 0,
     .min_exclusive = true, .offset = ROBOT(model.max_turn_rate), .word = "none",
     .flag_offset = ROBOT(model.unlimited_turn), .meaning = "unicycle: |omega| <= this (rad/s), or \"none\""},
    {.key = "center", .type = SETTING_VEC2, .scope = SCOPE_OBSTACLE, .need = SETTING_REQUIRED,
     .min = SETTING_NO_MIN, .offset = DISC(center), .meaning = "obstacle center"},
    {.key = "radius", .type = SETTING_FLOAT, .scope = SCOPE_OBSTACLE, .need = SETTING_REQUIRED, .min = 0,
     .min_exclusive = true, .offset = DISC(radius), .meaning = "obstacle radius"},
    {.key = "layout", .type = SETTING_CHOICE, .scope = SCOPE_LAYOUT, .need = SETTING_REQUIRED,
     .min = SETTING_NO_MIN, .choices = "grid|polygon|random|file", .offset = LAYOUT(kind), .selector = true,
     .meaning = "how the robots are made"},
    {.key = "rows", .type = SETTING_INT, .scope = SCOPE_LAYOUT, .need = SETTING_REQUIRED, .min = 1,
     .max = APF_ROBOTS_MAX, .offset = LAYOUT(rows), .applies = "grid",
     .meaning = "grid: number of rows; robot k = row * cols + col, named r<k>"},
    {.key = "cols", .type = SETTING_INT, .scope = SCOPE_LAYOUT, .need = SETTING_REQUIRED, .min = 1,
     .max = APF_ROBOTS_MAX, .offset = LAYOUT(cols), .applies = "grid", .meaning = "grid: number of columns"},
    {.key = "layers", .type = SETTING_INT, .scope = SCOPE_LAYOUT, .default_value = "1", .min = 1,
     .max = APF_ROBOTS_MAX, .offset = LAYOUT(layers), .applies = "grid",
     .meaning = "grid, 3-D: layers of rows x cols, robot k = (layer * rows + row) * cols + col at z = origin z + "
                "layer * spacing (2-D: 1)"},
    {.key = "spacing", .type = SETTING_FLOAT, .scope = SCOPE_LAYOUT, .need = SETTING_REQUIRED, .min = 0,
     .min_exclusive = true, .offset = LAYOUT(spacing), .applies = "grid",
     .meaning = "grid: robot (row, col) at origin + (col, row) * spacing"},
    {.key = "origin", .type = SETTING_VEC2, .scope = SCOPE_LAYOUT, .default_value = "[0.0, 0.0]",
     .min = SETTING_NO_MIN, .offset = LAYOUT(origin), .applies = "grid",
     .meaning = "grid: position of robot r0"},
    {.key = "count", .type = SETTING_INT, .scope = SCOPE_LAYOUT, .need = SETTING_REQUIRED, .min = 1,
     .max = APF_ROBOTS_MAX, .offset = LAYOUT(count), .applies = "polygon|random",
     .meaning = "polygon, random: number of robots, named r0, r1, ..."},
    {.key = "radius", .type = SETTING_FLOAT, .scope = SCOPE_LAYOUT, .need = SETTING_REQUIRED, .min = 0,
     .min_exclusive = true, .offset = LAYOUT(radius), .applies = "polygon|random",
     .meaning = "polygon: circumradius; random: radius of the disc (3-D: ball; box: half its side)"},
    {.key = "center", .type = SETTING_VEC2, .scope = SCOPE_LAYOUT, .default_value = "[0.0, 0.0]",
     .min = SETTING_NO_MIN, .offset = LAYOUT(center), .applies = "polygon|random",
     .meaning = "polygon, random: center of the circle or disc (3-D: the polygon in the plane z = center z)"},
    {.key = "angle", .type = SETTING_FLOAT, .scope = SCOPE_LAYOUT, .default_value = "0.0",
     .min = SETTING_NO_MIN, .offset = LAYOUT(angle), .applies = "polygon",
     .meaning = "polygon: vertex k at angle + 2 pi k / count (radians)"},
    {.key = "min_separation", .type = SETTING_FLOAT, .scope = SCOPE_LAYOUT, .default_value = "0.0", .min = 0,
     .offset = LAYOUT(min_separation), .applies = "random",
     .meaning = "random: candidates closer than this to a placed robot are rejected"},
    {.key = "seed", .type = SETTING_INT, .scope = SCOPE_LAYOUT, .default_value = "1", .min = 0,
     .offset = LAYOUT(seed), .applies = "random",
     .meaning = "random: seed of the xoshiro256** generator (same robots on every machine)"},
    {.key = "region", .type = SETTING_CHOICE, .scope = SCOPE_LAYOUT, .default_value = "\"ball\"",
     .min = SETTING_NO_MIN, .choices = "ball|box", .offset = LAYOUT(region), .applies = "random",
     .meaning = "random: ball: the disc (3-D: the ball) of radius around center; box (3-D only): the cube "
                "center +- radius"},
    {.key = "path", .type = SETTING_STRING, .scope = SCOPE_LAYOUT, .need = SETTING_REQUIRED,
     .min = SETTING_NO_MIN, .offset = LAYOUT(path), .size = APF_PATH_MAX, .applies = "file",
     .meaning = "file: CSV with a header name,x,y[,vx,vy,mass] (3-D: name,x,y,z[,vx,vy,vz,mass]), relative to the "
                "config file"},
    {.key = "velocity", .type = SETTING_VEC2, .scope = SCOPE_LAYOUT, .default_value = "[0.0, 0.0]",
     .min = SETTING_NO_MIN, .offset = LAYOUT(velocity),
     .meaning = "initial velocity of every robot (file: unless a vx, vy (3-D: vz) column)"},
    {.key = "mass", .type = SETTING_FLOAT, .scope = SCOPE_LAYOUT, .default_value = "1.0", .min = 0,
     .min_exclusive = true, .offset = LAYOUT(mass),
     .meaning = "mass of every robot (file: unless a mass column)"},
    {.key = "body_radius", .type = SETTING_FLOAT, .scope = SCOPE_LAYOUT, .default_value = "0.0", .min = 0,
     .offset = LAYOUT(body_radius), .meaning = "radius of every robot's body, a disc (0: points)"},
    /* per-robot goals (issue 23 item 2) */
    {.key = "target_offset", .type = SETTING_BOOL, .scope = SCOPE_LAYOUT, .default_value = "false",
     .min = SETTING_NO_MIN, .offset = LAYOUT(target_offset), .applies = "grid|polygon|random",
     .meaning = "each robot's goal is potential.target + its offset from the layout's centre (the shape "
                "moved to the target); false: every goal is potential.target"},
    /* robot models (issue 24 item 2; docs/model.md, "Robot models") */
    {.key = "model", .type = SETTING_CHOICE, .scope = SCOPE_LAYOUT, .default_value = "\"double_integrator\"",
     .min = SETTING_NO_MIN, .choices = "double_integrator|single_integrator|unicycle", .offset = LAYOUT(model.model),
     .meaning = "every robot's model: double_integrator: m dv/dt = u - c v - f; single_integrator: dq/dt = (u - f) / c; "
                "unicycle: (x, y, theta) driven through its look-ahead point"},
    {.key = "lookahead", .type = SETTING_FLOAT, .scope = SCOPE_LAYOUT, .default_value = "0.1", .min = 0,
     .min_exclusive = true, .offset = LAYOUT(model.lookahead),
     .meaning = "unicycle: l, the look-ahead point p = q + l (cos theta, sin theta) that the formation and the "
                "potential act on"},
    {.key = "heading", .type = SETTING_FLOAT, .scope = SCOPE_LAYOUT, .default_value = "0.0", .min = SETTING_NO_MIN,
     .offset = LAYOUT(model.heading), .meaning = "unicycle: heading theta at t_start (radians)"},
    {.key = "max_speed", .type = SETTING_LENGTH, .scope = SCOPE_LAYOUT, .default_value = "\"none\"", .min = 0,
     .min_exclusive = true, .offset = LAYOUT(model.max_speed), .word = "none", .flag_offset = LAYOUT(model.unlimited_speed),
     .meaning = "unicycle: |v| <= this, or \"none\""},
    {.key = "max_turn_rate", .type = SETTING_LENGTH, .scope = SCOPE_LAYOUT, .default_value = "\"none\"", .min = 0,
     .min_exclusive = true, .offset = LAYOUT(model.max_turn_rate), .word = "none",
     .flag_offset = LAYOUT(model.unlimited_turn), .meaning = "unicycle: |omega| <= this (rad/s), or \"none\""},
    {.key = "type", .type = SETTING_CHOICE, .scope = SCOPE_GRAPH, .need = SETTING_REQUIRED,
     .min = SETTING_NO_MIN, .choices = "radius|nearest|delaunay", .offset = GRAPH(kind), .selector = true,
     .meaning = "how the edges are made from the initial positions, in sorted (i, j) order"},
    {.key = "radius", .type = SETTING_FLOAT, .scope = SCOPE_GRAPH, .need = SETTING_REQUIRED, .min = 0,
     .min_exclusive = true, .offset = GRAPH(radius), .applies = "radius",
     .meaning = "radius: an edge between every two robots closer than this"},
    {.key = "k", .type = SETTING_INT, .scope = SCOPE_GRAPH, .need = SETTING_REQUIRED, .min = 1,
     .max = APF_ROBOTS_MAX, .offset = GRAPH(k), .applies = "nearest",
     .meaning = "nearest: edges to each robot's k nearest (ties: lower index), made symmetric"},
};

const size_t settings_count = sizeof settings_table / sizeof settings_table[0];

const setting_spec *settings_find(const char *key, setting_scope scope)
{
    for (size_t i = 0; i < settings_count; ++i)
        if (settings_table[i].scope == scope && strcmp(settings_table[i].key, key) == 0)
            return &settings_table[i];
    return NULL;
}

size_t settings_index(const setting_spec *spec) { return (size_t)(spec - settings_table); }

const setting_spec *settings_owner(setting_scope scope)
{
    if (scope == SCOPE_RUN) return NULL;
    for (size_t i = 0; i < settings_count; ++i) {
        const setting_spec *spec = &settings_table[i];
        if (spec->scope == SCOPE_RUN && (spec->item_scope == scope || spec->group_scope == scope))
            return spec;
    }
    return NULL;
}

const setting_spec *settings_selector(setting_scope scope)
{
    for (size_t i = 0; i < settings_count; ++i)
        if (settings_table[i].scope == scope && settings_table[i].selector) return &settings_table[i];
    return NULL;
}

bool settings_applies(const setting_spec *spec, int kind)
{
    if (!spec->applies) return true;
    const setting_spec *selector = settings_selector(spec->scope);
    char name[64];
    if (!selector) return true;
    const char *kind_name = settings_choice_name(selector->choices, kind, name, sizeof name);
    return settings_choice_index(spec->applies, kind_name) >= 0;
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
    char bound[96] = "";
    if (spec->min > SETTING_NO_MIN && spec->max > 0)
        snprintf(bound, sizeof bound, " %s %g and <= %g", spec->min_exclusive ? ">" : ">=", spec->min,
                 spec->max);
    else if (spec->min > SETTING_NO_MIN)
        snprintf(bound, sizeof bound, " %s %g", spec->min_exclusive ? ">" : ">=", spec->min);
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
        snprintf(buffer, size, "a pair of numbers [x, y]"); /* a 3-D run's: config_read.c's report_expected */
        break;
    case SETTING_LENGTH:
        snprintf(buffer, size, "a number%s or \"%s\"", bound, spec->word);
        break;
    case SETTING_PASSTHROUGH:
        snprintf(buffer, size, "a group { name = value; ... }");
        break;
    case SETTING_EDGES:
        snprintf(buffer, size,
                 "\"%s\" or a list of robot name pairs ( [\"A\", \"B\"], ... ) or a generator { type = ...; }",
                 spec->word);
        break;
    case SETTING_LIST:
        snprintf(buffer, size, "a list of groups ( { ... }, ... )%s",
                 spec->group_scope != SCOPE_RUN ? " or a group { ... }" : "");
        break;
    case SETTING_TYPE_COUNT:
        buffer[0] = '\0';
        break;
    }
}

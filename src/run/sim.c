/* The run's building (see sim.h): from the parameters the program read, the potential,
 * the formation, the partition of the robots over the ranks (simulation.exchange: blocks
 * with every state everywhere, or Hilbert chunks with ghosts), the exchange built from it,
 * the dynamics, the states (a restart's from its checkpoint), the integrator (which shares
 * the initial states) and the output, with the checkpoint sections of the integrator and
 * the output, then the duties' own files (SIM_AT_OPEN: the energy budget's); --check's
 * analyses (sim_print_check). The time loop is loop.c's, its duties duty_*.c. */
#include "run/sim.h"

#include "analysis/rigidity.h"
#include "analysis/stability.h"
#include "base/diagnostics.h"
#include "integrate/integrators.h"
#include "io/robot_tables.h"
#include "run/stop.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The first rank that failed prints its problems; every rank learns that one failed. */
static int agree(const sim *s, bool ok, const diagnostics *diag)
{
    int failing = exchange_first_failure(s->comm, ok);
    if (failing < 0) return 0;
    if (s->rank == failing) {
        diagnostics_print(diag, diagnostics_stream());
        fflush(diagnostics_stream());
    }
    return 1;
}

int sim_auto_exchange(apf_index n_robots, int size, apf_index ghosts_total)
{
    if (n_robots < SIM_AUTO_MIN_ROBOTS) return EXCHANGE_ALLGATHER;
    return 2 * ghosts_total <= (apf_index)(size - 1) * n_robots ? EXCHANGE_NEIGHBOR : EXCHANGE_ALLGATHER;
}

/* The partition of simulation.exchange (auto decided here: the same on every rank). */
static int build_partition(sim *s)
{
    const apf_params *p = &s->params;
    int kind = p->exchange;
    bool built = false;
    if (kind != EXCHANGE_ALLGATHER) {
        built = partition_build(&s->pt, p, &s->form, s->size, s->rank, false) == 0;
        /* collective: every rank takes part, a rank out of memory with no ghosts */
        s->ghosts_total = exchange_sum_index(s->comm, built ? partition_ghosts(&s->pt) : 0);
        if (!exchange_all_ok(s->comm, built)) return -1;
        if (kind == EXCHANGE_AUTO) kind = sim_auto_exchange(p->n_robots, s->size, s->ghosts_total);
    }
    if (kind == EXCHANGE_ALLGATHER) {
        if (built) partition_destroy(&s->pt);
        if (partition_build(&s->pt, p, &s->form, s->size, s->rank, true) != 0) return -1;
        s->ghosts_total = (apf_index)(s->size - 1) * p->n_robots;
    }
    return 0;
}

/* ------------------------------------------------------------------------------------ */
/* numerics hook: stability advisor, rigidity, energy budget (stability.h, rigidity.h,   */
/* budget.h). The advisor's exact path and the rigidity analyse the parameters at t_start */
/* (small swarms, replicated); its Lanczos path runs on every rank over the rank's share; */
/* the budget sums this rank's owned robots and counted edges (local indices into         */
/* dyn.states) and reduces on rows.                                                       */
/* ------------------------------------------------------------------------------------ */

enum { NUMERICS_RIGIDITY_MAX = 20000 }; /* robots, for the pebble game (O(N E) at worst) */

/* The advisor's collectives (stability_share's callbacks): the ghosts of its vectors by an
 * exchange of D values per robot (simulation.dimension) on the run's partition (the same ghost plan as the
 * states'), sums and maxima by reduction. */
typedef struct numerics_comm {
    exchange *ex;
    const apf_comm *comm;
    int offset;
    int dimension;
} numerics_comm;

static void numerics_share(void *context, double *local)
{
    numerics_comm *c = context;
    exchange_share(c->ex, local + (size_t)c->dimension * (size_t)c->offset, local);
}

static void numerics_sum(void *context, double *values, int n)
{
    exchange_sum_many(((numerics_comm *)context)->comm, values, n);
}

static void numerics_max(void *context, double *values, int n)
{
    exchange_max_many(((numerics_comm *)context)->comm, values, n);
}

/* The advisor's report. Up to STABILITY_EXACT_MAX robots the exact path needs the whole
 * (tiny) system: rank 0 alone analyses the replicated parameters (the report is rank 0's).
 * Above, every rank takes part (collective; the run's states must be built): the Lanczos
 * vectors over the owned robots, the product through the partition's ghosts; the report is
 * the same on every rank. Its ghosts' vector and two of its four vectors are the run's
 * memory, borrowed before the first step (the forces, and y while dyn.states holds a copy):
 * its peak stays within the run's. Returns 0, or -1 (on every rank, for the Lanczos path). */
static int numerics_analyze(sim *s, stability_report *report)
{
    const apf_params *p = &s->params;
    if (p->n_robots <= STABILITY_EXACT_MAX) return s->rank == 0 ? stability_analyze(p, report) : 0;
    dynamics_share(&s->dyn, s->y); /* the ghosts' states at t_start (the integrator shares them again) */
    const int D = p->dimension == 3 ? 3 : 2;
    numerics_comm c = {.ex = exchange_create(s->comm, &s->pt, D), .comm = s->comm, .offset = s->pt.offset,
                       .dimension = D};
    int status = -1;
    if (exchange_all_ok(s->comm, c.ex != NULL)) {
        stability_share share = {.n_global = p->n_robots, .n_owned = s->pt.n_owned, .n_local = s->pt.n_local,
                                 .offset = s->pt.offset, .global = s->pt.global, .states = s->dyn.states,
                                 .mass = s->dyn.mass, .goal = s->dyn.goal, .part = &s->pt.part, .context = &c,
                                 .share = numerics_share, .sum = numerics_sum, .max = numerics_max,
                                 /* lent: the forces (not yet computed) and y (a copy of the
                                  * owned states just shared, put back below) */
                                 .lent_local = s->dyn.force, .lent_owned = s->y,
                                 .lent_owned_vectors = 2}; /* y: 2 D doubles a robot */
        status = stability_analyze_shared(p, &share, report);
    }
    memcpy(s->y, dynamics_owned_any(&s->dyn), (size_t)s->dyn.stride * (size_t)s->pt.n_owned * sizeof *s->y);
    exchange_destroy(c.ex);
    return status;
}

/* "N = 1000000 > limit 20000" */
static void numerics_rigidity_skipped(FILE *stream, const char *prefix, const apf_params *p)
{
    fprintf(stream, "%srigidity: not checked (N = %" PRId64 " > limit %d)\n", prefix, p->n_robots, NUMERICS_RIGIDITY_MAX);
}

static int build_states(sim *s, diagnostics *diag);

void sim_print_check(const apf_params *params, const apf_comm *comm)
{
    sim check = {.comm = comm, .params = *params}; /* the parameters borrowed, never freed here */
    sim *s = &check;
    const apf_params *p = &s->params;
    stability_report report;
    int analysed = -1;
    s->rank = exchange_rank(comm);
    if (p->n_robots <= STABILITY_EXACT_MAX) {
        if (s->rank == 0) analysed = stability_analyze(p, &report);
    } else {
        diagnostics diag;
        diagnostics_init(&diag);
        if (build_states(s, &diag) == 0) analysed = numerics_analyze(s, &report);
        diagnostics_destroy(&diag);
    }
    memset(&check.params, 0, sizeof check.params);
    sim_destroy(&check);
    p = params;
    if (exchange_rank(comm) != 0) return;
    if (analysed == 0)
        stability_print(stdout, "# ", p, &report);
    else
        printf("# stability: the analysis failed (out of memory or LAPACK)\n");
    rigidity_report rigidity;
    if (p->n_robots > NUMERICS_RIGIDITY_MAX) {
        numerics_rigidity_skipped(stdout, "# ", p);
    } else if (rigidity_analyze_params(p, &rigidity) == 0) {
        rigidity_print(stdout, "# ", p, &rigidity);
        rigidity_destroy(&rigidity);
    } else {
        printf("# rigidity: the analysis failed (out of memory or LAPACK)\n");
    }
}

static void numerics_warn_rigidity(rigidity_report *rigidity)
{
    if (rigidity->checked && !rigidity->rigid)
        fprintf(diagnostics_stream(),
                "apfsim: warning: the formation graph is not rigid (rank %d of its rigidity matrix < %s = "
                "%d): it cannot hold its shape; apfsim --check names its rigid parts\n",
                rigidity->rank, rigidity_rank_formula(rigidity), rigidity->expected);
    rigidity_destroy(rigidity);
}

/* The rigidity warning of a spread swarm of at most NUMERICS_RIGIDITY_MAX robots (a bound:
 * O(1) memory): rank 0 gathers the positions and the counted edges. Collective. */
static void numerics_spread_rigidity(const sim *s)
{
    const apf_params *p = &s->params;
    if (!p->spread || p->n_edges == 0 || p->n_robots > NUMERICS_RIGIDITY_MAX) /* stability "ignore": not called */
        return;
    const partition *pt = &s->pt;
    /* n <= NUMERICS_RIGIDITY_MAX robots, so n and its edges are ints (rigidity.h's) */
    int n = (int)p->n_robots, m = (int)p->n_edges, mine_edges = 0;
    const int D = p->dimension == 3 ? 3 : 2, row = D + 1; /* a robot's row: its index, then its position */
    double *robots = calloc((size_t)row * (size_t)pt->n_owned + 1, sizeof *robots);
    double *edges = calloc(2 * (size_t)pt->part.n_edges + 1, sizeof *edges);
    double *all_robots = s->rank == 0 ? calloc((size_t)row * (size_t)n, sizeof *all_robots) : NULL;
    double *all_edges = s->rank == 0 ? calloc(2 * (size_t)m + 1, sizeof *all_edges) : NULL;
    double *positions = s->rank == 0 ? calloc((size_t)D * (size_t)n, sizeof *positions) : NULL;
    int(*pairs)[2] = s->rank == 0 ? calloc((size_t)m + 1, sizeof *pairs) : NULL;
    bool ok = exchange_all_ok(s->comm, robots && edges && (s->rank != 0 || (all_robots && all_edges && positions && pairs)));
    if (ok) {
        for (int l = 0; l < pt->n_owned; ++l) {
            robots[row * l] = (double)pt->global[l]; /* < 2^53: exact */
            for (int c = 0; c < D; ++c)
                robots[row * l + 1 + c] = s->y[(size_t)s->dyn.stride * (size_t)l + (size_t)c];
        }
        for (int e = 0; e < pt->part.n_edges; ++e)
            if (formation_part_counts(&pt->part, e)) {
                edges[2 * mine_edges] = (double)pt->global[pt->part.edge[e].i];
                edges[2 * mine_edges++ + 1] = (double)pt->global[pt->part.edge[e].j];
            }
        exchange_gather_varying(s->comm, robots, row * pt->n_owned, all_robots);
        exchange_gather_varying(s->comm, edges, 2 * mine_edges, all_edges);
    }
    if (ok && s->rank == 0) {
        for (int t = 0; t < n; ++t) {
            int i = (int)all_robots[row * t];
            for (int c = 0; c < D; ++c)
                positions[D * i + c] = all_robots[row * t + 1 + c];
        }
        for (int e = 0; e < m; ++e) {
            pairs[e][0] = (int)all_edges[2 * e];
            pairs[e][1] = (int)all_edges[2 * e + 1];
        }
        rigidity_report rigidity;
        if (rigidity_analyze_in(D, n, positions, m, (const int(*)[2])pairs, &rigidity) == 0)
            numerics_warn_rigidity(&rigidity);
    }
    free(robots), free(edges), free(all_robots), free(all_edges), free(positions), free(pairs);
}

/* Before the first step, once the states are built: a step above the stability limit
 * warns, or refuses (the verdict is rank 0's: a refusal reaches the other ranks through
 * the caller's agreement). Returns 1 to refuse. */
static int numerics_advise(sim *s, diagnostics *diag)
{
    const apf_params *p = &s->params;
    if (p->stability == STABILITY_IGNORE) return 0;
    stability_report report;
    int analysed = numerics_analyze(s, &report);
    if (!s->restarting) numerics_spread_rigidity(s); /* collective; a whole swarm's: below */
    if (s->rank != 0) return 0;
    if (analysed != 0) {
        fprintf(diagnostics_stream(), "apfsim: warning: the stability advisor failed (out of memory or LAPACK)\n");
        return 0;
    }
    char message[1024];
    int verdict = stability_verdict(p, &report, message, sizeof message);
    if (verdict == 2) {
        diagnostics_add(diag, "%s", message);
        s->end.failure = APF_FAIL_UNSTABLE; /* the refusal's kind (rank 0's: the library shares it) */
        return 1;
    }
    if (verdict == 1) fprintf(diagnostics_stream(), "apfsim: warning: %s\n", message);
    rigidity_report rigidity; /* a warning only: rank 0 alone looks, from the replicated
                                 parameters, up to NUMERICS_RIGIDITY_MAX robots (a spread
                                 swarm: numerics_spread_rigidity) */
    if (p->n_edges > 0 && p->n_robots > NUMERICS_RIGIDITY_MAX)
        numerics_rigidity_skipped(diagnostics_stream(), "apfsim: note: ", p);
    else if (p->n_edges > 0 && !p->spread && rigidity_analyze_params(p, &rigidity) == 0)
        numerics_warn_rigidity(&rigidity);
    return 0;
}

/* ------------------------------------------------------------------------------------ */
/* The sections of the run's own parts in a checkpoint (checkpoint.h): the output's rows */
/* and the integrator's counts (the duties' are their own: duty_*.c)                      */
/* ------------------------------------------------------------------------------------ */

int sim_add_section(sim *s, const checkpoint_section *section, void *owner, diagnostics *diag)
{
    sim_sections *list = &s->sections;
    if (list->count >= CHECKPOINT_SECTIONS_MAX) {
        diagnostics_add(diag, "too many checkpoint sections (the most is %d)", CHECKPOINT_SECTIONS_MAX);
        return -1;
    }
    list->section[list->count] = section;
    list->owner[list->count++] = owner;
    if (!s->restarting) return 0;
    checkpoint_data data;
    if (checkpoint_find(&s->resume, section, &data, diag) != 0) return -1;
    return section->unpack(owner, &data, s->rank, s->size, diag);
}

/* The output: its rows per robot file (or of trajectory.h5) so far, which a restart cuts
 * its files back to. */
static void output_pack(void *owner, unsigned char *out)
{
    checkpoint_put_long(out, 0, ((const output *)owner)->rows_written);
}

static int output_unpack(void *owner, const checkpoint_data *data, int rank, int ranks, diagnostics *diag)
{
    (void)rank, (void)ranks;
    long rows = (long)checkpoint_get_long(data->bytes, 0);
    if (rows < 0) {
        diagnostics_add(diag, "damaged checkpoint: %ld rows written", rows);
        return -1;
    }
    ((output *)owner)->rows_written = rows; /* output_open continues from them */
    return 0;
}

static const checkpoint_section output_section = {
    .name = "output", .size = 8, .pack = output_pack, .unpack = output_unpack};

/* The integrator's counts at the checkpoint: a record (a restart counts its own steps and
 * evaluations from zero, the summary's figures are the restarted part's). */
enum { INTEGRATOR_COUNTS = 6 };

static void integrator_pack(void *owner, unsigned char *out)
{
    integrator_stats st;
    integrator_get_stats(owner, &st);
    const long counts[INTEGRATOR_COUNTS] = {st.steps, st.rhs_explicit, st.rhs_implicit, st.error_test_failures,
                                            st.nonlinear_iterations, st.linear_iterations};
    for (int k = 0; k < INTEGRATOR_COUNTS; ++k)
        checkpoint_put_long(out, k, counts[k]);
}

static int integrator_unpack(void *owner, const checkpoint_data *data, int rank, int ranks, diagnostics *diag)
{
    (void)owner, (void)data, (void)rank, (void)ranks, (void)diag;
    return 0;
}

static const checkpoint_section integrator_section = {
    .name = "integrator", .size = 8 * INTEGRATOR_COUNTS, .pack = integrator_pack, .unpack = integrator_unpack};

/* The robot-stages the actuator limit bound (control.max_acceleration), per rank: a
 * restart goes on counting, so the summary's figure is the whole run's (on another rank
 * count rank 0 holds the old ranks' sum). */
static void limit_pack(void *owner, unsigned char *out) { checkpoint_put_long(out, 0, ((const dynamics *)owner)->saturated); }

static int limit_unpack(void *owner, const checkpoint_data *data, int rank, int ranks, diagnostics *diag)
{
    (void)diag;
    dynamics *dyn = owner;
    dyn->saturated = 0;
    for (long r = 0; r < data->copies; ++r)
        if (data->copies == ranks ? r == rank : rank == 0)
            dyn->saturated += (long)checkpoint_get_long(data->bytes + r * data->size, 0);
    return 0;
}

static const checkpoint_section limit_section = {
    .name = "actuator_limit", .size = 8, .per_rank = true, .pack = limit_pack, .unpack = limit_unpack};

/* A spread file layout's rows: each rank reads its part of the file, and all learn the
 * count (params.n_robots) before anything needs it. Collective; 1 on every rank if failed. */
static int read_spread_file(sim *s, diagnostics *diag)
{
    if (!params_names_on_owners(&s->params) || s->file_rows.read) return 0;
    return agree(s, spread_read_file(s->comm, &s->params, &s->file_rows, diag) != SPREAD_FAILED, diag);
}

/* The run's pieces up to its states at t_start (also what --check's advisor needs): the
 * potential, the formation, the partition, the exchange, the dynamics, s->y. Returns 0, or
 * 1 on every rank (a message printed by one). */
/* Per-robot goals (params_has_goals) from the owned robots' positions at t_start (a
 * spread swarm's from its setup's states, a whole one's from params; a restart's too,
 * the goals being the configuration's), and the goals' centroid (collective). Nothing
 * without goals of their own. */
static int build_goals(sim *s, const double *spread_states)
{
    const apf_params *p = &s->params;
    if (!params_has_goals(p)) return 0;
    const double *q0 = spread_states;
    double *whole = NULL;
    const size_t stride = (size_t)s->dyn.stride;
    if (!q0) {
        whole = calloc(stride * (size_t)(s->pt.n_owned > 0 ? s->pt.n_owned : 1), sizeof *whole);
        if (!whole) return -1;
        for (int l = 0; l < s->pt.n_owned; ++l) {
            apf_index g = s->pt.global[s->pt.offset + l];
            memcpy(whole + stride * (size_t)l, p->robots[g].position, 2 * sizeof *whole);
            if (stride == 6) whole[6 * (size_t)l + 2] = params_robot_z(p, g).position; /* (x, y, z, ...) */
        }
        q0 = whole;
    }
    int status = dynamics_set_goals(&s->dyn, p, q0);
    free(whole);
    const int d = s->dyn.dimension;
    double sum[3] = {0, 0, 0};
    for (int l = 0; status == 0 && l < s->pt.n_owned; ++l)
        for (int c = 0; c < d; ++c)
            sum[c] += s->dyn.goal[(size_t)d * (size_t)l + (size_t)c];
    exchange_sum_many(s->comm, sum, d);
    for (int c = 0; c < d; ++c)
        s->dyn.goal_centroid[c] = sum[c] / (double)p->n_robots;
    return status;
}

static int build_states(sim *s, diagnostics *diag)
{
    s->rank = exchange_rank(s->comm);
    s->size = exchange_size(s->comm);
    apf_params *p = &s->params;
    int status = 0;
    if (read_spread_file(s, diag)) goto fail;
    if (s->size > p->n_robots) {
        diagnostics_add(diag,
                        "%d MPI ranks for %" PRId64 " robots: each rank needs at least one robot (run with "
                        "mpirun -np %" PRId64 " or fewer)",
                        s->size, p->n_robots, p->n_robots);
        status = -1;
    }
    if (agree(s, status == 0, diag)) goto fail;

    status = potential_init(&s->pot, p);
    if (status == 0) s->built = 1;
    if (status == 0 && !p->spread) status = formation_init(&s->form, p); /* spread: no whole formation */
    if (status == 0) s->built = 2;
    if (!exchange_all_ok(s->comm, status == 0)) goto out_of_memory;
    double *spread_states = NULL; /* a spread swarm's owned initial states */
    if (p->spread) {
        spread_file *rows = params_names_on_owners(p) ? &s->file_rows : NULL;
        int spread = spread_build(s->comm, p, rows, &s->pt, &spread_states, &s->held, diag);
        if (agree(s, spread != SPREAD_FAILED, diag)) goto fail;
        s->ghosts_total = exchange_sum_index(s->comm, partition_ghosts(&s->pt));
    } else if (build_partition(s) != 0) {
        goto out_of_memory;
    }
    s->built = 3;
    s->ex = exchange_create(s->comm, &s->pt, p->dimension == 3 ? 6 : STATE_PER_ROBOT); /* a robot's state */
    if (!exchange_all_ok(s->comm, s->ex != NULL)) goto out_of_memory;
    s->built = 4;
    status = dynamics_init(&s->dyn, p, &s->pot, &s->pt, s->ex);
    if (status == 0) s->built = 5;
    if (status == 0) status = dynamics_set_filter(&s->dyn, p, s->comm);
    const size_t stride = (size_t)s->dyn.stride;
    if (status == 0) {
        size_t n = stride * (size_t)s->pt.n_owned;
        s->y = calloc(n > 0 ? n : 1, sizeof *s->y);
        if (!s->y) status = -1;
    }
    if (!exchange_all_ok(s->comm, status == 0)) {
        free(spread_states);
        goto out_of_memory;
    }
    s->built = 6;
    for (int l = 0; l < s->pt.n_owned; ++l) {
        apf_index g = s->pt.global[s->pt.offset + l];
        double *y = s->y + stride * (size_t)l;
        if (s->restarting) continue; /* read below, from the checkpoint */
        if (spread_states) {
            memcpy(y, spread_states + stride * (size_t)l, stride * sizeof *y); /* 4 a robot, 6 in 3-D */
            continue;
        }
        const apf_robot *robot = &p->robots[g];
        if (p->dimension == 3) { /* (x, y, z, vx, vy, vz): a list's robots (config_check) */
            apf_robot_z z = params_robot_z(p, g);
            y[0] = robot->position[0];
            y[1] = robot->position[1];
            y[2] = z.position;
            y[3] = robot->velocity[0];
            y[4] = robot->velocity[1];
            y[5] = z.velocity;
            continue;
        }
        y[0] = robot->position[0];
        y[1] = robot->position[1];
        y[2] = robot->velocity[0];
        y[3] = robot->velocity[1];
    }
    if (!s->restarting && params_model(p) != MODEL_DOUBLE_INTEGRATOR && p->dimension == 3) /* (q, 0): a 3-D single integrator */
        for (int l = 0; l < s->pt.n_owned; ++l)
            s->y[stride * (size_t)l + 3] = s->y[stride * (size_t)l + 4] = s->y[stride * (size_t)l + 5] = 0;
    else if (!s->restarting && params_model(p) != MODEL_DOUBLE_INTEGRATOR) /* the kinematic state (dynamics.h) */
        for (int l = 0; l < s->pt.n_owned; ++l) {
            double *y = s->y + STATE_PER_ROBOT * (size_t)l;
            y[2] = params_model(p) == MODEL_UNICYCLE ? params_robot_model(p, s->pt.global[s->pt.offset + l])->heading : 0;
            y[3] = 0;
        }
    status = build_goals(s, spread_states);
    free(spread_states);
    if (!exchange_all_ok(s->comm, status == 0)) goto out_of_memory;
    /* control.law = "plugin": loaded and initialized on every rank before any step */
    if (agree(s, dynamics_set_controller(&s->dyn, p, s->options.controller, s->rank, s->size, diag) == 0, diag))
        goto fail;
    if (s->restarting) { /* each rank reads its owned robots' states from the checkpoint */
        checkpoint_share share = {.count = s->pt.n_owned, .global = s->pt.global + s->pt.offset, .states = s->y,
                                  .stride = s->dyn.stride};
        if (agree(s, checkpoint_read_states(s->comm, &s->resume, &share, diag) == 0, diag)) goto fail;
    }
    return 0;
out_of_memory:
    diagnostics_add(diag, "out of memory building the run");
    agree(s, false, diag);
fail:
    return 1;
}

/* The run: its states (build_states), then, with options.advise, the stability advisor's
 * verdict, then the integrator, the duties (options.add_duties), the output directory and
 * files, then the duties' own files (SIM_AT_OPEN), each with its checkpoint section
 * (unpacked at once on a restart). */
int sim_build(sim *s)
{
    apf_params *p = &s->params;
    diagnostics diag;
    diagnostics_init(&diag);
    int status = 0;
    if (build_states(s, &diag) != 0) goto fail;
    if (s->options.advise && agree(s, numerics_advise(s, &diag) == 0, &diag)) goto fail; /* numerics hook */
    s->start_step = s->restarting ? s->resume.step : 0;
    /* the exchanges begin here: every rank creates it */
    s->integ = integrator_create(p, &s->dyn, s->y, &diag);
    if (agree(s, s->integ != NULL, &diag)) goto fail;
    if (s->restarting && agree(s, integrator_restart(s->integ, s->start_step, &diag) == 0, &diag)) goto fail;
    if (agree(s, sim_add_section(s, &integrator_section, s->integ, &diag) == 0, &diag)) goto fail;
    if (s->dyn.limited && agree(s, sim_add_section(s, &limit_section, &s->dyn, &diag) == 0, &diag)) goto fail;
    if (s->options.add_duties && s->options.add_duties(s, s->options.context) != 0) goto fail;
    if (s->restarting) { /* the output's section found (the duties' were, as they were added) before it touches a file */
        checkpoint_data data;
        status = checkpoint_find(&s->resume, &output_section, &data, &diag);
        if (agree(s, status == 0, &diag)) goto fail;
    }

    /* no lost results: an earlier run in the directory is refused, or replaced with
     * --overwrite, before any rank writes; a restart continues the run that is there */
    const sim_options *o = &s->options;
    status = s->rank != 0 || o->no_files ? 0
                                         : output_prepare_directory(p, !o->overwrite && !s->restarting,
                                                                    o->overwrite && !s->restarting, &diag);
    if (status == 0) status = sim_add_section(s, &output_section, &s->out, &diag); /* the rows to continue from */
    if (agree(s, status == 0, &diag)) goto fail;
    output_hdf5_share share = {.mass = s->dyn.mass, .n_edges = p->n_edges, .part = &s->pt.part, .global = s->pt.global};
    status = output_open(&s->out, s->comm, p, &share, s->pt.global + s->pt.offset, s->pt.n_owned,
                         s->restarting ? s->out.rows_written : -1, o->no_files, &diag);
    if (status == 0 && s->out.hdf5) output_hdf5_on_interrupt(s->out.hdf5, stop_requested);
    s->built = 7;
    /* a restart continues a directory that holds these already */
    if (status == 0 && s->rank == 0 && !s->restarting && !o->no_files) status = output_write_config(p, &diag);
    /* collective: every rank writes its robots' and its counted edges' rows (the initial
     * states are still in y) */
    if (p->output_format == OUTPUT_TEXT && !s->restarting) {
        if (agree(s, status == 0, &diag)) goto fail;
        status = robot_tables_write(s->comm, p, &s->pt, s->y, s->dyn.mass, &diag);
    }
    s->built = SIM_BUILT_ALL;
    if (agree(s, status == 0, &diag)) goto fail;
    /* the duties' own files (the energy budget's diagnostics.dat): each failing rank prints its own */
    if (agree(s, hooks_call(&s->hooks, s, SIM_AT_OPEN, s->start_step) == 0, &diag)) goto fail;
    diagnostics_destroy(&diag);
    return 0;
fail:
    diagnostics_destroy(&diag);
    return 1;
}

int sim_init(sim *s, sim_inputs *inputs, const sim_options *options, const apf_comm *comm)
{
    memset(s, 0, sizeof *s);
    s->comm = comm;
    s->options = *options;
    s->params = inputs->params;
    s->file_rows = inputs->file_rows;
    s->restarting = inputs->restarting;
    s->resume = inputs->resume;
    memset(inputs, 0, sizeof *inputs);
    return sim_build(s);
}

double sim_max_goal_distance(const sim *s)
{
    double largest = 0;
    const bool space = s->dyn.dimension == 3;
    for (int l = 0; l < s->pt.n_owned; ++l) {
        const double *q = s->dyn.states + (size_t)s->dyn.stride * (size_t)(s->pt.offset + l);
        const double *goal = dynamics_goal_any(&s->dyn, l);
        double d = space ? sqrt((q[0] - goal[0]) * (q[0] - goal[0]) + (q[1] - goal[1]) * (q[1] - goal[1]) +
                                (q[2] - goal[2]) * (q[2] - goal[2]))
                         : hypot(q[0] - goal[0], q[1] - goal[1]);
        if (d > largest || d != d) largest = d; /* NaN wins */
    }
    return exchange_max(s->comm, largest);
}

void sim_centroid(const sim *s, double centroid[2])
{
    double cx = 0, cy = 0;
    const size_t stride = (size_t)s->dyn.stride;
    for (int l = s->pt.offset; l < s->pt.offset + s->pt.n_owned; ++l) {
        cx += s->dyn.states[stride * (size_t)l];
        cy += s->dyn.states[stride * (size_t)l + 1];
    }
    centroid[0] = exchange_sum(s->comm, cx) / (double)s->params.n_robots;
    centroid[1] = exchange_sum(s->comm, cy) / (double)s->params.n_robots;
}

void sim_centroid_z(const sim *s, double *z)
{
    double sum = 0;
    for (int l = s->pt.offset; s->dyn.dimension == 3 && l < s->pt.offset + s->pt.n_owned; ++l)
        sum += s->dyn.states[6 * (size_t)l + 2];
    *z = exchange_sum(s->comm, sum) / (double)s->params.n_robots;
}

void sim_destroy(sim *s)
{
    hooks_destroy(&s->hooks);
    if (s->built >= 7) output_close(&s->out);
    integrator_destroy(s->integ);
    if (s->built >= 6) free(s->y);
    if (s->built >= 5) dynamics_destroy(&s->dyn);
    if (s->built >= 4) exchange_destroy(s->ex);
    if (s->built >= 3) partition_destroy(&s->pt);
    if (s->built >= 2) formation_destroy(&s->form);
    if (s->built >= 1) potential_destroy(&s->pot);
    spread_file_destroy(&s->file_rows);
    params_destroy(&s->params);
    checkpoint_destroy(&s->resume);
    memset(s, 0, sizeof *s);
}

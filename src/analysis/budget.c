/* The energy budget and the diagnostics time series (see budget.h). Reductions go
 * through the exchange module, the only door to MPI. */
#define _POSIX_C_SOURCE 200809L
#include "analysis/budget.h"

#include "parallel/exchange.h"
#include "base/file_write.h"
#include "base/number_text.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#ifndef APFSIM_VERSION
#define APFSIM_VERSION "unknown"
#endif

enum {
    BUDGET_COLUMNS = 11,
    BUDGET_ROW_MAX = BUDGET_COLUMNS * 25 + 1, /* eleven %.17g numbers (24 characters at most) */
};

/* A row of diagnostics.dat at text: its numbers as %.17g writes them (number_text_g17: the
 * same bytes, without printf's multi-precision arithmetic, which made the budget cost a
 * fifth of case 2's loop on 3 ranks), space-separated. Returns its length. */
static size_t format_row(char *text, const double row[BUDGET_COLUMNS])
{
    size_t used = 0;
    for (int k = 0; k < BUDGET_COLUMNS; ++k) {
        used += (size_t)number_text_g17(row[k], text + used);
        text[used++] = k + 1 < BUDGET_COLUMNS ? ' ' : '\n';
    }
    return used;
}

/* The first write failure: kept for the run's one message; nothing more is written. */
static void budget_fail(budget *b, const char *what)
{
    if (!b->failed) snprintf(b->error, sizeof b->error, "%s: %s: %s", b->path, what, strerror(errno));
    b->failed = true;
}

int budget_init(budget *b, const apf_params *p, const potential *pot, dynamics *dyn, int first,
                const double *mass, int n_robots, const formation_part *part, bool writer, long resume_rows,
                diagnostics *diag)
{
    memset(b, 0, sizeof *b);
    b->comm = exchange_comm(dyn->ex);
    b->fd = -1;
    b->dyn = dyn;
    b->model = (energy_model){.pot = pot,
                              .law = p->law,
                              .gain = p->gain,
                              .damping = p->damping,
                              .stiffness = p->stiffness,
                              .formation_damping = p->formation_damping,
                              .goal = dyn->goal}; /* the owned robots', in the order summed */
    b->n_global = p->n_robots;
    b->params = p;
    b->bodies = params_body_radius_max(p) > 0;
    /* centroid_distance: to the goals' centroid (potential.target without goals of their own) */
    b->target[0] = dyn->goal_centroid[0];
    b->target[1] = dyn->goal_centroid[1];
    b->dimension = dyn->dimension;
    b->target[2] = b->dimension == 3 ? dyn->goal_centroid[2] : 0;
    b->first = first;
    b->n_robots = n_robots;
    b->mass = mass;
    b->part = part;
    b->writer = writer;
    if (dynamics_enable_powers(dyn) != 0) {
        diagnostics_add(diag, "out of memory for the energy budget");
        return -1;
    }
    memset(dyn->work, 0, sizeof dyn->work);
    /* every rank writes the text of its share of a block's rows (budget_flush) */
    b->text = malloc((size_t)BUDGET_BLOCK * BUDGET_ROW_MAX);
    if (!b->text) {
        diagnostics_add(diag, "out of memory for the energy budget");
        return -1;
    }
    if (!writer) return 0;
    snprintf(b->path, sizeof b->path, "%s/diagnostics.dat", p->output_dir);
    if (resume_rows >= 0) { /* a restart continues the file after the checkpoint's rows */
        char error[APF_PATH_MAX + 256];
        if (file_keep_rows(b->path, resume_rows, error, sizeof error) != 0) {
            diagnostics_add(diag, "%s", error);
            return -1;
        }
        b->fd = open(b->path, O_WRONLY | O_APPEND);
        if (b->fd < 0) {
            diagnostics_add(diag, "%s: cannot open for appending: %s", b->path, strerror(errno));
            return -1;
        }
        return 0;
    }
    /* written with write(2) from a buffer of whole rows, not stdio, so that a failed write
     * can be cut back to the rows before it */
    b->fd = open(b->path, O_WRONLY | O_CREAT | O_TRUNC, 0666);
    if (b->fd < 0) {
        diagnostics_add(diag, "%s: cannot open for writing: %s", b->path, strerror(errno));
        return -1;
    }
    int length = snprintf(
        b->text, (size_t)BUDGET_BLOCK * BUDGET_ROW_MAX,
        "# apfsim %s\n# config: %s\n# energy: %s\n"
        "# columns: t E dissipation dissipated max_edge_error min_obstacle_clearance "
        "min_workspace_clearance centroid_distance input_power input_work budget_residual\n",
        APFSIM_VERSION, p->config_path,
        !p->unlimited_acceleration /* the limit's force does work: input_power holds it */
            ? (p->law == LAW_PLUGIN
                   ? "E = sum m|v|^2/2 + (k_s/4) sum C^2 (plugin law, actuator limit: dE/dt = input_power - "
                     "dissipation, input_power = u . v + the limit's)"
               : p->law == LAW_NORMALIZED
                   ? "E = sum m|v|^2/2 + (k_s/4) sum C^2 (normalized law, actuator limit: dE/dt = input_power - "
                     "dissipation, input_power = u . v + the limit's)"
                   : "E = sum m|v|^2/2 + (k_s/4) sum C^2 + k_f sum phi (gradient law, actuator limit: dE/dt = "
                     "input_power - dissipation, input_power the limit's)")
        : p->law == LAW_PLUGIN
            ? "E = sum m|v|^2/2 + (k_s/4) sum C^2 (plugin law: dE/dt = input_power - dissipation, input_power = u . v)"
        : p->law == LAW_NORMALIZED
            ? "E = sum m|v|^2/2 + (k_s/4) sum C^2 (normalized law: dE/dt = input_power - dissipation)"
            : "E = sum m|v|^2/2 + (k_s/4) sum C^2 + k_f sum phi (gradient law: dE/dt = -dissipation)");
    if (length < 0 || (size_t)length >= (size_t)BUDGET_BLOCK * BUDGET_ROW_MAX ||
        file_write_all(b->fd, b->text, (size_t)length) != 0) {
        /* no file without its header: an empty diagnostics.dat is no run's result */
        diagnostics_add(diag, "%s: write failed: %s", b->path, strerror(errno));
        close(b->fd);
        b->fd = -1;
        unlink(b->path);
        return -1;
    }
    return 0;
}

/* Owned robot l's clearances to the obstacles and the workspace's edge at state s (the
 * body's surface's when some robot has a body), in the run's dimension. */
static void robot_clearances(const budget *b, int l, const double *s, double *o, double *w)
{
    if (b->dimension == 3)
        potential_clearances_3d(b->model.pot, s, o, w);
    else
        potential_clearances(b->model.pot, s, o, w);
    if (b->bodies) { /* the body's clearance */
        double body = params_robot_radius(b->params, b->dyn->pt->global[b->first + l]);
        *o -= body;
        *w -= body;
    }
}

/* budget_row's part of a 3-D row (docs/model.md, "3-D"): E, the edge errors, the clearances
 * to the balls (the bodies', as the plane's) and the centroid's sums in R^3. */
static void row_space(budget *b, double *row_sums, double *row_maxima)
{
    const double *states = b->dyn->states;
    energy_terms terms = {0};
    energy_add_robot_energies_3d(&terms, &b->model, states + 6 * (size_t)b->first, b->mass, b->n_robots);
    energy_add_part_edges_3d(&terms, &b->model, states, b->part);
    double edge_error = 0, to_obstacles = HUGE_VAL, to_workspace = HUGE_VAL, centroid[3] = {0, 0, 0};
    const formation_part *part = b->part;
    for (int k = 0; k < part->n_edges; ++k)
        if (formation_part_counts(part, k))
            edge_error = fmax(edge_error, fabs(formation_part_edge_error_3d(part, states, k)));
    for (int l = 0; l < b->n_robots; ++l) {
        const double *s = states + 6 * (size_t)(b->first + l);
        double o, w;
        robot_clearances(b, l, s, &o, &w);
        to_obstacles = fmin(to_obstacles, o);
        to_workspace = fmin(to_workspace, w);
        for (int c = 0; c < 3; ++c)
            centroid[c] += s[c];
    }
    const double *work = b->dyn->work;
    const double sums[BUDGET_SUMS] = {energy_total(&terms), 0, 0, work[WORK_DISSIPATED], work[WORK_INPUT],
                                      work[WORK_GROSS], centroid[0], centroid[1], centroid[2]};
    const double maxima[BUDGET_MAXIMA] = {edge_error, -to_obstacles, -to_workspace};
    memcpy(row_sums, sums, sizeof sums);
    memcpy(row_maxima, maxima, sizeof maxima);
}

void budget_row(budget *b, double t)
{
    if (b->kept == BUDGET_BLOCK) budget_flush(b);
    if (b->dimension == 3) {
        row_space(b, b->kept_sums[b->kept], b->kept_maxima[b->kept]);
        b->kept_t[b->kept++] = t;
        b->pending = true;
        return;
    }
    const double *states = b->dyn->states;
    /* a unicycle's potential and springs act at its look-ahead point (its state holds no
     * velocity: no kinetic term, as the single integrator's zeros give none) */
    const double *at = dynamics_model_energy_points(b->dyn);
    energy_terms terms = {0};
    energy_add_robot_energies(&terms, &b->model, at + 4 * (size_t)b->first, b->mass, NULL, b->n_robots);
    energy_add_part_edges(&terms, &b->model, at, b->part);

    /* this rank's part of the row; the reductions come with the block's */
    double edge_error = 0, to_obstacles = HUGE_VAL, to_workspace = HUGE_VAL, cx = 0, cy = 0;
    const formation_part *part = b->part;
    for (int k = 0; k < part->n_edges; ++k)
        if (formation_part_counts(part, k)) {
            const double *si = states + 4 * (size_t)part->edge[k].i, *sj = states + 4 * (size_t)part->edge[k].j;
            edge_error = fmax(edge_error, fabs(hypot(si[0] - sj[0], si[1] - sj[1]) - part->edge[k].rest));
        }
    for (int l = 0; l < b->n_robots; ++l) {
        const double *s = states + 4 * (size_t)(b->first + l);
        double o, w;
        robot_clearances(b, l, s, &o, &w);
        to_obstacles = fmin(to_obstacles, o);
        to_workspace = fmin(to_workspace, w);
        cx += s[0];
        cy += s[1];
    }
    const double *work = b->dyn->work;
    /* the powers (sums[1], sums[2]) are the next step's first stage's (budget_step) */
    double row_sums[BUDGET_SUMS] = {energy_total(&terms), 0, 0, work[WORK_DISSIPATED], work[WORK_INPUT],
                                    work[WORK_GROSS], cx, cy};
    double row_maxima[BUDGET_MAXIMA] = {edge_error, -to_obstacles, -to_workspace}; /* min as -max(-x) */
    memcpy(b->kept_sums[b->kept], row_sums, sizeof row_sums);
    memcpy(b->kept_maxima[b->kept], row_maxima, sizeof row_maxima);
    b->kept_t[b->kept++] = t;
    b->pending = true;
}

/* The waiting row's powers. */
static void complete_row(budget *b, const double power[2])
{
    b->kept_sums[b->kept - 1][1] = power[0];
    b->kept_sums[b->kept - 1][2] = power[1];
    b->pending = false;
}

void budget_step(budget *b)
{
    if (b->pending) complete_row(b, b->dyn->start_power);
}

/* The kept rows, reduced over ranks (two collectives), into the metrics and the file. */
void budget_flush(budget *b)
{
    if (b->kept == 0) return;
    if (b->pending) { /* no step follows it (yet): its powers alone, the same numbers */
        double power[2];
        dynamics_powers(b->dyn, power);
        complete_row(b, power);
    }
    size_t used = 0;
    exchange_sum_many(b->comm, &b->kept_sums[0][0], b->kept * BUDGET_SUMS);
    exchange_max_many(b->comm, &b->kept_maxima[0][0], b->kept * BUDGET_MAXIMA);
    /* Every rank has every reduced row; each writes the text of a contiguous share of them
     * and rank 0 gathers the shares in rank order: the text, not the sums, was the budget's
     * cost, and on rank 0 alone it held every other rank up at the next exchange. */
    int ranks = exchange_size(b->comm), rank = exchange_rank(b->comm);
    int share_from = (int)((long)b->kept * rank / ranks), share_to = (int)((long)b->kept * (rank + 1) / ranks);
    for (int k = 0; k < b->kept; ++k) {
        const double *sums = b->kept_sums[k], *maxima = b->kept_maxima[k];
        double t = b->kept_t[k];
        double energy = sums[0], dissipation = sums[1], input = sums[2], dissipated = sums[3];
        double input_work = sums[4], gross = sums[5];
        double cx = sums[6] / (double)b->n_global, cy = sums[7] / (double)b->n_global;
        double cz = sums[8] / (double)b->n_global; /* 3-D */
        double edge_error = maxima[0], to_obstacles = -maxima[1], to_workspace = -maxima[2];
        if (b->rows == 0) b->e_start = energy;
        double residual = energy - b->e_start + dissipated - input_work;
        if (!isnan(b->max_residual) && !(fabs(residual) <= b->max_residual)) { /* a NaN stays */
            b->max_residual = fabs(residual);
            b->max_residual_t = t;
        }
        b->rows++;
        b->e_last = energy;
        b->dissipated_last = dissipated;
        b->input_last = input_work;
        b->gross_last = gross;
        b->t_last = t;
        /* relative to the run's energy scale so far (not each row's: near t_start it is
         * as small as E(t_start), which may be 0) */
        double scale = fabs(b->e_start) + gross;
        b->max_violation = scale > 0 ? b->max_residual / scale : 0;
        b->max_violation_t = b->max_residual_t;
        if (k >= share_from && k < share_to) {
            const double row[BUDGET_COLUMNS] = {
                t, energy, dissipation, dissipated, edge_error, to_obstacles, to_workspace,
                b->dimension == 3 ? sqrt((cx - b->target[0]) * (cx - b->target[0]) +
                                         (cy - b->target[1]) * (cy - b->target[1]) +
                                         (cz - b->target[2]) * (cz - b->target[2]))
                                  : hypot(cx - b->target[0], cy - b->target[1]),
                input, input_work, residual};
            used += format_row(b->text + used, row);
        }
    }
    b->kept = 0;
    used = exchange_gather_text(b->comm, b->text, used);
    /* written at once: a failed run keeps every reduced row, and a failed write is cut
     * back to the rows before it */
    if (b->fd >= 0 && !b->failed && used > 0) {
        off_t before = lseek(b->fd, 0, SEEK_END);
        if (file_write_all(b->fd, b->text, used) != 0) {
            int error = errno;
            if (before >= 0) (void)!ftruncate(b->fd, before);
            errno = error;
            budget_fail(b, "write failed");
        }
    }
}

void budget_save(const budget *b, double state[BUDGET_STATE])
{
    memcpy(state, b->dyn->work, sizeof b->dyn->work);
    const double reduced[] = {(double)b->rows, b->e_start,      b->e_last,       b->dissipated_last, b->input_last,
                              b->gross_last,   b->t_last,       b->max_residual, b->max_residual_t,
                              b->max_violation};
    _Static_assert(sizeof reduced / sizeof *reduced + WORK_TERMS == BUDGET_STATE, "the state's length");
    memcpy(state + WORK_TERMS, reduced, sizeof reduced);
}

void budget_restore(budget *b, const double state[BUDGET_STATE])
{
    memcpy(b->dyn->work, state, sizeof b->dyn->work);
    const double *from = state + WORK_TERMS;
    b->rows = (long)from[0];
    b->e_start = from[1];
    b->e_last = from[2];
    b->dissipated_last = from[3];
    b->input_last = from[4];
    b->gross_last = from[5];
    b->t_last = from[6];
    b->max_residual = from[7];
    b->max_residual_t = b->max_violation_t = from[8];
    b->max_violation = from[9];
}

void budget_restore_merged(budget *b, const double *states, long n_ranks, bool holder)
{
    budget_restore(b, states);
    double *work = b->dyn->work;
    for (long r = 1; r < n_ranks; ++r)
        for (int k = 0; k < WORK_TERMS; ++k)
            work[k] += states[(size_t)r * BUDGET_STATE + (size_t)k];
    if (!holder) memset(work, 0, sizeof b->dyn->work); /* its own powers from here on */
}

void budget_summary(const budget *b, FILE *stream)
{
    if (b->rows == 0) return;
    if (b->model.law != LAW_GRADIENT)
        fprintf(stream,
                "  power balance    E = kinetic + springs: E(t_start) = %.10g, E(t = %.6g) = %.10g, input work "
                "%.10g, dissipated %.10g; E - E(t_start) - work + dissipated: max relative %.3g (t = %.6g)\n",
                b->e_start, b->t_last, b->e_last, b->input_last, b->dissipated_last, b->max_violation,
                b->max_violation_t);
    else
        fprintf(stream,
                "  energy budget    E(t_start) = %.10g, E(t = %.6g) = %.10g, dissipated %.10g; E + dissipated "
                "- E(t_start): max relative %.3g (t = %.6g)\n",
                b->e_start, b->t_last, b->e_last, b->dissipated_last, b->max_violation, b->max_violation_t);
}

int budget_close(budget *b)
{
    budget_flush(b);
    if (b->fd >= 0) {
        if (close(b->fd) != 0) budget_fail(b, "write failed");
        b->fd = -1;
    }
    free(b->text);
    b->text = NULL;
    b->mass = NULL;
    b->part = NULL;
    return b->failed ? -1 : 0;
}

bool budget_failed(const budget *b) { return b->failed; }

const char *budget_error(const budget *b) { return b->error; }

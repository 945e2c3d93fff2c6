/* The energy budget and the diagnostics time series (see budget.h). Reductions go
 * through the exchange module, the only door to MPI. */
#define _POSIX_C_SOURCE 200809L
#include "analysis/budget.h"

#include "parallel/exchange.h"
#include "base/file_write.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#ifndef APFSIM_VERSION
#define APFSIM_VERSION "unknown"
#endif

enum { BUDGET_ROW_MAX = 11 * 25 + 1 }; /* eleven %.17g numbers (24 characters at most) */

/* The first write failure: kept for the run's one message; nothing more is written. */
static void budget_fail(budget *b, const char *what)
{
    if (!b->failed) snprintf(b->error, sizeof b->error, "%s: %s: %s", b->path, what, strerror(errno));
    b->failed = true;
}

static void quadrature_reset(quadrature *q)
{
    memset(q, 0, sizeof *q);
    q->n = -1;
}

/* f at the next sample, spaced h from the last; a different spacing (only the last
 * interval of an adaptive ARKode run can be shorter) is taken by the trapezoid rule. */
static void quadrature_add(quadrature *q, double h, double spacing, double f)
{
    if (q->n >= 0 && fabs(spacing - h) > 1e-9 * h) {
        q->value += spacing / 2 * (q->last[0] + f);
        q->n = 3; /* a fresh start of the fourth-order formula is not possible: keep adding */
        memmove(q->last + 1, q->last, 3 * sizeof *q->last);
        q->last[0] = f;
        return;
    }
    long n = ++q->n;
    if (n < 4) q->first[n] = f;
    memmove(q->last + 1, q->last, 3 * sizeof *q->last);
    q->last[0] = f;
    const double *a = q->first, *l = q->last;
    if (n == 0)
        q->value = 0;
    else if (n == 1)
        q->value = h / 2 * (a[0] + a[1]); /* provisional: second order at this sample only */
    else if (n == 2)
        q->value = h / 3 * (a[0] + 4 * a[1] + a[2]);
    else if (n == 3)
        q->value = 3 * h / 8 * (a[0] + 3 * a[1] + 3 * a[2] + a[3]);
    else
        q->value += h / 24 * (9 * l[0] + 19 * l[1] - 5 * l[2] + l[3]);
}

int budget_init(budget *b, const apf_comm *comm, const apf_params *p, const potential *pot, const int *robots, const double *mass,
                int n_robots, const int (*edges)[2], const double *rest, int n_edges, double h, bool writer,
                long resume_rows, diagnostics *diag)
{
    memset(b, 0, sizeof *b);
    b->comm = comm;
    b->fd = -1;
    b->model = (energy_model){.pot = pot,
                              .law = p->law,
                              .gain = p->gain,
                              .damping = p->damping,
                              .stiffness = p->stiffness,
                              .formation_damping = p->formation_damping};
    b->n_global = p->n_robots;
    b->target[0] = p->target[0];
    b->target[1] = p->target[1];
    b->n_robots = n_robots;
    b->n_edges = n_edges;
    b->h = h;
    b->writer = writer;
    b->robots = malloc((n_robots > 0 ? (size_t)n_robots : 1) * sizeof *b->robots);
    b->mass = malloc((n_robots > 0 ? (size_t)n_robots : 1) * sizeof *b->mass);
    b->edges = malloc((n_edges > 0 ? (size_t)n_edges : 1) * sizeof *b->edges);
    b->rest = malloc((n_edges > 0 ? (size_t)n_edges : 1) * sizeof *b->rest);
    if (!b->robots || !b->mass || !b->edges || !b->rest) {
        diagnostics_add(diag, "out of memory for the energy budget");
        return -1;
    }
    if (n_robots > 0) {
        memcpy(b->robots, robots, (size_t)n_robots * sizeof *robots);
        memcpy(b->mass, mass, (size_t)n_robots * sizeof *mass);
    }
    if (n_edges > 0) {
        memcpy(b->edges, edges, (size_t)n_edges * sizeof *edges);
        memcpy(b->rest, rest, (size_t)n_edges * sizeof *rest);
    }
    quadrature_reset(&b->dissipated);
    quadrature_reset(&b->input);
    quadrature_reset(&b->gross);
    if (!writer) return 0;
    snprintf(b->path, sizeof b->path, "%s/diagnostics.dat", p->output_dir);
    b->text = malloc((size_t)BUDGET_BLOCK * BUDGET_ROW_MAX);
    if (!b->text) {
        diagnostics_add(diag, "out of memory for the energy budget");
        return -1;
    }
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
        p->law == LAW_NORMALIZED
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

void budget_sample(budget *b, const double *states, double t, bool row)
{
    energy_terms terms = {0};
    if (row)
        energy_add_robots(&terms, &b->model, states, b->mass, b->robots, b->n_robots);
    else /* between rows the quadrature needs the powers only */
        energy_add_robot_powers(&terms, &b->model, states, b->robots, b->n_robots);
    energy_add_edges(&terms, &b->model, states, (const int(*)[2])b->edges, b->rest, b->n_edges);
    double dissipation = energy_dissipation(&terms);
    double spacing = b->dissipated.n >= 0 ? t - b->t_sample : b->h;
    b->t_sample = t;
    quadrature_add(&b->dissipated, b->h, spacing, dissipation);
    quadrature_add(&b->input, b->h, spacing, terms.input);
    quadrature_add(&b->gross, b->h, spacing, dissipation + fabs(terms.input));
    if (!row) return;

    /* this rank's part of the row, then the reductions (collective) */
    double edge_error = 0, to_obstacles = HUGE_VAL, to_workspace = HUGE_VAL, cx = 0, cy = 0;
    for (int e = 0; e < b->n_edges; ++e) {
        const double *si = states + 4 * (size_t)b->edges[e][0], *sj = states + 4 * (size_t)b->edges[e][1];
        edge_error = fmax(edge_error, fabs(hypot(si[0] - sj[0], si[1] - sj[1]) - b->rest[e]));
    }
    for (int l = 0; l < b->n_robots; ++l) {
        const double *s = states + 4 * (size_t)b->robots[l];
        double o, w;
        potential_clearances(b->model.pot, s, &o, &w);
        to_obstacles = fmin(to_obstacles, o);
        to_workspace = fmin(to_workspace, w);
        cx += s[0];
        cy += s[1];
    }
    double *sums = b->kept_sums[b->kept], *maxima = b->kept_maxima[b->kept];
    double row_sums[BUDGET_SUMS] = {energy_total(&terms), dissipation, terms.input, b->dissipated.value,
                                    b->input.value, b->gross.value, cx, cy};
    double row_maxima[BUDGET_MAXIMA] = {edge_error, -to_obstacles, -to_workspace}; /* min as -max(-x) */
    memcpy(sums, row_sums, sizeof row_sums);
    memcpy(maxima, row_maxima, sizeof row_maxima);
    b->kept_fourth_order[b->kept] = b->dissipated.n >= 3;
    b->kept_t[b->kept++] = t;
    if (b->kept == BUDGET_BLOCK) budget_flush(b);
}

/* The kept rows, reduced over ranks (two collectives), into the metrics and the file. */
void budget_flush(budget *b)
{
    if (b->kept == 0) return;
    size_t used = 0;
    exchange_sum_many(b->comm, &b->kept_sums[0][0], b->kept * BUDGET_SUMS);
    exchange_max_many(b->comm, &b->kept_maxima[0][0], b->kept * BUDGET_MAXIMA);
    for (int k = 0; k < b->kept; ++k) {
        const double *sums = b->kept_sums[k], *maxima = b->kept_maxima[k];
        double t = b->kept_t[k];
        double energy = sums[0], dissipation = sums[1], input = sums[2], dissipated = sums[3];
        double input_work = sums[4], gross = sums[5];
        double cx = sums[6] / b->n_global, cy = sums[7] / b->n_global;
        double edge_error = maxima[0], to_obstacles = -maxima[1], to_workspace = -maxima[2];
        if (b->rows == 0) b->e_start = energy;
        double residual = energy - b->e_start + dissipated - input_work;
        double scale = fabs(b->e_start) + gross;
        double relative = scale > 0 ? fabs(residual) / scale : 0;
        if (b->kept_fourth_order[k] && !(relative <= b->max_violation)) { /* NaN counts as a violation */
            b->max_violation = relative;
            b->max_violation_t = t;
        }
        b->rows++;
        b->e_last = energy;
        b->dissipated_last = dissipated;
        b->input_last = input_work;
        b->t_last = t;
        if (b->fd >= 0 && !b->failed)
            used += (size_t)snprintf(b->text + used, (size_t)BUDGET_ROW_MAX * BUDGET_BLOCK - used,
                                     "%.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", t,
                                     energy, dissipation, dissipated, edge_error, to_obstacles, to_workspace,
                                     hypot(cx - b->target[0], cy - b->target[1]), input, input_work,
                                     residual);
    }
    b->kept = 0;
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

enum { QUADRATURE_STATE = 10 }; /* first[4], last[4], n, value */

static double *save_quadrature(const quadrature *q, double *to)
{
    memcpy(to, q->first, sizeof q->first);
    memcpy(to + 4, q->last, sizeof q->last);
    to[8] = (double)q->n;
    to[9] = q->value;
    return to + QUADRATURE_STATE;
}

static const double *restore_quadrature(quadrature *q, const double *from)
{
    memcpy(q->first, from, sizeof q->first);
    memcpy(q->last, from + 4, sizeof q->last);
    q->n = (long)from[8];
    q->value = from[9];
    return from + QUADRATURE_STATE;
}

void budget_save(const budget *b, double state[BUDGET_STATE])
{
    double *to = save_quadrature(&b->dissipated, state);
    to = save_quadrature(&b->input, to);
    to = save_quadrature(&b->gross, to);
    const double reduced[] = {b->t_sample,      (double)b->rows, b->e_start, b->e_last,       b->dissipated_last,
                              b->input_last,    b->t_last,       b->max_violation, b->max_violation_t};
    memcpy(to, reduced, sizeof reduced);
}

void budget_restore(budget *b, const double state[BUDGET_STATE])
{
    const double *from = restore_quadrature(&b->dissipated, state);
    from = restore_quadrature(&b->input, from);
    from = restore_quadrature(&b->gross, from);
    b->t_sample = from[0];
    b->rows = (long)from[1];
    b->e_start = from[2];
    b->e_last = from[3];
    b->dissipated_last = from[4];
    b->input_last = from[5];
    b->t_last = from[6];
    b->max_violation = from[7];
    b->max_violation_t = from[8];
}

void budget_restore_merged(budget *b, const double *states, long n_ranks, bool holder)
{
    budget_restore(b, states);
    quadrature *mine[3] = {&b->dissipated, &b->input, &b->gross};
    for (int k = 0; k < 3; ++k) {
        quadrature *sum = mine[k];
        for (long r = 1; r < n_ranks; ++r) {
            quadrature other;
            restore_quadrature(&other, states + (size_t)r * BUDGET_STATE + (size_t)k * QUADRATURE_STATE);
            for (int i = 0; i < 4; ++i) {
                sum->first[i] += other.first[i];
                sum->last[i] += other.last[i];
            }
            sum->value += other.value;
        }
        if (!holder) { /* its own samples from here on; the sample count stays */
            memset(sum->first, 0, sizeof sum->first);
            memset(sum->last, 0, sizeof sum->last);
            sum->value = 0;
        }
    }
}

void budget_summary(const budget *b, FILE *stream)
{
    if (b->rows == 0) return;
    if (b->model.law == LAW_NORMALIZED)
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
    free(b->robots);
    free(b->mass);
    free(b->edges);
    free(b->rest);
    b->robots = NULL;
    b->mass = NULL;
    b->edges = NULL;
    b->rest = NULL;
    return b->failed ? -1 : 0;
}

bool budget_failed(const budget *b) { return b->failed; }

const char *budget_error(const budget *b) { return b->error; }

/* The safety filter's duty (control.safety; integrate/safety_filter.h, docs/output.md
 * "safety.dat"): at every output row the ranks' ledger is reduced and rank 0 writes a row of
 * DIR/safety.dat: t, the smallest h over the stages since the last row (inf at the first
 * row: no stage yet), and the robot-stages filtered, saturated and infeasible since the
 * run began. The ledger and the rows written are a checkpoint section: a restart cuts
 * safety.dat back to the checkpoint's rows and goes on counting, so the file and
 * summary.json's ledger end as the uninterrupted run's. At every look it stops the run when
 * a pass's filter ran out of memory. Registered only with the filter on: "none" costs
 * nothing. */
#include "run/duties.h"

#include "base/file_write.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct safety_duty {
    sim *s;
    long rows;              /* rows of safety.dat written (rank 0's count; every rank keeps it) */
    FILE *file;             /* rank 0's safety.dat, or NULL */
    char path[APF_PATH_MAX + 16];
    char error[APF_PATH_MAX + 128]; /* the first write failure, or "" */
} safety_duty;

static void safety_destroy(void *state)
{
    safety_duty *d = state;
    if (d->file) fclose(d->file);
    free(d);
}

static void note_error(safety_duty *d, const char *what)
{
    if (!d->error[0]) snprintf(d->error, sizeof d->error, "%s %s: %s", what, d->path, strerror(errno));
}

/* The section: per rank, the rows written, then its ledger (the counts, the smallest h,
 * the smallest h since the last row). */
enum { SECTION_WORDS = 6 };

static void safety_pack(void *owner, unsigned char *out)
{
    const safety_duty *d = owner;
    const safety_filter *f = d->s->dyn.filter;
    checkpoint_put_long(out, 0, d->rows);
    checkpoint_put_long(out, 1, f->filtered);
    checkpoint_put_long(out, 2, f->saturated);
    checkpoint_put_long(out, 3, f->infeasible);
    checkpoint_put_double(out, 4, f->h_min);
    checkpoint_put_double(out, 5, f->h_window);
}

/* Each rank takes back its own ledger when the ranks are as many as at the checkpoint;
 * else rank 0 holds the old ranks' sums and smallest h (the ledger is reduced by sums and
 * minima: the same figures) and the others start from zero. */
static int safety_unpack(void *owner, const checkpoint_data *data, int rank, int ranks, diagnostics *diag)
{
    (void)diag;
    safety_duty *d = owner;
    safety_filter *f = d->s->dyn.filter;
    d->rows = (long)checkpoint_get_long(data->bytes, 0);
    f->filtered = f->saturated = f->infeasible = 0;
    f->h_min = f->h_window = INFINITY;
    for (long r = 0; r < data->copies; ++r) {
        if (data->copies == ranks ? r != rank : rank != 0) continue;
        const unsigned char *copy = data->bytes + r * data->size;
        f->filtered += (long)checkpoint_get_long(copy, 1);
        f->saturated += (long)checkpoint_get_long(copy, 2);
        f->infeasible += (long)checkpoint_get_long(copy, 3);
        f->h_min = fmin(f->h_min, checkpoint_get_double(copy, 4));
        f->h_window = fmin(f->h_window, checkpoint_get_double(copy, 5));
    }
    return 0;
}

static const checkpoint_section safety_section = {.name = "safety",
                                                  .size = 8 * SECTION_WORDS,
                                                  .per_rank = true,
                                                  .pack = safety_pack,
                                                  .unpack = safety_unpack};

static int open_file(sim *s, safety_duty *d)
{
    diagnostics diag;
    diagnostics_init(&diag);
    int added = sim_add_section(s, &safety_section, d, &diag); /* a restart's: unpacked now */
    if (added != 0) {
        diagnostics_print(&diag, diagnostics_stream());
        fflush(diagnostics_stream());
    }
    diagnostics_destroy(&diag);
    if (added != 0) return -1;
    if (s->rank != 0 || s->options.no_files) return 0;
    snprintf(d->path, sizeof d->path, "%s/safety.dat", s->params.output_dir);
    /* a restart continues the file after the checkpoint's rows */
    if (s->restarting && file_keep_rows(d->path, d->rows, d->error, sizeof d->error) != 0) {
        fprintf(diagnostics_stream(), "apfsim: error: %s\n", d->error);
        return -1;
    }
    d->file = fopen(d->path, s->restarting ? "a" : "w");
    if (!d->file) {
        note_error(d, "cannot open");
        fprintf(diagnostics_stream(), "apfsim: error: %s\n", d->error);
        return -1;
    }
    if (!s->restarting)
        fprintf(d->file, "# apfsim safety filter ledger (docs/output.md)\n# config: %s\n"
                         "# columns: t min_h filtered saturated infeasible\n",
                s->params.config_path);
    return 0;
}

static void write_row(sim *s, safety_duty *d, long step)
{
    if (s->repeating_look) return; /* a restart's first row was written before its checkpoint */
    safety_filter *f = s->dyn.filter;
    d->rows++;
    double h = exchange_min(s->comm, f->h_window);
    f->h_window = INFINITY;
    safety_ledger ledger;
    safety_filter_ledger(f, s->comm, &ledger);
    if (!d->file) return;
    if (fprintf(d->file, "%.17g %.17g %" PRId64 " %" PRId64 " %" PRId64 "\n", params_time(&s->params, step), h,
                ledger.filtered, ledger.saturated, ledger.infeasible) < 0)
        note_error(d, "cannot write");
}

static int safety_call(sim *s, void *state, sim_point point, long step)
{
    safety_duty *d = state;
    switch (point) {
    case SIM_AT_OPEN: {
        bool ok = open_file(s, d) == 0;
        return exchange_all_ok(s->comm, ok) ? 0 : 1;
    }
    case SIM_AT_STEP:
        if (exchange_all_ok(s->comm, !s->dyn.filter_failed)) return 0;
        if (s->rank == 0) fprintf(diagnostics_stream(), "apfsim: error: safety filter: out of memory\n");
        sim_fail(s, APF_FAIL_OTHER, "safety filter: out of memory");
        return 1;
    case SIM_AT_ROW:
        write_row(s, d, step);
        return 0;
    case SIM_AT_END:
        if (d->file && fclose(d->file) != 0) note_error(d, "cannot close");
        d->file = NULL;
        return 0;
    default:
        return 0;
    }
}

static int safety_flush(sim *s, void *state)
{
    (void)s;
    safety_duty *d = state;
    if (d->file && fflush(d->file) != 0) note_error(d, "cannot write");
    return d->error[0] ? -1 : 0;
}

static const char *safety_write_error(const sim *s, void *state)
{
    (void)s;
    const safety_duty *d = state;
    return d->error[0] ? d->error : NULL;
}

static const sim_hook safety_hook = {
    .name = "safety",
    .points = SIM_POINT(SIM_AT_OPEN) | SIM_POINT(SIM_AT_STEP) | SIM_POINT(SIM_AT_ROW) | SIM_POINT(SIM_AT_END),
    .call = safety_call,
    .flush = safety_flush,
    .write_error = safety_write_error,
    .destroy = safety_destroy,
};

int duty_safety_register(sim *s)
{
    safety_duty *d = calloc(1, sizeof *d);
    if (!d) return -1;
    d->s = s;
    int status = sim_add_hook(s, &safety_hook, d);
    if (status != 0) free(d);
    return status;
}

/* The energy-budget duty (analysis/budget.h): the dissipated energy and the input work are
 * extra states of the integrator (no work of this duty's per step but a copy after each
 * advance); on output rows the energy is evaluated, reduced over the ranks and written to
 * DIR/diagnostics.dat; counted as checks. The budget is this duty's state; its file is
 * opened once the output directory is prepared (SIM_AT_OPEN), with its checkpoint section
 * "budget". */
#include "run/duties.h"

#include "base/diagnostics.h"

#include <stdlib.h>
#include <string.h>

typedef struct budget_state {
    sim *s;
    budget bud;
} budget_state;

/* The budget over this rank's owned robots and the edges it counts (each edge on exactly
 * one rank), in local indices of the shared state array; resume_rows: the rows of
 * diagnostics.dat to continue from, or -1. */
static int budget_open(budget_state *b, long resume_rows, diagnostics *diag)
{
    sim *s = b->s;
    return budget_init(&b->bud, &s->params, &s->pot, &s->dyn, s->pt.offset, s->dyn.mass, s->pt.n_owned,
                       &s->pt.part, s->rank == 0, resume_rows, diag);
}

/* Each rank's copy: the rows of diagnostics.dat, then its budget state. */
static void budget_pack(void *owner, unsigned char *out)
{
    const budget_state *b = owner;
    double state[BUDGET_STATE];
    budget_save(&b->bud, state);
    checkpoint_put_long(out, 0, b->bud.rows);
    memcpy(out + 8, state, sizeof state);
}

/* A restart opens the budget at the checkpoint's rows; each rank takes back its own state
 * when the ranks are as many as when the checkpoint was written (then diagnostics.dat
 * continues byte for byte); else the integrals summed over the old ranks go to rank 0 and
 * the others start from zero (the same to rounding, as between runs on different rank
 * counts). */
static int budget_unpack(void *owner, const checkpoint_data *data, int rank, int ranks, diagnostics *diag)
{
    budget_state *b = owner;
    long rows = (long)checkpoint_get_long(data->bytes, 0);
    if (budget_open(b, rows, diag) != 0) return -1;
    double *states = malloc((size_t)data->copies * sizeof(double[BUDGET_STATE]));
    if (!states) {
        diagnostics_add(diag, "out of memory reading the checkpoint's energy budget");
        return -1;
    }
    for (long r = 0; r < data->copies; ++r)
        memcpy(states + r * BUDGET_STATE, data->bytes + r * data->size + 8, sizeof(double[BUDGET_STATE]));
    if (data->copies == ranks)
        budget_restore(&b->bud, states + (size_t)rank * BUDGET_STATE);
    else
        budget_restore_merged(&b->bud, states, data->copies, rank == 0);
    free(states);
    return 0;
}

static const checkpoint_section budget_section = {.name = "budget",
                                                  .size = 8 * (1 + BUDGET_STATE),
                                                  .per_rank = true,
                                                  .pack = budget_pack,
                                                  .unpack = budget_unpack};

/* Opens diagnostics.dat (a restart's: by its section, at the checkpoint's rows). Returns
 * 0, or 1 after printing the problem on this rank. */
static int budget_open_files(budget_state *b)
{
    diagnostics diag;
    diagnostics_init(&diag);
    int status = b->s->restarting ? 0 : budget_open(b, -1, &diag);
    if (status == 0) status = sim_add_section(b->s, &budget_section, b, &diag);
    if (status != 0) {
        diagnostics_print(&diag, diagnostics_stream());
        fflush(diagnostics_stream());
    }
    diagnostics_destroy(&diag);
    return status != 0;
}

static int budget_call(sim *s, void *state, sim_point point, long step)
{
    budget_state *b = state;
    switch (point) {
    case SIM_AT_OPEN:
        return budget_open_files(b);
    case SIM_AT_ROW:
        if (s->repeating_look) return 0; /* written before the checkpoint */
        timers_start(&s->time, TIMER_CHECK);
        budget_row(&b->bud, params_time(&s->params, step));
        timers_stop(&s->time, TIMER_CHECK);
        return 0;
    case SIM_AFTER_ADVANCE:
        budget_step(&b->bud);
        return 0;
    default: /* SIM_AT_END */
        timers_start(&s->time, TIMER_OUTPUT);
        budget_close(&b->bud);
        timers_stop(&s->time, TIMER_OUTPUT);
        s->time.calls[TIMER_OUTPUT]--; /* calls count rows, not the close */
        return 0;
    }
}

static int budget_flush_call(sim *s, void *state)
{
    (void)s;
    budget_flush(&((budget_state *)state)->bud);
    return 0; /* a failure comes with budget_write_error */
}

static const char *budget_write_error(const sim *s, void *state)
{
    (void)s;
    const budget *bud = &((budget_state *)state)->bud;
    return budget_failed(bud) ? budget_error(bud) : NULL;
}

/* A run that ended before SIM_AT_END (a failed build) closes its file here: nothing is
 * kept then, so the close needs no other rank. */
static void budget_destroy(void *state)
{
    budget_state *b = state;
    budget_close(&b->bud);
    free(b);
}

static const sim_hook budget_hook = {
    .name = "energy budget",
    .points = SIM_POINT(SIM_AT_OPEN) | SIM_POINT(SIM_AT_ROW) | SIM_POINT(SIM_AFTER_ADVANCE) | SIM_POINT(SIM_AT_END),
    .call = budget_call,
    .flush = budget_flush_call,
    .write_error = budget_write_error,
    .destroy = budget_destroy,
};

const budget *duty_budget_of(const sim *s)
{
    const budget_state *b = hooks_state_of(&s->hooks, &budget_hook);
    return b ? &b->bud : NULL;
}

int duty_budget_register(sim *s)
{
    budget_state *b = calloc(1, sizeof *b);
    if (!b) return -1;
    b->s = s;
    b->bud.fd = -1; /* nothing open until SIM_AT_OPEN */
    if (sim_add_hook(s, &budget_hook, b) != 0) {
        free(b);
        return -1;
    }
    if (!s->restarting) return 0;
    /* a restart's section found now, before the output touches a file */
    diagnostics diag;
    diagnostics_init(&diag);
    checkpoint_data data;
    int status = checkpoint_find(&s->resume, &budget_section, &data, &diag);
    if (status != 0 && s->rank == 0) diagnostics_print(&diag, diagnostics_stream());
    diagnostics_destroy(&diag);
    return status;
}

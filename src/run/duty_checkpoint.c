/* The checkpoint duty: DIR/checkpoint.bin every simulation.checkpoint_every steps, and
 * the checkpoint write itself, which a clean stop makes too (format and guarantees:
 * docs/output.md, "Checkpoints and restarts"). */
#include "run/duties.h"

#include "base/diagnostics.h"
#include <stdio.h>
#include <stdlib.h>

/* Collective. Every file gets its rows up to step n, then every rank writes its share of
 * the checkpoint of step n (after that step's rows, before its advance): its states and
 * the sections the run's parts registered (sim_add_section), each packed by its owner.
 * Returns 0, or 1 after a failure reported by one rank (its message is that rank's
 * reason). */
int sim_write_checkpoint(sim *s, long n)
{
    const apf_params *p = &s->params;
    const sim_sections *list = &s->sections;
    bool flushed = sim_flush(s) == 0;
    if (!exchange_all_ok(s->comm, flushed)) return 1; /* the message comes with the end of the run's */
    long bytes = 0;
    for (int k = 0; k < list->count; ++k)
        bytes += list->section[k]->size;
    unsigned char *packed = calloc((size_t)(bytes > 0 ? bytes : 1), 1);
    if (!exchange_all_ok(s->comm, packed != NULL)) {
        free(packed);
        if (s->rank == 0) sim_fail(s, APF_FAIL_OTHER, "out of memory writing the checkpoint");
        return 1;
    }
    checkpoint_piece pieces[CHECKPOINT_SECTIONS_MAX];
    long at = 0;
    for (int k = 0; k < list->count; ++k) { /* collective: a pack may reduce over the ranks */
        list->section[k]->pack(list->owner[k], packed + at);
        pieces[k] = (checkpoint_piece){.section = list->section[k], .bytes = packed + at};
        at += list->section[k]->size;
    }
    checkpoint header = {.step = n, .t = params_time(p, n), .n_robots = p->n_robots, .n_ranks = s->size};
    /* every rank writes its owned robots' states (local order = increasing global index)
     * and its sections' copies into the one file: nothing is gathered */
    checkpoint_share share = {.count = s->pt.n_owned, .global = s->pt.global + s->pt.offset, .states = s->y,
                              .stride = s->dyn.stride};
    diagnostics diag;
    diagnostics_init(&diag);
    int status = checkpoint_write(s->comm, p, &header, pieces, list->count, &share, &diag);
    free(packed);
    int failing = exchange_first_failure(s->comm, status == 0);
    if (failing >= 0 && s->rank == failing) {
        diagnostics_print(&diag, diagnostics_stream());
        fflush(diagnostics_stream());
        sim_fail(s, APF_FAIL_OTHER, "%s", diag.count > 0 ? diag.messages[0] : "writing the checkpoint failed");
    }
    if (failing < 0) s->checkpointed = true;
    diagnostics_destroy(&diag);
    return failing >= 0;
}

static int checkpoint_call(sim *s, void *state, sim_point point, long step)
{
    (void)state;
    (void)point;
    long every = s->params.checkpoint_every;
    if (step % every != 0 || step == s->start_step) return 0;
    return sim_write_checkpoint(s, step);
}

static const sim_hook checkpoint_hook = {
    .name = "checkpoints",
    .points = SIM_POINT(SIM_BEFORE_ADVANCE),
    .call = checkpoint_call,
};

int duty_checkpoint_register(sim *s) { return sim_add_hook(s, &checkpoint_hook, NULL); }

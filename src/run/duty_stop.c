/* The stop duty, at the ranks' stop agreements: every rank stops at the same step, on a
 * signal (cleanly: the files end with that step's rows, a checkpoint is written, the exit
 * status is 128 + signal; docs/output.md, "Clean stops") or after a write failure on any
 * rank (its message comes with the end of the run). */
#include "run/duties.h"

#include "base/diagnostics.h"
#include "run/stop.h"

#include <stdio.h>

/* The agreed stop: the step, the files, the checkpoint and the message. */
int sim_stop_cleanly(sim *s, long n, int signal_number)
{
    const apf_params *p = &s->params;
    bool files = !s->options.no_files; /* a run without files (the library's no_files) writes none */
    int failed = files ? sim_write_checkpoint(s, n) : 0;
    if (s->out.hdf5) output_hdf5_skip_views(s->out.hdf5);
    char where[APF_PATH_MAX + 32], what[256], again[64] = "";
    /* the checkpoint's configuration leaves out the interval of its checkpoints */
    if (p->checkpoint_every > 0)
        snprintf(again, sizeof again, " --set simulation.checkpoint_every=%ld", p->checkpoint_every);
    checkpoint_path(p, where, sizeof where);
    snprintf(what, sizeof what, "interrupted at t = %.10g (step %ld of %ld) by %s", params_time(p, n), n, p->steps,
             stop_signal_name(signal_number));
    if (!failed) sim_fail(s, APF_STOP_SIGNAL, "%s", what); /* else the checkpoint's failure */
    if (s->rank == 0) {
        if (failed || !files)
            fprintf(diagnostics_stream(), "apfsim: %s; no checkpoint was written\n", what);
        else
            fprintf(diagnostics_stream(), "apfsim: %s; checkpoint %s; continue with: apfsim --restart %s%s\n", what, where,
                    where, again);
        fflush(diagnostics_stream());
    }
    return failed ? 1 : 128 + signal_number;
}


static int stop_call(sim *s, void *state, sim_point point, long step)
{
    (void)state;
    (void)point;
    int signal_number = stop_requested();
    bool write_failed = sim_write_error(s) != NULL;
    exchange_agree_stop(s->comm, &signal_number, &write_failed);
    if (write_failed) {
        s->stopped_on_write = true;
        return 1;
    }
    return signal_number ? sim_stop_cleanly(s, step, signal_number) : 0;
}

static const sim_hook stop_hook = {
    .name = "clean stops",
    .points = SIM_POINT(SIM_AT_AGREE),
    .call = stop_call,
};

int duty_stop_register(sim *s) { return sim_add_hook(s, &stop_hook, NULL); }

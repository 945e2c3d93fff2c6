/* apfsim_wait: apfsim with one more duty, for the tests of signals and kills (never
 * installed; the apfsim binary cannot wait). With APFSIM_WAIT_AT_STEP=N in the environment
 * the run, at step N (its rows written and flushed, a periodic checkpoint of step N
 * written), has rank 0 create the empty file OUTPUT_DIR/waiting_at_step, then waits,
 * repeating the ranks' stop agreement every 10 ms, until a signal has reached any rank;
 * it then stops cleanly at step N as a signal always stops a run. A test can so signal or
 * kill a run that cannot have finished first, on any machine, however fast or busy. */
#define _POSIX_C_SOURCE 200809L
#include "run/duties.h"
#include "program/program.h"
#include "run/stop.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static int wait_call(sim *s, void *state, sim_point point, long step)
{
    (void)point;
    if (step != *(const long *)state) return 0;
    bool flushed = sim_flush(s) == 0;
    if (!exchange_all_ok(s->comm, flushed)) return 1; /* the write error comes at the end */
    if (s->rank == 0) {
        char path[APF_PATH_MAX + 32];
        snprintf(path, sizeof path, "%s/waiting_at_step", s->params.output_dir);
        int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fd < 0) fprintf(stderr, "apfsim_wait: cannot create %s: %s\n", path, strerror(errno));
        else close(fd);
    }
    for (;;) {
        int signal_number = stop_requested();
        bool failed = false;
        exchange_agree_stop(s->comm, &signal_number, &failed);
        if (signal_number) return sim_stop_cleanly(s, step, signal_number);
        nanosleep(&(struct timespec){0, 10 * 1000 * 1000}, NULL);
    }
}

static const sim_hook wait_hook = {
    .name = "wait (tests)",
    .points = SIM_POINT(SIM_BEFORE_ADVANCE),
    .call = wait_call,
};

int main(int argc, char **argv)
{
    const char *at = getenv("APFSIM_WAIT_AT_STEP");
    char *end = NULL;
    static long wait_step;
    wait_step = at ? strtol(at, &end, 10) : -1;
    if (at && (end == at || *end || wait_step < 0)) {
        fprintf(stderr, "apfsim_wait: APFSIM_WAIT_AT_STEP=%s: expected a step number >= 0\n", at);
        return 2;
    }
    return program_main(argc, argv, at ? &wait_hook : NULL, &wait_step);
}

/* An LD_PRELOAD shim for the tests of the MPICH build (tests/CMakeLists.txt preloads it into
 * every test when the MPI is MPICH): the ranks yield their core when a poll of the network
 * finds nothing to do.
 *
 * Debian's MPICH (device ch4:ucx) waits for messages by polling without ever yielding,
 * unlike Open MPI with OMPI_MCA_mpi_yield_when_idle=1. With more ranks than cores each
 * waiting rank spins through its whole time slice while the rank it waits for is not
 * running: measured, case 2 on 3 ranks (2000 steps) took 85 s of wall time instead of 1.9 s
 * with this shim (2 cores, loaded). Every pass of MPICH's progress loop calls UCX's
 * ucp_worker_progress through the PLT; this wrapper calls the real one and then
 * sched_yield() when it reported no event, and after 64 empty polls in a row sleeps 20 us
 * instead (case 2 on 3 ranks, 4000 steps, loaded machine: median 10 s of wall time and
 * 6.4 s of CPU with sched_yield alone, tails of 27 s; 6.8 s and 3 s with the sleep). It
 * changes when the ranks run, never what they compute. Test code only: a cluster run has a core per rank and needs none of it. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <sched.h>
#include <time.h>

struct ucp_worker;
typedef unsigned (*progress_fn)(struct ucp_worker *);

unsigned ucp_worker_progress(struct ucp_worker *worker);

unsigned ucp_worker_progress(struct ucp_worker *worker)
{
    static progress_fn real; /* UCX's own, found once */
    if (!real) {
        /* a function pointer through the object pointer dlsym returns (POSIX allows it) */
        *(void **)&real = dlsym(RTLD_NEXT, "ucp_worker_progress");
        if (!real) return 0; /* not linked with UCX: never called then */
    }
    /* after a run of empty polls the peer is not running: sleep instead of yielding
     * (sched_yield keeps a spinning rank on its core when other processes load the
     * machine; a 20 us nanosleep really gives it away) */
    static unsigned empty;
    unsigned events = real(worker);
    if (events != 0) {
        empty = 0;
    } else if (++empty < 64) {
        sched_yield();
    } else {
        struct timespec pause = {0, 20000};
        nanosleep(&pause, 0);
    }
    return events;
}

/* An LD_PRELOAD shim for the sweep's stop-and-resume test (sweep_check.py resume): the
 * members from a given one on wait at their start until a signal has reached their rank,
 * so that the test signals a sweep that cannot have finished first, on any machine,
 * however fast or busy, with members of a few milliseconds (tests never race the
 * machine; tests/restart/apfsim_wait.c is the same for a single run).
 *
 *   APFSIM_HOLD_MEMBERS=DIR/members  a member's start is the mkdir of DIR/members/<k>
 *                                    (a sweep with keep = "summary" or "all")
 *   APFSIM_HOLD_FROM=K               members k >= K wait there, until this rank's handler
 *                                    of SIGINT or SIGTERM has run
 *   APFSIM_HOLD_FLAG=FILE            created (empty) by each member that starts waiting:
 *                                    the test's cue to signal
 *
 * The handlers the program installs for SIGINT and SIGTERM (sigaction) are wrapped: the
 * shim calls the program's handler, then notes the signal. Every other mkdir and
 * sigaction, and every one without these variables, is the real one. Test code only. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

static volatile sig_atomic_t signalled;      /* a SIGINT or SIGTERM reached this process */
static struct sigaction program_action[NSIG]; /* the program's own, for SIGINT and SIGTERM */

/* libc's definition of name into *function (a function pointer of size bytes): through
 * memcpy, as ISO C has no cast from an object pointer to a function pointer. */
static void next_definition(const char *name, void *function, size_t size)
{
    void *found = dlsym(RTLD_NEXT, name);
    memcpy(function, &found, size);
}

static bool active(void)
{
    return getenv("APFSIM_HOLD_MEMBERS") && getenv("APFSIM_HOLD_FROM") && getenv("APFSIM_HOLD_FLAG");
}

static void on_signal(int signal_number, siginfo_t *info, void *context)
{
    const struct sigaction *a = &program_action[signal_number];
    if (a->sa_flags & SA_SIGINFO) a->sa_sigaction(signal_number, info, context);
    else a->sa_handler(signal_number);
    signalled = 1; /* after the program's handler: a member that goes on finds its stop noted */
}

int sigaction(int signal_number, const struct sigaction *action, struct sigaction *old)
{
    static int (*real_sigaction)(int, const struct sigaction *, struct sigaction *);
    if (!real_sigaction) next_definition("sigaction", &real_sigaction, sizeof real_sigaction);
    bool wrapped = signal_number == SIGINT || signal_number == SIGTERM;
    if (!wrapped || !action || !active() || action->sa_handler == SIG_DFL || action->sa_handler == SIG_IGN)
        return real_sigaction(signal_number, action, old);
    struct sigaction mine = *action, previous = program_action[signal_number];
    mine.sa_flags |= SA_SIGINFO;
    mine.sa_sigaction = on_signal;
    program_action[signal_number] = *action;
    int status = real_sigaction(signal_number, &mine, old);
    if (status != 0) program_action[signal_number] = previous;
    else if (old && old->sa_sigaction == on_signal) *old = previous; /* what the program installed */
    return status;
}

/* Whether path is APFSIM_HOLD_MEMBERS/<k> with k >= APFSIM_HOLD_FROM. */
static bool held_member(const char *path)
{
    if (!active()) return false;
    const char *members = getenv("APFSIM_HOLD_MEMBERS");
    size_t n = strlen(members);
    if (strncmp(path, members, n) != 0 || path[n] != '/') return false;
    char *end = NULL;
    long k = strtol(path + n + 1, &end, 10);
    return end != path + n + 1 && *end == '\0' && k >= atol(getenv("APFSIM_HOLD_FROM"));
}

int mkdir(const char *path, mode_t mode)
{
    static int (*real_mkdir)(const char *, mode_t);
    if (!real_mkdir) next_definition("mkdir", &real_mkdir, sizeof real_mkdir);
    if (held_member(path)) {
        int saved = errno;
        int fd = open(getenv("APFSIM_HOLD_FLAG"), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fd >= 0) close(fd);
        while (!signalled)
            nanosleep(&(struct timespec){0, 10 * 1000 * 1000}, NULL);
        errno = saved;
    }
    return real_mkdir(path, mode);
}

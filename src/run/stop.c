/* Clean stops (see stop.h). Only async-signal-safe calls in the handler: write,
 * clock_gettime, _exit. */
#define _POSIX_C_SOURCE 200809L
#include "run/stop.h"

#include <signal.h>
#include <sys/time.h>
#include <stdio.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static const double STOP_DUPLICATE_SECONDS = 0.2;

static volatile sig_atomic_t first_signal = 0;
static struct timespec first_at;

static double seconds_since(const struct timespec *then)
{
    struct timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    return (double)(now.tv_sec - then->tv_sec) + 1e-9 * (double)(now.tv_nsec - then->tv_nsec);
}

static void on_signal(int signal_number)
{
    if (first_signal == 0) {
        clock_gettime(CLOCK_MONOTONIC, &first_at);
        first_signal = signal_number;
        return;
    }
    if (seconds_since(&first_at) < STOP_DUPLICATE_SECONDS) return;
    static const char message[] = "apfsim: second signal: stopping at once (files may end in a cut row)\n";
    ssize_t ignored = write(STDERR_FILENO, message, sizeof message - 1);
    (void)ignored;
    _exit(128 + signal_number);
}

void stop_install(void)
{
    struct sigaction action;
    memset(&action, 0, sizeof action);
    action.sa_handler = on_signal;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESTART;
    sigaction(SIGINT, &action, NULL);
    sigaction(SIGTERM, &action, NULL);
}

static bool held = false;

int stop_requested(void) { return held ? 0 : first_signal; }

void stop_hold(bool hold) { held = hold; }

int stop_received(void) { return first_signal; }

const char *stop_signal_name(int signal_number)
{
    static char other[32];
    if (signal_number == SIGINT) return "SIGINT";
    if (signal_number == SIGTERM) return "SIGTERM";
    snprintf(other, sizeof other, "signal %d", signal_number);
    return other;
}

static volatile sig_atomic_t deadline_status = 0;

static void on_deadline(int signal_number)
{
    (void)signal_number;
    _exit(deadline_status);
}

void stop_exit_deadline(double seconds, int status)
{
    deadline_status = status;
    struct sigaction action;
    memset(&action, 0, sizeof action);
    action.sa_handler = on_deadline;
    sigemptyset(&action.sa_mask);
    sigaction(SIGALRM, &action, NULL);
    struct itimerval timer = {{0, 0}, {(time_t)seconds, (suseconds_t)(1e6 * (seconds - (double)(time_t)seconds))}};
    setitimer(ITIMER_REAL, &timer, NULL);
}

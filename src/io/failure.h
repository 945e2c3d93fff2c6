/* How a run ended, as a kind carried with its message from where the failure is found
 * (the checks, the integrator's advance, a write, the stop agreement) to summary.json's
 * "failure" and a sweep's status (docs/output.md, "Failure kinds"). Never parsed from the
 * message: a new kind is one value here and one name in failure.c. No MPI. */
#ifndef APFSIM_FAILURE_H
#define APFSIM_FAILURE_H

typedef enum apf_failure {
    APF_OK,                  /* "completed": ran to t_end */
    APF_FAIL_COLLISION,      /* "collision": a robot hit an obstacle */
    APF_FAIL_LEFT_WORKSPACE, /* "left_workspace": a robot left the workspace */
    APF_FAIL_NON_FINITE,     /* "non_finite": a state became NaN or infinite */
    APF_FAIL_UNSTABLE,       /* "unstable": the stability advisor refused the run */
    APF_FAIL_CONFIG,         /* "invalid": the configuration fails its checks */
    APF_FAIL_OTHER,          /* "failed": the integrator, a write, out of memory */
    APF_STOP_SIGNAL,         /* "interrupted": a clean stop on SIGINT or SIGTERM */
    APF_FAIL_ROBOT_COLLISION, /* "robot_collision": two robots' bodies touched (contact "stop") */
    APF_FAILURE_COUNT
} apf_failure;

/* The kind's name (summary.json's "failure", sweep.csv's status), or "failed" for a value
 * out of range. */
const char *failure_name(apf_failure kind);
/* The kind named name[0 .. length), or -1. */
int failure_of_name(const char *name, unsigned long length);

#endif

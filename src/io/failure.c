/* The names of the failure kinds (see failure.h): the words summary.json and sweep.csv
 * print, in the enum's order. */
#include "io/failure.h"

#include <string.h>

static const char *const names[APF_FAILURE_COUNT] = {
    [APF_OK] = "completed",
    [APF_FAIL_COLLISION] = "collision",
    [APF_FAIL_LEFT_WORKSPACE] = "left_workspace",
    [APF_FAIL_NON_FINITE] = "non_finite",
    [APF_FAIL_UNSTABLE] = "unstable",
    [APF_FAIL_CONFIG] = "invalid",
    [APF_FAIL_OTHER] = "failed",
    [APF_STOP_SIGNAL] = "interrupted",
    [APF_FAIL_ROBOT_COLLISION] = "robot_collision",
};

const char *failure_name(apf_failure kind)
{
    return kind >= APF_OK && kind < APF_FAILURE_COUNT ? names[kind] : names[APF_FAIL_OTHER];
}

int failure_of_name(const char *name, unsigned long length)
{
    for (int k = 0; k < APF_FAILURE_COUNT; ++k)
        if (strlen(names[k]) == length && strncmp(name, names[k], length) == 0) return k;
    return -1;
}

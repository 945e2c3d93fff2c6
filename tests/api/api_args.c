/* apf_open_args: a run opened from an executable-style command line.
 * 1. {"apfsim", "-q", "--set", "simulation.steps=500", CONFIG, "-o", DIR, "--overwrite"}
 *    stepped to its end into DIR (the test after this one compares DIR with the
 *    executable's run of the same arguments); the caller's argv is unchanged;
 * 2. with "refuse" first: an unknown option, an option without its value, --check, --help,
 *    a second CONFIG: APF_ERR_ARGUMENT with the reason in apf_open_error_text on every rank
 *    (and on rank 0's stderr), and no run. This mode exits 1, as apfsim does on bad
 *    arguments, when every check passed (2 when one failed).
 * usage: api_args CONFIG DIR | api_args refuse CONFIG */
#include <apfsim/apfsim.h>

#include "api_check.h"

#include <stdio.h>
#include <string.h>


static void refused(const char *what, int argc, char **argv, const char *reason)
{
    apf_run *run = (apf_run *)&failures; /* must become NULL */
    int status = apf_open_args(MPI_COMM_WORLD, argc, argv, &run);
    check(what, status == APF_ERR_ARGUMENT && run == NULL);
    check(what, strstr(apf_open_error_text(), reason) != NULL);
    if (!strstr(apf_open_error_text(), reason))
        fprintf(stderr, "rank %d: %s: got \"%s\"\n", rank, what, apf_open_error_text());
}

int main(int argc, char **argv)
{
    api_test_init(&argc, &argv);
    if (argc != 3) {
        if (rank == 0) fprintf(stderr, "usage: api_args CONFIG DIR\n");
        MPI_Finalize();
        return 2;
    }
    if (strcmp(argv[1], "refuse") == 0) {
        const char *config = argv[2];
        char *c = (char *)config;
        refused("an unknown option", 3, (char *[]){"apfsim", "--bogus", c, NULL}, "unknown option --bogus");
        refused("a value missing", 3, (char *[]){"apfsim", c, "--set", NULL}, "needs a value");
        refused("--check", 3, (char *[]){"apfsim", "--check", c, NULL}, "--check");
        refused("--help", 2, (char *[]){"apfsim", "--help", NULL}, "run nothing");
        refused("two configs", 3, (char *[]){"apfsim", c, c, NULL}, "exactly one CONFIG");
        return api_test_end("api_args") == 0 ? 1 : 2;
    }
    char *args[] = {"apfsim", "-q", "--set", "simulation.steps=500", argv[1], "-o", argv[2], "--overwrite", NULL};
    char *before[9];
    memcpy(before, args, sizeof args);
    apf_run *run = NULL;
    int status = apf_open_args(MPI_COMM_WORLD, 8, args, &run);
    check("open from the arguments", status == APF_SUCCESS && run != NULL);
    check("argv unchanged", memcmp(before, args, sizeof args) == 0);
    if (status == APF_SUCCESS) {
        check("--set applied", apf_last_step(run) == 500);
        check("stepped", apf_step(run, apf_last_step(run)) == APF_SUCCESS);
        check("finished", apf_finish(run) == APF_SUCCESS);
        apf_destroy(run);
    }
    return api_test_end("api_args") != 0;
}

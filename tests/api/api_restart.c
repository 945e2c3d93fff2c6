/* A restart through the C API: apf_open_checkpoint continues CHECKPOINT (written by
 * apf_write_checkpoint in test_api's run) with the checkpoint's own configuration, steps it
 * to its last step in pieces of 97 steps and finishes it. The test compares the directory
 * with the uninterrupted run's, byte for byte. It prints the step it began at.
 * usage: api_restart CHECKPOINT */
#include <apfsim/apfsim.h>

#include <stdio.h>
#if defined(__SANITIZE_ADDRESS__)
#include <sanitizer/lsan_interface.h>
#endif

int main(int argc, char **argv)
{
    MPI_Init(&argc, &argv);
    int rank = 0, status = 1;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    apf_open_options options = {.quiet = 1};
    apf_run *run = NULL;
    if (argc != 2) {
        if (rank == 0) fprintf(stderr, "usage: api_restart CHECKPOINT\n");
    } else if (apf_open_checkpoint(MPI_COMM_WORLD, argv[1], NULL, NULL, 0, &options, &run) != APF_SUCCESS) {
        fprintf(stderr, "rank %d: apf_open_checkpoint failed:\n%s", rank, apf_open_error_text());
    } else {
        long first = apf_current_step(run);
        int stepped = APF_SUCCESS;
        while (stepped == APF_SUCCESS && apf_current_step(run) < apf_last_step(run)) stepped = apf_step(run, 97);
        int finished = apf_finish(run);
        if (stepped != APF_SUCCESS || finished != APF_SUCCESS)
            fprintf(stderr, "rank %d: the restarted run failed:\n%s", rank, apf_error_text(run));
        else
            status = 0;
        if (rank == 0 && status == 0) printf("restarted at step %ld, ended at step %ld\n", first, apf_current_step(run));
        apf_destroy(run);
    }
#if defined(__SANITIZE_ADDRESS__)
    __lsan_do_leak_check();
#endif
    MPI_Finalize();
    return status;
}

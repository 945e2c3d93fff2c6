/* Runs configs/case2_navigation.cfg through apfsim's C API on MPI_COMM_WORLD and prints
 * the final distance of the formation's centroid to its target.
 * usage: mpiexec -n 3 case2 CONFIG OUTPUT_DIR */
#include <apfsim/apfsim.h>

#include <stdio.h>

int main(int argc, char **argv)
{
    MPI_Init(&argc, &argv);
    int rank, status = 2;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    if (argc == 3) {
        apf_open_options options = {.output_dir = argv[2], .overwrite = 1, .quiet = 1};
        apf_run *run = NULL;
        status = apf_open_file(MPI_COMM_WORLD, argv[1], NULL, 0, &options, &run);
        if (status == APF_SUCCESS) status = apf_step(run, apf_last_step(run));
        apf_metrics metrics;
        if (status == APF_SUCCESS) status = apf_get_metrics(run, &metrics);
        if (status == APF_SUCCESS) status = apf_finish(run);
        if (rank == 0 && status == APF_SUCCESS)
            printf("apfsim %s: centroid distance %.6g at t = %g\n", apf_version(NULL, NULL, NULL),
                   metrics.centroid_distance, metrics.time);
        if (rank == 0 && status != APF_SUCCESS)
            fprintf(stderr, "%s", run ? apf_error_text(run) : apf_open_error_text());
        apf_destroy(run);
    } else if (rank == 0) {
        fprintf(stderr, "usage: case2 CONFIG OUTPUT_DIR\n");
    }
    MPI_Finalize();
    return status;
}

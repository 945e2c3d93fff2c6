/* What a driver of many runs (the sweep's members) takes from the library:
 * 1. apf_set_step_callback: case 2 (simulation.steps=500) stepped with a function after
 *    every step, which reads the metrics at each step and may not step, finish or
 *    checkpoint the run from inside; it is called once a step, with the step, and the
 *    files in DIR/callback are the executable's (the test after this one compares them);
 *    a callback that returns nonzero ends apf_step at its step;
 * 2. apf_open_options.no_files: the same run writes nothing (its directory is not made)
 *    and ends with the same metrics, bit for bit;
 * 3. the ends: apf_end_reason and apf_outcome after the finish; a refused open's kind
 *    and reason (apf_open_outcome, apf_open_reason): "invalid" for a bad configuration,
 *    "unstable" for a step the stability advisor refuses;
 * 4. the metrics of a run without edges (max_formation_error -HUGE_VAL) and the safety
 *    filter's ledger (SAFETY, filter on) against the same run without the filter.
 * usage: api_callback CASE2 DIR BAD_CONFIG SAFETY */
#include <apfsim/apfsim.h>

#include "api_check.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

typedef struct watch {
    long calls, last_step, stop_at;
    double last_distance;
    int inner_step, inner_finish, inner_checkpoint;
} watch;

static int after_step(apf_run *run, long step, void *user)
{
    watch *w = user;
    check("callback: one call a step, in order", step == w->last_step + 1 && step == apf_current_step(run));
    w->calls++;
    w->last_step = step;
    apf_metrics m;
    check("callback: metrics readable", apf_get_metrics(run, &m) == APF_SUCCESS && m.step == step);
    w->last_distance = m.centroid_distance;
    w->inner_step = apf_step(run, 1);
    w->inner_finish = apf_finish(run);
    w->inner_checkpoint = apf_write_checkpoint(run);
    return w->stop_at > 0 && step == w->stop_at;
}

static int same_bits(double a, double b) { return memcmp(&a, &b, sizeof a) == 0; }

int main(int argc, char **argv)
{
    api_test_init(&argc, &argv);
    if (argc != 5) {
        if (rank == 0) fprintf(stderr, "usage: api_callback CASE2 DIR BAD_CONFIG SAFETY\n");
        MPI_Finalize();
        return 2;
    }
    const char *case2 = argv[1], *bad = argv[3], *safety = argv[4];
    char dir[4096], none_dir[4096];
    snprintf(dir, sizeof dir, "%s/callback", argv[2]);
    snprintf(none_dir, sizeof none_dir, "%s/no_files", argv[2]);
    const char *steps[] = {"simulation.steps=500"};

    /* 1. step by step, with the files */
    apf_open_options with_files = {.output_dir = dir, .overwrite = 1, .quiet = 1};
    apf_run *run = NULL;
    check("open case 2", apf_open_file(MPI_COMM_WORLD, case2, steps, 1, &with_files, &run) == APF_SUCCESS);
    if (!run) {
        fprintf(stderr, "%s", apf_open_error_text());
        MPI_Finalize();
        return 2;
    }
    watch w = {.last_step = apf_current_step(run)};
    check("set the callback", apf_set_step_callback(run, after_step, &w) == APF_SUCCESS);
    check("step 200", apf_step(run, 200) == APF_SUCCESS && apf_current_step(run) == 200 && w.calls == 200);
    check("inside: no step", w.inner_step == APF_ERR_STATE);
    check("inside: no finish", w.inner_finish == APF_ERR_STATE);
    check("inside: no checkpoint", w.inner_checkpoint == APF_ERR_STATE);
    w.stop_at = 321;
    check("a nonzero return ends apf_step at its step",
          apf_step(run, 1000) == APF_SUCCESS && apf_current_step(run) == 321 && w.calls == 321);
    check("step to the end", apf_step(run, 1000) == APF_SUCCESS && apf_current_step(run) == 500 && w.calls == 500);
    apf_metrics end_files;
    apf_get_metrics(run, &end_files);
    check("the callback saw the end's metrics", same_bits(w.last_distance, end_files.centroid_distance));
    check("no filter: its ledger off", end_files.safety_on == 0 && isnan(end_files.safety_min_h));
    check("finish", apf_finish(run) == APF_SUCCESS);
    check("ended: completed", strcmp(apf_outcome(run), "completed") == 0 && strcmp(apf_end_reason(run), "completed") == 0);
    apf_destroy(run);

    /* 2. the same run without files */
    apf_open_options no_files = {.output_dir = none_dir, .overwrite = 1, .quiet = 1, .no_files = 1};
    run = NULL;
    check("open without files", apf_open_file(MPI_COMM_WORLD, case2, steps, 1, &no_files, &run) == APF_SUCCESS);
    if (run) {
        check("no checkpoint without files", apf_write_checkpoint(run) == APF_ERR_STATE);
        check("no files: step", apf_step(run, 500) == APF_SUCCESS);
        apf_metrics end_none;
        apf_get_metrics(run, &end_none);
        check("no files: the same end", end_none.steps_done == 500 && same_bits(end_none.time_done, end_files.time_done) &&
                                            same_bits(end_none.centroid_distance, end_files.centroid_distance) &&
                                            same_bits(end_none.max_formation_error, end_files.max_formation_error) &&
                                            same_bits(end_none.min_obstacle_clearance, end_files.min_obstacle_clearance));
        check("no files: finish", apf_finish(run) == APF_SUCCESS);
        apf_destroy(run);
    }
    MPI_Barrier(MPI_COMM_WORLD);
    struct stat st;
    check("no files: no directory", stat(none_dir, &st) != 0);

    /* 3. refused opens */
    run = NULL;
    check("a bad configuration", apf_open_file(MPI_COMM_WORLD, bad, NULL, 0, &no_files, &run) == APF_ERR_CONFIG);
    check("its kind: invalid", strcmp(apf_open_outcome(), "invalid") == 0);
    check("its reason without the prefix", strstr(apf_open_reason(), "simulation.steps") != NULL &&
                                                   strstr(apf_open_reason(), "apfsim: error") == NULL);
    const char *unstable[] = {"simulation.steps=120", "simulation.stability=refuse"};
    check("an unstable step", apf_open_file(MPI_COMM_WORLD, case2, unstable, 2, &no_files, &run) == APF_ERR_CONFIG);
    check("its kind: unstable", strcmp(apf_open_outcome(), "unstable") == 0);
    if (strcmp(apf_open_outcome(), "unstable") != 0) fprintf(stderr, "rank %d: got %s: %s\n", rank, apf_open_outcome(), apf_open_reason());
    check("an open that succeeds clears them",
          apf_open_file(MPI_COMM_WORLD, case2, steps, 1, &no_files, &run) == APF_SUCCESS &&
              apf_open_outcome()[0] == '\0' && apf_open_reason()[0] == '\0');
    apf_destroy(run);

    /* 4. the filter's ledger, against the same run without it; no edges */
    const char *filter_off[] = {"control.safety.type=\"none\"", "control.safety.deadlock=\"none\""};
    apf_metrics on = {0}, off = {0};
    for (int k = 0; k < 2; ++k) {
        run = NULL;
        if (apf_open_file(MPI_COMM_WORLD, safety, filter_off, 2 * k, &no_files, &run) != APF_SUCCESS) {
            check("open the safety case", 0);
            fprintf(stderr, "%s", apf_open_error_text());
            continue;
        }
        apf_step(run, apf_last_step(run));
        apf_get_metrics(run, k == 0 ? &on : &off);
        apf_destroy(run);
    }
    check("filter on: ledger", on.safety_on == 1 && on.safety_filtered_stages > 0 && isfinite(on.safety_min_h) &&
                                   on.safety_min_h >= 0 && on.safety_infeasible_stages >= 0);
    check("filter off: no ledger", off.safety_on == 0 && off.safety_filtered_stages == 0 && isnan(off.safety_min_h));
    check("the filter keeps bodies apart, contact without it",
          on.min_robot_separation >= 0 && off.robot_contacts > 0);
    check("no edges: max_formation_error -HUGE_VAL", on.max_formation_error == -HUGE_VAL);
    if (rank == 0)
        printf("safety: filtered %lld stages, min h %.6g, min separation %.6g; without: %lld contacts\n",
               (long long)on.safety_filtered_stages, on.safety_min_h, on.min_robot_separation,
               (long long)off.robot_contacts);

    return api_test_end("api_callback") == 0 ? 0 : 1;
}

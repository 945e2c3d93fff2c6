/* The C API (include/apfsim/apfsim.h) as a client uses it, against the shared libapfsim:
 * 1. the version call agrees with the header's APF_VERSION_*;
 * 2. an invalid configuration (a file, then text, then a bad override) returns
 *    APF_ERR_CONFIG with its file, line and key in apf_open_error_text, the same text on
 *    every rank, and the program goes on (no exit inside the library);
 * 3. CONFIG (case 2) stepped in pieces into DIR: at the steps of PROBES the owned robots'
 *    indices, positions and velocities are read (copied, and through the no-copy view),
 *    and after apf_finish each is compared with the row of that step of DIR/Robot<name>.dat
 *    parsed from the file (17 significant digits: equal as doubles); a checkpoint is
 *    written at step 250 (its file must be there). NAMES gives each
 *    global index's robot name.
 * 4. COLLISION (tests/runs/collision_last_rank.cfg: robot C of the last rank hits an
 *    obstacle) stepped to its end: APF_ERR_RUN with the collision in apf_error_text on
 *    every rank, and apf_finish returns it too; apf_outcome says "ended", then
 *    "collision" on every rank after apf_finish (case 2 "running", then "completed").
 * Every run is quiet: nothing of the library may reach stderr (the test rejects it).
 * usage: test_api CONFIG DIR BAD_CONFIG NAMES COLLISION (e.g. NAMES "A,B,C") */
#include <apfsim/apfsim.h>

#include "api_check.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>


enum { PROBES = 5, MAX_OWNED = 64 };
static const long probe_steps[PROBES] = {0, 1, 7, 250, 2000};

typedef struct probe {
    long step;
    double t;
    int n;
    int64_t index[MAX_OWNED];
    double position[2 * MAX_OWNED], velocity[2 * MAX_OWNED];
} probe;

/* the row of DIR/Robot<name>.dat at time t: x vx y vy (columns t x vx y vy); 0 if found */
static int read_row(const char *dir, const char *name, long step, double row[5])
{
    char path[1024];
    snprintf(path, sizeof path, "%s/Robot%s.dat", dir, name);
    FILE *f = fopen(path, "r");
    if (!f) return -1;
    char line[1024];
    long data_row = -1;
    int found = -1;
    while (fgets(line, sizeof line, f)) {
        if (line[0] == '#') continue;
        if (++data_row != step) continue;
        char *at = line;
        for (int k = 0; k < 5; ++k)
            row[k] = strtod(at, &at);
        found = 0;
        break;
    }
    fclose(f);
    return found;
}

static void check_bad_open(const char *bad_config)
{
    apf_run *run = (apf_run *)&failures; /* must be set to NULL */
    apf_open_options quiet = {.quiet = 1};
    int status = apf_open_file(MPI_COMM_WORLD, bad_config, NULL, 0, &quiet, &run);
    check("a bad file: APF_ERR_CONFIG", status == APF_ERR_CONFIG);
    check("a bad file: no handle", run == NULL);
    const char *text = apf_open_error_text();
    char expected[1024];
    snprintf(expected, sizeof expected, "%s:2: simulation.steps: expected a whole number >= 1, got -5", bad_config);
    check("a bad file: its file, line and key in the error text", strstr(text, expected) != NULL);
    if (!strstr(text, expected)) fprintf(stderr, "rank %d: got \"%s\"\n", rank, text);

    const char *bad_text = "simulation: { t_end = 1.0; steps = 100; };\n"
                           "potential: { type = \"navigation\"; target = [2.5, 2.5]; kappa = 1.6;\n"
                           "  workspace = { center = [0.0, 0.0]; radius = 5.2; }; };\n"
                           "control: { law = \"normalized\"; gain = -1.0; };\n"
                           "robots = ( { name = \"A\"; position = [-2.0, -4.0]; } );\n";
    status = apf_open_text(MPI_COMM_WORLD, bad_text, "bad_text", NULL, 0, &quiet, &run);
    check("bad text: APF_ERR_CONFIG", status == APF_ERR_CONFIG && run == NULL);
    check("bad text: its name, line and key", strstr(apf_open_error_text(), "bad_text:4: control.gain") != NULL);
    if (!strstr(apf_open_error_text(), "bad_text:4: control.gain"))
        fprintf(stderr, "rank %d: got \"%s\"\n", rank, apf_open_error_text());
}

int main(int argc, char **argv)
{
    api_test_init(&argc, &argv);
    if (argc != 6) {
        if (rank == 0) fprintf(stderr, "usage: test_api CONFIG DIR BAD_CONFIG NAMES COLLISION\n");
        MPI_Finalize();
        return 2;
    }
    const char *config = argv[1], *dir = argv[2];
    char *names[64];
    int n_names = 0;
    for (char *name = strtok(argv[4], ","); name && n_names < 64; name = strtok(NULL, ","))
        names[n_names++] = name;

    /* 1. version */
    int major = -1, minor = -1, patch = -1;
    const char *version = apf_version(&major, &minor, &patch);
    check("apf_version's numbers are the header's",
          major == APF_VERSION_MAJOR && minor == APF_VERSION_MINOR && patch == APF_VERSION_PATCH);
    check("apf_version's string is the header's", strcmp(version, APF_VERSION_STRING) == 0);

    /* 2. errors without an exit */
    check_bad_open(argv[3]);
    apf_run *run = NULL;
    const char *bad_override[] = {"simulation.steps=many"};
    int status = apf_open_file(MPI_COMM_WORLD, config, bad_override, 1, &(apf_open_options){.quiet = 1}, &run);
    check("a bad override: APF_ERR_CONFIG", status == APF_ERR_CONFIG && run == NULL);
    check("a bad override: its key", strstr(apf_open_error_text(), "simulation.steps") != NULL);

    /* 3. case 2 in pieces */
    const char *overrides[] = {"simulation.t_end=1.0", "simulation.steps=2000"};
    apf_open_options options = {.output_dir = dir, .overwrite = 1, .quiet = 1};
    status = apf_open_file(MPI_COMM_WORLD, config, overrides, 2, &options, &run);
    check("open case 2", status == APF_SUCCESS && run != NULL);
    if (status != APF_SUCCESS) fprintf(stderr, "%s", apf_open_error_text());
    probe probes[PROBES];
    if (status == APF_SUCCESS) {
        check("3 robots", apf_robot_count(run) == 3 && apf_last_step(run) == 2000);
        check("at step 0 after open", apf_current_step(run) == 0 && apf_current_time(run) == 0.0);
        int sum = apf_owned_count(run), all = 0;
        MPI_Allreduce(&sum, &all, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
        check("the owned counts add up to the robots", all == 3 && sum <= MAX_OWNED);
        check("a too short array is refused", apf_owned_positions(run, probes[0].position, sum - 1) == APF_ERR_ARGUMENT);
        for (int k = 0; k < PROBES && status == APF_SUCCESS; ++k) {
            probe *pr = &probes[k];
            if (k == 3) status = apf_step_to_time(run, 250 * 0.0005 + 1e-12); /* to step 250 by time */
            else status = apf_step(run, probe_steps[k] - apf_current_step(run));
            check("a piece", status == APF_SUCCESS);
            pr->step = apf_current_step(run);
            pr->t = apf_current_time(run);
            check("the piece ends at its step", pr->step == probe_steps[k]);
            pr->n = apf_owned_count(run);
            check("indices", apf_owned_indices(run, pr->index, MAX_OWNED) == APF_SUCCESS);
            check("positions", apf_owned_positions(run, pr->position, MAX_OWNED) == APF_SUCCESS);
            check("velocities", apf_owned_velocities(run, pr->velocity, MAX_OWNED) == APF_SUCCESS);
            const double *states = apf_owned_states(run);
            for (int r = 0; r < pr->n; ++r)
                check("the no-copy view holds x y vx vy",
                      states[APF_STATE_PER_ROBOT * r] == pr->position[2 * r] &&
                          states[APF_STATE_PER_ROBOT * r + 1] == pr->position[2 * r + 1] &&
                          states[APF_STATE_PER_ROBOT * r + 2] == pr->velocity[2 * r] &&
                          states[APF_STATE_PER_ROBOT * r + 3] == pr->velocity[2 * r + 1]);
            for (int r = 1; r < pr->n; ++r)
                check("indices increase", pr->index[r] > pr->index[r - 1]);
            if (pr->step == 250) { /* a checkpoint now, between pieces */
                check("a checkpoint", apf_write_checkpoint(run) == APF_SUCCESS);
                char path[1024];
                snprintf(path, sizeof path, "%s/checkpoint.bin", dir);
                FILE *f = fopen(path, "rb");
                check("the checkpoint's file", f != NULL);
                if (f) fclose(f);
            }
        }
        apf_metrics metrics;
        check("metrics", apf_get_metrics(run, &metrics) == APF_SUCCESS);
        check("metrics: at the last step, all done", metrics.step == 2000 && metrics.steps_done == 2000);
        check("metrics: finite", isfinite(metrics.centroid_distance) && isfinite(metrics.max_formation_error) &&
                                     isfinite(metrics.min_obstacle_clearance));
        check("metrics: contact off (no bodies), no limit", metrics.min_robot_separation == HUGE_VAL &&
                                                            metrics.robot_contacts == 0 && metrics.saturated_stages == 0);
        check("a step past the end does nothing", apf_step(run, 5) == APF_SUCCESS && apf_current_step(run) == 2000);
        check("outcome before finish: running", strcmp(apf_outcome(run), "running") == 0);
        check("finish", apf_finish(run) == APF_SUCCESS);
        check("outcome after finish: completed", strcmp(apf_outcome(run), "completed") == 0);
        check("a step after finish: APF_ERR_STATE", apf_step(run, 1) == APF_ERR_STATE);
        check("finish again returns the first's", apf_finish(run) == APF_SUCCESS);
        apf_destroy(run);
        MPI_Barrier(MPI_COMM_WORLD); /* every rank's files are closed */
        int compared = 0;
        for (int k = 0; k < PROBES; ++k) {
            for (int r = 0; r < probes[k].n; ++r) {
                double row[5];
                int64_t index = probes[k].index[r];
                int found = index < n_names && read_row(dir, names[index], probes[k].step, row) == 0;
                check("the row of the step is in the file", found);
                if (!found) continue;
                ++compared;
                int same = row[0] == probes[k].t && row[1] == probes[k].position[2 * r] &&
                           row[2] == probes[k].velocity[2 * r] && row[3] == probes[k].position[2 * r + 1] &&
                           row[4] == probes[k].velocity[2 * r + 1];
                check("the API's state is the file's row", same);
                if (!same)
                    fprintf(stderr, "rank %d: robot %s step %ld: api %.17g %.17g %.17g %.17g, file %.17g %.17g %.17g %.17g\n",
                            rank, names[index], probes[k].step, probes[k].position[2 * r], probes[k].velocity[2 * r],
                            probes[k].position[2 * r + 1], probes[k].velocity[2 * r + 1], row[1], row[2], row[3], row[4]);
            }
        }
        int total = 0;
        MPI_Allreduce(&compared, &total, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
        check("every robot compared at every probe", total == 3 * PROBES);
        if (rank == 0) printf("test_api: %d robot states compared with the files\n", total);
    }
    /* 4. a run that fails */
    char collision_dir[1024];
    snprintf(collision_dir, sizeof collision_dir, "%s_collision", dir);
    apf_open_options collision_options = {.output_dir = collision_dir, .overwrite = 1, .quiet = 1};
    status = apf_open_file(MPI_COMM_WORLD, argv[5], NULL, 0, &collision_options, &run);
    check("open the collision", status == APF_SUCCESS);
    if (status == APF_SUCCESS) {
        status = apf_step(run, 100);
        while (status == APF_SUCCESS && apf_current_step(run) < apf_last_step(run))
            status = apf_step(run, 100);
        check("the collision: APF_ERR_RUN", status == APF_ERR_RUN);
        const char *text = apf_error_text(run);
        check("the collision in the error text on every rank", strstr(text, "robot C hit obstacle 1") != NULL);
        if (!strstr(text, "robot C hit obstacle 1")) fprintf(stderr, "rank %d: got \"%s\"\n", rank, text);
        check("a step after the failure returns it", apf_step(run, 1) == APF_ERR_RUN);
        check("outcome after the failure: ended", strcmp(apf_outcome(run), "ended") == 0);
        check("finish returns the failure", apf_finish(run) == APF_ERR_RUN);
        check("outcome after finish: collision on every rank", strcmp(apf_outcome(run), "collision") == 0);
        apf_destroy(run);
    }

    return api_test_end("test_api") ? 1 : 0;
}

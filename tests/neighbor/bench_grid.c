/* A benchmark driver until the config layer generates robots (issue 8): builds in memory
 * the run that `layout = "grid"` and `edges = { type = "radius"; radius = 1.5; }` will
 * describe, and runs it through the real time loop (sim_build, sim_run) without the
 * config parser (whose explicit-list checks are quadratic today).
 *
 *   bench_grid ROWS COLS STEPS [-q] [KEY=VALUE ...]
 *
 * Robot k = row * COLS + col at (col, row), named r<k>; edges to the 4 axis and 4
 * diagonal neighbours in sorted (i, j) order, rest lengths = initial lengths; the base
 * configuration is a quadratic well with the gradient law, output "none", t_end = 1;
 * KEY=VALUE are --set overrides applied to it (e.g. simulation.exchange="allgather").
 *
 *   bench_grid ROWS COLS --plan P1,P2,...
 *
 * runs nothing: for each rank count P it builds every rank's ghost plan (partition.c, no
 * MPI) and prints ghosts, neighbour ranks and bytes sent per rank per RK4 step (4
 * exchanges of 32 bytes per robot sent), min / avg / max over ranks, beside Allgather's. */
#define _POSIX_C_SOURCE 200809L
#include "config/config.h"
#include "parallel/exchange.h"
#include "swarm/partition.h"
#include "run/duties.h"
#include "run/sim.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static const char *const base =
    "simulation: { t_end = 1.0; steps = 10; output_format = \"none\"; output_dir = \"out/bench_grid\"; };\n"
    "potential: { type = \"quadratic\"; target = [0.0, 0.0]; };\n"
    "control: { law = \"gradient\"; gain = 1.0; damping = 2.0; };\n"
    "formation: { stiffness = 50.0; damping = 0.0; rest_length = \"initial\";\n"
    "             edges = ( [\"a\", \"b\"] ); };\n"
    "robots = ( { name = \"a\"; position = [0.0, 0.0]; }, { name = \"b\"; position = [1.0, 0.0]; } );\n";

/* The ghost plans of every rank for each P of the comma-separated list. */
static int print_plans(const apf_params *p, const char *list)
{
    formation form;
    if (formation_init(&form, p) != 0) return 2;
    printf("| P | robots per rank | ghosts per rank min / avg / max | neighbour ranks max | bytes sent per "
           "rank per step, neighbor: avg / max | allgather |\n|---|---|---|---|---|---|\n");
    for (const char *at = list; *at;) {
        char *end;
        long size = strtol(at, &end, 10);
        if (end == at || size < 1 || size > p->n_robots) return 2;
        long ghost_min = p->n_robots, ghost_max = 0, ghost_sum = 0, sent_max = 0, sent_sum = 0, nb_max = 0;
        for (int r = 0; r < size; ++r) {
            partition pt;
            if (partition_build(&pt, p, &form, (int)size, r, false) != 0) return 2;
            long ghosts = partition_ghosts(&pt), sent = 0;
            for (int b = 0; b < pt.n_neighbors; ++b)
                sent += pt.send_count[b];
            sent *= 4 * 4 * (long)sizeof(double); /* 4 exchanges of 4 doubles per step */
            ghost_min = ghosts < ghost_min ? ghosts : ghost_min;
            ghost_max = ghosts > ghost_max ? ghosts : ghost_max;
            ghost_sum += ghosts;
            sent_max = sent > sent_max ? sent : sent_max;
            sent_sum += sent;
            nb_max = pt.n_neighbors > nb_max ? pt.n_neighbors : nb_max;
            partition_destroy(&pt);
        }
        double per_rank = (double)p->n_robots / (double)size;
        printf("| %ld | %.0f | %ld / %.1f / %ld | %ld | %.0f / %ld | %.0f |\n", size, per_rank, ghost_min,
               (double)ghost_sum / (double)size, ghost_max, nb_max, (double)sent_sum / (double)size, sent_max,
               per_rank * (double)(size - 1) * 4 * 4 * sizeof(double));
        fflush(stdout);
        at = *end == ',' ? end + 1 : end;
    }
    formation_destroy(&form);
    return 0;
}

int main(int argc, char **argv)
{
    if (exchange_start(&argc, &argv) != 0) return 2;
    int status = 2;
    if (argc < 4) {
        if (exchange_rank(exchange_world()) == 0) fprintf(stderr, "usage: bench_grid ROWS COLS STEPS [KEY=VALUE ...]\n");
        goto done;
    }
    long rows = strtol(argv[1], NULL, 10), cols = strtol(argv[2], NULL, 10);
    long steps = strtol(argv[3], NULL, 10);
    if (strcmp(argv[3], "--plan") == 0) steps = 1;
    if (rows < 1 || cols < 2 || steps < 1 || rows * cols > 100000000) {
        if (exchange_rank(exchange_world()) == 0) fprintf(stderr, "bench_grid: bad ROWS COLS STEPS\n");
        goto done;
    }
    char path[] = "/tmp/apfsim_bench_XXXXXX";
    int fd = mkstemp(path);
    FILE *file = fd >= 0 ? fdopen(fd, "w") : NULL;
    if (!file) goto done;
    fputs(base, file);
    fclose(file);
    char steps_set[64];
    snprintf(steps_set, sizeof steps_set, "simulation.steps=%ld", steps);
    const char *overrides[64];
    int n_overrides = 0;
    overrides[n_overrides++] = steps_set;
    bool quiet = false;
    const char *plan = NULL;
    for (int i = 3; i < argc && n_overrides < 64; ++i) {
        if (i == 3 && strcmp(argv[i], "--plan") == 0 && i + 1 < argc) {
            plan = argv[++i];
            steps = 1;
            continue;
        }
        if (i == 3) continue; /* STEPS */
        if (strcmp(argv[i], "-q") == 0)
            quiet = true;
        else
            overrides[n_overrides++] = argv[i];
    }

    sim s;
    memset(&s, 0, sizeof s);
    s.comm = exchange_world();
    diagnostics diag;
    diagnostics_init(&diag);
    int loaded = config_load(path, overrides, n_overrides, &s.params, &diag);
    remove(path);
    if (!exchange_all_ok(exchange_world(), loaded == 0)) {
        if (exchange_rank(exchange_world()) == 0) diagnostics_print(&diag, stderr);
        diagnostics_destroy(&diag);
        goto done;
    }
    diagnostics_destroy(&diag);

    s.options = (sim_options){.quiet = quiet, .overwrite = true}; /* a benchmark reruns into its own directory */
    double started = exchange_wtime();
    apf_params *p = &s.params;
    int n = (int)(rows * cols);
    apf_robot *robots = calloc((size_t)n, sizeof *robots);
    int(*edges)[2] = calloc(4 * (size_t)n, sizeof *edges);
    if (!robots || !edges) {
        fprintf(stderr, "bench_grid: out of memory\n");
        exchange_abort(exchange_world(), 2);
    }
    int m = 0;
    for (long r = 0; r < rows; ++r)
        for (long c = 0; c < cols; ++c) {
            int k = (int)(r * cols + c);
            snprintf(robots[k].name, sizeof robots[k].name, "r%d", k);
            robots[k].position[0] = (double)c;
            robots[k].position[1] = (double)r;
            robots[k].mass = 1.0;
            /* the larger neighbours, in increasing index */
            if (c + 1 < cols) edges[m][0] = k, edges[m++][1] = k + 1;
            if (r + 1 < rows) {
                if (c > 0) edges[m][0] = k, edges[m++][1] = (int)(k + cols - 1);
                edges[m][0] = k, edges[m++][1] = (int)(k + cols);
                if (c + 1 < cols) edges[m][0] = k, edges[m++][1] = (int)(k + cols + 1);
            }
        }
    free(p->robots);
    free(p->edges);
    p->robots = robots;
    p->n_robots = n;
    p->edges = edges;
    p->n_edges = m;
    p->target[0] = (double)cols;
    p->target[1] = (double)rows;
    snprintf(p->config_path, sizeof p->config_path, "bench_grid %ld x %ld", rows, cols);
    if (plan) {
        status = print_plans(&s.params, plan);
        params_destroy(&s.params);
        goto done;
    }
    status = sim_build(&s);
    if (status == 0 && duties_add_standard(&s) != 0) status = 1;
    double setup = exchange_max(exchange_world(), exchange_wtime() - started);
    if (exchange_rank(exchange_world()) == 0) printf("bench_grid: %d robots, %d edges, setup %.3f s\n", n, m, setup);
    struct timespec cpu0, cpu1;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &cpu0);
    double wall0 = exchange_wtime();
    if (status == 0) status = sim_run(&s);
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &cpu1);
    /* the machine may be shared: the processor time each rank got, beside the wall time */
    double cpu = (double)(cpu1.tv_sec - cpu0.tv_sec) + 1e-9 * (double)(cpu1.tv_nsec - cpu0.tv_nsec);
    double wall = exchange_max(exchange_world(), exchange_wtime() - wall0), cpu_max = exchange_max(exchange_world(), cpu);
    if (exchange_rank(exchange_world()) == 0 && status == 0)
        printf("bench_grid: run %.3f s wall, %.3f s processor time (max over ranks): %.4g M robot-stages per "
               "wall second, %.4g M per processor second and rank\n",
               wall, cpu_max, 4e-6 * (double)steps * n / wall,
               4e-6 * (double)steps * n / cpu_max / exchange_size(exchange_world()));
    sim_destroy(&s);
done:
    exchange_stop();
    return status;
}

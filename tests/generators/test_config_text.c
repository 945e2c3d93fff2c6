/* config_load_text (a configuration from memory) with generator groups and --set
 * overrides of their keys; xoshiro256** against the first outputs of its reference
 * implementation for a state from splitmix64(0), computed independently in Python
 * (tests/generators/check_generated.py's Xoshiro256ss). */
#include "config/config.h"
#include "swarm/layout.h"

#include <stdio.h>
#include <string.h>

static int failures;
#define test_cond(what, cond)                                                                                  \
    do {                                                                                                       \
        bool ok_ = (cond);                                                                                     \
        printf("%s %s\n", ok_ ? "ok  " : "FAIL", what);                                                        \
        failures += !ok_;                                                                                      \
    } while (0)

static const char *grid = "simulation = { t_end = 1.0; steps = 10; };\n"
                          "potential = { type = \"quadratic\"; };\n"
                          "formation = { edges = { type = \"radius\"; radius = 1.5; }; };\n"
                          "robots = { layout = \"grid\"; rows = 3; cols = 3; spacing = 1.0; };\n";

int main(void)
{
    apf_params p;
    diagnostics diag;
    diagnostics_init(&diag);
    int status = config_load_text(grid, "memory.cfg", NULL, 0, &p, &diag);
    test_cond("a 3 x 3 grid from text loads", status == 0 && diag.count == 0);
    test_cond("9 robots named r0 .. r8", p.n_robots == 9 && strcmp(p.robots[8].name, "r8") == 0);
    /* 3 x 2 x 2 axis + 2 x 2 x 2 diagonal */
    test_cond("radius 1.5: 12 axis and 8 diagonal edges", p.n_edges == 20);
    test_cond("the first edges in sorted order", p.edges[0][0] == 0 && p.edges[0][1] == 1 && p.edges[1][1] == 3);
    params_destroy(&p);

    const char *overrides[] = {"robots.cols=5", "formation.edges.radius=1.1"};
    status = config_load_text(grid, "memory.cfg", overrides, 2, &p, &diag);
    test_cond("--set robots.cols=5, formation.edges.radius=1.1", status == 0 && p.n_robots == 15);
    test_cond("3 x 5 grid, radius 1.1: 22 axis edges", p.n_edges == 22);
    params_destroy(&p);

    const char *nearest = "simulation = { t_end = 1.0; steps = 10; };\n"
                          "potential = { type = \"quadratic\"; };\n"
                          "formation = { edges = { type = \"nearest\"; k = 1; }; };\n"
                          "robots = { layout = \"grid\"; rows = 3; cols = 3; spacing = 1.0; };\n";
    const char *wide[] = {"robots.cols=5"};
    status = config_load_text(nearest, "memory.cfg", wide, 1, &p, &diag);
    /* k = 1 on a 3 x 5 grid: each robot's lowest-index axis neighbour, made symmetric */
    test_cond("nearest 1 on a 3 x 5 grid: 14 edges (a spanning tree of the ties)", status == 0 && p.n_edges == 14);
    params_destroy(&p);

    const char *bad[] = {"formation.edges.radius=2"};
    status = config_load_text(grid, "memory.cfg", bad, 1, &p, &diag);
    test_cond("--set a radius key after switching nothing: accepted", status == 0);
    params_destroy(&p);
    const char *wrong[] = {"formation.edges.type=delaunay"};
    diagnostics_destroy(&diag);
    diagnostics_init(&diag);
    status = config_load_text(grid, "memory.cfg", wrong, 1, &p, &diag);
    test_cond("radius given with type delaunay: refused", status != 0 && diag.count == 1);
    if (diag.count) printf("     (%s)\n", diag.messages[0]);
    params_destroy(&p);
    diagnostics_destroy(&diag);

    layout_rng rng;
    layout_rng_seed(&rng, 0);
    uint64_t first = layout_rng_next(&rng), second = layout_rng_next(&rng);
    printf("     xoshiro256** seed 0: %llu %llu\n", (unsigned long long)first, (unsigned long long)second);
    test_cond("xoshiro256** seed 0, first two outputs",
              first == 11091344671253066420ULL && second == 13793997310169335082ULL);

    printf("test_config_text: %d failed\n", failures);
    return failures ? 1 : 0;
}

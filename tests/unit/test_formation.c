/* Unit tests of the formation forces: equal and opposite on every edge, zero sum, the
 * penalty formula, and independence of which robots a rank owns. */
#define _POSIX_C_SOURCE 200809L
#include "apfsim/dynamics.h"
#include "apfsim/formation.h"

#include "check.h"
#include "test_util.h"

#include <math.h>
#include <string.h>

enum { N_ROBOTS = 9 };

static void random_states(double *states, int n)
{
    for (int i = 0; i < n; ++i) {
        states[4 * i + 0] = test_uniform(-5, 5);
        states[4 * i + 1] = test_uniform(-5, 5);
        states[4 * i + 2] = test_uniform(-2, 2);
        states[4 * i + 3] = test_uniform(-2, 2);
    }
}

int main(void)
{
    /* 9 robots, an irregular graph given by names, k_d > 0 and "initial" rest lengths */
    apf_params params;
    load_config_text(
        "simulation: { t_end = 1.0; steps = 10; };\n"
        "potential: { type = \"quadratic\"; };\n"
        "formation: { stiffness = 250.0; damping = 7.5; rest_length = \"initial\";\n"
        "  edges = ( [\"r0\",\"r1\"], [\"r1\",\"r2\"], [\"r2\",\"r0\"], [\"r3\",\"r1\"], [\"r4\",\"r5\"],\n"
        "            [\"r5\",\"r6\"], [\"r6\",\"r7\"], [\"r7\",\"r8\"], [\"r8\",\"r0\"], [\"r4\",\"r2\"],\n"
        "            [\"r3\",\"r7\"] ); };\n"
        "robots = ( { name = \"r0\"; position = [0.0, 0.0]; }, { name = \"r1\"; position = [1.0, 0.0]; },\n"
        "  { name = \"r2\"; position = [0.5, 0.8]; }, { name = \"r3\"; position = [2.0, 1.0]; },\n"
        "  { name = \"r4\"; position = [-1.0, 1.0]; }, { name = \"r5\"; position = [-2.0, 0.0]; },\n"
        "  { name = \"r6\"; position = [-1.5, -1.5]; }, { name = \"r7\"; position = [0.0, -2.0]; },\n"
        "  { name = \"r8\"; position = [1.5, -1.0]; } );\n",
        &params);
    formation form;
    check(formation_init(&form, &params) == 0, "formation_init");
    check(form.n_edges == 11, "11 edges from the list");
    check(fabs(form.rest_length[3] - hypot(1.0, 1.0)) < 1e-15, "initial rest length of edge r3-r1");

    double states[4 * N_ROBOTS], force[2 * N_ROBOTS], part[2 * N_ROBOTS];
    double worst_sum = 0, scale = 0;
    int independent = 1;
    for (int trial = 0; trial < 200; ++trial) {
        random_states(states, N_ROBOTS);
        formation_forces(&form, states, 0, N_ROBOTS, force);
        double sx = 0, sy = 0;
        for (int i = 0; i < N_ROBOTS; ++i) {
            sx += force[2 * i];
            sy += force[2 * i + 1];
            scale = check_max(scale, fabs(force[2 * i]) + fabs(force[2 * i + 1]));
        }
        worst_sum = check_max(worst_sum, hypot(sx, sy));
        /* any block of robots, as a rank would own it, gets bitwise the same forces */
        for (int first = 0; first < N_ROBOTS; first += 2) {
            int count = first + 3 <= N_ROBOTS ? 3 : N_ROBOTS - first;
            formation_forces(&form, states, first, count, part);
            if (memcmp(part, force + 2 * first, 2 * (size_t)count * sizeof *part) != 0) independent = 0;
        }
    }
    printf("forces sum: worst |sum f_i| = %.3g with |f_i| up to %.3g\n", worst_sum, scale);
    check(worst_sum <= 1e-12 * scale, "formation forces sum to zero (worst %.3g)", worst_sum);
    check(independent, "forces do not depend on the block a rank owns (bitwise)");

    /* one edge: f_i = -f_j exactly, and the penalty formula */
    apf_params pair;
    load_config_text(
        "simulation: { t_end = 1.0; steps = 10; };\n"
        "potential: { type = \"quadratic\"; };\n"
        "formation: { stiffness = 3.0; damping = 0.5; rest_length = 2.0; };\n"
        "robots = ( { name = \"A\"; position = [0.0, 0.0]; }, { name = \"B\"; position = [1.0, 0.0]; } );\n",
        &pair);
    formation two;
    formation_init(&two, &pair);
    int opposite = 1;
    for (int trial = 0; trial < 100; ++trial) {
        random_states(states, 2);
        formation_forces(&two, states, 0, 2, force);
        if (force[0] != -force[2] || force[1] != -force[3]) opposite = 0;
    }
    check(opposite, "one edge: the two forces are exactly opposite");
    double s2[8] = {1.0, 2.0, 0.5, -0.25, -1.0, 0.5, 0.0, 1.0}; /* r = (2, 1.5), dv = (0.5, -1.25) */
    formation_forces(&two, s2, 0, 2, force);
    double c = 2.0 * 2.0 + 1.5 * 1.5 - 4.0, cdot = 2 * (2.0 * 0.5 + 1.5 * -1.25);
    double magnitude = 3.0 * c + 0.5 * cdot;
    check(fabs(force[0] - magnitude * 2.0) < 1e-14 && fabs(force[1] - magnitude * 1.5) < 1e-14,
          "penalty (k_s C + k_d Cdot) r: got (%g, %g), expected (%g, %g)", force[0], force[1],
          magnitude * 2.0, magnitude * 1.5);
    check(fabs(formation_edge_error(&two, s2, 0) - (2.5 - 2.0)) < 1e-15, "edge error |r| - d");

    formation_destroy(&two);
    params_destroy(&pair);
    formation_destroy(&form);
    params_destroy(&params);
    return check_report("test_formation");
}

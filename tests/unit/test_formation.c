/* Unit tests of the formation forces: equal and opposite on every edge, zero sum, the
 * penalty formula, and independence of which robots a rank owns (every partition, both
 * kinds, 1 to 5 ranks, bitwise), against a sum over each robot's own incident edges. */
#define _POSIX_C_SOURCE 200809L
#include "integrate/dynamics.h"
#include "model/formation.h"
#include "swarm/partition.h"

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

/* The whole formation's forces: each rank's part over its local copy of the states. */
static void whole_forces(const formation *form, const apf_params *params, const double *states, double *force)
{
    partition pt;
    partition_build(&pt, params, form, 1, 0, false);
    double local[4 * N_ROBOTS];
    for (int l = 0; l < pt.n_local; ++l)
        memcpy(local + 4 * l, states + 4 * pt.global[l], 4 * sizeof *local);
    double f[2 * N_ROBOTS];
    formation_part_forces(&pt.part, local, pt.n_local, f);
    for (int l = 0; l < pt.n_owned; ++l) {
        force[2 * pt.global[l]] = f[2 * l];
        force[2 * pt.global[l] + 1] = f[2 * l + 1];
    }
    partition_destroy(&pt);
}

/* Every robot's force summed over its own edges in edge order (the definition), from the
 * whole formation's incidence. */
static void incident_forces(const formation *form, const double *states, double *force)
{
    for (int i = 0; i < form->n_robots; ++i) {
        const double *si = states + 4 * i;
        double fx = 0, fy = 0;
        for (int slot = form->incident_start[i]; slot < form->incident_start[i + 1]; ++slot) {
            const double *sj = states + 4 * form->incident_other[slot];
            double d = form->rest_length[form->incident_edge[slot]];
            double rx = si[0] - sj[0], ry = si[1] - sj[1];
            double c = rx * rx + ry * ry - d * d;
            double cdot = 2 * (rx * (si[2] - sj[2]) + ry * (si[3] - sj[3]));
            double magnitude = form->stiffness * c + form->damping * cdot;
            fx += magnitude * rx;
            fy += magnitude * ry;
        }
        force[2 * i] = fx;
        force[2 * i + 1] = fy;
    }
}

/* Rank r of size's owned forces, from its local states; 1 if bitwise equal to force. */
static int part_matches(const formation *form, const apf_params *params, int size, int r, bool replicated,
                        const double *states, const double *force)
{
    partition pt;
    if (partition_build(&pt, params, form, size, r, replicated) != 0) return 0;
    double local[4 * N_ROBOTS], f[2 * N_ROBOTS];
    for (int l = 0; l < pt.n_local; ++l)
        memcpy(local + 4 * l, states + 4 * pt.global[l], 4 * sizeof *local);
    formation_part_forces(&pt.part, local, pt.n_local, f);
    int same = 1;
    for (int l = pt.offset; l < pt.offset + pt.n_owned; ++l)
        if (memcmp(f + 2 * l, force + 2 * pt.global[l], 2 * sizeof *f) != 0) same = 0;
    partition_destroy(&pt);
    return same;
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
        whole_forces(&form, &params, states, force);
        incident_forces(&form, states, part);
        if (memcmp(part, force, sizeof force) != 0) independent = 0;
        double sx = 0, sy = 0;
        for (int i = 0; i < N_ROBOTS; ++i) {
            sx += force[2 * i];
            sy += force[2 * i + 1];
            scale = check_max(scale, fabs(force[2 * i]) + fabs(force[2 * i + 1]));
        }
        worst_sum = check_max(worst_sum, hypot(sx, sy));
        /* every rank of every partition gets bitwise the same forces for its robots */
        for (int size = 1; size <= 5; ++size)
            for (int r = 0; r < size; ++r)
                for (int replicated = 0; replicated < 2; ++replicated)
                    if (!part_matches(&form, &params, size, r, replicated, states, force)) independent = 0;
    }
    printf("forces sum: worst |sum f_i| = %.3g with |f_i| up to %.3g\n", worst_sum, scale);
    check(worst_sum <= 1e-12 * scale, "formation forces sum to zero (worst %.3g)", worst_sum);
    check(independent, "forces are the incident-edge sums and do not depend on the partition (bitwise)");

    /* the ghost plan of one partition: ghosts are exactly the far ends of owned edges,
     * and what a rank sends each neighbour is what that neighbour holds as ghosts */
    int plan_ok = 1;
    for (int size = 2; size <= 5; ++size) {
        partition pts[5];
        for (int r = 0; r < size; ++r)
            partition_build(&pts[r], &params, &form, size, r, false);
        int owned_total = 0;
        for (int r = 0; r < size; ++r) {
            owned_total += pts[r].n_owned;
            int expected = 0;
            for (int i = 0; i < N_ROBOTS; ++i) {
                if (pts[r].owner[i] == r) continue;
                int reached = 0;
                for (int e = 0; e < form.n_edges; ++e) {
                    int a = form.edges[e][0], b = form.edges[e][1];
                    if ((a == i && pts[r].owner[b] == r) || (b == i && pts[r].owner[a] == r)) reached = 1;
                }
                expected += reached;
            }
            if (partition_ghosts(&pts[r]) != expected) plan_ok = 0;
            for (int k = 0, sent = 0; k < pts[r].n_neighbors; ++k) {
                int q = pts[r].neighbors[k], at = 0, count = 0;
                for (int b = 0; b < pts[q].n_neighbors; ++b) {
                    if (pts[q].neighbors[b] == r) count = pts[q].recv_count[b];
                    if (pts[q].neighbors[b] < r) at += pts[q].recv_count[b];
                }
                if (count != pts[r].send_count[k]) plan_ok = 0;
                for (int c = 0; c < count && c < pts[r].send_count[k]; ++c)
                    if (pts[r].global[pts[r].send_local[sent + c]] != pts[q].global[pts[q].n_owned + at + c])
                        plan_ok = 0;
                sent += pts[r].send_count[k];
            }
        }
        int counts_ok = 1;
        for (int r = 0; r < size; ++r)
            if (pts[r].n_owned < N_ROBOTS / size || pts[r].n_owned > N_ROBOTS / size + 1) counts_ok = 0;
        check(owned_total == N_ROBOTS && counts_ok, "%d ranks: every robot owned once, equal counts +-1",
              size);
        for (int r = 0; r < size; ++r)
            partition_destroy(&pts[r]);
    }
    check(plan_ok, "ghost plans: ghosts = far ends of owned edges; sends match the receivers' ghosts");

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
    partition both;
    partition_build(&both, &pair, &two, 1, 0, false);
    int opposite = 1;
    for (int trial = 0; trial < 100; ++trial) {
        random_states(states, 2);
        formation_part_forces(&both.part, states, 2, force);
        if (force[0] != -force[2] || force[1] != -force[3]) opposite = 0;
    }
    check(opposite, "one edge: the two forces are exactly opposite");
    double s2[8] = {1.0, 2.0, 0.5, -0.25, -1.0, 0.5, 0.0, 1.0}; /* r = (2, 1.5), dv = (0.5, -1.25) */
    formation_part_forces(&both.part, s2, 2, force);
    double c = 2.0 * 2.0 + 1.5 * 1.5 - 4.0, cdot = 2 * (2.0 * 0.5 + 1.5 * -1.25);
    double magnitude = 3.0 * c + 0.5 * cdot;
    check(fabs(force[0] - magnitude * 2.0) < 1e-14 && fabs(force[1] - magnitude * 1.5) < 1e-14,
          "penalty (k_s C + k_d Cdot) r: got (%g, %g), expected (%g, %g)", force[0], force[1],
          magnitude * 2.0, magnitude * 1.5);
    check(fabs(formation_part_edge_error(&both.part, s2, 0) - (2.5 - 2.0)) < 1e-15, "edge error |r| - d");

    partition_destroy(&both);
    formation_destroy(&two);
    params_destroy(&pair);
    formation_destroy(&form);
    params_destroy(&params);
    return check_report("test_formation");
}

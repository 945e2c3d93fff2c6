/* The formation's forces in 3-D (formation.h, "3-D"): the same penalty spring-dampers,
 * f_i = sum over edges (i, j) of (k_s C_ij + k_d Cd_ij) r_ij with C = |r|^2 - d^2 and
 * Cd = 2 r . (v_i - v_j), over states of SPACE_STATE doubles a robot (x, y, z, vx, vy, vz)
 * into forces of SPACE_D a robot. Each edge once, added to i and subtracted from j in
 * global edge order (as formation.c's loop): bitwise the same sums on any partition. */
#include "model/formation.h"
#include "model/space.h"

#include <math.h>
#include <stdbool.h>
#include <string.h>

/* the error | |r| - d | of a counted edge into the maximum */
static inline void track_edge(double r2, double d, int k, double *max_error, int *at)
{
    double error = fabs(sqrt(r2) - d);
    if (error > *max_error) {
        *max_error = error;
        *at = k;
    }
}

/* One pass over the edges; with_damping and tracking are constants of each caller, so
 * that the loop carries neither test (the same operations in the same order either way). */
static inline void forces_loop(const formation_part *part, const double *restrict states, double *restrict force,
                               double *max_error, int *at, int dimension, bool with_damping, bool tracking)
{
    const double ks = part->stiffness, kd = part->damping;
    const size_t stride = 2 * (size_t)dimension, width = (size_t)dimension;
    for (int k = 0; k < part->n_edges; ++k) {
        const formation_edge *e = &part->edge[k];
        const double *si = states + stride * (size_t)e->i, *sj = states + stride * (size_t)e->j;
        double *restrict fi = force + width * (size_t)e->i, *restrict fj = force + width * (size_t)e->j;
        const double d = e->rest;
        double r[SPACE_D], s[SPACE_D];
        space_sub(si, sj, r, dimension);
        double r2 = space_dot(r, r, dimension), magnitude = ks * (r2 - d * d);
        if (with_damping) {
            space_sub(si + dimension, sj + dimension, s, dimension);
            magnitude += kd * 2 * space_dot(r, s, dimension);
        }
        for (int c = 0; c < dimension; ++c) {
            fi[c] += magnitude * r[c];
            fj[c] -= magnitude * r[c];
        }
        if (tracking && formation_part_counts(part, k)) track_edge(r2, d, k, max_error, at);
    }
}

/* x and y of a robot's vector as one pair of doubles (SSE2's width, which every x86-64 and
 * AArch64 has): the same IEEE operations per component as the scalar loop, so the same bits,
 * in half the instructions of x and y. */
typedef double xy_pair __attribute__((vector_size(2 * sizeof(double))));
static inline xy_pair load_xy(const double *p)
{
    xy_pair v;
    memcpy(&v, p, sizeof v);
    return v;
}
static inline void store_xy(double *p, xy_pair v) { memcpy(p, &v, sizeof v); }

/* forces_loop in R^3 without tracking: x, y paired, z alone; the sums in the scalar
 * loop's order ((x x + y y) + z z). */
static inline void forces_loop_paired(const formation_part *part, const double *restrict states,
                                      double *restrict force, bool with_damping)
{
    const double ks = part->stiffness, kd = part->damping;
    for (int k = 0; k < part->n_edges; ++k) {
        const formation_edge *e = &part->edge[k];
        const double *si = states + SPACE_STATE * (size_t)e->i, *sj = states + SPACE_STATE * (size_t)e->j;
        double *restrict fi = force + SPACE_D * (size_t)e->i, *restrict fj = force + SPACE_D * (size_t)e->j;
        const double d = e->rest;
        const xy_pair r = load_xy(si) - load_xy(sj), r_squared = r * r;
        const double rz = si[2] - sj[2];
        double r2 = r_squared[0] + r_squared[1] + rz * rz, magnitude = ks * (r2 - d * d);
        if (with_damping) {
            const xy_pair rs = r * (load_xy(si + SPACE_D) - load_xy(sj + SPACE_D));
            magnitude += kd * 2 * (rs[0] + rs[1] + rz * (si[SPACE_D + 2] - sj[SPACE_D + 2]));
        }
        const xy_pair push = magnitude * r;
        const double push_z = magnitude * rz;
        store_xy(fi, load_xy(fi) + push);
        fi[2] += push_z;
        store_xy(fj, load_xy(fj) - push);
        fj[2] -= push_z;
    }
}

static inline void forces_pass(const formation_part *part, const double *restrict states, int n_local,
                               double *restrict force, double *max_error, int *at, int dimension)
{
    memset(force, 0, (size_t)dimension * (size_t)n_local * sizeof *force);
    const bool damping = part->damping != 0;
    if (max_error)
        forces_loop(part, states, force, max_error, at, dimension, damping, true);
    else if (damping)
        forces_loop_paired(part, states, force, true);
    else
        forces_loop_paired(part, states, force, false);
}

void formation_part_forces_3d(const formation_part *part, const double *states, int n_local, double *force,
                              double *max_error, int *at)
{
    if (max_error) *at = -1;
    forces_pass(part, states, n_local, force, max_error, at, SPACE_D);
}

/* d(magnitude r) = (k_s dC + k_d dCd) r + magnitude dr, dC = 2 r . dr, dCd = 2 (dr . s + r . ds),
 * s = v_i - v_j: formation.c's derivative with the sums over x, y, z. */
void formation_part_forces_derivative_3d(const formation_part *part, const double *states, const double *dstates,
                                         int n_local, double *dforce)
{
    const double ks = part->stiffness, kd = part->damping;
    memset(dforce, 0, SPACE_D * (size_t)n_local * sizeof *dforce);
    for (int k = 0; k < part->n_edges; ++k) {
        const int i = part->edge[k].i, j = part->edge[k].j;
        const double *si = states + SPACE_STATE * (size_t)i, *sj = states + SPACE_STATE * (size_t)j;
        const double *dsi = dstates + SPACE_STATE * (size_t)i, *dsj = dstates + SPACE_STATE * (size_t)j;
        const double d = part->edge[k].rest;
        double r[SPACE_D], s[SPACE_D], dr[SPACE_D], ds[SPACE_D];
        space_sub(si, sj, r, SPACE_D);
        space_sub(si + SPACE_D, sj + SPACE_D, s, SPACE_D);
        space_sub(dsi, dsj, dr, SPACE_D);
        space_sub(dsi + SPACE_D, dsj + SPACE_D, ds, SPACE_D);
        double magnitude = ks * (space_dot(r, r, SPACE_D) - d * d) + kd * 2 * space_dot(r, s, SPACE_D);
        double dmagnitude =
            ks * 2 * space_dot(r, dr, SPACE_D) + kd * 2 * (space_dot(dr, s, SPACE_D) + space_dot(r, ds, SPACE_D));
        for (int c = 0; c < SPACE_D; ++c) {
            double change = dmagnitude * r[c] + magnitude * dr[c];
            dforce[SPACE_D * (size_t)i + (size_t)c] += change;
            dforce[SPACE_D * (size_t)j + (size_t)c] -= change;
        }
    }
}

void formation_part_track_errors_3d(const formation_part *part, const double *states, double *max_error, int *at)
{
    *at = -1;
    for (int k = 0; k < part->n_edges; ++k) {
        if (!formation_part_counts(part, k)) continue;
        double r[SPACE_D];
        space_sub(states + SPACE_STATE * (size_t)part->edge[k].i, states + SPACE_STATE * (size_t)part->edge[k].j, r,
                  SPACE_D);
        track_edge(space_dot(r, r, SPACE_D), part->edge[k].rest, k, max_error, at);
    }
}

double formation_part_edge_error_3d(const formation_part *part, const double *states, int k)
{
    double r[SPACE_D];
    space_sub(states + SPACE_STATE * (size_t)part->edge[k].i, states + SPACE_STATE * (size_t)part->edge[k].j, r,
              SPACE_D);
    return sqrt(space_dot(r, r, SPACE_D)) - part->edge[k].rest;
}

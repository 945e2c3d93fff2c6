/* Formation edges and their penalty forces (see formation.h). */
#include "model/formation.h"

#include <math.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

int formation_init(formation *form, const apf_params *params)
{
    memset(form, 0, sizeof *form);
    int n = (int)params->n_robots, m = (int)params->n_edges; /* a whole swarm's: int indices */
    form->n_robots = n;
    form->n_edges = m;
    form->stiffness = params->stiffness;
    form->damping = params->formation_damping;
    form->edges = calloc(m > 0 ? (size_t)m : 1, sizeof *form->edges);
    form->rest_length = calloc(m > 0 ? (size_t)m : 1, sizeof *form->rest_length);
    form->incident_start = calloc((size_t)n + 1, sizeof *form->incident_start);
    form->incident_edge = calloc(2 * (size_t)m + 1, sizeof *form->incident_edge);
    form->incident_other = calloc(2 * (size_t)m + 1, sizeof *form->incident_other);
    int *fill = calloc((size_t)n + 1, sizeof *fill);
    if (!form->edges || !form->rest_length || !form->incident_start || !form->incident_edge ||
        !form->incident_other || !fill) {
        free(fill);
        formation_destroy(form);
        return -1;
    }
    for (int e = 0; e < m; ++e) {
        int i = params->edges[e][0], j = params->edges[e][1];
        form->edges[e][0] = i;
        form->edges[e][1] = j;
        if (params->rest_initial && params->dimension == 3) {
            const double *qi = params->robots[i].position, *qj = params->robots[j].position;
            double dz = params_robot_z(params, i).position - params_robot_z(params, j).position;
            form->rest_length[e] = sqrt((qi[0] - qj[0]) * (qi[0] - qj[0]) + (qi[1] - qj[1]) * (qi[1] - qj[1]) + dz * dz);
        } else if (params->rest_initial) {
            const double *qi = params->robots[i].position, *qj = params->robots[j].position;
            form->rest_length[e] = hypot(qi[0] - qj[0], qi[1] - qj[1]);
        } else {
            form->rest_length[e] = params->rest_length;
        }
        form->incident_start[i + 1]++;
        form->incident_start[j + 1]++;
    }
    for (int i = 0; i < n; ++i)
        form->incident_start[i + 1] += form->incident_start[i];
    /* edges in increasing order per robot */
    for (int e = 0; e < m; ++e)
        for (int end = 0; end < 2; ++end) {
            int i = form->edges[e][end];
            int slot = form->incident_start[i] + fill[i]++;
            form->incident_edge[slot] = e;
            form->incident_other[slot] = form->edges[e][1 - end];
        }
    free(fill);
    return 0;
}

void formation_destroy(formation *form)
{
    free(form->edges);
    free(form->rest_length);
    free(form->incident_start);
    free(form->incident_edge);
    free(form->incident_other);
    memset(form, 0, sizeof *form);
}

void formation_part_destroy(formation_part *part)
{
    free(part->edge);
    free(part->global);
    free(part->base);
    free(part->base_runs);
    memset(part, 0, sizeof *part);
}

/* Edge (i, j) with r = q_i - q_j: the force on i is m r, on j exactly -(m r) (m is even in
 * r and in the velocity difference, and a - b = -(b - a) in IEEE arithmetic), so adding m r
 * to i and subtracting it from j gives each end the same terms as summing its own
 * incident edges in edge order. */

/* An edge's error | |r| - d | can exceed the maximum w so far only if |r|^2 > (d + w)^2 or
 * |r|^2 < (d - w)^2: tested first with a margin far above rounding, so the exact error (a
 * square root) is computed only for the few edges that may raise the maximum. */
static inline void track(double r2, double d, int k, double *max_error, int *at)
{
    const double w = *max_error, loose = 1 - 1e-9, tight = 1 + 1e-9;
    if (!(r2 > (d + w) * (d + w) * loose) && !(d > w && r2 < (d - w) * (d - w) * tight)) return;
    double error = fabs(sqrt(r2) - d);
    if (error > w) {
        *max_error = error;
        *at = k;
    }
}

/* Cd = 2 r . (v_i - v_j) of an edge, one expression for the forces and the powers. */
static inline double edge_cd(double rx, double ry, double dvx, double dvy) { return 2 * (rx * dvx + ry * dvy); }

/* The force loop, with the metric when tracking (a constant after inlining). Edges are
 * taken in runs with the same first end i (a grid's or a sorted list's edges of a robot
 * come together): i's force is kept in registers over the run, which is the same sequence
 * of additions as through memory (no edge of the run has i as its other end). When
 * powering, it also sums the dampers' power (k_d/2) Cd^2 over the counted edges. */
static inline void forces_pass(const formation_part *part, const double *restrict states, int n_local,
                               double *restrict force, bool tracking, double *max_error, int *at,
                               bool powering, double *damper)
{
    double cd2 = 0; /* sum of Cd^2 over the counted edges (powering) */
    const double ks = part->stiffness, kd = part->damping;
    const formation_edge *edge = part->edge;
    const int n = part->n_edges;
    memset(force, 0, 2 * (size_t)n_local * sizeof *force);
    for (int k = 0; k < n;) {
        const int i = edge[k].i;
        const double *si = states + 4 * (size_t)i;
        const double xi = si[0], yi = si[1], vxi = si[2], vyi = si[3];
        double fx = force[2 * (size_t)i], fy = force[2 * (size_t)i + 1];
        for (; k < n && edge[k].i == i; ++k) {
            const double *sj = states + 4 * (size_t)edge[k].j;
            double d = edge[k].rest;
            double rx = xi - sj[0], ry = yi - sj[1];
            double r2 = rx * rx + ry * ry;
            double magnitude;
            if (kd == 0) { /* the common case: no velocity terms to load */
                magnitude = ks * (r2 - d * d);
            } else {
                double cd = edge_cd(rx, ry, vxi - sj[2], vyi - sj[3]);
                magnitude = ks * (r2 - d * d) + kd * cd;
                if (powering && formation_part_counts(part, k)) cd2 += cd * cd;
            }
            double *fj = force + 2 * (size_t)edge[k].j;
            fx += magnitude * rx;
            fy += magnitude * ry;
            fj[0] -= magnitude * rx;
            fj[1] -= magnitude * ry;
            if (tracking && formation_part_counts(part, k)) track(r2, d, k, max_error, at);
        }
        force[2 * (size_t)i] = fx;
        force[2 * (size_t)i + 1] = fy;
    }
    if (powering) *damper = 0.5 * kd * cd2;
}

void formation_part_forces(const formation_part *part, const double *states, int n_local, double *force)
{
    forces_pass(part, states, n_local, force, false, NULL, NULL, false, NULL);
}

void formation_part_forces_tracked(const formation_part *part, const double *states, int n_local,
                                   double *force, double *max_error, int *at)
{
    *at = -1;
    forces_pass(part, states, n_local, force, true, max_error, at, false, NULL);
}

void formation_part_forces_powered(const formation_part *part, const double *states, int n_local,
                                   double *force, double *max_error, int *at, double *damper)
{
    if (max_error) {
        *at = -1;
        forces_pass(part, states, n_local, force, true, max_error, at, true, damper);
    } else {
        forces_pass(part, states, n_local, force, false, NULL, NULL, true, damper);
    }
}

double formation_part_damper_power(const formation_part *part, const double *states)
{
    const double kd = part->damping;
    if (kd == 0) return 0;
    double cd2 = 0; /* the same terms, in the same order, as forces_pass adds */
    for (int k = 0; k < part->n_edges; ++k) {
        if (!formation_part_counts(part, k)) continue;
        const double *si = states + 4 * (size_t)part->edge[k].i, *sj = states + 4 * (size_t)part->edge[k].j;
        double cd = edge_cd(si[0] - sj[0], si[1] - sj[1], si[2] - sj[2], si[3] - sj[3]);
        cd2 += cd * cd;
    }
    return 0.5 * kd * cd2;
}

void formation_part_track_errors(const formation_part *part, const double *states, double *max_error,
                                 int *at)
{
    *at = -1;
    for (int k = 0; k < part->n_edges; ++k) {
        if (!formation_part_counts(part, k)) continue;
        const double *si = states + 4 * (size_t)part->edge[k].i, *sj = states + 4 * (size_t)part->edge[k].j;
        double rx = si[0] - sj[0], ry = si[1] - sj[1];
        track(rx * rx + ry * ry, part->edge[k].rest, k, max_error, at);
    }
}

/* d(magnitude r) = (k_s dC + k_d dCd) r + magnitude dr, with dC = 2 r . dr and
 * dCd = 2 (dr . s + r . ds), s = v_i - v_j; odd in (r, dr, s, ds) like the force. */
void formation_part_forces_derivative(const formation_part *part, const double *states,
                                      const double *dstates, int n_local, double *dforce)
{
    const double ks = part->stiffness, kd = part->damping;
    memset(dforce, 0, 2 * (size_t)n_local * sizeof *dforce);
    for (int k = 0; k < part->n_edges; ++k) {
        int i = part->edge[k].i, j = part->edge[k].j;
        const double *si = states + 4 * (size_t)i, *sj = states + 4 * (size_t)j;
        const double *dsi = dstates + 4 * (size_t)i, *dsj = dstates + 4 * (size_t)j;
        double d = part->edge[k].rest;
        double rx = si[0] - sj[0], ry = si[1] - sj[1], sx = si[2] - sj[2], sy = si[3] - sj[3];
        double drx = dsi[0] - dsj[0], dry = dsi[1] - dsj[1], dsx = dsi[2] - dsj[2], dsy = dsi[3] - dsj[3];
        double magnitude = ks * (rx * rx + ry * ry - d * d) + kd * 2 * (rx * sx + ry * sy);
        double dmagnitude =
            ks * 2 * (rx * drx + ry * dry) + kd * 2 * (drx * sx + dry * sy + rx * dsx + ry * dsy);
        double fx = dmagnitude * rx + magnitude * drx, fy = dmagnitude * ry + magnitude * dry;
        dforce[2 * (size_t)i] += fx;
        dforce[2 * (size_t)i + 1] += fy;
        dforce[2 * (size_t)j] -= fx;
        dforce[2 * (size_t)j + 1] -= fy;
    }
}

double formation_part_edge_error(const formation_part *part, const double *states, int k)
{
    const double *si = states + 4 * (size_t)part->edge[k].i;
    const double *sj = states + 4 * (size_t)part->edge[k].j;
    double rx = si[0] - sj[0], ry = si[1] - sj[1];
    return sqrt(rx * rx + ry * ry) - part->edge[k].rest; /* a summary metric: sqrt, not the slower hypot */
}

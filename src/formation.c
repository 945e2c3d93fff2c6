/* Formation edges and their penalty forces (see formation.h). */
#include "apfsim/formation.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

int formation_init(formation *form, const apf_params *params)
{
    memset(form, 0, sizeof *form);
    int n = params->n_robots, m = params->n_edges;
    form->n_robots = n;
    form->n_edges = m;
    form->stiffness = params->stiffness;
    form->damping = params->formation_damping;
    form->edges = calloc(m > 0 ? (size_t)m : 1, sizeof *form->edges);
    form->rest_length = calloc(m > 0 ? (size_t)m : 1, sizeof *form->rest_length);
    form->incident_start = calloc((size_t)n + 1, sizeof *form->incident_start);
    form->incident_edge = calloc(2 * (size_t)m + 1, sizeof *form->incident_edge);
    form->incident_other = calloc(2 * (size_t)m + 1, sizeof *form->incident_other);
    if (!form->edges || !form->rest_length || !form->incident_start || !form->incident_edge ||
        !form->incident_other) {
        formation_destroy(form);
        return -1;
    }
    for (int e = 0; e < m; ++e) {
        int i = params->edges[e][0], j = params->edges[e][1];
        form->edges[e][0] = i;
        form->edges[e][1] = j;
        if (params->rest_initial) {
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
    int *fill = calloc((size_t)n + 1, sizeof *fill);
    if (!fill) {
        formation_destroy(form);
        return -1;
    }
    /* edges in increasing order per robot: the summation order */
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

void formation_forces(const formation *form, const double *states, int first, int count, double *force)
{
    const double ks = form->stiffness, kd = form->damping;
    for (int local = 0; local < count; ++local) {
        int i = first + local;
        const double *si = states + 4 * (size_t)i;
        double fx = 0, fy = 0;
        for (int slot = form->incident_start[i]; slot < form->incident_start[i + 1]; ++slot) {
            const double *sj = states + 4 * (size_t)form->incident_other[slot];
            double d = form->rest_length[form->incident_edge[slot]];
            double rx = si[0] - sj[0], ry = si[1] - sj[1];
            double c = rx * rx + ry * ry - d * d;
            double cdot = 2 * (rx * (si[2] - sj[2]) + ry * (si[3] - sj[3]));
            double magnitude = ks * c + kd * cdot;
            fx += magnitude * rx;
            fy += magnitude * ry;
        }
        force[2 * local] = fx;
        force[2 * local + 1] = fy;
    }
}

/* d(magnitude r) = (k_s dC + k_d dCd) r + magnitude dr, with dC = 2 r . dr and
 * dCd = 2 (dr . s + r . ds), s = v_i - v_j. */
void formation_forces_derivative(const formation *form, const double *states, const double *dstates,
                                 int first, int count, double *dforce)
{
    const double ks = form->stiffness, kd = form->damping;
    for (int local = 0; local < count; ++local) {
        int i = first + local;
        const double *si = states + 4 * (size_t)i, *dsi = dstates + 4 * (size_t)i;
        double fx = 0, fy = 0;
        for (int slot = form->incident_start[i]; slot < form->incident_start[i + 1]; ++slot) {
            int j = form->incident_other[slot];
            const double *sj = states + 4 * (size_t)j, *dsj = dstates + 4 * (size_t)j;
            double d = form->rest_length[form->incident_edge[slot]];
            double rx = si[0] - sj[0], ry = si[1] - sj[1], sx = si[2] - sj[2], sy = si[3] - sj[3];
            double drx = dsi[0] - dsj[0], dry = dsi[1] - dsj[1], dsx = dsi[2] - dsj[2], dsy = dsi[3] - dsj[3];
            double magnitude = ks * (rx * rx + ry * ry - d * d) + kd * 2 * (rx * sx + ry * sy);
            double dmagnitude =
                ks * 2 * (rx * drx + ry * dry) + kd * 2 * (drx * sx + dry * sy + rx * dsx + ry * dsy);
            fx += dmagnitude * rx + magnitude * drx;
            fy += dmagnitude * ry + magnitude * dry;
        }
        dforce[2 * local] = fx;
        dforce[2 * local + 1] = fy;
    }
}

double formation_edge_error(const formation *form, const double *states, int e)
{
    const double *si = states + 4 * (size_t)form->edges[e][0];
    const double *sj = states + 4 * (size_t)form->edges[e][1];
    return hypot(si[0] - sj[0], si[1] - sj[1]) - form->rest_length[e];
}

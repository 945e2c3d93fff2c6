/* Energy and power terms (see energy.h). */
#include "model/energy.h"

#include <stddef.h>

/* The l-th summed robot's goal. */
static const double *goal_of(const energy_model *m, int l)
{
    return m->goal ? m->goal + 2 * (size_t)l : m->pot->target;
}

void energy_add_robots(energy_terms *t, const energy_model *m, const double *states, const double *mass,
                       const int *robots, int count)
{
    for (int l = 0; l < count; ++l) {
        int i = robots ? robots[l] : l;
        const double *s = states + 4 * (size_t)i;
        double v2 = s[2] * s[2] + s[3] * s[3];
        t->kinetic += 0.5 * mass[l] * v2;
        t->friction += m->damping * v2;
        if (m->law == LAW_PLUGIN) {
            /* a plugin's u is not known here: its input power comes from the passes */
        } else if (m->law == LAW_NORMALIZED) {
            double direction[2];
            potential_descent_to(m->pot, s, goal_of(m, l), direction);
            t->input += m->gain * (direction[0] * s[2] + direction[1] * s[3]);
        } else {
            t->potential += m->gain * potential_phi_to(m->pot, s, goal_of(m, l));
        }
    }
}

void energy_add_robot_energies(energy_terms *t, const energy_model *m, const double *states, const double *mass,
                               const int *robots, int count)
{
    for (int l = 0; l < count; ++l) {
        const double *s = states + 4 * (size_t)(robots ? robots[l] : l);
        t->kinetic += 0.5 * mass[l] * (s[2] * s[2] + s[3] * s[3]);
        if (m->law == LAW_GRADIENT) t->potential += m->gain * potential_phi_to(m->pot, s, goal_of(m, l));
    }
}

static void add_edge(energy_terms *t, const energy_model *m, const double *si, const double *sj, double rest)
{
    double rx = si[0] - sj[0], ry = si[1] - sj[1];
    double c = rx * rx + ry * ry - rest * rest;
    double cdot = 2 * (rx * (si[2] - sj[2]) + ry * (si[3] - sj[3]));
    t->spring += 0.25 * m->stiffness * c * c;
    t->damper += 0.5 * m->formation_damping * cdot * cdot;
}

void energy_add_edges(energy_terms *t, const energy_model *m, const double *states, const int (*edges)[2],
                      const double *rest, int count)
{
    for (int e = 0; e < count; ++e)
        add_edge(t, m, states + 4 * (size_t)edges[e][0], states + 4 * (size_t)edges[e][1], rest[e]);
}

void energy_add_part_edges(energy_terms *t, const energy_model *m, const double *states, const formation_part *part)
{
    for (int k = 0; k < part->n_edges; ++k)
        if (formation_part_counts(part, k))
            add_edge(t, m, states + 4 * (size_t)part->edge[k].i, states + 4 * (size_t)part->edge[k].j,
                     part->edge[k].rest);
}

double energy_total(const energy_terms *t) { return t->kinetic + t->spring + t->potential; }

double energy_dissipation(const energy_terms *t) { return t->friction + t->damper; }

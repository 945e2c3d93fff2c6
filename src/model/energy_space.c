/* The energy and power terms in 3-D (energy.h, "3-D"; docs/model.md, "3-D"): the plane's
 * sums (energy.c) with |.| in R^3, over states of SPACE_STATE doubles a robot (x, y, z,
 * vx, vy, vz) and goals of SPACE_D. */
#include "model/energy.h"
#include "model/space.h"

#include <stddef.h>

static const double *goal_of(const energy_model *m, int l)
{
    return m->goal ? m->goal + SPACE_D * (size_t)l : m->pot->target;
}

void energy_add_robot_energies_3d(energy_terms *t, const energy_model *m, const double *states, const double *mass,
                                  int count)
{
    for (int l = 0; l < count; ++l) {
        const double *s = states + SPACE_STATE * (size_t)l;
        t->kinetic += 0.5 * mass[l] * space_dot(s + SPACE_D, s + SPACE_D, SPACE_D);
        if (m->law == LAW_GRADIENT) t->potential += m->gain * potential_phi_3d(m->pot, s, goal_of(m, l));
    }
}

/* C = |r|^2 - d^2 and Cd = 2 r . (v_i - v_j) of the edge between si and sj */
static void edge_constraint(const double *si, const double *sj, double rest, double *c, double *cdot)
{
    double r[SPACE_D], s[SPACE_D];
    space_sub(si, sj, r, SPACE_D);
    space_sub(si + SPACE_D, sj + SPACE_D, s, SPACE_D);
    *c = space_dot(r, r, SPACE_D) - rest * rest;
    *cdot = 2 * space_dot(r, s, SPACE_D);
}

void energy_add_part_edges_3d(energy_terms *t, const energy_model *m, const double *states,
                              const formation_part *part)
{
    for (int k = 0; k < part->n_edges; ++k) {
        if (!formation_part_counts(part, k)) continue;
        double c, cdot;
        edge_constraint(states + SPACE_STATE * (size_t)part->edge[k].i, states + SPACE_STATE * (size_t)part->edge[k].j,
                        part->edge[k].rest, &c, &cdot);
        t->spring += 0.25 * m->stiffness * c * c;
        t->damper += 0.5 * m->formation_damping * cdot * cdot;
    }
}

double energy_part_damper_power_3d(const formation_part *part, const double *states)
{
    if (part->damping == 0) return 0;
    double damper = 0;
    for (int k = 0; k < part->n_edges; ++k) {
        if (!formation_part_counts(part, k)) continue;
        double c, cdot;
        edge_constraint(states + SPACE_STATE * (size_t)part->edge[k].i, states + SPACE_STATE * (size_t)part->edge[k].j,
                        part->edge[k].rest, &c, &cdot);
        damper += 0.5 * part->damping * cdot * cdot;
    }
    return damper;
}

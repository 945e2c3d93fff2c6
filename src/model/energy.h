/* The energy and power terms of the robots' equations (docs/model.md, "Energy budget"):
 *     E = sum_i m_i |v_i|^2 / 2 + (k_s / 4) sum_edges C_ij^2 + k_f sum_i phi(q_i)
 *     dE/dt = -c sum_i |v_i|^2 - (k_d / 2) sum_edges Cd_ij^2            (gradient law)
 * With the normalized law there is no potential energy: E = kinetic + springs and
 * dE/dt = sum_i u_i . v_i - dissipation (the power balance).
 * Pure: sums over a given set of robots and edges of a plain state array (4 doubles per
 * robot: x, y, vx, vy; indices into that array), so a rank sums its own robots and
 * edges (owned robots and ghosts alike are just indices) and reduces the sums. */
#ifndef APFSIM_ENERGY_H
#define APFSIM_ENERGY_H

#include "model/formation.h"
#include "model/potential.h"

typedef struct energy_model {
    const potential *pot;
    int law;                  /* law_kind */
    double gain;              /* k_f */
    double damping;           /* c */
    double stiffness;         /* k_s */
    double formation_damping; /* k_d */
    /* per-robot goals: robot l's (the l-th robot summed) at goal + 2 l (3-D: 3 l); NULL: pot->target */
    const double *goal;
} energy_model;

typedef struct energy_terms {
    double kinetic;   /* sum m |v|^2 / 2 */
    double spring;    /* (k_s / 4) sum C^2 */
    double potential; /* k_f sum phi (gradient law; 0 with the normalized law) */
    double friction;  /* c sum |v|^2: power dissipated by friction */
    double damper;    /* (k_d / 2) sum Cd^2: power dissipated by the formation dampers */
    double input;     /* sum u . v: power of the normalized law's input (0 with the gradient law,
                         whose input is the potential term of E) */
} energy_terms;

/* Adds robots robots[0 .. count) (indices into states; NULL means 0 .. count - 1) with
 * masses mass[0 .. count) to terms. */
void energy_add_robots(energy_terms *terms, const energy_model *model, const double *states, const double *mass,
                       const int *robots, int count);
/* Only the robots' energies (kinetic, and the potential with the gradient law), for the
 * budget's rows: its powers come from the integrator's stages (dynamics.h), so the control
 * (a gradient of phi per robot) is not evaluated again. */
void energy_add_robot_energies(energy_terms *terms, const energy_model *model, const double *states,
                               const double *mass, const int *robots, int count);
/* Adds edges edges[0 .. count) (index pairs into states) with rest lengths rest[0 .. count). */
void energy_add_edges(energy_terms *terms, const energy_model *model, const double *states, const int (*edges)[2],
                      const double *rest, int count);
/* The same over a rank's part of the formation: its counted edges, in part order. */
void energy_add_part_edges(energy_terms *t, const energy_model *m, const double *states, const formation_part *part);

/* 3-D (simulation.dimension = 3; energy_space.c): the same terms with |.| in R^3, over states
 * of 6 doubles a robot (x, y, z, vx, vy, vz) and goals of 3: the robots' energies of the
 * robots 0 .. count - 1 of states, the part's counted edges, and the dampers' power
 * (k_d / 2) sum Cd^2 of the counted edges (0 without dampers). */
void energy_add_robot_energies_3d(energy_terms *terms, const energy_model *model, const double *states,
                                  const double *mass, int count);
void energy_add_part_edges_3d(energy_terms *t, const energy_model *m, const double *states, const formation_part *part);
double energy_part_damper_power_3d(const formation_part *part, const double *states);

double energy_total(const energy_terms *terms);       /* kinetic + spring + potential */
double energy_dissipation(const energy_terms *terms); /* friction + damper */

#endif

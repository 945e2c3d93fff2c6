/* The one right-hand side of the robots' equations of motion (see docs/model.md):
 *     dq_i/dt = v_i,   m_i dv_i/dt = u_i - c v_i - f_i
 * for this rank's robots, from every robot's state. RK4 and ARKode both call it.
 *
 * State layout, everywhere in apfsim: 4 doubles per robot, (x, y, vx, vy), robots in
 * config order; a rank's local state is its contiguous block of robots. */
#ifndef APFSIM_DYNAMICS_H
#define APFSIM_DYNAMICS_H

#include "apfsim/exchange.h"
#include "apfsim/formation.h"
#include "apfsim/params.h"
#include "apfsim/potential.h"

enum { STATE_PER_ROBOT = 4 };

typedef struct dynamics {
    const potential *pot;
    const formation *form;
    exchange *ex;
    int n_global;      /* robots in the run */
    int first, count;  /* this rank's robots */
    int law;           /* law_kind */
    double gain;       /* k_f */
    double damping;    /* c */
    double *mass;      /* per local robot; owned */
    double *states;    /* 4 n_global: every robot's state after the last gather; owned */
    double *force;     /* 2 count: scratch for the formation forces; owned */
    double *held;      /* 2 count: u_i - f_i at the last sample (step coupling); owned */
    double *direction; /* 4 n_global: a gathered Jacobian-vector direction (IMEX); owned */
    long evaluations;  /* right-hand side evaluations (of the local block) */
} dynamics;

int dynamics_init(dynamics *dyn, const apf_params *params, const potential *pot, const formation *form,
                  exchange *ex);
void dynamics_destroy(dynamics *dyn);

/* Gathers every rank's y_local into dyn->states (one collective call: all ranks). */
void dynamics_gather(dynamics *dyn, const double *y_local);
/* ydot of the local robots from dyn->states (no communication). */
void dynamics_derivative(dynamics *dyn, double *ydot_local);
/* Gather, then derivative: the stage-coupled right-hand side. */
void dynamics_rhs(dynamics *dyn, const double *y_local, double *ydot_local);

/* The IMEX split (ARKode, arkode.imex = true): dynamics_rhs = nonstiff + stiff, term by
 * term. The stiff part is the formation's mechanics: the springs f_i AND the kinematics
 * dq_i/dt = v_i, because the stiff oscillation runs through both (with dq/dt = v explicit,
 * the implicit stage solve would be explicit in q and the step limit would stay).
 * Neither counts in dyn->evaluations (ARKode counts its own calls). */
/* Non-stiff: dq_i/dt = 0, m_i dv_i/dt = u_i - c v_i. Local robots only: no communication. */
void dynamics_rhs_nonstiff(dynamics *dyn, const double *y_local, double *ydot_local);
/* Stiff: dq_i/dt = v_i, m_i dv_i/dt = -f_i. Gathers first (one collective call: all ranks). */
void dynamics_rhs_stiff(dynamics *dyn, const double *y_local, double *ydot_local);
/* The stiff part's Jacobian at y_local times w_local, exact: gathers both (two collective
 * calls: all ranks). For ARKode's Newton-Krylov solve. */
void dynamics_stiff_jacobian_times(dynamics *dyn, const double *y_local, const double *w_local,
                                   double *jw_local);

/* Step coupling: samples u_i - f_i from dyn->states and holds them ... */
void dynamics_hold(dynamics *dyn);
/* ... and the held right-hand side: only -c v_i uses the stage velocity. */
void dynamics_held_derivative(dynamics *dyn, const double *y_local, double *ydot_local);

#endif

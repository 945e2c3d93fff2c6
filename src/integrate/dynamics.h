/* The one right-hand side of the robots' equations of motion (see docs/model.md):
 *     dq_i/dt = v_i,   m_i dv_i/dt = u_i - c v_i - f_i
 * for this rank's robots, from its local states (owned robots and ghosts, partition.h).
 * RK4 and ARKode both call it.
 *
 * State layout, everywhere in apfsim: 4 doubles per robot, (x, y, vx, vy). An integrator's
 * vector holds the rank's owned robots (n_owned, in local order); dyn->states holds every
 * local robot (n_local), the owned ones at robots [offset, offset + n_owned). */
#ifndef APFSIM_DYNAMICS_H
#define APFSIM_DYNAMICS_H

#include "parallel/exchange.h"
#include "model/formation.h"
#include "base/params.h"
#include "swarm/partition.h"
#include "model/potential.h"

#include <stdbool.h>
#include <stddef.h>

enum { STATE_PER_ROBOT = 4 };

/* The energy budget's extra states (docs/model.md, "Energy budget"): the integrals over the
 * run of the dissipated power D, the input power P (normalized law; 0 with the gradient law,
 * whose input is in E) and D + |P| (the budget's scale), each of this rank's owned robots and
 * counted edges (the sums are linear: the ranks' integrals add up). */
enum { WORK_DISSIPATED, WORK_INPUT, WORK_GROSS, WORK_TERMS };

typedef struct dynamics {
    const potential *pot;
    const partition *pt;
    const formation_part *part; /* the rank's edges */
    exchange *ex;
    int n_owned, n_local, offset; /* as in the partition */
    int law;                      /* law_kind */
    double gain;                  /* k_f */
    double damping;               /* c */
    bool quadratic_gradient;      /* quadratic well, gradient law, analytic gradient: u inline */
    double target[2];             /* of the quadratic well */
    double *mass;      /* per owned robot; owned */
    double *states;    /* 4 n_local: the local states after the last share; owned */
    double *force;     /* 2 n_local: scratch for the formation forces; owned */
    double *held;      /* 2 n_owned: u_i - f_i at the last sample (step coupling, else NULL); owned */
    double *direction; /* 4 n_local: a shared Jacobian-vector direction (ARKode, else NULL); owned */
    long evaluations;  /* right-hand side evaluations (of the owned robots) */
    double *track_max; /* set: the next force evaluation also tracks the edge metric */
    int *track_at;     /*   (formation_part_forces_tracked), then the request is cleared */
    /* the energy budget (dynamics_enable_powers): every derivative pass also sums D and P
     * at its states, from the terms it computes anyway, and the integrator advances the
     * integrals `work` with the same stages as the states */
    bool powers;
    double power[2];            /* D, P at the last pass's states (this rank's part) */
    double start_power[2];      /* D, P at the first stage of the last step: at its start */
    double work[WORK_TERMS];     /* the extra states: integrals from t_start */
    double work_sum[WORK_TERMS]; /* RK4: k1 + 2 k2 + 2 k3 of the extra states so far */
    double *held_input;         /* 2 n_owned: u_i held over the step (step coupling with powers); owned */
    double held_damper;         /* the dampers' power held over the step (step coupling) */
} dynamics;

int dynamics_init(dynamics *dyn, const apf_params *params, const potential *pot, const partition *pt,
                  exchange *ex);
void dynamics_destroy(dynamics *dyn);

/* The owned robots' part of dyn->states (an integrator may build its stage state there:
 * sharing it then needs no copy). */
static inline double *dynamics_owned(dynamics *dyn)
{
    return dyn->states + STATE_PER_ROBOT * (size_t)dyn->offset;
}

/* Asks the next formation force evaluation to raise *max_error to the largest edge error
 * of the rank's counted edges at the states it uses, *at = the part index where it rose
 * (-1 if not). The time loop asks when the integrator's next advance begins with forces
 * from dyn->states as they are (integrator.h: forces_from_shared), saving a pass. */
void dynamics_track_edges(dynamics *dyn, double *max_error, int *at);

/* dyn->states from the owned states y_owned (one collective call: all ranks). */
void dynamics_share(dynamics *dyn, const double *y_owned);
/* ydot of the owned robots from dyn->states (no communication). */
void dynamics_derivative(dynamics *dyn, double *ydot_owned);
/* The derivative k_s of the owned robots from dyn->states, used at once by classic RK4
 * (one pass, no stored slope; the same arithmetic as storing k_s and combining after):
 *   stage 1: sum = k1,       next = y + h/2 k1;    stage 2: sum += 2 k2, next = y + h/2 k2;
 *   stage 3: sum += 2 k3,    next = y + h k3;      stage 4: y += h/6 (sum + k4).
 * next may be the owned part of dyn->states (each robot is written after it is read). */
void dynamics_derivative_rk4(dynamics *dyn, int stage, double h, double *y, double *sum, double *next);
/* Share, then derivative: the stage-coupled right-hand side. */
void dynamics_rhs(dynamics *dyn, const double *y_owned, double *ydot_owned);

/* The IMEX split (ARKode, arkode.imex = true): dynamics_rhs = nonstiff + stiff, term by
 * term. The stiff part is the formation's mechanics: the springs f_i AND the kinematics
 * dq_i/dt = v_i, because the stiff oscillation runs through both (with dq/dt = v explicit,
 * the implicit stage solve would be explicit in q and the step limit would stay).
 * Neither counts in dyn->evaluations (ARKode counts its own calls). */
/* Non-stiff: dq_i/dt = 0, m_i dv_i/dt = u_i - c v_i. Owned robots only: no communication,
 * but with the powers on and k_d > 0 it shares y_owned for the dampers' power (collective). */
void dynamics_rhs_nonstiff(dynamics *dyn, const double *y_owned, double *ydot_owned);
/* Stiff: dq_i/dt = v_i, m_i dv_i/dt = -f_i. Shares first (one collective call: all ranks). */
void dynamics_rhs_stiff(dynamics *dyn, const double *y_owned, double *ydot_owned);
/* The stiff part's Jacobian at y_owned times w_owned, exact: shares both (two collective
 * calls: all ranks; the direction's ghosts too). For ARKode's Newton-Krylov solve. */
void dynamics_stiff_jacobian_times(dynamics *dyn, const double *y_owned, const double *w_owned,
                                   double *jw_owned);

/* The energy budget: from now on every derivative pass (and the step coupling's hold) also
 * sums D and P into dyn->power. Returns 0, or -1 out of memory. */
int dynamics_enable_powers(dynamics *dyn);
/* D and P at dyn->states, computed alone: bitwise what the first stage of a step from these
 * states sums (stage or step coupling), for a row that no step follows. No communication. */
void dynamics_powers(dynamics *dyn, double power[2]);
/* The extra states' share of an RK4 stage (as dynamics_derivative_rk4's stages, from
 * dyn->power): stage 1 also keeps dyn->power as the step's start_power; stage 4 adds
 * h/6 (k1 + 2 k2 + 2 k3 + k4) to dyn->work. */
void dynamics_powers_rk4(dynamics *dyn, int stage, double h);
/* One step of a general explicit table from the stages' powers: work += h sum_i b_i g_i. */
void dynamics_powers_step(dynamics *dyn, int stages, const double *b, const double (*power)[2], double h);

/* Step coupling: samples u_i - f_i from dyn->states and holds them ... */
void dynamics_hold(dynamics *dyn);
/* ... and the held right-hand side: only -c v_i uses the stage velocity. The powers (when
 * on) are the scheme's own: friction c |v|^2 and input u_held . v at the stage velocity, the
 * dampers' power held from the sample, like the forces it comes from. */
void dynamics_held_derivative(dynamics *dyn, const double *y_owned, double *ydot_owned);

#endif

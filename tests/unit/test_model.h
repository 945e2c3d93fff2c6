/* A run's model built as sim.c builds it (potential, formation, partition, exchange,
 * dynamics, integrator; no output), for the tests that drive the integrators directly. */
#ifndef APFSIM_TEST_MODEL_H
#define APFSIM_TEST_MODEL_H

#include "integrate/dynamics.h"
#include "parallel/exchange.h"
#include "model/formation.h"
#include "integrate/integrators.h"
#include "swarm/partition.h"
#include "model/potential.h"

#include <stdlib.h>
#include <string.h>

typedef struct test_model {
    potential pot;
    formation form;
    partition pt;
    exchange *ex;
    dynamics dyn;
    integrator *integ; /* NULL unless test_model_open was asked for it */
    double *y;         /* the owned states */
    int n_values;      /* doubles in y */
    int built;
} test_model;

static inline void test_model_close(test_model *m)
{
    integrator_destroy(m->integ);
    if (m->built >= 5) free(m->y);
    if (m->built >= 4) dynamics_destroy(&m->dyn);
    if (m->built >= 3) exchange_destroy(m->ex);
    if (m->built >= 2) partition_destroy(&m->pt);
    if (m->built >= 1) {
        formation_destroy(&m->form);
        potential_destroy(&m->pot);
    }
    memset(m, 0, sizeof *m);
}

/* Builds the model of params on every rank (replicated: Allgather, else ghosts), the
 * owned states at t_start, and with_integrator the integrator params chooses (which
 * shares the states; else they are shared here). Returns 0, or -1 (diag). */
static inline int test_model_open(test_model *m, const apf_params *params, bool replicated,
                                  bool with_integrator, diagnostics *diag)
{
    memset(m, 0, sizeof *m);
    bool ok = potential_init(&m->pot, params) == 0 && formation_init(&m->form, params) == 0;
    if (ok) m->built = 1;
    ok = ok && partition_build(&m->pt, params, &m->form, exchange_size(exchange_world()), exchange_rank(exchange_world()), replicated) == 0;
    if (ok) m->built = 2;
    if (ok) m->ex = exchange_create(exchange_world(), &m->pt, STATE_PER_ROBOT);
    ok = ok && m->ex;
    if (ok) m->built = 3;
    ok = ok && dynamics_init(&m->dyn, params, &m->pot, &m->pt, m->ex) == 0;
    if (ok) m->built = 4;
    if (ok) {
        m->n_values = STATE_PER_ROBOT * m->pt.n_owned;
        m->y = calloc((size_t)m->n_values + 1, sizeof *m->y);
        ok = m->y != NULL;
    }
    if (!ok) {
        diagnostics_add(diag, "out of memory building the model");
        test_model_close(m);
        return -1;
    }
    m->built = 5;
    for (int l = 0; l < m->pt.n_owned; ++l) {
        const apf_robot *robot = &params->robots[m->pt.global[m->pt.offset + l]];
        m->y[4 * l] = robot->position[0];
        m->y[4 * l + 1] = robot->position[1];
        m->y[4 * l + 2] = robot->velocity[0];
        m->y[4 * l + 3] = robot->velocity[1];
    }
    if (!with_integrator) {
        dynamics_share(&m->dyn, m->y);
        return 0;
    }
    m->integ = integrator_create(params, &m->dyn, m->y, diag);
    if (!m->integ) {
        test_model_close(m);
        return -1;
    }
    return 0;
}

#endif

/* The integrator interface (see integrator.h): dispatch to the integrator's operations. */
#include "integrate/integrator.h"

int integrator_advance(integrator *it, long to_step, diagnostics *diag)
{
    return it->ops->advance(it, to_step, diag);
}

int integrator_restart(integrator *it, long step, diagnostics *diag) { return it->ops->restart(it, step, diag); }

void integrator_get_stats(const integrator *it, integrator_stats *stats) { it->ops->get_stats(it, stats); }

void integrator_describe(const integrator *it, char *buffer, size_t size)
{
    it->ops->describe(it, buffer, size);
}

const char *integrator_name(const integrator *it) { return it->ops->name; }

void integrator_destroy(integrator *it)
{
    if (it) it->ops->destroy(it);
}

void dynamics_powers_step(dynamics *dyn, int stages, const double *b, const double (*power)[2], double h)
{
    double sum[WORK_TERMS] = {0};
    for (int i = 0; i < stages; ++i) {
        double rate[WORK_TERMS];
        dynamics_work_rates(power[i], rate);
        for (int k = 0; k < WORK_TERMS; ++k)
            sum[k] += b[i] * rate[k];
    }
    for (int k = 0; k < WORK_TERMS; ++k)
        dyn->work[k] += h * sum[k];
}

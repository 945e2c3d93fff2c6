/* Plugins that fail on purpose (tests/plugins), one per macro: BAD_NO_COMPUTE (lacks
 * apf_controller_compute), BAD_ABI (another ABI version), BAD_INIT (init fails with a
 * message), BAD_COMPUTE (compute fails from t = 0.01 on). Otherwise the gradient law. */
#include <apfsim/controller.h>

#include <stdio.h>

int apf_controller_abi_version(void)
{
#ifdef BAD_ABI
    return APF_CONTROLLER_ABI_VERSION + 1;
#else
    return APF_CONTROLLER_ABI_VERSION;
#endif
}

int apf_controller_init(apf_controller_context *ctx)
{
#ifdef BAD_INIT
    snprintf(ctx->message, sizeof ctx->message, "the test plugin refuses to start on rank %d", ctx->rank);
    return 1;
#else
    (void)ctx;
    return 0;
#endif
}

#ifndef BAD_NO_COMPUTE
int apf_controller_compute(apf_controller_context *ctx, const apf_controller_state *state, double *u)
{
#ifdef BAD_COMPUTE
    if (state->time >= 0.01) {
        snprintf(ctx->message, sizeof ctx->message, "the test plugin gives up at t = %g", state->time);
        return 1;
    }
#endif
    for (int l = 0; l < state->n_owned; ++l) {
        double grad[2];
        ctx->gradient(ctx, l, state->states + 4 * (state->owned_offset + l), grad);
        u[2 * l] = -ctx->gain * grad[0];
        u[2 * l + 1] = -ctx->gain * grad[1];
    }
    return 0;
}
#endif

void apf_controller_destroy(apf_controller_context *ctx) { (void)ctx; }

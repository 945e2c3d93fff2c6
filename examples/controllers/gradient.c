/* apfsim's built-in gradient law as a controller plugin (include/apfsim/controller.h):
 *     u_i = -k_f grad phi(q_i)
 * with k_f = control.gain and phi the run's potential at robot i's own goal, reached
 * through the context's gradient helper. Run with the same configuration and
 *     control.law = "plugin"; control.plugin = "gradient.so";
 * its Robot*.dat files are byte for byte those of control.law = "gradient" (tests/plugins), in
 * the plane and in 3-D (ctx->dimension, ABI version 2; tests/space/check_space_models.py).
 * An optional control.plugin_settings.gain replaces control.gain.
 *
 * Build (no link against libapfsim):  cc -shared -fPIC -I PREFIX/include gradient.c -o gradient.so */
#include <apfsim/controller.h>

#include <stdio.h>
#include <stdlib.h>

int apf_controller_abi_version(void) { return APF_CONTROLLER_ABI_VERSION; }

int apf_controller_init(apf_controller_context *ctx)
{
    double *gain = malloc(sizeof *gain);
    if (!gain) {
        snprintf(ctx->message, sizeof ctx->message, "out of memory");
        return 1;
    }
    *gain = ctx->gain;
    if (ctx->get_double(ctx, "gain", gain) == APF_CONTROLLER_WRONG) { /* the helper wrote the message */
        free(gain);
        return 1;
    }
    ctx->user = gain;
    return 0;
}

int apf_controller_compute(apf_controller_context *ctx, const apf_controller_state *state, double *u)
{
    const double gain = *(const double *)ctx->user;
    const int d = ctx->dimension; /* 2, or 3: a state of 2 d doubles (position first), u of d */
    for (int l = 0; l < state->n_owned; ++l) {
        const double *s = state->states + 2 * d * (state->owned_offset + l);
        double grad[3];
        ctx->gradient(ctx, l, s, grad);
        for (int c = 0; c < d; ++c)
            u[d * l + c] = -gain * grad[c];
    }
    return 0;
}

void apf_controller_destroy(apf_controller_context *ctx) { free(ctx->user); }

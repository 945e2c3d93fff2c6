/* Olfati-Saber's flocking algorithm 1 (free flocking) as an apfsim controller plugin
 * (include/apfsim/controller.h), on the formation's graph:
 *
 *   R. Olfati-Saber, "Flocking for multi-agent dynamic systems: algorithms and theory",
 *   IEEE Transactions on Automatic Control 51(3):401-420, 2006, eq. (23) (Algorithm 1):
 *
 *     u_i = sum_{j in N_i} phi_alpha(||q_j - q_i||_sigma) n_ij + sum_{j in N_i} a_ij(q) (p_j - p_i)
 *
 *   sigma-norm        ||z||_sigma = (sqrt(1 + eps |z|^2) - 1) / eps
 *   n_ij              = (q_j - q_i) / sqrt(1 + eps |q_j - q_i|^2)
 *   bump              rho_h(z) = 1 on [0, h), (1 + cos(pi (z - h) / (1 - h))) / 2 on [h, 1], 0 beyond
 *   adjacency         a_ij = rho_h(||q_j - q_i||_sigma / r_alpha)
 *   action            phi_alpha(z) = rho_h(z / r_alpha) phi(z - d_alpha),
 *                     phi(z) = ((a + b) sigma_1(z + c) + (a - b)) / 2,  sigma_1(z) = z / sqrt(1 + z^2),
 *                     c = |a - b| / sqrt(4 a b)
 *   with r_alpha = ||r||_sigma, d_alpha = ||d||_sigma, d the edge's rest length and r = range d.
 *
 * N_i are robot i's formation neighbours (the edges of formation.edges: a fixed net, where
 * the paper's is the proximity net |q_j - q_i| < r; an edge longer than r acts no more).
 * With formation.stiffness = 0 and control.damping = 0 the run is the paper's double
 * integrators (masses 1): u is pairwise antisymmetric, so the mean velocity is conserved,
 * and the velocities reach consensus (the paper's Theorem 1) while the edges go to d.
 *
 * control.plugin_settings (all optional): a, b (5, 5: the paper's), h (0.2), epsilon (0.1),
 * range (1.2: r = range d). configs/plugins/flocking.cfg; tests/plugins check the run against
 * an independent numpy integration of the same equations and the consensus.
 *
 * The same in 3-D (ctx->dimension = 3: the norms and terms in R^3).
 *
 * Build (no link against libapfsim):  cc -shared -fPIC -I PREFIX/include flocking.c -o flocking.so -lm */
#include <apfsim/controller.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

typedef struct flocking {
    double a, b, c, h, epsilon, range;
} flocking;

int apf_controller_abi_version(void) { return APF_CONTROLLER_ABI_VERSION; }

int apf_controller_init(apf_controller_context *ctx)
{
    flocking *f = malloc(sizeof *f);
    if (!f) {
        snprintf(ctx->message, sizeof ctx->message, "out of memory");
        return 1;
    }
    *f = (flocking){.a = 5, .b = 5, .h = 0.2, .epsilon = 0.1, .range = 1.2};
    const char *names[] = {"a", "b", "h", "epsilon", "range"};
    double *values[] = {&f->a, &f->b, &f->h, &f->epsilon, &f->range};
    for (int k = 0; k < 5; ++k)
        if (ctx->get_double(ctx, names[k], values[k]) == APF_CONTROLLER_WRONG) { /* the message is written */
            free(f);
            return 1;
        }
    if (!(f->a > 0 && f->b >= f->a && f->h > 0 && f->h < 1 && f->epsilon > 0 && f->range > 1)) {
        snprintf(ctx->message, sizeof ctx->message,
                 "%s:%d: control.plugin_settings: expected 0 < a <= b, 0 < h < 1, epsilon > 0, range > 1, got a = %g, "
                 "b = %g, h = %g, epsilon = %g, range = %g",
                 ctx->settings_file, ctx->settings_line, f->a, f->b, f->h, f->epsilon, f->range);
        free(f);
        return 1;
    }
    f->c = fabs(f->a - f->b) / sqrt(4 * f->a * f->b);
    ctx->user = f;
    return 0;
}

static double sigma_norm(const flocking *f, double z2) { return (sqrt(1 + f->epsilon * z2) - 1) / f->epsilon; }

static double bump(const flocking *f, double z)
{
    if (z < f->h) return 1;
    if (z <= 1) return 0.5 * (1 + cos(3.14159265358979323846 * (z - f->h) / (1 - f->h)));
    return 0;
}

/* The pair term of robot i from neighbour j: phi_alpha n_ij + a_ij (p_j - p_i), in dim
 * components (states of 2 dim doubles: position, then velocity). */
static void pair_term(const flocking *f, const double *si, const double *sj, double d, int dim, double out[3])
{
    double delta[3], z2 = (sj[0] - si[0]) * (sj[0] - si[0]);
    delta[0] = sj[0] - si[0];
    for (int c = 1; c < dim; ++c) {
        delta[c] = sj[c] - si[c];
        z2 += delta[c] * delta[c];
    }
    double r_alpha = sigma_norm(f, f->range * d * f->range * d), d_alpha = sigma_norm(f, d * d);
    double z = sigma_norm(f, z2), scale = 1 / sqrt(1 + f->epsilon * z2);
    double s = z - d_alpha + f->c;
    double phi = 0.5 * ((f->a + f->b) * s / sqrt(1 + s * s) + (f->a - f->b));
    double rho = bump(f, z / r_alpha);
    for (int c = 0; c < dim; ++c)
        out[c] = rho * phi * delta[c] * scale + rho * (sj[dim + c] - si[dim + c]);
}

int apf_controller_compute(apf_controller_context *ctx, const apf_controller_state *state, double *u)
{
    const flocking *f = ctx->user;
    const int first = state->owned_offset, end = state->owned_offset + state->n_owned;
    const int dim = ctx->dimension; /* 2, or 3 (ABI version 2) */
    for (int l = 0; l < dim * state->n_owned; ++l)
        u[l] = 0;
    /* each owned end of each edge, in the edges' (global) order: a robot's sum is taken in
     * the same order on any number of ranks */
    for (int e = 0; e < state->n_edges; ++e) {
        const apf_controller_edge *edge = &state->edges[e];
        const double *si = state->states + 2 * dim * edge->i, *sj = state->states + 2 * dim * edge->j;
        double term[3];
        if (edge->i >= first && edge->i < end) {
            pair_term(f, si, sj, edge->rest_length, dim, term);
            for (int c = 0; c < dim; ++c)
                u[dim * (edge->i - first) + c] += term[c];
        }
        if (edge->j >= first && edge->j < end) {
            pair_term(f, sj, si, edge->rest_length, dim, term);
            for (int c = 0; c < dim; ++c)
                u[dim * (edge->j - first) + c] += term[c];
        }
    }
    return 0;
}

void apf_controller_destroy(apf_controller_context *ctx) { free(ctx->user); }

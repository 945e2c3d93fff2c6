/* The potential in 3-D (potential.h, "3-D"): the quadratic well and the Koditschek-Rimon
 * navigation function over a spherical workspace with spherical obstacles, the same
 * formulas as the plane's (potential.c) with |.| in R^3, in the same logarithms. Written
 * for a dimension D that is a constant in each function (space.h); the plane's functions
 * stay in potential.c, bit for bit as they were. */
#include "model/potential.h"
#include "model/space.h"

#include <math.h>
#include <stdbool.h>

/* beta_k of ball k at q (positive in free space), d = q - c_k. */
static inline double ball_beta(const potential *pot, int k, const double *q, double *d, int dimension)
{
    space_sub(q, pot->discs[k].center, d, dimension);
    double r2 = pot->discs[k].radius * pot->discs[k].radius, d2 = space_dot(d, d, dimension);
    return (pot->has_workspace && k == 0) ? r2 - d2 : d2 - r2;
}

static int ball_number(const potential *pot, int k) { return pot->has_workspace ? k : k + 1; }

static inline int locate_body(const potential *pot, const double *q, double body, int dimension)
{
    for (int k = 0; k < pot->n_discs; ++k) {
        double d[SPACE_D];
        space_sub(q, pot->discs[k].center, d, dimension);
        double d2 = space_dot(d, d, dimension);
        bool workspace = pot->has_workspace && k == 0;
        double reach = workspace ? pot->discs[k].radius - body : pot->discs[k].radius + body;
        bool violated = workspace ? !(reach > 0 && reach * reach - d2 > 0) : !(d2 - reach * reach > 0);
        if (violated) return ball_number(pot, k);
    }
    return -1;
}

int potential_locate_3d(const potential *pot, const double q[3]) { return locate_body(pot, q, 0, SPACE_D); }

int potential_locate_body_3d(const potential *pot, const double q[3], double body)
{
    return locate_body(pot, q, body, SPACE_D);
}

void potential_clearances_3d(const potential *pot, const double q[3], double *to_obstacles, double *to_workspace)
{
    *to_obstacles = *to_workspace = HUGE_VAL;
    for (int k = 0; k < pot->n_discs; ++k) {
        double d[SPACE_D];
        space_sub(q, pot->discs[k].center, d, SPACE_D);
        double distance = sqrt(space_dot(d, d, SPACE_D));
        if (pot->has_workspace && k == 0)
            *to_workspace = pot->discs[k].radius - distance;
        else if (distance - pot->discs[k].radius < *to_obstacles)
            *to_obstacles = distance - pot->discs[k].radius;
    }
}

/* ln(e^a + e^b) */
static double log_add(double a, double b) { return a > b ? a + log1p(exp(b - a)) : b + log1p(exp(a - b)); }

static inline double phi_to(const potential *pot, const double *q, const double *target, int dimension)
{
    double g[SPACE_D];
    space_sub(q, target, g, dimension);
    double gamma = space_dot(g, g, dimension);
    if (pot->type == POTENTIAL_QUADRATIC) return 0.5 * gamma;
    double log_beta = 0;
    for (int k = 0; k < pot->n_discs; ++k) {
        double d[SPACE_D];
        double beta = ball_beta(pot, k, q, d, dimension);
        if (!(beta > 0)) return 1; /* outside free space */
        log_beta += log(beta);
    }
    if (gamma == 0) return 0;
    double log_gamma = log(gamma);
    return exp(log_gamma - log_add(pot->kappa * log_gamma, log_beta) / pot->kappa);
}

double potential_phi_3d(const potential *pot, const double q[3], const double target[3])
{
    return phi_to(pot, q, target, SPACE_D);
}

/* grad phi = exp(L - (1 + 1/kappa) A) (2 g - (gamma/kappa) sum grad beta_k / beta_k); with
 * magnitude false the positive factor is left out (a direction only). 0 outside free space. */
static inline void analytic_gradient(const potential *pot, const double *q, const double *target, double *grad,
                                     bool magnitude, int dimension)
{
    double g[SPACE_D];
    space_sub(q, target, g, dimension);
    if (pot->type == POTENTIAL_QUADRATIC) {
        for (int c = 0; c < dimension; ++c)
            grad[c] = g[c];
        return;
    }
    double log_beta = 0, s[SPACE_D] = {0}; /* sum of grad beta_k / beta_k */
    for (int k = 0; k < pot->n_discs; ++k) {
        double d[SPACE_D];
        double beta = ball_beta(pot, k, q, d, dimension);
        if (!(beta > 0)) {
            for (int c = 0; c < dimension; ++c)
                grad[c] = 0;
            return;
        }
        double sign = (pot->has_workspace && k == 0) ? -2.0 : 2.0;
        for (int c = 0; c < dimension; ++c)
            s[c] += sign * d[c] / beta;
        if (magnitude) log_beta += log(beta);
    }
    double gamma = space_dot(g, g, dimension), scale = gamma / pot->kappa, factor = 1;
    if (magnitude) {
        double log_sum = gamma > 0 ? log_add(pot->kappa * log(gamma), log_beta) : log_beta;
        factor = exp(log_beta - (1 + 1 / pot->kappa) * log_sum);
    }
    for (int c = 0; c < dimension; ++c)
        grad[c] = factor * (2 * g[c] - scale * s[c]);
}

/* central differences along each axis, step h (0 outside free space) */
static inline void central_gradient(const potential *pot, const double *q, const double *target, double *grad,
                                    int dimension)
{
    if (locate_body(pot, q, 0, dimension) >= 0) {
        for (int c = 0; c < dimension; ++c)
            grad[c] = 0;
        return;
    }
    double h = pot->central_step;
    for (int c = 0; c < dimension; ++c) {
        double plus[SPACE_D], minus[SPACE_D];
        for (int e = 0; e < dimension; ++e)
            plus[e] = minus[e] = q[e];
        plus[c] += h;
        minus[c] -= h;
        grad[c] = (phi_to(pot, plus, target, dimension) - phi_to(pot, minus, target, dimension)) / (2 * h);
    }
}

void potential_gradient_3d(const potential *pot, const double q[3], const double target[3], double grad[3])
{
    if (pot->gradient == GRADIENT_CENTRAL)
        central_gradient(pot, q, target, grad, SPACE_D);
    else
        analytic_gradient(pot, q, target, grad, true, SPACE_D);
}

int potential_descent_3d(const potential *pot, const double q[3], const double target[3], double direction[3])
{
    double grad[SPACE_D];
    if (pot->gradient == GRADIENT_CENTRAL)
        central_gradient(pot, q, target, grad, SPACE_D);
    else
        analytic_gradient(pot, q, target, grad, false, SPACE_D);
    double norm = sqrt(space_dot(grad, grad, SPACE_D));
    if (!(norm > 0) || !isfinite(norm)) {
        for (int c = 0; c < SPACE_D; ++c)
            direction[c] = 0;
        return 0;
    }
    for (int c = 0; c < SPACE_D; ++c)
        direction[c] = -grad[c] / norm;
    return 1;
}

int potential_locate_params_3d(const apf_params *params, const double q[3], double body)
{
    potential pot; /* no probe table needed */
    if (potential_init_geometry(&pot, params) != 0) return -1;
    int region = locate_body(&pot, q, body, SPACE_D);
    potential_destroy(&pot);
    return region;
}

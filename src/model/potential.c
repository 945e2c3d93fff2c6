/* The potential phi and its gradient (see docs/model.md, "Control input").
 * The navigation function is evaluated in logarithms: with L = sum ln beta_k and
 * A = ln(gamma^kappa + beta), phi = exp(ln gamma - A/kappa) and
 * grad phi = exp(L - (1 + 1/kappa) A) (grad gamma - (gamma/kappa) sum grad beta_k / beta_k),
 * so that products of many beta_k neither underflow nor overflow. */
#include "model/potential.h"

#include <math.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

/* potential_init with probe_directions directions in the probe's table (0: none, for the
 * geometry alone: potential_locate_params, without a copy of the parameters). */
static int init_with_probes(potential *pot, const apf_params *params, long probe_directions)
{
    memset(pot, 0, sizeof *pot);
    pot->type = params->potential_type;
    pot->target[0] = params->target[0];
    pot->target[1] = params->target[1];
    pot->target[2] = params->target[2];
    pot->kappa = params->kappa;
    pot->has_workspace = params->has_workspace;
    pot->n_discs = (int)params->n_obstacles + (params->has_workspace ? 1 : 0); /* a list's: small */
    pot->discs = calloc(pot->n_discs > 0 ? (size_t)pot->n_discs : 1, sizeof *pot->discs);
    pot->gradient = params->gradient;
    pot->central_step = params->central_step;
    pot->probe_radius = params->probe_radius;
    pot->probe_directions = (int)probe_directions;
    pot->probe_unit = calloc(2 * (size_t)pot->probe_directions + 1, sizeof *pot->probe_unit);
    if (!pot->discs || !pot->probe_unit) {
        potential_destroy(pot);
        return -1;
    }
    int k = 0;
    if (params->has_workspace) pot->discs[k++] = params->workspace;
    for (int i = 0; i < params->n_obstacles; ++i)
        pot->discs[k++] = params->obstacles[i];
    const double two_pi = 6.283185307179586476925286766559;
    for (int m = 0; m < pot->probe_directions; ++m) {
        double angle = two_pi * m / pot->probe_directions;
        pot->probe_unit[2 * m] = cos(angle);
        pot->probe_unit[2 * m + 1] = sin(angle);
    }
    return 0;
}

int potential_init(potential *pot, const apf_params *params)
{
    return init_with_probes(pot, params, params->probe_directions);
}

int potential_init_geometry(potential *pot, const apf_params *params) { return init_with_probes(pot, params, 0); }

void potential_destroy(potential *pot)
{
    free(pot->discs);
    free(pot->probe_unit);
    memset(pot, 0, sizeof *pot);
}

/* beta_k of disc k at q: positive in free space. */
static double disc_beta(const potential *pot, int k, const double q[2], double *dx, double *dy)
{
    *dx = q[0] - pot->discs[k].center[0];
    *dy = q[1] - pot->discs[k].center[1];
    double r2 = pot->discs[k].radius * pot->discs[k].radius;
    double d2 = *dx * *dx + *dy * *dy;
    return (pot->has_workspace && k == 0) ? r2 - d2 : d2 - r2;
}

/* Config numbering of disc k: 0 the workspace, 1.. the obstacles. */
static int disc_number(const potential *pot, int k) { return pot->has_workspace ? k : k + 1; }

int potential_locate(const potential *pot, const double q[2])
{
    for (int k = 0; k < pot->n_discs; ++k) {
        double dx, dy;
        if (!(disc_beta(pot, k, q, &dx, &dy) > 0)) return disc_number(pot, k);
    }
    return -1;
}

int potential_locate_body(const potential *pot, const double q[2], double body)
{
    if (body == 0) return potential_locate(pot, q); /* a point: the very same arithmetic */
    for (int k = 0; k < pot->n_discs; ++k) {
        double dx = q[0] - pot->discs[k].center[0], dy = q[1] - pot->discs[k].center[1];
        double d2 = dx * dx + dy * dy;
        bool workspace = pot->has_workspace && k == 0;
        double reach = workspace ? pot->discs[k].radius - body : pot->discs[k].radius + body;
        bool violated = workspace ? !(reach > 0 && reach * reach - d2 > 0) : !(d2 - reach * reach > 0);
        if (violated) return disc_number(pot, k);
    }
    return -1;
}

void potential_clearances(const potential *pot, const double q[2], double *to_obstacles, double *to_workspace)
{
    *to_obstacles = *to_workspace = HUGE_VAL;
    for (int k = 0; k < pot->n_discs; ++k) {
        double dx = q[0] - pot->discs[k].center[0], dy = q[1] - pot->discs[k].center[1];
        double distance = sqrt(dx * dx + dy * dy);
        if (pot->has_workspace && k == 0)
            *to_workspace = pot->discs[k].radius - distance;
        else if (distance - pot->discs[k].radius < *to_obstacles)
            *to_obstacles = distance - pot->discs[k].radius;
    }
}

int potential_locate_params(const apf_params *params, const double q[2], double body)
{
    potential pot; /* no probe table needed */
    if (potential_init_geometry(&pot, params) != 0) return -1;
    int region = potential_locate_body(&pot, q, body);
    potential_destroy(&pot);
    return region;
}

/* ln phi of the navigation function (ln 0 = -inf at the target); 0 outside free space. */
static double navigation_log_phi(const potential *pot, const double q[2], const double target[2])
{
    double log_beta = 0;
    for (int k = 0; k < pot->n_discs; ++k) {
        double dx, dy;
        double beta = disc_beta(pot, k, q, &dx, &dy);
        if (!(beta > 0)) return 0;
        log_beta += log(beta);
    }
    double gx = q[0] - target[0], gy = q[1] - target[1];
    double gamma = gx * gx + gy * gy;
    if (gamma == 0) return -HUGE_VAL;
    double log_gamma = log(gamma);
    double a = pot->kappa * log_gamma, b = log_beta;
    double log_sum = a > b ? a + log1p(exp(b - a)) : b + log1p(exp(a - b));
    return log_gamma - log_sum / pot->kappa;
}

double potential_phi_to(const potential *pot, const double q[2], const double target[2])
{
    if (pot->type == POTENTIAL_QUADRATIC) {
        double dx = q[0] - target[0], dy = q[1] - target[1];
        return 0.5 * (dx * dx + dy * dy);
    }
    return exp(navigation_log_phi(pot, q, target));
}

double potential_phi(const potential *pot, const double q[2]) { return potential_phi_to(pot, q, pot->target); }

/* The analytic gradient; with magnitude = false only its direction is needed, and the
 * positive factor exp(L - (1 + 1/kappa) A) is left out. Zero outside free space. */
static void analytic_gradient(const potential *pot, const double q[2], const double target[2], double grad[2],
                              bool magnitude)
{
    double gx = q[0] - target[0], gy = q[1] - target[1];
    if (pot->type == POTENTIAL_QUADRATIC) {
        grad[0] = gx;
        grad[1] = gy;
        return;
    }
    double log_beta = 0, sx = 0, sy = 0; /* sum of grad beta_k / beta_k */
    for (int k = 0; k < pot->n_discs; ++k) {
        double dx, dy;
        double beta = disc_beta(pot, k, q, &dx, &dy);
        if (!(beta > 0)) {
            grad[0] = grad[1] = 0;
            return;
        }
        double sign = (pot->has_workspace && k == 0) ? -2.0 : 2.0;
        sx += sign * dx / beta;
        sy += sign * dy / beta;
        if (magnitude) log_beta += log(beta); /* the direction needs no logarithms */
    }
    double gamma = gx * gx + gy * gy;
    double c = gamma / pot->kappa;
    double dir_x = 2 * gx - c * sx, dir_y = 2 * gy - c * sy;
    double factor = 1;
    if (magnitude) {
        double log_sum = log_beta;
        if (gamma > 0) {
            double a = pot->kappa * log(gamma), b = log_beta;
            log_sum = a > b ? a + log1p(exp(b - a)) : b + log1p(exp(a - b));
        }
        factor = exp(log_beta - (1 + 1 / pot->kappa) * log_sum);
    }
    grad[0] = factor * dir_x;
    grad[1] = factor * dir_y;
}

static void central_gradient(const potential *pot, const double q[2], const double target[2], double grad[2])
{
    double h = pot->central_step;
    double xp[2] = {q[0] + h, q[1]}, xm[2] = {q[0] - h, q[1]};
    double yp[2] = {q[0], q[1] + h}, ym[2] = {q[0], q[1] - h};
    if (potential_locate(pot, q) >= 0) {
        grad[0] = grad[1] = 0;
        return;
    }
    grad[0] = (potential_phi_to(pot, xp, target) - potential_phi_to(pot, xm, target)) / (2 * h);
    grad[1] = (potential_phi_to(pot, yp, target) - potential_phi_to(pot, ym, target)) / (2 * h);
}

void potential_gradient_to(const potential *pot, const double q[2], const double target[2], double grad[2])
{
    if (pot->gradient == GRADIENT_CENTRAL)
        central_gradient(pot, q, target, grad);
    else
        analytic_gradient(pot, q, target, grad, true);
}

void potential_gradient(const potential *pot, const double q[2], double grad[2])
{
    potential_gradient_to(pot, q, pot->target, grad);
}

/* A score that orders points as -phi does (larger score, smaller phi), for the probe.
 * Navigation: phi^kappa = 1 / (1 + beta / gamma^kappa), so the score is
 * ln beta - kappa ln gamma; beta's product is kept as mantissa and exponent (frexp), which
 * costs two logarithms per point instead of one per obstacle. -inf outside free space,
 * +inf at the target. */
static double descent_score(const potential *pot, const double q[2], const double target[2])
{
    double gx = q[0] - target[0], gy = q[1] - target[1];
    double gamma = gx * gx + gy * gy;
    if (pot->type == POTENTIAL_QUADRATIC) return -gamma;
    double mantissa = 1;
    int exponent = 0;
    for (int k = 0; k < pot->n_discs; ++k) {
        double dx, dy;
        double beta = disc_beta(pot, k, q, &dx, &dy);
        if (!(beta > 0)) return -HUGE_VAL;
        int e;
        mantissa = frexp(mantissa * beta, &e);
        exponent += e;
    }
    if (gamma == 0) return HUGE_VAL;
    return log(mantissa) + exponent * 0.69314718055994530942 - pot->kappa * log(gamma);
}

static int probe_descent(const potential *pot, const double q[2], const double target[2], double direction[2])
{
    double best = descent_score(pot, q, target);
    int best_m = -1;
    for (int m = 0; m < pot->probe_directions; ++m) {
        double p[2] = {q[0] + pot->probe_radius * pot->probe_unit[2 * m],
                       q[1] + pot->probe_radius * pot->probe_unit[2 * m + 1]};
        double value = descent_score(pot, p, target);
        if (value > best) {
            best = value;
            best_m = m;
        }
    }
    if (best_m < 0) {
        direction[0] = direction[1] = 0;
        return 0;
    }
    direction[0] = pot->probe_unit[2 * best_m];
    direction[1] = pot->probe_unit[2 * best_m + 1];
    return 1;
}

int potential_descent_to(const potential *pot, const double q[2], const double target[2], double direction[2])
{
    if (pot->gradient == GRADIENT_PROBE) return probe_descent(pot, q, target, direction);
    double grad[2];
    if (pot->gradient == GRADIENT_CENTRAL)
        central_gradient(pot, q, target, grad);
    else
        analytic_gradient(pot, q, target, grad, false);
    double norm = hypot(grad[0], grad[1]);
    if (!(norm > 0)) {
        direction[0] = direction[1] = 0;
        return 0;
    }
    direction[0] = -grad[0] / norm;
    direction[1] = -grad[1] / norm;
    return 1;
}

int potential_descent(const potential *pot, const double q[2], double direction[2])
{
    return potential_descent_to(pot, q, pot->target, direction);
}

/* The step coupling's amplification and its limits (see stability_step.h). */
#include "analysis/stability_step.h"

#include "analysis/stability_dense.h"
#include "analysis/stability_polynomial.h"

#include <complex.h>
#include <math.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

/* R(hL) and phi(hL) = (R(hL) - I) (hL)^-1 of classic RK4 for one coordinate's
 * L = [[0, 1], [0, -gamma]] (row-major 2 x 2): the sums of coef[k] (hL)^k and
 * coef[k+1] (hL)^k, coef the tableau's exact polynomial. */
static void rk4_blocks(double h, double gamma, double R[4], double P[4])
{
    double coef[STABILITY_MAX_DEGREE + 1];
    const int degree = stability_polynomial_rk4(coef);
    double Z[4] = {0, h, 0, -h * gamma}, power[4] = {1, 0, 0, 1};
    for (int e = 0; e < 4; ++e) {
        R[e] = coef[0] * power[e];
        P[e] = coef[1] * power[e];
    }
    for (int k = 1; k <= degree; ++k) {
        double next[4] = {power[0] * Z[0] + power[1] * Z[2], power[0] * Z[1] + power[1] * Z[3],
                          power[2] * Z[0] + power[3] * Z[2], power[2] * Z[1] + power[3] * Z[3]};
        memcpy(power, next, sizeof power);
        for (int e = 0; e < 4; ++e) {
            R[e] += coef[k] * power[e];
            if (k < degree) P[e] += coef[k + 1] * power[e];
        }
    }
}

/* ------------------------------------------------------------------------------------ */
/* One mode                                                                              */
/* ------------------------------------------------------------------------------------ */

/* Spectral radius of the step coupling's 2 x 2 amplification for one mode. */
static double step_mode_radius(double h, double omega2, double d_held, double d_stage)
{
    double R[4], P[4];
    rk4_blocks(h, d_stage, R, P);
    /* Amp = R + h P [[0, 0], [-omega2, -d_held]] */
    double a = R[0] + h * P[1] * -omega2, b = R[1] + h * P[1] * -d_held;
    double c = R[2] + h * P[3] * -omega2, d = R[3] + h * P[3] * -d_held;
    double complex tr = a + d, det = a * d - b * c;
    double complex root = csqrt(tr * tr - 4 * det);
    return fmax(cabs((tr + root) / 2), cabs((tr - root) / 2));
}

double stability_step_mode_limit(double omega2, double d_held, double d_stage)
{
    double scale = sqrt(fabs(omega2)) + fabs(d_held) + fabs(d_stage);
    if (!(scale > 0)) return HUGE_VAL;
    const double bound = 1 + 1e-12;
    double h = 1e-6 / scale, before = 0;
    if (step_mode_radius(h, omega2, d_held, d_stage) > bound) return 0;
    while (step_mode_radius(h, omega2, d_held, d_stage) <= bound) {
        before = h;
        h *= 1.05;
        if (h > 1e3 / scale) return HUGE_VAL;
    }
    double lo = before, hi = h;
    for (int k = 0; k < 60; ++k) {
        double mid = 0.5 * (lo + hi);
        if (step_mode_radius(mid, omega2, d_held, d_stage) > bound)
            hi = mid;
        else
            lo = mid;
    }
    return lo;
}

/* ------------------------------------------------------------------------------------ */
/* The whole swarm, dense                                                                */
/* ------------------------------------------------------------------------------------ */

typedef struct step_system {
    int n;               /* robots */
    int D;               /* the dimension: a robot's state is 2 D values */
    const double *gamma; /* c / m_i */
    const double *J;     /* 2Dn x 2Dn, column-major */
    double *amp, *wr, *wi; /* scratch: the amplification and its eigenvalues */
} step_system;

/* The amplification y_{n+1} = (R(hL) + h phi(hL) B) y_n, where L holds the stage-evaluated
 * terms (dq/dt = v, -c v / m) and B = J - L the held ones. */
static void step_amplification(const step_system *sys, double h)
{
    const size_t D = (size_t)sys->D, N = 2 * D * (size_t)sys->n;
    const double *J = sys->J;
    double *amp = sys->amp;
    memset(amp, 0, N * N * sizeof *amp);
    for (int i = 0; i < sys->n; ++i) {
        double R[4], P[4];
        rk4_blocks(h, sys->gamma[i], R, P);
        for (size_t a = 0; a < D; ++a) {
            size_t pq = 2 * D * (size_t)i + a, pv = pq + D;
            amp[pq + pq * N] += R[0];
            amp[pq + pv * N] += R[1];
            amp[pv + pq * N] += R[2];
            amp[pv + pv * N] += R[3];
            for (size_t col = 0; col < N; ++col) {
                double held = J[pv + col * N];
                if (col == pv) held += sys->gamma[i];
                if (held == 0) continue;
                amp[pq + col * N] += h * P[1] * held;
                amp[pv + col * N] += h * P[3] * held;
            }
        }
    }
}

/* Is the step coupling at h stable: rho(amplification) <= exp(h g)? *failed is set if
 * LAPACK fails. */
static bool step_stable(const step_system *sys, double h, double g, bool *failed)
{
    double radius = HUGE_VAL;
    step_amplification(sys, h);
    if (stability_spectral_radius(2 * sys->D * sys->n, sys->amp, sys->wr, sys->wi, &radius) != 0) *failed = true;
    return radius <= exp(h * g) * (1 + 1e-12);
}

int stability_step_limit(int dimension, int n_robots, const double *gamma, const double *J, double growth,
                         double guess, double *limit)
{
    const size_t N = 2 * (size_t)dimension * (size_t)n_robots;
    step_system sys = {.n = n_robots, .D = dimension, .gamma = gamma, .J = J};
    sys.amp = malloc(N * N * sizeof *sys.amp);
    sys.wr = malloc(N * sizeof *sys.wr);
    sys.wi = malloc(N * sizeof *sys.wi);
    int status = -1;
    bool failed = false;
    if (!sys.amp || !sys.wr || !sys.wi) goto done;
    double g = fmax(0, growth);
    double lo = 0, hi = 0, h = guess > 0 && isfinite(guess) ? guess : 1e-3;
    bool stable = step_stable(&sys, h, g, &failed);
    if (stable) {
        for (int k = 0; k < 200 && stable; ++k) {
            lo = h;
            h *= 1.5;
            stable = step_stable(&sys, h, g, &failed);
        }
        hi = stable ? HUGE_VAL : h;
    } else {
        for (int k = 0; k < 60 && !stable; ++k) {
            hi = h;
            h /= 2;
            stable = step_stable(&sys, h, g, &failed);
        }
        lo = stable ? h : 0;
    }
    if (lo > 0 && isfinite(hi))
        while ((hi - lo) > 1e-6 * lo) {
            double mid = 0.5 * (lo + hi);
            if (step_stable(&sys, mid, g, &failed))
                lo = mid;
            else
                hi = mid;
        }
    *limit = isfinite(hi) ? lo : HUGE_VAL;
    status = failed ? -1 : 0;
done:
    free(sys.amp);
    free(sys.wr);
    free(sys.wi);
    return status;
}

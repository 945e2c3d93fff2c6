/* The stability advisor (see stability.h and docs/model.md, "Stability of the time
 * steppers").
 *
 * The first-order system y = (x, y, vx, vy per robot) linearized at t_start:
 *     J = [ 0                 I               ]
 *         [ M^-1 (Ju - K)     -M^-1 (c I + D)  ]
 * with, per edge (i, j), r = q_i - q_j, s = v_i - v_j, g = k_s C + k_d Cd:
 *     K block  A = 2 k_s r r^T + 2 k_d r s^T + g I   (+A on ii, jj; -A on ij, ji)
 *     D block  2 k_d r r^T                           (same pattern)
 * and Ju the 2 x 2 derivative of each robot's control input u(q) (-k_f I for the
 * quadratic potential with the gradient law, central differences of u otherwise). */
#include "analysis/stability.h"

#include "model/potential.h"

#include <arkode/arkode_butcher_erk.h>
#include <complex.h>
#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------------------------------ */
/* Stability polynomials and regions                                                     */
/* ------------------------------------------------------------------------------------ */

int stability_polynomial(int stages, const double *A, const double *b, double *coef)
{
    double w[STABILITY_MAX_DEGREE], next[STABILITY_MAX_DEGREE];
    if (stages < 1 || stages > STABILITY_MAX_DEGREE) return -1;
    for (int k = 0; k < stages; ++k)
        w[k] = 1;
    coef[0] = 1;
    int degree = 0;
    for (int k = 1; k <= stages; ++k) {
        double sum = 0;
        for (int i = 0; i < stages; ++i)
            sum += b[i] * w[i];
        coef[k] = sum;
        if (sum != 0) degree = k;
        for (int i = 0; i < stages; ++i) {
            next[i] = 0;
            for (int j = 0; j < stages; ++j)
                next[i] += A[i * stages + j] * w[j];
        }
        memcpy(w, next, sizeof w);
    }
    return degree;
}

int stability_polynomial_of(const char *method, double coef[STABILITY_MAX_DEGREE + 1])
{
    memset(coef, 0, (STABILITY_MAX_DEGREE + 1) * sizeof *coef);
    if (strcmp(method, "rk4") == 0) {
        const double A[16] = {0, 0, 0, 0, 0.5, 0, 0, 0, 0, 0.5, 0, 0, 0, 0, 1, 0};
        const double b[4] = {1.0 / 6, 1.0 / 3, 1.0 / 3, 1.0 / 6};
        return stability_polynomial(4, A, b, coef);
    }
    if (strncmp(method, "ARKODE_", 7) != 0) return -1;
    ARKodeButcherTable table = ARKodeButcherTable_LoadERKByName(method);
    if (!table) return -1;
    int s = table->stages;
    int degree = -1;
    if (s <= STABILITY_MAX_DEGREE) {
        double A[STABILITY_MAX_DEGREE * STABILITY_MAX_DEGREE], b[STABILITY_MAX_DEGREE];
        for (int i = 0; i < s; ++i) {
            b[i] = table->b[i];
            for (int j = 0; j < s; ++j)
                A[i * s + j] = table->A[i][j];
        }
        degree = stability_polynomial(s, A, b, coef);
    }
    ARKodeButcherTable_Free(table);
    return degree;
}

static double poly_abs2(const double *coef, int degree, double complex z)
{
    double complex value = coef[degree];
    for (int k = degree - 1; k >= 0; --k)
        value = value * z + coef[k];
    return creal(value) * creal(value) + cimag(value) * cimag(value);
}

double stability_ray_limit(const double *coef, int degree, double re, double im)
{
    if (re > 0) re = 0; /* a growing mode: its ray never lies in the region; use its frequency */
    double magnitude = hypot(re, im);
    if (!(magnitude > 0)) return HUGE_VAL;
    double complex u = (re + I * im) / magnitude;
    const double dt = 0.002, t_max = 60, bound = 1 + 1e-12;
    double before = 0;
    for (double t = dt; t <= t_max; t += dt) {
        if (poly_abs2(coef, degree, t * u) > bound) {
            double lo = before, hi = t;
            for (int k = 0; k < 60; ++k) {
                double mid = 0.5 * (lo + hi);
                if (poly_abs2(coef, degree, mid * u) > bound)
                    hi = mid;
                else
                    lo = mid;
            }
            return lo / magnitude;
        }
        before = t;
    }
    return HUGE_VAL;
}

/* R(hL) and phi(hL) = (R(hL) - I) (hL)^-1 of classic RK4 for one coordinate's
 * L = [[0, 1], [0, -gamma]] (row-major 2 x 2). */
static void rk4_blocks(double h, double gamma, double R[4], double P[4])
{
    double Z[4] = {0, h, 0, -h * gamma}, power[4] = {1, 0, 0, 1};
    const double r_coef[5] = {1, 1, 1.0 / 2, 1.0 / 6, 1.0 / 24};
    const double p_coef[4] = {1, 1.0 / 2, 1.0 / 6, 1.0 / 24};
    for (int e = 0; e < 4; ++e) {
        R[e] = r_coef[0] * power[e];
        P[e] = p_coef[0] * power[e];
    }
    for (int k = 1; k <= 4; ++k) {
        double next[4] = {power[0] * Z[0] + power[1] * Z[2], power[0] * Z[1] + power[1] * Z[3],
                          power[2] * Z[0] + power[3] * Z[2], power[2] * Z[1] + power[3] * Z[3]};
        memcpy(power, next, sizeof power);
        for (int e = 0; e < 4; ++e) {
            R[e] += r_coef[k] * power[e];
            if (k < 4) P[e] += p_coef[k] * power[e];
        }
    }
}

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
/* The linearization                                                                     */
/* ------------------------------------------------------------------------------------ */

typedef struct linear_model {
    int n;          /* robots */
    int n_edges;
    const int (*edges)[2];
    double *q, *v;  /* 2 n each */
    double *mass;   /* n */
    double *gamma;  /* c / m_i, n */
    double *ju;     /* 4 n: du_i/dq_i row-major */
    double *A, *D;  /* 4 per edge: the K and D blocks */
} linear_model;

static void control_at(const potential *pot, int law, double gain, const double q[2], double u[2])
{
    if (law == LAW_NORMALIZED) {
        double direction[2];
        potential_descent(pot, q, direction);
        u[0] = gain * direction[0];
        u[1] = gain * direction[1];
    } else {
        double grad[2];
        potential_gradient(pot, q, grad);
        u[0] = -gain * grad[0];
        u[1] = -gain * grad[1];
    }
}

static void model_destroy(linear_model *m)
{
    free(m->q);
    free(m->v);
    free(m->mass);
    free(m->gamma);
    free(m->ju);
    free(m->A);
    free(m->D);
    memset(m, 0, sizeof *m);
}

static int model_init(linear_model *m, const apf_params *p)
{
    memset(m, 0, sizeof *m);
    int n = p->n_robots, ne = p->n_edges;
    m->n = n;
    m->n_edges = ne;
    m->edges = (const int(*)[2])p->edges;
    m->q = calloc(2 * (size_t)n, sizeof *m->q);
    m->v = calloc(2 * (size_t)n, sizeof *m->v);
    m->mass = calloc((size_t)n, sizeof *m->mass);
    m->gamma = calloc((size_t)n, sizeof *m->gamma);
    m->ju = calloc(4 * (size_t)n, sizeof *m->ju);
    m->A = calloc(4 * (size_t)ne + 1, sizeof *m->A);
    m->D = calloc(4 * (size_t)ne + 1, sizeof *m->D);
    if (!m->q || !m->v || !m->mass || !m->gamma || !m->ju || !m->A || !m->D) {
        model_destroy(m);
        return -1;
    }
    /* the analytic gradient whatever the run's method: the probe's direction is piecewise
     * constant, and its linearization is the analytic one's */
    apf_params geometry = *p;
    geometry.gradient = GRADIENT_ANALYTIC;
    geometry.probe_directions = 0;
    potential pot;
    if (potential_init(&pot, &geometry) != 0) {
        model_destroy(m);
        return -1;
    }
    for (int i = 0; i < n; ++i) {
        const apf_robot *robot = &p->robots[i];
        m->q[2 * i] = robot->position[0];
        m->q[2 * i + 1] = robot->position[1];
        m->v[2 * i] = robot->velocity[0];
        m->v[2 * i + 1] = robot->velocity[1];
        m->mass[i] = robot->mass;
        m->gamma[i] = p->damping / robot->mass;
        double *ju = m->ju + 4 * (size_t)i;
        if (p->potential_type == POTENTIAL_QUADRATIC && p->law == LAW_GRADIENT) {
            ju[0] = ju[3] = -p->gain;
            continue;
        }
        const double *q = robot->position;
        double delta = 1e-6 * (1 + hypot(q[0], q[1]));
        for (int col = 0; col < 2; ++col) {
            double plus[2] = {q[0], q[1]}, minus[2] = {q[0], q[1]}, up[2], um[2];
            plus[col] += delta;
            minus[col] -= delta;
            control_at(&pot, p->law, p->gain, plus, up);
            control_at(&pot, p->law, p->gain, minus, um);
            ju[0 * 2 + col] = (up[0] - um[0]) / (2 * delta);
            ju[1 * 2 + col] = (up[1] - um[1]) / (2 * delta);
        }
    }
    potential_destroy(&pot);
    const double ks = p->stiffness, kd = p->formation_damping;
    for (int e = 0; e < ne; ++e) {
        int i = p->edges[e][0], j = p->edges[e][1];
        double r[2] = {m->q[2 * i] - m->q[2 * j], m->q[2 * i + 1] - m->q[2 * j + 1]};
        double s[2] = {m->v[2 * i] - m->v[2 * j], m->v[2 * i + 1] - m->v[2 * j + 1]};
        double d = p->rest_initial ? hypot(r[0], r[1]) : p->rest_length;
        double g = ks * (r[0] * r[0] + r[1] * r[1] - d * d) + kd * 2 * (r[0] * s[0] + r[1] * s[1]);
        double *A = m->A + 4 * (size_t)e, *D = m->D + 4 * (size_t)e;
        for (int a = 0; a < 2; ++a)
            for (int b = 0; b < 2; ++b) {
                A[2 * a + b] = 2 * ks * r[a] * r[b] + 2 * kd * r[a] * s[b] + (a == b ? g : 0);
                D[2 * a + b] = 2 * kd * r[a] * r[b];
            }
    }
    return 0;
}

/* The dense 4n x 4n Jacobian, column-major. */
static void model_jacobian(const linear_model *m, double *J)
{
    const size_t N = 4 * (size_t)m->n;
#define AT(row, col) J[(size_t)(row) + (size_t)(col)*N]
    memset(J, 0, N * N * sizeof *J);
    for (int i = 0; i < m->n; ++i) {
        size_t base = 4 * (size_t)i;
        AT(base + 0, base + 2) = 1;
        AT(base + 1, base + 3) = 1;
        for (int a = 0; a < 2; ++a) {
            for (int b = 0; b < 2; ++b)
                AT(base + 2 + a, base + b) += m->ju[4 * (size_t)i + 2 * a + b] / m->mass[i];
            AT(base + 2 + a, base + 2 + a) -= m->gamma[i];
        }
    }
    for (int e = 0; e < m->n_edges; ++e) {
        int ends[2] = {m->edges[e][0], m->edges[e][1]};
        const double *A = m->A + 4 * (size_t)e, *D = m->D + 4 * (size_t)e;
        for (int x = 0; x < 2; ++x)
            for (int y = 0; y < 2; ++y) {
                int i = ends[x], j = ends[y];
                double sign = x == y ? -1.0 : 1.0; /* dv_i/dq_i = -A/m_i, dv_i/dq_j = +A/m_i */
                for (int a = 0; a < 2; ++a)
                    for (int b = 0; b < 2; ++b) {
                        AT(4 * (size_t)i + 2 + a, 4 * (size_t)j + b) += sign * A[2 * a + b] / m->mass[i];
                        AT(4 * (size_t)i + 2 + a, 4 * (size_t)j + 2 + b) += sign * D[2 * a + b] / m->mass[i];
                    }
            }
    }
#undef AT
}

/* Largest eigenvalue modulus of a dense column-major n x n matrix (destroyed). */
static int spectral_radius(int n, double *matrix, double *wr, double *wi, double *radius)
{
    lapack_int info = LAPACKE_dgeev(LAPACK_COL_MAJOR, 'N', 'N', n, matrix, n, wr, wi, NULL, 1, NULL, 1);
    if (info != 0) return -1;
    *radius = 0;
    for (int k = 0; k < n; ++k)
        *radius = fmax(*radius, hypot(wr[k], wi[k]));
    return 0;
}

/* The step coupling's amplification y_{n+1} = (R(hL) + h phi(hL) B) y_n, where L holds the
 * stage-evaluated terms (dq/dt = v, -c v / m) and B = J - L the held ones. */
static void step_amplification(const linear_model *m, const double *J, double h, double *amp)
{
    const size_t N = 4 * (size_t)m->n;
    memset(amp, 0, N * N * sizeof *amp);
    for (int i = 0; i < m->n; ++i) {
        double R[4], P[4];
        rk4_blocks(h, m->gamma[i], R, P);
        for (int a = 0; a < 2; ++a) {
            size_t pq = 4 * (size_t)i + a, pv = pq + 2;
            amp[pq + pq * N] += R[0];
            amp[pq + pv * N] += R[1];
            amp[pv + pq * N] += R[2];
            amp[pv + pv * N] += R[3];
            for (size_t col = 0; col < N; ++col) {
                double held = J[pv + col * N];
                if (col == pv) held += m->gamma[i];
                if (held == 0) continue;
                amp[pq + col * N] += h * P[1] * held;
                amp[pv + col * N] += h * P[3] * held;
            }
        }
    }
}

/* ------------------------------------------------------------------------------------ */
/* Large N: Lanczos on S = M^-1/2 sym(K - Ju) M^-1/2, matrix-free                        */
/* ------------------------------------------------------------------------------------ */

static void stiffness_times(const linear_model *m, const double *x, double *y)
{
    for (int i = 0; i < m->n; ++i) {
        const double *ju = m->ju + 4 * (size_t)i;
        double s01 = 0.5 * (ju[1] + ju[2]);
        double xi0 = x[2 * i] / sqrt(m->mass[i]), xi1 = x[2 * i + 1] / sqrt(m->mass[i]);
        y[2 * i] = -(ju[0] * xi0 + s01 * xi1);
        y[2 * i + 1] = -(s01 * xi0 + ju[3] * xi1);
    }
    for (int e = 0; e < m->n_edges; ++e) {
        int i = m->edges[e][0], j = m->edges[e][1];
        const double *A = m->A + 4 * (size_t)e;
        double a01 = 0.5 * (A[1] + A[2]);
        double dx = x[2 * i] / sqrt(m->mass[i]) - x[2 * j] / sqrt(m->mass[j]);
        double dy = x[2 * i + 1] / sqrt(m->mass[i]) - x[2 * j + 1] / sqrt(m->mass[j]);
        double fx = A[0] * dx + a01 * dy, fy = a01 * dx + A[3] * dy;
        y[2 * i] += fx;
        y[2 * i + 1] += fy;
        y[2 * j] -= fx;
        y[2 * j + 1] -= fy;
    }
    for (int i = 0; i < m->n; ++i) {
        y[2 * i] /= sqrt(m->mass[i]);
        y[2 * i + 1] /= sqrt(m->mass[i]);
    }
}

/* Largest eigenvalue of S and its Ritz vector x (2n, unit), by Lanczos with full
 * reorthogonalization. */
static int lanczos_top(const linear_model *m, int max_steps, double *theta, double *x, int *steps)
{
    const int n2 = 2 * m->n;
    int k_max = max_steps < n2 ? max_steps : n2;
    double *Q = calloc((size_t)k_max * n2, sizeof *Q);
    double *w = calloc((size_t)n2, sizeof *w);
    double *alpha = calloc((size_t)k_max, sizeof *alpha), *beta = calloc((size_t)k_max, sizeof *beta);
    double *Z = calloc((size_t)k_max * k_max, sizeof *Z), *work = calloc(2 * (size_t)k_max + 2, sizeof *work);
    int status = -1;
    if (!Q || !w || !alpha || !beta || !Z || !work) goto done;
    unsigned long seed = 12345;
    double norm = 0;
    for (int r = 0; r < n2; ++r) {
        seed = seed * 6364136223846793005UL + 1442695040888963407UL;
        Q[r] = (double)(seed >> 11) / 9007199254740992.0 - 0.5;
        norm += Q[r] * Q[r];
    }
    norm = sqrt(norm);
    for (int r = 0; r < n2; ++r)
        Q[r] /= norm;
    int k = 0;
    for (; k < k_max; ++k) {
        double *qk = Q + (size_t)k * n2;
        stiffness_times(m, qk, w);
        double a = 0;
        for (int r = 0; r < n2; ++r)
            a += w[r] * qk[r];
        alpha[k] = a;
        /* full reorthogonalization, twice; above 10^6 unknowns (where it would cost seconds)
         * against the last two vectors only: the largest Ritz value still converges from
         * below to the top eigenvalue (lost orthogonality only adds copies of it) */
        int from = n2 > 1000000 ? (k > 1 ? k - 1 : 0) : 0;
        for (int pass = 0; pass < 2; ++pass)
            for (int l = from; l <= k; ++l) {
                const double *ql = Q + (size_t)l * n2;
                double dot = 0;
                for (int r = 0; r < n2; ++r)
                    dot += w[r] * ql[r];
                for (int r = 0; r < n2; ++r)
                    w[r] -= dot * ql[r];
            }
        double b = 0;
        for (int r = 0; r < n2; ++r)
            b += w[r] * w[r];
        b = sqrt(b);
        beta[k] = b;
        if (k + 1 == k_max || b <= 1e-12 * (fabs(a) + 1e-300)) {
            ++k;
            break;
        }
        double *next = Q + (size_t)(k + 1) * n2;
        for (int r = 0; r < n2; ++r)
            next[r] = w[r] / b;
    }
    /* eigenpairs of the k x k tridiagonal T */
    double *d = alpha, *e = beta;
    lapack_int info = LAPACKE_dstev(LAPACK_COL_MAJOR, 'V', k, d, e, Z, k);
    if (info != 0) goto done;
    int top = k - 1; /* dstev sorts ascending */
    *theta = d[top];
    for (int r = 0; r < n2; ++r) {
        double sum = 0;
        for (int l = 0; l < k; ++l)
            sum += Q[(size_t)l * n2 + r] * Z[(size_t)l + (size_t)top * k];
        x[r] = sum;
    }
    *steps = k;
    status = 0;
done:
    free(Q);
    free(w);
    free(alpha);
    free(beta);
    free(Z);
    free(work);
    return status;
}

/* ------------------------------------------------------------------------------------ */
/* The analysis                                                                          */
/* ------------------------------------------------------------------------------------ */

static double gamma_max(const linear_model *m)
{
    double g = 0;
    for (int i = 0; i < m->n; ++i)
        g = fmax(g, m->gamma[i]);
    return g;
}

/* Is the step coupling at h stable: rho(amplification) <= exp(h g) (g >= 0, the physical
 * growth, which no step can remove)? *failed is set if LAPACK fails. */
static bool step_stable(const linear_model *m, const double *J, double h, double g, double *amp, double *wr,
                        double *wi, bool *failed)
{
    double radius = HUGE_VAL;
    step_amplification(m, J, h, amp);
    if (spectral_radius(4 * m->n, amp, wr, wi, &radius) != 0) *failed = true;
    return radius <= exp(h * g) * (1 + 1e-12);
}

/* The exact step-coupling limit: from guess, up by 1.5 or down by 2 to bracket the
 * stability boundary, then bisection to a relative 1e-6. */
static int exact_step_limit(const linear_model *m, const double *J, double growth, double guess, double *limit)
{
    const int N = 4 * m->n;
    double *amp = malloc((size_t)N * N * sizeof *amp), *wr = malloc((size_t)N * sizeof *wr),
           *wi = malloc((size_t)N * sizeof *wi);
    int status = -1;
    bool failed = false;
    if (!amp || !wr || !wi) goto done;
    double g = fmax(0, growth);
    double lo = 0, hi = 0, h = guess > 0 && isfinite(guess) ? guess : 1e-3;
    bool stable = step_stable(m, J, h, g, amp, wr, wi, &failed);
    if (stable) {
        for (int k = 0; k < 200 && stable; ++k) {
            lo = h;
            h *= 1.5;
            stable = step_stable(m, J, h, g, amp, wr, wi, &failed);
        }
        hi = stable ? HUGE_VAL : h;
    } else {
        for (int k = 0; k < 60 && !stable; ++k) {
            hi = h;
            h /= 2;
            stable = step_stable(m, J, h, g, amp, wr, wi, &failed);
        }
        lo = stable ? h : 0;
    }
    if (lo > 0 && isfinite(hi))
        while ((hi - lo) > 1e-6 * lo) {
            double mid = 0.5 * (lo + hi);
            if (step_stable(m, J, mid, g, amp, wr, wi, &failed))
                lo = mid;
            else
                hi = mid;
        }
    *limit = isfinite(hi) ? lo : HUGE_VAL;
    status = failed ? -1 : 0;
done:
    free(amp);
    free(wr);
    free(wi);
    return status;
}

int stability_analyze(const apf_params *p, stability_report *r) { return stability_analyze_path(p, r, -1); }

int stability_analyze_path(const apf_params *p, stability_report *r, int path)
{
    memset(r, 0, sizeof *r);
    linear_model m;
    if (model_init(&m, p) != 0) return -1;
    int status = -1;
    double rk4_coef[STABILITY_MAX_DEGREE + 1], method_coef[STABILITY_MAX_DEGREE + 1];
    int rk4_degree = stability_polynomial_of("rk4", rk4_coef);
    int method_degree = -1;
    const bool arkode = p->integrator == INTEGRATOR_ARKODE;
    if (arkode) method_degree = stability_polynomial_of(p->arkode_method, method_coef);
    r->has_method = arkode && !p->arkode_imex && method_degree > 0;
    r->h_rk4 = r->h_method = r->h_step = HUGE_VAL;
    r->h_imex = HUGE_VAL;
    double *J = NULL, *work = NULL, *wr = NULL, *wi = NULL, *x = NULL;
    const int n = p->n_robots, N = 4 * n;
    double gmax = gamma_max(&m);

    if (path > 0 || (path < 0 && n <= STABILITY_EXACT_MAX)) {
        r->exact = true;
        J = malloc((size_t)N * N * sizeof *J);
        work = malloc((size_t)N * N * sizeof *work);
        wr = malloc((size_t)N * sizeof *wr);
        wi = malloc((size_t)N * sizeof *wi);
        if (!J || !work || !wr || !wi) goto done;
        model_jacobian(&m, J);
        memcpy(work, J, (size_t)N * N * sizeof *J);
        if (spectral_radius(N, work, wr, wi, &r->rho) != 0) goto done;
        r->growth = -HUGE_VAL;
        for (int k = 0; k < N; ++k) {
            double mag = hypot(wr[k], wi[k]);
            if (mag >= r->rho && wi[k] >= 0) {
                r->lambda[0] = wr[k];
                r->lambda[1] = wi[k];
            }
            r->growth = fmax(r->growth, wr[k]);
            if (wi[k] < 0) continue; /* its conjugate gives the same limit */
            r->h_rk4 = fmin(r->h_rk4, stability_ray_limit(rk4_coef, rk4_degree, wr[k], wi[k]));
            if (r->has_method)
                r->h_method = fmin(r->h_method, stability_ray_limit(method_coef, method_degree, wr[k], wi[k]));
        }
    } else {
        x = malloc(2 * (size_t)n * sizeof *x);
        if (!x) goto done;
        double theta = 0;
        /* 120 steps, fewer when their basis would pass 8e6 doubles (64 MB): 30 at least */
        double budget_steps = 8e6 / (2.0 * n);
        int steps = budget_steps >= 120 ? 120 : budget_steps <= 30 ? 30 : (int)budget_steps;
        if (lanczos_top(&m, steps, &theta, x, &r->lanczos_steps) != 0) goto done;
        double d_stage = 0, d_held = 0;
        for (int i = 0; i < n; ++i)
            d_stage += m.gamma[i] * (x[2 * i] * x[2 * i] + x[2 * i + 1] * x[2 * i + 1]);
        for (int e = 0; e < m.n_edges; ++e) {
            int i = m.edges[e][0], j = m.edges[e][1];
            const double *D = m.D + 4 * (size_t)e;
            double dx = x[2 * i] / sqrt(m.mass[i]) - x[2 * j] / sqrt(m.mass[j]);
            double dy = x[2 * i + 1] / sqrt(m.mass[i]) - x[2 * j + 1] / sqrt(m.mass[j]);
            d_held += dx * (D[0] * dx + D[1] * dy) + dy * (D[2] * dx + D[3] * dy);
        }
        double d = d_stage + d_held;
        double complex lambda = theta > d * d / 4 ? -d / 2 + I * sqrt(theta - d * d / 4)
                                                  : -d / 2 + sqrt(fmax(0, d * d / 4 - theta));
        if (theta <= 0) lambda = 0;
        r->lambda[0] = creal(lambda);
        r->lambda[1] = cimag(lambda);
        r->rho = fmax(cabs(lambda), gmax);
        r->growth = 0; /* not estimated on this path */
        r->omega_max = theta > 0 ? sqrt(theta) : 0;
        double modes[2][2] = {{creal(lambda), cimag(lambda)}, {-gmax, 0}};
        for (int k = 0; k < 2; ++k) {
            r->h_rk4 = fmin(r->h_rk4, stability_ray_limit(rk4_coef, rk4_degree, modes[k][0], modes[k][1]));
            if (r->has_method)
                r->h_method =
                    fmin(r->h_method, stability_ray_limit(method_coef, method_degree, modes[k][0], modes[k][1]));
        }
        if (theta > 0) r->h_step = stability_step_mode_limit(theta, d_held, d_stage);
    }

    /* omega_max on the exact path: the largest |lambda| among the oscillatory modes */
    if (r->exact) {
        for (int k = 0; k < N; ++k)
            if (wi[k] > 0) r->omega_max = fmax(r->omega_max, hypot(wr[k], wi[k]));
    }
    r->h_step_simple = r->omega_max > 0 ? 2 * p->damping / (r->omega_max * r->omega_max) : HUGE_VAL;
    if (r->exact) {
        double guess = fmin(r->h_step_simple, r->h_rk4);
        if (exact_step_limit(&m, J, r->growth, guess, &r->h_step) != 0) goto done;
    }
    /* a "limit" below 1e-4 / |lambda| only reflects the bisection's tolerance: the mode grows
     * at every step (no friction against held springs) */
    if (r->h_step * r->rho < 1e-4) r->h_step = 0;
    if (arkode && p->arkode_imex && method_degree > 0 && gmax > 0)
        r->h_imex = stability_ray_limit(method_coef, method_degree, -gmax, 0);

    /* which limit the configured run is under */
    r->h_limit = HUGE_VAL;
    if (!arkode) {
        if (p->coupling == COUPLING_STEP) {
            r->h_limit = r->h_step;
            r->limit_of = "step coupling";
        } else {
            r->h_limit = r->h_rk4;
            r->limit_of = "rk4, stage";
        }
    } else if (p->arkode_adaptive) {
        r->limit_of = "arkode adaptive: its error control chooses the steps";
    } else if (p->arkode_imex) {
        r->h_limit = r->h_imex;
        r->limit_of = "imex, explicit part";
    } else {
        r->h_limit = r->h_method;
        r->limit_of = p->arkode_method;
    }
    status = 0;
done:
    free(J);
    free(work);
    free(wr);
    free(wi);
    free(x);
    model_destroy(&m);
    return status;
}

/* "0.0211", "inf" */
static const char *format_step(double h, char *buffer, size_t size)
{
    if (isfinite(h))
        snprintf(buffer, size, "%.3g", h);
    else
        snprintf(buffer, size, "none");
    return buffer;
}

void stability_print(FILE *stream, const char *prefix, const apf_params *p, const stability_report *r)
{
    char a[32], b[32], c[32];
    if (r->exact)
        fprintf(stream, "%sstability: linearization at t_start, exact spectrum (LAPACK dgeev, %d x %d)\n", prefix,
                4 * p->n_robots, 4 * p->n_robots);
    else
        fprintf(stream,
                "%sstability: linearization at t_start, fastest mode by Lanczos (%d iterations on the %d x %d "
                "mass-normalized stiffness) and its modal damping\n",
                prefix, r->lanczos_steps, 2 * p->n_robots, 2 * p->n_robots);
    fprintf(stream, "%sstability: largest |lambda| = %.6g /s (lambda = %.6g %+.6gi), omega_max = %.6g rad/s\n",
            prefix, r->rho, r->lambda[0], r->lambda[1], r->omega_max);
    fprintf(stream, "%slargest stable step: %s (rk4, stage); %s (step coupling; 2c/omega_max^2 = %s)", prefix,
            format_step(r->h_rk4, a, sizeof a), format_step(r->h_step, b, sizeof b),
            format_step(r->h_step_simple, c, sizeof c));
    if (r->has_method) fprintf(stream, "; %s (%s)", format_step(r->h_method, a, sizeof a), p->arkode_method);
    if (p->integrator == INTEGRATOR_ARKODE && p->arkode_imex)
        fprintf(stream, "; imex (%s): not limited by the springs, explicit part h <= %s", p->arkode_method,
                format_step(r->h_imex, a, sizeof a));
    fputc('\n', stream);
    double h = params_step(p);
    if (!isfinite(r->h_limit))
        fprintf(stream, "%sstability: this run (h = %g, %s): no step limit applies\n", prefix, h,
                r->limit_of ? r->limit_of : "-");
    else
        fprintf(stream, "%sstability: this run: h = %g %s the limit %.6g (%s)\n", prefix, h,
                h <= r->h_limit ? "is within" : "EXCEEDS", r->h_limit, r->limit_of);
}

int stability_verdict(const apf_params *p, const stability_report *r, char *message, size_t size)
{
    double h = params_step(p);
    if (p->stability == STABILITY_IGNORE || !(h > r->h_limit)) return 0;
    const bool refuse = p->stability == STABILITY_REFUSE;
    if (!(r->h_limit > 0)) {
        snprintf(message, size,
                 "%s: simulation.coupling: no step is stable with %s here (the held spring forces feed the "
                 "fastest mode, |lambda| = %.4g /s, faster than friction removes it): set simulation.coupling = "
                 "\"stage\" (stable up to h = %.3g) or a larger control.damping%s",
                 p->config_path, r->limit_of, r->rho, r->h_rk4,
                 refuse ? " (simulation.stability = \"refuse\")" : "");
        return refuse ? 2 : 1;
    }
    double span = p->t_end - p->t_start;
    long steps = (long)ceil(span / r->h_limit);
    const char *fix;
    char what[512];
    if (p->integrator == INTEGRATOR_RK4 && p->coupling == COUPLING_STEP) {
        /* the held forces: h < ~2c/omega^2, so k_s enters linearly */
        snprintf(what, sizeof what,
                 "set simulation.coupling = \"stage\" (stable up to h = %.3g here), or simulation.steps >= %ld "
                 "(dt <= %.3g), or formation.stiffness <= %.3g",
                 r->h_rk4, steps, r->h_limit, p->stiffness * r->h_limit / h);
        fix = what;
    } else if (p->integrator == INTEGRATOR_ARKODE && p->arkode_imex) {
        snprintf(what, sizeof what,
                 "set simulation.steps >= %ld (dt <= %.3g): the springs are implicit, the explicit part's "
                 "friction -c/m limits the step (a smaller control.damping raises the limit)",
                 steps, r->h_limit);
        fix = what;
    } else {
        /* explicit RK: omega ~ sqrt(k_s), the limit ~ 1/sqrt(k_s) */
        snprintf(what, sizeof what,
                 "set simulation.steps >= %ld (dt <= %.3g), or formation.stiffness <= %.3g, or "
                 "simulation.integrator = \"arkode\" with arkode.imex = true and arkode.method = "
                 "\"ARKODE_ARK436L2SA_ERK_6_3_4\" (springs implicit)",
                 steps, r->h_limit, p->stiffness * (r->h_limit / h) * (r->h_limit / h));
        fix = what;
    }
    snprintf(message, size,
             "%s: simulation.steps: the step h = %g exceeds the largest stable step %.3g of %s estimated at "
             "t_start (fastest mode |lambda| = %.4g /s): %s%s",
             p->config_path, h, r->h_limit, r->limit_of, r->rho, fix,
             refuse ? " (simulation.stability = \"refuse\")"
                    : " (simulation.stability = \"refuse\" stops such runs, \"ignore\" silences this)");
    return refuse ? 2 : 1;
}

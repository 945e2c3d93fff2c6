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
 * quadratic potential with the gradient law, central differences of u otherwise).
 *
 * The exact path builds J densely from the whole system in apf_params (N <= 64: replicated,
 * the caller runs it on one rank). The Lanczos path never holds more than the rank's share:
 * a few vectors over its owned robots, one over its local robots (the ghosts' values), the
 * spring blocks recomputed from the local states at every product. */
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

/* du/dq at q, row-major 2 x 2: -k_f I for the quadratic potential with the gradient law,
 * central differences of u otherwise (pot: the analytic gradient). */
static void control_jacobian(const potential *pot, const apf_params *p, const double q[2], double ju[4])
{
    if (p->potential_type == POTENTIAL_QUADRATIC && p->law == LAW_GRADIENT) {
        ju[0] = ju[3] = -p->gain;
        ju[1] = ju[2] = 0;
        return;
    }
    double delta = 1e-6 * (1 + hypot(q[0], q[1]));
    for (int col = 0; col < 2; ++col) {
        double plus[2] = {q[0], q[1]}, minus[2] = {q[0], q[1]}, up[2], um[2];
        plus[col] += delta;
        minus[col] -= delta;
        control_at(pot, p->law, p->gain, plus, up);
        control_at(pot, p->law, p->gain, minus, um);
        ju[0 * 2 + col] = (up[0] - um[0]) / (2 * delta);
        ju[1 * 2 + col] = (up[1] - um[1]) / (2 * delta);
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
        control_jacobian(&pot, p, robot->position, m->ju + 4 * (size_t)i);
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
/* Large N: Lanczos on S = M^-1/2 sym(K - Ju) M^-1/2, matrix-free, on a rank's share      */
/* ------------------------------------------------------------------------------------ */

/* Sums over the ranks that are exact, hence the same bits for any number of ranks and any
 * order of the terms: every term is split into a multiple of a quantum q1 and a remainder
 * rounded to a multiple of q2 = q1 2^-(52-K), both fixed by the largest term over all
 * ranks (one max reduction) and the count of terms (< 2^(K-1)): each part's sum then fits
 * in 53 bits, so every partial sum, on a rank or between ranks, is exact. The terms lose
 * what lies below q2 (2^-(104-2K) of the largest: 2^-60 at 2 10^6 terms). */
typedef struct exact_sum {
    double c1, c2; /* 1.5 2^52 q: (t + c) - c rounds t to a multiple of q */
    double hi, lo;
} exact_sum;

enum { EXACT_SUMS_MAX = 2 };

/* Sets up n sums from each one's largest |term| on this rank (local_max, reduced in
 * place) and the number of terms over all ranks. Collective. */
static void exact_begin(const stability_share *sh, exact_sum *sums, double *local_max, int n, double terms)
{
    if (sh->max) sh->max(sh->context, local_max, n);
    int k = 1;
    while (ldexp(1, k - 1) <= terms)
        ++k;
    for (int s = 0; s < n; ++s) {
        int e = 0;
        frexp(local_max[s], &e); /* largest term < 2^e */
        double q1 = ldexp(1, e + k - 52), q2 = ldexp(1, e + 2 * k - 104);
        sums[s].c1 = local_max[s] > 0 ? 1.5 * ldexp(q1, 52) : 0;
        /* below the normal range the remainder is dropped (c2 = 0: lo stays 0) */
        sums[s].c2 = local_max[s] > 0 && q2 >= ldexp(1, -1000) ? 1.5 * ldexp(q2, 52) : 0;
        sums[s].hi = sums[s].lo = 0;
    }
}

static inline void exact_add(exact_sum *s, double t)
{
    if (s->c1 == 0) return; /* every term is 0 */
    double hi = (t + s->c1) - s->c1;
    s->hi += hi;
    if (s->c2 != 0) s->lo += ((t - hi) + s->c2) - s->c2;
}

/* The n sums over all ranks. Collective. */
static void exact_end(const stability_share *sh, const exact_sum *sums, int n, double *result)
{
    double parts[2 * EXACT_SUMS_MAX];
    for (int s = 0; s < n; ++s) {
        parts[2 * s] = sums[s].hi;
        parts[2 * s + 1] = sums[s].lo;
    }
    if (sh->sum) sh->sum(sh->context, parts, 2 * n);
    for (int s = 0; s < n; ++s)
        result[s] = parts[2 * s] + parts[2 * s + 1];
}

/* The operator S on a rank: its owned rows; the springs from the local states (their
 * blocks recomputed per product: storing them would cost 48 bytes per edge). */
typedef struct lanczos_op {
    const stability_share *sh;
    int n2;                /* 2 n_owned: this rank's share of a vector */
    double ks, kd;
    double *ju;            /* 3 per owned robot: sym(Ju) = (xx, xy, yy); NULL: -gain I */
    double gain;
    double *inv_sqrt_mass; /* n_owned */
    double *u;             /* 2 n_local: M^-1/2 x with the ghosts' values (shared) */
    double terms[2];       /* over all ranks: entries of a vector, counted edges */
} lanczos_op;

/* u = M^-1/2 x over the owned robots, then the ghosts' values from their owners. */
static void op_scale_share(const lanczos_op *op, const double *x)
{
    const stability_share *sh = op->sh;
    double *u = op->u + 2 * (size_t)sh->offset;
    for (int l = 0; l < sh->n_owned; ++l) {
        u[2 * l] = x[2 * l] * op->inv_sqrt_mass[l];
        u[2 * l + 1] = x[2 * l + 1] * op->inv_sqrt_mass[l];
    }
    if (sh->share) sh->share(sh->context, op->u);
}

/* The edge (i, j)'s relative position r and velocity s from the local states. */
static void edge_state(const double *states, const formation_edge *edge, double r[2], double s[2])
{
    const double *a = states + 4 * (size_t)edge->i, *b = states + 4 * (size_t)edge->j;
    r[0] = a[0] - b[0];
    r[1] = a[1] - b[1];
    s[0] = a[2] - b[2];
    s[1] = a[3] - b[3];
}

/* y += the springs' rows of K u (u = op->u, shared) on the owned robots. With k_d = 0
 * (moving false) the velocities drop out and are not read: the same bits, fewer loads. */
static inline void springs_times(const lanczos_op *op, const bool moving, double *y)
{
    const stability_share *sh = op->sh;
    const formation_part *part = sh->part;
    const double *u = op->u;
    const int offset = sh->offset, n_owned = sh->n_owned;
    const double ks = op->ks, kd = op->kd;
    for (int k = 0; k < part->n_edges; ++k) {
        const formation_edge *edge = &part->edge[k];
        const double *a = sh->states + 4 * (size_t)edge->i, *b = sh->states + 4 * (size_t)edge->j;
        double r0 = a[0] - b[0], r1 = a[1] - b[1];
        double dx = u[2 * (size_t)edge->i] - u[2 * (size_t)edge->j];
        double dy = u[2 * (size_t)edge->i + 1] - u[2 * (size_t)edge->j + 1];
        /* f = sym(A) du, A = 2 k_s r r^T + 2 k_d r s^T + g I, g = k_s C + k_d Cd:
         * f = r (2 k_s r.du + k_d s.du) + s (k_d r.du) + g du */
        double rd = r0 * dx + r1 * dy;
        double g = ks * (r0 * r0 + r1 * r1 - edge->rest * edge->rest), fx, fy;
        if (moving) {
            double s0 = a[2] - b[2], s1 = a[3] - b[3], sd = s0 * dx + s1 * dy;
            g += kd * 2 * (r0 * s0 + r1 * s1);
            double along_r = 2 * ks * rd + kd * sd, along_s = kd * rd;
            fx = r0 * along_r + s0 * along_s + g * dx;
            fy = r1 * along_r + s1 * along_s + g * dy;
        } else {
            double along_r = 2 * ks * rd;
            fx = r0 * along_r + g * dx;
            fy = r1 * along_r + g * dy;
        }
        int i = edge->i - offset, j = edge->j - offset;
        if (i >= 0 && i < n_owned) {
            y[2 * i] += fx;
            y[2 * i + 1] += fy;
        }
        if (j >= 0 && j < n_owned) {
            y[2 * j] -= fx;
            y[2 * j + 1] -= fy;
        }
    }
}

/* y = S x on the owned robots (2 n_owned each). Each owned robot's row is its control
 * term, then its edges in global edge order (the part's order), whichever robots are
 * local: the same bits on any partition. Collective (one share). */
static void op_times(const lanczos_op *op, const double *x, double *y)
{
    const stability_share *sh = op->sh;
    op_scale_share(op, x);
    const double *u = op->u;
    const int offset = sh->offset, n_owned = sh->n_owned;
    for (int l = 0; l < n_owned; ++l) {
        double u0 = u[2 * (offset + l)], u1 = u[2 * (offset + l) + 1];
        if (op->ju) {
            const double *ju = op->ju + 3 * (size_t)l;
            y[2 * l] = -(ju[0] * u0 + ju[1] * u1);
            y[2 * l + 1] = -(ju[1] * u0 + ju[2] * u1);
        } else {
            y[2 * l] = -(-op->gain * u0);
            y[2 * l + 1] = -(-op->gain * u1);
        }
    }
    if (op->kd != 0)
        springs_times(op, true, y);
    else
        springs_times(op, false, y);
    for (int l = 0; l < n_owned; ++l) {
        y[2 * l] *= op->inv_sqrt_mass[l];
        y[2 * l + 1] *= op->inv_sqrt_mass[l];
    }
}

/* a . b over all ranks (2 n_owned each), exact. Collective. */
static double op_dot(const lanczos_op *op, const double *a, const double *b)
{
    double largest = 0, result = 0;
    for (int r = 0; r < op->n2; ++r) {
        double term = fabs(a[r] * b[r]);
        if (term > largest) largest = term;
    }
    exact_sum sum;
    exact_begin(op->sh, &sum, &largest, 1, op->terms[0]);
    for (int r = 0; r < op->n2; ++r)
        exact_add(&sum, a[r] * b[r]);
    exact_end(op->sh, &sum, 1, &result);
    return result;
}

/* The start vector: a hash of each entry's global index (splitmix64), whatever the ranks. */
static double start_entry(long index)
{
    unsigned long long z = (unsigned long long)index * 0x9E3779B97F4A7C15ULL + 0x632BE59BD9B4E019ULL;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    z ^= z >> 31;
    return (double)(z >> 11) / 9007199254740992.0 - 0.5;
}

/* One Lanczos run without a stored basis (three vectors: Paige's variant of the three-term
 * recurrence, no reorthogonalization: lost orthogonality only adds copies of converged
 * Ritz values, the largest still converges from below to the top eigenvalue).
 * First pass (ritz NULL): up to max_steps steps into alpha, beta, *steps. Second pass:
 * exactly *steps steps again, the same bits (same start, same arithmetic), accumulating
 * y = sum_k ritz[k] v_k. Collective; every rank stops at the same step. */
static void lanczos_pass(const lanczos_op *op, double **vectors, int max_steps, double *alpha, double *beta,
                         int *steps, const double *ritz, double *y)
{
    const stability_share *sh = op->sh;
    double *v = vectors[0], *v_prev = vectors[1], *w = vectors[2];
    const int n2 = op->n2;
    for (int l = 0; l < sh->n_owned; ++l) {
        long g = sh->global ? sh->global[sh->offset + l] : l;
        v[2 * l] = start_entry(2 * g);
        v[2 * l + 1] = start_entry(2 * g + 1);
    }
    double norm = sqrt(op_dot(op, v, v));
    for (int r = 0; r < n2; ++r) {
        v[r] /= norm;
        v_prev[r] = 0;
        if (y) y[r] = 0;
    }
    double beta_prev = 0;
    const int k_max = ritz ? *steps : max_steps;
    int k = 0;
    while (k < k_max) {
        op_times(op, v, w);
        /* fused sweeps: each update also finds the largest term of the sum that follows */
        double largest = 0, a = 0, b = 0;
        for (int r = 0; r < n2; ++r) {
            w[r] -= beta_prev * v_prev[r];
            double term = fabs(w[r] * v[r]);
            if (term > largest) largest = term;
            if (y) y[r] += ritz[k] * v[r];
        }
        exact_sum sum;
        exact_begin(sh, &sum, &largest, 1, op->terms[0]);
        for (int r = 0; r < n2; ++r)
            exact_add(&sum, w[r] * v[r]);
        exact_end(sh, &sum, 1, &a);
        largest = 0;
        for (int r = 0; r < n2; ++r) {
            w[r] -= a * v[r];
            double term = w[r] * w[r];
            if (term > largest) largest = term;
        }
        exact_begin(sh, &sum, &largest, 1, op->terms[0]);
        for (int r = 0; r < n2; ++r)
            exact_add(&sum, w[r] * w[r]);
        exact_end(sh, &sum, 1, &b);
        b = sqrt(b);
        alpha[k] = a;
        beta[k] = b;
        ++k;
        if (k == k_max || b <= 1e-12 * (fabs(a) + 1e-300)) break;
        for (int r = 0; r < n2; ++r)
            w[r] /= b;
        double *old = v_prev; /* v_prev <- v, v <- w, the old v_prev is the next w */
        v_prev = v;
        v = w;
        w = old;
        beta_prev = b;
    }
    *steps = k;
}

/* The largest eigenvalue theta of S and its unit Ritz vector x (2 n_owned, this rank's
 * share): two passes of lanczos_pass, the k x k tridiagonal's top eigenpair by dstev in
 * between (the same on every rank: its entries are exact sums). Collective. */
static int lanczos_top(const lanczos_op *op, int max_steps, double *theta, double *x, double **vectors, int *steps)
{
    double *alpha = calloc((size_t)max_steps, sizeof *alpha), *beta = calloc((size_t)max_steps, sizeof *beta);
    double *d = calloc((size_t)max_steps, sizeof *d), *e = calloc((size_t)max_steps, sizeof *e);
    double *Z = calloc((size_t)max_steps * (size_t)max_steps, sizeof *Z), *ritz = calloc((size_t)max_steps, sizeof *ritz);
    int status = -1;
    /* a few KB, but every rank must agree before the collectives */
    double failed = !alpha || !beta || !d || !e || !Z || !ritz;
    if (op->sh->max) op->sh->max(op->sh->context, &failed, 1);
    if (failed != 0) goto done;
    int k = 0;
    lanczos_pass(op, vectors, max_steps, alpha, beta, &k, NULL, NULL);
    memcpy(d, alpha, (size_t)k * sizeof *d);
    memcpy(e, beta, (size_t)k * sizeof *e);
    lapack_int info = LAPACKE_dstev(LAPACK_COL_MAJOR, 'V', k, d, e, Z, k);
    if (info != 0) goto done; /* the same on every rank: T is */
    int top = k - 1;          /* dstev sorts ascending */
    *theta = d[top];
    for (int l = 0; l < k; ++l)
        ritz[l] = Z[(size_t)l + (size_t)top * (size_t)k];
    lanczos_pass(op, vectors, max_steps, alpha, beta, &k, ritz, x);
    /* lost orthogonality leaves y = V s off unit length: normalize */
    double norm = sqrt(op_dot(op, x, x));
    for (int r = 0; r < op->n2; ++r)
        x[r] /= norm;
    *steps = k;
    status = 0;
done:
    free(alpha);
    free(beta);
    free(d);
    free(e);
    free(Z);
    free(ritz);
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

/* The stability polynomials of the run's schemes; the report's limits start at none. */
typedef struct scheme_polys {
    double rk4[STABILITY_MAX_DEGREE + 1], method[STABILITY_MAX_DEGREE + 1];
    int rk4_degree, method_degree;
    bool arkode;
} scheme_polys;

static void report_begin(const apf_params *p, stability_report *r, scheme_polys *s)
{
    memset(r, 0, sizeof *r);
    s->rk4_degree = stability_polynomial_of("rk4", s->rk4);
    s->method_degree = -1;
    s->arkode = p->integrator == INTEGRATOR_ARKODE;
    if (s->arkode) s->method_degree = stability_polynomial_of(p->arkode_method, s->method);
    r->has_method = s->arkode && !p->arkode_imex && s->method_degree > 0;
    r->h_rk4 = r->h_method = r->h_step = HUGE_VAL;
    r->h_imex = HUGE_VAL;
}

/* Lowers the explicit schemes' limits to mode lambda = (re, im)'s. */
static void report_mode(stability_report *r, const scheme_polys *s, double re, double im)
{
    r->h_rk4 = fmin(r->h_rk4, stability_ray_limit(s->rk4, s->rk4_degree, re, im));
    if (r->has_method) r->h_method = fmin(r->h_method, stability_ray_limit(s->method, s->method_degree, re, im));
}

/* The common end: the leading-order step limit, IMEX's, and the configured run's. */
static void report_finish(const apf_params *p, stability_report *r, const scheme_polys *s, double gmax)
{
    r->h_step_simple = r->omega_max > 0 ? 2 * p->damping / (r->omega_max * r->omega_max) : HUGE_VAL;
    /* a "limit" below 1e-4 / |lambda| only reflects the bisection's tolerance: the mode grows
     * at every step (no friction against held springs) */
    if (r->h_step * r->rho < 1e-4) r->h_step = 0;
    if (s->arkode && p->arkode_imex && s->method_degree > 0 && gmax > 0)
        r->h_imex = stability_ray_limit(s->method, s->method_degree, -gmax, 0);

    /* which limit the configured run is under */
    r->h_limit = HUGE_VAL;
    if (!s->arkode) {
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
}

/* The exact path: dgeev on the whole 4N x 4N Jacobian (the whole system in params). */
static int analyze_exact(const apf_params *p, stability_report *r)
{
    scheme_polys s;
    report_begin(p, r, &s);
    linear_model m;
    if (model_init(&m, p) != 0) return -1;
    int status = -1;
    const int N = 4 * p->n_robots;
    double gmax = gamma_max(&m);
    r->exact = true;
    double *J = malloc((size_t)N * N * sizeof *J), *work = malloc((size_t)N * N * sizeof *work);
    double *wr = malloc((size_t)N * sizeof *wr), *wi = malloc((size_t)N * sizeof *wi);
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
        report_mode(r, &s, wr[k], wi[k]);
    }
    /* omega_max: the largest |lambda| among the oscillatory modes */
    for (int k = 0; k < N; ++k)
        if (wi[k] > 0) r->omega_max = fmax(r->omega_max, hypot(wr[k], wi[k]));
    double h_simple = r->omega_max > 0 ? 2 * p->damping / (r->omega_max * r->omega_max) : HUGE_VAL;
    if (exact_step_limit(&m, J, r->growth, fmin(h_simple, r->h_rk4), &r->h_step) != 0) goto done;
    report_finish(p, r, &s, gmax);
    status = 0;
done:
    free(J);
    free(work);
    free(wr);
    free(wi);
    model_destroy(&m);
    return status;
}

/* The Lanczos path on one rank from params: every robot owned, no ghosts, every edge
 * counted (the tests' forced path and the sweep's replicated members). */
int stability_analyze_path(const apf_params *p, stability_report *r, int path)
{
    if (path > 0 || (path < 0 && p->n_robots <= STABILITY_EXACT_MAX)) return analyze_exact(p, r);
    const int n = p->n_robots, ne = p->n_edges;
    double *states = calloc(4 * (size_t)n + 1, sizeof *states), *mass = calloc((size_t)n + 1, sizeof *mass);
    formation_part part = {.n_edges = ne, .owned_end = n, .stiffness = p->stiffness, .damping = p->formation_damping};
    part.edge = calloc((size_t)ne + 1, sizeof *part.edge);
    int status = -1;
    if (states && mass && part.edge) {
        for (int i = 0; i < n; ++i) {
            const apf_robot *robot = &p->robots[i];
            memcpy(states + 4 * (size_t)i, robot->position, 2 * sizeof *states);
            memcpy(states + 4 * (size_t)i + 2, robot->velocity, 2 * sizeof *states);
            mass[i] = robot->mass;
        }
        for (int e = 0; e < ne; ++e) {
            int i = p->edges[e][0], j = p->edges[e][1];
            const double *qi = p->robots[i].position, *qj = p->robots[j].position;
            part.edge[e] = (formation_edge){i, j, p->rest_initial ? hypot(qi[0] - qj[0], qi[1] - qj[1]) : p->rest_length};
        }
        stability_share share = {.n_global = n, .n_owned = n, .n_local = n, .states = states, .mass = mass,
                                 .part = &part};
        status = stability_analyze_shared(p, &share, r);
    }
    free(states);
    free(mass);
    free(part.edge);
    return status;
}

/* sym(Ju) of every owned robot (3 each), from the analytic gradient whatever the run's
 * method (see model_init). */
static int owned_control_jacobians(const apf_params *p, const stability_share *sh, double *ju)
{
    apf_params geometry = *p;
    geometry.gradient = GRADIENT_ANALYTIC;
    geometry.probe_directions = 0;
    potential pot;
    if (potential_init(&pot, &geometry) != 0) return -1;
    for (int l = 0; l < sh->n_owned; ++l) {
        double full[4];
        control_jacobian(&pot, p, sh->states + 4 * (size_t)(sh->offset + l), full);
        ju[3 * (size_t)l] = full[0];
        ju[3 * (size_t)l + 1] = 0.5 * (full[1] + full[2]);
        ju[3 * (size_t)l + 2] = full[3];
    }
    potential_destroy(&pot);
    return 0;
}

int stability_analyze_shared(const apf_params *p, const stability_share *sh, stability_report *r)
{
    scheme_polys s;
    report_begin(p, r, &s);
    const int n_owned = sh->n_owned;
    const size_t n2 = 2 * (size_t)n_owned;
    lanczos_op op = {.sh = sh, .n2 = (int)n2, .ks = p->stiffness, .kd = p->formation_damping, .gain = p->gain};
    const bool constant_ju = p->potential_type == POTENTIAL_QUADRATIC && p->law == LAW_GRADIENT;
    double *vectors[3], *x = calloc(n2 + 1, sizeof *x);
    for (int k = 0; k < 3; ++k)
        vectors[k] = calloc(n2 + 1, sizeof *vectors[k]);
    op.inv_sqrt_mass = calloc((size_t)n_owned + 1, sizeof *op.inv_sqrt_mass);
    op.u = calloc(2 * (size_t)sh->n_local + 1, sizeof *op.u);
    if (!constant_ju) op.ju = calloc(3 * (size_t)n_owned + 1, sizeof *op.ju);
    double failed = !x || !vectors[0] || !vectors[1] || !vectors[2] || !op.inv_sqrt_mass || !op.u ||
                    (!constant_ju && (!op.ju || owned_control_jacobians(p, sh, op.ju) != 0));
    if (sh->max) sh->max(sh->context, &failed, 1);
    int status = -1;
    if (failed != 0) goto done;

    /* the terms of the sums over all ranks: vector entries, counted edges (exact counts) */
    long counted = 0;
    for (int k = 0; k < sh->part->n_edges; ++k)
        counted += formation_part_counts(sh->part, k);
    double counts[2] = {0, (double)counted};
    if (sh->sum) sh->sum(sh->context, counts, 2);
    op.terms[0] = 2.0 * sh->n_global;
    op.terms[1] = counts[1];
    double gmax = 0;
    for (int l = 0; l < n_owned; ++l) {
        op.inv_sqrt_mass[l] = 1 / sqrt(sh->mass[l]);
        gmax = fmax(gmax, p->damping / sh->mass[l]);
    }
    if (sh->max) sh->max(sh->context, &gmax, 1);

    /* 120 steps, fewer for huge N (two products per step, one per pass): 30 at least */
    double budget_steps = 8e6 / (2.0 * sh->n_global);
    int steps = budget_steps >= 120 ? 120 : budget_steps <= 30 ? 30 : (int)budget_steps;
    if (steps > 2 * sh->n_global) steps = 2 * sh->n_global;
    double theta = 0;
    if (lanczos_top(&op, steps, &theta, x, vectors, &r->lanczos_steps) != 0) goto done;

    /* the mode's damping, Rayleigh quotients: d_stage = x^T M^-1/2 c M^-1/2 x over the
     * owned robots, d_held = x^T M^-1/2 D M^-1/2 x over the counted edges (each once) */
    op_scale_share(&op, x);
    const double *u = op.u;
    double largest[2] = {0, 0}, damping[2];
    for (int pass = 0; pass < 2; ++pass) {
        exact_sum sums[2];
        if (pass == 1) exact_begin(sh, sums, largest, 2, fmax(op.terms[0], op.terms[1]));
        for (int l = 0; l < n_owned; ++l) {
            double term = p->damping / sh->mass[l] * (x[2 * l] * x[2 * l] + x[2 * l + 1] * x[2 * l + 1]);
            if (pass == 0) largest[0] = fmax(largest[0], fabs(term));
            else exact_add(&sums[0], term);
        }
        for (int k = 0; k < sh->part->n_edges; ++k) {
            if (!formation_part_counts(sh->part, k)) continue;
            const formation_edge *edge = &sh->part->edge[k];
            double rr[2], ss[2];
            edge_state(sh->states, edge, rr, ss);
            double dx = u[2 * (size_t)edge->i] - u[2 * (size_t)edge->j];
            double dy = u[2 * (size_t)edge->i + 1] - u[2 * (size_t)edge->j + 1];
            double along = rr[0] * dx + rr[1] * dy; /* D = 2 k_d r r^T */
            double term = 2 * op.kd * along * along;
            if (pass == 0) largest[1] = fmax(largest[1], fabs(term));
            else exact_add(&sums[1], term);
        }
        if (pass == 1) exact_end(sh, sums, 2, damping);
    }
    double d_stage = damping[0], d_held = damping[1], d = d_stage + d_held;
    double complex lambda = theta > d * d / 4 ? -d / 2 + I * sqrt(theta - d * d / 4)
                                              : -d / 2 + sqrt(fmax(0, d * d / 4 - theta));
    if (theta <= 0) lambda = 0;
    r->lambda[0] = creal(lambda);
    r->lambda[1] = cimag(lambda);
    r->rho = fmax(cabs(lambda), gmax);
    r->growth = 0; /* not estimated on this path */
    r->omega_max = theta > 0 ? sqrt(theta) : 0;
    report_mode(r, &s, creal(lambda), cimag(lambda));
    report_mode(r, &s, -gmax, 0);
    if (theta > 0) r->h_step = stability_step_mode_limit(theta, d_held, d_stage);
    report_finish(p, r, &s, gmax);
    status = 0;
done:
    free(x);
    for (int k = 0; k < 3; ++k)
        free(vectors[k]);
    free(op.inv_sqrt_mass);
    free(op.u);
    free(op.ju);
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
        fprintf(stream, "%sstability: linearization at t_start, exact spectrum (LAPACK dgeev, %" PRId64 " x %" PRId64 ")\n", prefix,
                4 * p->n_robots, 4 * p->n_robots);
    else
        fprintf(stream,
                "%sstability: linearization at t_start, fastest mode by Lanczos (%d iterations on the %" PRId64 " x %" PRId64 " "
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

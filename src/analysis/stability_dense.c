/* The dense linearization (see stability_dense.h).
 *
 * The first-order system y = (x, y, vx, vy per robot) linearized at t_start:
 *     J = [ 0                 I               ]
 *         [ M^-1 (Ju - K)     -M^-1 (c I + D)  ]
 * with, per edge (i, j), r = q_i - q_j, s = v_i - v_j, g = k_s C + k_d Cd:
 *     K block  A = 2 k_s r r^T + 2 k_d r s^T + g I   (+A on ii, jj; -A on ij, ji)
 *     D block  2 k_d r r^T                           (same pattern)
 * and Ju the 2 x 2 derivative of each robot's control input u(q) (stability_linear.h). */
#include "analysis/stability_dense.h"

#include "analysis/stability_linear.h"

#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* The linearization's pieces: the states, masses, control Jacobians and edge blocks. */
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
    int n = (int)p->n_robots, ne = (int)p->n_edges; /* a whole system (N <= STABILITY_EXACT_MAX) */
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
    potential pot;
    if (stability_potential_init(&pot, p) != 0) {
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
        double goal[2];
        params_robot_goal(p, i, robot->position, goal);
        stability_control_jacobian(&pot, p, robot->position, goal, m->ju + 4 * (size_t)i);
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
        for (size_t a = 0; a < 2; ++a) {
            for (size_t b = 0; b < 2; ++b)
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
                for (size_t a = 0; a < 2; ++a)
                    for (size_t b = 0; b < 2; ++b) {
                        AT(4 * (size_t)i + 2 + a, 4 * (size_t)j + b) += sign * A[2 * a + b] / m->mass[i];
                        AT(4 * (size_t)i + 2 + a, 4 * (size_t)j + 2 + b) += sign * D[2 * a + b] / m->mass[i];
                    }
            }
    }
#undef AT
}

int stability_spectral_radius(int n, double *matrix, double *wr, double *wi, double *radius)
{
    lapack_int info = LAPACKE_dgeev(LAPACK_COL_MAJOR, 'N', 'N', n, matrix, n, wr, wi, NULL, 1, NULL, 1);
    if (info != 0) return -1;
    *radius = 0;
    for (int k = 0; k < n; ++k)
        *radius = fmax(*radius, hypot(wr[k], wi[k]));
    return 0;
}

int stability_spectrum_init(stability_spectrum *sp, const apf_params *p)
{
    memset(sp, 0, sizeof *sp);
    linear_model m;
    if (model_init(&m, p) != 0) return -1;
    const int N = 4 * m.n;
    const size_t size = (size_t)N * (size_t)N;
    sp->n_robots = m.n;
    sp->n = N;
    sp->J = malloc(size * sizeof *sp->J);
    sp->wr = malloc((size_t)N * sizeof *sp->wr);
    sp->wi = malloc((size_t)N * sizeof *sp->wi);
    double *work = malloc(size * sizeof *work);
    int status = -1;
    if (sp->J && sp->wr && sp->wi && work) {
        model_jacobian(&m, sp->J);
        memcpy(work, sp->J, size * sizeof *work);
        status = stability_spectral_radius(N, work, sp->wr, sp->wi, &sp->rho);
    }
    free(work);
    sp->gamma = m.gamma; /* kept: the step coupling's stage-evaluated friction */
    m.gamma = NULL;
    model_destroy(&m);
    if (status != 0) stability_spectrum_destroy(sp);
    return status;
}

void stability_spectrum_destroy(stability_spectrum *sp)
{
    free(sp->J);
    free(sp->gamma);
    free(sp->wr);
    free(sp->wi);
    memset(sp, 0, sizeof *sp);
}

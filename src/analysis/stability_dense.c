/* The dense linearization (see stability_dense.h).
 *
 * The first-order system y = (x, y, vx, vy per robot; 3-D: x, y, z, vx, vy, vz) linearized
 * at t_start (D = simulation.dimension, D x D blocks):
 *     J = [ 0                 I               ]
 *         [ M^-1 (Ju - K)     -M^-1 (c I + D)  ]
 * with, per edge (i, j), r = q_i - q_j, s = v_i - v_j, g = k_s C + k_d Cd:
 *     K block  A = 2 k_s r r^T + 2 k_d r s^T + g I   (+A on ii, jj; -A on ij, ji)
 *     D block  2 k_d r r^T                           (same pattern)
 * and Ju the D x D derivative of each robot's control input u(q) (stability_linear.h). */
#include "analysis/stability_dense.h"

#include "analysis/stability_linear.h"

#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* The linearization's pieces: the states, masses, control Jacobians and edge blocks. */
typedef struct linear_model {
    int D;          /* the dimension: 2 or 3 */
    int n;          /* robots */
    int n_edges;
    const int (*edges)[2];
    double *q, *v;  /* D n each */
    double *mass;   /* n */
    double *gamma;  /* c / m_i, n */
    double *ju;     /* D^2 n: du_i/dq_i row-major */
    double *A, *Dk; /* D^2 per edge: the K and D blocks */
} linear_model;


static void model_destroy(linear_model *m)
{
    free(m->q);
    free(m->v);
    free(m->mass);
    free(m->gamma);
    free(m->ju);
    free(m->A);
    free(m->Dk);
    memset(m, 0, sizeof *m);
}

static int model_init(linear_model *m, const apf_params *p)
{
    memset(m, 0, sizeof *m);
    int n = (int)p->n_robots, ne = (int)p->n_edges; /* a whole system (N <= STABILITY_EXACT_MAX) */
    const int D = stability_dimension(p);
    const size_t DD = (size_t)D * (size_t)D;
    m->D = D;
    m->n = n;
    m->n_edges = ne;
    m->edges = (const int(*)[2])p->edges;
    m->q = calloc((size_t)D * (size_t)n, sizeof *m->q);
    m->v = calloc((size_t)D * (size_t)n, sizeof *m->v);
    m->mass = calloc((size_t)n, sizeof *m->mass);
    m->gamma = calloc((size_t)n, sizeof *m->gamma);
    m->ju = calloc(DD * (size_t)n, sizeof *m->ju);
    m->A = calloc(DD * (size_t)ne + 1, sizeof *m->A);
    m->Dk = calloc(DD * (size_t)ne + 1, sizeof *m->Dk);
    if (!m->q || !m->v || !m->mass || !m->gamma || !m->ju || !m->A || !m->Dk) {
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
        double *q = m->q + (size_t)D * (size_t)i;
        stability_robot_state(p, i, q, m->v + (size_t)D * (size_t)i);
        m->mass[i] = robot->mass;
        m->gamma[i] = p->damping / robot->mass;
        double goal[3];
        stability_robot_goal(p, i, q, goal);
        stability_control_jacobian_in(D, &pot, p, q, goal, m->ju + DD * (size_t)i);
    }
    potential_destroy(&pot);
    const double ks = p->stiffness, kd = p->formation_damping;
    for (int e = 0; e < ne; ++e) {
        int i = p->edges[e][0], j = p->edges[e][1];
        double r[3], s[3];
        for (int c = 0; c < D; ++c) {
            r[c] = m->q[D * i + c] - m->q[D * j + c];
            s[c] = m->v[D * i + c] - m->v[D * j + c];
        }
        double rr = r[0] * r[0], rs = r[0] * s[0];
        for (int c = 1; c < D; ++c) {
            rr += r[c] * r[c];
            rs += r[c] * s[c];
        }
        double d = stability_rest_length(p, i, j);
        double g = ks * (rr - d * d) + kd * 2 * rs;
        double *A = m->A + DD * (size_t)e, *Dk = m->Dk + DD * (size_t)e;
        for (int a = 0; a < D; ++a)
            for (int b = 0; b < D; ++b) {
                A[D * a + b] = 2 * ks * r[a] * r[b] + 2 * kd * r[a] * s[b] + (a == b ? g : 0);
                Dk[D * a + b] = 2 * kd * r[a] * r[b];
            }
    }
    return 0;
}

/* The dense 2Dn x 2Dn Jacobian, column-major. */
static void model_jacobian(const linear_model *m, double *J)
{
    const size_t D = (size_t)m->D, S = 2 * D, N = S * (size_t)m->n;
#define AT(row, col) J[(size_t)(row) + (size_t)(col)*N]
    memset(J, 0, N * N * sizeof *J);
    for (int i = 0; i < m->n; ++i) {
        size_t base = S * (size_t)i;
        for (size_t a = 0; a < D; ++a)
            AT(base + a, base + D + a) = 1;
        for (size_t a = 0; a < D; ++a) {
            for (size_t b = 0; b < D; ++b)
                AT(base + D + a, base + b) += m->ju[D * D * (size_t)i + D * a + b] / m->mass[i];
            AT(base + D + a, base + D + a) -= m->gamma[i];
        }
    }
    for (int e = 0; e < m->n_edges; ++e) {
        int ends[2] = {m->edges[e][0], m->edges[e][1]};
        const double *A = m->A + D * D * (size_t)e, *Dk = m->Dk + D * D * (size_t)e;
        for (int x = 0; x < 2; ++x)
            for (int y = 0; y < 2; ++y) {
                int i = ends[x], j = ends[y];
                double sign = x == y ? -1.0 : 1.0; /* dv_i/dq_i = -A/m_i, dv_i/dq_j = +A/m_i */
                for (size_t a = 0; a < D; ++a)
                    for (size_t b = 0; b < D; ++b) {
                        AT(S * (size_t)i + D + a, S * (size_t)j + b) += sign * A[D * a + b] / m->mass[i];
                        AT(S * (size_t)i + D + a, S * (size_t)j + D + b) += sign * Dk[D * a + b] / m->mass[i];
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
    const int N = 2 * m.D * m.n;
    const size_t size = (size_t)N * (size_t)N;
    sp->dimension = m.D;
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

/* The distributed Lanczos path (see stability_lanczos.h): S = M^-1/2 sym(K - Ju) M^-1/2,
 * matrix-free, on a rank's share. It never holds more than the share: four vectors over its
 * owned robots, one over its local robots (the ghosts' values), as much of them as it can
 * in memory the caller lends; the spring blocks, the control Jacobians and M^-1/2
 * recomputed from the local states and the masses at every product (the same bits as
 * stored ones: the same expressions). */
#include "analysis/stability_lanczos.h"

#include "analysis/stability_linear.h"
#include "base/util.h"

#include <lapacke.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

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
    int D;                 /* the dimension (2 or 3): D values a robot in a vector, 2 D in a state */
    int n2;                /* D n_owned: this rank's share of a vector */
    double ks, kd;
    const apf_params *p;
    const potential *pot;  /* sym(Ju) from it, per owned robot at every product; NULL: -gain I */
    double gain;
    double *u;             /* D n_local: M^-1/2 x with the ghosts' values (shared) */
    double terms[2];       /* over all ranks: entries of a vector, counted edges */
} lanczos_op;

/* u = M^-1/2 x over the owned robots, then the ghosts' values from their owners. */
static void op_scale_share(const lanczos_op *op, const double *x)
{
    const stability_share *sh = op->sh;
    const size_t D = (size_t)op->D;
    double *u = op->u + D * (size_t)sh->offset;
    for (int l = 0; l < sh->n_owned; ++l) {
        double inv_sqrt_mass = 1 / sqrt(sh->mass[l]);
        for (size_t c = 0; c < D; ++c)
            u[D * (size_t)l + c] = x[D * (size_t)l + c] * inv_sqrt_mass;
    }
    if (sh->share) sh->share(sh->context, op->u);
}

/* The edge (i, j)'s relative position r and velocity s from the local states. */
static void edge_state(const double *states, const formation_edge *edge, int D, double r[3], double s[3])
{
    const double *a = states + 2 * (size_t)D * (size_t)edge->i, *b = states + 2 * (size_t)D * (size_t)edge->j;
    for (int c = 0; c < D; ++c) {
        r[c] = a[c] - b[c];
        s[c] = a[D + c] - b[D + c];
    }
}

/* a . b over D components, summed from the first (the plane's x then y) */
static inline double dot_in(const double *a, const double *b, int D)
{
    double sum = a[0] * b[0];
    for (int c = 1; c < D; ++c)
        sum += a[c] * b[c];
    return sum;
}

/* y += the springs' rows of K u (u = op->u, shared) on the owned robots, in dimension D (a
 * constant where it is inlined). With k_d = 0 (moving false) the velocities drop out and
 * are not read: the same bits, fewer loads. */
static inline __attribute__((always_inline)) void springs_times(const lanczos_op *op, const bool moving,
                                                                const int D, double *y)
{
    const stability_share *sh = op->sh;
    const formation_part *part = sh->part;
    const double *u = op->u;
    const int offset = sh->offset, n_owned = sh->n_owned;
    const double ks = op->ks, kd = op->kd;
    for (int k = 0; k < part->n_edges; ++k) {
        const formation_edge *edge = &part->edge[k];
        const double *a = sh->states + 2 * (size_t)D * (size_t)edge->i, *b = sh->states + 2 * (size_t)D * (size_t)edge->j;
        double r[3], du[3], f[3];
        for (int c = 0; c < D; ++c) {
            r[c] = a[c] - b[c];
            du[c] = u[(size_t)D * (size_t)edge->i + (size_t)c] - u[(size_t)D * (size_t)edge->j + (size_t)c];
        }
        /* f = sym(A) du, A = 2 k_s r r^T + 2 k_d r s^T + g I, g = k_s C + k_d Cd:
         * f = r (2 k_s r.du + k_d s.du) + s (k_d r.du) + g du */
        double rd = dot_in(r, du, D);
        double g = ks * (dot_in(r, r, D) - edge->rest * edge->rest);
        if (moving) {
            double sv[3];
            for (int c = 0; c < D; ++c)
                sv[c] = a[D + c] - b[D + c];
            double sd = dot_in(sv, du, D);
            g += kd * 2 * dot_in(r, sv, D);
            double along_r = 2 * ks * rd + kd * sd, along_s = kd * rd;
            for (int c = 0; c < D; ++c)
                f[c] = r[c] * along_r + sv[c] * along_s + g * du[c];
        } else {
            double along_r = 2 * ks * rd;
            for (int c = 0; c < D; ++c)
                f[c] = r[c] * along_r + g * du[c];
        }
        int i = edge->i - offset, j = edge->j - offset;
        if (i >= 0 && i < n_owned)
            for (int c = 0; c < D; ++c)
                y[D * i + c] += f[c];
        if (j >= 0 && j < n_owned)
            for (int c = 0; c < D; ++c)
                y[D * j + c] -= f[c];
    }
}

/* sym(Ju) of owned robot l, row-major D x D, from the analytic gradient whatever the run's
 * method (stability_potential_init). */
static void owned_control_jacobian(const lanczos_op *op, int l, double sym[9])
{
    const stability_share *sh = op->sh;
    const int D = op->D;
    double full[9];
    stability_control_jacobian_in(D, op->pot, op->p, sh->states + 2 * (size_t)D * (size_t)(sh->offset + l),
                                  sh->goal ? sh->goal + (size_t)D * (size_t)l : op->p->target, full);
    for (int a = 0; a < D; ++a)
        for (int b = 0; b < D; ++b)
            sym[D * a + b] = a == b ? full[D * a + a] : 0.5 * (full[D * a + b] + full[D * b + a]);
}

/* y = S x on the owned robots (D n_owned each). Each owned robot's row is its control
 * term, then its edges in global edge order (the part's order), whichever robots are
 * local: the same bits on any partition. Collective (one share). */
static void op_times(const lanczos_op *op, const double *x, double *y)
{
    const stability_share *sh = op->sh;
    op_scale_share(op, x);
    const double *u = op->u;
    const int offset = sh->offset, n_owned = sh->n_owned, D = op->D;
    for (int l = 0; l < n_owned; ++l) {
        const double *ul = u + (size_t)D * (size_t)(offset + l);
        double *yl = y + (size_t)D * (size_t)l;
        if (op->pot) {
            double sym[9];
            owned_control_jacobian(op, l, sym);
            for (int a = 0; a < D; ++a)
                yl[a] = -dot_in(sym + D * a, ul, D);
        } else {
            for (int a = 0; a < D; ++a)
                yl[a] = -(-op->gain * ul[a]);
        }
    }
    /* the plane's and 3-D's loops, each with its dimension a constant */
    if (D == 2) {
        if (op->kd != 0)
            springs_times(op, true, 2, y);
        else
            springs_times(op, false, 2, y);
    } else {
        if (op->kd != 0)
            springs_times(op, true, 3, y);
        else
            springs_times(op, false, 3, y);
    }
    for (int l = 0; l < n_owned; ++l) {
        double inv_sqrt_mass = 1 / sqrt(sh->mass[l]);
        for (int a = 0; a < D; ++a)
            y[D * l + a] *= inv_sqrt_mass;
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

/* The start vector: a hash of each entry's global index (SplitMix64's mix), whatever the
 * ranks. */
static double start_entry(long index)
{
    uint64_t z = apf_mix64((uint64_t)index * APF_SPLITMIX_GAMMA + 0x632BE59BD9B4E019ULL);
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
        for (int c = 0; c < op->D; ++c)
            v[op->D * l + c] = start_entry(op->D * g + c);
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

int stability_lanczos_mode(const apf_params *p, const stability_share *sh, stability_mode *mode)
{
    memset(mode, 0, sizeof *mode);
    const int n_owned = sh->n_owned, D = stability_dimension(p);
    const size_t n2 = (size_t)D * (size_t)n_owned;
    lanczos_op op = {.sh = sh, .D = D, .n2 = (int)n2, .ks = p->stiffness, .kd = p->formation_damping, .p = p,
                     .gain = p->gain};
    const bool constant_ju = p->potential_type == POTENTIAL_QUADRATIC && p->law == LAW_GRADIENT;
    /* x, then the three Lanczos vectors: the lent ones first, the rest allocated */
    double *owned_vectors[4] = {NULL, NULL, NULL, NULL}, *allocated[4] = {NULL, NULL, NULL, NULL};
    bool ok = true;
    for (int k = 0; k < 4; ++k) {
        if (sh->lent_owned && k < sh->lent_owned_vectors) {
            owned_vectors[k] = sh->lent_owned + (size_t)k * n2;
            continue;
        }
        owned_vectors[k] = allocated[k] = calloc(n2 + 1, sizeof *allocated[k]);
        ok = ok && allocated[k];
    }
    double *x = owned_vectors[0], *vectors[3] = {owned_vectors[1], owned_vectors[2], owned_vectors[3]};
    double *u_allocated = sh->lent_local ? NULL : calloc((size_t)D * (size_t)sh->n_local + 1, sizeof *u_allocated);
    op.u = sh->lent_local ? sh->lent_local : u_allocated;
    potential pot;
    bool pot_made = !constant_ju && stability_potential_init(&pot, p) == 0;
    if (pot_made) op.pot = &pot;
    double failed = !ok || !op.u || (!constant_ju && !pot_made);
    if (sh->max) sh->max(sh->context, &failed, 1);
    int status = -1;
    if (failed != 0) goto done;

    /* the terms of the sums over all ranks: vector entries, counted edges (exact counts) */
    long counted = 0;
    for (int k = 0; k < sh->part->n_edges; ++k)
        counted += formation_part_counts(sh->part, k);
    double counts[2] = {0, (double)counted};
    if (sh->sum) sh->sum(sh->context, counts, 2);
    op.terms[0] = (double)D * (double)sh->n_global;
    op.terms[1] = counts[1];
    double gmax = 0;
    for (int l = 0; l < n_owned; ++l)
        gmax = fmax(gmax, p->damping / sh->mass[l]);
    if (sh->max) sh->max(sh->context, &gmax, 1);

    /* 120 steps, fewer for huge N (two products per step, one per pass): 30 at least */
    double budget_steps = 8e6 / ((double)D * (double)sh->n_global);
    int steps = budget_steps >= 120 ? 120 : budget_steps <= 30 ? 30 : (int)budget_steps;
    if (steps > D * sh->n_global) steps = (int)(D * sh->n_global);
    double theta = 0;
    if (lanczos_top(&op, steps, &theta, x, vectors, &mode->steps) != 0) goto done;

    /* the mode's damping, Rayleigh quotients: d_stage = x^T M^-1/2 c M^-1/2 x over the
     * owned robots, d_held = x^T M^-1/2 D M^-1/2 x over the counted edges (each once) */
    op_scale_share(&op, x);
    const double *u = op.u;
    double largest[2] = {0, 0}, damping[2];
    for (int pass = 0; pass < 2; ++pass) {
        exact_sum sums[2];
        if (pass == 1) exact_begin(sh, sums, largest, 2, fmax(op.terms[0], op.terms[1]));
        for (int l = 0; l < n_owned; ++l) {
            double term = p->damping / sh->mass[l] * dot_in(x + (size_t)D * (size_t)l, x + (size_t)D * (size_t)l, D);
            if (pass == 0) largest[0] = fmax(largest[0], fabs(term));
            else exact_add(&sums[0], term);
        }
        for (int k = 0; k < sh->part->n_edges; ++k) {
            if (!formation_part_counts(sh->part, k)) continue;
            const formation_edge *edge = &sh->part->edge[k];
            double rr[3] = {0}, ss[3] = {0}, du[3] = {0};
            edge_state(sh->states, edge, D, rr, ss);
            for (int c = 0; c < D; ++c)
                du[c] = u[(size_t)D * (size_t)edge->i + (size_t)c] - u[(size_t)D * (size_t)edge->j + (size_t)c];
            double along = dot_in(rr, du, D); /* D = 2 k_d r r^T */
            double term = 2 * op.kd * along * along;
            if (pass == 0) largest[1] = fmax(largest[1], fabs(term));
            else exact_add(&sums[1], term);
        }
        if (pass == 1) exact_end(sh, sums, 2, damping);
    }
    mode->theta = theta;
    mode->d_stage = damping[0];
    mode->d_held = damping[1];
    mode->gamma_max = gmax;
    status = 0;
done:
    for (int k = 0; k < 4; ++k)
        free(allocated[k]);
    free(u_allocated);
    if (pot_made) potential_destroy(&pot);
    return status;
}

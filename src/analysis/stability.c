/* The stability advisor (see stability.h and docs/model.md, "Stability of the time
 * steppers"): the spectrum or the fastest mode of the linearization at t_start
 * (stability_dense.h, stability_lanczos.h), each scheme's limit from it (the stability
 * polynomials of stability_polynomial.h, the step coupling's amplification of
 * stability_step.h), which limit the configured run is under, and what to tell the user. */
#include "analysis/stability.h"

#include "analysis/stability_dense.h"
#include "analysis/stability_linear.h"

#include <complex.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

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

/* The exact path: the whole 2DN x 2DN Jacobian's spectrum (the whole system in params). */
static int analyze_exact(const apf_params *p, stability_report *r)
{
    scheme_polys s;
    report_begin(p, r, &s);
    stability_spectrum sp;
    if (stability_spectrum_init(&sp, p) != 0) return -1;
    const int N = sp.n;
    double gmax = 0;
    for (int i = 0; i < sp.n_robots; ++i)
        gmax = fmax(gmax, sp.gamma[i]);
    r->exact = true;
    r->rho = sp.rho;
    r->growth = -HUGE_VAL;
    for (int k = 0; k < N; ++k) {
        double mag = hypot(sp.wr[k], sp.wi[k]);
        if (mag >= r->rho && sp.wi[k] >= 0) {
            r->lambda[0] = sp.wr[k];
            r->lambda[1] = sp.wi[k];
        }
        r->growth = fmax(r->growth, sp.wr[k]);
        if (sp.wi[k] < 0) continue; /* its conjugate gives the same limit */
        report_mode(r, &s, sp.wr[k], sp.wi[k]);
    }
    /* omega_max: the largest |lambda| among the oscillatory modes */
    for (int k = 0; k < N; ++k)
        if (sp.wi[k] > 0) r->omega_max = fmax(r->omega_max, hypot(sp.wr[k], sp.wi[k]));
    double h_simple = r->omega_max > 0 ? 2 * p->damping / (r->omega_max * r->omega_max) : HUGE_VAL;
    int status = stability_step_limit(sp.dimension, sp.n_robots, sp.gamma, sp.J, r->growth, fmin(h_simple, r->h_rk4), &r->h_step);
    if (status == 0) report_finish(p, r, &s, gmax);
    stability_spectrum_destroy(&sp);
    return status;
}

/* The single integrator dq/dt = (u - f) / c on the exact path: its DN x DN Jacobian
 * (J_u - K) / c is the double integrator's dv/dq block (J_u - K) / m_i (stability_dense.c)
 * times m_i / c. RK4 and an explicit ARKode table from each eigenvalue's ray, as for the
 * double integrator; the step coupling holds u - f over the step: forward Euler, stable
 * while |1 + h lambda| <= 1, h <= -2 Re lambda / |lambda|^2. */
static int analyze_single_integrator(const apf_params *p, stability_report *r)
{
    scheme_polys s;
    report_begin(p, r, &s);
    stability_spectrum sp;
    if (stability_spectrum_init(&sp, p) != 0) return -1;
    const int D = sp.dimension, n = D * sp.n_robots, N = sp.n;
    double *S = malloc((size_t)n * (size_t)n * sizeof *S), *wr = malloc((size_t)n * sizeof *wr),
           *wi = malloc((size_t)n * sizeof *wi);
    int status = -1;
    if (S && wr && wi) {
        for (int i = 0; i < sp.n_robots; ++i)
            for (int a = 0; a < D; ++a)
                for (int col = 0; col < sp.n_robots; ++col)
                    for (int b = 0; b < D; ++b) {
                        size_t row4 = 2 * (size_t)D * (size_t)i + (size_t)D + (size_t)a,
                               col4 = 2 * (size_t)D * (size_t)col + (size_t)b;
                        double mass = params_robot_mass(p, i);
                        S[(size_t)(D * i + a) + (size_t)(D * col + b) * (size_t)n] =
                            sp.J[row4 + col4 * (size_t)N] * mass / p->damping;
                    }
        status = stability_spectral_radius(n, S, wr, wi, &r->rho);
    }
    if (status == 0) {
        r->exact = true;
        r->single_integrator = true;
        r->growth = -HUGE_VAL;
        for (int k = 0; k < n; ++k) {
            double mag2 = wr[k] * wr[k] + wi[k] * wi[k];
            if (hypot(wr[k], wi[k]) >= r->rho && wi[k] >= 0) {
                r->lambda[0] = wr[k];
                r->lambda[1] = wi[k];
            }
            r->growth = fmax(r->growth, wr[k]);
            if (mag2 > 0) r->h_step = fmin(r->h_step, wr[k] < 0 ? -2 * wr[k] / mag2 : 0);
            if (wi[k] < 0) continue; /* its conjugate gives the same limit */
            report_mode(r, &s, wr[k], wi[k]);
        }
        report_finish(p, r, &s, 0);
        r->h_step_simple = HUGE_VAL;
    }
    free(S);
    free(wr);
    free(wi);
    stability_spectrum_destroy(&sp);
    return status;
}

/* The unicycle is not linearized yet: a report with no limit, which the print and the
 * verdict name (simulation.stability = "refuse" is refused with it, config_check.c). */
static bool kinematic_report(const apf_params *p, stability_report *r)
{
    if (params_model(p) != MODEL_UNICYCLE) return false;
    memset(r, 0, sizeof *r);
    r->h_rk4 = r->h_method = r->h_step = r->h_step_simple = r->h_imex = r->h_limit = HUGE_VAL;
    r->limit_of = "not estimated for kinematic robot models";
    r->kinematic = true;
    return true;
}

int stability_analyze(const apf_params *p, stability_report *r) { return stability_analyze_path(p, r, -1); }

/* The Lanczos path on one rank from params: every robot owned, no ghosts, every edge
 * counted (the tests' forced path and the sweep's replicated members). */
int stability_analyze_path(const apf_params *p, stability_report *r, int path)
{
    const bool exact = path > 0 || (path < 0 && p->n_robots <= STABILITY_EXACT_MAX);
    if (exact && params_model(p) == MODEL_SINGLE_INTEGRATOR) return analyze_single_integrator(p, r);
    if (kinematic_report(p, r)) return 0;
    if (exact) return analyze_exact(p, r);
    const int n = (int)p->n_robots, ne = (int)p->n_edges; /* a whole system: its counts fit */
    const size_t D = (size_t)stability_dimension(p);
    double *states = calloc(2 * D * (size_t)n + 1, sizeof *states), *mass = calloc((size_t)n + 1, sizeof *mass);
    double *goal = calloc(D * (size_t)n + 1, sizeof *goal); /* the robots' goals */
    formation_part part = {.n_edges = ne, .owned_end = n, .stiffness = p->stiffness, .damping = p->formation_damping};
    part.edge = calloc((size_t)ne + 1, sizeof *part.edge);
    int status = -1;
    if (states && mass && goal && part.edge) {
        for (int i = 0; i < n; ++i) {
            double *q = states + 2 * D * (size_t)i;
            stability_robot_state(p, i, q, q + D);
            stability_robot_goal(p, i, q, goal + D * (size_t)i);
            mass[i] = p->robots[i].mass;
        }
        for (int e = 0; e < ne; ++e) {
            int i = p->edges[e][0], j = p->edges[e][1];
            part.edge[e] = (formation_edge){i, j, stability_rest_length(p, i, j)};
        }
        stability_share share = {.n_global = n, .n_owned = n, .n_local = n, .states = states, .mass = mass,
                                 .goal = goal, .part = &part};
        status = stability_analyze_shared(p, &share, r);
    }
    free(states);
    free(mass);
    free(goal);
    free(part.edge);
    return status;
}

/* The single integrator above the exact path's size: dq/dt = (u - f) / c has the Jacobian
 * (J_u - K) / c, the double integrator's stiffness block with every mass c: Lanczos on the
 * share with the masses c gives its largest eigenvalue theta of sym(K - J_u) / c, the mode
 * lambda = -theta (real: exact for the gradient law, whose J_u is symmetric; the normalized
 * law's symmetric part otherwise, as on the double integrator's path). RK4 and an explicit
 * table from its ray; the step coupling's forward Euler: h <= 2 / theta. */
static int analyze_single_integrator_shared(const apf_params *p, const stability_share *sh, stability_report *r)
{
    scheme_polys s;
    report_begin(p, r, &s);
    double *c = malloc((size_t)(sh->n_owned > 0 ? sh->n_owned : 1) * sizeof *c);
    if (!c) return -1; /* the share's collectives: every rank has its n_owned doubles or fails alike */
    for (int l = 0; l < sh->n_owned; ++l)
        c[l] = p->damping;
    stability_share with_c = *sh;
    with_c.mass = c;
    stability_mode mode;
    int status = stability_lanczos_mode(p, &with_c, &mode);
    free(c);
    if (status != 0) return -1;
    r->lanczos_steps = mode.steps;
    r->single_integrator = true;
    r->lambda[0] = mode.theta > 0 ? -mode.theta : 0;
    r->lambda[1] = 0;
    r->rho = fabs(r->lambda[0]);
    r->growth = 0; /* not estimated on this path */
    report_mode(r, &s, r->lambda[0], 0);
    if (mode.theta > 0) r->h_step = 2 / mode.theta;
    report_finish(p, r, &s, 0);
    r->h_step_simple = HUGE_VAL;
    return 0;
}

int stability_analyze_shared(const apf_params *p, const stability_share *sh, stability_report *r)
{
    if (kinematic_report(p, r)) return 0;
    if (params_model(p) == MODEL_SINGLE_INTEGRATOR) return analyze_single_integrator_shared(p, sh, r);
    scheme_polys s;
    report_begin(p, r, &s);
    stability_mode mode;
    if (stability_lanczos_mode(p, sh, &mode) != 0) return -1;
    r->lanczos_steps = mode.steps;
    const double theta = mode.theta, gmax = mode.gamma_max;
    double d_stage = mode.d_stage, d_held = mode.d_held, d = d_stage + d_held;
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
    return 0;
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

/* The run's own step against the limit that applies to it. */
static void print_this_run(FILE *stream, const char *prefix, const apf_params *p, const stability_report *r)
{
    double h = params_step(p);
    if (!isfinite(r->h_limit))
        fprintf(stream, "%sstability: this run (h = %g, %s): no step limit applies\n", prefix, h,
                r->limit_of ? r->limit_of : "-");
    else
        fprintf(stream, "%sstability: this run: h = %g %s the limit %.6g (%s)\n", prefix, h,
                h <= r->h_limit ? "is within" : "EXCEEDS", r->h_limit, r->limit_of);
}

void stability_print(FILE *stream, const char *prefix, const apf_params *p, const stability_report *r)
{
    char a[32], b[32], c[32];
    const int64_t D = stability_dimension(p); /* the sizes: D N positions, 2 D N states */
    if (r->kinematic) {
        fprintf(stream, "%sstability: not estimated: the advisor does not linearize unicycles yet (docs/model.md, "
                "\"Robot models\")\n", prefix);
        return;
    }
    if (r->single_integrator) {
        if (r->exact)
            fprintf(stream, "%sstability: single integrators: linearization at t_start, exact spectrum of (J_u - K) / c "
                    "(LAPACK dgeev, %" PRId64 " x %" PRId64 "); largest |lambda| = %.6g /s (lambda = %.6g %+.6gi)\n",
                    prefix, D * p->n_robots, D * p->n_robots, r->rho, r->lambda[0], r->lambda[1]);
        else
            fprintf(stream, "%sstability: single integrators: linearization at t_start, largest eigenvalue of "
                    "sym(K - J_u) / c by Lanczos (%d iterations, %" PRId64 " x %" PRId64 "); lambda = %.6g /s\n",
                    prefix, r->lanczos_steps, D * p->n_robots, D * p->n_robots, r->lambda[0]);
        fprintf(stream, "%slargest stable step: %s (rk4, stage); %s (step coupling: forward Euler)", prefix,
                format_step(r->h_rk4, a, sizeof a), format_step(r->h_step, b, sizeof b));
        if (r->has_method) fprintf(stream, "; %s (%s)", format_step(r->h_method, c, sizeof c), p->arkode_method);
        fputc('\n', stream);
        print_this_run(stream, prefix, p, r);
        return;
    }
    if (r->exact)
        fprintf(stream, "%sstability: linearization at t_start, exact spectrum (LAPACK dgeev, %" PRId64 " x %" PRId64 ")\n", prefix,
                2 * D * p->n_robots, 2 * D * p->n_robots);
    else
        fprintf(stream,
                "%sstability: linearization at t_start, fastest mode by Lanczos (%d iterations on the %" PRId64 " x %" PRId64 " "
                "mass-normalized stiffness) and its modal damping\n",
                prefix, r->lanczos_steps, D * p->n_robots, D * p->n_robots);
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
    print_this_run(stream, prefix, p, r);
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
    } else if (r->single_integrator) {
        /* dq/dt = -(K / c) q: lambda ~ k_s / c, the limit ~ c / k_s */
        snprintf(what, sizeof what,
                 "set simulation.steps >= %ld (dt <= %.3g), or formation.stiffness <= %.3g, or a larger "
                 "control.damping (single integrators: the limit grows with c / k_s)",
                 steps, r->h_limit, p->stiffness * r->h_limit / h);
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

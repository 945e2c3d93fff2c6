/* Tests and measurements of the ARKode adapter (tests/arkode/CMakeLists.txt runs them):
 *
 *   test_arkode unit
 *       (1 rank) method names and checks; the IMEX split (nonstiff + stiff = the right-hand
 *       side) and its exact Jacobian-vector product; for every SUNDIALS ERK table, the
 *       right-hand side evaluations per fixed step (s, or s - 1 when FSAL) and the order
 *       of convergence: SUNDIALS 6.4.1's ERKStep reuses the last stage of tables with
 *       c[s-1] = 1 that are not FSAL, which both checks catch.
 *   test_arkode twin CONFIG [KEY=VALUE ...]
 *       (any ranks) ARKode "rk4" at the fixed step against the hand-written RK4, step by
 *       step: positions agree to 1e-12 at every step (every output time), 4 right-hand
 *       side evaluations per step (the 6.4.1 bug makes 3 and an error ~1e-6), 1 extra.
 *   test_arkode compare CONFIG (--reference DIR | --reference-run KEY=VALUE ...)
 *                       --run LABEL KEY=VALUE ... [--run ...] [--sample DT] [--repeat N]
 *                       [--better LABEL_A LABEL_B] [--max-error LABEL TOL] [--unstable LABEL]
 *       (any ranks) integrates CONFIG with each run's --set overrides, in process and
 *       without output files, samples every robot's position every DT (0.01), and prints
 *       a table: steps, right-hand side evaluations, max position error against the
 *       reference (Robot<name>.dat files of DIR, or a run of its own), wall time (median
 *       of N). --better (repeatable): B has a smaller error than A with no more
 *       evaluations (one more: ARKode's initial one);
 *       --max-error: the error of LABEL is below TOL; --unstable: LABEL goes unstable (a
 *       non-finite state or a robot outside free space, reported as such). The error is
 *       the Euclidean distance |q - q_ref| (tests/compare.py reports max |dx|, |dy|).
 *
 * Exit status 0 when every check passed. */
#define _POSIX_C_SOURCE 200809L
#include "config/config.h"
#include "integrate/dynamics.h"
#include "parallel/exchange.h"
#include "model/formation.h"
#include "integrate/integrator_arkode.h"
#include "integrate/integrator.h"
#include "model/potential.h"

#include "check.h"
#include "test_model.h"
#include "test_util.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------------------------------ */
/* One integration, built like sim.c builds a run (without output)                       */
/* ------------------------------------------------------------------------------------ */

typedef struct run {
    apf_params params;
    test_model m; /* replicated: m.dyn.states holds every robot, in index order */
    long n;       /* step reached */
    bool open;
} run;

static void run_close(run *r)
{
    test_model_close(&r->m);
    params_destroy(&r->params);
    memset(r, 0, sizeof *r);
}

/* Loads config with the overrides and builds the run at t_start. Returns 0, or -1 after
 * printing the problems (rank 0). */
static int run_open(run *r, const char *config, const char *const *overrides, int n_overrides)
{
    memset(r, 0, sizeof *r);
    diagnostics diag;
    diagnostics_init(&diag);
    int status = config_load(config, overrides, n_overrides, &r->params, &diag);
    if (status == 0 && r->params.integrator == INTEGRATOR_ARKODE)
        status = arkode_check_params(&r->params, &diag);
    /* every rank builds (the exchanges are collective) unless the config is refused */
    if (exchange_all_ok(exchange_world(), status == 0)) status = test_model_open(&r->m, &r->params, true, true, &diag);
    if (!exchange_all_ok(exchange_world(), status == 0)) {
        if (exchange_rank(exchange_world()) == 0) diagnostics_print(&diag, stdout);
        diagnostics_destroy(&diag);
        run_close(r);
        return -1;
    }
    diagnostics_destroy(&diag);
    r->open = true;
    return 0;
}

static bool run_adaptive(const run *r)
{
    return r->params.integrator == INTEGRATOR_ARKODE && r->params.arkode_adaptive;
}

/* Advances to step n_to (in the integrator's intervals, as sim.c does; the states are
 * then shared). Returns 0, or -1 (on every rank) if ARKode failed. */
static int run_advance(run *r, long n_to)
{
    bool ok = true;
    while (ok && r->n < n_to) {
        long next = r->n + r->m.integ->interval < n_to ? r->n + r->m.integ->interval : n_to;
        diagnostics diag;
        diagnostics_init(&diag);
        ok = integrator_advance(r->m.integ, next, &diag) == 0;
        if (!ok) diagnostics_print(&diag, stdout);
        diagnostics_destroy(&diag);
        r->n = next;
    }
    return exchange_all_ok(exchange_world(), ok) ? 0 : -1;
}

/* Right-hand side evaluations so far (explicit; implicit in *implicit). */
static long run_evaluations(const run *r, long *implicit)
{
    integrator_stats st;
    integrator_get_stats(r->m.integ, &st);
    *implicit = st.rhs_implicit;
    return st.rhs_explicit;
}

static long run_steps(const run *r)
{
    integrator_stats st;
    integrator_get_stats(r->m.integ, &st);
    return st.steps;
}

/* ------------------------------------------------------------------------------------ */
/* unit                                                                                  */
/* ------------------------------------------------------------------------------------ */

static const char *const smooth_config =
    "simulation: { t_end = 1.0; steps = 10; integrator = \"arkode\"; };\n"
    "potential: { type = \"quadratic\"; target = [0.5, -0.2]; };\n"
    "control: { law = \"gradient\"; gain = 2.0; damping = 0.5; };\n"
    "formation: { stiffness = 2.0; damping = 0.3; rest_length = 1.0; };\n"
    "robots = ( { name = \"A\"; position = [0.0, 0.0]; velocity = [0.3, 0.1]; },\n"
    "           { name = \"B\"; position = [1.2, 0.1]; mass = 2.0; },\n"
    "           { name = \"C\"; position = [0.4, 0.9]; velocity = [-0.2, 0.0]; } );\n";

static bool mentions(const diagnostics *diag, const char *text)
{
    for (int i = 0; i < diag->count; ++i)
        if (strstr(diag->messages[i], text)) return true;
    return false;
}

static void test_names_and_checks(void)
{
    check(arkode_method_count() == 16, "16 methods: rk4 and SUNDIALS 6.4's 15 ERK tables (got %d)",
          arkode_method_count());
    check(strcmp(arkode_method_name(0), "rk4") == 0, "the first method is rk4");
    check(arkode_method_name(arkode_method_count()) == NULL, "no method past the count");
    for (int i = 0; i < arkode_method_count(); ++i) {
        diagnostics diag;
        diagnostics_init(&diag);
        arkode_method info;
        check(arkode_method_info(arkode_method_name(i), false, &info, &diag) == 0 && info.stages > 0,
              "%s is a method", arkode_method_name(i));
        diagnostics_destroy(&diag);
    }

    arkode_method info;
    diagnostics diag;
    diagnostics_init(&diag);
    check(arkode_method_info("DORMAND_PRINCE", false, &info, &diag) == -1, "an unknown method is refused");
    check(mentions(&diag, "unknown method \"DORMAND_PRINCE\"") && mentions(&diag, "\"rk4\"") &&
              mentions(&diag, "\"ARKODE_DORMAND_PRINCE_7_4_5\"") &&
              mentions(&diag, "\"ARKODE_VERNER_8_5_6\""),
          "the message lists the valid names");
    diagnostics_destroy(&diag);

    diagnostics_init(&diag);
    check(arkode_method_info("ARKODE_VERNER_8_5_6", true, &info, &diag) == -1, "imex needs an ARK pair");
    check(mentions(&diag, "\"ARKODE_ARK436L2SA_ERK_6_3_4\"") && !mentions(&diag, "\"rk4\""),
          "the message lists the ARK pairs only");
    diagnostics_destroy(&diag);
    diagnostics_init(&diag);
    check(arkode_method_info("ARKODE_ARK436L2SA_ERK_6_3_4", true, &info, &diag) == 0 && info.imex,
          "ARK436L2SA is an IMEX pair");
    diagnostics_destroy(&diag);

    struct {
        const char *name;
        int stages, order, embedding;
        bool fsal, workaround;
    } expected[] = {
        {"rk4", 4, 4, 0, false, true},
        {"ARKODE_HEUN_EULER_2_1_2", 2, 2, 1, false, true},
        {"ARKODE_BOGACKI_SHAMPINE_4_2_3", 4, 3, 2, true, false},
        {"ARKODE_CASH_KARP_6_4_5", 6, 5, 4, false, false},
        {"ARKODE_DORMAND_PRINCE_7_4_5", 7, 5, 4, true, false},
        {"ARKODE_VERNER_8_5_6", 8, 6, 5, false, true},
        {"ARKODE_KNOTH_WOLKE_3_3", 3, 3, 0, false, false},
    };
    for (size_t i = 0; i < sizeof expected / sizeof expected[0]; ++i) {
        diagnostics_init(&diag);
        arkode_method_info(expected[i].name, false, &info, &diag);
        check(info.stages == expected[i].stages && info.order == expected[i].order &&
                  info.embedding_order == expected[i].embedding && info.fsal == expected[i].fsal &&
                  info.erk_workaround == expected[i].workaround,
              "%s: %d stages, order %d(%d), fsal %d, workaround %d (got %d, %d(%d), %d, %d)",
              expected[i].name, expected[i].stages, expected[i].order, expected[i].embedding,
              expected[i].fsal, expected[i].workaround, info.stages, info.order, info.embedding_order,
              info.fsal, info.erk_workaround);
        diagnostics_destroy(&diag);
    }

    /* arkode_check_params: adaptive needs an embedding */
    apf_params params;
    load_config_text(smooth_config, &params);
    const char *no_embedding[] = {"rk4", "ARKODE_KNOTH_WOLKE_3_3"};
    for (int i = 0; i < 2; ++i) {
        snprintf(params.arkode_method, sizeof params.arkode_method, "%s", no_embedding[i]);
        params.arkode_adaptive = true;
        diagnostics_init(&diag);
        check(arkode_check_params(&params, &diag) == -1 && mentions(&diag, "arkode.adaptive") &&
                  mentions(&diag, "no embedded error estimate"),
              "adaptive with %s (no embedding) is refused", no_embedding[i]);
        diagnostics_destroy(&diag);
    }
    snprintf(params.arkode_method, sizeof params.arkode_method, "ARKODE_DORMAND_PRINCE_7_4_5");
    diagnostics_init(&diag);
    check(arkode_check_params(&params, &diag) == 0, "adaptive Dormand-Prince is accepted");
    diagnostics_destroy(&diag);
    params_destroy(&params);
}

/* A random state of 4 robots for the split and Jacobian tests. */
static void random_states(int n, double *states)
{
    for (int i = 0; i < n; ++i) {
        states[4 * i] = test_uniform(-2, 2);
        states[4 * i + 1] = test_uniform(-2, 2);
        states[4 * i + 2] = test_uniform(-1, 1);
        states[4 * i + 3] = test_uniform(-1, 1);
    }
}

static const char *const four_robots =
    "simulation: { t_end = 1.0; steps = 10; integrator = \"arkode\"; };\n"
    "potential: { type = \"navigation\"; target = [2.5, 2.5]; kappa = 1.6;\n"
    "             workspace = { center = [0.0, 0.0]; radius = 6.0; };\n"
    "             obstacles = ( { center = [0.3, 0.2]; radius = 0.2; } ); };\n"
    "control: { law = \"%s\"; gain = 5.0; damping = 3.0; };\n"
    "formation: { stiffness = 1000.0; damping = 7.0; rest_length = \"initial\"; };\n"
    "robots = ( { name = \"A\"; position = [-2.0, -4.0]; }, { name = \"B\"; position = [-2.0, -3.0]; mass = "
    "2.0; },\n"
    "           { name = \"C\"; position = [-2.9, -3.5]; }, { name = \"D\"; position = [-1.0, -3.5]; } );\n";

static void test_split_and_jacobian(void)
{
    const char *laws[] = {"gradient", "normalized"};
    for (int law = 0; law < 2; ++law) {
        char text[2048];
        snprintf(text, sizeof text, four_robots, laws[law]);
        apf_params params;
        load_config_text(text, &params);
        test_model m;
        diagnostics diag;
        diagnostics_init(&diag);
        test_model_open(&m, &params, true, false, &diag);
        diagnostics_destroy(&diag);
        dynamics *dyn_ = &m.dyn;
        enum { N = 16 };
        double y[N], full[N], nonstiff[N], stiff[N], w[N], jw[N], plus[N], minus[N], yp[N], ym[N];
        double worst_split = 0, worst_jacobian = 0, worst_force = 0;
        for (int trial = 0; trial < 20; ++trial) {
            random_states(4, y);
            random_states(4, w);
            dynamics_rhs(dyn_, y, full);
            dynamics_rhs_nonstiff(dyn_, y, nonstiff);
            dynamics_rhs_stiff(dyn_, y, stiff);
            double scale = 0;
            for (int i = 0; i < N; ++i)
                scale = check_max(scale, fabs(full[i]));
            for (int i = 0; i < N; ++i)
                worst_split = check_max(worst_split, fabs(nonstiff[i] + stiff[i] - full[i]) / scale);

            /* the Jacobian-vector product against central differences of the stiff part */
            dynamics_stiff_jacobian_times(dyn_, y, w, jw);
            const double eps = 1e-6;
            for (int i = 0; i < N; ++i) {
                yp[i] = y[i] + eps * w[i];
                ym[i] = y[i] - eps * w[i];
            }
            dynamics_rhs_stiff(dyn_, yp, plus);
            dynamics_rhs_stiff(dyn_, ym, minus);
            double jscale = 0;
            for (int i = 0; i < N; ++i)
                jscale = check_max(jscale, fabs(jw[i]));
            for (int i = 0; i < N; ++i)
                worst_jacobian =
                    check_max(worst_jacobian, fabs((plus[i] - minus[i]) / (2 * eps) - jw[i]) / jscale);

            /* formation_part_forces_derivative on its own (1 rank: local = global) */
            double f_plus[8], f_minus[8], df[8];
            formation_part_forces_derivative(&m.pt.part, y, w, 4, df);
            formation_part_forces(&m.pt.part, yp, 4, f_plus);
            formation_part_forces(&m.pt.part, ym, 4, f_minus);
            double fscale = 0;
            for (int i = 0; i < 8; ++i)
                fscale = check_max(fscale, fabs(df[i]));
            for (int i = 0; i < 8; ++i)
                worst_force = check_max(worst_force, fabs((f_plus[i] - f_minus[i]) / (2 * eps) - df[i]) / fscale);
        }
        check(worst_split < 1e-13, "%s law: nonstiff + stiff = the right-hand side (relative %.1e)",
              laws[law], worst_split);
        check(worst_jacobian < 1e-7,
              "%s law: the stiff Jacobian-vector product matches central differences "
              "(relative %.1e)",
              laws[law], worst_jacobian);
        check(worst_force < 1e-7, "formation_forces_derivative matches central differences (relative %.1e)",
              worst_force);
        test_model_close(&m);
        params_destroy(&params);
    }
}

/* Final local state of the smooth problem with overrides; evaluations per step after the
 * first in *per_step. Returns -1 if the run failed. */
static int smooth_run(const char *method, long steps, const char *integrator, double *y_end, double *per_step,
                      long *first)
{
    char path[] = "/tmp/apfsim_arkode_XXXXXX";
    int fd = mkstemp(path);
    FILE *file = fd >= 0 ? fdopen(fd, "w") : NULL;
    if (!file) return -1;
    fputs(smooth_config, file);
    fclose(file);
    char m[128], s[64], in[64];
    snprintf(m, sizeof m, "arkode.method=%s", method);
    snprintf(s, sizeof s, "simulation.steps=%ld", steps);
    snprintf(in, sizeof in, "simulation.integrator=%s", integrator);
    const char *overrides[] = {m, s, in};
    run r;
    int status = run_open(&r, path, overrides, 3);
    remove(path);
    if (status != 0) return -1;
    status = run_advance(&r, 1);
    long after_first = r.m.dyn.evaluations;
    if (status == 0) status = run_advance(&r, steps);
    *first = after_first;
    *per_step = steps > 1 ? (double)(r.m.dyn.evaluations - after_first) / (double)(steps - 1) : 0;
    memcpy(y_end, r.m.y, (size_t)r.m.n_values * sizeof *y_end);
    run_close(&r);
    return status;
}

static void test_every_table(void)
{
    double exact[12], y[12], per_step;
    long first;
    smooth_run("rk4", 20000, "rk4", exact, &per_step, &first);
    printf("every ERK table, fixed steps on a smooth 3-robot problem (t = 0..1):\n");
    printf("  %-32s %6s %5s %10s %10s %10s %8s %8s\n", "method", "stages", "order", "h", "error(h)",
           "error(h/2)", "observed", "RHS/step");
    for (int i = 0; i < arkode_method_count(); ++i) {
        const char *name = arkode_method_name(i);
        arkode_method info;
        diagnostics diag;
        diagnostics_init(&diag);
        arkode_method_info(name, false, &info, &diag);
        diagnostics_destroy(&diag);
        /* steps in the asymptotic regime and above rounding */
        long base = info.order <= 5 ? 20 : 10;
        double error[2];
        bool ran = true;
        for (int k = 0; k < 2; ++k) {
            ran = ran && smooth_run(name, base << k, "arkode", y, &per_step, &first) == 0;
            error[k] = 0;
            for (int j = 0; j < 12; ++j)
                error[k] = check_max(error[k], fabs(y[j] - exact[j]));
        }
        double observed = log2(error[0] / error[1]);
        int expected_per_step = info.stages - (info.fsal ? 1 : 0);
        printf("  %-32s %6d %5d %10g %10.3e %10.3e %8.2f %8.2f\n", name, info.stages, info.order,
               1.0 / (double)base, error[0], error[1], observed, per_step);
        check(ran, "%s runs", name);
        check(per_step == expected_per_step, "%s: %d right-hand side evaluations per step (got %.2f)", name,
              expected_per_step, per_step);
        check(first == expected_per_step + 1, "%s: the first step makes one extra evaluation (got %ld)", name,
              first);
        /* a wrongly reused stage gives order 1 or less; orders above 5 are capped by the
         * steps that stay above rounding */
        double wanted = info.order <= 5 ? info.order - 0.5 : 5.5;
        check(observed > wanted, "%s: observed order %.2f > %.1f", name, observed, wanted);
    }
}

static int mode_unit(void)
{
    if (exchange_size(exchange_world()) != 1) {
        printf("test_arkode unit: run on 1 rank\n");
        return 2;
    }
    test_names_and_checks();
    test_split_and_jacobian();
    test_every_table();
    return check_report("test_arkode unit");
}

/* ------------------------------------------------------------------------------------ */
/* twin                                                                                  */
/* ------------------------------------------------------------------------------------ */

static int mode_twin(const char *config, int n_overrides, char **overrides)
{
    const char *extra[64];
    int n = 0;
    extra[n++] = "simulation.integrator=arkode";
    extra[n++] = "arkode.method=rk4";
    extra[n++] = "arkode.adaptive=false";
    extra[n++] = "arkode.imex=false";
    for (int i = 0; i < n_overrides && n < 64; ++i)
        extra[n++] = overrides[i];
    run a, b;
    if (run_open(&a, config, extra, n) != 0) return 2;
    extra[0] = "simulation.integrator=rk4";
    if (run_open(&b, config, extra, n) != 0) return 2;

    const long steps = a.params.steps;
    double worst = 0, worst_t = 0;
    long per_step_min = 1000000, per_step_max = 0, first = 0;
    bool ok = true;
    for (long step = 1; step <= steps && ok; ++step) {
        long before = a.m.dyn.evaluations;
        ok = run_advance(&a, step) == 0 && run_advance(&b, step) == 0;
        long made = a.m.dyn.evaluations - before;
        if (step == 1) {
            first = made;
        } else {
            if (made < per_step_min) per_step_min = made;
            if (made > per_step_max) per_step_max = made;
        }
        for (int l = 0; l < a.m.pt.n_owned; ++l) {
            double d = hypot(a.m.y[4 * l] - b.m.y[4 * l], a.m.y[4 * l + 1] - b.m.y[4 * l + 1]);
            if (!(d <= worst)) {
                worst = d;
                worst_t = params_time(&a.params, step);
            }
        }
    }
    long at[1] = {(long)(worst_t * 1e9)};
    exchange_max_with(exchange_world(), &worst, at, 1);
    integrator_stats st;
    integrator_get_stats(a.m.integ, &st);
    bool speak = exchange_rank(exchange_world()) == 0;
    if (speak) {
        printf("twin %s: %" PRId64 " robots on %d ranks, %ld steps of h = %g\n", config, a.params.n_robots,
               exchange_size(exchange_world()), steps, params_step(&a.params));
        printf("  max |position ARKode rk4 - hand-written RK4| = %.3e (at t = %.6g), limit 1e-12\n", worst,
               (double)at[0] * 1e-9);
        printf("  right-hand side evaluations: first step %ld, then %ld..%ld per step; ARKode counts %ld for "
               "%ld steps (4 x steps + %ld)\n",
               first, per_step_min, per_step_max, st.rhs_explicit, st.steps, st.rhs_explicit - 4 * st.steps);
    }
    check(ok, "both integrations ran");
    check(worst <= 1e-12, "positions agree to 1e-12 at every step (%.3e)", worst);
    check(per_step_min == 4 && per_step_max == 4, "4 right-hand side evaluations per step (%ld..%ld)",
          per_step_min, per_step_max);
    check(first == 5, "the first step makes one extra evaluation (%ld)", first);
    check(st.steps == steps, "ARKode took exactly the %ld fixed steps (%ld)", steps, st.steps);
    check(st.rhs_explicit == a.m.dyn.evaluations && st.rhs_explicit == 4 * steps + 1,
          "ARKode's count %ld = the right-hand side's %ld = 4 steps + 1", st.rhs_explicit,
          a.m.dyn.evaluations);
    run_close(&a);
    run_close(&b);
    return check_report("test_arkode twin");
}

/* ------------------------------------------------------------------------------------ */
/* compare                                                                               */
/* ------------------------------------------------------------------------------------ */

enum { MAX_RUNS = 16, MAX_SETS = 32 };

typedef struct run_spec {
    const char *label;
    const char *sets[MAX_SETS];
    int n_sets;
    /* results */
    bool failed; /* ARKode error, or unstable */
    char failure[256];
    long steps, rhs, rhs_implicit;
    double error;       /* max position error against the reference */
    double seconds;     /* median wall time */
    char step_text[64]; /* "h = 0.01" or "rtol 1e-10" */
    char integrator[96];
    double *samples; /* (K + 1) x n_robots x 2 positions */
} run_spec;

static int compare_doubles(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Runs spec once: samples every stride steps; returns the wall time (max over ranks). */
static double integrate_spec(const char *config, run_spec *spec, double sample_dt, long expected_samples,
                             bool keep)
{
    run r;
    if (run_open(&r, config, spec->sets, spec->n_sets) != 0) {
        spec->failed = true;
        snprintf(spec->failure, sizeof spec->failure, "configuration refused");
        return 0;
    }
    const apf_params *p = &r.params;
    double strided = sample_dt / params_step(p);
    long stride = lround(strided);
    long samples = lround((p->t_end - p->t_start) / sample_dt);
    if (samples != expected_samples) {
        spec->failed = true;
        snprintf(spec->failure, sizeof spec->failure, "%ld samples, the reference has %ld", samples + 1,
                 expected_samples + 1);
        run_close(&r);
        return 0;
    }
    if (stride < 1 || fabs(strided - (double)stride) > 1e-9 || stride * samples != p->steps) {
        spec->failed = true;
        snprintf(spec->failure, sizeof spec->failure, "the sample interval %g is not a multiple of h = %g",
                 sample_dt, params_step(p));
        run_close(&r);
        return 0;
    }
    int n = p->n_robots;
    if (keep) {
        free(spec->samples);
        spec->samples = calloc((size_t)(samples + 1) * (size_t)n * 2, sizeof *spec->samples);
    }
    double started = exchange_wtime();
    for (long k = 0; k <= samples && !spec->failed; ++k) {
        if (k > 0 && run_advance(&r, k * stride) != 0) {
            spec->failed = true;
            snprintf(spec->failure, sizeof spec->failure, "ARKode failed before t = %g",
                     params_time(p, k * stride));
            break;
        }
        for (int i = 0; i < n; ++i) {
            const double *s = r.m.dyn.states + 4 * (size_t)i;
            int region = potential_locate(&r.m.pot, s);
            if (!isfinite(s[0]) || !isfinite(s[1]) || !isfinite(s[2]) || !isfinite(s[3]) || region >= 0) {
                spec->failed = true;
                snprintf(spec->failure, sizeof spec->failure, "unstable: robot %s %s at t = %.4g",
                         p->robots[i].name, region >= 0 ? "left free space" : "non-finite",
                         params_time(p, r.n));
                break;
            }
            if (keep) {
                spec->samples[((size_t)k * n + i) * 2] = s[0];
                spec->samples[((size_t)k * n + i) * 2 + 1] = s[1];
            }
        }
    }
    double seconds = exchange_max(exchange_world(), exchange_wtime() - started);
    if (keep) {
        spec->steps = run_steps(&r);
        spec->rhs = run_evaluations(&r, &spec->rhs_implicit);
        if (r.params.integrator != INTEGRATOR_ARKODE) {
            snprintf(spec->integrator, sizeof spec->integrator, "hand-written RK4");
        } else {
            snprintf(spec->integrator, sizeof spec->integrator, "ARKode %s%s", p->arkode_method,
                     p->arkode_imex ? " IMEX" : "");
        }
        if (run_adaptive(&r))
            snprintf(spec->step_text, sizeof spec->step_text, "rtol %g, atol %g", p->arkode_rtol,
                     p->arkode_atol);
        else
            snprintf(spec->step_text, sizeof spec->step_text, "h = %g", params_step(p));
    }
    run_close(&r);
    return seconds;
}

/* Reference positions from Robot<name>.dat files: (K + 1) x n x 2, or NULL. */
static double *read_reference(const char *dir, const apf_params *p, double sample_dt, long samples)
{
    double *ref = calloc((size_t)(samples + 1) * (size_t)p->n_robots * 2, sizeof *ref);
    if (!ref) return NULL;
    for (int i = 0; i < p->n_robots; ++i) {
        char path[4200];
        snprintf(path, sizeof path, "%s/Robot%s.dat", dir, p->robots[i].name);
        FILE *file = fopen(path, "r");
        if (!file) {
            printf("cannot read %s\n", path);
            free(ref);
            return NULL;
        }
        char line[512];
        long found = 0;
        while (fgets(line, sizeof line, file)) {
            if (line[0] == '#') continue;
            double t, x, vx, y, vy;
            if (sscanf(line, "%lf %lf %lf %lf %lf", &t, &x, &vx, &y, &vy) != 5) continue;
            double kk = (t - p->t_start) / sample_dt;
            long k = lround(kk);
            if (fabs(kk - (double)k) > 1e-6 || k < 0 || k > samples) continue;
            ref[((size_t)k * p->n_robots + i) * 2] = x;
            ref[((size_t)k * p->n_robots + i) * 2 + 1] = y;
            ++found;
        }
        fclose(file);
        if (found != samples + 1) {
            printf("%s: %ld rows at the sample times, expected %ld\n", path, found, samples + 1);
            free(ref);
            return NULL;
        }
    }
    return ref;
}

static run_spec *find_spec(run_spec *specs, int n, const char *label)
{
    for (int i = 0; i < n; ++i)
        if (strcmp(specs[i].label, label) == 0) return &specs[i];
    return NULL;
}

static int mode_compare(int argc, char **argv)
{
    const char *config = argv[0];
    const char *reference_dir = NULL;
    run_spec specs[MAX_RUNS + 1];
    memset(specs, 0, sizeof specs);
    run_spec *reference_run = NULL;
    int n_specs = 0, repeat = 1;
    double sample_dt = 0.01;
    const char *better[MAX_RUNS][2];
    int n_better = 0;
    const char *max_label = NULL, *unstable_label = NULL;
    double max_error = 0;
    run_spec *open = NULL;
    for (int i = 1; i < argc; ++i) {
        const char *arg = argv[i];
        if (strcmp(arg, "--reference") == 0 && i + 1 < argc) {
            reference_dir = argv[++i];
            open = NULL;
        } else if (strcmp(arg, "--reference-run") == 0) {
            reference_run = &specs[MAX_RUNS];
            reference_run->label = "reference";
            open = reference_run;
        } else if (strcmp(arg, "--run") == 0 && i + 1 < argc && n_specs < MAX_RUNS) {
            open = &specs[n_specs++];
            open->label = argv[++i];
        } else if (strcmp(arg, "--sample") == 0 && i + 1 < argc) {
            sample_dt = atof(argv[++i]);
            open = NULL;
        } else if (strcmp(arg, "--repeat") == 0 && i + 1 < argc) {
            repeat = atoi(argv[++i]);
            open = NULL;
        } else if (strcmp(arg, "--better") == 0 && i + 2 < argc && n_better < MAX_RUNS) {
            better[n_better][0] = argv[++i];
            better[n_better++][1] = argv[++i];
            open = NULL;
        } else if (strcmp(arg, "--unstable") == 0 && i + 1 < argc) {
            unstable_label = argv[++i];
            open = NULL;
        } else if (strcmp(arg, "--max-error") == 0 && i + 2 < argc) {
            max_label = argv[++i];
            max_error = atof(argv[++i]);
            open = NULL;
        } else if (open && strchr(arg, '=') && open->n_sets < MAX_SETS) {
            open->sets[open->n_sets++] = arg;
        } else {
            if (exchange_rank(exchange_world()) == 0) printf("test_arkode compare: unexpected argument %s\n", arg);
            return 2;
        }
    }
    if ((!reference_dir && !reference_run) || n_specs == 0 || repeat < 1 || !(sample_dt > 0)) {
        if (exchange_rank(exchange_world()) == 0) printf("test_arkode compare: needs a reference and at least one --run\n");
        return 2;
    }
    bool speak = exchange_rank(exchange_world()) == 0;

    /* the reference */
    apf_params base;
    diagnostics diag;
    diagnostics_init(&diag);
    if (config_load(config, NULL, 0, &base, &diag) != 0) {
        if (speak) diagnostics_print(&diag, stdout);
        return 2;
    }
    diagnostics_destroy(&diag);
    long samples = lround((base.t_end - base.t_start) / sample_dt);
    double *ref = NULL;
    if (reference_run) {
        integrate_spec(config, reference_run, sample_dt, samples, true);
        if (reference_run->failed) {
            if (speak) printf("the reference run failed: %s\n", reference_run->failure);
            return 2;
        }
        ref = reference_run->samples;
    } else {
        ref = read_reference(reference_dir, &base, sample_dt, samples);
        if (!ref) return 2;
    }

    /* the runs */
    for (int s = 0; s < n_specs; ++s) {
        run_spec *spec = &specs[s];
        double times[64];
        int n_times = repeat < 64 ? repeat : 64;
        for (int k = 0; k < n_times; ++k) {
            times[k] = integrate_spec(config, spec, sample_dt, samples, k == 0);
            if (spec->failed) {
                n_times = k + 1;
                break;
            }
        }
        qsort(times, (size_t)n_times, sizeof times[0], compare_doubles);
        spec->seconds = times[n_times / 2];
        spec->error = 0;
        if (!spec->failed)
            for (long k = 0; k <= samples; ++k)
                for (int i = 0; i < base.n_robots; ++i) {
                    const double *a = spec->samples + ((size_t)k * base.n_robots + i) * 2;
                    const double *b = ref + ((size_t)k * base.n_robots + i) * 2;
                    spec->error = check_max(spec->error, hypot(a[0] - b[0], a[1] - b[1]));
                }
    }

    if (speak) {
        printf("%s: %" PRId64 " robots on %d ranks, positions sampled every %g against %s\n", config, base.n_robots,
               exchange_size(exchange_world()), sample_dt, reference_dir ? reference_dir : "a reference run");
        if (reference_run)
            printf("reference: %s, %s (%ld steps)\n", reference_run->integrator, reference_run->step_text,
                   reference_run->steps);
        printf("| run | integrator | step or tolerance | steps | RHS evaluations | max position error | wall "
               "time "
               "(median of %d) |\n|---|---|---|---|---|---|---|\n",
               repeat);
        for (int s = 0; s < n_specs; ++s) {
            const run_spec *spec = &specs[s];
            char rhs[64], error[300];
            if (spec->rhs_implicit > 0)
                snprintf(rhs, sizeof rhs, "%ld + %ld implicit", spec->rhs, spec->rhs_implicit);
            else
                snprintf(rhs, sizeof rhs, "%ld", spec->rhs);
            if (spec->failed)
                snprintf(error, sizeof error, "%s", spec->failure);
            else
                snprintf(error, sizeof error, "%.2e", spec->error);
            printf("| %s | %s | %s | %ld | %s | %s | %.3f s |\n", spec->label, spec->integrator,
                   spec->step_text, spec->steps, spec->failed ? "-" : rhs, error, spec->seconds);
        }
    }
    for (int k = 0; k < n_better; ++k) {
        run_spec *a = find_spec(specs, n_specs, better[k][0]), *b = find_spec(specs, n_specs, better[k][1]);
        if (!check(a && b, "--better %s %s: both runs exist", better[k][0], better[k][1])) continue;
        check(!a->failed && !b->failed, "%s and %s ran", a->label, b->label);
        check(b->rhs + b->rhs_implicit <= a->rhs + a->rhs_implicit + 1,
              "%s makes no more right-hand side evaluations than %s (%ld vs %ld)", b->label, a->label,
              b->rhs + b->rhs_implicit, a->rhs + a->rhs_implicit);
        check(b->error < a->error, "%s has a smaller error than %s (%.3e vs %.3e)", b->label, a->label,
              b->error, a->error);
    }
    if (max_label) {
        run_spec *a = find_spec(specs, n_specs, max_label);
        if (check(a != NULL, "--max-error %s: the run exists", max_label))
            check(!a->failed && a->error <= max_error, "%s: max position error %.3e <= %.1e", a->label,
                  a->error, max_error);
    }
    if (unstable_label) {
        run_spec *a = find_spec(specs, n_specs, unstable_label);
        if (check(a != NULL, "--unstable %s: the run exists", unstable_label))
            check(a->failed && strstr(a->failure, "unstable"), "%s goes unstable (%s)", a->label,
                  a->failed ? a->failure : "it ran");
    }
    for (int s = 0; s <= MAX_RUNS; ++s)
        free(specs[s].samples);
    if (!reference_run) free(ref);
    params_destroy(&base);
    return check_report("test_arkode compare");
}

int main(int argc, char **argv)
{
    if (exchange_start(&argc, &argv) != 0) return 2;
    /* every rank makes the same checks: rank 0 reports them */
    if (exchange_rank(exchange_world()) != 0 && !freopen("/dev/null", "w", stdout)) return 2;
    int status = 2;
    if (argc >= 2 && strcmp(argv[1], "unit") == 0)
        status = mode_unit();
    else if (argc >= 3 && strcmp(argv[1], "twin") == 0)
        status = mode_twin(argv[2], argc - 3, argv + 3);
    else if (argc >= 3 && strcmp(argv[1], "compare") == 0)
        status = mode_compare(argc - 2, argv + 2);
    else if (exchange_rank(exchange_world()) == 0)
        printf(
            "usage: test_arkode unit | twin CONFIG [KEY=VALUE ...] | compare CONFIG ... (see the source)\n");
    exchange_stop();
    return status;
}

/* The SUNDIALS ARKode adapter (see integrator_arkode.h and docs/integrators.md): the only
 * file that includes SUNDIALS headers. It makes no MPI calls: the collectives happen inside
 * the right-hand sides (dynamics_rhs shares states) and inside the vector's reductions
 * (exchange.h), which is why every rank makes the same sequence of ARKode calls and every
 * decision ARKode takes (step sizes, error tests, Newton convergence) rests on global
 * reductions.
 *
 * Choices, all for SUNDIALS 6.4.1:
 *   - the vector: SUNDIALS' serial vector over the rank's owned states, its reductions
 *     (dot products, norms, minima, the tests) replaced by the local part the serial vector
 *     computes, then one reduction over the ranks through exchange.h: what NVECTOR_PARALLEL
 *     computes (the same local sums, one MPI_Allreduce of the same operation), but with any
 *     MPI apfsim is built with (Debian's NVECTOR_PARALLEL is built against Open MPI, and
 *     aborted in an MPICH build's first reduction);
 *   - explicit methods: ERKStep; IMEX: ARKStep, the non-stiff part explicit and the stiff
 *     part (formation springs and kinematics) implicit, Newton with matrix-free SPGMR and
 *     exact Jacobian-vector products (dynamics_stiff_jacobian_times);
 *   - ERKStep in 6.4.1 treats every table with c[s-1] = 1 as first-same-as-last and reuses
 *     the last stage as the next step's first (fixed in 6.7.0): with classic RK4 that is 3
 *     evaluations per step and a method of order 3 at best (3.8e-9 off the hand-written
 *     RK4 on case 2). For such tables that are not really FSAL the adapter installs a
 *     no-op post-process-step function, after which ERKStep must assume the state changed
 *     and evaluates the first stage afresh (s per step; tests/arkode checks every table);
 *   - the energy budget's stages: a post-process-stage function (called before each
 *     stage's right-hand side, changing nothing) names the stage the next call evaluates
 *     (see arkode_budget);
 *   - the Lagrange interpolant: output times are always stop times, so the interpolant is
 *     never evaluated inside a step, and unlike the default Hermite one (degree >= 4 for
 *     order >= 5 tables) it costs no extra right-hand side evaluations;
 *   - the stop time is set before every advance (ERKStepSetStopTime is not cleared in
 *     6.4.1, and there is no ClearStopTime before 6.5.1) and the returned time is checked. */
#include "integrate/integrator_arkode.h"

#include "base/diagnostics.h"
#include "parallel/exchange.h"

#include <arkode/arkode_arkstep.h>
#include <arkode/arkode_butcher_dirk.h>
#include <arkode/arkode_butcher_erk.h>
#include <arkode/arkode_erkstep.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_math.h>
#include <sunlinsol/sunlinsol_spgmr.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------------------------------ */
/* Method names                                                                          */
/* ------------------------------------------------------------------------------------ */

#define ERK_TABLE(id)                                                                                        \
    {                                                                                                        \
#id, id                                                                                              \
    }
static const struct {
    const char *name;
    ARKODE_ERKTableID id;
} erk_tables[] = {
    ERK_TABLE(ARKODE_HEUN_EULER_2_1_2),      ERK_TABLE(ARKODE_BOGACKI_SHAMPINE_4_2_3),
    ERK_TABLE(ARKODE_ARK324L2SA_ERK_4_2_3),  ERK_TABLE(ARKODE_ZONNEVELD_5_3_4),
    ERK_TABLE(ARKODE_ARK436L2SA_ERK_6_3_4),  ERK_TABLE(ARKODE_SAYFY_ABURUB_6_3_4),
    ERK_TABLE(ARKODE_CASH_KARP_6_4_5),       ERK_TABLE(ARKODE_FEHLBERG_6_4_5),
    ERK_TABLE(ARKODE_DORMAND_PRINCE_7_4_5),  ERK_TABLE(ARKODE_ARK548L2SA_ERK_8_4_5),
    ERK_TABLE(ARKODE_VERNER_8_5_6),          ERK_TABLE(ARKODE_FEHLBERG_13_7_8),
    ERK_TABLE(ARKODE_KNOTH_WOLKE_3_3),       ERK_TABLE(ARKODE_ARK437L2SA_ERK_7_3_4),
    ERK_TABLE(ARKODE_ARK548L2SAb_ERK_8_4_5),
};
enum { N_ERK_TABLES = sizeof erk_tables / sizeof erk_tables[0] };
_Static_assert(N_ERK_TABLES == ARKODE_MAX_ERK_NUM - ARKODE_MIN_ERK_NUM + 1,
               "every SUNDIALS ERK table has a name here");

/* The ARK IMEX pairs: an explicit table and its implicit partner. */
static const struct {
    ARKODE_ERKTableID explicit_id;
    ARKODE_DIRKTableID implicit_id;
} ark_pairs[] = {
    {ARKODE_ARK324L2SA_ERK_4_2_3, ARKODE_ARK324L2SA_DIRK_4_2_3},
    {ARKODE_ARK436L2SA_ERK_6_3_4, ARKODE_ARK436L2SA_DIRK_6_3_4},
    {ARKODE_ARK437L2SA_ERK_7_3_4, ARKODE_ARK437L2SA_DIRK_7_3_4},
    {ARKODE_ARK548L2SA_ERK_8_4_5, ARKODE_ARK548L2SA_DIRK_8_4_5},
    {ARKODE_ARK548L2SAb_ERK_8_4_5, ARKODE_ARK548L2SAb_DIRK_8_4_5},
};
enum { N_ARK_PAIRS = sizeof ark_pairs / sizeof ark_pairs[0] };

int arkode_method_count(void) { return 1 + N_ERK_TABLES; }

const char *arkode_method_name(int index)
{
    if (index == 0) return "rk4";
    return index > 0 && index <= N_ERK_TABLES ? erk_tables[index - 1].name : NULL;
}

static const char *erk_name(ARKODE_ERKTableID id)
{
    for (int i = 0; i < N_ERK_TABLES; ++i)
        if (erk_tables[i].id == id) return erk_tables[i].name;
    return "?";
}

/* The index in ark_pairs of an explicit table, or -1. */
static int ark_pair_of(ARKODE_ERKTableID id)
{
    for (int i = 0; i < N_ARK_PAIRS; ++i)
        if (ark_pairs[i].explicit_id == id) return i;
    return -1;
}

/* "a", "b", ... of the methods valid with or without imex, into buffer. */
static void list_methods(bool imex, char *buffer, size_t size)
{
    size_t used = 0;
    buffer[0] = '\0';
    if (!imex) used = (size_t)snprintf(buffer, size, "\"rk4\"");
    for (int i = 0; i < N_ERK_TABLES && used < size; ++i) {
        if (imex && ark_pair_of(erk_tables[i].id) < 0) continue;
        used +=
            (size_t)snprintf(buffer + used, size - used, "%s\"%s\"", used ? ", " : "", erk_tables[i].name);
    }
}

/* Classic RK4 (c = 0, 1/2, 1/2, 1; b = 1/6, 1/3, 1/3, 1/6), no embedding. */
static ARKodeButcherTable classic_rk4(void)
{
    realtype c[4] = {0.0, 0.5, 0.5, 1.0};
    realtype A[16] = {0.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0};
    realtype b[4] = {1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0};
    return ARKodeButcherTable_Create(4, 4, 0, c, A, b, NULL);
}

/* The explicit table of method (NULL if unknown), and in *pair the ARK pair index or -1. */
static ARKodeButcherTable load_table(const char *method, int *pair)
{
    *pair = -1;
    if (strcmp(method, "rk4") == 0) return classic_rk4();
    for (int i = 0; i < N_ERK_TABLES; ++i)
        if (strcmp(method, erk_tables[i].name) == 0) {
            *pair = ark_pair_of(erk_tables[i].id);
            return ARKodeButcherTable_LoadERK(erk_tables[i].id);
        }
    return NULL;
}

static void describe_table(ARKodeButcherTable B, arkode_method *info)
{
    int s = B->stages;
    info->stages = s;
    info->order = B->q;
    info->embedding_order = B->d ? B->p : 0;
    bool last_is_end = B->c[s - 1] == 1.0;
    bool fsal = last_is_end && B->b[s - 1] == 0.0;
    for (int j = 0; j < s && fsal; ++j)
        fsal = B->A[s - 1][j] == B->b[j];
    info->fsal = fsal;
    info->erk_workaround = last_is_end && !fsal;
}

int arkode_method_info(const char *method, bool imex, arkode_method *info, diagnostics *diag)
{
    memset(info, 0, sizeof *info);
    int pair;
    ARKodeButcherTable B = load_table(method, &pair);
    char valid[2048];
    if (!B) {
        list_methods(imex, valid, sizeof valid);
        diagnostics_add(diag, "arkode.method: unknown method \"%s\": expected one of %s", method, valid);
        return -1;
    }
    describe_table(B, info);
    ARKodeButcherTable_Free(B);
    if (imex && pair < 0) {
        list_methods(true, valid, sizeof valid);
        diagnostics_add(diag,
                        "arkode.method: \"%s\" is not the explicit half of an ARK IMEX pair, which "
                        "imex = true needs: expected one of %s",
                        method, valid);
        return -1;
    }
    info->imex = imex;
    if (imex) info->erk_workaround = false; /* ARKStep evaluates every stage */
    return 0;
}

int arkode_check_params(const apf_params *p, diagnostics *diag)
{
    diagnostics found;
    diagnostics_init(&found);
    arkode_method info;
    int status = arkode_method_info(p->arkode_method, p->arkode_imex, &info, &found);
    if (status == 0 && p->arkode_adaptive && info.embedding_order == 0) {
        diagnostics_add(&found,
                        "arkode.adaptive: \"%s\" has no embedded error estimate, which adaptive steps "
                        "need: use a table with one (e.g. \"ARKODE_DORMAND_PRINCE_7_4_5\") or "
                        "adaptive = false",
                        p->arkode_method);
        status = -1;
    }
    for (int i = 0; i < found.count; ++i)
        diagnostics_add(diag, "%s: %s", p->config_path, found.messages[i]);
    diagnostics_destroy(&found);
    return status;
}

/* ------------------------------------------------------------------------------------ */
/* The vector                                                                            */
/* ------------------------------------------------------------------------------------ */

/* A serial vector's content with the ranks it is a part of: the serial operations see the
 * first member only (and N_VDestroy_Serial frees the whole block); the clones below keep
 * the rest. */
typedef struct owned_content {
    struct _N_VectorContent_Serial serial; /* this rank's part: its owned states */
    const apf_comm *comm;                  /* the ranks holding the other parts */
    sunindextype global_length;            /* of the whole vector, over the ranks */
} owned_content;

static const owned_content *content_of(N_Vector v) { return v->content; }
static const apf_comm *comm_of(N_Vector v) { return content_of(v)->comm; }

/* the vector's length is the global one: ARKode's norms divide by it, and its linear
 * solver interface scales GMRES' tolerance with its square root */
static sunindextype owned_length(N_Vector v) { return content_of(v)->global_length; }

static realtype owned_dot(N_Vector x, N_Vector y) { return exchange_sum(comm_of(x), N_VDotProdLocal(x, y)); }
static realtype owned_max_norm(N_Vector x) { return exchange_max(comm_of(x), N_VMaxNormLocal(x)); }
static realtype owned_wrms_norm(N_Vector x, N_Vector w)
{
    return SUNRsqrt(exchange_sum(comm_of(x), N_VWSqrSumLocal(x, w)) / (realtype)owned_length(x));
}
static realtype owned_wrms_norm_mask(N_Vector x, N_Vector w, N_Vector id)
{
    return SUNRsqrt(exchange_sum(comm_of(x), N_VWSqrSumMaskLocal(x, w, id)) / (realtype)owned_length(x));
}
static realtype owned_wl2_norm(N_Vector x, N_Vector w)
{
    return SUNRsqrt(exchange_sum(comm_of(x), N_VWSqrSumLocal(x, w)));
}
static realtype owned_l1_norm(N_Vector x) { return exchange_sum(comm_of(x), N_VL1NormLocal(x)); }
/* (the serial vector's local minimum reads its first element: every rank owns a robot) */
static realtype owned_min(N_Vector x) { return exchange_min(comm_of(x), N_VMinLocal(x)); }
static booleantype owned_inv_test(N_Vector x, N_Vector z)
{
    return exchange_all_ok(comm_of(x), N_VInvTestLocal(x, z)) ? SUNTRUE : SUNFALSE;
}
static booleantype owned_constr_mask(N_Vector c, N_Vector x, N_Vector m)
{
    return exchange_all_ok(comm_of(x), N_VConstrMaskLocal(c, x, m)) ? SUNTRUE : SUNFALSE;
}
static realtype owned_min_quotient(N_Vector num, N_Vector denom)
{
    return exchange_min(comm_of(num), N_VMinQuotientLocal(num, denom));
}
/* the fused dot products of classical Gram-Schmidt (SPGMR, IMEX): one reduction for all */
static int owned_dot_multi(int n, N_Vector x, N_Vector *y, realtype *dots)
{
    if (N_VDotProdMultiLocal(n, x, y, dots) != 0) return -1;
    exchange_sum_each(comm_of(x), dots, n);
    return 0;
}
static int owned_dot_multi_reduce(int n, N_Vector x, realtype *sums)
{
    if (n < 1) return -1;
    exchange_sum_each(comm_of(x), sums, n);
    return 0;
}

static N_Vector owned_clone_empty(N_Vector w)
{
    N_Vector v = N_VNewEmpty(w->sunctx);
    owned_content *content = malloc(sizeof *content);
    if (!v || !content || N_VCopyOps(w, v) != 0) {
        free(content);
        N_VFreeEmpty(v);
        return NULL;
    }
    *content = *content_of(w);
    content->serial.own_data = SUNFALSE;
    content->serial.data = NULL;
    v->content = content;
    return v;
}

static N_Vector owned_clone(N_Vector w)
{
    N_Vector v = owned_clone_empty(w);
    if (!v) return NULL;
    owned_content *content = v->content;
    sunindextype n = content->serial.length;
    if (n > 0) {
        content->serial.data = malloc((size_t)n * sizeof(realtype));
        if (!content->serial.data) {
            N_VDestroy(v);
            return NULL;
        }
        content->serial.own_data = SUNTRUE;
    }
    return v;
}

/* The vector over n_local values at data (wrapped, not copied) of n_global over the ranks of
 * comm; dot_multi: with the fused dot products (IMEX). NULL when out of memory. */
static N_Vector owned_vector(const apf_comm *comm, double *data, sunindextype n_local, sunindextype n_global,
                             bool dot_multi, SUNContext ctx)
{
    N_Vector v = N_VMake_Serial(n_local, data, ctx);
    owned_content *content = malloc(sizeof *content);
    if (!v || !content) {
        free(content);
        if (v) N_VDestroy(v);
        return NULL;
    }
    *content = (owned_content){*(N_VectorContent_Serial)v->content, comm, n_global};
    free(v->content);
    v->content = content;
    N_Vector_Ops ops = v->ops;
    ops->nvclone = owned_clone;
    ops->nvcloneempty = owned_clone_empty;
    ops->nvgetlength = owned_length;
    ops->nvdotprod = owned_dot;
    ops->nvmaxnorm = owned_max_norm;
    ops->nvwrmsnorm = owned_wrms_norm;
    ops->nvwrmsnormmask = owned_wrms_norm_mask;
    ops->nvmin = owned_min;
    ops->nvwl2norm = owned_wl2_norm;
    ops->nvl1norm = owned_l1_norm;
    ops->nvinvtest = owned_inv_test;
    ops->nvconstrmask = owned_constr_mask;
    ops->nvminquotient = owned_min_quotient;
    ops->nvdotprodmulti = dot_multi ? owned_dot_multi : NULL;
    ops->nvdotprodmultiallreduce = owned_dot_multi_reduce;
    /* the fused and array operations stay off (the serial vector's default), the
     * elementwise and local ones are the serial vector's */
    return v;
}

/* ------------------------------------------------------------------------------------ */
/* The integrator                                                                        */
/* ------------------------------------------------------------------------------------ */

enum { MAX_STAGES = 16 }; /* of any SUNDIALS table (Fehlberg 7(8): 13) */

/* The energy budget with ARKode (dyn->powers on): the powers of each stage of each step
 * attempt, summed after each accepted step with the table's weights b_i (the quadrature
 * of the augmented system, of the method's order from the first step). The post-process-
 * stage function, which ARKode calls on each stage's state just before that stage's
 * right-hand side, names the stage: a new step attempt (ARKode's count) starts at stage 0
 * (ARKStep) or 1 (ERKStep), each further call is the next stage. The right-hand side that
 * sees the stage state (ERK: the full one; IMEX: the explicit part, at the converged stage
 * state) keeps its powers there.
 * ERKStep's first stage is the full right-hand side at the step's start, outside the
 * stages: the first call after (re)start (before the first step's initial-step estimate),
 * then for each next step the last call of the step before when that is not a stage (a
 * fresh evaluation at its end), else (a first-same-as-last table) its last stage. */
typedef struct arkode_budget {
    int stages;
    double b[MAX_STAGES];        /* the (explicit) table's weights */
    long attempt;                /* ARKode's step attempt of power[] (0: none since (re)start) */
    int next_stage;              /* the stage the next call evaluates, or -1: not a stage */
    int found;                   /* stages of this attempt kept so far */
    double power[MAX_STAGES][2]; /* D, P of each stage of that attempt */
    bool erk;                    /* ERKStep: stage 0 is outside the attempts */
    bool start_found;            /* ERK: power[0] holds the step's first stage */
    bool last_was_stage;         /* ERK: the latest call was a stage's */
    double last_full[2];         /* ERK: the latest call that was not a stage's */
    long missed;                 /* steps whose stages were not all found (none is expected) */
} arkode_budget;

typedef struct arkode_integrator {
    integrator base;       /* the interface's head (integrator.h) */
    dynamics *dyn;         /* the right-hand side; not owned */
    const apf_comm *group; /* the ranks of the vector, for the agreements */
    SUNContext ctx;        /* owned */
    N_Vector y;            /* wraps y_local; owned (not its data) */
    SUNLinearSolver ls;    /* SPGMR (IMEX); owned */
    void *mem;             /* ERKStep or ARKStep memory; owned */
    bool imex;             /* ARKStep (else ERKStep) */
    bool adaptive;         /* error-controlled steps (else the fixed step h) */
    double h;              /* the simulation's fixed step */
    long max_steps;        /* arkode.max_steps, for messages */
    bool speak;            /* rank 0: prints ARKode's warnings */
    double t;              /* time of y_local */
    integrator_stats stats; /* after the last advance */
    char error[512];        /* ARKode's last error message */
    int warnings;           /* printed so far */
    arkode_budget budget;   /* with dyn->powers */
} arkode_integrator;

enum {
    MAX_WARNINGS = 10,                 /* ARKode warnings printed at most */
    MAX_KRYLOV = 60,                   /* largest SPGMR Krylov space (IMEX) */
    FIXED_STEP_NEWTON_ITERATIONS = 10, /* Newton iterations per stage, fixed-step IMEX */
};
static const double LINEAR_TOLERANCE_FACTOR = 1e-3; /* GMRES tolerance / Newton tolerance */

/* ARKode's error and warning messages: errors are kept for the diagnostics (the failing
 * call returns a flag), warnings are printed once, by rank 0. */
static void on_message(int code, const char *module, const char *function, char *message, void *data)
{
    arkode_integrator *ark = data;
    if (code == ARK_WARNING) {
        if (ark->speak && ark->warnings < MAX_WARNINGS) {
            fprintf(diagnostics_stream(), "apfsim: warning: ARKode %s: %s%s\n", function, message,
                    ++ark->warnings == MAX_WARNINGS ? " (no more ARKode warnings are shown)" : "");
            fflush(diagnostics_stream());
        }
        return;
    }
    (void)module, (void)function; /* the failing call is named by fail() */
    snprintf(ark->error, sizeof ark->error, "%s", message);
}

/* A failed SUNDIALS call into diag; returns -1. */
static int fail(arkode_integrator *ark, diagnostics *diag, const char *call, int flag)
{
    char *name = ark->imex ? ARKStepGetReturnFlagName(flag) : ERKStepGetReturnFlagName(flag);
    diagnostics_add(diag, "ARKode: %s failed with %s (%d)%s%s", call, name ? name : "?", flag,
                    ark->error[0] ? ": " : "", ark->error);
    free(name);
    ark->error[0] = '\0';
    return -1;
}

#define CHECK(call)                                                                                          \
    do {                                                                                                     \
        int flag_ = (call);                                                                                  \
        if (flag_ < 0) return fail(ark, diag, #call, flag_);                                                 \
    } while (0)

/* The budget's records start afresh (creation, restart: ARKode's attempt count is reset). */
static void budget_reset(arkode_budget *bu)
{
    bu->attempt = 0;
    bu->next_stage = -1;
    bu->found = 0;
    bu->start_found = false;
    bu->last_was_stage = false;
}

/* The post-process-stage function: names the stage of the next right-hand side call
 * (see arkode_budget); changes nothing. */
static int before_stage_rhs(realtype t, N_Vector y, void *data)
{
    (void)t, (void)y;
    arkode_integrator *ark = data;
    arkode_budget *bu = &ark->budget;
    if (!ark->dyn->powers) return 0;
    long attempt = 0;
    int flag = ark->imex ? ARKStepGetNumStepAttempts(ark->mem, &attempt)
                         : ERKStepGetNumStepAttempts(ark->mem, &attempt);
    if (flag < 0) return 0; /* (not expected) the step then counts as missed */
    if (attempt != bu->attempt) {
        bu->attempt = attempt;
        bu->next_stage = bu->erk ? 1 : 0;
        bu->found = 0;
    } else {
        bu->next_stage = bu->found + (bu->erk ? 1 : 0);
    }
    return 0;
}

/* A call's powers (dyn->power), for the energy budget. */
static void record_powers(arkode_integrator *ark)
{
    if (!ark->dyn->powers) return;
    arkode_budget *bu = &ark->budget;
    const double *power = ark->dyn->power;
    int stage = bu->next_stage;
    bu->next_stage = -1;
    bu->last_was_stage = stage >= 0;
    if (stage >= 0 && stage < bu->stages) {
        bu->power[stage][0] = power[0];
        bu->power[stage][1] = power[1];
        bu->found++;
    } else if (stage < 0 && bu->erk) {
        if (!bu->start_found) { /* the first call after (re)start: the first step's start */
            bu->power[0][0] = power[0];
            bu->power[0][1] = power[1];
            bu->start_found = true;
        }
        bu->last_full[0] = power[0];
        bu->last_full[1] = power[1];
    }
}

/* After an accepted step of size h: its stages' powers into the extra states; the first
 * step of an advance also gives the row at its start its powers (dyn->start_power). */
static void budget_after_step(arkode_integrator *ark, double h, bool first)
{
    arkode_budget *bu = &ark->budget;
    const int s = bu->stages;
    long attempt = -1;
    if (ark->imex)
        ARKStepGetNumStepAttempts(ark->mem, &attempt);
    else
        ERKStepGetNumStepAttempts(ark->mem, &attempt);
    bool complete = attempt == bu->attempt && bu->found == (bu->erk ? s - 1 : s) && (!bu->erk || bu->start_found);
    if (!complete) {
        bu->missed++;
        if (first) ark->dyn->start_power[0] = ark->dyn->start_power[1] = NAN;
    } else {
        if (first) {
            ark->dyn->start_power[0] = bu->power[0][0];
            ark->dyn->start_power[1] = bu->power[0][1];
        }
        dynamics_powers_step(ark->dyn, s, bu->b, (const double(*)[2])bu->power, h);
    }
    bu->found = 0;
    if (bu->erk) { /* the next step's first stage */
        const double *start = bu->last_was_stage ? bu->power[s - 1] : bu->last_full;
        bu->power[0][0] = start[0];
        bu->power[0][1] = start[1];
        bu->start_found = complete || !bu->last_was_stage;
    }
}

/* The table the budget sums with (the explicit one with IMEX: the ARK pairs share b). */
static void budget_table(arkode_integrator *ark, ARKodeButcherTable B)
{
    arkode_budget *bu = &ark->budget;
    bu->stages = B->stages < MAX_STAGES ? B->stages : MAX_STAGES;
    for (int i = 0; i < bu->stages; ++i)
        bu->b[i] = B->b[i];
    bu->erk = !ark->imex;
    budget_reset(bu);
}

/* The right-hand sides: never an error return, so that every rank's ARKode takes the same
 * path; a non-finite state fails the error test (adaptive) or the time loop's check. */
static int rhs_full(realtype t, N_Vector y, N_Vector ydot, void *data)
{
    arkode_integrator *ark = data;
    ark->dyn->time = t; /* a plugin's time */
    dynamics_rhs(ark->dyn, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
    record_powers(ark);
    return 0;
}

static int rhs_nonstiff(realtype t, N_Vector y, N_Vector ydot, void *data)
{
    (void)t;
    arkode_integrator *ark = data;
    if (ark->dyn->dimension == 3)
        dynamics_space_rhs_nonstiff(ark->dyn, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
    else
        dynamics_rhs_nonstiff(ark->dyn, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
    record_powers(ark);
    return 0;
}

static int rhs_stiff(realtype t, N_Vector y, N_Vector ydot, void *data)
{
    (void)t;
    arkode_integrator *ark = data;
    if (ark->dyn->dimension == 3)
        dynamics_space_rhs_stiff(ark->dyn, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
    else
        dynamics_rhs_stiff(ark->dyn, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
    return 0;
}

/* Jacobian-vector products of the stiff part, exact (the default finite differences are
 * too coarse for Newton's tolerance with springs this stiff). */
static int stiff_jacobian_times(N_Vector w, N_Vector jw, realtype t, N_Vector y, N_Vector fy, void *data,
                                N_Vector scratch)
{
    (void)t, (void)fy, (void)scratch;
    arkode_integrator *ark = data;
    if (ark->dyn->dimension == 3)
        dynamics_space_stiff_jacobian_times(ark->dyn, N_VGetArrayPointer(y), N_VGetArrayPointer(w),
                                            N_VGetArrayPointer(jw));
    else
        dynamics_stiff_jacobian_times(ark->dyn, N_VGetArrayPointer(y), N_VGetArrayPointer(w),
                                      N_VGetArrayPointer(jw));
    return 0;
}

/* The 6.4.1 workaround (see the top of this file): changes nothing, but ERKStep must then
 * evaluate the next step's first stage afresh. */
static int after_step(realtype t, N_Vector y, void *data)
{
    (void)t, (void)y, (void)data;
    return 0;
}

/* The explicit methods: ERKStep. */
static int setup_erk(arkode_integrator *ark, const apf_params *p, ARKodeButcherTable B,
                     const arkode_method *info, diagnostics *diag)
{
    ark->mem = ERKStepCreate(rhs_full, p->t_start, ark->y, ark->ctx);
    if (!ark->mem) {
        diagnostics_add(diag, "ARKode: ERKStepCreate failed (out of memory?)");
        return -1;
    }
    CHECK(ERKStepSetErrHandlerFn(ark->mem, on_message, ark));
    CHECK(ERKStepSetUserData(ark->mem, ark));
    CHECK(ERKStepSetInterpolantType(ark->mem, ARK_INTERP_LAGRANGE));
    CHECK(ERKStepSetTable(ark->mem, B));
    if (info->erk_workaround) CHECK(ERKStepSetPostprocessStepFn(ark->mem, after_step));
    CHECK(ERKStepSetPostprocessStageFn(ark->mem, before_stage_rhs));
    if (p->arkode_adaptive)
        CHECK(ERKStepSStolerances(ark->mem, p->arkode_rtol, p->arkode_atol));
    else
        CHECK(ERKStepSetFixedStep(ark->mem, params_step(p)));
    CHECK(ERKStepSetMaxNumSteps(ark->mem, p->arkode_max_steps));
    return 0;
}

/* IMEX: ARKStep with an ARK pair, Newton + matrix-free SPGMR for the stiff part. */
static int setup_ark(arkode_integrator *ark, const apf_params *p, ARKodeButcherTable Be, int pair,
                     diagnostics *diag)
{
    ark->mem = ARKStepCreate(rhs_nonstiff, rhs_stiff, p->t_start, ark->y, ark->ctx);
    if (!ark->mem) {
        diagnostics_add(diag, "ARKode: ARKStepCreate failed (out of memory?)");
        return -1;
    }
    CHECK(ARKStepSetErrHandlerFn(ark->mem, on_message, ark));
    CHECK(ARKStepSetUserData(ark->mem, ark));
    CHECK(ARKStepSetInterpolantType(ark->mem, ARK_INTERP_LAGRANGE));
    CHECK(ARKStepSetPostprocessStageFn(ark->mem, before_stage_rhs));
    ARKodeButcherTable Bi = ARKodeButcherTable_LoadDIRK(ark_pairs[pair].implicit_id);
    if (!Bi) {
        diagnostics_add(diag, "ARKode: the implicit partner of %s did not load",
                        erk_name(ark_pairs[pair].explicit_id));
        return -1;
    }
    int flag = ARKStepSetTables(ark->mem, Be->q, Be->p, Bi, Be);
    ARKodeButcherTable_Free(Bi);
    if (flag < 0) return fail(ark, diag, "ARKStepSetTables(ark->mem, q, p, Bi, Be)", flag);
    /* unpreconditioned GMRES needs about as many iterations as the Newton matrix has
     * distinct eigenvalues (about 4 per robot): a Krylov space of the whole system, up
     * to MAX_KRYLOV */
    apf_index states = (apf_index)ark->dyn->stride * p->n_robots; /* 4 or 6 doubles a robot */
    int krylov = states < MAX_KRYLOV ? (int)states : MAX_KRYLOV;
    ark->ls = SUNLinSol_SPGMR(ark->y, SUN_PREC_NONE, krylov, ark->ctx);
    if (!ark->ls) {
        diagnostics_add(diag, "ARKode: SUNLinSol_SPGMR failed (out of memory?)");
        return -1;
    }
    /* classical Gram-Schmidt with the fused dot products: one reduction per
     * orthogonalization pass instead of one per Krylov vector */
    CHECK(SUNLinSol_SPGMRSetGSType(ark->ls, SUN_CLASSICAL_GS));
    CHECK(ARKStepSetLinearSolver(ark->mem, ark->ls, NULL));
    CHECK(ARKStepSetJacTimes(ark->mem, NULL, stiff_jacobian_times));
    /* the Newton iteration's tolerance, in both modes */
    CHECK(ARKStepSStolerances(ark->mem, p->arkode_rtol, p->arkode_atol));
    if (!p->arkode_adaptive) {
        CHECK(ARKStepSetFixedStep(ark->mem, params_step(p)));
        /* a fixed step cannot be cut after a Newton failure: allow more iterations than
         * the default 3 (needed at h = 0.05 with k_s = 1e5, measured) */
        CHECK(ARKStepSetMaxNonlinIters(ark->mem, FIXED_STEP_NEWTON_ITERATIONS));
    }
    CHECK(ARKStepSetMaxNumSteps(ark->mem, p->arkode_max_steps));
    /* measured on configs/stiff_imex.cfg: the maximum-order predictor saves a third of the
     * Newton and half of the GMRES iterations, deducing fi from the converged stage saves
     * one stiff evaluation (a collective) per stage; the error does not change */
    CHECK(ARKStepSetPredictorMethod(ark->mem, 1));
    CHECK(ARKStepSetDeduceImplicitRhs(ark->mem, SUNTRUE));
    /* GMRES stops at a residual of eplifac x the Newton tolerance; the Newton matrix
     * I - gamma J has condition ~ (gamma h omega)^2, so with the default eplifac = 0.05
     * the corrections' error exceeds the Newton tolerance for k_s >= 1e6 at h = 0.01
     * and Newton stagnates: 1e-3 converges up to k_s = 1e8 (measured) */
    CHECK(ARKStepSetEpsLin(ark->mem, LINEAR_TOLERANCE_FACTOR));
    return 0;
}

static int arkode_advance(integrator *it, long to_step, diagnostics *diag);
static void arkode_get_stats(const integrator *it, integrator_stats *stats);
static void arkode_describe(const integrator *it, char *buffer, size_t size);
static void arkode_destroy(integrator *it);
static int arkode_restart(integrator *it, long step, diagnostics *diag);
static const integrator_ops arkode_ops = {"arkode", arkode_advance, arkode_get_stats, arkode_describe,
                                          arkode_destroy, arkode_restart};

integrator *arkode_create(const apf_params *p, dynamics *dyn, double *y_owned, diagnostics *diag)
{
    arkode_integrator *ark = calloc(1, sizeof *ark);
    /* the first share is collective: every rank makes it */
    dynamics_share(dyn, y_owned);
    if (!ark) {
        diagnostics_add(diag, "ARKode: out of memory");
        return NULL;
    }
    long interval = p->arkode_adaptive ? p->output_every : 1;
    ark->base = (integrator){&arkode_ops, p, dyn, y_owned, 0, interval, false};
    ark->dyn = dyn;
    ark->group = exchange_comm(dyn->ex);
    ark->imex = p->arkode_imex;
    ark->adaptive = p->arkode_adaptive;
    ark->h = params_step(p);
    ark->max_steps = p->arkode_max_steps;
    ark->speak = exchange_rank(ark->group) == 0;
    ark->t = p->t_start;

    arkode_method info;
    ARKodeButcherTable B = NULL;
    int status = -1;
    if (arkode_method_info(p->arkode_method, p->arkode_imex, &info, diag) != 0) goto done;
    /* (the communicator would serve SUNDIALS' profiler and MPI logger only: none) */
    int flag = SUNContext_Create(NULL, &ark->ctx);
    if (flag != 0) {
        diagnostics_add(diag, "ARKode: SUNContext_Create failed (%d)", flag);
        goto done;
    }
    sunindextype n_global = (sunindextype)dyn->stride * p->n_robots; /* 4 or 6 doubles a robot */
    /* classical Gram-Schmidt's fused dot products (IMEX: SPGMR) */
    ark->y = owned_vector(ark->group, y_owned, (sunindextype)dyn->stride * dyn->n_owned, n_global, ark->imex,
                          ark->ctx);
    if (!ark->y) {
        diagnostics_add(diag, "ARKode: the vector could not be made (out of memory?)");
        goto done;
    }
    int pair;
    B = load_table(p->arkode_method, &pair);
    if (!B) {
        diagnostics_add(diag, "ARKode: the table of \"%s\" did not load", p->arkode_method);
        goto done;
    }
    budget_table(ark, B);
    status = ark->imex ? setup_ark(ark, p, B, pair, diag) : setup_erk(ark, p, B, &info, diag);
done:
    if (B) ARKodeButcherTable_Free(B);
    if (status != 0) {
        arkode_destroy(&ark->base);
        return NULL;
    }
    return &ark->base;
}

/* Reads ARKode's counters into ark->stats. */
static int update_stats(arkode_integrator *ark, diagnostics *diag)
{
    integrator_stats *st = &ark->stats;
    if (!ark->imex) {
        CHECK(ERKStepGetNumSteps(ark->mem, &st->steps));
        CHECK(ERKStepGetNumRhsEvals(ark->mem, &st->rhs_explicit));
        CHECK(ERKStepGetNumErrTestFails(ark->mem, &st->error_test_failures));
        return 0;
    }
    long implicit, jv_rhs;
    CHECK(ARKStepGetNumSteps(ark->mem, &st->steps));
    CHECK(ARKStepGetNumRhsEvals(ark->mem, &st->rhs_explicit, &implicit));
    CHECK(ARKStepGetNumLinRhsEvals(ark->mem, &jv_rhs));
    st->rhs_implicit = implicit + jv_rhs;
    CHECK(ARKStepGetNumErrTestFails(ark->mem, &st->error_test_failures));
    CHECK(ARKStepGetNumNonlinSolvIters(ark->mem, &st->nonlinear_iterations));
    CHECK(ARKStepGetNumLinIters(ark->mem, &st->linear_iterations));
    return 0;
}

/* One evolve to the stop time t_next. Returns 0, or -1 with diag. */
static int evolve(arkode_integrator *ark, double t_next, diagnostics *diag)
{
    if (!(t_next > ark->t)) {
        diagnostics_add(diag, "ARKode: asked to advance from t = %.17g to t = %.17g", ark->t, t_next);
        return -1;
    }
    realtype t_reached = ark->t;
    int flag;
    if (ark->imex)
        CHECK(ARKStepSetStopTime(ark->mem, t_next));
    else
        CHECK(ERKStepSetStopTime(ark->mem, t_next));
    /* with the energy budget, one step at a time (the same steps: ARKode's one-step mode
     * differs only in returning after each), so that each step's stages can be summed */
    bool budget = ark->dyn->powers;
    int mode = budget ? ARK_ONE_STEP : ARK_NORMAL;
    for (long taken = 1;; ++taken) {
        realtype h = 0;
        flag = ark->imex ? ARKStepEvolve(ark->mem, t_next, ark->y, &t_reached, mode)
                         : ERKStepEvolve(ark->mem, t_next, ark->y, &t_reached, mode);
        if (flag < 0 || !budget) break;
        CHECK(ark->imex ? ARKStepGetLastStep(ark->mem, &h) : ERKStepGetLastStep(ark->mem, &h));
        budget_after_step(ark, h, taken == 1);
        if (!(t_reached < t_next)) break;
        if (taken >= ark->max_steps) { /* what ARK_NORMAL's calls count and refuse */
            flag = ARK_TOO_MUCH_WORK;
            break;
        }
    }
    if (flag < 0) {
        diagnostics_add(diag, "ARKode: the integration from t = %.10g to t = %.10g failed", ark->t, t_next);
        fail(ark, diag, ark->imex ? "ARKStepEvolve" : "ERKStepEvolve", flag);
        if (flag == ARK_CONV_FAILURE && !ark->adaptive)
            diagnostics_add(diag,
                            "ARKode: with a fixed step the Newton iteration must converge at h = %g: set "
                            "arkode.adaptive = true, a smaller step, or looser arkode.rtol and arkode.atol",
                            ark->h);
        else if (flag == ARK_TOO_MUCH_WORK)
            diagnostics_add(diag, "ARKode: more than arkode.max_steps = %ld steps in one output interval",
                            ark->max_steps);
        return -1;
    }
    if (t_reached != t_next) {
        diagnostics_add(diag, "ARKode: stopped at t = %.17g instead of the stop time t = %.17g", t_reached,
                        t_next);
        return -1;
    }
    ark->t = t_next;
    return update_stats(ark, diag);
}

static int arkode_advance(integrator *it, long to_step, diagnostics *diag)
{
    arkode_integrator *ark = (arkode_integrator *)it;
    diagnostics found;
    diagnostics_init(&found);
    bool ok = true;
    /* fixed steps: one stop time per step, as the hand-written RK4 steps */
    long stride = ark->adaptive ? to_step - it->step : 1;
    while (ok && it->step < to_step) {
        long next = it->step + stride < to_step ? it->step + stride : to_step;
        ok = evolve(ark, params_time(it->params, next), &found) == 0;
        if (ok) it->step = next;
    }
    /* the rank that failed first reports; every rank stops */
    int failing = exchange_first_failure(ark->group, ok);
    if (failing >= 0) {
        if (failing == exchange_rank(ark->group))
            for (int i = 0; i < found.count; ++i)
                diagnostics_add(diag, "%s", found.messages[i]);
        diagnostics_destroy(&found);
        return -1;
    }
    diagnostics_destroy(&found);
    dynamics_share(ark->dyn, it->y);
    return 0;
}

/* ReInit keeps every option set (tables, fixed step, solvers) and starts the history
 * afresh: with a fixed explicit step the steps are then the same as without the stop. */
static int arkode_restart(integrator *it, long step, diagnostics *diag)
{
    arkode_integrator *ark = (arkode_integrator *)it;
    double t = params_time(it->params, step);
    int flag = ark->imex ? ARKStepReInit(ark->mem, rhs_nonstiff, rhs_stiff, t, ark->y)
                         : ERKStepReInit(ark->mem, rhs_full, t, ark->y);
    bool ok = flag == ARK_SUCCESS;
    if (!ok) fail(ark, diag, ark->imex ? "ARKStepReInit" : "ERKStepReInit", flag);
    if (!exchange_all_ok(ark->group, ok)) return -1;
    budget_reset(&ark->budget);
    ark->t = t;
    it->step = step;
    return 0;
}

static void arkode_get_stats(const integrator *it, integrator_stats *stats)
{
    *stats = ((const arkode_integrator *)it)->stats;
}

static void arkode_describe(const integrator *it, char *buffer, size_t size)
{
    const integrator_stats *st = &((const arkode_integrator *)it)->stats;
    snprintf(buffer, size,
             "%ld steps, %ld explicit + %ld implicit RHS evaluations, %ld error-test failures, %ld nonlinear "
             "and %ld linear iterations",
             st->steps, st->rhs_explicit, st->rhs_implicit, st->error_test_failures, st->nonlinear_iterations,
             st->linear_iterations);
    long missed = ((const arkode_integrator *)it)->budget.missed;
    size_t used = strlen(buffer);
    if (missed > 0 && used < size) /* not expected: the energy budget then lacks those steps */
        snprintf(buffer + used, size - used, "; the energy budget found not all stages of %ld steps", missed);
}

static void arkode_destroy(integrator *it)
{
    arkode_integrator *ark = (arkode_integrator *)it;
    if (!ark) return;
    if (ark->mem) {
        if (ark->imex)
            ARKStepFree(&ark->mem);
        else
            ERKStepFree(&ark->mem);
    }
    if (ark->ls) SUNLinSolFree(ark->ls);
    if (ark->y) N_VDestroy(ark->y);
    if (ark->ctx) SUNContext_Free(&ark->ctx);
    free(ark);
}

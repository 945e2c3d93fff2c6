/* The robot-robot contact duty (simulation.contact = "stop" or "count"; docs/model.md,
 * "Bodies and contact"): at every look each rank brings its contact ghosts up to date
 * (parallel/contact_halo.c: rebuilt when a robot moved half the skin, else refreshed),
 * rebuilds its candidate pairs with them when the halo was rebuilt
 * (swarm/contact_list.c), and evaluates the pairs' separations |q_a - q_b| - r_a - r_b
 * (model/contact.h; a pair on the owner of its smaller index only, in canonical order).
 * It keeps the smallest separation of the pairs closer than the skin (with the step and
 * the pair: ties to the earlier step, then the smaller pair), the pairs in contact and the
 * count of entries into contact (a pair counts again only after it separated). Bodies that
 * overlap at the start refuse the run (before any step); with "stop" a contact ends the
 * run as an obstacle collision does (kind robot_collision), the lowest pair (a, b) over
 * the ranks reported by its owner. Registered only with contact on: "ignore" costs
 * nothing. In 3-D (simulation.dimension = 3) the same over balls: states of 6 doubles,
 * ghosts and cells in R^3, |.| in R^3 (the choice made once a look, not per pair). */
#include "run/duties.h"

#include "model/contact.h"
#include "parallel/contact_halo.h"
#include "swarm/contact_list.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct contact_duty {
    int mode;          /* CONTACT_STOP or CONTACT_COUNT */
    double skin, cell; /* the skin; the candidate list's cell, 2 r_max + 2 skin */
    contact_halo halo;
    contact_list list;
    int n_owned;
    int dim, stride;      /* the space's dimension (2 or 3) and a robot's state's doubles (4 or 6) */
    double *owned_radius; /* n_owned: the owned robots' body radii (NULL: all halo.uniform_radius) */
    /* the candidates: owned robots (in the dynamics' states), then contact ghosts (the
     * halo's), seen in place */
    contact_points points;
    double margin;    /* for rounding in the watched pairs' bound (contact_list_watched) */
    double ghost_gap; /* the smallest gap of a pair with a ghost over the ranks (at the build) */
    /* the pairs in contact at the last look and at this one, sorted (a, b) */
    contact_pair *before, *now;
    long n_before, n_now, capacity_before, capacity_now;
    apf_index entries;      /* entries into contact on this rank */
    double min_separation;  /* the smallest separation (below the skin) on this rank */
    apf_index min_at[3];    /* its pair a, b and step */
    bool started;
    long last_ok; /* the last step looked at without a contact that stops (-1: none yet) */
    const sim *s; /* for the checkpoint section's reduction */
} contact_duty;

static const sim_hook contact_hook;

static void contact_destroy(void *state)
{
    contact_duty *c = state;
    contact_halo_destroy(&c->halo);
    contact_list_destroy(&c->list);
    free(c->owned_radius), free(c->before), free(c->now);
    free(c);
}

static bool append_contact(contact_duty *c, apf_index a, apf_index b)
{
    if (c->n_now == c->capacity_now) {
        long capacity = c->capacity_now > 0 ? 2 * c->capacity_now : 64;
        contact_pair *grown = realloc(c->now, (size_t)capacity * sizeof *grown);
        if (!grown) return false;
        c->now = grown;
        c->capacity_now = capacity;
    }
    c->now[c->n_now++] = (contact_pair){a, b};
    return true;
}

/* The candidates as they are now: the owned robots' states and the halo's ghosts. */
static void see_points(sim *s, contact_duty *c)
{
    c->points = (contact_points){.n = c->n_owned + (int)c->halo.n_ghosts,
                                 .n_owned = c->n_owned,
                                 .owned_q = s->dyn.states + (size_t)c->stride * (size_t)s->pt.offset,
                                 .owned_r = c->owned_radius,
                                 .uniform_r = c->halo.uniform_radius,
                                 .owned_index = s->pt.global + s->pt.offset,
                                 .owned_stride = c->stride,
                                 .ghost_q = c->halo.ghost_q,
                                 .ghost_r = c->halo.ghost_r,
                                 .ghost_index = c->halo.ghost_index,
                                 .ghost_stride = c->dim,
                                 .dim = c->dim};
}

/* The halo and (after a halo build) the list, for the states of this look; the pairs
 * that need a look now into *watched. Returns true, or false on every rank when one ran
 * out of memory.
 *
 * Why no contact is missed: between builds no robot moved farther than moved (the halo's,
 * the largest over the ranks), so a pair's separation now is at least its gap at the build
 * minus 2 moved (the triangle inequality on both centres). A pair with gap >= skin + 2 moved
 * (+ a margin far above the rounding of the gaps, moved and the separations, all computed
 * from the same stored positions) is therefore at least the skin apart now, neither in
 * contact nor a candidate for the smallest separation below the skin: the list is sorted by
 * gap, and only its first pairs, below that bound, are evaluated (every look; at a build,
 * moved = 0: the pairs below the skin). Every pair below the skin now is in the list (its
 * gap < 2 skin: contact_list.h). The ghosts' positions are refreshed only when a pair with a
 * ghost is among them (the smallest such gap over the ranks, taken at the build, against
 * the same bound: every rank decides alike, and the refresh is collective); the others'
 * separations need no ghost position. tests/contact/headon.cfg brings a pair into contact
 * between two builds: with the bound weakened (moved for skin + 2 moved) its first contact
 * is found late and check_contact.py fails; with the ghosts never refreshed the spread grid
 * (grid_contract.cfg, 2 and 3 ranks) counts wrong. */
static bool search(sim *s, contact_duty *c, long *watched)
{
    const double *owned = s->dyn.states + (size_t)c->stride * (size_t)s->pt.offset;
    const apf_index *global = s->pt.global + s->pt.offset;
    bool ok = true;
    *watched = 0;
    if (contact_halo_due(&c->halo, owned, c->stride, !c->started)) {
        ok = contact_halo_build(&c->halo, owned, c->stride, global, c->owned_radius) == 0;
        c->started = true;
        if (ok) {
            see_points(s, c);
            ok = c->n_owned + c->halo.n_ghosts <= INT32_MAX && /* a rank's robots: int (params.h) */
                 contact_list_build(&c->list, &c->points, 2 * c->skin, c->cell) == 0;
        }
        if (!exchange_all_ok(s->comm, ok)) return false;
        c->ghost_gap = c->halo.size > 1 ? exchange_min(s->comm, c->list.ghost_gap) : c->list.ghost_gap;
    } else if (c->ghost_gap < c->skin + 2 * c->halo.moved + c->margin) {
        if (contact_halo_refresh(&c->halo, owned, c->stride) != 0) return false; /* on every rank */
    }
    see_points(s, c);
    *watched = contact_list_watched(&c->list, c->skin, c->halo.moved, c->margin);
    return true;
}

/* The watched pairs' separations at step into the smallest and the contacts, in the plane
 * or (space, a constant at each call: one loop each) in R^3. Returns false when out of
 * memory (on this rank). */
static inline bool evaluate_pairs(contact_duty *c, long watched, long step, const bool space)
{
    const contact_points *p = &c->points;
    for (long k = 0; k < watched; ++k) {
        int u = c->list.pair[k][0], v = c->list.pair[k][1];
        const double *qu = contact_points_q(p, u), *qv = contact_points_q(p, v);
        double separation = space ? contact_separation_3d(qu, contact_points_r(p, u), qv, contact_points_r(p, v))
                                  : contact_separation(qu, contact_points_r(p, u), qv, contact_points_r(p, v));
        if (!(separation < c->skin)) continue;
        apf_index a = contact_points_index(p, u), b = contact_points_index(p, v);
        if (separation < c->min_separation ||
            (separation == c->min_separation && c->min_at[2] == step && contact_pair_before(a, b, c->min_at[0], c->min_at[1]))) {
            c->min_separation = separation;
            c->min_at[0] = a, c->min_at[1] = b, c->min_at[2] = step;
        }
        if (separation < 0 && !append_contact(c, a, b)) return false;
    }
    return true;
}

/* The watched pairs' separations at step: the smallest, the contacts and their entries
 * (not on a restart's first look, whose contacts the checkpoint counted). Returns false
 * when out of memory (on this rank). */
static bool evaluate(contact_duty *c, long watched, long step, bool count_entries)
{
    contact_pair *swap = c->before;
    long swap_capacity = c->capacity_before;
    c->before = c->now, c->n_before = c->n_now, c->capacity_before = c->capacity_now;
    c->now = swap, c->n_now = 0, c->capacity_now = swap_capacity;
    bool ok = c->dim == 3 ? evaluate_pairs(c, watched, step, true) : evaluate_pairs(c, watched, step, false);
    if (!ok) return false;
    contact_pairs_sort(c->now, c->n_now);
    if (count_entries) c->entries += contact_entries(c->before, c->n_before, c->now, c->n_now);
    return true;
}

/* The lowest pair in contact over the ranks, (n_robots, n_robots) if none (collective). */
static contact_pair lowest_contact(const sim *s, const contact_duty *c)
{
    const apf_index none = s->params.n_robots;
    contact_pair lowest = {exchange_min_long(s->comm, c->n_now > 0 ? c->now[0].a : none), none};
    if (lowest.a < none) lowest.b = exchange_min_long(s->comm, c->n_now > 0 && c->now[0].a == lowest.a ? c->now[0].b : none);
    return lowest;
}

/* A candidate's number on this rank, or -1. */
static int candidate_of(const contact_duty *c, apf_index robot)
{
    for (int k = 0; k < c->points.n; ++k)
        if (contact_points_index(&c->points, k) == robot) return k;
    return -1;
}

/* A body's centre for a message: (x, y), or (x, y, z) in 3-D. */
static void format_centre(char *out, size_t size, const double *q, bool space)
{
    if (space)
        snprintf(out, size, "(%.10g, %.10g, %.10g)", q[0], q[1], q[2]);
    else
        snprintf(out, size, "(%.10g, %.10g)", q[0], q[1]);
}

/* The failure's message, by the owner of pair.a (which holds b as owned or ghost). */
static void report_contact(sim *s, const contact_duty *c, contact_pair pair, long step)
{
    if (!partition_owns(&s->pt, pair.a)) return;
    const apf_params *p = &s->params;
    int u = candidate_of(c, pair.a), v = candidate_of(c, pair.b);
    if (u < 0 || v < 0) return; /* cannot happen: the pair was found here */
    const contact_points *pts = &c->points;
    const double *qa = contact_points_q(pts, u), *qb = contact_points_q(pts, v);
    const double ra = contact_points_r(pts, u), rb = contact_points_r(pts, v);
    const bool space = c->dim == 3;
    double separation = space ? contact_separation_3d(qa, ra, qb, rb) : contact_separation(qa, ra, qb, rb);
    char where_a[96], where_b[96];
    format_centre(where_a, sizeof where_a, qa, space);
    format_centre(where_b, sizeof where_b, qb, space);
    char name_a[APF_NAME_MAX], name_b[APF_NAME_MAX], buffer[APF_NAME_MAX];
    const char *a = params_robot_name(p, pair.a, buffer);
    snprintf(name_a, sizeof name_a, "%s", a ? a : "?");
    const char *b = params_robot_name(p, pair.b, buffer);
    if (b)
        snprintf(name_b, sizeof name_b, "%s", b);
    else /* a spread file layout: the name is on b's owner */
        snprintf(name_b, sizeof name_b, "#%" PRId64, pair.b);
    double t = params_time(p, step);
    if (step == 0 && !s->restarting)
        sim_fail(s, APF_FAIL_CONFIG,
                 "robots %s and %s overlap at the start: positions %s and %s, distance "
                 "%.10g < body radii %g + %g: expected bodies apart (simulation.contact = \"%s\")",
                 name_a, name_b, where_a, where_b, separation + ra + rb, ra, rb,
                 c->mode == CONTACT_STOP ? "stop" : "count");
    else
        sim_fail(s, APF_FAIL_ROBOT_COLLISION,
                 "robots %s and %s collided (bodies of radii %g and %g, separation %.10g) at t = %.10g (step %ld of "
                 "%ld), positions %s and %s",
                 name_a, name_b, ra, rb, separation, t, step, p->steps, where_a, where_b);
    fprintf(diagnostics_stream(), "apfsim: error: %s\n", s->end.reason);
    fflush(diagnostics_stream());
}

static int contact_call(sim *s, void *state, sim_point point, long step)
{
    (void)point;
    contact_duty *c = state;
    timers_start(&s->time, TIMER_CHECK);
    long watched = 0;
    bool ok = search(s, c, &watched);
    ok = exchange_all_ok(s->comm, ok && evaluate(c, watched, step, !s->repeating_look));
    timers_stop(&s->time, TIMER_CHECK);
    if (!ok) {
        if (s->rank == 0) fprintf(diagnostics_stream(), "apfsim: error: contact search: out of memory\n");
        sim_fail(s, APF_FAIL_OTHER, "contact search: out of memory");
        return 1;
    }
    bool at_start = step == 0 && !s->restarting;
    contact_pair lowest = {s->params.n_robots, s->params.n_robots};
    if (c->mode == CONTACT_STOP || at_start) lowest = lowest_contact(s, c);
    if (lowest.a == s->params.n_robots) {
        c->last_ok = step;
        return 0;
    }
    /* as for an obstacle: the last step checked without a problem is the one before */
    s->steps_done = c->last_ok >= 0 ? c->last_ok : s->start_step;
    report_contact(s, c, lowest, step);
    return 1;
}

static const sim_hook contact_hook = {
    .name = "contact",
    .points = SIM_POINT(SIM_AT_STEP),
    .call = contact_call,
    .destroy = contact_destroy,
};

void duty_contact_figures(const sim *s, contact_figures *figures)
{
    const contact_duty *c = hooks_state_of(&s->hooks, &contact_hook);
    *figures = (contact_figures){.on = c != NULL, .min_separation = HUGE_VAL, .min_separation_at = {-1, -1, -1}};
    if (!c) return; /* the same on every rank: registered on all or none */
    figures->mode = c->mode;
    figures->contacts = exchange_sum_index(s->comm, c->entries);
    double smallest = exchange_min(s->comm, c->min_separation);
    figures->min_separation = smallest;
    if (!(smallest < HUGE_VAL)) return;
    /* ties: the earliest step, then the smallest pair, whatever the ranks */
    const apf_index none = INT64_MAX;
    bool mine = c->min_separation == smallest;
    apf_index step = exchange_min_long(s->comm, mine ? c->min_at[2] : none);
    mine = mine && c->min_at[2] == step;
    apf_index a = exchange_min_long(s->comm, mine ? c->min_at[0] : none);
    mine = mine && c->min_at[0] == a;
    apf_index b = exchange_min_long(s->comm, mine ? c->min_at[1] : none);
    figures->min_separation_at[0] = a, figures->min_separation_at[1] = b, figures->min_separation_at[2] = step;
}

/* The checkpoint section "contact": the entries and the smallest separation with its pair
 * and step, combined over the ranks (its pack reduces: every rank packs). A restart's
 * first look repeats the checkpoint's step: its contacts are not counted again. */
enum { CONTACT_WORDS = 5 };

static void contact_pack(void *owner, unsigned char *out)
{
    const contact_duty *c = owner;
    contact_figures f;
    duty_contact_figures(c->s, &f);
    checkpoint_put_long(out, 0, f.contacts);
    checkpoint_put_double(out, 1, f.min_separation);
    for (int k = 0; k < 3; ++k)
        checkpoint_put_long(out, 2 + k, f.min_separation_at[k]);
}

/* Rank 0 takes the run's figures so far; the other ranks add theirs from the restart on. */
static int contact_unpack(void *owner, const checkpoint_data *data, int rank, int ranks, diagnostics *diag)
{
    (void)ranks, (void)diag;
    if (rank != 0) return 0;
    contact_duty *c = owner;
    c->entries = checkpoint_get_long(data->bytes, 0);
    c->min_separation = checkpoint_get_double(data->bytes, 1);
    for (int k = 0; k < 3; ++k)
        c->min_at[k] = checkpoint_get_long(data->bytes, 2 + k);
    return 0;
}

static const checkpoint_section contact_section = {
    .name = "contact", .size = 8 * CONTACT_WORDS, .pack = contact_pack, .unpack = contact_unpack};

int duty_contact_register(sim *s)
{
    const apf_params *p = &s->params;
    contact_duty *c = calloc(1, sizeof *c);
    if (!c) return -1;
    c->mode = params_contact_mode(p);
    c->skin = params_contact_skin(p);
    double r_max = params_body_radius_max(p);
    c->cell = 2 * r_max + 2 * c->skin;
    c->margin = 1e-9 * c->cell; /* the listed pairs' centres are less than 2 cells apart */
    c->n_owned = s->pt.n_owned;
    c->dim = s->dyn.dimension == 3 ? 3 : 2;
    c->stride = s->dyn.dimension == 3 ? s->dyn.stride : STATE_PER_ROBOT;
    c->min_separation = HUGE_VAL;
    c->min_at[0] = c->min_at[1] = c->min_at[2] = -1;
    c->last_ok = -1;
    /* the radii: one for all (a layout: no array), else each owned robot's */
    double uniform = 0;
    bool one_radius = params_uniform_radius(p, &uniform);
    c->owned_radius = one_radius ? NULL : malloc((size_t)(c->n_owned > 0 ? c->n_owned : 1) * sizeof *c->owned_radius);
    int status = one_radius || c->owned_radius ? contact_halo_init_space(&c->halo, s->comm, c->n_owned, c->cell, c->skin / 2, c->dim, c->dim) : -1;
    c->halo.uniform_radius = uniform;
    for (int l = 0; status == 0 && !one_radius && l < c->n_owned; ++l)
        c->owned_radius[l] = params_robot_radius(p, s->pt.global[s->pt.offset + l]);
    c->s = s;
    if (status == 0) status = sim_add_hook(s, &contact_hook, c);
    if (status != 0) {
        contact_destroy(c);
        return status;
    }
    diagnostics diag; /* a restart's figures so far (the same message on every rank) */
    diagnostics_init(&diag);
    status = sim_add_section(s, &contact_section, c, &diag);
    if (status != 0 && s->rank == 0) diagnostics_print(&diag, diagnostics_stream());
    diagnostics_destroy(&diag);
    return status;
}

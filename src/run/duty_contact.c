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
 * nothing. */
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
    double *owned_radius; /* n_owned: the owned robots' body radii */
    /* the candidates: owned robots, then contact ghosts (capacity: of the arrays) */
    int n_candidates, capacity;
    apf_index *index;
    double *q, *r;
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
    free(c->owned_radius), free(c->index), free(c->q), free(c->r), free(c->before), free(c->now);
    free(c);
}

/* The candidates' arrays for n robots. */
static bool reserve_candidates(contact_duty *c, int n)
{
    if (n <= c->capacity) return true;
    int capacity = n > 2 * c->capacity ? n : 2 * c->capacity;
    apf_index *index = realloc(c->index, (size_t)capacity * sizeof *index);
    if (index) c->index = index;
    double *q = realloc(c->q, 2 * (size_t)capacity * sizeof *q);
    if (q) c->q = q;
    double *r = realloc(c->r, (size_t)capacity * sizeof *r);
    if (r) c->r = r;
    if (!index || !q || !r) return false;
    c->capacity = capacity;
    return true;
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

/* The halo, the candidates and (after a halo build) the list, for the states of this
 * look. Returns true, or false on every rank when one ran out of memory. */
static bool search(sim *s, contact_duty *c)
{
    const double *owned = s->dyn.states + STATE_PER_ROBOT * (size_t)s->pt.offset;
    const apf_index *global = s->pt.global + s->pt.offset;
    bool rebuilt = false;
    if (contact_halo_update(&c->halo, owned, STATE_PER_ROBOT, global, c->owned_radius, !c->started, &rebuilt) != 0)
        return false;
    c->started = true;
    long n = c->n_owned + c->halo.n_ghosts;
    bool ok = n <= INT32_MAX && reserve_candidates(c, (int)n); /* a rank's robots: int (params.h) */
    if (ok) {
        c->n_candidates = (int)n;
        for (int l = 0; l < c->n_owned; ++l) {
            c->q[2 * l] = owned[STATE_PER_ROBOT * (size_t)l];
            c->q[2 * l + 1] = owned[STATE_PER_ROBOT * (size_t)l + 1];
        }
        const long ghosts = c->halo.n_ghosts; /* none on one rank: no ghost arrays */
        if (ghosts > 0) memcpy(c->q + 2 * c->n_owned, c->halo.ghost_q, 2 * (size_t)ghosts * sizeof *c->q);
        if (rebuilt) {
            if (c->n_owned > 0) {
                memcpy(c->index, global, (size_t)c->n_owned * sizeof *c->index);
                memcpy(c->r, c->owned_radius, (size_t)c->n_owned * sizeof *c->r);
            }
            if (ghosts > 0) {
                memcpy(c->index + c->n_owned, c->halo.ghost_index, (size_t)ghosts * sizeof *c->index);
                memcpy(c->r + c->n_owned, c->halo.ghost_r, (size_t)ghosts * sizeof *c->r);
            }
            ok = contact_list_build(&c->list, c->n_candidates, c->n_owned, c->index, c->q, c->r, 2 * c->skin,
                                    c->cell) == 0;
        }
    }
    return exchange_all_ok(s->comm, ok);
}

/* The listed pairs' separations at step: the smallest, the contacts and their entries
 * (not on a restart's first look, whose contacts the checkpoint counted). Returns false
 * when out of memory (on this rank). */
static bool evaluate(contact_duty *c, long step, bool count_entries)
{
    contact_pair *swap = c->before;
    long swap_capacity = c->capacity_before;
    c->before = c->now, c->n_before = c->n_now, c->capacity_before = c->capacity_now;
    c->now = swap, c->n_now = 0, c->capacity_now = swap_capacity;
    for (long k = 0; k < c->list.n_pairs; ++k) {
        int u = c->list.pair[k][0], v = c->list.pair[k][1];
        double separation = contact_separation(c->q + 2 * u, c->r[u], c->q + 2 * v, c->r[v]);
        if (!(separation < c->skin)) continue;
        apf_index a = c->index[u], b = c->index[v];
        if (separation < c->min_separation ||
            (separation == c->min_separation && c->min_at[2] == step && contact_pair_before(a, b, c->min_at[0], c->min_at[1]))) {
            c->min_separation = separation;
            c->min_at[0] = a, c->min_at[1] = b, c->min_at[2] = step;
        }
        if (separation < 0 && !append_contact(c, a, b)) return false;
    }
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
    for (int k = 0; k < c->n_candidates; ++k)
        if (c->index[k] == robot) return k;
    return -1;
}

/* The failure's message, by the owner of pair.a (which holds b as owned or ghost). */
static void report_contact(sim *s, const contact_duty *c, contact_pair pair, long step)
{
    if (!partition_owns(&s->pt, pair.a)) return;
    const apf_params *p = &s->params;
    int u = candidate_of(c, pair.a), v = candidate_of(c, pair.b);
    if (u < 0 || v < 0) return; /* cannot happen: the pair was found here */
    double separation = contact_separation(c->q + 2 * u, c->r[u], c->q + 2 * v, c->r[v]);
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
                 "robots %s and %s overlap at the start: positions (%.10g, %.10g) and (%.10g, %.10g), distance "
                 "%.10g < body radii %g + %g: expected bodies apart (simulation.contact = \"%s\")",
                 name_a, name_b, c->q[2 * u], c->q[2 * u + 1], c->q[2 * v], c->q[2 * v + 1],
                 separation + c->r[u] + c->r[v], c->r[u], c->r[v], c->mode == CONTACT_STOP ? "stop" : "count");
    else
        sim_fail(s, APF_FAIL_ROBOT_COLLISION,
                 "robots %s and %s collided (bodies of radii %g and %g, separation %.10g) at t = %.10g (step %ld of "
                 "%ld), positions (%.10g, %.10g) and (%.10g, %.10g)",
                 name_a, name_b, c->r[u], c->r[v], separation, t, step, p->steps, c->q[2 * u], c->q[2 * u + 1],
                 c->q[2 * v], c->q[2 * v + 1]);
    fprintf(diagnostics_stream(), "apfsim: error: %s\n", s->end.reason);
    fflush(diagnostics_stream());
}

static int contact_call(sim *s, void *state, sim_point point, long step)
{
    (void)point;
    contact_duty *c = state;
    timers_start(&s->time, TIMER_CHECK);
    bool ok = search(s, c);
    ok = exchange_all_ok(s->comm, ok && evaluate(c, step, !s->repeating_look));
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
    c->n_owned = s->pt.n_owned;
    c->min_separation = HUGE_VAL;
    c->min_at[0] = c->min_at[1] = c->min_at[2] = -1;
    c->last_ok = -1;
    c->owned_radius = malloc((size_t)(c->n_owned > 0 ? c->n_owned : 1) * sizeof *c->owned_radius);
    int status = c->owned_radius ? contact_halo_init(&c->halo, s->comm, c->n_owned, c->cell, c->skin / 2) : -1;
    for (int l = 0; status == 0 && l < c->n_owned; ++l)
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

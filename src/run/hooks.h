/* The time loop's hooks, in the manner of LAMMPS' Modify and its fixes: a per-step duty
 * (checks, output, energy budget, stop agreement, checkpoints, progress, summary) is a
 * small module with its own state that names the points of the loop it must be called at;
 * the loop calls the duties registered for each point, in registration order, and names
 * none of them. A new duty is a new file and one registration line (duties_add_standard
 * in duties.c, or sim_add_hook by a program that drives runs, e.g. an ensemble); what it
 * keeps across a restart is its own checkpoint section (sim_add_section in sim.h).
 *
 * The points, in the order the run meets them at step n (t_n = t_start + n h):
 *   SIM_AT_OPEN         once, in sim_build, after the output directory is prepared and the
 *                       output's files are open: a duty opens files of its own (and adds the
 *                       checkpoint section that continues them); a failure's message is
 *                       printed by the rank that found it, and sim_build fails on every rank
 *   SIM_AT_START        once, before the first look (n: the first step, 0 or a restart's)
 *   SIM_AT_STEP         every look: the states at step n, shared on every rank
 *   SIM_AT_ROW          on output rows (every output_every steps, t_start and t_end)
 *   SIM_AT_AGREE        every few looks: the ranks' stop agreement
 *   SIM_BEFORE_ADVANCE  every look but the last: step n's duties are done
 *   SIM_AFTER_ADVANCE   after the integrator's advance from step n (also a failed one)
 *   SIM_AT_END          after the loop: files closed
 *   SIM_AT_FINISH       the run's status and reason are settled on every rank: the summary */
#ifndef APFSIM_HOOKS_H
#define APFSIM_HOOKS_H

struct sim;

typedef enum sim_point {
    SIM_AT_OPEN,
    SIM_AT_START,
    SIM_AT_STEP,
    SIM_AT_ROW,
    SIM_AT_AGREE,
    SIM_BEFORE_ADVANCE,
    SIM_AFTER_ADVANCE,
    SIM_AT_END,
    SIM_AT_FINISH,
    SIM_POINTS
} sim_point;

#define SIM_POINT(p) (1u << (p))

typedef struct sim_hook {
    const char *name;
    unsigned points; /* SIM_POINT(p) | ... : where it is called */
    /* Returns 0 to go on, or the run's exit status to stop it (1: a failure, whose message
     * the hook printed on the rank that found it and left in s->end there, sim_fail;
     * 128 + N: a clean stop). Collective where it must be: every rank returns the same. */
    int (*call)(struct sim *s, void *state, sim_point point, long step);
    /* Puts its files' kept rows on the disk, before a checkpoint (NULL: keeps none).
     * Returns 0, or -1 on a failure (its message comes with write_error). */
    int (*flush)(struct sim *s, void *state);
    /* The first write failure of its files on this rank, or NULL (NULL: writes nothing). */
    const char *(*write_error)(const struct sim *s, void *state);
    void (*destroy)(void *state); /* frees state (NULL: nothing to free) */
} sim_hook;

enum { SIM_HOOKS_MAX = 16 };

typedef struct sim_hooks {
    int count;
    const sim_hook *hook[SIM_HOOKS_MAX];
    void *state[SIM_HOOKS_MAX];
} sim_hooks;

/* Appends hook with its state (owned by the list when hook->destroy is set). Returns 0,
 * or -1 when the list is full. */
int hooks_add(sim_hooks *hooks, const sim_hook *hook, void *state);
/* Calls the hooks of point in order; stops at the first that returns non-zero and
 * returns that status (0: all went on). */
int hooks_call(sim_hooks *hooks, struct sim *s, sim_point point, long step);
/* Every hook's flush, in order. Returns 0, or -1 when one failed on this rank. */
int hooks_flush(sim_hooks *hooks, struct sim *s);
/* The first write failure on this rank over the hooks, in order, or NULL. */
const char *hooks_write_error(const sim_hooks *hooks, const struct sim *s);
/* The state hook was added with (the first time), or NULL: how a duty finds its own. */
void *hooks_state_of(const sim_hooks *hooks, const sim_hook *hook);
void hooks_destroy(sim_hooks *hooks);

#endif

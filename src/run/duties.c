/* The standard duties of a run, in the order they run at each point (see duties.h). */
#include "run/duties.h"

int duties_add_standard(sim *s)
{
    int status = duty_checks_register(s);
    if (status == 0 && params_contact_mode(&s->params) != CONTACT_IGNORE) status = duty_contact_register(s);
    if (status == 0 && s->dyn.filter) status = duty_safety_register(s);
    if (status == 0) status = duty_output_register(s);
    if (status == 0 && s->params.diagnostics) status = duty_budget_register(s);
    if (status == 0) status = duty_stop_register(s);
    if (status == 0 && s->params.checkpoint_every > 0) status = duty_checkpoint_register(s);
    if (status == 0 && s->rank == 0 && !s->options.quiet) status = duty_progress_register(s);
    if (status == 0) status = duty_summary_register(s);
    /* collective: a rank out of memory stops every rank */
    return exchange_all_ok(s->comm, status == 0) ? 0 : -1;
}

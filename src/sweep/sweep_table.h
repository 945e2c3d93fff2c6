/* The results of a sweep (docs/output.md, "sweep.csv" and "sweep.json"): one row per member,
 * kept on rank 0. DIR/sweep.csv holds the rows in member order: during the sweep the
 * completed prefix (a row is appended, in one write, when every member before it is done);
 * rows that complete out of order are appended to DIR/sweep.pending.csv as they come. At the
 * end, or at a clean stop, sweep.csv is replaced whole by every completed row in member
 * order (gaps where members are missing after a stop) and sweep.pending.csv removed.
 * --resume reads both. No MPI. */
#ifndef APFSIM_SWEEP_TABLE_H
#define APFSIM_SWEEP_TABLE_H

#include "io/failure.h"
#include "sweep/sweep_file.h"

#include <stdbool.h>
#include <stdio.h>

/* A member's status is its run's failure kind (io/failure.h), named as summary.json
 * names it: any kind but APF_STOP_SIGNAL (members run on through a signal; the sweep
 * stops between them). */

enum { SWEEP_REASON_MAX = 1024 };

/* One member's outcome: what a group sends to rank 0 (plain bytes: the ranks of one job
 * share one machine type). Numbers not known are NaN (written as empty fields). */
typedef struct sweep_result {
    long member;
    int status; /* apf_failure */
    int arrived;
    int signal_number; /* a leader's request: the signal its rank received, or 0 */
    long steps;
    double t, final_distance, t_arrival, max_formation_error, min_obstacle_clearance, min_workspace_clearance;
    double min_robot_separation; /* the contact duty's (NaN: contact off, or no pair within the skin) */
    apf_index saturated_stages; /* robot-stages where the actuator limit bound (0: none or no limit) */
    double wall_s;
    /* the safety filter's ledger (NaN: the filter off), after wall_s in the table */
    double safety_filtered_stages, safety_saturated_stages, safety_infeasible_stages, safety_min_h;
    char reason[SWEEP_REASON_MAX];
} sweep_result;

typedef struct sweep_table {
    const sweep_spec *spec;
    char dir[APF_PATH_MAX];
    char **lines;  /* per member: its row (with its newline), or NULL; owned */
    int *status;   /* per member: apf_failure, or -1 */
    long done;     /* rows held */
    long counts[APF_FAILURE_COUNT];
    long prefix;   /* rows [0, prefix) are in sweep.csv */
    FILE *csv, *pending;
    bool failed;   /* a write failed (error says which) */
    char error[APF_PATH_MAX + 256];
} sweep_table;

/* The header line of sweep.csv (with its newline) into buffer. */
void sweep_table_header(const sweep_spec *spec, char *buffer, size_t size);
/* member's row of result (with its newline) into a new string, or NULL (out of memory). */
char *sweep_table_format(const sweep_spec *spec, const sweep_result *result);

int sweep_table_init(sweep_table *table, const sweep_spec *spec, const char *dir);
/* --resume: the rows of DIR/sweep.csv and DIR/sweep.pending.csv (a last line without its
 * newline is a cut row and ignored). Returns 0, or -1 with the problem in diag (no table,
 * another sweep's table: a header or a member's values that differ). */
int sweep_table_resume(sweep_table *table, diagnostics *diag);
/* Opens sweep.csv for the rows to come: written whole (header and the rows held), then
 * appended to. Returns 0, or -1 with the problem in diag. */
int sweep_table_open(sweep_table *table, diagnostics *diag);
/* Takes a row (owned by the table from now) of member; appends it to sweep.csv if it
 * extends the prefix (and the rows it unblocks), else to sweep.pending.csv. */
void sweep_table_add(sweep_table *table, long member, int status, char *line);
/* The end or a clean stop: sweep.csv replaced by every row held, sweep.pending.csv removed.
 * Returns 0, or -1 (error holds why). */
int sweep_table_close(sweep_table *table);
void sweep_table_destroy(sweep_table *table);

/* What sweep.json says besides the rows. */
typedef struct sweep_summary {
    const char *version, *config_path, *sweep_path;
    const char *const *base_sets;
    int n_base_sets;
    int ranks, groups;
    double wall_s;       /* this invocation's */
    long members_run;    /* by this invocation (a resume: the missing ones) */
    int exit_status;     /* 0, or 128 + signal */
    const char *stopped; /* NULL, or "interrupted by SIGINT" */
} sweep_summary;

/* DIR/sweep.json, replaced whole. Returns 0, or -1 (error in table->error). */
int sweep_table_write_json(sweep_table *table, const sweep_summary *summary);

#endif

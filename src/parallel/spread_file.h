/* A spread file layout: each rank reads its part of the file and the names are checked
 * (before spread_build), the rest of a row (velocity, mass, name) goes from the rank that
 * read it to the robot's owner, and the ghosts' names and masses come from their owners. */
#ifndef APFSIM_SPREAD_FILE_H
#define APFSIM_SPREAD_FILE_H

#include "parallel/spread_record.h"

/* A spread file layout's rows read by this rank: the file's robots first .. first +
 * count - 1, in file order (their names, lines, velocities and masses). */
typedef struct spread_file {
    bool read; /* spread_read_file succeeded (params->n_robots is the count) */
    apf_robot *robot;
    apf_robot_z *robot_z; /* a 3-D file's z and vz, in step with robot (NULL in the plane) */
    long count;
    apf_index first;
} spread_file;

/* A spread file layout (params_names_on_owners): rank r reads bytes [r S / P, (r + 1) S / P)
 * of the file cut at line ends (and line 1, the header), never the whole file; the first
 * line and robot of its part are exclusive scans of the ranks' '\n's and rows, the count
 * (params->n_robots) their sum. Bad rows give the whole-file reader's messages (file:line)
 * on the rank that read them; each name goes to the rank its hash picks, which reports
 * duplicates ("PATH:LINE: duplicate robot name ..."); nearest's k is checked against the
 * count. params->layout.path becomes absolute (run.cfg). Collective. Returns as
 * spread_build (rows empty unless SPREAD_OK). */
int spread_read_file(const apf_comm *comm, apf_params *params, spread_file *rows, diagnostics *diag);
void spread_file_destroy(spread_file *rows);

/* The owned robots' velocities (2 each, 3 in 3-D, in owned order, into velocity), names and masses
 * (params->owned) from the ranks that read their rows: the owners ask by index (the
 * readers' blocks are known from their first indices), the readers answer in the order
 * asked. owned: n_owned records in index order. Collective. Returns 0 or -1 on every rank. */
int spread_take_file_rows(const apf_comm *comm, apf_params *p, const spread_file *rows, const robot_record *owned,
                          long n_owned, double *velocity);

/* The ghosts' names and masses, from their owners through pt's ghost plan (the edges' rows
 * of edges.dat name both ends): params->owned then holds every robot this rank holds, by
 * global index. Collective. Returns 0 or -1 on every rank. */
int spread_add_ghost_names(const apf_comm *comm, apf_params *p, const partition *pt);

#endif

/* A spread file layout: each rank's part of the file, the rows' rest to the owners and the
 * ghosts' names (see spread_file.h). */
#include "parallel/spread_file.h"

#include "base/util.h"
#include "swarm/layout.h"

#include <inttypes.h>
#include <stdlib.h>
#include <string.h>

/* Byte rank * size / ranks, without overflow. */
static long share_at(long size, int ranks, int rank)
{
    return size / ranks * rank + size % ranks * rank / ranks;
}

/* A robot name on its way to the rank its hash picks (the duplicate check). */
typedef struct name_record {
    char name[APF_NAME_MAX];
    int line;
} name_record;

/* Each name to the rank its hash picks (its high half: the low half places it in that
 * rank's table), which reports every robot after the first of a name as the whole-swarm
 * check does ("PATH:LINE: duplicate robot name ..."), up to 20, in file order. Collective. */
static int check_duplicates(const apf_comm *comm, const apf_params *p, const spread_file *rows, diagnostics *diag)
{
    int size = exchange_size(comm);
    long *counts = apf_calloc(2 * (size_t)size, sizeof *counts), *at = apf_calloc((size_t)size, sizeof *at);
    name_record *send = apf_calloc((size_t)rows->count, sizeof *send), *recv = NULL;
    int *dest = apf_calloc((size_t)rows->count, sizeof *dest);
    long received = -1;
    if (exchange_all_ok(comm, counts && at && send && dest)) {
        for (long k = 0; k < rows->count; ++k)
            counts[dest[k] = (int)((params_name_hash(rows->robot[k].name) >> 32) % (uint64_t)size)]++;
        for (int r = 1; r < size; ++r)
            at[r] = at[r - 1] + counts[r - 1];
        for (long k = 0; k < rows->count; ++k) {
            name_record *record = &send[at[dest[k]]++];
            memcpy(record->name, rows->robot[k].name, sizeof record->name);
            record->line = rows->robot[k].line;
        }
        received = exchange_records(comm, send, counts, sizeof *send, (void **)&recv, counts + size);
    }
    free(counts), free(at), free(send), free(dest);
    if (received < 0) {
        diagnostics_add(diag, "out of memory checking the names of the %" PRId64 " robots", p->n_robots);
        return SPREAD_FAILED; /* on every rank: the lowest reports */
    }
    /* the records came in source-rank order, each source's in its order: file order. A
     * table of the names seen (open addressing): a name seen before is a duplicate of its
     * first robot, as the whole-swarm check reports it */
    size_t capacity = 16;
    while (capacity < 2 * (size_t)received)
        capacity *= 2;
    long *slot = calloc(capacity, sizeof *slot), duplicates = 0; /* record + 1, 0: empty */
    if (!slot) diagnostics_add(diag, "out of memory checking the names of the %" PRId64 " robots", p->n_robots);
    for (long t = 0; slot && t < received; ++t)
        for (size_t at_slot = params_name_hash(recv[t].name) & (capacity - 1);; at_slot = (at_slot + 1) & (capacity - 1)) {
            if (slot[at_slot] == 0) {
                slot[at_slot] = t + 1;
                break;
            }
            const name_record *first = &recv[slot[at_slot] - 1];
            if (strcmp(first->name, recv[t].name) != 0) continue;
            if (++duplicates <= 20)
                diagnostics_add_at(diag, p->config_path, p->layout.head.line, "robots.path",
                                   "%s:%d: duplicate robot name \"%s\" (also line %d)", p->layout.path,
                                   recv[t].line, recv[t].name, first->line);
            break;
        }
    bool ok = slot && duplicates == 0;
    free(slot);
    free(recv);
    return spread_settle(comm, ok);
}

void spread_file_destroy(spread_file *rows)
{
    free(rows->robot);
    free(rows->robot_z);
    memset(rows, 0, sizeof *rows);
}

int spread_read_file(const apf_comm *comm, apf_params *p, spread_file *rows, diagnostics *diag)
{
    memset(rows, 0, sizeof *rows);
    const char *source = p->config_path;
    int size = exchange_size(comm), rank = exchange_rank(comm);
    layout_csv csv;
    bool opened = layout_csv_open(p, source, &csv, diag) == 0; /* line 1: every rank */
    int status = spread_settle(comm, opened);
    if (status != SPREAD_OK) {
        if (opened) layout_csv_close(&csv);
        return status;
    }
    /* bytes [r S / P, (r + 1) S / P) cut at line ends: each line is read by the rank whose
     * part it starts in, and the neighbours' cuts agree (the same byte, the same '\n') */
    long begin = 0, end = 0, n_rows = 0, newlines = 0;
    char *text = NULL;
    bool ok = layout_csv_line_start(&csv, p, source, share_at(csv.size, size, rank), &begin, diag) == 0 &&
              layout_csv_line_start(&csv, p, source, share_at(csv.size, size, rank + 1), &end, diag) == 0;
    if (ok) text = layout_csv_read(&csv, p, source, begin, end, diag);
    if (text) layout_csv_count(text, (size_t)(end - begin), &n_rows, &newlines);
    status = spread_settle(comm, text != NULL);
    /* the first line (the header is line 1) and robot of this part, and the whole count */
    long first_line = 2 + exchange_exscan_index(comm, newlines);
    rows->first = exchange_exscan_index(comm, n_rows);
    apf_index total = exchange_sum_index(comm, n_rows);
    long errors = 0;
    if (status == SPREAD_OK) {
        rows->robot = apf_calloc((size_t)n_rows, sizeof *rows->robot);
        if (rows->robot && p->dimension == 3 && !(rows->robot_z = apf_calloc((size_t)n_rows, sizeof *rows->robot_z))) {
            free(rows->robot);
            rows->robot = NULL;
        }
        if (rows->robot) /* a 3-D file's z, vz into robot_z (NULL in the plane) */
            errors = layout_csv_parse_3d(&csv, &p->layout, text, (size_t)(end - begin), first_line, rows->first,
                                         rows->robot, rows->robot_z, &rows->count, diag);
        else
            diagnostics_add_at(diag, source, p->layout.head.line, "robots", "out of memory (%ld rows)", n_rows);
        status = spread_settle(comm, rows->robot && errors == 0);
    }
    free(text);
    if (status == SPREAD_OK) layout_csv_absolute(p, &csv); /* for run.cfg, as the whole file's reader */
    bool counted = status != SPREAD_OK || rank != 0;
    if (status == SPREAD_OK && rank == 0) {
        p->n_robots = total; /* <= APF_ROBOTS_MAX: the parser stops past it */
        if (total == 0)
            diagnostics_add(diag, "%s: expected at least one robot after the header", csv.path);
        else
            counted = graph_check_counts(p, source, diag) == 0; /* nearest's k needs the count */
    }
    layout_csv_close(&csv);
    if (status == SPREAD_OK) status = spread_settle(comm, counted);
    if (status == SPREAD_OK) {
        p->n_robots = total;
        status = check_duplicates(comm, p, rows, diag);
    }
    if (status != SPREAD_OK) {
        spread_file_destroy(rows);
        p->n_robots = 0;
    }
    rows->read = status == SPREAD_OK;
    return status;
}

/* A file row's rest (velocity, mass, name), from the rank that read it to its owner; a 3-D
 * row's record is followed by its vz (a double: the plane's records stay as small). */
typedef struct file_robot {
    double velocity[2], mass;
    apf_index index;
    char name[APF_NAME_MAX];
} file_robot;

int spread_take_file_rows(const apf_comm *comm, apf_params *p, const spread_file *rows, const robot_record *owned,
                          long n_owned, double *velocity)
{
    int size = exchange_size(comm), d = p->dimension == 3 ? 3 : 2;
    const size_t record = sizeof(file_robot) + (d == 3 ? sizeof(double) : 0);
    double first = (double)rows->first, *firsts = apf_calloc((size_t)size, sizeof *firsts);
    long *counts = apf_calloc(2 * (size_t)size, sizeof *counts);
    apf_index *ask = apf_calloc((size_t)n_owned, sizeof *ask), *asked = NULL;
    char *answers = NULL, *reply = NULL; /* records of record bytes */
    apf_owned_robots *mine = &p->owned;
    mine->index = apf_calloc((size_t)n_owned, sizeof *mine->index);
    mine->name = apf_calloc((size_t)n_owned, sizeof *mine->name);
    mine->mass = apf_calloc((size_t)n_owned, sizeof *mine->mass);
    bool ok = exchange_all_ok(comm, firsts && counts && ask && mine->index && mine->name && mine->mass);
    long n_asked = -1, got = -1;
    if (ok) {
        exchange_allgather_doubles(comm, &first, 1, firsts); /* indices < 2^53: exact */
        for (long t = 0, reader = 0; t < n_owned; ++t) { /* owned rise in index: so do the readers */
            while (reader + 1 < size && firsts[reader + 1] <= (double)owned[t].index)
                ++reader;
            ask[t] = owned[t].index;
            counts[reader]++;
        }
        n_asked = exchange_records(comm, ask, counts, sizeof *ask, (void **)&asked, counts + size);
    }
    if (n_asked >= 0) {
        reply = apf_calloc((size_t)n_asked, record);
        for (long t = 0; reply && t < n_asked; ++t) {
            const apf_robot *robot = &rows->robot[asked[t] - rows->first];
            file_robot *row = (file_robot *)(reply + (size_t)t * record);
            *row = (file_robot){{robot->velocity[0], robot->velocity[1]}, robot->mass, asked[t], ""};
            memcpy(row->name, robot->name, sizeof row->name);
            if (d == 3) /* vz after the record */
                memcpy(reply + (size_t)t * record + sizeof *row, &rows->robot_z[asked[t] - rows->first].velocity,
                       sizeof(double));
        }
        long *back = counts + size; /* what each rank asked of this one is what it gets back */
        if (exchange_all_ok(comm, reply != NULL))
            got = exchange_records(comm, reply, back, record, (void **)&answers, counts);
    }
    ok = got == n_owned;
    for (long t = 0; ok && t < n_owned; ++t) { /* in the order asked: the owned order */
        const file_robot *row = (const file_robot *)(answers + (size_t)t * record);
        mine->index[t] = owned[t].index;
        memcpy(mine->name[t], row->name, sizeof mine->name[t]);
        mine->mass[t] = row->mass;
        velocity[d * t] = row->velocity[0];
        velocity[d * t + 1] = row->velocity[1];
        if (d == 3) memcpy(&velocity[3 * t + 2], answers + (size_t)t * record + sizeof *row, sizeof(double));
    }
    mine->count = ok ? n_owned : 0;
    free(firsts), free(counts), free(ask), free(asked), free(reply), free(answers);
    return exchange_all_ok(comm, ok) ? 0 : -1;
}

static int compare_link_robot(const void *a, const void *b)
{
    const partition_link *p = a, *q = b; /* (local, global) pairs by global */
    return (p->robot > q->robot) - (p->robot < q->robot);
}

enum { NAME_DOUBLES = APF_NAME_MAX / sizeof(double) };

int spread_add_ghost_names(const apf_comm *comm, apf_params *p, const partition *pt)
{
    apf_owned_robots *held = &p->owned;
    int per = NAME_DOUBLES + 1, n = pt->n_local;
    exchange *ex = exchange_create(comm, pt, per);
    double *values = calloc((size_t)(n > 0 ? n : 1) * (size_t)per, sizeof *values);
    apf_index *index = malloc((size_t)(n > 0 ? n : 1) * sizeof *index);
    char(*name)[APF_NAME_MAX] = malloc((size_t)(n > 0 ? n : 1) * sizeof *name);
    double *mass = malloc((size_t)(n > 0 ? n : 1) * sizeof *mass);
    bool ok = exchange_all_ok(comm, ex && values && index && name && mass);
    if (ok) {
        for (int l = 0; l < pt->n_owned; ++l) { /* owned: in held order already (by index) */
            memcpy(values + (size_t)l * (size_t)per, held->name[l], APF_NAME_MAX);
            values[(size_t)l * (size_t)per + NAME_DOUBLES] = held->mass[l];
        }
        exchange_share(ex, values, values);
        partition_link *order = malloc((size_t)(n > 0 ? n : 1) * sizeof *order);
        ok = order != NULL;
        for (int l = 0; ok && l < n; ++l)
            order[l] = (partition_link){l, pt->global[l]};
        if (ok) qsort(order, (size_t)n, sizeof *order, compare_link_robot);
        for (int k = 0; ok && k < n; ++k) { /* by global index */
            const double *v = values + (size_t)order[k].rank * (size_t)per;
            index[k] = order[k].robot;
            memcpy(name[k], v, APF_NAME_MAX);
            name[k][APF_NAME_MAX - 1] = '\0';
            mass[k] = v[NAME_DOUBLES];
        }
        free(order);
    }
    if (ok) {
        free(held->index), free(held->name), free(held->mass);
        *held = (apf_owned_robots){n, index, name, mass};
    } else {
        free(index), free(name), free(mass);
    }
    free(values);
    exchange_destroy(ex);
    return exchange_all_ok(comm, ok) ? 0 : -1;
}

/* The distributed setup of a spread swarm (see spread.h). */
#include "parallel/spread.h"

#include "config/config.h"
#include "base/util.h"
#include "swarm/graph.h"
#include "swarm/layout.h"

#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* A robot on its way to its owner: 32 bytes, the key sharing its word with the owner and
 * local index (known only once the key has done its work). */
typedef struct robot_record {
    union {
        uint64_t key; /* the Hilbert key, on the way to the owner */
        struct {
            int local; /* then its local index (-1: a candidate that is no ghost) */
            int rank;  /* and its owner */
        };
    };
    double q[2];     /* initial position */
    apf_index index; /* global index */
} robot_record;

/* A nearest pair (from -> to) for the owner of to, with from's position. */
typedef struct pair_record {
    double q[2];
    apf_index to, from;
} pair_record;

typedef struct index_count {
    apf_index index, count;
} index_count;

/* The most robots a rank may own: its arrays of owned robots, ghosts and edges are indexed
 * in int (formation_edge), with room left for the ghosts and candidates of its share. */
#define SPREAD_RANK_ROBOTS_MAX (INT_MAX / 4)


static void held_robots(spread_held *h, long change)
{
    h->robots += change;
    if (h->robots > h->robots_peak) h->robots_peak = h->robots;
}

static void held_edges(spread_held *h, long change)
{
    h->edges += change;
    if (h->edges > h->edges_peak) h->edges_peak = h->edges;
}

static int compare_curve(const void *a, const void *b)
{
    const robot_record *p = a, *q = b;
    if (p->key != q->key) return p->key < q->key ? -1 : 1;
    return (p->index > q->index) - (p->index < q->index);
}

static int compare_index(const void *a, const void *b)
{
    const robot_record *p = a, *q = b;
    return (p->index > q->index) - (p->index < q->index);
}

/* The record of global index among n sorted by index, or NULL. */
static const robot_record *find_robot(const robot_record *sorted, long n, apf_index index)
{
    long lo = 0, hi = n - 1;
    while (lo <= hi) {
        long mid = lo + (hi - lo) / 2;
        if (sorted[mid].index == index) return &sorted[mid];
        if (sorted[mid].index < index)
            lo = mid + 1;
        else
            hi = mid - 1;
    }
    return NULL;
}

/* ------------------------------------------------------------------------------------ */
/* 1. This rank's block of robots                                                        */
/* ------------------------------------------------------------------------------------ */

/* The random layout's tiles on this rank (layout.h): its own (those whose first robot is in
 * its block of indices) and the neighbours of its own held by other ranks, received colour
 * by colour. */
typedef struct tile_window {
    const layout_tiles *tiles;
    long lo, hi;    /* the tiles held: [lo, hi) */
    double **xy;    /* per tile held: its robots' positions (own: into the rank's array) */
    long *placed;   /* per tile held */
} tile_window;

static const double *window_robots_of(void *context, long t, long *count)
{
    const tile_window *w = context;
    if (t < w->lo || t >= w->hi) return NULL;
    *count = w->placed[t - w->lo];
    return w->xy[t - w->lo];
}

typedef struct tile_robot {
    double q[2];
    long tile;
} tile_robot;

static int tile_owner(const apf_params *p, const layout_tiles *tiles, long t, int size)
{
    apf_index first = tiles->first[t];
    return first < p->n_robots ? partition_block_owner(p->n_robots, size, first) : size - 1;
}

/* Sends the robots of this rank's tiles of colour color to the other ranks that hold a
 * neighbour of them, and files those received. */
static int share_tiles(const apf_comm *comm, const apf_params *p, tile_window *w, long own_lo, long own_hi, int color,
                       spread_held *held)
{
    const layout_tiles *tiles = w->tiles;
    int size = exchange_size(comm), rank = exchange_rank(comm);
    long m = tiles->m, *counts = apf_calloc(2 * (size_t)size, sizeof *counts);
    bool *to = apf_calloc((size_t)size, sizeof *to);
    tile_robot *send = NULL, *recv = NULL;
    long n_send = 0;
    for (int pass = 0; pass < 2; ++pass) { /* count, then fill in rank order */
        long *at = counts + size;
        if (pass == 1) {
            send = apf_calloc((size_t)n_send, sizeof *send);
            for (long r = 0, sum = 0; r < size; sum += counts[r], ++r)
                at[r] = sum;
        }
        for (long t = own_lo; counts && to && t < own_hi && (pass == 0 || send); ++t) {
            if (layout_tile_color(tiles, t) != color) continue;
            memset(to, 0, (size_t)size * sizeof *to);
            long tx = t % m, ty = t / m;
            for (long dy = -1; dy <= 1; ++dy)
                for (long dx = -1; dx <= 1; ++dx)
                    if (tx + dx >= 0 && ty + dy >= 0 && tx + dx < m && ty + dy < m)
                        to[tile_owner(p, tiles, (ty + dy) * m + tx + dx, size)] = true;
            long n = w->placed[t - w->lo];
            for (int r = 0; r < size; ++r) {
                if (!to[r] || r == rank) continue;
                if (pass == 0) {
                    counts[r] += n;
                    n_send += n;
                    continue;
                }
                for (long k = 0; k < n; ++k)
                    send[at[r]++] = (tile_robot){{w->xy[t - w->lo][2 * k], w->xy[t - w->lo][2 * k + 1]}, t};
            }
        }
    }
    long received = -1;
    if (exchange_all_ok(comm, counts && to && send))
        received = exchange_records(comm, send, counts, sizeof *send, (void **)&recv, counts + size);
    bool ok = received >= 0;
    for (long k = 0; ok && k < received; ++k) {
        long t = recv[k].tile, slot = t - w->lo;
        if (!w->xy[slot]) {
            w->xy[slot] = apf_calloc(2 * (size_t)(tiles->first[t + 1] - tiles->first[t]), sizeof **w->xy);
            if (!w->xy[slot]) {
                ok = false;
                break;
            }
        }
        w->xy[slot][2 * w->placed[slot]] = recv[k].q[0];
        w->xy[slot][2 * w->placed[slot]++ + 1] = recv[k].q[1];
    }
    if (ok) held_robots(held, received);
    free(recv), free(send), free(counts), free(to);
    return exchange_all_ok(comm, ok) ? 0 : -1;
}

/* This rank's robots of a random layout: the robots of its tiles, placed colour by colour. */
static int make_random_block(const apf_comm *comm, const apf_params *p, robot_record **out, long *count_out,
                             spread_held *held, diagnostics *diag)
{
    int size = exchange_size(comm), rank = exchange_rank(comm);
    layout_tiles tiles = {0};
    bool ok = layout_tiles_plan(&p->layout, &tiles) == 0;
    long n_tiles = ok ? tiles.m * tiles.m : 0, own_lo = 0, own_hi = 0;
    while (own_lo < n_tiles && tile_owner(p, &tiles, own_lo, size) < rank)
        ++own_lo;
    for (own_hi = own_lo; own_hi < n_tiles && tile_owner(p, &tiles, own_hi, size) == rank;)
        ++own_hi;
    tile_window w = {&tiles, own_lo - tiles.m - 1, own_hi + tiles.m + 1, NULL, NULL};
    if (w.lo < 0) w.lo = 0;
    if (w.hi > n_tiles) w.hi = n_tiles;
    long first = ok ? tiles.first[own_lo] : 0, count = ok ? tiles.first[own_hi] - first : 0;
    robot_record *mine = apf_calloc((size_t)count, sizeof *mine);
    double *own_xy = apf_calloc(2 * (size_t)count, sizeof *own_xy);
    w.xy = apf_calloc((size_t)(w.hi - w.lo), sizeof *w.xy);
    w.placed = apf_calloc((size_t)(w.hi - w.lo), sizeof *w.placed);
    ok = ok && mine && own_xy && w.xy && w.placed;
    if (!ok) diagnostics_add(diag, "out of memory for the random layout's tiles");
    int status = exchange_all_ok(comm, ok) ? SPREAD_OK : ok ? SPREAD_FAILED_ELSEWHERE : SPREAD_FAILED;
    if (status == SPREAD_OK) held_robots(held, count);
    for (long t = own_lo; status == SPREAD_OK && t < own_hi; ++t)
        w.xy[t - w.lo] = own_xy + 2 * (tiles.first[t] - first);
    long done = 0;
    for (int color = 0; color < 4 && status == SPREAD_OK; ++color) {
        bool placed_all = true;
        for (long t = own_lo; t < own_hi && placed_all; ++t) {
            if (layout_tile_color(&tiles, t) != color) continue;
            long n = tiles.first[t + 1] - tiles.first[t];
            long got = layout_tile_place(&p->layout, &tiles, t, window_robots_of, &w, w.xy[t - w.lo]);
            w.placed[t - w.lo] = got;
            done += got;
            if (got < n) {
                layout_random_failure(p, p->config_path, done, diag);
                placed_all = false;
            }
        }
        if (!exchange_all_ok(comm, placed_all))
            status = placed_all ? SPREAD_FAILED_ELSEWHERE : SPREAD_FAILED;
        else if (share_tiles(comm, p, &w, own_lo, own_hi, color, held) != 0) {
            diagnostics_add(diag, "out of memory sharing the random layout's tiles");
            status = SPREAD_FAILED;
        }
    }
    for (long t = w.lo; w.xy && t < w.hi; ++t)
        if (t < own_lo || t >= own_hi) {
            if (w.xy[t - w.lo]) held_robots(held, -w.placed[t - w.lo]);
            free(w.xy[t - w.lo]);
        }
    for (long k = 0; status == SPREAD_OK && k < count; ++k) {
        mine[k].index = first + k;
        mine[k].q[0] = own_xy[2 * k];
        mine[k].q[1] = own_xy[2 * k + 1];
    }
    free(w.xy), free(w.placed), free(own_xy);
    layout_tiles_destroy(&tiles);
    if (status != SPREAD_OK) {
        free(mine);
        held_robots(held, -count);
        return status;
    }
    *out = mine;
    *count_out = count;
    return SPREAD_OK;
}

/* The robots of this rank's block of indices, by formula. */
static int make_formula_block(const apf_comm *comm, const apf_params *p, robot_record **out, long *count_out,
                              spread_held *held, diagnostics *diag)
{
    apf_index first, count;
    partition_block(p->n_robots, exchange_size(comm), exchange_rank(comm), &first, &count);
    robot_record *mine = apf_calloc((size_t)count, sizeof *mine);
    bool ok = mine != NULL;
    if (!ok) diagnostics_add(diag, "out of memory for %" PRId64 " robots", count);
    for (apf_index k = 0; ok && k < count; ++k) {
        mine[k].index = first + k;
        layout_position(&p->layout, first + k, mine[k].q);
    }
    if (!exchange_all_ok(comm, ok)) {
        free(mine);
        return ok ? SPREAD_FAILED_ELSEWHERE : SPREAD_FAILED;
    }
    held_robots(held, count);
    *out = mine;
    *count_out = count;
    return SPREAD_OK;
}

/* A file layout's block: the rows this rank read (spread_read_file), robots first ..
 * first + count - 1 in file order (the rows stay until their owners took them). */
static int make_file_block(const apf_comm *comm, const spread_file *rows, robot_record **out, long *count_out,
                           spread_held *held, diagnostics *diag)
{
    long count = rows->count;
    robot_record *mine = apf_calloc((size_t)count, sizeof *mine);
    bool ok = mine != NULL;
    if (!ok) diagnostics_add(diag, "out of memory for %ld robots", count);
    for (long k = 0; ok && k < count; ++k) {
        mine[k].index = rows->first + k;
        mine[k].q[0] = rows->robot[k].position[0];
        mine[k].q[1] = rows->robot[k].position[1];
    }
    if (!exchange_all_ok(comm, ok)) {
        free(mine);
        return ok ? SPREAD_FAILED_ELSEWHERE : SPREAD_FAILED;
    }
    held_robots(held, count); /* the rows, until their owners took them */
    held_robots(held, count); /* and the records */
    *out = mine;
    *count_out = count;
    return SPREAD_OK;
}

/* This rank's first robots (consecutive indices, rising with the rank; a file's: the rows
 * it read), moved by start and checked (a file's robots by their names and lines). */
static int make_block(const apf_comm *comm, const apf_params *p, const spread_file *rows, robot_record **out,
                      long *count_out, spread_held *held, diagnostics *diag)
{
    robot_record *mine = NULL;
    long count = 0;
    int status = rows ? make_file_block(comm, rows, &mine, &count, held, diag)
                 : p->layout.kind == LAYOUT_RANDOM ? make_random_block(comm, p, &mine, &count, held, diag)
                                                   : make_formula_block(comm, p, &mine, &count, held, diag);
    if (status != SPREAD_OK) return status;
    const double a = p->start_rotation;
    if (a != 0 || p->start_offset[0] != 0 || p->start_offset[1] != 0) {
        double centroid[2] = {0, 0};
        if (a != 0) { /* summed in index order, as one rank would: rank by rank */
            exchange_carry_receive(comm, centroid, 2);
            for (long k = 0; k < count; ++k) {
                centroid[0] += mine[k].q[0];
                centroid[1] += mine[k].q[1];
            }
            exchange_carry_pass(comm, centroid, 2);
            centroid[0] /= p->n_robots;
            centroid[1] /= p->n_robots;
        }
        for (long k = 0; k < count; ++k)
            layout_start_move(p, centroid, mine[k].q);
    }
    long outside = 0;
    char buffer[APF_NAME_MAX];
    for (long k = 0; k < count; ++k)
        config_check_start_position(p, p->config_path, mine[k].index,
                                    rows ? rows->robot[k].name : params_robot_name(p, mine[k].index, buffer),
                                    rows ? rows->robot[k].line : 0, mine[k].q, &outside, diag);
    long total = exchange_sum_index(comm, outside);
    if (outside > 0) config_check_outside_total(p->config_path, total, diag);
    if (total > 0) {
        free(mine);
        held_robots(held, -count);
        return outside > 0 ? SPREAD_FAILED : SPREAD_FAILED_ELSEWHERE;
    }
    *out = mine;
    *count_out = count;
    return SPREAD_OK;
}

/* ------------------------------------------------------------------------------------ */
/* 1b. A file layout: each rank reads its part of the file                               */
/* ------------------------------------------------------------------------------------ */

/* Every rank's answer from this rank's ok: SPREAD_OK everywhere, or SPREAD_FAILED where
 * it failed (its messages in diag) and SPREAD_FAILED_ELSEWHERE on the others. */
static int settle(const apf_comm *comm, bool ok)
{
    if (exchange_all_ok(comm, ok)) return SPREAD_OK;
    return ok ? SPREAD_FAILED_ELSEWHERE : SPREAD_FAILED;
}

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
    return settle(comm, ok);
}

void spread_file_destroy(spread_file *rows)
{
    free(rows->robot);
    memset(rows, 0, sizeof *rows);
}

int spread_read_file(const apf_comm *comm, apf_params *p, spread_file *rows, diagnostics *diag)
{
    memset(rows, 0, sizeof *rows);
    const char *source = p->config_path;
    int size = exchange_size(comm), rank = exchange_rank(comm);
    layout_csv csv;
    bool opened = layout_csv_open(p, source, &csv, diag) == 0; /* line 1: every rank */
    int status = settle(comm, opened);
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
    status = settle(comm, text != NULL);
    /* the first line (the header is line 1) and robot of this part, and the whole count */
    long first_line = 2 + exchange_exscan_index(comm, newlines);
    rows->first = exchange_exscan_index(comm, n_rows);
    apf_index total = exchange_sum_index(comm, n_rows);
    long errors = 0;
    if (status == SPREAD_OK) {
        rows->robot = apf_calloc((size_t)n_rows, sizeof *rows->robot);
        if (rows->robot)
            errors = layout_csv_parse(&csv, &p->layout, text, (size_t)(end - begin), first_line, rows->first,
                                      rows->robot, &rows->count, diag);
        else
            diagnostics_add_at(diag, source, p->layout.head.line, "robots", "out of memory (%ld rows)", n_rows);
        status = settle(comm, rows->robot && errors == 0);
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
    if (status == SPREAD_OK) status = settle(comm, counted);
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

/* A file row's rest (velocity, mass, name), from the rank that read it to its owner. */
typedef struct file_robot {
    double velocity[2], mass;
    apf_index index;
    char name[APF_NAME_MAX];
} file_robot;

/* The owned robots' velocities (2 each, in owned order), names and masses (params->owned)
 * from the ranks that read their rows: the owners ask by index (the readers' blocks are
 * known from their first indices), the readers answer in the order asked. Collective. */
static int take_file_rows(const apf_comm *comm, apf_params *p, const spread_file *rows, const robot_record *owned,
                          long n_owned, double *velocity)
{
    int size = exchange_size(comm);
    double first = (double)rows->first, *firsts = apf_calloc((size_t)size, sizeof *firsts);
    long *counts = apf_calloc(2 * (size_t)size, sizeof *counts);
    apf_index *ask = apf_calloc((size_t)n_owned, sizeof *ask), *asked = NULL;
    file_robot *answers = NULL, *reply = NULL;
    apf_owned_robots *mine = &p->owned;
    mine->index = apf_calloc((size_t)n_owned, sizeof *mine->index);
    mine->name = apf_calloc((size_t)n_owned, sizeof *mine->name);
    mine->mass = apf_calloc((size_t)n_owned, sizeof *mine->mass);
    bool ok = exchange_all_ok(comm, firsts && counts && ask && mine->index && mine->name && mine->mass);
    long n_asked = -1, got = -1;
    if (ok) {
        exchange_allgather_doubles(comm, &first, 1, firsts); /* indices < 2^53: exact */
        for (long t = 0, reader = 0; t < n_owned; ++t) { /* owned rise in index: so do the readers */
            while (reader + 1 < size && firsts[reader + 1] <= owned[t].index)
                ++reader;
            ask[t] = owned[t].index;
            counts[reader]++;
        }
        n_asked = exchange_records(comm, ask, counts, sizeof *ask, (void **)&asked, counts + size);
    }
    if (n_asked >= 0) {
        reply = apf_calloc((size_t)n_asked, sizeof *reply);
        for (long t = 0; reply && t < n_asked; ++t) {
            const apf_robot *robot = &rows->robot[asked[t] - rows->first];
            reply[t] = (file_robot){{robot->velocity[0], robot->velocity[1]}, robot->mass, asked[t], ""};
            memcpy(reply[t].name, robot->name, sizeof reply[t].name);
        }
        long *back = counts + size; /* what each rank asked of this one is what it gets back */
        if (exchange_all_ok(comm, reply != NULL))
            got = exchange_records(comm, reply, back, sizeof *reply, (void **)&answers, counts);
    }
    ok = got == n_owned;
    for (long t = 0; ok && t < n_owned; ++t) { /* in the order asked: the owned order */
        mine->index[t] = owned[t].index;
        memcpy(mine->name[t], answers[t].name, sizeof mine->name[t]);
        mine->mass[t] = answers[t].mass;
        velocity[2 * t] = answers[t].velocity[0];
        velocity[2 * t + 1] = answers[t].velocity[1];
    }
    mine->count = ok ? n_owned : 0;
    free(firsts), free(counts), free(ask), free(asked), free(reply), free(answers);
    return exchange_all_ok(comm, ok) ? 0 : -1;
}

/* ------------------------------------------------------------------------------------ */
/* 2. The Hilbert sort: every robot to its owner                                         */
/* ------------------------------------------------------------------------------------ */

/* Sends sorted[0 .. n) to the ranks dest_of gives (non-decreasing along sorted). */
static long send_runs(const apf_comm *comm, const robot_record *sorted, long n, const int *dest, robot_record **recv)
{
    int size = exchange_size(comm);
    long *counts = apf_calloc(2 * (size_t)size, sizeof *counts);
    if (!exchange_all_ok(comm, counts != NULL)) {
        free(counts);
        return -1;
    }
    for (long t = 0; t < n; ++t)
        counts[dest[t]]++;
    long received = exchange_records(comm, sorted, counts, sizeof **recv, (void **)recv, counts + size);
    free(counts);
    return received;
}

static long sort_to_owners(const apf_comm *comm, const apf_params *p, robot_record *mine, long count,
                           robot_record **owned, spread_held *held)
{
    int size = exchange_size(comm);
    /* the box of the whole swarm (exact: max of -min and max) and the keys */
    double box[4] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    for (long k = 0; k < count; ++k) {
        box[0] = fmax(box[0], -mine[k].q[0]);
        box[1] = fmax(box[1], -mine[k].q[1]);
        box[2] = fmax(box[2], mine[k].q[0]);
        box[3] = fmax(box[3], mine[k].q[1]);
    }
    exchange_max_many(comm, box, 4);
    double low[2] = {-box[0], -box[1]}, high[2] = {box[2], box[3]};
    double scale = partition_hilbert_scale(low, high);
    for (long k = 0; k < count; ++k)
        mine[k].key = partition_hilbert_key(low, scale, mine[k].q);
    qsort(mine, (size_t)count, sizeof *mine, compare_curve);

    /* regular sampling: size samples a rank (key, index; -1 where it has none), the
     * splitters every size-th of them */
    double *samples = apf_calloc(2 * (size_t)size * (size_t)size, sizeof *samples);
    int *dest = apf_calloc((size_t)count, sizeof *dest);
    robot_record *splitters = apf_calloc((size_t)size * (size_t)size, sizeof *splitters);
    double *local = apf_calloc(2 * (size_t)size, sizeof *local);
    if (!exchange_all_ok(comm, samples && dest && splitters && local)) {
        free(samples), free(dest), free(splitters), free(local);
        return -1;
    }
    for (int j = 0; j < size; ++j) {
        long at = count > 0 ? (long)((double)j * (double)count / size) : -1;
        local[2 * j] = at >= 0 ? (double)mine[at].key : -1;
        local[2 * j + 1] = at >= 0 ? mine[at].index : -1;
    }
    exchange_allgather_doubles(comm, local, 2 * size, samples);
    long m = 0;
    for (long s = 0; s < (long)size * size; ++s)
        if (samples[2 * s] >= 0) /* keys < 2^40 and indices: exact in doubles */
            splitters[m++] = (robot_record){.key = (uint64_t)samples[2 * s], .index = (apf_index)samples[2 * s + 1]};
    qsort(splitters, (size_t)m, sizeof *splitters, compare_curve);
    for (int r = 1; r < size; ++r)
        splitters[r - 1] = splitters[(long)r * m / size];
    for (long t = 0, r = 0; t < count; ++t) { /* mine is sorted: the ranks rise along it */
        while (r < size - 1 && compare_curve(&mine[t], &splitters[r]) >= 0)
            ++r;
        dest[t] = (int)r;
    }
    robot_record *bucket = NULL;
    long n_bucket = send_runs(comm, mine, count, dest, &bucket);
    free(samples), free(dest), free(splitters), free(local);
    if (n_bucket < 0) return -1;
    held_robots(held, n_bucket);
    free(mine);
    held_robots(held, -count);
    qsort(bucket, (size_t)n_bucket, sizeof *bucket, compare_curve);

    /* each robot's place along the curve gives its owner (partition_block of the curve) */
    apf_index before = exchange_exscan_index(comm, n_bucket);
    dest = apf_calloc((size_t)n_bucket, sizeof *dest);
    if (!exchange_all_ok(comm, dest != NULL)) {
        free(bucket);
        free(dest);
        return -1;
    }
    for (long t = 0; t < n_bucket; ++t)
        dest[t] = partition_block_owner(p->n_robots, size, before + t);
    long n_owned = send_runs(comm, bucket, n_bucket, dest, owned);
    free(dest);
    free(bucket);
    held_robots(held, -n_bucket);
    if (n_owned < 0) return -1;
    held_robots(held, n_owned);
    int rank = exchange_rank(comm);
    for (long t = 0; t < n_owned; ++t)
        (*owned)[t].rank = rank;
    qsort(*owned, (size_t)n_owned, sizeof **owned, compare_index);
    return n_owned;
}

/* ------------------------------------------------------------------------------------ */
/* 3. Candidates: the other ranks' robots the owned robots' edges may reach              */
/* ------------------------------------------------------------------------------------ */

/* How far an owned robot's edges reach: radius r, or for nearest the largest k-th
 * distance among the owned robots alone (HUGE_VAL when too few). -1 if out of memory. */
static double reach_of(const apf_params *p, const robot_record *owned, long n_owned)
{
    if (p->graph.kind == GRAPH_RADIUS) return p->graph.radius;
    if (n_owned <= p->graph.k) return HUGE_VAL;
    double *xy = apf_calloc(2 * (size_t)n_owned, sizeof *xy), *kth = apf_calloc((size_t)n_owned, sizeof *kth);
    double reach = -1;
    char error[256];
    if (xy && kth) {
        for (long t = 0; t < n_owned; ++t) {
            xy[2 * t] = owned[t].q[0];
            xy[2 * t + 1] = owned[t].q[1];
        }
        if (graph_nearest_directed(xy, (int)n_owned, (int)p->graph.k, NULL, NULL, kth, error, sizeof error) == 0) {
            reach = 0;
            for (long t = 0; t < n_owned; ++t)
                reach = fmax(reach, kth[t]);
            reach = sqrt(reach);
        }
    }
    free(xy);
    free(kth);
    return reach;
}

static bool inside(const double *box, const double q[2])
{
    return q[0] >= box[0] && q[1] >= box[1] && q[0] <= box[2] && q[1] <= box[3];
}

static long gather_candidates(const apf_comm *comm, const apf_params *p, const robot_record *owned, long n_owned,
                              robot_record **candidates)
{
    int size = exchange_size(comm), rank = exchange_rank(comm);
    double reach = reach_of(p, owned, n_owned);
    double *boxes = apf_calloc(4 * (size_t)size, sizeof *boxes);
    long *counts = apf_calloc(2 * (size_t)size, sizeof *counts);
    int *near = apf_calloc((size_t)size, sizeof *near);
    if (!exchange_all_ok(comm, reach >= 0 && boxes && counts && near)) {
        free(boxes), free(counts), free(near);
        return -1;
    }
    double own[4] = {HUGE_VAL, HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    for (long t = 0; t < n_owned; ++t) {
        own[0] = fmin(own[0], owned[t].q[0]);
        own[1] = fmin(own[1], owned[t].q[1]);
        own[2] = fmax(own[2], owned[t].q[0]);
        own[3] = fmax(own[3], owned[t].q[1]);
    }
    /* grown by the reach and a margin far above the rounding of the growth */
    double margin = 1e-9 * (fmax(own[2] - own[0], own[3] - own[1]) + (isfinite(reach) ? reach : 0) +
                            fmax(fmax(fabs(own[0]), fabs(own[1])), fmax(fabs(own[2]), fabs(own[3]))));
    double grown[4] = {own[0] - reach - margin, own[1] - reach - margin, own[2] + reach + margin,
                       own[3] + reach + margin};
    exchange_allgather_doubles(comm, grown, 4, boxes);
    /* the ranks whose grown box meets this rank's box */
    int n_near = 0;
    for (int r = 0; r < size; ++r) {
        const double *b = boxes + 4 * r;
        if (r != rank && b[0] <= own[2] && b[2] >= own[0] && b[1] <= own[3] && b[3] >= own[1]) near[n_near++] = r;
    }
    for (long t = 0; t < n_owned; ++t)
        for (int k = 0; k < n_near; ++k)
            counts[near[k]] += inside(boxes + 4 * near[k], owned[t].q);
    long total = 0, *at = counts + size;
    for (int r = 0; r < size; ++r) {
        at[r] = total;
        total += counts[r];
    }
    robot_record *send = apf_calloc((size_t)total, sizeof *send);
    long received = -1;
    if (exchange_all_ok(comm, send != NULL)) {
        for (long t = 0; t < n_owned; ++t)
            for (int k = 0; k < n_near; ++k)
                if (inside(boxes + 4 * near[k], owned[t].q)) send[at[near[k]]++] = owned[t];
        received = exchange_records(comm, send, counts, sizeof *send, (void **)candidates, counts + size);
    }
    free(send), free(boxes), free(counts), free(near);
    return received;
}

/* ------------------------------------------------------------------------------------ */
/* 4. The owned robots' edges                                                            */
/* ------------------------------------------------------------------------------------ */

typedef struct spread_work {
    robot_record *known; /* owned and candidates (and closure robots), sorted by index */
    long n_known;        /* fits an int (spread_build checks) */
    graph_edges edges;   /* pairs with an owned end, i < j: places in known (rising with the global index) */
} spread_work;

/* The place in known of the robot of global index (one w knows). */
static int place_of(const spread_work *w, apf_index index)
{
    return (int)(find_robot(w->known, w->n_known, index) - w->known);
}

/* nearest: the pairs (i -> j) with j on another rank go to j's owner, which adds the edge
 * (and i, a robot it may not have had, with its position). */
static int close_nearest(const apf_comm *comm, spread_work *w, const graph_edges *directed, int rank)
{
    int size = exchange_size(comm);
    long *counts = apf_calloc(2 * (size_t)size, sizeof *counts), *at = NULL;
    pair_record *send = NULL, *recv = NULL;
    long n_send = 0;
    for (size_t e = 0; counts && e < directed->count; ++e) {
        const robot_record *j = &w->known[directed->pairs[e][1]];
        if (j->rank != rank) counts[j->rank]++, ++n_send;
    }
    send = counts ? apf_calloc((size_t)n_send, sizeof *send) : NULL;
    at = counts ? apf_calloc((size_t)size, sizeof *at) : NULL;
    if (!exchange_all_ok(comm, counts && send && at)) {
        free(counts), free(send), free(at);
        return -1;
    }
    for (int r = 1; r < size; ++r)
        at[r] = at[r - 1] + counts[r - 1];
    for (size_t e = 0; e < directed->count; ++e) {
        const robot_record *i = &w->known[directed->pairs[e][0]], *j = &w->known[directed->pairs[e][1]];
        if (j->rank != rank) send[at[j->rank]++] = (pair_record){{i->q[0], i->q[1]}, j->index, i->index};
    }
    long received = exchange_records(comm, send, counts, sizeof *send, (void **)&recv, counts + size);
    free(send), free(at);
    if (received < 0) {
        free(counts);
        return -1;
    }
    /* the senders of pairs become known robots of their owners (the source rank); the edges
     * so far hold places in known, which move: their ends' indices are kept to find them */
    long n = w->n_known, source = 0, left = counts[size];
    robot_record *grown = realloc(w->known, (size_t)(n + received + 1) * sizeof *grown);
    apf_index *index_of = apf_calloc((size_t)n, sizeof *index_of);
    int status = grown && index_of && n + received <= INT_MAX ? 0 : -1;
    if (grown) w->known = grown;
    for (long t = 0; status == 0 && t < n; ++t)
        index_of[t] = w->known[t].index;
    for (long t = 0; status == 0 && t < received; ++t) {
        while (left == 0)
            left = counts[size + ++source];
        --left;
        if (!find_robot(w->known, n, recv[t].from))
            w->known[w->n_known++] = (robot_record){.q = {recv[t].q[0], recv[t].q[1]}, .index = recv[t].from,
                                                    .rank = (int)source};
    }
    free(counts);
    if (status == 0) { /* sorted again, repeats (a robot sent by two pairs) dropped */
        qsort(w->known, (size_t)w->n_known, sizeof *w->known, compare_index);
        long kept = 0;
        for (long t = 0; t < w->n_known; ++t)
            if (kept == 0 || w->known[t].index != w->known[kept - 1].index) w->known[kept++] = w->known[t];
        w->n_known = kept;
        for (size_t e = 0; e < w->edges.count; ++e)
            for (int end = 0; end < 2; ++end)
                w->edges.pairs[e][end] = place_of(w, index_of[w->edges.pairs[e][end]]);
    }
    for (long t = 0; status == 0 && t < received; ++t)
        if (graph_add(&w->edges, place_of(w, recv[t].to), place_of(w, recv[t].from)) != 0) status = -1;
    free(recv);
    free(index_of);
    return exchange_all_ok(comm, status == 0) ? 0 : -1;
}

static int find_edges(const apf_comm *comm, const apf_params *p, spread_work *w, spread_held *held, char *error,
                      size_t size)
{
    int rank = exchange_rank(comm);
    long n = w->n_known;
    double *xy = apf_calloc(2 * (size_t)n, sizeof *xy);
    unsigned char *query = apf_calloc((size_t)n, sizeof *query);
    graph_edges found = {0};
    int status = -1;
    snprintf(error, size, "out of memory");
    if (xy && query) {
        for (long t = 0; t < n; ++t) {
            xy[2 * t] = w->known[t].q[0];
            xy[2 * t + 1] = w->known[t].q[1];
            query[t] = w->known[t].rank == rank;
        }
        if (p->graph.kind == GRAPH_RADIUS)
            status = graph_radius(xy, (int)n, p->graph.radius, &found, error, size);
        else
            status = graph_nearest_directed(xy, (int)n, (int)p->graph.k, query, &found, NULL, error, size);
    }
    held_edges(held, (long)found.count);
    for (size_t e = 0; status == 0 && e < found.count; ++e) { /* places in known: the same order */
        int a = found.pairs[e][0], b = found.pairs[e][1];
        if ((query[a] || query[b]) && graph_add(&w->edges, a, b) != 0) status = -1;
    }
    free(xy);
    free(query);
    if (!exchange_all_ok(comm, status == 0)) status = -1;
    if (status == 0 && p->graph.kind == GRAPH_NEAREST) status = close_nearest(comm, w, &found, rank);
    held_edges(held, (long)w->edges.count); /* the edges kept, while the pairs found are still held */
    free(found.pairs);
    held_edges(held, -(long)found.count);
    if (status != 0) return -1;
    graph_finish(&w->edges); /* in (i, j) order of the places: of the global indices too */
    return 0;
}

/* ------------------------------------------------------------------------------------ */
/* 5. The part, the edges' global numbers, the ghost plan                                */
/* ------------------------------------------------------------------------------------ */

/* first[l]: the global number of owned robot l's first edge (i, j > i): the edges before
 * it in (i, j) order, counted over index blocks (partition_block) and their prefix sums. */
static int number_edges(const apf_comm *comm, const partition *pt, const long *forward, apf_index *first)
{
    int size = exchange_size(comm), rank = exchange_rank(comm);
    long *counts = apf_calloc(2 * (size_t)size, sizeof *counts);
    index_count *send = apf_calloc((size_t)pt->n_owned, sizeof *send), *recv = NULL;
    if (!exchange_all_ok(comm, counts && send)) {
        free(counts), free(send);
        return -1;
    }
    for (int l = 0; l < pt->n_owned; ++l) { /* owned robots rise in index: so do the ranks */
        send[l] = (index_count){pt->global[l], forward[l]};
        counts[partition_block_owner(pt->n_global, size, pt->global[l])]++;
    }
    long received = exchange_records(comm, send, counts, sizeof *send, (void **)&recv, counts + size);
    apf_index block_first, block_count;
    partition_block(pt->n_global, size, rank, &block_first, &block_count);
    apf_index *in_block = received >= 0 ? apf_calloc((size_t)block_count + 1, sizeof *in_block) : NULL;
    bool ok = received >= 0 && in_block;
    for (long t = 0; ok && t < received; ++t)
        in_block[recv[t].index - block_first] = recv[t].count;
    apf_index sum = 0;
    for (apf_index b = 0; ok && b < block_count; ++b) { /* exclusive prefix sums */
        apf_index c = in_block[b];
        in_block[b] = sum;
        sum += c;
    }
    apf_index before = exchange_exscan_index(comm, ok ? sum : 0);
    for (long t = 0; ok && t < received; ++t) /* the answers, in the order asked */
        recv[t].count = before + in_block[recv[t].index - block_first];
    free(in_block);
    index_count *answers = NULL;
    long *back = counts + size; /* what each rank asked of this one is what it gets back */
    long got = exchange_all_ok(comm, ok)
                   ? exchange_records(comm, recv, back, sizeof *recv, (void **)&answers, counts)
                   : -1;
    for (long t = 0; got == pt->n_owned && t < got; ++t)
        first[t] = answers[t].count;
    free(answers), free(recv), free(send), free(counts);
    return got == pt->n_owned ? 0 : -1;
}

static int build_view(const apf_comm *comm, const apf_params *p, spread_work *w, partition *pt, spread_held *held)
{
    int rank = exchange_rank(comm);
    long m = (long)w->edges.count;
    int(*pairs)[2] = w->edges.pairs;
    robot_record *known = w->known;
    partition_link *recv = apf_calloc((size_t)m, sizeof *recv), *send = apf_calloc((size_t)m, sizeof *send);
    long *forward = apf_calloc((size_t)pt->n_owned, sizeof *forward);
    apf_index *first = apf_calloc((size_t)pt->n_owned, sizeof *first);
    formation_part *part = &pt->part;
    part->edge = apf_calloc((size_t)m, sizeof *part->edge);
    part->global = apf_calloc((size_t)m, sizeof *part->global);
    bool ok = recv && send && forward && first && part->edge && part->global;
    for (long t = 0, l = 0; t < w->n_known; ++t) /* owned robots first, in index order */
        known[t].local = known[t].rank == rank ? l++ : -1;
    size_t links = 0;
    for (long e = 0; ok && e < m; ++e) {
        const robot_record *a = &known[pairs[e][0]], *b = &known[pairs[e][1]];
        if (a->rank == rank) forward[a->local]++;
        if (a->rank != rank || b->rank != rank) { /* the far end is a ghost */
            const robot_record *near = a->rank == rank ? a : b, *far = a->rank == rank ? b : a;
            recv[links] = (partition_link){far->rank, far->index};
            send[links++] = (partition_link){far->rank, near->index};
        }
    }
    ok = exchange_all_ok(comm, ok && partition_plan(pt, recv, send, links) == 0);
    free(recv), free(send);
    ok = ok && number_edges(comm, pt, forward, first) == 0;
    for (int l = pt->n_owned; ok && l < pt->n_local; ++l) /* the ghosts' local indices */
        ((robot_record *)find_robot(known, w->n_known, pt->global[l]))->local = l;
    part->n_edges = (int)m;
    part->owned_first = 0;
    part->owned_end = pt->n_owned;
    part->stiffness = p->stiffness;
    part->damping = p->formation_damping;
    apf_index next = 0; /* the number of the next edge of the current first end */
    for (long e = 0; ok && e < m; ++e) {
        const robot_record *a = &known[pairs[e][0]], *b = &known[pairs[e][1]];
        part->edge[e] = (formation_edge){a->local, b->local,
                                         p->rest_initial ? hypot(a->q[0] - b->q[0], a->q[1] - b->q[1]) : p->rest_length};
        if (a->rank == rank) { /* counted here (formation_part_counts) */
            if (e == 0 || pairs[e - 1][0] != pairs[e][0]) next = first[a->local];
            part->global[e] = next++;
        } else {
            part->global[e] = -1; /* numbered by the rank that counts it */
        }
    }
    free(forward), free(first);
    held_edges(held, m);
    return ok ? 0 : -1;
}

static int compare_link_robot(const void *a, const void *b)
{
    const partition_link *p = a, *q = b; /* (local, global) pairs by global */
    return (p->robot > q->robot) - (p->robot < q->robot);
}

/* A file layout's ghosts' names and masses, from their owners through the ghost plan (the
 * edges' rows of edges.dat name both ends): params->owned then holds every robot this
 * rank holds, by global index. */
enum { NAME_DOUBLES = APF_NAME_MAX / sizeof(double) };
static int add_ghost_names(const apf_comm *comm, apf_params *p, const partition *pt)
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
            memcpy(values + (size_t)l * per, held->name[l], APF_NAME_MAX);
            values[(size_t)l * per + NAME_DOUBLES] = held->mass[l];
        }
        exchange_share(ex, values, values);
        partition_link *order = malloc((size_t)(n > 0 ? n : 1) * sizeof *order);
        ok = order != NULL;
        for (int l = 0; ok && l < n; ++l)
            order[l] = (partition_link){l, pt->global[l]};
        if (ok) qsort(order, (size_t)n, sizeof *order, compare_link_robot);
        for (int k = 0; ok && k < n; ++k) { /* by global index */
            const double *v = values + (size_t)order[k].rank * per;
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

/* ------------------------------------------------------------------------------------ */

/* Whether this rank's count of what (its robots known, its edges) fits its int-indexed
 * arrays (up to most): SPREAD_OK on every rank, or the failure (the ranks that are over
 * say so, naming the limit). Collective. */
static int fits_rank(const apf_comm *comm, const apf_params *p, long count, long most, const char *what,
                     diagnostics *diag)
{
    bool ok = count <= most;
    if (!ok)
        diagnostics_add(diag,
                        "%" PRId64 " robots on %d ranks: rank %d holds %ld %s, more than the %ld one rank holds "
                        "(its local indices are int): expected more ranks",
                        p->n_robots, exchange_size(comm), exchange_rank(comm), count, what, most);
    return settle(comm, ok);
}

int spread_build(const apf_comm *comm, apf_params *p, spread_file *rows, partition *pt, double **states,
                 spread_held *held, diagnostics *diag)
{
    memset(pt, 0, sizeof *pt);
    memset(held, 0, sizeof *held);
    *states = NULL;
    robot_record *mine = NULL, *owned = NULL, *candidates = NULL;
    double *velocity = NULL; /* a file's: the owned robots' initial velocities */
    spread_work w = {0};
    long count = 0;
    int size = exchange_size(comm);
    apf_index share = p->n_robots / size + (p->n_robots % size != 0); /* the most a rank owns */
    if (share > SPREAD_RANK_ROBOTS_MAX) {
        if (exchange_rank(comm) == 0)
            diagnostics_add(diag,
                            "%" PRId64 " robots on %d rank%s are %" PRId64 " a rank, more than the %d one rank "
                            "holds (its local indices are int): expected at least %" PRId64 " ranks",
                            p->n_robots, size, size == 1 ? "" : "s", share, SPREAD_RANK_ROBOTS_MAX,
                            (p->n_robots + SPREAD_RANK_ROBOTS_MAX - 1) / SPREAD_RANK_ROBOTS_MAX);
        return exchange_rank(comm) == 0 ? SPREAD_FAILED : SPREAD_FAILED_ELSEWHERE;
    }
    int status = make_block(comm, p, rows, &mine, &count, held, diag);
    if (status != SPREAD_OK) return status;
    long n_owned = sort_to_owners(comm, p, mine, count, &owned, held);
    if (n_owned < 0) goto out_of_memory;
    if (rows) {
        velocity = apf_calloc(2 * (size_t)n_owned, sizeof *velocity);
        if (!exchange_all_ok(comm, velocity != NULL) || take_file_rows(comm, p, rows, owned, n_owned, velocity) != 0)
            goto out_of_memory;
        held_robots(held, -rows->count);
        spread_file_destroy(rows); /* the owners have them */
    }
    long n_candidates = gather_candidates(comm, p, owned, n_owned, &candidates);
    if (n_candidates < 0) goto out_of_memory;
    held_robots(held, n_candidates);

    w.known = realloc(owned, (size_t)(n_owned + n_candidates + 1) * sizeof *owned);
    bool ok = w.known != NULL;
    if (ok) {
        memcpy(w.known + n_owned, candidates, (size_t)n_candidates * sizeof *candidates);
        w.n_known = n_owned + n_candidates;
        owned = NULL;
        qsort(w.known, (size_t)w.n_known, sizeof *w.known, compare_index);
    }
    free(candidates);
    if (!exchange_all_ok(comm, ok)) goto out_of_memory;
    /* room left for the robots nearest's closure adds (checked as it adds them) */
    status = fits_rank(comm, p, w.n_known, INT_MAX / 2, "robot records (owned and candidates)", diag);
    if (status != SPREAD_OK) goto done;

    pt->n_global = p->n_robots;
    pt->size = exchange_size(comm);
    pt->rank = exchange_rank(comm);
    pt->n_owned = pt->n_local = (int)n_owned;
    pt->global = apf_calloc((size_t)n_owned, sizeof *pt->global);
    *states = apf_calloc(4 * (size_t)n_owned, sizeof **states);
    if (!exchange_all_ok(comm, pt->global && *states)) goto out_of_memory;
    for (long t = 0, l = 0; t < w.n_known; ++t)
        if (w.known[t].rank == pt->rank) {
            pt->global[l] = w.known[t].index;
            double *y = *states + 4 * l;
            y[0] = w.known[t].q[0];
            y[1] = w.known[t].q[1];
            y[2] = velocity ? velocity[2 * l] : p->layout.velocity[0];
            y[3] = velocity ? velocity[2 * l + 1] : p->layout.velocity[1];
            ++l;
        }

    char error[512];
    if (find_edges(comm, p, &w, held, error, sizeof error) != 0) goto out_of_memory;
    status = fits_rank(comm, p, (long)w.edges.count, INT_MAX, "edges", diag);
    if (status != SPREAD_OK) goto done;
    apf_index counted = 0;
    for (size_t e = 0; e < w.edges.count; ++e)
        counted += w.known[w.edges.pairs[e][0]].rank == pt->rank;
    apf_index total = exchange_sum_index(comm, counted);
    if (total > APF_EDGES_MAX) {
        if (pt->rank == 0)
            diagnostics_add_at(diag, p->config_path, p->graph.head.line, "formation.edges",
                               "type \"%s\": %" PRId64 " edges, more than the %" PRId64 " allowed: expected a smaller %s",
                               p->graph.kind == GRAPH_RADIUS ? "radius" : "nearest", total, APF_EDGES_MAX,
                               p->graph.kind == GRAPH_RADIUS ? "radius" : "k");
        status = pt->rank == 0 ? SPREAD_FAILED : SPREAD_FAILED_ELSEWHERE;
        goto done;
    }
    p->n_edges = total;
    if (build_view(comm, p, &w, pt, held) != 0) goto out_of_memory;
    if (params_names_on_owners(p) && add_ghost_names(comm, p, pt) != 0) goto out_of_memory;
    status = SPREAD_OK;
    goto done;
out_of_memory:
    diagnostics_add(diag, "out of memory making this rank's share of the %" PRId64 " robots", p->n_robots);
    status = SPREAD_FAILED; /* every rank: the lowest reports */
done:
    free(velocity);
    free(owned);
    free(w.known);
    free(w.edges.pairs);
    if (status != SPREAD_OK) {
        partition_destroy(pt);
        free(*states);
        *states = NULL;
    }
    return status;
}

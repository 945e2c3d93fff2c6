/* Step 1 of a spread swarm's setup: this rank's block of robots (see spread_block.h). */
#include "parallel/spread_block.h"

#include "base/util.h"
#include "config/config.h"
#include "swarm/layout.h"

#include <inttypes.h>
#include <stdlib.h>
#include <string.h>

/* The random layout's tiles on this rank (layout.h): its own (those whose first robot is in
 * its block of indices) and the neighbours of its own held by other ranks, received colour
 * by colour. In 3-D the tiles are cubes (layout_tiles_plan_3d: 26 neighbours, 8 colours). */
typedef struct tile_window {
    const layout_tiles *tiles;
    long lo, hi;    /* the tiles held: [lo, hi) */
    double **xy;    /* per tile held: its robots' positions, d doubles each (own: into the rank's array) */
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
    double q[3]; /* z unused in the plane */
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
    const int d = tiles->dimension, space = d == 3; /* space: tiles above and below too */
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
            long tx = t % m, ty = t / m % m, tz = t / (m * m); /* tz 0 in the plane */
            for (long dz = -space; dz <= space; ++dz)
                for (long dy = -1; dy <= 1; ++dy)
                    for (long dx = -1; dx <= 1; ++dx)
                        if (tx + dx >= 0 && ty + dy >= 0 && tz + dz >= 0 && tx + dx < m && ty + dy < m && tz + dz < m)
                            to[tile_owner(p, tiles, ((tz + dz) * m + ty + dy) * m + tx + dx, size)] = true;
            long n = w->placed[t - w->lo];
            for (int r = 0; r < size; ++r) {
                if (!to[r] || r == rank) continue;
                if (pass == 0) {
                    counts[r] += n;
                    n_send += n;
                    continue;
                }
                for (long k = 0; k < n; ++k) {
                    tile_robot *robot = &send[at[r]++];
                    robot->tile = t;
                    memcpy(robot->q, w->xy[t - w->lo] + d * k, (size_t)d * sizeof *robot->q);
                }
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
            w->xy[slot] = apf_calloc((size_t)d * (size_t)(tiles->first[t + 1] - tiles->first[t]), sizeof **w->xy);
            if (!w->xy[slot]) {
                ok = false;
                break;
            }
        }
        memcpy(w->xy[slot] + d * w->placed[slot]++, recv[k].q, (size_t)d * sizeof *recv[k].q);
    }
    if (ok) spread_held_robots(held, received);
    free(recv), free(send), free(counts), free(to);
    return exchange_all_ok(comm, ok) ? 0 : -1;
}

/* This rank's robots of a random layout: the robots of its tiles, placed colour by colour
 * (in 3-D the cubes', d = 3 doubles a robot). */
static int make_random_block(const apf_comm *comm, const apf_params *p, robot_record **out, long *count_out,
                             spread_held *held, diagnostics *diag)
{
    int size = exchange_size(comm), rank = exchange_rank(comm);
    const int d = p->dimension == 3 ? 3 : 2;
    layout_tiles tiles = {0};
    bool ok = (d == 3 ? layout_tiles_plan_3d(&p->layout, &tiles) : layout_tiles_plan(&p->layout, &tiles)) == 0;
    long n_tiles = ok ? layout_tile_count(&tiles) : 0, own_lo = 0, own_hi = 0;
    while (own_lo < n_tiles && tile_owner(p, &tiles, own_lo, size) < rank)
        ++own_lo;
    for (own_hi = own_lo; own_hi < n_tiles && tile_owner(p, &tiles, own_hi, size) == rank;)
        ++own_hi;
    /* a tile's neighbours lie within m + 1 tiles of it (3-D: m^2 + m + 1) */
    long apart = d == 3 ? tiles.m * tiles.m + tiles.m + 1 : tiles.m + 1;
    tile_window w = {&tiles, own_lo - apart, own_hi + apart, NULL, NULL};
    if (w.lo < 0) w.lo = 0;
    if (w.hi > n_tiles) w.hi = n_tiles;
    long first = ok ? tiles.first[own_lo] : 0, count = ok ? tiles.first[own_hi] - first : 0;
    robot_record *mine = apf_calloc((size_t)count, sizeof *mine);
    double *own_xy = apf_calloc((size_t)d * (size_t)count, sizeof *own_xy);
    w.xy = apf_calloc((size_t)(w.hi - w.lo), sizeof *w.xy);
    w.placed = apf_calloc((size_t)(w.hi - w.lo), sizeof *w.placed);
    ok = ok && mine && own_xy && w.xy && w.placed;
    if (!ok) diagnostics_add(diag, "out of memory for the random layout's tiles");
    int status = spread_settle(comm, ok);
    if (status == SPREAD_OK) spread_held_robots(held, count);
    for (long t = own_lo; status == SPREAD_OK && t < own_hi; ++t)
        w.xy[t - w.lo] = own_xy + d * (tiles.first[t] - first);
    long done = 0;
    for (int color = 0; color < layout_tile_colors(&tiles) && status == SPREAD_OK; ++color) {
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
        status = spread_settle(comm, placed_all);
        if (status == SPREAD_OK && share_tiles(comm, p, &w, own_lo, own_hi, color, held) != 0) {
            diagnostics_add(diag, "out of memory sharing the random layout's tiles");
            status = SPREAD_FAILED;
        }
    }
    for (long t = w.lo; w.xy && t < w.hi; ++t)
        if (t < own_lo || t >= own_hi) {
            if (w.xy[t - w.lo]) spread_held_robots(held, -w.placed[t - w.lo]);
            free(w.xy[t - w.lo]);
        }
    for (long k = 0; status == SPREAD_OK && k < count; ++k) {
        mine[k].index = first + k;
        memcpy(mine[k].q, own_xy + d * k, (size_t)d * sizeof *own_xy);
    }
    free(w.xy), free(w.placed), free(own_xy);
    layout_tiles_destroy(&tiles);
    if (status != SPREAD_OK) {
        free(mine);
        spread_held_robots(held, -count);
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
        if (p->dimension == 3)
            layout_position_3d(&p->layout, first + k, mine[k].q);
        else
            layout_position(&p->layout, first + k, mine[k].q);
    }
    int status = spread_settle(comm, ok);
    if (status != SPREAD_OK) {
        free(mine);
        return status;
    }
    spread_held_robots(held, count);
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
        if (rows->robot_z) mine[k].q[2] = rows->robot_z[k].position; /* a 3-D file's z */
    }
    int status = spread_settle(comm, ok);
    if (status != SPREAD_OK) {
        free(mine);
        return status;
    }
    spread_held_robots(held, count); /* the rows, until their owners took them */
    spread_held_robots(held, count); /* and the records */
    *out = mine;
    *count_out = count;
    return SPREAD_OK;
}

/* This rank's first robots (consecutive indices, rising with the rank; a file's: the rows
 * it read), moved by start and checked (a file's robots by their names and lines). */
int spread_make_block(const apf_comm *comm, const apf_params *p, const spread_file *rows, robot_record **out,
                      long *count_out, spread_held *held, diagnostics *diag)
{
    robot_record *mine = NULL;
    long count = 0;
    int status = rows ? make_file_block(comm, rows, &mine, &count, held, diag)
                 : p->layout.kind == LAYOUT_RANDOM ? make_random_block(comm, p, &mine, &count, held, diag)
                                                   : make_formula_block(comm, p, &mine, &count, held, diag);
    if (status != SPREAD_OK) return status;
    const double a = p->start_rotation, *offset = p->start_offset;
    if (p->dimension == 3 && (offset[0] != 0 || offset[1] != 0 || offset[2] != 0)) { /* no turn in 3-D */
        for (long k = 0; k < count; ++k) /* as a whole swarm's (config_check's apply_start_3d) */
            for (int c = 0; c < 3; ++c)
                mine[k].q[c] += offset[c];
    } else if (p->dimension != 3 && (a != 0 || offset[0] != 0 || offset[1] != 0)) {
        double centroid[2] = {0, 0};
        if (a != 0) { /* summed in index order, as one rank would: rank by rank */
            exchange_carry_receive(comm, centroid, 2);
            if (count > 0) layout_sum_positions(centroid, mine[0].q, sizeof *mine, count);
            exchange_carry_pass(comm, centroid, 2);
            centroid[0] /= (double)p->n_robots;
            centroid[1] /= (double)p->n_robots;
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
        spread_held_robots(held, -count);
        return outside > 0 ? SPREAD_FAILED : SPREAD_FAILED_ELSEWHERE;
    }
    *out = mine;
    *count_out = count;
    return SPREAD_OK;
}

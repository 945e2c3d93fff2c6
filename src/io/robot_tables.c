/* robots.dat and edges.dat (see robot_tables.h). Each rank formats its rows (its owned
 * robots, its counted edges: both in increasing global index), sends each row to the rank
 * of the contiguous block of global indices it falls in (one redistribution), orders its
 * block, and writes it at its byte offset (the sum of the lower blocks' bytes: one
 * exscan) into PATH.tmp, rank 0 the header line before it; rank 0 renames it onto PATH. */
#define _POSIX_C_SOURCE 200809L
#include "io/robot_tables.h"

#include "base/file_write.h"
#include "config/config.h"

#include <errno.h>
#include <fcntl.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* A row on its way to its block: global index, length, then its bytes. */
typedef struct row_head {
    apf_index index;
    int64_t length;
} row_head;

/* The growing bytes of this rank's rows, per destination block in increasing order. */
typedef struct rows {
    char *data;
    size_t used, size;
    long *counts; /* bytes per destination rank */
    bool failed;
} rows;

static void add_row(rows *out, apf_index index, apf_index n, int size, const char *text)
{
    size_t length = strlen(text), need = sizeof(row_head) + length;
    if (out->failed) return;
    if (out->used + need > out->size) {
        size_t grown = out->size ? out->size : 4096;
        while (grown < out->used + need)
            grown *= 2;
        char *data = realloc(out->data, grown);
        if (!data) {
            out->failed = true;
            return;
        }
        out->data = data;
        out->size = grown;
    }
    row_head head = {index, (int64_t)length};
    memcpy(out->data + out->used, &head, sizeof head);
    memcpy(out->data + out->used + sizeof head, text, length);
    out->used += need;
    out->counts[partition_block_owner(n, size, index)] += (long)need;
}

/* All of length bytes at offset of fd (short writes and EINTR retried). 0, or -1 (errno). */
static int write_at(int fd, const char *data, size_t length, long offset)
{
    for (size_t done = 0; done < length;) {
        ssize_t wrote = pwrite(fd, data + done, length - done, (off_t)(offset + (long)done));
        if (wrote < 0 && errno == EINTR) continue;
        if (wrote <= 0) return -1;
        done += (size_t)wrote;
    }
    return 0;
}

/* Collective: the rows (n in all, over the ranks) to their blocks, then the file written:
 * header, then every row in global order. 0, or -1 with error. */
static int write_table(const apf_comm *comm, const char *path, const char *header, apf_index n, rows *mine,
                       char *error, size_t size)
{
    int rank = exchange_rank(comm), ranks = exchange_size(comm);
    char *received = NULL, *block = NULL;
    long received_bytes = 0;
    apf_index first = 0, count = 0;
    partition_block(n, ranks, rank, &first, &count);
    const char **row = calloc(count > 0 ? (size_t)count : 1, sizeof *row);
    int64_t *length = calloc(count > 0 ? (size_t)count : 1, sizeof *length);
    bool ok = exchange_all_ok(comm, !mine->failed && row && length);
    if (ok) ok = exchange_redistribute(comm, mine->data, mine->counts, &received, &received_bytes) == 0;
    long bytes = rank == 0 ? (long)strlen(header) : 0;
    for (long at = 0; ok && at < received_bytes;) { /* each row in its place in the block */
        row_head head;
        memcpy(&head, received + at, sizeof head);
        row[head.index - first] = received + at + sizeof head;
        length[head.index - first] = head.length;
        bytes += head.length;
        at += (long)sizeof head + head.length;
    }
    block = ok ? malloc(bytes > 0 ? (size_t)bytes : 1) : NULL;
    if (ok) {
        long used = 0;
        if (rank == 0) memcpy(block, header, strlen(header)), used = (long)strlen(header);
        for (apf_index k = 0; block && k < count; ++k) {
            memcpy(block + used, row[k], (size_t)length[k]);
            used += length[k];
        }
    }
    free(row);
    free(length);
    ok = exchange_all_ok(comm, ok && block);
    free(received);
    if (!ok) {
        free(block);
        snprintf(error, size, "%s: out of memory writing it", path);
        return -1;
    }
    long offset = exchange_exscan_index(comm, bytes);
    char temporary[APF_PATH_MAX + 40];
    snprintf(temporary, sizeof temporary, "%s.tmp", path);
    /* rank 0 creates the temporary (cut to nothing), then every rank opens it and writes its
     * block at its offset (plain POSIX: each rank's failure is its own, agreed after each
     * step, so that no rank waits in a collective another left) */
    int fd = rank == 0 ? open(temporary, O_WRONLY | O_CREAT | O_TRUNC, 0666) : -1;
    const char *failed = fd < 0 && rank == 0 ? "cannot open for writing" : NULL;
    int code = errno;
    if (exchange_all_ok(comm, !failed) && rank != 0) {
        fd = open(temporary, O_WRONLY);
        if (fd < 0) failed = "cannot open for writing", code = errno;
    }
    if (fd >= 0) {
        if (!failed && write_at(fd, block, (size_t)bytes, offset) != 0) failed = "cannot write", code = errno;
        if (close(fd) != 0 && !failed) failed = "cannot write (close)", code = errno;
    }
    free(block);
    if (failed) snprintf(error, size, "%s: %s: %s", temporary, failed, strerror(code));
    bool written = exchange_all_ok(comm, !failed);
    int status = failed ? -1 : 0;
    if (!written && rank == 0) remove(temporary); /* whole or absent */
    if (written && rank == 0) status = file_rename_durably(temporary, path, error, size);
    return status;
}

int robot_tables_write(const apf_comm *comm, const apf_params *params, const partition *pt, const double *states,
                       const double *mass, diagnostics *diag)
{
    int ranks = exchange_size(comm);
    char path[APF_PATH_MAX + 32], error[2 * APF_PATH_MAX + 256] = "";
    char line[7 * 64 + 3 * APF_NAME_MAX + 16], a[64], b[64], c[64], d[64], e[64], f[64], g3[64];
    const bool space = params->dimension == 3;
    char name[2][APF_NAME_MAX];
    rows robots = {.counts = calloc((size_t)ranks, sizeof(long))};
    robots.failed = robots.counts == NULL;
    for (int l = 0; l < pt->n_owned; ++l) { /* owned: local order is increasing global index */
        apf_index g = pt->global[pt->offset + l];
        if (space) { /* (x, y, z, vx, vy, vz) */
            const double *y = states + 6 * (size_t)l;
            config_format_double(y[0], a, sizeof a);
            config_format_double(y[1], b, sizeof b);
            config_format_double(y[2], c, sizeof c);
            config_format_double(y[3], d, sizeof d);
            config_format_double(y[4], e, sizeof e);
            config_format_double(y[5], f, sizeof f);
            config_format_double(mass[l], g3, sizeof g3);
            snprintf(line, sizeof line, "%s %s %s %s %s %s %s %s\n", params_robot_name(params, g, name[0]), a, b, c, d,
                     e, f, g3);
            add_row(&robots, g, params->n_robots, ranks, line);
            continue;
        }
        const double *y = states + 4 * (size_t)l;
        config_format_double(y[0], a, sizeof a);
        config_format_double(y[1], b, sizeof b);
        config_format_double(y[2], c, sizeof c);
        config_format_double(y[3], d, sizeof d);
        config_format_double(mass[l], e, sizeof e);
        snprintf(line, sizeof line, "%s %s %s %s %s %s\n", params_robot_name(params, g, name[0]), a, b, c, d, e);
        add_row(&robots, g, params->n_robots, ranks, line);
    }
    snprintf(path, sizeof path, "%s/robots.dat", params->output_dir);
    int status = write_table(comm, path,
                             space ? "# name x y z vx vy vz mass (at t_start, robot index order)\n"
                                   : "# name x y vx vy mass (at t_start, robot index order)\n",
                             params->n_robots,
                             &robots, error, sizeof error);
    free(robots.data);
    free(robots.counts);

    const formation_part *part = &pt->part;
    rows edges = {.counts = calloc((size_t)ranks, sizeof(long))};
    edges.failed = edges.counts == NULL;
    for (int k = 0; k < part->n_edges; ++k) { /* in increasing global edge order */
        if (!formation_part_counts(part, k)) continue;
        config_format_double(part->edge[k].rest, a, sizeof a);
        snprintf(line, sizeof line, "%s %s %s\n", params_robot_name(params, pt->global[part->edge[k].i], name[0]),
                 params_robot_name(params, pt->global[part->edge[k].j], name[1]), a);
        add_row(&edges, formation_part_global(part, k), params->n_edges, ranks, line);
    }
    snprintf(path, sizeof path, "%s/edges.dat", params->output_dir);
    if (exchange_all_ok(comm, status == 0))
        status = write_table(comm, path, "# name_i name_j rest_length (edge order)\n", params->n_edges, &edges, error,
                             sizeof error);
    free(edges.data);
    free(edges.counts);
    if (status != 0) diagnostics_add(diag, "%s", error);
    return status;
}

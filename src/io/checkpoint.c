/* Checkpoint files (see checkpoint.h). Layout (format 3), all numbers in the writing
 * machine's byte order (the byte-order mark tells a reader on another), every part a
 * whole number of 8-byte words:
 *   0    "APFSIMCK"  magic
 *   8    uint32 version (3), uint32 byte-order mark 0x01020304
 *   16   uint64 configuration digest, uint64 file bytes
 *   32   uint64 head checksum, uint64 states checksum
 *   48   int64 step, float64 t, int64 n_robots, n_ranks, sections K, configuration text bytes L
 *   96   K entries: char name[16] (NUL-padded), int64 size (bytes per copy), int64 copies
 *   96 + 32 K  each section's copies x size bytes, in the table's order (rank r writes
 *        copy r of a per-rank section, rank 0 a one-copy section)
 *        the canonical configuration text, NUL-padded to a multiple of 8 (rank 0)
 *   S    float64 states[n_robots][4]             (each robot's owner, at S + 32 k; a 3-D
 *                                                run's [n_robots][6] at S + 48 k)
 * A checksum is the sum mod 2^64 of mix(i, w) over the 8-byte words w at word index i of
 * its part (the head: bytes 0 .. S but for the two checksum words; the states: S .. end),
 * mix a bijection of w for each i: each rank sums the words it writes (or reads), a
 * reduction adds the ranks' sums, and the result is the same on any number of ranks. */
#define _POSIX_C_SOURCE 200809L
#include "io/checkpoint.h"

#include "config/config.h"
#include "base/file_write.h"
#include "base/util.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* The resolved configuration without the keys that do not change the numbers. */
static char *canonical_configuration(const apf_params *params, size_t *length)
{
    apf_params copy = *params; /* shallow: only written, never freed */
    copy.output_dir[0] = '\0';
    copy.checkpoint_every = 0;
    copy.exchange = EXCHANGE_AUTO;
    copy.stability = params->dimension == 3 ? STABILITY_IGNORE : STABILITY_WARN; /* 3-D: the only one (config_check) */
    char *text = NULL;
    FILE *stream = open_memstream(&text, length);
    if (!stream) return NULL;
    config_write_resolved(stream, &copy);
    if (fclose(stream) != 0) {
        free(text);
        return NULL;
    }
    /* the first line names the file it was read from */
    char *body = strchr(text, '\n');
    if (body) {
        *length -= (size_t)(body + 1 - text);
        memmove(text, body + 1, *length + 1);
    }
    return text;
}

static uint64_t fnv1a(const char *text, size_t length)
{
    uint64_t hash = 1469598103934665603ull;
    for (size_t i = 0; i < length; ++i) {
        hash ^= (unsigned char)text[i];
        hash *= 1099511628211ull;
    }
    return hash;
}

uint64_t checkpoint_config_digest(const apf_params *params)
{
    size_t length = 0;
    char *text = canonical_configuration(params, &length);
    uint64_t digest = text ? fnv1a(text, length) : 0;
    free(text);
    return digest;
}

void checkpoint_path(const apf_params *params, char *path, size_t size)
{
    snprintf(path, size, "%s/checkpoint.bin", params->output_dir);
}

/* ------------------------------------------------------------------------------------ */
/* The layout and its checksums                                                          */
/* ------------------------------------------------------------------------------------ */

enum { VERSION = 3, FIELDS_AT = 48, TABLE_AT = 96, ENTRY_BYTES = 32, HEAD_SUM_WORD = 4, STATES_SUM_WORD = 5 };
static const char MAGIC[8] = {'A', 'P', 'F', 'S', 'I', 'M', 'C', 'K'};
static const uint32_t BYTE_ORDER_MARK = 0x01020304u;

void checkpoint_put_long(unsigned char *bytes, long k, int64_t value) { memcpy(bytes + 8 * k, &value, 8); }
void checkpoint_put_double(unsigned char *bytes, long k, double value) { memcpy(bytes + 8 * k, &value, 8); }
int64_t checkpoint_get_long(const unsigned char *bytes, long k)
{
    int64_t value;
    memcpy(&value, bytes + 8 * k, sizeof value);
    return value;
}
double checkpoint_get_double(const unsigned char *bytes, long k)
{
    double value;
    memcpy(&value, bytes + 8 * k, sizeof value);
    return value;
}

static long padded(long bytes) { return (bytes + 7) / 8 * 8; }

/* The checksum terms of bytes (a multiple of 8) lying at file offset at. */
static uint64_t sum_words(const void *bytes, long length, long at)
{
    uint64_t sum = 0;
    const unsigned char *data = bytes;
    for (long k = 0; k + 8 <= length; k += 8) {
        uint64_t word, index = (uint64_t)((at + k) / 8);
        memcpy(&word, data + k, sizeof word);
        if (index != HEAD_SUM_WORD && index != STATES_SUM_WORD) sum += apf_mix64(word ^ apf_mix64(index));
    }
    return sum;
}

/* A robot's bytes in the states: 32 (x, y, vx, vy), 48 in 3-D. */
static long share_robot_bytes(const checkpoint_share *share) { return share->stride == 6 ? 48 : 32; }
static long params_robot_bytes(const apf_params *params) { return params->dimension == 3 ? 48 : 32; }

/* The pieces of a share's states: runs of consecutive global indices (offsets, lengths). */
static int state_runs(const checkpoint_share *share, long at, long *offsets, long *lengths)
{
    int n = 0;
    const long bytes = share_robot_bytes(share);
    for (int l = 0; l < share->count; ++l) {
        long where = at + bytes * share->global[l];
        if (n > 0 && offsets[n - 1] + lengths[n - 1] == where) {
            lengths[n - 1] += bytes;
        } else {
            offsets[n] = where;
            lengths[n++] = bytes;
        }
    }
    return n;
}

/* The states' checksum terms of a share. */
static uint64_t sum_states(const checkpoint_share *share, long at)
{
    uint64_t sum = 0;
    const long bytes = share_robot_bytes(share);
    for (int l = 0; l < share->count; ++l)
        sum += sum_words(share->states + (size_t)(bytes / 8) * (size_t)l, bytes, at + bytes * share->global[l]);
    return sum;
}

/* ------------------------------------------------------------------------------------ */
/* Writing                                                                               */
/* ------------------------------------------------------------------------------------ */

/* A rank's pieces of the file, in file order: where each lies and its bytes, one after
 * the other in data. */
typedef struct pieces {
    int n;
    long *offsets, *lengths;
    unsigned char *data;
    size_t used;
    uint64_t head_sum; /* the checksum terms of the head's pieces */
} pieces;

/* Appends length bytes (a multiple of 8; NULL: zeros) at file offset at. */
static void add_piece(pieces *p, long at, const void *bytes, long length)
{
    if (length <= 0) return;
    if (bytes) memcpy(p->data + p->used, bytes, (size_t)length);
    p->head_sum += sum_words(p->data + p->used, length, at);
    if (p->n > 0 && p->offsets[p->n - 1] + p->lengths[p->n - 1] == at) {
        p->lengths[p->n - 1] += length;
    } else {
        p->offsets[p->n] = at;
        p->lengths[p->n++] = length;
    }
    p->used += (size_t)length;
}

/* Rank 0's header and section table (TABLE_AT + 32 n bytes) but for its checksums. */
static void fill_header(unsigned char *head, const checkpoint *ck, const checkpoint_piece *sections, int n,
                        uint64_t digest, long file_bytes, long text_length, long n_ranks)
{
    uint32_t version = VERSION;
    memcpy(head, MAGIC, sizeof MAGIC);
    memcpy(head + 8, &version, sizeof version);
    memcpy(head + 12, &BYTE_ORDER_MARK, sizeof BYTE_ORDER_MARK);
    memcpy(head + 16, &digest, sizeof digest);
    checkpoint_put_long(head, 3, file_bytes);
    checkpoint_put_long(head, 6, ck->step);
    checkpoint_put_double(head, 7, ck->t);
    checkpoint_put_long(head, 8, ck->n_robots);
    checkpoint_put_long(head, 9, n_ranks);
    checkpoint_put_long(head, 10, n);
    checkpoint_put_long(head, 11, text_length);
    for (int k = 0; k < n; ++k) {
        unsigned char *entry = head + TABLE_AT + ENTRY_BYTES * k;
        snprintf((char *)entry, CHECKPOINT_NAME_MAX, "%s", sections[k].section->name);
        checkpoint_put_long(entry, 2, sections[k].section->size);
        checkpoint_put_long(entry, 3, sections[k].section->per_rank ? n_ranks : 1);
    }
}

/* Whether every rank's ok holds; else the lowest failing rank keeps its message and
 * returns -1, the others 0 (*go false everywhere). */
static int agreed(const apf_comm *comm, int status, bool *go)
{
    int failing = exchange_first_failure(comm, status == 0);
    *go = failing < 0;
    return failing >= 0 && failing == exchange_rank(comm) ? -1 : 0;
}

int checkpoint_write(const apf_comm *comm, const apf_params *params, const checkpoint *ck,
                     const checkpoint_piece *sections, int n, const checkpoint_share *share, diagnostics *diag)
{
    int rank = exchange_rank(comm), ranks = exchange_size(comm);
    bool root = rank == 0, go = true;
    char path[APF_PATH_MAX + 32], temporary[APF_PATH_MAX + 40], error[2 * APF_PATH_MAX + 256] = "";
    checkpoint_path(params, path, sizeof path);
    snprintf(temporary, sizeof temporary, "%s.tmp", path);
    /* rank 0 writes the text; every rank needs its length (the offsets) */
    size_t text_length = 0;
    char *text = root ? canonical_configuration(params, &text_length) : NULL;
    text_length = (size_t)exchange_sum_index(comm, text ? (apf_index)text_length : 0);
    long table_bytes = TABLE_AT + ENTRY_BYTES * (long)n, sections_bytes = 0, mine = 0;
    for (int k = 0; k < n; ++k) {
        long size = sections[k].section->size;
        sections_bytes += sections[k].section->per_rank ? size * ranks : size;
        mine += sections[k].section->per_rank || root ? size : 0;
    }
    long first_text = table_bytes + sections_bytes, text_bytes = padded((long)text_length);
    long first_state = first_text + text_bytes;
    const long robot_bytes = share_robot_bytes(share);
    long file_bytes = first_state + robot_bytes * ck->n_robots;
    int most = share->count + n + 3;
    size_t own_bytes = (size_t)(root ? table_bytes + text_bytes : 0) + (size_t)mine + (size_t)robot_bytes * (size_t)share->count;
    pieces p = {.offsets = malloc((size_t)most * sizeof *p.offsets), .lengths = malloc((size_t)most * sizeof *p.lengths),
                .data = calloc(own_bytes > 0 ? own_bytes : 1, 1)};
    int status = (text || !root) && p.offsets && p.lengths && p.data && n <= CHECKPOINT_SECTIONS_MAX ? 0 : -1;
    if (status != 0) diagnostics_add(diag, "%s: out of memory writing the checkpoint", temporary);
    int status_agreed = agreed(comm, status, &go);
    uint64_t head_sum = 0, states_sum = 0;
    if (go) {
        if (root) {
            fill_header(p.data, ck, sections, n, fnv1a(text, text_length), file_bytes, (long)text_length, ranks);
            add_piece(&p, 0, NULL, table_bytes);
        }
        long at = table_bytes;
        for (int k = 0; k < n; ++k) {
            const checkpoint_section *section = sections[k].section;
            if (section->per_rank) add_piece(&p, at + rank * section->size, sections[k].bytes, section->size);
            else if (root) add_piece(&p, at, sections[k].bytes, section->size);
            at += section->per_rank ? section->size * ranks : section->size;
        }
        if (root && text_bytes > 0) {
            memcpy(p.data + p.used, text, text_length); /* the padding stays 0 */
            add_piece(&p, first_text, NULL, text_bytes);
        }
        head_sum = p.head_sum;
        memcpy(p.data + p.used, share->states, (size_t)robot_bytes * (size_t)share->count);
        p.n += state_runs(share, first_state, p.offsets + p.n, p.lengths + p.n);
        states_sum = sum_states(share, first_state);
        head_sum = exchange_sum_u64(comm, head_sum);
        states_sum = exchange_sum_u64(comm, states_sum);
        if (root) {
            memcpy(p.data + 8 * HEAD_SUM_WORD, &head_sum, sizeof head_sum);
            memcpy(p.data + 8 * STATES_SUM_WORD, &states_sum, sizeof states_sum);
        }
    }
    free(text);
    apf_file *file = NULL;
    if (go) {
        file = exchange_file_open(comm, temporary, true, error, sizeof error);
        status_agreed = agreed(comm, file ? 0 : -1, &go);
    }
    if (go)
        status_agreed = agreed(
            comm, exchange_file_write_at_all(comm, file, p.n, p.offsets, p.lengths, p.data, error, sizeof error), &go);
    if (go) status_agreed = agreed(comm, exchange_file_sync(comm, file, error, sizeof error), &go);
    if (file) {
        int closed = exchange_file_close(comm, file, error, sizeof error);
        if (go) status_agreed = agreed(comm, closed, &go);
    }
    free(p.offsets);
    free(p.lengths);
    free(p.data);
    /* every rank's bytes are on the disk: rank 0 puts the whole file in place */
    if (go) status_agreed = agreed(comm, root ? file_rename_durably(temporary, path, error, sizeof error) : 0, &go);
    else if (root && file) remove(temporary); /* no part of a checkpoint is left behind */
    if (status_agreed != 0 && error[0]) diagnostics_add(diag, "%s", error);
    return status_agreed;
}

/* ------------------------------------------------------------------------------------ */
/* Reading                                                                               */
/* ------------------------------------------------------------------------------------ */

/* The first line where the two configurations differ, for the message. */
static void first_difference(const char *mine, size_t mine_length, const char *theirs, size_t theirs_length,
                             char *out, size_t size)
{
    size_t a = 0, b = 0;
    while (a < mine_length && b < theirs_length) {
        size_t ea = a, eb = b;
        while (ea < mine_length && mine[ea] != '\n')
            ++ea;
        while (eb < theirs_length && theirs[eb] != '\n')
            ++eb;
        if (ea - a != eb - b || memcmp(mine + a, theirs + b, ea - a) != 0) {
            snprintf(out, size, "\"%.*s\" in the checkpoint, \"%.*s\" in CONFIG", (int)(eb - b > 200 ? 200 : eb - b),
                     theirs + b, (int)(ea - a > 200 ? 200 : ea - a), mine + a);
            return;
        }
        a = ea + 1;
        b = eb + 1;
    }
    snprintf(out, size, "one is longer");
}

/* Reads length bytes at offset into buffer; false on a short read. */
static bool read_fully(int fd, unsigned char *buffer, size_t length, off_t offset)
{
    size_t done = 0;
    while (done < length) {
        ssize_t got = pread(fd, buffer + done, length - done, offset + (off_t)done);
        if (got < 0 && errno == EINTR) continue;
        if (got <= 0) return false;
        done += (size_t)got;
    }
    return true;
}

/* The head (bytes 0 .. the states) of the checkpoint at path, read and checked: its
 * format, length, section table and head checksum. ck gets the header's fields and the
 * sections (pointing into the head, which ck->head owns), *text the configuration text
 * inside the head. -1 with the problem in diag (nothing to free then). */
static int read_head(const char *path, checkpoint *ck, const char **text, long *text_length, uint64_t *digest,
                     diagnostics *diag)
{
    memset(ck, 0, sizeof *ck);
    int fd = open(path, O_RDONLY);
    struct stat info;
    if (fd < 0 || fstat(fd, &info) != 0) {
        diagnostics_add(diag, "%s: cannot open the checkpoint: %s", path, strerror(errno));
        if (fd >= 0) close(fd);
        return -1;
    }
    unsigned char header[TABLE_AT];
    unsigned char *head = NULL;
    ssize_t got = pread(fd, header, sizeof header, 0);
    uint32_t version = 0, mark = 0;
    long announced = 0, size = (long)info.st_size;
    if (got >= 8 && memcmp(header, MAGIC, sizeof MAGIC) != 0) {
        diagnostics_add(diag, "%s: not an apfsim checkpoint (it does not begin with \"APFSIMCK\")", path);
        goto fail;
    }
    if (got >= 16) {
        memcpy(&version, header + 8, sizeof version);
        memcpy(&mark, header + 12, sizeof mark);
        if (mark != BYTE_ORDER_MARK) {
            diagnostics_add(diag, "%s: checkpoint of another byte order; this apfsim reads its own machine's", path);
            goto fail;
        }
        if (version != VERSION) {
            diagnostics_add(diag,
                            "%s: checkpoint format %u, written by %s apfsim; this apfsim reads format %d only "
                            "(continue the run with the apfsim that wrote it, or run it again from the start)",
                            path, (unsigned)version, version < VERSION ? "an earlier" : "a later", VERSION);
            goto fail;
        }
    }
    if (got >= 32) announced = (long)checkpoint_get_long(header, 3);
    if (got != (ssize_t)sizeof header || announced != size) {
        diagnostics_add(diag,
                        "%s: truncated or damaged checkpoint: %lld bytes, its header announces %ld (an interrupted "
                        "copy?)",
                        path, (long long)info.st_size, announced);
        goto fail;
    }
    memcpy(digest, header + 16, sizeof *digest);
    ck->step = (long)checkpoint_get_long(header, 6);
    ck->t = checkpoint_get_double(header, 7);
    ck->n_robots = checkpoint_get_long(header, 8);
    ck->n_ranks = (long)checkpoint_get_long(header, 9);
    long n = (long)checkpoint_get_long(header, 10);
    *text_length = (long)checkpoint_get_long(header, 11);
    bool fits = ck->n_robots > 0 && ck->n_ranks > 0 && ck->step >= 0 && n >= 0 && n <= CHECKPOINT_SECTIONS_MAX &&
                *text_length >= 0 && ck->n_robots <= size / 32 && ck->n_ranks <= size / 8 && *text_length <= size;
    long table_bytes = TABLE_AT + ENTRY_BYTES * n;
    unsigned char table[TABLE_AT + ENTRY_BYTES * CHECKPOINT_SECTIONS_MAX];
    if (fits && !read_fully(fd, table, (size_t)table_bytes, 0)) fits = false;
    long at = table_bytes;
    for (long k = 0; fits && k < n; ++k) {
        const unsigned char *entry = table + TABLE_AT + ENTRY_BYTES * k;
        long bytes = (long)checkpoint_get_long(entry, 2), copies = (long)checkpoint_get_long(entry, 3);
        fits = memchr(entry, '\0', CHECKPOINT_NAME_MAX) && bytes >= 0 && bytes % 8 == 0 && bytes <= size &&
               (copies == 1 || copies == ck->n_ranks) && copies <= size / (bytes > 0 ? bytes : 1) &&
               at <= size - copies * bytes;
        if (!fits) break;
        memcpy(ck->names[k], entry, CHECKPOINT_NAME_MAX);
        ck->data[k] = (checkpoint_data){.bytes = NULL, .size = bytes, .copies = copies};
        at += copies * bytes;
    }
    long first_text = at;
    ck->states_at = fits ? first_text + padded(*text_length) : 0;
    /* 32 bytes a robot, 48 in 3-D (checkpoint_read holds it against the run's dimension) */
    ck->robot_bytes = fits && ck->states_at + 48 * ck->n_robots == size ? 48 : 32;
    if (!fits || ck->states_at > size || ck->states_at + ck->robot_bytes * ck->n_robots != size) {
        diagnostics_add(diag, "%s: damaged checkpoint (its lengths do not add up)", path);
        goto fail;
    }
    head = malloc((size_t)ck->states_at);
    if (!head || !read_fully(fd, head, (size_t)ck->states_at, 0)) {
        diagnostics_add(diag, "%s: cannot read the checkpoint%s%s", path, head ? ": " : " (out of memory)",
                        head ? strerror(errno) : "");
        goto fail;
    }
    uint64_t recorded, computed = sum_words(head, ck->states_at, 0);
    memcpy(&recorded, head + 8 * HEAD_SUM_WORD, sizeof recorded);
    memcpy(&ck->states_sum, head + 8 * STATES_SUM_WORD, sizeof ck->states_sum);
    if (computed != recorded) {
        diagnostics_add(diag, "%s: corrupted checkpoint: checksum %016llx of its head, the file records %016llx", path,
                        (unsigned long long)computed, (unsigned long long)recorded);
        goto fail;
    }
    close(fd);
    at = table_bytes;
    for (long k = 0; k < n; ++k) {
        ck->data[k].bytes = head + at;
        at += ck->data[k].copies * ck->data[k].size;
    }
    ck->n_sections = (int)n;
    ck->head = head;
    snprintf(ck->path, sizeof ck->path, "%s", path);
    *text = (const char *)head + first_text;
    return 0;
fail:
    free(head);
    close(fd);
    memset(ck, 0, sizeof *ck);
    return -1;
}

char *checkpoint_read_config(const char *path, diagnostics *diag)
{
    checkpoint ck;
    const char *text = NULL;
    long length = 0;
    uint64_t digest = 0;
    if (read_head(path, &ck, &text, &length, &digest, diag) != 0) return NULL;
    char *copy = malloc((size_t)length + 1);
    if (copy) {
        memcpy(copy, text, (size_t)length);
        copy[length] = '\0';
    } else {
        diagnostics_add(diag, "%s: out of memory reading the checkpoint", path);
    }
    checkpoint_destroy(&ck);
    return copy;
}

int checkpoint_read(const char *path, const apf_params *params, checkpoint *ck, diagnostics *diag)
{
    const char *theirs = NULL;
    long text_length = 0;
    uint64_t digest = 0;
    if (read_head(path, ck, &theirs, &text_length, &digest, diag) != 0) return -1;
    size_t mine_length = 0;
    char *mine = canonical_configuration(params, &mine_length);
    if (!mine) {
        diagnostics_add(diag, "%s: out of memory reading the checkpoint", path);
        goto fail;
    }
    if (digest != fnv1a(mine, mine_length) || (size_t)text_length != mine_length ||
        memcmp(theirs, mine, mine_length) != 0) {
        char difference[512];
        first_difference(mine, mine_length, theirs, (size_t)text_length, difference, sizeof difference);
        diagnostics_add(diag,
                        "%s: the checkpoint was written by another configuration (first difference: %s); "
                        "restart with the configuration that wrote it",
                        path, difference);
        free(mine);
        goto fail;
    }
    free(mine);
    if (ck->robot_bytes != params_robot_bytes(params)) {
        diagnostics_add(diag, "%s: its states have %ld bytes a robot, a %d-D run's have %ld (simulation.dimension)", path,
                        ck->robot_bytes, params->dimension, params_robot_bytes(params));
        goto fail;
    }
    if (ck->n_robots != params->n_robots || ck->step > params->steps) {
        diagnostics_add(diag, "%s: the checkpoint holds %" PRId64 " robots at step %ld; CONFIG has %" PRId64 " robots and %ld steps",
                        path, ck->n_robots, ck->step, params->n_robots, params->steps);
        goto fail;
    }
    return 0;
fail:
    checkpoint_destroy(ck);
    return -1;
}

int checkpoint_find(const checkpoint *ck, const checkpoint_section *section, checkpoint_data *data,
                    diagnostics *diag)
{
    for (int k = 0; k < ck->n_sections; ++k) {
        if (strcmp(ck->names[k], section->name) != 0) continue;
        long copies = section->per_rank ? ck->n_ranks : 1;
        if (ck->data[k].size != section->size || ck->data[k].copies != copies) {
            diagnostics_add(diag, "%s: the checkpoint's section \"%s\" has %ld x %ld bytes, this apfsim's %ld x %ld",
                            ck->path, section->name, ck->data[k].copies, ck->data[k].size, copies, section->size);
            return -1;
        }
        *data = ck->data[k];
        return 0;
    }
    diagnostics_add(diag, "%s: the checkpoint has no section \"%s\"", ck->path, section->name);
    return -1;
}

int checkpoint_read_states(const apf_comm *comm, const checkpoint *ck, checkpoint_share *share, diagnostics *diag)
{
    char error[2 * APF_PATH_MAX + 256] = "";
    bool go = true;
    long *offsets = malloc((size_t)(share->count > 0 ? share->count : 1) * sizeof *offsets);
    long *lengths = malloc((size_t)(share->count > 0 ? share->count : 1) * sizeof *lengths);
    int status = offsets && lengths ? 0 : -1;
    if (status != 0) snprintf(error, sizeof error, "%s: out of memory reading the checkpoint", ck->path);
    status = agreed(comm, status, &go);
    apf_file *file = NULL;
    if (go) {
        file = exchange_file_open(comm, ck->path, false, error, sizeof error);
        status = agreed(comm, file ? 0 : -1, &go);
    }
    if (go) {
        int n = state_runs(share, ck->states_at, offsets, lengths);
        status = agreed(comm, exchange_file_read_at_all(comm, file, n, offsets, lengths, share->states, error,
                                                        sizeof error), &go);
    }
    if (file) exchange_file_close(comm, file, error, sizeof error); /* read only: nothing to lose */
    free(offsets);
    free(lengths);
    if (go) {
        uint64_t computed = exchange_sum_u64(comm, sum_states(share, ck->states_at));
        if (computed != ck->states_sum && exchange_rank(comm) == 0) {
            snprintf(error, sizeof error,
                     "%s: corrupted checkpoint: checksum %016llx of its states, the file records %016llx", ck->path,
                     (unsigned long long)computed, (unsigned long long)ck->states_sum);
            status = -1;
        }
    }
    if (status != 0) diagnostics_add(diag, "%s", error);
    return status;
}

void checkpoint_destroy(checkpoint *ck)
{
    free(ck->head);
    memset(ck, 0, sizeof *ck);
}

/* Checkpoint files (see checkpoint.h). Layout (format 2), all numbers in the writing
 * machine's byte order (the byte-order mark tells a reader on another), every part a
 * whole number of 8-byte words:
 *   0    "APFSIMCK"  magic
 *   8    uint32 version (2), uint32 byte-order mark 0x01020304
 *   16   uint64 configuration digest, uint64 file bytes
 *   32   uint64 head checksum, uint64 states checksum
 *   48   int64 step, float64 t, int64 n_robots, rows, budget_rows, n_ranks, blob_doubles,
 *        configuration text bytes L; float64 metrics[3], int64 metrics_at[3][2], int64 stats[6]
 *   232  float64 blobs[n_ranks][blob_doubles]   (rank r writes its own)
 *        the canonical configuration text, NUL-padded to a multiple of 8 (rank 0)
 *   S    float64 states[n_robots][4]             (each robot's owner, at S + 32 k)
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
    copy.stability = STABILITY_WARN;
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

enum { VERSION = 2, FIELDS_AT = 48, BLOBS_AT = 232, HEAD_SUM_WORD = 4, STATES_SUM_WORD = 5 };
static const char MAGIC[8] = {'A', 'P', 'F', 'S', 'I', 'M', 'C', 'K'};
static const uint32_t BYTE_ORDER_MARK = 0x01020304u;

static long padded(long bytes) { return (bytes + 7) / 8 * 8; }
/* The byte where the text begins and where the states do. */
static long text_at(long n_ranks, long blob_doubles) { return BLOBS_AT + n_ranks * blob_doubles * 8; }
static long states_at(long n_ranks, long blob_doubles, long text_length)
{
    return text_at(n_ranks, blob_doubles) + padded(text_length);
}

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

/* The pieces of a share's states: runs of consecutive global indices (offsets, lengths). */
static int state_runs(const checkpoint_share *share, long at, long *offsets, long *lengths)
{
    int n = 0;
    for (int l = 0; l < share->count; ++l) {
        long where = at + 32L * share->global[l];
        if (n > 0 && offsets[n - 1] + lengths[n - 1] == where) {
            lengths[n - 1] += 32;
        } else {
            offsets[n] = where;
            lengths[n++] = 32;
        }
    }
    return n;
}

/* The states' checksum terms of a share. */
static uint64_t sum_states(const checkpoint_share *share, long at)
{
    uint64_t sum = 0;
    for (int l = 0; l < share->count; ++l)
        sum += sum_words(share->states + 4 * (size_t)l, 32, at + 32L * share->global[l]);
    return sum;
}

/* ------------------------------------------------------------------------------------ */
/* Writing                                                                               */
/* ------------------------------------------------------------------------------------ */

static void put_long(unsigned char *at, long value)
{
    int64_t v = value;
    memcpy(at, &v, sizeof v);
}

/* Rank 0's header (BLOBS_AT bytes) but for its checksums. */
static void fill_header(unsigned char *head, const checkpoint *ck, uint64_t digest, long file_bytes, long text_length)
{
    uint32_t version = VERSION;
    memcpy(head, MAGIC, sizeof MAGIC);
    memcpy(head + 8, &version, sizeof version);
    memcpy(head + 12, &BYTE_ORDER_MARK, sizeof BYTE_ORDER_MARK);
    memcpy(head + 16, &digest, sizeof digest);
    put_long(head + 24, file_bytes);
    unsigned char *at = head + FIELDS_AT;
    put_long(at, ck->step);
    memcpy(at + 8, &ck->t, sizeof ck->t);
    long fields[] = {ck->n_robots, ck->rows, ck->budget_rows, ck->n_ranks, ck->blob_doubles, text_length};
    at += 16;
    for (size_t i = 0; i < sizeof fields / sizeof *fields; ++i, at += 8)
        put_long(at, fields[i]);
    memcpy(at, ck->metrics, sizeof ck->metrics);
    at += sizeof ck->metrics;
    for (int m = 0; m < CHECKPOINT_METRICS; ++m)
        for (int k = 0; k < 2; ++k, at += 8)
            put_long(at, ck->metrics_at[m][k]);
    for (int i = 0; i < CHECKPOINT_STATS; ++i, at += 8)
        put_long(at, ck->stats[i]);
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
                     const checkpoint_share *share, diagnostics *diag)
{
    bool root = exchange_rank(comm) == 0, go = true;
    char path[APF_PATH_MAX + 32], temporary[APF_PATH_MAX + 40], error[2 * APF_PATH_MAX + 256] = "";
    checkpoint_path(params, path, sizeof path);
    snprintf(temporary, sizeof temporary, "%s.tmp", path);
    /* rank 0 writes the text; every rank needs its length (the offsets) */
    size_t text_length = 0;
    char *text = root ? canonical_configuration(params, &text_length) : NULL;
    text_length = (size_t)exchange_sum_index(comm, text ? (long)text_length : 0);
    long blob_bytes = ck->blob_doubles * 8, text_bytes = padded((long)text_length);
    long first_text = text_at(ck->n_ranks, ck->blob_doubles);
    long first_state = states_at(ck->n_ranks, ck->blob_doubles, (long)text_length);
    long file_bytes = first_state + 32 * ck->n_robots;
    /* this rank's pieces in file order: (rank 0's header and) its blob, (rank 0's text),
     * its states' runs; their bytes one after the other */
    int most = share->count + 3;
    long *offsets = malloc((size_t)most * sizeof *offsets), *lengths = malloc((size_t)most * sizeof *lengths);
    size_t own_bytes = (root ? BLOBS_AT + (size_t)text_bytes : 0) + (size_t)blob_bytes + 32 * (size_t)share->count;
    unsigned char *data = calloc(own_bytes > 0 ? own_bytes : 1, 1);
    int status = (text || !root) && offsets && lengths && data ? 0 : -1;
    if (status != 0) diagnostics_add(diag, "%s: out of memory writing the checkpoint", temporary);
    int status_agreed = agreed(comm, status, &go);
    int n = 0;
    size_t used = 0;
    uint64_t head_sum = 0, states_sum = 0;
    if (go) {
        long blob_at = BLOBS_AT + exchange_rank(comm) * blob_bytes;
        if (root) {
            fill_header(data, ck, fnv1a(text, text_length), file_bytes, (long)text_length);
            offsets[n] = 0, lengths[n++] = BLOBS_AT;
            used = BLOBS_AT;
        }
        if (blob_bytes > 0) memcpy(data + used, share->blob, (size_t)blob_bytes);
        if (root && blob_bytes > 0) lengths[0] += blob_bytes; /* rank 0's blob follows the header */
        else if (blob_bytes > 0) offsets[n] = blob_at, lengths[n++] = blob_bytes;
        used += (size_t)blob_bytes;
        if (root && text_bytes > 0) {
            memcpy(data + used, text, text_length); /* the padding stays 0 */
            offsets[n] = first_text, lengths[n++] = text_bytes;
            if (n == 2 && offsets[0] + lengths[0] == first_text) lengths[0] += text_bytes, --n; /* one rank */
            used += (size_t)text_bytes;
        }
        if (root) /* the header and its blob at 0, the text at first_text */
            head_sum = sum_words(data, BLOBS_AT + blob_bytes, 0) +
                       sum_words(data + BLOBS_AT + blob_bytes, text_bytes, first_text);
        else
            head_sum = sum_words(data, blob_bytes, blob_at);
        memcpy(data + used, share->states, 32 * (size_t)share->count);
        n += state_runs(share, first_state, offsets + n, lengths + n);
        states_sum = sum_states(share, first_state);
        head_sum = exchange_sum_u64(comm, head_sum);
        states_sum = exchange_sum_u64(comm, states_sum);
        if (root) {
            memcpy(data + 8 * HEAD_SUM_WORD, &head_sum, sizeof head_sum);
            memcpy(data + 8 * STATES_SUM_WORD, &states_sum, sizeof states_sum);
        }
    }
    free(text);
    apf_file *file = NULL;
    if (go) {
        file = exchange_file_open(comm, temporary, true, error, sizeof error);
        status_agreed = agreed(comm, file ? 0 : -1, &go);
    }
    if (go) status_agreed = agreed(comm, exchange_file_write_at_all(comm, file, n, offsets, lengths, data, error, sizeof error), &go);
    if (go) status_agreed = agreed(comm, exchange_file_sync(comm, file, error, sizeof error), &go);
    if (file) {
        int closed = exchange_file_close(comm, file, error, sizeof error);
        if (go) status_agreed = agreed(comm, closed, &go);
    }
    free(offsets);
    free(lengths);
    free(data);
    /* every rank's bytes are on the disk: rank 0 puts the whole file in place */
    if (go) status_agreed = agreed(comm, root ? file_rename_durably(temporary, path, error, sizeof error) : 0, &go);
    else if (root && file) remove(temporary); /* no part of a checkpoint is left behind */
    if (status_agreed != 0 && error[0]) diagnostics_add(diag, "%s", error);
    return status_agreed;
}

/* ------------------------------------------------------------------------------------ */
/* Reading                                                                               */
/* ------------------------------------------------------------------------------------ */

static long get_long(const unsigned char *at)
{
    int64_t v;
    memcpy(&v, at, sizeof v);
    return (long)v;
}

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


/* The head (bytes 0 .. the states) of the checkpoint at path, read and checked: its
 * format, length and head checksum. ck gets the header's fields (no blobs), *text the
 * configuration text inside the head. NULL with the problem in diag. */
static unsigned char *read_head(const char *path, checkpoint *ck, const char **text, long *text_length,
                                uint64_t *digest, diagnostics *diag)
{
    int fd = open(path, O_RDONLY);
    struct stat info;
    if (fd < 0 || fstat(fd, &info) != 0) {
        diagnostics_add(diag, "%s: cannot open the checkpoint: %s", path, strerror(errno));
        if (fd >= 0) close(fd);
        return NULL;
    }
    unsigned char header[BLOBS_AT];
    unsigned char *head = NULL;
    ssize_t got = pread(fd, header, sizeof header, 0);
    uint32_t version = 0, mark = 0;
    long announced = 0;
    if (got >= 8 && memcmp(header, MAGIC, sizeof MAGIC) != 0) {
        diagnostics_add(diag, "%s: not an apfsim checkpoint (it does not begin with \"APFSIMCK\")", path);
        goto fail;
    }
    if (got >= 16) {
        memcpy(&version, header + 8, sizeof version);
        memcpy(&mark, header + 12, sizeof mark);
        if (version != VERSION || mark != BYTE_ORDER_MARK) {
            diagnostics_add(diag, "%s: checkpoint format %u%s; this apfsim reads format %d", path, (unsigned)version,
                            mark != BYTE_ORDER_MARK ? " of another byte order" : "", VERSION);
            goto fail;
        }
    }
    if (got >= 32) announced = get_long(header + 24);
    if (got != (ssize_t)sizeof header || announced != (long)info.st_size) {
        diagnostics_add(diag,
                        "%s: truncated or damaged checkpoint: %lld bytes, its header announces %ld (an interrupted "
                        "copy?)",
                        path, (long long)info.st_size, announced);
        goto fail;
    }
    memcpy(digest, header + 16, sizeof *digest);
    const unsigned char *at = header + FIELDS_AT;
    ck->step = get_long(at);
    memcpy(&ck->t, at + 8, sizeof ck->t);
    ck->n_robots = get_long(at + 16);
    ck->rows = get_long(at + 24);
    ck->budget_rows = get_long(at + 32);
    ck->n_ranks = get_long(at + 40);
    ck->blob_doubles = get_long(at + 48);
    *text_length = get_long(at + 56);
    at += 64;
    memcpy(ck->metrics, at, sizeof ck->metrics);
    at += sizeof ck->metrics;
    for (int m = 0; m < CHECKPOINT_METRICS; ++m, at += 16) {
        ck->metrics_at[m][0] = get_long(at);
        ck->metrics_at[m][1] = get_long(at + 8);
    }
    for (int i = 0; i < CHECKPOINT_STATS; ++i, at += 8)
        ck->stats[i] = get_long(at);
    long size = (long)info.st_size;
    bool fits = ck->n_robots > 0 && ck->n_ranks > 0 && ck->blob_doubles >= 0 && *text_length >= 0 && ck->step >= 0 &&
                ck->rows >= 0 && ck->budget_rows >= 0 && ck->n_robots <= size / 32 &&
                ck->n_ranks <= size / 8 && ck->blob_doubles <= size / 8 && ck->n_ranks * ck->blob_doubles <= size / 8 &&
                *text_length <= size;
    ck->states_at = fits ? states_at(ck->n_ranks, ck->blob_doubles, *text_length) : 0;
    if (!fits || ck->states_at + 32 * ck->n_robots != size) {
        diagnostics_add(diag, "%s: damaged checkpoint (its lengths do not add up)", path);
        goto fail;
    }
    head = malloc((size_t)ck->states_at);
    size_t done = 0;
    while (head && done < (size_t)ck->states_at) {
        got = pread(fd, head + done, (size_t)ck->states_at - done, (off_t)done);
        if (got < 0 && errno == EINTR) continue;
        if (got <= 0) break;
        done += (size_t)got;
    }
    if (!head || done != (size_t)ck->states_at) {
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
    snprintf(ck->path, sizeof ck->path, "%s", path);
    *text = (const char *)head + text_at(ck->n_ranks, ck->blob_doubles);
    return head;
fail:
    free(head);
    close(fd);
    return NULL;
}

char *checkpoint_read_config(const char *path, diagnostics *diag)
{
    checkpoint ck = {0};
    const char *text = NULL;
    long length = 0;
    uint64_t digest = 0;
    unsigned char *head = read_head(path, &ck, &text, &length, &digest, diag);
    if (!head) return NULL;
    char *copy = malloc((size_t)length + 1);
    if (copy) {
        memcpy(copy, text, (size_t)length);
        copy[length] = '\0';
    } else {
        diagnostics_add(diag, "%s: out of memory reading the checkpoint", path);
    }
    free(head);
    return copy;
}

int checkpoint_read(const char *path, const apf_params *params, checkpoint *ck, diagnostics *diag)
{
    memset(ck, 0, sizeof *ck);
    const char *theirs = NULL;
    long text_length = 0;
    uint64_t digest = 0;
    unsigned char *head = read_head(path, ck, &theirs, &text_length, &digest, diag);
    if (!head) return -1;
    int status = -1;
    size_t mine_length = 0;
    char *mine = canonical_configuration(params, &mine_length);
    if (!mine) {
        diagnostics_add(diag, "%s: out of memory reading the checkpoint", path);
        goto done;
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
        goto done;
    }
    free(mine);
    if (ck->n_robots != params->n_robots || ck->step > params->steps) {
        diagnostics_add(diag, "%s: the checkpoint holds %" PRId64 " robots at step %ld; CONFIG has %" PRId64 " robots and %ld steps",
                        path, ck->n_robots, ck->step, params->n_robots, params->steps);
        goto done;
    }
    size_t blobs = (size_t)(ck->n_ranks * ck->blob_doubles);
    ck->blobs = malloc((blobs > 0 ? blobs : 1) * sizeof *ck->blobs);
    if (!ck->blobs) {
        diagnostics_add(diag, "%s: out of memory reading the checkpoint", path);
        goto done;
    }
    memcpy(ck->blobs, head + BLOBS_AT, blobs * sizeof *ck->blobs);
    status = 0;
done:
    free(head);
    return status;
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
    free(ck->blobs);
    ck->blobs = NULL;
}

/* Checkpoint files (see checkpoint.h). Layout, all numbers in the writing machine's
 * byte order (the byte-order mark tells a reader on another):
 *   "APFSIMCK"  8 bytes      magic
 *   uint32      version (1), uint32 byte-order mark 0x01020304
 *   uint64      configuration digest, uint64 payload bytes
 *   payload     int64 step, float64 t, int64 n_robots, rows, budget_rows, n_ranks,
 *               blob_doubles, configuration text bytes;
 *               float64 metrics[3], int64 metrics_at[3][2], int64 stats[6];
 *               float64 states[n_robots][4]; float64 blobs[n_ranks][blob_doubles];
 *               the canonical configuration text (for the message when digests differ)
 *   uint32      CRC-32 (zlib) of every byte before it */
#define _POSIX_C_SOURCE 200809L
#include "io/checkpoint.h"

#include "config/config.h"
#include "base/file_write.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

enum { VERSION = 1, HEAD_BYTES = 32 };
static const char MAGIC[8] = {'A', 'P', 'F', 'S', 'I', 'M', 'C', 'K'};
static const uint32_t BYTE_ORDER_MARK = 0x01020304u;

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
/* Writing                                                                               */
/* ------------------------------------------------------------------------------------ */

typedef struct buffer {
    unsigned char *data;
    size_t used, size;
    bool failed;
} buffer;

static void put(buffer *b, const void *data, size_t length)
{
    if (b->failed) return;
    if (b->used + length > b->size) {
        size_t size = b->size ? b->size : 4096;
        while (size < b->used + length)
            size *= 2;
        unsigned char *grown = realloc(b->data, size);
        if (!grown) {
            b->failed = true;
            return;
        }
        b->data = grown;
        b->size = size;
    }
    memcpy(b->data + b->used, data, length);
    b->used += length;
}

static void put_long(buffer *b, long value)
{
    int64_t v = value;
    put(b, &v, sizeof v);
}

int checkpoint_write(const apf_params *params, const checkpoint *ck, diagnostics *diag)
{
    char path[APF_PATH_MAX + 32];
    checkpoint_path(params, path, sizeof path);
    size_t text_length = 0;
    char *text = canonical_configuration(params, &text_length);
    buffer b = {0};
    b.failed = text == NULL;
    uint32_t version = VERSION;
    uint64_t digest = text ? fnv1a(text, text_length) : 0, payload = 0;
    put(&b, MAGIC, sizeof MAGIC);
    put(&b, &version, sizeof version);
    put(&b, &BYTE_ORDER_MARK, sizeof BYTE_ORDER_MARK);
    put(&b, &digest, sizeof digest);
    put(&b, &payload, sizeof payload); /* filled in below */
    put_long(&b, ck->step);
    put(&b, &ck->t, sizeof ck->t);
    long head[] = {ck->n_robots, ck->rows, ck->budget_rows, ck->n_ranks, ck->blob_doubles, (long)text_length};
    for (size_t i = 0; i < sizeof head / sizeof *head; ++i)
        put_long(&b, head[i]);
    put(&b, ck->metrics, sizeof ck->metrics);
    for (int m = 0; m < CHECKPOINT_METRICS; ++m)
        for (int k = 0; k < 2; ++k)
            put_long(&b, ck->metrics_at[m][k]);
    for (int i = 0; i < CHECKPOINT_STATS; ++i)
        put_long(&b, ck->stats[i]);
    put(&b, ck->states, (size_t)ck->n_robots * 4 * sizeof *ck->states);
    if (ck->n_ranks * ck->blob_doubles > 0)
        put(&b, ck->blobs, (size_t)(ck->n_ranks * ck->blob_doubles) * sizeof *ck->blobs);
    put(&b, text, text_length);
    free(text);
    if (b.failed) {
        free(b.data);
        diagnostics_add(diag, "%s: out of memory writing the checkpoint", path);
        return -1;
    }
    payload = b.used - HEAD_BYTES;
    memcpy(b.data + 24, &payload, sizeof payload);
    uint32_t crc = (uint32_t)crc32(0L, b.data, (uInt)0);
    for (size_t done = 0; done < b.used;) { /* crc32 takes uInt lengths */
        size_t piece = b.used - done < (1u << 30) ? b.used - done : (1u << 30);
        crc = (uint32_t)crc32(crc, b.data + done, (uInt)piece);
        done += piece;
    }
    put(&b, &crc, sizeof crc);

    char error[2 * APF_PATH_MAX + 128];
    int status = b.failed ? -1 : file_replace(path, b.data, b.used, error, sizeof error);
    if (b.failed) snprintf(error, sizeof error, "%s: out of memory writing the checkpoint", path);
    free(b.data);
    if (status != 0) {
        diagnostics_add(diag, "%s", error);
        return -1;
    }
    return 0;
}

/* ------------------------------------------------------------------------------------ */
/* Reading                                                                               */
/* ------------------------------------------------------------------------------------ */

typedef struct reader {
    const unsigned char *data;
    size_t used, size;
} reader;

static bool get(reader *r, void *out, size_t length)
{
    if (r->size - r->used < length) return false;
    memcpy(out, r->data + r->used, length);
    r->used += length;
    return true;
}

static bool get_long(reader *r, long *value)
{
    int64_t v;
    if (!get(r, &v, sizeof v)) return false;
    *value = (long)v;
    return true;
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

static unsigned char *read_whole(const char *path, size_t *size, diagnostics *diag)
{
    int fd = open(path, O_RDONLY);
    struct stat info;
    if (fd < 0 || fstat(fd, &info) != 0) {
        diagnostics_add(diag, "%s: cannot open the checkpoint: %s", path, strerror(errno));
        if (fd >= 0) close(fd);
        return NULL;
    }
    *size = (size_t)info.st_size;
    unsigned char *data = malloc(*size > 0 ? *size : 1);
    size_t done = 0;
    while (data && done < *size) {
        ssize_t got = read(fd, data + done, *size - done);
        if (got < 0 && errno == EINTR) continue;
        if (got <= 0) break;
        done += (size_t)got;
    }
    close(fd);
    if (!data || done != *size) {
        diagnostics_add(diag, "%s: cannot read the checkpoint%s%s", path, data ? ": " : " (out of memory)",
                        data ? strerror(errno) : "");
        free(data);
        return NULL;
    }
    return data;
}

/* The whole file, its header and CRC-32 checked; r is left after the header, its size
 * short of the CRC. NULL with the problem in diag. */
static unsigned char *read_verified(const char *path, reader *r, diagnostics *diag)
{
    size_t size = 0;
    unsigned char *data = read_whole(path, &size, diag);
    if (!data) return NULL;
    *r = (reader){data, 0, size};
    char magic[8];
    uint32_t version = 0, mark = 0, crc = 0;
    uint64_t digest = 0, payload = 0;
    if (!get(r, magic, sizeof magic) || memcmp(magic, MAGIC, sizeof magic) != 0) {
        diagnostics_add(diag, "%s: not an apfsim checkpoint (it does not begin with \"APFSIMCK\")", path);
        goto fail;
    }
    get(r, &version, sizeof version);
    get(r, &mark, sizeof mark);
    if (version != VERSION || mark != BYTE_ORDER_MARK) {
        diagnostics_add(diag, "%s: checkpoint format %u%s; this apfsim reads format %d", path, (unsigned)version,
                        mark != BYTE_ORDER_MARK ? " of another byte order" : "", VERSION);
        goto fail;
    }
    get(r, &digest, sizeof digest);
    if (!get(r, &payload, sizeof payload) || payload > size || size - HEAD_BYTES - sizeof crc != payload) {
        diagnostics_add(diag,
                        "%s: truncated or damaged checkpoint: %zu bytes, its header announces %llu (an interrupted "
                        "copy?)",
                        path, size, (unsigned long long)(payload + HEAD_BYTES + sizeof crc));
        goto fail;
    }
    memcpy(&crc, data + size - sizeof crc, sizeof crc);
    uint32_t computed = (uint32_t)crc32(0L, NULL, 0);
    for (size_t done_bytes = 0; done_bytes < size - sizeof crc;) {
        size_t piece = size - sizeof crc - done_bytes < (1u << 30) ? size - sizeof crc - done_bytes : (1u << 30);
        computed = (uint32_t)crc32(computed, data + done_bytes, (uInt)piece);
        done_bytes += piece;
    }
    if (computed != crc) {
        diagnostics_add(diag, "%s: corrupted checkpoint: CRC-32 %08x, the file records %08x", path,
                        (unsigned)computed, (unsigned)crc);
        goto fail;
    }
    r->size = size - sizeof crc;
    return data;
fail:
    free(data);
    return NULL;
}

/* The configuration text at the end of a verified checkpoint (r after the header), or
 * NULL if its lengths do not add up. */
static const char *stored_text(const reader *r, long *text_length)
{
    reader fields = *r; /* step, t, robots, rows, budget rows, ranks, blob length: 8 bytes each */
    bool ok = fields.size - fields.used > 7 * 8;
    fields.used += 7 * 8;
    ok = ok && get_long(&fields, text_length) && *text_length >= 0 && (size_t)*text_length <= r->size - fields.used;
    return ok ? (const char *)r->data + (r->size - (size_t)*text_length) : NULL;
}

char *checkpoint_read_config(const char *path, diagnostics *diag)
{
    reader r;
    unsigned char *data = read_verified(path, &r, diag);
    if (!data) return NULL;
    long length = 0;
    const char *text = stored_text(&r, &length);
    char *copy = text ? malloc((size_t)length + 1) : NULL;
    if (copy) {
        memcpy(copy, text, (size_t)length);
        copy[length] = '\0';
    } else {
        diagnostics_add(diag, "%s: %s", path, text ? "out of memory reading the checkpoint"
                                                   : "damaged checkpoint (its lengths do not add up)");
    }
    free(data);
    return copy;
}

int checkpoint_read(const char *path, const apf_params *params, checkpoint *ck, diagnostics *diag)
{
    memset(ck, 0, sizeof *ck);
    reader r;
    unsigned char *data = read_verified(path, &r, diag);
    if (!data) return -1;
    uint64_t digest = 0;
    memcpy(&digest, data + 16, sizeof digest); /* after the magic, the version and the mark */
    int status = -1;
    long text_length = 0;
    bool ok = get_long(&r, &ck->step) && get(&r, &ck->t, sizeof ck->t) && get_long(&r, &ck->n_robots) &&
              get_long(&r, &ck->rows) && get_long(&r, &ck->budget_rows) && get_long(&r, &ck->n_ranks) &&
              get_long(&r, &ck->blob_doubles) && get_long(&r, &text_length) &&
              get(&r, ck->metrics, sizeof ck->metrics);
    for (int m = 0; ok && m < CHECKPOINT_METRICS; ++m)
        ok = get_long(&r, &ck->metrics_at[m][0]) && get_long(&r, &ck->metrics_at[m][1]);
    for (int i = 0; ok && i < CHECKPOINT_STATS; ++i)
        ok = get_long(&r, &ck->stats[i]);
    ok = ok && ck->n_robots > 0 && ck->n_ranks > 0 && ck->blob_doubles >= 0 && text_length >= 0 &&
         ck->step >= 0 && ck->rows >= 0 && ck->budget_rows >= 0 &&
         (size_t)ck->n_robots <= r.size / 32 && (size_t)(ck->n_ranks * ck->blob_doubles) <= r.size / 8 &&
         r.size - r.used == (size_t)ck->n_robots * 32 + (size_t)(ck->n_ranks * ck->blob_doubles) * 8 +
                                (size_t)text_length;
    if (!ok) {
        diagnostics_add(diag, "%s: damaged checkpoint (its lengths do not add up)", path);
        goto done;
    }
    size_t mine_length = 0;
    char *mine = canonical_configuration(params, &mine_length);
    if (!mine) {
        diagnostics_add(diag, "%s: out of memory reading the checkpoint", path);
        goto done;
    }
    const char *theirs = (const char *)data + (r.size - (size_t)text_length);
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
        diagnostics_add(diag, "%s: the checkpoint holds %ld robots at step %ld; CONFIG has %d robots and %ld steps",
                        path, ck->n_robots, ck->step, params->n_robots, params->steps);
        goto done;
    }
    ck->states = malloc((size_t)ck->n_robots * 4 * sizeof *ck->states);
    ck->blobs = malloc((size_t)(ck->n_ranks * ck->blob_doubles > 0 ? ck->n_ranks * ck->blob_doubles : 1) *
                       sizeof *ck->blobs);
    if (!ck->states || !ck->blobs) {
        diagnostics_add(diag, "%s: out of memory reading the checkpoint", path);
        checkpoint_destroy(ck);
        goto done;
    }
    get(&r, ck->states, (size_t)ck->n_robots * 4 * sizeof *ck->states);
    get(&r, ck->blobs, (size_t)(ck->n_ranks * ck->blob_doubles) * sizeof *ck->blobs);
    status = 0;
done:
    free(data);
    return status;
}

void checkpoint_destroy(checkpoint *ck)
{
    free(ck->states);
    free(ck->blobs);
    ck->states = NULL;
    ck->blobs = NULL;
}

/* Output files (see output.h and docs/output.md). */
#define _POSIX_C_SOURCE 200809L
#include "apfsim/output.h"

#include "apfsim/config.h"
#include "apfsim/dynamics.h"
#include "apfsim/timers.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#ifndef APFSIM_VERSION
#define APFSIM_VERSION "unknown"
#endif

enum { OUTPUT_BUFFER = 1 << 16 };
static const double FLUSH_INTERVAL = 1.0; /* seconds of wall time */

/* mkdir -p; ranks may race to create the same directory, so EEXIST is success. */
static int make_directories(const char *path)
{
    char partial[APF_PATH_MAX];
    size_t length = strlen(path);
    if (length == 0 || length >= sizeof partial) return -1;
    memcpy(partial, path, length + 1);
    for (size_t i = 1; i <= length; ++i) {
        if (partial[i] != '/' && partial[i] != '\0') continue;
        char saved = partial[i];
        partial[i] = '\0';
        if (mkdir(partial, 0777) != 0 && errno != EEXIST) return -1;
        partial[i] = saved;
    }
    struct stat info;
    return stat(path, &info) == 0 && S_ISDIR(info.st_mode) ? 0 : -1;
}

int output_open(output *out, const apf_params *params, int first, int count, diagnostics *diag)
{
    memset(out, 0, sizeof *out);
    out->first = first;
    out->count = count;
    out->last_flush = timers_now();
    if (make_directories(params->output_dir) != 0) {
        diagnostics_add(diag, "%s: cannot create the output directory: %s", params->output_dir,
                        strerror(errno));
        return -1;
    }
    out->files = calloc(count > 0 ? (size_t)count : 1, sizeof *out->files);
    out->buffers = calloc(count > 0 ? (size_t)count : 1, sizeof *out->buffers);
    if (!out->files || !out->buffers) {
        diagnostics_add(diag, "out of memory opening the output files");
        return -1;
    }
    for (int l = 0; l < count; ++l) {
        const apf_robot *robot = &params->robots[first + l];
        char path[APF_PATH_MAX + APF_NAME_MAX + 16];
        snprintf(path, sizeof path, "%s/Robot%s.dat", params->output_dir, robot->name);
        out->files[l] = fopen(path, "w");
        if (!out->files[l]) {
            diagnostics_add(diag, "%s: cannot open for writing: %s", path, strerror(errno));
            return -1;
        }
        out->buffers[l] = malloc(OUTPUT_BUFFER);
        if (out->buffers[l]) setvbuf(out->files[l], out->buffers[l], _IOFBF, OUTPUT_BUFFER);
        fprintf(out->files[l],
                "# apfsim %s\n# config: %s\n# robot: %s (index %d of %d)\n# columns: t x vx y vy\n",
                APFSIM_VERSION, params->config_path, robot->name, first + l, params->n_robots);
    }
    return 0;
}

void output_rows(output *out, double t, const double *y_local)
{
    for (int l = 0; l < out->count; ++l) {
        const double *s = y_local + STATE_PER_ROBOT * (size_t)l;
        fprintf(out->files[l], "%.17g %.17g %.17g %.17g %.17g\n", t, s[0], s[2], s[1], s[3]);
    }
    out->rows++;
    /* a cheap clock read per row; a failing run then keeps at most a second's rows unflushed */
    double now = timers_now();
    if (now - out->last_flush >= FLUSH_INTERVAL) {
        for (int l = 0; l < out->count; ++l)
            fflush(out->files[l]);
        out->last_flush = now;
    }
}

int output_close(output *out)
{
    int status = 0;
    if (out->files) {
        for (int l = 0; l < out->count; ++l) {
            if (!out->files[l]) continue;
            int failed = ferror(out->files[l]);
            if (fclose(out->files[l]) != 0 || failed) status = -1;
            out->files[l] = NULL;
        }
    }
    if (out->buffers)
        for (int l = 0; l < out->count; ++l)
            free(out->buffers[l]);
    free(out->files);
    free(out->buffers);
    out->files = NULL;
    out->buffers = NULL;
    return status;
}

int output_write_config(const apf_params *params, diagnostics *diag)
{
    char path[APF_PATH_MAX + 16];
    snprintf(path, sizeof path, "%s/run.cfg", params->output_dir);
    FILE *file = fopen(path, "w");
    if (!file) {
        diagnostics_add(diag, "%s: cannot open for writing: %s", path, strerror(errno));
        return -1;
    }
    config_write_resolved(file, params);
    if (fclose(file) != 0) {
        diagnostics_add(diag, "%s: write failed", path);
        return -1;
    }
    return 0;
}

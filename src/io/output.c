/* Output files (see output.h and docs/output.md). */
#define _POSIX_C_SOURCE 200809L
#include "io/output.h"

#include "config/config.h"
#include "integrate/dynamics.h"
#include "base/file_write.h"
#include "base/number_text.h"
#include "base/timers.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#ifndef APFSIM_VERSION
#define APFSIM_VERSION "unknown"
#endif

enum {
    OUTPUT_KEEP_BYTES = 16 << 20, /* raw rows kept between flushes, at most */
    OUTPUT_TEXT_BYTES = 1 << 16,  /* the formatting buffer */
    OUTPUT_ROW_MAX = 6 * 25 + 1,  /* five %.17g numbers (24 characters at most), a unicycle's six */
    OUTPUT_ROW_MAX_3D = 7 * 25 + 1, /* seven in 3-D */
};
static const double FLUSH_INTERVAL = 1.0; /* seconds of wall time */

static void robot_path(const output *out, int l, char *path, size_t size)
{
    char name[APF_NAME_MAX];
    snprintf(path, size, "%s/Robot%s.dat", out->params->output_dir,
             params_robot_name(out->params, out->robots[l], name));
}

static void fail(output *out, const char *path, const char *what)
{
    if (!out->failed)
        snprintf(out->error, sizeof out->error, "%s: %s: %s", path, what, strerror(errno));
    out->failed = true;
}

/* Creates path holding text (a robot file's header). A file that did not get all of it
 * is removed: an empty or cut header must not pass for a run's file. */
static void write_new_file(output *out, const char *path, const char *text, size_t length)
{
    int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0666);
    if (fd < 0) {
        fail(out, path, "cannot open for writing");
        return;
    }
    bool ok = file_write_all(fd, text, length) == 0;
    if (!ok) fail(out, path, "write failed");
    if (close(fd) != 0 && ok) {
        ok = false;
        fail(out, path, "write failed");
    }
    if (!ok) unlink(path);
}

/* ------------------------------------------------------------------------------------ */
/* An earlier run in the output directory (docs/output.md, "Overwrite rule")             */
/* ------------------------------------------------------------------------------------ */

/* The files of a run in its directory: what --overwrite removes. The first three mark
 * an earlier run (the others come only with one of them). */
static bool run_marker(const char *name)
{
    size_t length = strlen(name);
    return strcmp(name, "run.cfg") == 0 || strcmp(name, "trajectory.h5") == 0 ||
           (length > 9 && strncmp(name, "Robot", 5) == 0 && strcmp(name + length - 4, ".dat") == 0);
}

static bool run_file(const char *name)
{
    static const char *const names[] = {"trajectory.xdmf", "diagnostics.dat", "robots.dat",  "edges.dat",
                                        "summary.json",    "checkpoint.bin",  "run.cfg.tmp", "robots.dat.tmp",
                                        "edges.dat.tmp"};
    for (size_t k = 0; k < sizeof names / sizeof *names; ++k)
        if (strcmp(name, names[k]) == 0) return true;
    return run_marker(name) || strncmp(name, "checkpoint.bin.", 15) == 0;
}

int output_prepare_directory(const apf_params *params, bool refuse_existing, bool remove_existing,
                             diagnostics *diag)
{
    const char *dir = params->output_dir;
    if (!refuse_existing && !remove_existing) return 0;
    DIR *listing = opendir(dir);
    if (!listing) return 0; /* absent (output_open creates it), or output_open reports why not */
    long robot_files = 0;
    bool config = false, hdf5 = false;
    int status = 0;
    char path[APF_PATH_MAX + 300];
    for (struct dirent *entry; (entry = readdir(listing));) {
        const char *name = entry->d_name;
        if (!run_file(name)) continue;
        snprintf(path, sizeof path, "%s/%s", dir, name);
        struct stat info;
        /* only files: a directory of such a name is nobody's result (and not removed) */
        if (lstat(path, &info) != 0 || S_ISDIR(info.st_mode)) continue;
        if (remove_existing) {
            if (unlink(path) != 0 && errno != ENOENT) {
                diagnostics_add(diag, "%s: cannot remove the earlier run's file (--overwrite): %s", path,
                                strerror(errno));
                status = -1;
            }
            continue;
        }
        if (!run_marker(name)) continue;
        if (strcmp(name, "run.cfg") == 0) config = true;
        else if (strcmp(name, "trajectory.h5") == 0) hdf5 = true;
        else robot_files++;
    }
    closedir(listing);
    if (remove_existing || (!config && !hdf5 && robot_files == 0)) return status;
    char found[128] = "";
    size_t used = 0;
    if (config) used += (size_t)snprintf(found + used, sizeof found - used, "run.cfg");
    if (robot_files > 0)
        used += (size_t)snprintf(found + used, sizeof found - used, "%s%ld Robot*.dat", used ? ", " : "",
                                 robot_files);
    if (hdf5) snprintf(found + used, sizeof found - used, "%strajectory.h5", used ? ", " : "");
    size_t length = strlen(dir);
    diagnostics_add(diag,
                    "%s%s holds an earlier run (%s); pass --overwrite to replace it, or choose another "
                    "-o DIR",
                    dir, length > 0 && dir[length - 1] == '/' ? "" : "/", found);
    return -1;
}

/* output_format "text": the Robot<name>.dat files */
static bool writes_text(const output *out) { return out->params->output_format == OUTPUT_TEXT; }

int output_open(output *out, const apf_comm *comm, const apf_params *params, const output_hdf5_share *share, const apf_index *global_of, int count,
                long resume_rows, bool no_files, diagnostics *diag)
{
    memset(out, 0, sizeof *out);
    out->params = params;
    out->count = count;
    out->stride = params->dimension == 3 ? 6 : STATE_PER_ROBOT;
    out->last_flush = timers_now();
    if (!no_files && file_make_directories(params->output_dir) != 0) {
        diagnostics_add(diag, "%s: cannot create the output directory: %s", params->output_dir,
                        strerror(errno));
        return -1;
    }
    if (params->output_format == OUTPUT_HDF5) {
        /* collective: every rank opens it (the caller agrees on failure) */
        out->hdf5 = output_hdf5_open(comm, params, share, global_of, count, resume_rows, diag);
        out->rows_written = resume_rows > 0 ? resume_rows : 0;
        return out->hdf5 ? 0 : -1;
    }
    if (!writes_text(out)) return 0;
    out->rows_written = resume_rows > 0 ? resume_rows : 0;
    long expected = params->steps / params->output_every + 2;
    long capacity = OUTPUT_KEEP_BYTES / (out->stride * (long)sizeof(double) * (count > 0 ? count : 1));
    if (capacity < 1) capacity = 1;
    if (capacity > expected) capacity = expected;
    out->capacity = (int)capacity;
    out->robots = calloc(count > 0 ? (size_t)count : 1, sizeof *out->robots);
    out->times = calloc((size_t)capacity, sizeof *out->times);
    size_t values = (size_t)capacity * (size_t)(count > 0 ? count : 1) * (size_t)out->stride;
    out->rows = calloc(values, sizeof *out->rows);
    out->text = malloc(OUTPUT_TEXT_BYTES);
    if (!out->robots || !out->times || !out->rows || !out->text) {
        diagnostics_add(diag, "out of memory opening the output files");
        return -1;
    }
    for (int l = 0; l < count; ++l) {
        out->robots[l] = global_of[l];
        char name[APF_NAME_MAX];
        char path[APF_PATH_MAX + APF_NAME_MAX + 16];
        robot_path(out, l, path, sizeof path);
        if (resume_rows >= 0) { /* a restart continues the file after the checkpoint's rows */
            if (file_keep_rows(path, resume_rows, out->error, sizeof out->error) != 0) {
                diagnostics_add(diag, "%s", out->error);
                return -1;
            }
            continue;
        }
        int length = snprintf(out->text, OUTPUT_TEXT_BYTES,
                              "# apfsim %s\n# config: %s\n# robot: %s (index %" PRId64 " of %" PRId64 ")\n"
                              "# columns: t x vx y vy%s\n",
                              APFSIM_VERSION, params->config_path, params_robot_name(params, global_of[l], name), global_of[l],
                              params->n_robots, params_model(params) == MODEL_UNICYCLE ? " heading"
                                                : params->dimension == 3     ? " z vz"
                                                                             : "");
        if (length < 0 || length >= OUTPUT_TEXT_BYTES) length = 0;
        write_new_file(out, path, out->text, (size_t)length);
        if (out->failed) {
            diagnostics_add(diag, "%s", out->error);
            return -1;
        }
    }
    return 0;
}

/* Appends text (whole rows) to the open file fd of path; a failed write is cut back to
 * the file's length before it, so the file keeps whole rows only. */
static void append_rows(output *out, int fd, const char *path, const char *text, size_t length)
{
    off_t before = lseek(fd, 0, SEEK_END);
    if (file_write_all(fd, text, length) == 0) return;
    int error = errno;
    if (before >= 0) (void)!ftruncate(fd, before);
    errno = error;
    fail(out, path, "write failed");
}

/* A 3-D run's rows (x, y, z, vx, vy, vz as t x vx y vy z vz: the plane's columns first),
 * apart from the plane's loop below so that it stays the code it was. */
static void flush_space(output *out)
{
    for (int l = 0; l < out->count && out->kept > 0 && !out->failed; ++l) {
        char path[APF_PATH_MAX + APF_NAME_MAX + 16];
        robot_path(out, l, path, sizeof path);
        int fd = open(path, O_WRONLY | O_APPEND);
        if (fd < 0) {
            fail(out, path, "cannot open for writing");
            break;
        }
        size_t used = 0;
        for (int k = 0; k < out->kept && !out->failed; ++k) {
            const double *s = out->rows + ((size_t)k * (size_t)out->count + (size_t)l) * 6;
            const double row[7] = {out->times[k], s[0], s[3], s[1], s[4], s[2], s[5]};
            for (int c = 0; c < 7; ++c) {
                used += (size_t)number_text_g17(row[c], out->text + used);
                out->text[used++] = c < 6 ? ' ' : '\n';
            }
            if (OUTPUT_TEXT_BYTES - used < OUTPUT_ROW_MAX_3D || k == out->kept - 1) {
                append_rows(out, fd, path, out->text, used);
                used = 0;
            }
        }
        if (close(fd) != 0) fail(out, path, "write failed");
    }
}

int output_flush(output *out)
{
    if (out->hdf5 && output_hdf5_flush(out->hdf5) != 0 && !out->failed) {
        out->failed = true;
        snprintf(out->error, sizeof out->error, "%.*s", (int)sizeof out->error - 1, output_hdf5_error(out->hdf5));
    }
    if (!writes_text(out) || !out->text) return out->failed ? -1 : 0;
    if (out->stride == 6) {
        flush_space(out);
        out->kept = 0;
        out->last_flush = timers_now();
        return out->failed ? -1 : 0;
    }
    const bool unicycle = params_model(out->params) == MODEL_UNICYCLE;
    /* after a failure nothing more is written: the files keep the rows they had */
    for (int l = 0; l < out->count && out->kept > 0 && !out->failed; ++l) {
        char path[APF_PATH_MAX + APF_NAME_MAX + 16];
        robot_path(out, l, path, sizeof path);
        int fd = open(path, O_WRONLY | O_APPEND);
        if (fd < 0) {
            fail(out, path, "cannot open for writing");
            break;
        }
        size_t used = 0;
        for (int k = 0; k < out->kept && !out->failed; ++k) {
            const double *s = out->rows + ((size_t)k * (size_t)out->count + (size_t)l) * STATE_PER_ROBOT;
            /* t x vx y vy as "%.17g" writes them (number_text_g17: the same bytes, a tenth
             * of glibc's instructions, which were half of case 2's) */
            const double row[5] = {out->times[k], s[0], s[2], s[1], s[3]};
            /* a unicycle's state is (x, y, theta, 0): no velocity (its columns 0), the heading last */
            const double unicycle_row[6] = {out->times[k], s[0], 0, s[1], 0, s[2]};
            const double *values = unicycle ? unicycle_row : row;
            const int columns = unicycle ? 6 : 5;
            for (int c = 0; c < columns; ++c) {
                used += (size_t)number_text_g17(values[c], out->text + used);
                out->text[used++] = c < columns - 1 ? ' ' : '\n';
            }
            if (OUTPUT_TEXT_BYTES - used < OUTPUT_ROW_MAX || k == out->kept - 1) {
                append_rows(out, fd, path, out->text, used);
                used = 0;
            }
        }
        if (close(fd) != 0) fail(out, path, "write failed");
    }
    out->kept = 0;
    out->last_flush = timers_now();
    return out->failed ? -1 : 0;
}

bool output_failed(const output *out)
{
    return out->failed || (out->hdf5 && output_hdf5_failed(out->hdf5));
}

void output_rows(output *out, double t, const double *y)
{
    out->rows_written++;
    if (out->hdf5) output_hdf5_row(out->hdf5, t, y); /* collective: every rank, every row */
    if (!writes_text(out)) return;
    out->times[out->kept] = t;
    memcpy(out->rows + (size_t)out->kept * (size_t)out->count * (size_t)out->stride, y,
           (size_t)out->count * (size_t)out->stride * sizeof *y);
    out->kept++;
    /* a cheap clock read per row; a failing run then loses at most a second's rows */
    if (out->kept == out->capacity || timers_now() - out->last_flush >= FLUSH_INTERVAL) output_flush(out);
}


int output_close(output *out)
{
    int status = output_flush(out);
    if (out->hdf5) {
        if (output_hdf5_close(out->hdf5) != 0 && !out->failed) {
            out->failed = true;
            snprintf(out->error, sizeof out->error, "%.*s", (int)sizeof out->error - 1, output_hdf5_error(out->hdf5));
        }
        output_hdf5_destroy(out->hdf5);
        out->hdf5 = NULL;
        if (out->failed) status = -1;
    }
    free(out->robots);
    free(out->times);
    free(out->rows);
    free(out->text);
    out->robots = NULL;
    out->times = NULL;
    out->rows = NULL;
    out->text = NULL;
    out->kept = 0;
    return status;
}

int output_write_config(const apf_params *params, diagnostics *diag)
{
    /* through a temporary and a rename: run.cfg is whole or absent, never cut */
    char path[APF_PATH_MAX + 16], temporary[APF_PATH_MAX + 16];
    snprintf(path, sizeof path, "%s/run.cfg", params->output_dir);
    snprintf(temporary, sizeof temporary, "%s/run.cfg.tmp", params->output_dir);
    FILE *file = fopen(temporary, "w");
    if (!file) {
        diagnostics_add(diag, "%s: cannot open for writing: %s", temporary, strerror(errno));
        return -1;
    }
    config_write_resolved(file, params);
    char error[2 * APF_PATH_MAX + 128];
    if (file_commit(file, temporary, path, error, sizeof error) != 0) {
        diagnostics_add(diag, "%s", error);
        return -1;
    }
    return 0;
}

/* Whole files or none (see file_write.h). */
#define _POSIX_C_SOURCE 200809L
#include "base/file_write.h"

#include "base/params.h"

#include <errno.h>
#include <fcntl.h>
#include <libgen.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int file_write_all(int fd, const void *data, size_t length)
{
    const char *next = data;
    while (length > 0) {
        ssize_t done = write(fd, next, length);
        if (done < 0) {
            if (errno == EINTR) continue;
            return -1;
        }
        next += done;
        length -= (size_t)done;
    }
    return 0;
}

/* The rename reaches the disk with its directory (some file systems refuse fsync on a
 * directory: the file is written either way). */
static void sync_directory_of(const char *path)
{
    char *copy = strdup(path);
    if (!copy) return;
    int dir = open(dirname(copy), O_RDONLY);
    if (dir >= 0) {
        (void)fsync(dir);
        close(dir);
    }
    free(copy);
}

int file_replace(const char *path, const void *data, size_t length, char *error, size_t size)
{
    size_t temporary_size = strlen(path) + 8;
    char *temporary = malloc(temporary_size);
    if (!temporary) {
        snprintf(error, size, "%s: out of memory", path);
        return -1;
    }
    snprintf(temporary, temporary_size, "%s.tmp", path);
    const char *failed = NULL, *file = temporary;
    int code = 0; /* errno of the first failure */
    int fd = open(temporary, O_WRONLY | O_CREAT | O_TRUNC, 0666);
    if (fd < 0) {
        failed = "cannot open for writing", code = errno;
    } else {
        if (file_write_all(fd, data, length) != 0) failed = "cannot write", code = errno;
        else if (fsync(fd) != 0) failed = "cannot write to disk (fsync)", code = errno;
        if (close(fd) != 0 && !failed) failed = "cannot write (close)", code = errno;
        if (!failed && rename(temporary, path) != 0) failed = "cannot rename", file = path, code = errno;
        if (failed) unlink(temporary); /* no part of the file is left behind */
    }
    if (failed && file == path) {
        const char *slash = strrchr(temporary, '/');
        snprintf(error, size, "%s: %s %s to it: %s", path, failed, slash ? slash + 1 : temporary, strerror(code));
    } else if (failed) {
        snprintf(error, size, "%s: %s: %s", file, failed, strerror(code));
    }
    free(temporary);
    if (failed) return -1;
    sync_directory_of(path);
    return 0;
}

int file_rename_durably(const char *temporary, const char *path, char *error, size_t size)
{
    if (rename(temporary, path) != 0) {
        snprintf(error, size, "%s: cannot rename to %s: %s", temporary, path, strerror(errno));
        remove(temporary);
        return -1;
    }
    sync_directory_of(path);
    return 0;
}

int file_commit(FILE *file, const char *temporary, const char *path, char *error, size_t size)
{
    errno = 0;
    int status = fflush(file) == 0 && !ferror(file) ? 0 : -1;
    int code = errno;
    if (fclose(file) != 0 && status == 0) {
        status = -1;
        code = errno;
    }
    if (status != 0) {
        snprintf(error, size, "%s: write failed: %s", path, code ? strerror(code) : "an I/O error");
    } else if (rename(temporary, path) != 0) {
        snprintf(error, size, "%s: cannot rename to %s: %s", temporary, path, strerror(errno));
        status = -1;
    }
    if (status != 0) remove(temporary);
    return status;
}

int file_keep_rows(const char *path, long rows, char *error, size_t size)
{
    int fd = open(path, O_RDWR);
    if (fd < 0) {
        snprintf(error, size, "%s: cannot open it to continue: %s", path, strerror(errno));
        return -1;
    }
    /* the comment lines at the top, then rows: keep through the rows-th row's newline */
    char block[1 << 16];
    long found = 0;
    off_t offset = 0, keep = -1;
    bool line_start = true, comment = false;
    ssize_t got;
    while (keep < 0 && (got = read(fd, block, sizeof block)) > 0) {
        for (ssize_t i = 0; i < got && keep < 0; ++i) {
            if (line_start) comment = block[i] == '#';
            line_start = block[i] == '\n';
            if (line_start && !comment && ++found == rows) keep = offset + i + 1;
            if (line_start && comment && rows == 0) keep = offset + i + 1;
        }
        offset += got;
    }
    int status = 0;
    if (rows == 0 && keep < 0) keep = offset; /* header only */
    if (keep < 0) {
        snprintf(error, size,
                 "%s holds %ld complete rows; the checkpoint needs %ld (is this the directory its run wrote?)", path,
                 found, rows);
        status = -1;
    } else if (ftruncate(fd, keep) != 0) {
        snprintf(error, size, "%s: cannot cut it back to the checkpoint's %ld rows: %s", path, rows, strerror(errno));
        status = -1;
    }
    close(fd);
    return status;
}

/* mkdir -p; ranks may race to create the same directory, so EEXIST is success. */
int file_make_directories(const char *path)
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

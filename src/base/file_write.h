/* Writing files so that a failure never leaves a part pretending to be a whole: all of a
 * buffer to a descriptor, a file replaced whole through PATH.tmp, and a stream's temporary
 * committed by a rename. No MPI. */
#ifndef APFSIM_FILE_WRITE_H
#define APFSIM_FILE_WRITE_H

#include <stdio.h>

/* Writes all of data to fd (retrying short writes and EINTR). 0, or -1 with errno set. */
int file_write_all(int fd, const void *data, size_t length);
/* Replaces path with data: written to PATH.tmp, fsynced, closed, renamed onto path, then
 * the directory fsynced (best effort). On failure PATH.tmp is removed and error holds
 * "FILE: what failed: strerror" (FILE the temporary, or path for the rename). 0 or -1. */
int file_replace(const char *path, const void *data, size_t length, char *error, size_t size);
/* Closes file, written to temporary, and renames it onto path; on failure removes
 * temporary, error holds "PATH: write failed: ..." or "TEMPORARY: cannot rename to PATH:
 * ...". 0 or -1. */
int file_commit(FILE *file, const char *temporary, const char *path, char *error, size_t size);

/* Renames temporary (written and made durable by the caller) onto path, then fsyncs the
 * directory (best effort); on failure removes temporary, error holds "TEMPORARY: cannot
 * rename to PATH: ...". 0 or -1. */
int file_rename_durably(const char *temporary, const char *path, char *error, size_t size);

/* Cuts the text file path back to its leading comment lines and first rows rows.
 * Returns 0, or -1 with the message in error (fewer rows there, or an OS error). */
int file_keep_rows(const char *path, long rows, char *error, size_t size);

/* mkdir -p path; ranks may race to create the same directory, so EEXIST is success.
 * Returns 0 when path is a directory, else -1 (errno says why). */
int file_make_directories(const char *path);

#endif

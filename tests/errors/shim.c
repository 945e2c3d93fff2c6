/* An LD_PRELOAD shim for the write-error tests (tests/errors): file writes under one
 * directory fail as a full disk or a vanished directory would make them fail.
 *
 *   APFSIM_SHIM_DIR=DIR              only files whose path starts with DIR/ are touched
 *   APFSIM_SHIM_ENOSPC_AFTER=BYTES   such files of this process may grow by BYTES bytes in
 *                                    all (write, pwrite, writev, pwritev past the end of
 *                                    the file; fallocate reserves from the same budget, and
 *                                    growth uses the reservation first); the write that
 *                                    crosses the budget is short, the next fails with
 *                                    ENOSPC. Writes inside a file's length (overwrites, as
 *                                    HDF5's metadata) take no space, as on a real disk
 *   APFSIM_SHIM_VANISH_AFTER=N       after N opens of such files for writing, open for
 *                                    writing fails with ENOENT
 *                                    (the directory is gone)
 *   APFSIM_SHIM_SLOW_FSYNC=NAME:S    fsync and fdatasync of the file DIR/NAME wait S seconds
 *                                    first (a disk that is slow to flush: the second-signal
 *                                    test of tests/restart catches a clean stop in progress)
 *   APFSIM_SHIM_RANK=R               act on MPI rank R only (OMPI_COMM_WORLD_RANK)
 *
 * The file an fd refers to is found through /proc/self/fd (stdio's internal writes are not
 * seen: apfsim's data files are written with write(2)). Test code only. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/uio.h>
#include <time.h>
#include <unistd.h>

static int configured;      /* 0: not read yet, 1: active, -1: inactive */
static char dir[4200];      /* DIR/ */
static long long budget = -1; /* bytes of growth left, or -1: no limit */
static long long reserved;    /* reserved by fallocate, not grown into yet */
static long opens_left = -1;  /* opens left, or -1: no limit */
static char slow_name[256];   /* the file whose fsync waits, or "" */
static double slow_seconds;

static void configure(void)
{
    if (configured) return;
    configured = -1;
    const char *d = getenv("APFSIM_SHIM_DIR");
    const char *rank = getenv("APFSIM_SHIM_RANK");
    const char *mine = getenv("OMPI_COMM_WORLD_RANK");
    if (!d || !*d) return;
    if (rank && *rank && (!mine || strcmp(rank, mine) != 0)) return;
    char resolved[4096];
    if (!realpath(d, resolved)) snprintf(resolved, sizeof resolved, "%s", d);
    snprintf(dir, sizeof dir, "%s/", resolved);
    const char *bytes = getenv("APFSIM_SHIM_ENOSPC_AFTER");
    const char *opens = getenv("APFSIM_SHIM_VANISH_AFTER");
    if (bytes && *bytes) budget = atoll(bytes);
    if (opens && *opens) opens_left = atol(opens);
    const char *slow = getenv("APFSIM_SHIM_SLOW_FSYNC");
    const char *colon = slow ? strrchr(slow, ':') : NULL;
    if (colon && colon > slow && (size_t)(colon - slow) < sizeof slow_name) {
        memcpy(slow_name, slow, (size_t)(colon - slow));
        slow_seconds = atof(colon + 1);
    }
    configured = 1;
}

static bool under_dir(const char *path)
{
    char resolved[8400];
    const char *p = path;
    if (path[0] != '/' || !realpath(path, resolved)) {
        /* a file not created yet: resolve its directory */
        char copy[4096];
        snprintf(copy, sizeof copy, "%s", path);
        char *slash = strrchr(copy, '/');
        char parent[4096];
        if (slash) {
            *slash = '\0';
            if (!realpath(copy[0] ? copy : "/", parent)) return false;
            snprintf(resolved, sizeof resolved, "%s/%s", parent, slash + 1);
        } else {
            if (!getcwd(parent, sizeof parent)) return false;
            snprintf(resolved, sizeof resolved, "%s/%s", parent, path);
        }
    }
    p = resolved;
    return strncmp(p, dir, strlen(dir)) == 0;
}

/* The path of fd's regular file, if it is under DIR. */
static bool fd_path_under_dir(int fd, char *path, size_t size)
{
    configure();
    if (configured != 1) return false;
    struct stat info;
    if (fstat(fd, &info) != 0 || !S_ISREG(info.st_mode)) return false;
    char link[64];
    snprintf(link, sizeof link, "/proc/self/fd/%d", fd);
    ssize_t n = readlink(link, path, size - 1);
    if (n <= 0) return false;
    path[n] = '\0';
    return strncmp(path, dir, strlen(dir)) == 0;
}

static bool fd_under_dir(int fd)
{
    char path[4096];
    configure();
    return budget >= 0 && fd_path_under_dir(fd, path, sizeof path);
}

/* How many of count bytes at offset (-1: at the end) of fd may be written: -1 (errno
 * ENOSPC) when the file would grow and no byte of growth is left. */
static ssize_t allowed(int fd, size_t count, off_t offset)
{
    struct stat info;
    if (fstat(fd, &info) != 0) return (ssize_t)count;
    if (offset < 0) offset = lseek(fd, 0, SEEK_CUR);
    if (offset < 0) offset = info.st_size;
    long long inside = info.st_size > offset ? (long long)(info.st_size - offset) : 0;
    if (inside >= (long long)count) return (ssize_t)count;
    long long room = inside + reserved + budget;
    if (room <= 0) {
        errno = ENOSPC;
        return -1;
    }
    return room < (long long)count ? (ssize_t)room : (ssize_t)count;
}

/* Books the growth of a write of done bytes that ended at end (the file's new length). */
static void grown(long long before, long long after)
{
    long long growth = after > before ? after - before : 0;
    long long from_reserved = growth < reserved ? growth : reserved;
    reserved -= from_reserved;
    budget -= growth - from_reserved;
    if (budget < 0) budget = 0;
}

static long long size_of(int fd)
{
    struct stat info;
    return fstat(fd, &info) == 0 ? (long long)info.st_size : 0;
}

/* The next definition of name (libc's); through memcpy, as ISO C has no cast from an object
 * pointer to a function pointer. */
#define REAL(name, result, params)                                                                 \
    static result(*real) params = NULL;                                                            \
    if (!real) {                                                                                   \
        void *found = dlsym(RTLD_NEXT, name);                                                      \
        memcpy(&real, &found, sizeof found);                                                       \
    }

ssize_t write(int fd, const void *data, size_t count)
{
    REAL("write", ssize_t, (int, const void *, size_t));
    if (!fd_under_dir(fd)) return real(fd, data, count);
    ssize_t n = allowed(fd, count, -1);
    if (n < 0) return -1;
    long long before = size_of(fd);
    ssize_t done = real(fd, data, (size_t)n);
    grown(before, size_of(fd));
    return done;
}

static ssize_t do_pwrite(ssize_t (*real)(int, const void *, size_t, off_t), int fd, const void *data,
                         size_t count, off_t offset)
{
    if (!fd_under_dir(fd)) return real(fd, data, count, offset);
    ssize_t n = allowed(fd, count, offset);
    if (n < 0) return -1;
    long long before = size_of(fd);
    ssize_t done = real(fd, data, (size_t)n, offset);
    grown(before, size_of(fd));
    return done;
}

ssize_t pwrite(int fd, const void *data, size_t count, off_t offset)
{
    REAL("pwrite", ssize_t, (int, const void *, size_t, off_t));
    return do_pwrite(real, fd, data, count, offset);
}

ssize_t pwrite64(int fd, const void *data, size_t count, off_t offset)
{
    REAL("pwrite64", ssize_t, (int, const void *, size_t, off_t));
    return do_pwrite(real, fd, data, count, offset);
}

/* The vectored writes: the first buffers that fit the budget, as a short write. */
static int clip(int fd, const struct iovec *iov, int n, off_t offset, struct iovec *out)
{
    size_t total = 0;
    for (int k = 0; k < n; ++k)
        total += iov[k].iov_len;
    ssize_t left = allowed(fd, total, offset);
    if (left < 0) return -1;
    int m = 0;
    for (int k = 0; k < n && left > 0 && m < 64; ++k) {
        out[m] = iov[k];
        if ((ssize_t)out[m].iov_len > left) out[m].iov_len = (size_t)left;
        left -= (ssize_t)out[m].iov_len;
        m++;
    }
    return m;
}

ssize_t writev(int fd, const struct iovec *iov, int n)
{
    REAL("writev", ssize_t, (int, const struct iovec *, int));
    if (!fd_under_dir(fd) || n > 64) return real(fd, iov, n);
    struct iovec part[64];
    int m = clip(fd, iov, n, -1, part);
    if (m < 0) return -1;
    long long before = size_of(fd);
    ssize_t done = real(fd, part, m);
    grown(before, size_of(fd));
    return done;
}

static ssize_t do_pwritev(ssize_t (*real)(int, const struct iovec *, int, off_t), int fd,
                          const struct iovec *iov, int n, off_t offset)
{
    if (!fd_under_dir(fd) || n > 64) return real(fd, iov, n, offset);
    struct iovec part[64];
    int m = clip(fd, iov, n, offset, part);
    if (m < 0) return -1;
    long long before = size_of(fd);
    ssize_t done = real(fd, part, m, offset);
    grown(before, size_of(fd));
    return done;
}

ssize_t pwritev(int fd, const struct iovec *iov, int n, off_t offset)
{
    REAL("pwritev", ssize_t, (int, const struct iovec *, int, off_t));
    return do_pwritev(real, fd, iov, n, offset);
}

ssize_t pwritev64(int fd, const struct iovec *iov, int n, off_t offset)
{
    REAL("pwritev64", ssize_t, (int, const struct iovec *, int, off_t));
    return do_pwritev(real, fd, iov, n, offset);
}

/* A reservation (apfsim's HDF5 room check) larger than the budget fails as on a full disk. */
int fallocate(int fd, int mode, off_t offset, off_t length)
{
    REAL("fallocate", int, (int, int, off_t, off_t));
    if (fd_under_dir(fd)) {
        if (length > budget) {
            errno = ENOSPC;
            return -1;
        }
        budget -= length;
        reserved += length;
    }
    return real(fd, mode, offset, length);
}

int fallocate64(int fd, int mode, off_t offset, off_t length)
{
    REAL("fallocate64", int, (int, int, off_t, off_t));
    if (fd_under_dir(fd)) {
        if (length > budget) {
            errno = ENOSPC;
            return -1;
        }
        budget -= length;
        reserved += length;
    }
    return real(fd, mode, offset, length);
}

/* open: after N opens of files under DIR, ENOENT (the directory vanished). */
static bool vanished(const char *path, int flags)
{
    configure();
    if (configured != 1 || opens_left < 0 || (flags & (O_WRONLY | O_RDWR)) == 0 || !under_dir(path))
        return false;
    if (opens_left == 0) {
        errno = ENOENT;
        return true;
    }
    opens_left--;
    return false;
}

static mode_t mode_of(int flags, va_list args)
{
    return (flags & O_CREAT) || (flags & O_TMPFILE) == O_TMPFILE ? (mode_t)va_arg(args, int) : 0;
}

int open(const char *path, int flags, ...)
{
    REAL("open", int, (const char *, int, ...));
    va_list args;
    va_start(args, flags);
    mode_t mode = mode_of(flags, args);
    va_end(args);
    if (vanished(path, flags)) return -1;
    return real(path, flags, mode);
}

int open64(const char *path, int flags, ...)
{
    REAL("open64", int, (const char *, int, ...));
    va_list args;
    va_start(args, flags);
    mode_t mode = mode_of(flags, args);
    va_end(args);
    if (vanished(path, flags)) return -1;
    return real(path, flags, mode);
}

int openat(int at, const char *path, int flags, ...)
{
    REAL("openat", int, (int, const char *, int, ...));
    va_list args;
    va_start(args, flags);
    mode_t mode = mode_of(flags, args);
    va_end(args);
    if ((at == AT_FDCWD || path[0] == '/') && vanished(path, flags)) return -1;
    return real(at, path, flags, mode);
}

int openat64(int at, const char *path, int flags, ...)
{
    REAL("openat64", int, (int, const char *, int, ...));
    va_list args;
    va_start(args, flags);
    mode_t mode = mode_of(flags, args);
    va_end(args);
    if ((at == AT_FDCWD || path[0] == '/') && vanished(path, flags)) return -1;
    return real(at, path, flags, mode);
}

/* fsync, fdatasync: DIR/NAME's wait first (APFSIM_SHIM_SLOW_FSYNC). */
static void slow_flush(int fd)
{
    char path[4096];
    if (!fd_path_under_dir(fd, path, sizeof path) || !slow_name[0] || strcmp(path + strlen(dir), slow_name) != 0)
        return;
    struct timespec wait = {(time_t)slow_seconds, (long)(1e9 * (slow_seconds - (double)(time_t)slow_seconds))};
    nanosleep(&wait, NULL);
}

int fsync(int fd)
{
    REAL("fsync", int, (int));
    slow_flush(fd);
    return real(fd);
}

int fdatasync(int fd)
{
    REAL("fdatasync", int, (int));
    slow_flush(fd);
    return real(fd);
}

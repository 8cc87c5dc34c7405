/* pg_file: see pg_file.h. */
#include "util/pg_file.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int pg_file_read(pg_file *f, const char *path, size_t max_bytes, pg_err *err)
{
    f->data = NULL;
    f->size = 0;
    int fd = open(path, O_RDONLY);
    if (fd < 0)
        return pg_err_fail(err, "%s: cannot open: %s", path, strerror(errno));
    struct stat st;
    if (fstat(fd, &st) != 0) {
        close(fd);
        return pg_err_fail(err, "%s: cannot stat: %s", path, strerror(errno));
    }
    if (S_ISDIR(st.st_mode)) {
        close(fd);
        return pg_err_fail(err, "%s: is a directory, expected a file", path);
    }
    /* Regular files are read at their size; anything else (pipes) grows
     * geometrically up to max_bytes. */
    size_t cap = S_ISREG(st.st_mode) ? (size_t)st.st_size + 1 : 65536;
    if (cap - 1 > max_bytes) {
        close(fd);
        return pg_err_fail(err, "%s: %zu bytes is larger than the limit of %zu bytes", path,
                       cap - 1, max_bytes);
    }
    char *buf = malloc(cap);
    if (!buf) {
        close(fd);
        return pg_err_fail(err, "%s: out of memory reading %zu bytes", path, cap);
    }
    size_t n = 0;
    for (;;) {
        if (n + 1 >= cap) {
            if (cap - 1 >= max_bytes) {
                free(buf);
                close(fd);
                return pg_err_fail(err, "%s: larger than the limit of %zu bytes", path, max_bytes);
            }
            size_t ncap = cap * 2 > max_bytes + 1 ? max_bytes + 1 : cap * 2;
            char *nb = realloc(buf, ncap);
            if (!nb) {
                free(buf);
                close(fd);
                return pg_err_fail(err, "%s: out of memory", path);
            }
            buf = nb;
            cap = ncap;
        }
        ssize_t r = read(fd, buf + n, cap - 1 - n);
        if (r < 0) {
            if (errno == EINTR)
                continue;
            int e = errno;
            free(buf);
            close(fd);
            return pg_err_fail(err, "%s: read error: %s", path, strerror(e));
        }
        if (r == 0)
            break;
        n += (size_t)r;
    }
    close(fd);
    buf[n] = '\0';
    f->data = buf;
    f->size = n;
    return 0;
}

int pg_file_check_input(const char *path, const char *expected, pg_err *err)
{
    struct stat st;
    if (stat(path, &st) != 0)
        return pg_err_fail(err, "%s: cannot read: expected %s (%s)", path, expected, strerror(errno));
    if (S_ISDIR(st.st_mode))
        return pg_err_fail(err, "%s: cannot read: expected %s (it is a directory)", path, expected);
    if (!S_ISREG(st.st_mode))
        return pg_err_fail(err, "%s: cannot read: expected %s (not a regular file)", path, expected);
    return 0; /* permissions are reported by the read itself ("cannot open: ...") */
}

void pg_file_free(pg_file *f)
{
    if (!f)
        return;
    free(f->data);
    f->data = NULL;
    f->size = 0;
}

static int write_atomic_regular(const char *path, const void *data, size_t size, pg_err *err);

/* Writes everything to fd; 0 or errno. */
static int write_all(int fd, const void *data, size_t size)
{
    const char *p = data;
    while (size > 0) {
        ssize_t w = write(fd, p, size);
        if (w < 0) {
            if (errno == EINTR)
                continue;
            return errno;
        }
        p += w;
        size -= (size_t)w;
    }
    return 0;
}

/* A target that is not a regular file (/dev/stdout, /dev/null, a FIFO, a
 * terminal) is written in place: renaming a temporary file over it would
 * replace the device node or the symlink itself (as root, /dev/full would
 * become a regular file and the write would "succeed"). */
static int write_in_place(const char *path, const void *data, size_t size, pg_err *err)
{
    int fd = open(path, O_WRONLY);
    if (fd < 0)
        return pg_err_fail(err, "%s: cannot open for writing: %s", path, strerror(errno));
    int e = write_all(fd, data, size);
    if (close(fd) != 0 && e == 0)
        e = errno;
    if (e)
        return pg_err_fail(err, "%s: write error: %s", path, strerror(e));
    return 0;
}

int pg_file_write_atomic(const char *path, const void *data, size_t size, pg_err *err)
{
    struct stat st;
    if (stat(path, &st) == 0 && !S_ISREG(st.st_mode)) {
        if (S_ISDIR(st.st_mode))
            return pg_err_fail(err, "%s: is a directory, expected a file to write", path);
        return write_in_place(path, data, size, err);
    }
    /* A symlink to a regular file: replace its target, keep the link. */
    char *resolved = NULL;
    struct stat lst;
    if (lstat(path, &lst) == 0 && S_ISLNK(lst.st_mode) && (resolved = realpath(path, NULL)) != NULL)
        path = resolved;
    int rc = write_atomic_regular(path, data, size, err);
    free(resolved);
    return rc;
}

static int write_atomic_regular(const char *path, const void *data, size_t size, pg_err *err)
{
    size_t len = strlen(path);
    char *tmp = malloc(len + 16);
    if (!tmp)
        return pg_err_fail(err, "%s: out of memory", path);
    snprintf(tmp, len + 16, "%s.tmpXXXXXX", path);
    int fd = mkstemp(tmp);
    if (fd < 0) {
        int e = errno;
        free(tmp);
        return pg_err_fail(err, "%s: cannot create: %s", path, strerror(e));
    }
    int we = write_all(fd, data, size);
    if (we) {
        close(fd);
        unlink(tmp);
        free(tmp);
        return pg_err_fail(err, "%s: write error: %s", path, strerror(we));
    }
    if (fchmod(fd, 0644) != 0 || fsync(fd) != 0 || close(fd) != 0) {
        int e = errno;
        unlink(tmp);
        free(tmp);
        return pg_err_fail(err, "%s: write error: %s", path, strerror(e));
    }
    if (rename(tmp, path) != 0) {
        int e = errno;
        unlink(tmp);
        free(tmp);
        return pg_err_fail(err, "%s: cannot rename into place: %s", path, strerror(e));
    }
    free(tmp);
    return 0;
}

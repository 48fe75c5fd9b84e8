/* Files replaced atomically; see atomic_file.h. POSIX I/O (fsync, rename,
 * opendir, kill): stdio cannot sync a file to the disc. */
#include "io/atomic_file.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <unistd.h>

const char *gj_afile_reason(int e, char *buf, size_t size)
{
    if (strerror_r(e, buf, size) != 0) snprintf(buf, size, "error %d", e);
    return buf;
}

static gj_status io_error(gj_afile *a, int e, const char *step)
{
    char why[96];
    return gj_fail(a->obj, GJ_ERR_IO, "cannot write '%.150s': %s (%s)", a->path,
                   gj_afile_reason(e, why, sizeof why), step);
}

static void release(gj_afile *a)
{
    free(a->tmp);
    a->tmp = NULL;
    a->f = NULL;
}

gj_status gj_afile_open(gj_afile *a, const gj_object *obj, const char *path)
{
    memset(a, 0, sizeof *a);
    a->obj = obj;
    GJ_CHECK_PTR(obj, path);
    if (path[0] == '\0') return gj_fail(obj, GJ_ERR_INVALID, "path must not be empty");
    const size_t size = strlen(path) + 48;
    a->path = path;
    a->tmp = malloc(size);
    if (a->tmp == NULL)
        return gj_fail(obj, GJ_ERR_NOMEM, "out of memory for the temporary name of '%.150s'", path);
    const long pid = (long)getpid();
    int e = EEXIST;
    for (int k = 0; k < 1000; k++) {
        snprintf(a->tmp, size, "%s.%ld-%d.tmp", path, pid, k);
        int fd = open(a->tmp, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
        if (fd >= 0) {
            a->f = fdopen(fd, "wb");
            if (a->f != NULL) return GJ_OK;
            e = errno;
            close(fd);
            remove(a->tmp);
            break;
        }
        e = errno;
        if (e != EEXIST) break;
    }
    gj_status st = io_error(a, e, "creating a temporary file beside it");
    release(a);
    return st;
}

void gj_afile_write(gj_afile *a, const void *data, size_t size)
{
    if (a->f == NULL || a->err || size == 0) return;
    errno = 0;
    if (fwrite(data, 1, size, a->f) != size) {
        a->err = errno ? errno : EIO;
        a->step = "writing";
    }
}

void gj_afile_puts(gj_afile *a, const char *s)
{
    gj_afile_write(a, s, strlen(s));
}

void gj_afile_printf(gj_afile *a, const char *fmt, ...)
{
    if (a->f == NULL || a->err) return;
    /* numbers in the C locale whatever the host process chose (object.h) */
    gj_c_numeric loc;
    if (gj_c_numeric_enter(&loc) != 0) {
        a->err = ENOMEM;
        a->step = "creating the C locale for numbers";
        return;
    }
    va_list ap;
    va_start(ap, fmt);
    errno = 0;
    int n = vfprintf(a->f, fmt, ap);
    va_end(ap);
    int e = errno;
    gj_c_numeric_leave(&loc);
    if (n < 0) {
        a->err = e ? e : EIO;
        a->step = "writing";
    }
}

void gj_afile_abort(gj_afile *a)
{
    int e = errno;
    if (a->f != NULL) fclose(a->f);
    if (a->tmp != NULL) remove(a->tmp);
    release(a);
    errno = e;
}

/* The directory holding path into dir (room for strlen(path) + 2 bytes):
 * "." for a bare name, "/" for a file in the root. */
static void dir_of(const char *path, char *dir)
{
    const char *slash = strrchr(path, '/');
    if (slash == NULL) {
        strcpy(dir, ".");
    } else if (slash == path) {
        strcpy(dir, "/");
    } else {
        memcpy(dir, path, (size_t)(slash - path));
        dir[slash - path] = '\0';
    }
}

/* Syncs the directory holding path, so that the rename itself is durable.
 * Where the directory cannot be opened for reading, or the file system
 * cannot sync directories, there is nothing more to do. */
static gj_status sync_directory(gj_afile *a)
{
    char *dir = a->tmp; /* longer than path, so room for its directory */
    dir_of(a->path, dir);
    int fd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0) return GJ_OK;
    int rc = fsync(fd), e = errno;
    close(fd);
    if (rc != 0 && e != EINVAL && e != ENOTSUP && e != EROFS)
        return io_error(a, e, "saved, but syncing its directory failed");
    return GJ_OK;
}

gj_status gj_afile_commit(gj_afile *a, int sync)
{
    if (a->f == NULL) {
        release(a);
        return gj_fail(a->obj, GJ_ERR_STATE, "no file is open");
    }
    if (!a->err) {
        errno = 0;
        if (fflush(a->f) != 0) {
            a->err = errno ? errno : EIO;
            a->step = "flushing";
        }
    }
    if (!a->err && sync && fsync(fileno(a->f)) != 0) {
        a->err = errno;
        a->step = "syncing to the disc";
    }
    errno = 0;
    int closed = fclose(a->f);
    a->f = NULL;
    if (closed != 0 && !a->err) {
        a->err = errno ? errno : EIO;
        a->step = "closing";
    }
    if (!a->err && rename(a->tmp, a->path) != 0) {
        a->err = errno;
        a->step = "renaming the complete temporary file into place";
    }
    a->in_place = !a->err;
    gj_status st = GJ_OK;
    if (a->err) {
        st = io_error(a, a->err, a->step);
        remove(a->tmp);
    } else if (sync) {
        st = sync_directory(a);
    }
    release(a);
    return st;
}

/* Reads the digits of s[*i ..] as a number; 0 if there are none. */
static int digits(const char *s, size_t *i, long *v)
{
    size_t k = *i;
    long n = 0;
    while (s[k] >= '0' && s[k] <= '9') {
        if (n > (LONG_MAX - 9) / 10) return 0;
        n = 10 * n + (s[k] - '0');
        k++;
    }
    if (k == *i) return 0;
    *i = k;
    *v = n;
    return 1;
}

/* Whether `name` (a file name without directory) is a temporary of this
 * writer, <base>.<pid>-<k>.tmp with a non-empty base: the length of base
 * (0: not one); *pid receives pid. */
static size_t temp_pid(const char *name, long *pid)
{
    const size_t len = strlen(name);
    static const char ext[] = ".tmp";
    if (len < sizeof ext || strcmp(name + len - (sizeof ext - 1), ext) != 0) return 0;
    /* The last '.' before ".tmp" starts "<pid>-<k>": the base is non-empty. */
    const size_t stem = len - (sizeof ext - 1);
    size_t dot = stem;
    while (dot > 0 && name[dot - 1] != '.') dot--;
    if (dot < 2) return 0;
    size_t i = dot;
    long p, k;
    if (!digits(name, &i, &p) || name[i] != '-') return 0;
    i++;
    if (!digits(name, &i, &k) || i != stem || p <= 0) return 0;
    *pid = p;
    return dot - 1;
}

/* The stale temporaries in `dir`; with `base`, only those of the file
 * of that name (<base>.<pid>-<k>.tmp). */
static long remove_stale(const char *dir, const char *base)
{
    DIR *d = opendir(dir);
    if (d == NULL) return -1;
    long removed = 0;
    const long self = (long)getpid();
    const size_t dlen = strlen(dir), blen = base != NULL ? strlen(base) : 0;
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        long pid;
        const size_t of = temp_pid(e->d_name, &pid);
        if (of == 0 || pid == self) continue;
        if (base != NULL && (of != blen || strncmp(e->d_name, base, blen) != 0)) continue;
        if (kill((pid_t)pid, 0) == 0 || errno != ESRCH) continue; /* alive, or not ours to judge */
        size_t n = dlen + strlen(e->d_name) + 2;
        char *path = malloc(n);
        if (path == NULL) break;
        snprintf(path, n, "%s/%s", dir, e->d_name);
        removed += remove(path) == 0;
        free(path);
    }
    closedir(d);
    return removed;
}

long gj_afile_remove_stale(const char *dir)
{
    return remove_stale(dir, NULL);
}

long gj_afile_remove_stale_of(const char *path)
{
    char *dir = malloc(strlen(path) + 2);
    if (dir == NULL) return -1;
    const char *slash = strrchr(path, '/');
    dir_of(path, dir);
    long removed = remove_stale(dir, slash != NULL ? slash + 1 : path);
    free(dir);
    return removed;
}

long gj_afile_remove_stale_beside(const char *path)
{
    char *dir = malloc(strlen(path) + 2);
    if (dir == NULL) return -1;
    dir_of(path, dir);
    long removed = remove_stale(dir, NULL);
    free(dir);
    return removed;
}

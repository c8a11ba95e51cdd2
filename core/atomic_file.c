#include "core/atomic_file.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <time.h>
#include <unistd.h>

struct kt_atomic_file {
    FILE *fp;
    char *path;
    char *tmp_path;
    char *dir; /* folder of path, for the directory fsync */
    dev_t dev; /* the temporary's identity, while in kt__open_list */
    ino_t ino;
    struct kt_atomic_file *next;
};

/* This process's open temporaries. Record locks belong to the process, so the stale
 * cleanup would take its own threads' (or its own earlier) temporaries for dead ones:
 * it skips those listed here. The mutex also orders a cleanup against a new temporary's
 * registration (kt_atomic_file_open). */
static pthread_mutex_t kt__open_mutex = PTHREAD_MUTEX_INITIALIZER;
static struct kt_atomic_file *kt__open_list;

static int kt__is_own(dev_t dev, ino_t ino)
{
    for (const struct kt_atomic_file *f = kt__open_list; f; f = f->next)
        if (f->dev == dev && f->ino == ino)
            return 1;
    return 0;
}

static void kt__unregister(struct kt_atomic_file *f)
{
    pthread_mutex_lock(&kt__open_mutex);
    for (struct kt_atomic_file **p = &kt__open_list; *p; p = &(*p)->next)
        if (*p == f) {
            *p = f->next;
            break;
        }
    pthread_mutex_unlock(&kt__open_mutex);
}

static char *kt__strdup(const char *s)
{
    size_t n = strlen(s) + 1;
    char *d = malloc(n);
    if (d)
        memcpy(d, s, n);
    return d;
}

static uint64_t kt__splitmix64(uint64_t *state)
{
    uint64_t z = (*state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

/* Opens a fresh temporary with O_EXCL. Creating it with mode 0666 lets the kernel apply
 * the umask, which avoids the process-wide umask() read-and-restore (not thread-safe). */
static int kt__open_temp(const char *dir, const char *base, char *tmp, size_t cap)
{
    static atomic_uint_fast64_t counter;
    static const char alphabet[] = "abcdefghijklmnopqrstuvwxyz0123456789";
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    uint64_t state = ((uint64_t)ts.tv_sec << 30) ^ (uint64_t)ts.tv_nsec ^ ((uint64_t)getpid() << 16) ^
                     atomic_fetch_add(&counter, 1) * 0x100000001b3ull;
    for (int attempt = 0; attempt < 100; ++attempt) {
        uint64_t r = kt__splitmix64(&state);
        char suffix[7];
        for (int i = 0; i < 6; ++i) {
            suffix[i] = alphabet[r % 36];
            r /= 36;
        }
        suffix[6] = '\0';
        /* dir is empty or ends in '/'; the leading dot hides the temporary from listings. */
        snprintf(tmp, cap, "%s.%s.%s.tmp", dir, base, suffix);
        int fd = open(tmp, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
        if (fd >= 0 || errno != EEXIST)
            return fd;
    }
    errno = EEXIST;
    return -1;
}

/* A write lock on the whole temporary while it is being written. POSIX record locks
 * (fcntl F_SETLK) end with the process that holds them, whatever way it ends, so an
 * unlocked temporary is one whose writer died (SIGKILL, power loss) before commit. */
static int kt__lock_whole(int fd)
{
    struct flock l;
    memset(&l, 0, sizeof l);
    l.l_type = F_WRLCK;
    l.l_whence = SEEK_SET;
    return fcntl(fd, F_SETLK, &l);
}

/* Removes the temporaries of `base` in `dir` (".<base>.XXXXXX.tmp") that no live process
 * holds locked: leftovers of a writer killed before commit. Best effort: anything it
 * cannot open or lock is left alone, and so are this process's own (kt__open_list).
 * Called with kt__open_mutex held. */
static void kt__remove_stale_temps(const char *dir, const char *base)
{
    DIR *d = opendir(dir[0] ? dir : ".");
    if (!d)
        return;
    const size_t base_len = strlen(base), want = base_len + 12; /* "." base "." 6 ".tmp" */
    struct dirent *e;
    while ((e = readdir(d))) {
        const char *n = e->d_name;
        if (strlen(n) != want || n[0] != '.' || strncmp(n + 1, base, base_len) != 0 || n[base_len + 1] != '.' ||
            strcmp(n + base_len + 8, ".tmp") != 0)
            continue;
        size_t cap = strlen(dir) + want + 1;
        char *tmp = malloc(cap);
        if (!tmp)
            break;
        snprintf(tmp, cap, "%s%s", dir, n);
        struct stat sb;
        if (lstat(tmp, &sb) != 0 || !S_ISREG(sb.st_mode) || kt__is_own(sb.st_dev, sb.st_ino)) {
            free(tmp);
            continue;
        }
        int fd = open(tmp, O_WRONLY | O_CLOEXEC | O_NOFOLLOW);
        if (fd >= 0) {
            if (kt__lock_whole(fd) == 0)
                unlink(tmp);
            close(fd);
        }
        free(tmp);
    }
    closedir(d);
}

kt_status kt_atomic_file_open(const char *path, kt_atomic_file **out)
{
    if (!path || !path[0] || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_atomic_file_open: path and out must be given");
    const char *slash = strrchr(path, '/');
    const char *base = slash ? slash + 1 : path;
    if (!base[0])
        return kt_fail(KT_ERR_INVALID_ARG, "%s: not a file name (ends in '/')", path);

    size_t dir_len = (size_t)(base - path);
    kt_atomic_file *f = calloc(1, sizeof *f);
    size_t tmp_cap = strlen(path) + 16;
    if (f) {
        f->path = kt__strdup(path);
        f->tmp_path = malloc(tmp_cap);
        f->dir = malloc(dir_len + 2);
    }
    if (!f || !f->path || !f->tmp_path || !f->dir) {
        if (f) {
            free(f->path);
            free(f->tmp_path);
            free(f->dir);
        }
        free(f);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "%s: out of memory opening the output", path);
    }
    memcpy(f->dir, path, dir_len);
    f->dir[dir_len] = '\0';

    pthread_mutex_lock(&kt__open_mutex);
    kt__remove_stale_temps(f->dir, base);
    pthread_mutex_unlock(&kt__open_mutex);
    int fd = -1;
    for (int attempt = 0; attempt < 10; ++attempt) {
        fd = kt__open_temp(f->dir, base, f->tmp_path, tmp_cap);
        if (fd < 0)
            break;
        /* Between our open and our lock another process's cleanup may have taken the
         * lock (ours then fails) or already unlinked the file (the name then no longer
         * leads to our file): start again with a new name. A file system without record
         * locks (ENOLCK, EINVAL) keeps the temporary, it only loses the stale cleanup. */
        struct stat by_fd, by_name;
        if (kt__lock_whole(fd) != 0 && (errno == EAGAIN || errno == EACCES)) {
            close(fd);
            fd = -1;
            continue;
        }
        pthread_mutex_lock(&kt__open_mutex);
        int mine = fstat(fd, &by_fd) == 0 && stat(f->tmp_path, &by_name) == 0 && by_fd.st_ino == by_name.st_ino &&
                   by_fd.st_dev == by_name.st_dev;
        if (mine) {
            f->dev = by_fd.st_dev;
            f->ino = by_fd.st_ino;
            f->next = kt__open_list;
            kt__open_list = f;
        }
        pthread_mutex_unlock(&kt__open_mutex);
        if (mine)
            break;
        close(fd);
        fd = -1;
    }
    if (fd < 0) {
        int e = errno;
        kt_status s = kt_fail(KT_ERR_IO, "%s: cannot create a temporary file in '%s': %s", path,
                              dir_len ? f->dir : ".", strerror(e));
        free(f->path);
        free(f->tmp_path);
        free(f->dir);
        free(f);
        return s;
    }
    f->fp = fdopen(fd, "wb");
    if (!f->fp) {
        int e = errno;
        kt__unregister(f);
        close(fd);
        unlink(f->tmp_path);
        kt_status s = kt_fail(KT_ERR_IO, "%s: cannot open a stream: %s", path, strerror(e));
        free(f->path);
        free(f->tmp_path);
        free(f->dir);
        free(f);
        return s;
    }
    *out = f;
    return KT_OK;
}

FILE *kt_atomic_file_stream(kt_atomic_file *f) { return f ? f->fp : NULL; }

const char *kt_atomic_file_path(const kt_atomic_file *f) { return f ? f->path : NULL; }

static void kt__atomic_file_free(kt_atomic_file *f)
{
    kt__unregister(f);
    free(f->path);
    free(f->tmp_path);
    free(f->dir);
    free(f);
}

void kt_atomic_file_abort(kt_atomic_file *f)
{
    if (!f)
        return;
    if (f->fp)
        fclose(f->fp);
    unlink(f->tmp_path);
    kt__atomic_file_free(f);
}

/* Syncs the folder so the rename itself is durable. File systems that cannot sync a
 * directory (EINVAL) give no stronger guarantee, so that is not an error. */
/* Why an earlier write on the stream failed: stdio keeps only the error flag, so the two
 * usual causes are checked again here, a file size limit (ulimit -f, EFBIG) and a full
 * file system (ENOSPC); anything else is EIO. */
static int kt__write_errno(FILE *fp)
{
    struct rlimit rl;
    off_t at = ftello(fp);
    if (getrlimit(RLIMIT_FSIZE, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY && at >= 0 &&
        (rlim_t)at + BUFSIZ >= rl.rlim_cur)
        return EFBIG;
    struct statvfs vfs;
    if (fstatvfs(fileno(fp), &vfs) == 0 && vfs.f_bavail == 0)
        return ENOSPC;
    return EIO;
}

kt_status kt_atomic_file_fail_write(kt_atomic_file *f)
{
    if (!f)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_atomic_file_fail_write: file is NULL");
    fflush(f->fp);
    const int e = kt__write_errno(f->fp);
    kt_status s = kt_fail(KT_ERR_IO, "%s: cannot write the file: %s", f->path, strerror(e));
    kt_atomic_file_abort(f);
    return s;
}

static int kt__sync_dir(const char *dir)
{
    int fd = open(dir[0] ? dir : ".", O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0)
        return errno == EACCES ? 0 : -1;
    int r = fsync(fd);
    int e = errno;
    close(fd);
    if (r != 0 && e != EINVAL && e != EROFS) {
        errno = e;
        return -1;
    }
    return 0;
}

kt_status kt_atomic_file_commit(kt_atomic_file *f)
{
    if (!f)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_atomic_file_commit: file is NULL");
    const char *step = NULL;
    int e = 0;
    if (fflush(f->fp) != 0) {
        step = "cannot write";
        e = errno;
    } else if (ferror(f->fp)) {
        step = "cannot write";
        e = kt__write_errno(f->fp);
    } else if (fsync(fileno(f->fp)) != 0) {
        step = "cannot sync";
        e = errno;
    }
    /* Renamed while still open: closing drops the record lock, and an unlocked temporary
     * may be taken for a dead writer's by another process's cleanup. The data is synced
     * by now, so a close error after the rename loses nothing. */
    if (!step && rename(f->tmp_path, f->path) != 0) {
        step = "cannot replace";
        e = errno;
    }
    fclose(f->fp);
    f->fp = NULL;
    if (step) {
        unlink(f->tmp_path);
        kt_status s = kt_fail(KT_ERR_IO, "%s: %s the file: %s", f->path, step, strerror(e));
        kt__atomic_file_free(f);
        return s;
    }
    kt_status s = KT_OK;
    if (kt__sync_dir(f->dir) != 0)
        s = kt_fail(KT_ERR_IO, "%s: the new content is in place, but syncing its folder failed: %s", f->path, strerror(errno));
    kt__atomic_file_free(f);
    return s;
}

kt_status kt_file_write_atomic(const char *path, const void *data, size_t size)
{
    if (size > 0 && !data)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_file_write_atomic: data is NULL");
    kt_atomic_file *f;
    kt_status s = kt_atomic_file_open(path, &f);
    if (s != KT_OK)
        return s;
    if (size > 0 && fwrite(data, 1, size, f->fp) != size) {
        int e = errno;
        kt_atomic_file_abort(f);
        return kt_fail(KT_ERR_IO, "%s: cannot write %zu bytes: %s", path, size, strerror(e));
    }
    return kt_atomic_file_commit(f);
}

kt_status kt_file_read_all(const char *path, char **data, size_t *size)
{
    if (!path || !data || !size)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_file_read_all: path, data and size must be given");
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return kt_fail(KT_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    struct stat st;
    if (fstat(fd, &st) != 0) {
        int e = errno;
        close(fd);
        return kt_fail(KT_ERR_IO, "%s: cannot stat: %s", path, strerror(e));
    }
    if (S_ISDIR(st.st_mode)) {
        close(fd);
        return kt_fail(KT_ERR_IO, "%s: cannot read: %s", path, strerror(EISDIR));
    }
    /* Regular files give their size up front (+1 for the NUL, +1 so the read that sees
     * end of file needs no growth); pipes and devices grow the buffer. */
    size_t cap = S_ISREG(st.st_mode) && st.st_size > 0 ? (size_t)st.st_size + 2 : 4096;
    if (S_ISREG(st.st_mode) && (uintmax_t)st.st_size >= (uintmax_t)SIZE_MAX / 2) {
        close(fd);
        return kt_fail(KT_ERR_IO, "%s: file too large to read into memory", path);
    }
    char *buf = malloc(cap);
    if (!buf) {
        close(fd);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "%s: cannot allocate %zu bytes", path, cap);
    }
    size_t len = 0;
    for (;;) {
        if (len + 1 >= cap) {
            if (cap > SIZE_MAX / 4) {
                free(buf);
                close(fd);
                return kt_fail(KT_ERR_IO, "%s: file too large to read into memory", path);
            }
            char *nb = realloc(buf, cap * 2);
            if (!nb) {
                free(buf);
                close(fd);
                return kt_fail(KT_ERR_OUT_OF_MEMORY, "%s: cannot allocate %zu bytes", path, cap * 2);
            }
            buf = nb;
            cap *= 2;
        }
        ssize_t r = read(fd, buf + len, cap - 1 - len);
        if (r < 0) {
            if (errno == EINTR)
                continue;
            int e = errno;
            free(buf);
            close(fd);
            return kt_fail(KT_ERR_IO, "%s: cannot read: %s", path, strerror(e));
        }
        if (r == 0)
            break;
        len += (size_t)r;
    }
    close(fd);
    buf[len] = '\0';
    *data = buf;
    *size = len;
    return KT_OK;
}

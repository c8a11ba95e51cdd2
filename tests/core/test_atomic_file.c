#include "tests/kt_test.h"

#include "core/atomic_file.h"

#include <dirent.h>
#include <errno.h>
#include <signal.h>
#include <stdint.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

/* Removes everything inside `dir` (two levels deep is all these tests create). */
static void clear_dir(const char *dir, int depth)
{
    DIR *d = opendir(dir);
    if (!d)
        return;
    struct dirent *e;
    char p[1024];
    while ((e = readdir(d)) != NULL) {
        if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0)
            continue;
        snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
        struct stat st;
        if (lstat(p, &st) == 0 && S_ISDIR(st.st_mode)) {
            chmod(p, 0755);
            if (depth > 0)
                clear_dir(p, depth - 1);
            rmdir(p);
        } else {
            unlink(p);
        }
    }
    closedir(d);
}

/* A fresh, empty folder KT_TEST_TMP/<name>. */
static const char *fresh_dir(const char *name, char *buf, size_t cap)
{
    snprintf(buf, cap, "%s/%s", KT_TEST_TMP, name);
    mkdir(KT_TEST_TMP, 0755);
    mkdir(buf, 0755);
    chmod(buf, 0755);
    clear_dir(buf, 2);
    return buf;
}

/* Names in `dir` joined by '|', sorted by readdir order; returns the count. */
static int list_dir(const char *dir, char *names, size_t cap)
{
    DIR *d = opendir(dir);
    names[0] = '\0';
    if (!d)
        return -1;
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0)
            continue;
        if (n++)
            strncat(names, "|", cap - strlen(names) - 1);
        strncat(names, e->d_name, cap - strlen(names) - 1);
    }
    closedir(d);
    return n;
}

static int file_equals(const char *path, const char *expected, size_t len)
{
    char *data = NULL;
    size_t size = 0;
    if (kt_file_read_all(path, &data, &size) != KT_OK)
        return 0;
    int eq = size == len && memcmp(data, expected, len) == 0 && data[size] == '\0';
    free(data);
    return eq;
}

KT_TEST(commit_writes_content)
{
    char dir[512], path[600], names[1024];
    fresh_dir("af_commit", dir, sizeof dir);
    snprintf(path, sizeof path, "%s/out.json", dir);
    kt_atomic_file *f = NULL;
    KT_ASSERT_OK(kt_atomic_file_open(path, &f));
    KT_ASSERT(strcmp(kt_atomic_file_path(f), path) == 0);
    FILE *s = kt_atomic_file_stream(f);
    KT_ASSERT(s);
    fprintf(s, "{\"frames\": %d}\n", 120);
    /* Before commit only the hidden temporary exists, named after the target. */
    KT_ASSERT(list_dir(dir, names, sizeof names) == 1);
    KT_ASSERT_MSG(strncmp(names, ".out.json.", 10) == 0 && strlen(names) == 10 + 6 + 4 &&
                      strcmp(names + strlen(names) - 4, ".tmp") == 0,
                  "%s", names);
    KT_ASSERT_OK(kt_atomic_file_commit(f));
    KT_ASSERT(list_dir(dir, names, sizeof names) == 1 && strcmp(names, "out.json") == 0);
    KT_ASSERT(file_equals(path, "{\"frames\": 120}\n", 16));
}

KT_TEST(committed_mode_follows_umask)
{
    char dir[512], path[600];
    fresh_dir("af_mode", dir, sizeof dir);
    snprintf(path, sizeof path, "%s/m.txt", dir);
    mode_t old = umask(027);
    kt_status s = kt_file_write_atomic(path, "x", 1);
    umask(old);
    KT_ASSERT_OK(s);
    struct stat st;
    KT_ASSERT(stat(path, &st) == 0);
    KT_ASSERT_MSG((st.st_mode & 0777) == (0666 & ~027), "mode %o", (unsigned)(st.st_mode & 0777));
}

KT_TEST(abort_leaves_existing_file_identical)
{
    char dir[512], path[600], names[1024];
    fresh_dir("af_abort", dir, sizeof dir);
    snprintf(path, sizeof path, "%s/clip.bvh", dir);
    const char old[] = "HIERARCHY\nROOT Hips\n\0binary\xff tail";
    KT_ASSERT_OK(kt_file_write_atomic(path, old, sizeof old - 1));
    kt_atomic_file *f = NULL;
    KT_ASSERT_OK(kt_atomic_file_open(path, &f));
    fputs("something else entirely", kt_atomic_file_stream(f));
    kt_atomic_file_abort(f);
    kt_atomic_file_abort(NULL);
    KT_ASSERT(file_equals(path, old, sizeof old - 1));
    KT_ASSERT_MSG(list_dir(dir, names, sizeof names) == 1 && strcmp(names, "clip.bvh") == 0, "%s", names);
}

KT_TEST(commit_onto_directory_fails_cleanly)
{
    char dir[512], target[600], inner[700], names[1024];
    fresh_dir("af_isdir", dir, sizeof dir);
    snprintf(target, sizeof target, "%s/target", dir);
    KT_ASSERT(mkdir(target, 0755) == 0);
    snprintf(inner, sizeof inner, "%s/keep.txt", target);
    KT_ASSERT_OK(kt_file_write_atomic(inner, "keep", 4));
    kt_atomic_file *f = NULL;
    KT_ASSERT_OK(kt_atomic_file_open(target, &f));
    fputs("would replace a folder", kt_atomic_file_stream(f));
    kt_status s = kt_atomic_file_commit(f);
    KT_ASSERT_STATUS(KT_ERR_IO, s);
    KT_ASSERT_MSG(strstr(kt_status_detail(), target) != NULL, "%s", kt_status_detail());
    KT_ASSERT_MSG(strstr(kt_status_detail(), strerror(EISDIR)) != NULL, "%s", kt_status_detail());
    KT_ASSERT_MSG(list_dir(dir, names, sizeof names) == 1 && strcmp(names, "target") == 0, "left: %s", names);
    KT_ASSERT(file_equals(inner, "keep", 4));
    /* Same through the whole-buffer call. */
    KT_ASSERT_STATUS(KT_ERR_IO, kt_file_write_atomic(target, "abc", 3));
    KT_ASSERT(list_dir(dir, names, sizeof names) == 1);
}

KT_TEST(write_error_fails_commit_and_keeps_old)
{
    char dir[512], path[600], names[1024];
    fresh_dir("af_ferror", dir, sizeof dir);
    snprintf(path, sizeof path, "%s/tracks.trc", dir);
    KT_ASSERT_OK(kt_file_write_atomic(path, "good old data\n", 14));
    kt_atomic_file *f = NULL;
    KT_ASSERT_OK(kt_atomic_file_open(path, &f));
    FILE *s = kt_atomic_file_stream(f);
    fputs("half a fi", s);
    /* Reading a write-only stream sets its error indicator, as a failed write would. */
    KT_ASSERT(fgetc(s) == EOF && ferror(s));
    KT_ASSERT_STATUS(KT_ERR_IO, kt_atomic_file_commit(f));
    KT_ASSERT_MSG(strstr(kt_status_detail(), path) != NULL, "%s", kt_status_detail());
    KT_ASSERT(file_equals(path, "good old data\n", 14));
    KT_ASSERT_MSG(list_dir(dir, names, sizeof names) == 1 && strcmp(names, "tracks.trc") == 0, "left: %s", names);
}

KT_TEST(missing_or_bad_folder_fails_cleanly)
{
    char dir[512], path[700], names[1024];
    fresh_dir("af_nofolder", dir, sizeof dir);
    kt_atomic_file *f = (kt_atomic_file *)0x1;
    snprintf(path, sizeof path, "%s/does/not/exist.json", dir);
    KT_ASSERT_STATUS(KT_ERR_IO, kt_atomic_file_open(path, &f));
    KT_ASSERT(f == (kt_atomic_file *)0x1);
    KT_ASSERT_MSG(strstr(kt_status_detail(), path) && strstr(kt_status_detail(), strerror(ENOENT)), "%s",
                  kt_status_detail());
    KT_ASSERT_STATUS(KT_ERR_IO, kt_file_write_atomic(path, "x", 1));

    /* A regular file used as a folder fails for root too. */
    char plain[600];
    snprintf(plain, sizeof plain, "%s/plain", dir);
    KT_ASSERT_OK(kt_file_write_atomic(plain, "p", 1));
    snprintf(path, sizeof path, "%s/plain/child.json", dir);
    KT_ASSERT_STATUS(KT_ERR_IO, kt_file_write_atomic(path, "x", 1));
    KT_ASSERT_MSG(strstr(kt_status_detail(), strerror(ENOTDIR)), "%s", kt_status_detail());
    KT_ASSERT(list_dir(dir, names, sizeof names) == 1 && strcmp(names, "plain") == 0);
    KT_ASSERT(file_equals(plain, "p", 1));

    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_atomic_file_open("", &f));
    snprintf(path, sizeof path, "%s/", dir);
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_atomic_file_open(path, &f));
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_atomic_file_commit(NULL));
}

KT_TEST(unwritable_folder_fails_cleanly_when_not_root)
{
    char dir[512], path[600], names[1024];
    fresh_dir("af_readonly", dir, sizeof dir);
    snprintf(path, sizeof path, "%s/out.txt", dir);
    KT_ASSERT_OK(kt_file_write_atomic(path, "old", 3));
    KT_ASSERT(chmod(dir, 0555) == 0);
    kt_status s = kt_file_write_atomic(path, "new", 3);
    chmod(dir, 0755);
    /* root bypasses folder permissions, so there the write succeeds. */
    if (geteuid() == 0) {
        KT_ASSERT_OK(s);
        KT_ASSERT(file_equals(path, "new", 3));
    } else {
        KT_ASSERT_STATUS(KT_ERR_IO, s);
        KT_ASSERT(strstr(kt_status_detail(), strerror(EACCES)) != NULL);
        KT_ASSERT(file_equals(path, "old", 3));
    }
    KT_ASSERT(list_dir(dir, names, sizeof names) == 1 && strcmp(names, "out.txt") == 0);
}

KT_TEST(writing_twice_replaces)
{
    char dir[512], path[600], names[1024];
    fresh_dir("af_twice", dir, sizeof dir);
    snprintf(path, sizeof path, "%s/report.txt", dir);
    KT_ASSERT_OK(kt_file_write_atomic(path, "a much longer first version\n", 28));
    KT_ASSERT_OK(kt_file_write_atomic(path, "short\n", 6));
    KT_ASSERT(file_equals(path, "short\n", 6));
    KT_ASSERT_OK(kt_file_write_atomic(path, NULL, 0));
    KT_ASSERT(file_equals(path, "", 0));
    KT_ASSERT(list_dir(dir, names, sizeof names) == 1);
}

KT_TEST(concurrent_temporaries_are_distinct)
{
    char dir[512], path[600], names[4096];
    fresh_dir("af_many", dir, sizeof dir);
    snprintf(path, sizeof path, "%s/same.json", dir);
    kt_atomic_file *f[16];
    for (int i = 0; i < 16; ++i)
        KT_ASSERT_OK(kt_atomic_file_open(path, &f[i]));
    KT_ASSERT(list_dir(dir, names, sizeof names) == 16);
    for (int i = 0; i < 16; ++i)
        fprintf(kt_atomic_file_stream(f[i]), "writer %d\n", i);
    for (int i = 0; i < 15; ++i)
        kt_atomic_file_abort(f[i]);
    KT_ASSERT_OK(kt_atomic_file_commit(f[15]));
    KT_ASSERT(list_dir(dir, names, sizeof names) == 1);
    KT_ASSERT(file_equals(path, "writer 15\n", 10));
}

/* A child opens `path` through the atomic writer, writes, says so on `ready` and then
 * waits on `go` (EOF: abort and exit). Returns its pid once its temporary exists. */
static pid_t start_writer(const char *path, int *go_write)
{
    int ready[2], go[2];
    if (pipe(ready) != 0 || pipe(go) != 0)
        return -1;
    pid_t pid = fork();
    if (pid == 0) {
        close(ready[0]);
        close(go[1]);
        kt_atomic_file *f = NULL;
        char c = kt_atomic_file_open(path, &f) == KT_OK ? 'y' : 'n';
        if (f)
            fputs("partial", kt_atomic_file_stream(f));
        if (f)
            fflush(kt_atomic_file_stream(f));
        if (write(ready[1], &c, 1) != 1)
            _exit(1);
        while (read(go[0], &c, 1) > 0)
            ;
        kt_atomic_file_abort(f);
        _exit(0);
    }
    close(ready[1]);
    close(go[0]);
    char c = 'n';
    const int ok = pid > 0 && read(ready[0], &c, 1) == 1 && c == 'y';
    close(ready[0]);
    *go_write = go[1];
    return ok ? pid : -1;
}

/* The stale cleanup of core/atomic_file.h with real processes: the temporary of a writer
 * SIGKILLed before commit is removed by the next open of the same target; a live writer's
 * (another process, its record lock held) and another target's dead one are kept. */
KT_TEST(killed_writers_temporaries_removed_live_ones_kept)
{
    char dir[512], path[600], other[600], names[4096];
    fresh_dir("af_stale", dir, sizeof dir);
    snprintf(path, sizeof path, "%s/out.json", dir);
    snprintf(other, sizeof other, "%s/other.json", dir);
    int go_dead = -1, go_other = -1, go_live = -1, st = 0;
    /* The live writer first: a writer's open removes the dead temporaries of its target, so
     * the killed one must start after it (and its open leaves the live one alone). */
    pid_t live = start_writer(path, &go_live);
    KT_ASSERT(live > 0);
    pid_t dead = start_writer(path, &go_dead), dead_other = start_writer(other, &go_other);
    KT_ASSERT(dead > 0 && dead_other > 0);
    kill(dead, SIGKILL);
    kill(dead_other, SIGKILL);
    KT_ASSERT(waitpid(dead, &st, 0) == dead && WIFSIGNALED(st));
    KT_ASSERT(waitpid(dead_other, &st, 0) == dead_other && WIFSIGNALED(st));
    close(go_dead);
    close(go_other);
    /* The live writer's temporary and two killed writers'. */
    KT_ASSERT(list_dir(dir, names, sizeof names) == 3);

    KT_ASSERT_OK(kt_file_write_atomic(path, "new\n", 4));
    const int after = list_dir(dir, names, sizeof names);
    printf("after the next write of out.json: %s\n", names);
    /* out.json, the live writer's temporary, other.json's dead one. */
    KT_ASSERT(after == 3);
    KT_ASSERT(file_equals(path, "new\n", 4));
    int live_tmp = 0, other_tmp = 0;
    for (char *n = strtok(names, "|"); n; n = strtok(NULL, "|")) {
        live_tmp += !strncmp(n, ".out.json.", 10);
        other_tmp += !strncmp(n, ".other.json.", 12);
    }
    KT_ASSERT(live_tmp == 1 && other_tmp == 1);

    close(go_live); /* the live writer aborts: its temporary goes with it */
    KT_ASSERT(waitpid(live, &st, 0) == live && WIFEXITED(st) && WEXITSTATUS(st) == 0);
    KT_ASSERT_OK(kt_file_write_atomic(other, "o\n", 2));
    KT_ASSERT(list_dir(dir, names, sizeof names) == 2);
}

KT_TEST(read_all_whole_files_and_errors)
{
    char dir[512], path[600];
    fresh_dir("af_read", dir, sizeof dir);
    snprintf(path, sizeof path, "%s/blob.bin", dir);
    static unsigned char blob[300000];
    uint64_t x = 88172645463325252ull;
    for (size_t i = 0; i < sizeof blob; ++i) {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        blob[i] = (unsigned char)x;
    }
    KT_ASSERT_OK(kt_file_write_atomic(path, blob, sizeof blob));
    char *data = NULL;
    size_t size = 0;
    KT_ASSERT_OK(kt_file_read_all(path, &data, &size));
    KT_ASSERT(size == sizeof blob && memcmp(data, blob, size) == 0 && data[size] == '\0');
    free(data);

    data = (char *)0x1;
    size = 7;
    snprintf(path, sizeof path, "%s/absent.json", dir);
    KT_ASSERT_STATUS(KT_ERR_IO, kt_file_read_all(path, &data, &size));
    KT_ASSERT(data == (char *)0x1 && size == 7);
    KT_ASSERT(strstr(kt_status_detail(), path) && strstr(kt_status_detail(), strerror(ENOENT)));
    KT_ASSERT_STATUS(KT_ERR_IO, kt_file_read_all(dir, &data, &size));
    KT_ASSERT(strstr(kt_status_detail(), strerror(EISDIR)));
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_file_read_all(NULL, &data, &size));
    /* Devices with no size up front are read to their end. */
    KT_ASSERT_OK(kt_file_read_all("/dev/null", &data, &size));
    KT_ASSERT(size == 0 && data[0] == '\0');
    free(data);
}

KT_TEST_MAIN(commit_writes_content, committed_mode_follows_umask, abort_leaves_existing_file_identical,
             commit_onto_directory_fails_cleanly, write_error_fails_commit_and_keeps_old,
             missing_or_bad_folder_fails_cleanly, unwritable_folder_fails_cleanly_when_not_root, writing_twice_replaces,
             concurrent_temporaries_are_distinct, killed_writers_temporaries_removed_live_ones_kept,
             read_all_whole_files_and_errors)

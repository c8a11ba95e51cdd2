/* tests/cli/kt_cli_files.h: file helpers the robustness tests share: copying a file whole,
 * cut or patched, comparing two files byte for byte, listing what a folder holds, and
 * emptying a scratch folder. Helpers return 0 on failure so a test asserts on them. */
#ifndef KT_TESTS_CLI_FILES_H
#define KT_TESTS_CLI_FILES_H

#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/atomic_file.h"

static inline int kt_files_write(const char *path, const void *data, size_t size)
{
    FILE *f = fopen(path, "wb");
    if (!f)
        return 0;
    int ok = fwrite(data, 1, size, f) == size;
    return (fclose(f) == 0) && ok;
}

/* Copies src to dst, keeping `keep` bytes (SIZE_MAX: all); with patch, `patch_len` bytes
 * at `patch_at` are overwritten first. */
static inline int kt_files_copy(const char *src, const char *dst, size_t keep, size_t patch_at, const void *patch,
                                size_t patch_len)
{
    char *data = NULL;
    size_t size = 0;
    if (kt_file_read_all(src, &data, &size) != KT_OK)
        return 0;
    if (patch && patch_at + patch_len <= size)
        memcpy(data + patch_at, patch, patch_len);
    int ok = kt_files_write(dst, data, keep < size ? keep : size);
    free(data);
    return ok;
}

static inline size_t kt_files_size(const char *path)
{
    struct stat s;
    return stat(path, &s) == 0 ? (size_t)s.st_size : 0;
}

/* 1 when both files exist and hold the same bytes. */
static inline int kt_files_same(const char *a, const char *b)
{
    char *x = NULL, *y = NULL;
    size_t nx = 0, ny = 0;
    int ok = kt_file_read_all(a, &x, &nx) == KT_OK && kt_file_read_all(b, &y, &ny) == KT_OK && nx == ny &&
             memcmp(x, y, nx) == 0;
    free(x);
    free(y);
    return ok;
}

/* 1 when the file holds exactly `text`. */
static inline int kt_files_holds(const char *path, const char *text)
{
    char *x = NULL;
    size_t n = 0;
    int ok = kt_file_read_all(path, &x, &n) == KT_OK && n == strlen(text) && memcmp(x, text, n) == 0;
    free(x);
    return ok;
}

/* The names in `dir` (not . and ..), space-separated, into buf; returns how many. */
static inline size_t kt_files_list(const char *dir, char *buf, size_t size)
{
    size_t n = 0, len = 0;
    buf[0] = '\0';
    DIR *d = opendir(dir);
    if (!d)
        return 0;
    struct dirent *e;
    while ((e = readdir(d))) {
        if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, ".."))
            continue;
        ++n;
        if (len + strlen(e->d_name) + 2 < size)
            len += (size_t)snprintf(buf + len, size - len, "%s%s", len ? " " : "", e->d_name);
    }
    closedir(d);
    return n;
}

/* Removes everything inside `dir` (files and folders, recursively); `dir` stays. */
static inline void kt_files_clear(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d)
        return;
    struct dirent *e;
    char path[4096];
    while ((e = readdir(d))) {
        if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, ".."))
            continue;
        if (snprintf(path, sizeof path, "%s/%s", dir, e->d_name) >= (int)sizeof path)
            continue;
        struct stat s;
        if (lstat(path, &s) == 0 && S_ISDIR(s.st_mode)) {
            kt_files_clear(path);
            rmdir(path);
        } else {
            unlink(path);
        }
    }
    closedir(d);
}

#endif

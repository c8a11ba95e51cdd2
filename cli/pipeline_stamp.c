/* cli/pipeline_stamp.c: stage stamps (cli/pipeline.h): what a stage read and how it was
 * asked to run, compared byte for byte with the stamp its last successful run left. */
#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli/pipeline.h"
#include "core/atomic_file.h"

/* FNV-1a (Fowler, Noll, Vo; the IETF draft "The FNV Non-Cryptographic Hash Algorithm"):
 * not collision resistant, but a stamp only has to notice accidental change. */
#define KT__FNV_OFFSET 14695981039346656037ull
#define KT__FNV_PRIME 1099511628211ull

kt_status kt_file_hash(const char *path, uint64_t *hash, uint64_t *size)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return kt_fail(KT_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    unsigned char buf[65536];
    uint64_t h = KT__FNV_OFFSET, n = 0;
    size_t got;
    while ((got = fread(buf, 1, sizeof buf, f)) > 0) {
        for (size_t i = 0; i < got; ++i) {
            h ^= buf[i];
            h *= KT__FNV_PRIME;
        }
        n += got;
    }
    int bad = ferror(f);
    fclose(f);
    if (bad)
        return kt_fail(KT_ERR_IO, "%s: read error", path);
    *hash = h;
    *size = n;
    return KT_OK;
}

static void kt__stamp_append(kt_stamp *s, const char *text, size_t n)
{
    if (s->failed)
        return;
    if (s->len + n + 1 > s->cap) {
        size_t cap = s->cap ? s->cap : 256;
        while (cap < s->len + n + 1)
            cap *= 2;
        char *t = realloc(s->text, cap);
        if (!t) {
            s->failed = 1;
            return;
        }
        s->text = t;
        s->cap = cap;
    }
    memcpy(s->text + s->len, text, n);
    s->len += n;
    s->text[s->len] = '\0';
}

static void kt__stamp_printf(kt_stamp *s, const char *fmt, va_list ap)
{
    char line[4096];
    int n = vsnprintf(line, sizeof line, fmt, ap);
    if (n < 0 || (size_t)n >= sizeof line) {
        s->failed = 1;
        return;
    }
    kt__stamp_append(s, line, (size_t)n);
}

static void kt__stamp_line(kt_stamp *s, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    kt__stamp_printf(s, fmt, ap);
    va_end(ap);
}

void kt_stamp_init(kt_stamp *s, const char *stage)
{
    memset(s, 0, sizeof *s);
    kt__stamp_line(s, "kinetag-stamp 1\nstage %s\n", stage);
}

kt_status kt_stamp_add_file(kt_stamp *s, const char *role, const char *path)
{
    uint64_t h = 0, n = 0;
    kt_status st = kt_file_hash(path, &h, &n);
    if (st != KT_OK)
        return st;
    /* The path is not part of the stamp: a take moved to another folder stays up to date. */
    kt__stamp_line(s, "input %s %llu %016llx\n", role, (unsigned long long)n, (unsigned long long)h);
    return KT_OK;
}

void kt_stamp_add_option(kt_stamp *s, const char *key, const char *fmt, ...)
{
    kt__stamp_line(s, "option %s ", key);
    va_list ap;
    va_start(ap, fmt);
    kt__stamp_printf(s, fmt, ap);
    va_end(ap);
    kt__stamp_append(s, "\n", 1);
}

int kt_stamp_matches(const kt_stamp *s, const char *stamp_path, const char *const *outputs, size_t output_count)
{
    if (s->failed)
        return 0;
    for (size_t i = 0; i < output_count; ++i) {
        struct stat sb;
        if (stat(outputs[i], &sb) != 0)
            return 0;
    }
    char *old = NULL;
    size_t n = 0;
    if (kt_file_read_all(stamp_path, &old, &n) != KT_OK)
        return 0;
    int same = n == s->len && memcmp(old, s->text, n) == 0;
    free(old);
    return same;
}

kt_status kt_stamp_commit(const kt_stamp *s, const char *stamp_path)
{
    if (s->failed)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "%s: out of memory building the stamp", stamp_path);
    return kt_file_write_atomic(stamp_path, s->text, s->len);
}

void kt_stamp_free(kt_stamp *s)
{
    free(s->text);
    memset(s, 0, sizeof *s);
}

kt_status kt_pipeline_mkdirs(const char *path)
{
    char buf[4096];
    size_t n = strlen(path);
    if (n == 0 || n >= sizeof buf)
        return kt_fail(KT_ERR_INVALID_ARG, "folder path '%s' is empty or too long", path);
    memcpy(buf, path, n + 1);
    for (size_t i = 1; i <= n; ++i) {
        if (buf[i] != '/' && buf[i] != '\0')
            continue;
        char c = buf[i];
        buf[i] = '\0';
        if (mkdir(buf, 0777) != 0 && errno != EEXIST)
            return kt_fail(KT_ERR_IO, "%s: cannot create folder: %s", buf, strerror(errno));
        buf[i] = c;
    }
    struct stat sb;
    if (stat(path, &sb) != 0 || !S_ISDIR(sb.st_mode))
        return kt_fail(KT_ERR_IO, "%s: not a folder", path);
    return KT_OK;
}

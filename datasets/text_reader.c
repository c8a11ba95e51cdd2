#include "datasets/text_reader.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/atomic_file.h"

kt_status kt_text_reader_open(kt_text_reader *r, const char *path)
{
    char *data = NULL;
    size_t size = 0;
    kt_status st = kt_file_read_all(path, &data, &size);
    if (st != KT_OK)
        return st;
    kt_text_reader_init(r, path, data, size);
    r->owned = data;
    return KT_OK;
}

void kt_text_reader_init(kt_text_reader *r, const char *name, const char *text, size_t size)
{
    memset(r, 0, sizeof *r);
    r->name = name ? name : "<text>";
    r->data = text;
    r->size = size;
    r->line = 1;
    r->pos_line = 1;
    r->column = 1;
}

void kt_text_reader_close(kt_text_reader *r)
{
    free(r->owned);
    r->owned = NULL;
    r->data = NULL;
    r->size = 0;
}

static int kt__is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; }

static void kt__skip_space(kt_text_reader *r)
{
    while (r->pos < r->size && kt__is_space(r->data[r->pos])) {
        if (r->data[r->pos] == '\n') {
            ++r->pos_line;
            r->line_start = r->pos + 1;
        }
        ++r->pos;
    }
}

int kt_text_next_token(kt_text_reader *r, const char **tok, size_t *len)
{
    kt__skip_space(r);
    if (r->pos >= r->size)
        return 0;
    size_t start = r->pos;
    while (r->pos < r->size && !kt__is_space(r->data[r->pos]))
        ++r->pos;
    r->line = r->pos_line;
    r->column = (int)(start - r->line_start) + 1;
    *tok = r->data + start;
    *len = r->pos - start;
    return 1;
}

int kt_text_next_line(kt_text_reader *r, const char **line, size_t *len)
{
    if (r->pos >= r->size)
        return 0;
    size_t start = r->pos;
    while (r->pos < r->size && r->data[r->pos] != '\n')
        ++r->pos;
    size_t end = r->pos;
    if (end > start && r->data[end - 1] == '\r')
        --end;
    r->line = r->pos_line;
    r->column = (int)(start - r->line_start) + 1;
    *line = r->data + start;
    *len = end - start;
    if (r->pos < r->size) { /* past the LF: the next read starts on the next line */
        ++r->pos;
        ++r->pos_line;
        r->line_start = r->pos;
    }
    return 1;
}

int kt_text_at_end(kt_text_reader *r)
{
    size_t p = r->pos;
    while (p < r->size && kt__is_space(r->data[p]))
        ++p;
    return p >= r->size;
}

int kt_text_token_is(const char *tok, size_t len, const char *word)
{
    return strlen(word) == len && memcmp(tok, word, len) == 0;
}

/* Length of the valid UTF-8 sequence at p (1..4), or 0 when p starts none (RFC 3629:
 * leads C2..F4, continuations 80..BF). */
static size_t kt__utf8_len(const unsigned char *p)
{
    size_t n = p[0] >= 0xc2 && p[0] <= 0xdf ? 2 : p[0] >= 0xe0 && p[0] <= 0xef ? 3 : p[0] >= 0xf0 && p[0] <= 0xf4 ? 4 : 0;
    for (size_t i = 1; i < n; ++i)
        if (p[i] < 0x80 || p[i] > 0xbf)
            return 0;
    return n;
}

kt_status kt_text_fail(const kt_text_reader *r, kt_status s, const char *fmt, ...)
{
    char msg[KT_STATUS_DETAIL_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    /* Messages quote the offending token; from a binary file (a PNG named .bvh) that is
     * control bytes and broken UTF-8, which would garble the terminal: shown as '?'. */
    for (unsigned char *p = (unsigned char *)msg; *p;) {
        if (*p < 0x80) {
            if (*p < 0x20 || *p == 0x7f)
                *p = '?';
            ++p;
            continue;
        }
        size_t n = kt__utf8_len(p);
        if (n == 0)
            *p++ = '?';
        else
            p += n;
    }
    return kt_fail(s, "%s:%d:%d: %s", r->name, r->line, r->column, msg);
}

kt_status kt_text_expect(kt_text_reader *r, const char *word)
{
    const char *tok;
    size_t len;
    if (!kt_text_next_token(r, &tok, &len))
        return kt_text_fail(r, KT_ERR_PARSE, "expected '%s', got the end of the file", word);
    if (!kt_text_token_is(tok, len, word))
        return kt_text_fail(r, KT_ERR_PARSE, "expected '%s', got '%.*s'", word, (int)(len > 60 ? 60 : len), tok);
    return KT_OK;
}

int kt_text_parse_number(const char *tok, size_t len, double *out)
{
    char buf[128];
    if (len == 0 || len >= sizeof buf)
        return 0;
    memcpy(buf, tok, len);
    buf[len] = '\0';
    char *end = NULL;
    errno = 0;
    double v = strtod(buf, &end);
    if (end != buf + len || errno == ERANGE || !isfinite(v))
        return 0;
    *out = v;
    return 1;
}

kt_status kt_text_number(kt_text_reader *r, const char *what, double *out)
{
    const char *tok;
    size_t len;
    if (!kt_text_next_token(r, &tok, &len))
        return kt_text_fail(r, KT_ERR_PARSE, "expected %s (a number), got the end of the file", what);
    if (!kt_text_parse_number(tok, len, out))
        return kt_text_fail(r, KT_ERR_PARSE, "expected %s (a finite number), got '%.*s'", what,
                            (int)(len > 60 ? 60 : len), tok);
    return KT_OK;
}

kt_status kt_text_integer(kt_text_reader *r, const char *what, long min, long max, long *out)
{
    double v = 0.0;
    kt_status st = kt_text_number(r, what, &v);
    if (st != KT_OK)
        return st;
    /* (double)LONG_MAX rounds up to 2^63, so the range test alone would let 2^63
     * through to an overflowing cast. */
    if (v != floor(v) || v < (double)min || v > (double)max || v >= 0x1p63 || v < -0x1p63)
        return kt_text_fail(r, KT_ERR_PARSE, "expected %s (an integer in %ld..%ld), got %g", what, min, max, v);
    *out = (long)v;
    return KT_OK;
}

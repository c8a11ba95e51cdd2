/* Reading the kinetag tracks sidecar, or a TRC alone (datasets/tracks_file.h). */
#include "datasets/tracks_file.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/atomic_file.h"
#include "datasets/text_reader.h"
#include "datasets/trc.h"

/* Tokens of one line; sets the reader's column so kt_text_fail points at the token. */
typedef struct kt__line {
    kt_text_reader *r;
    const char *s;
    size_t len, pos;
    int col0;
} kt__line;

static int kt__next_line(kt_text_reader *r, kt__line *l)
{
    const char *s;
    size_t len;
    if (!kt_text_next_line(r, &s, &len))
        return 0;
    l->r = r;
    l->s = s;
    l->len = len;
    l->pos = 0;
    l->col0 = r->column;
    return 1;
}

static int kt__tok(kt__line *l, const char **tok, size_t *n)
{
    while (l->pos < l->len && (l->s[l->pos] == ' ' || l->s[l->pos] == '\t'))
        ++l->pos;
    l->r->column = l->col0 + (int)l->pos;
    if (l->pos >= l->len)
        return 0;
    size_t start = l->pos;
    while (l->pos < l->len && l->s[l->pos] != ' ' && l->s[l->pos] != '\t')
        ++l->pos;
    *tok = l->s + start;
    *n = l->pos - start;
    return 1;
}

#define KT__SHOW(n) (int)((n) > 40 ? 40 : (n))

static kt_status kt__number(kt__line *l, const char *what, double *out)
{
    const char *tok;
    size_t n;
    if (!kt__tok(l, &tok, &n))
        return kt_text_fail(l->r, KT_ERR_PARSE, "expected %s (a number), got the end of the line", what);
    if (!kt_text_parse_number(tok, n, out))
        return kt_text_fail(l->r, KT_ERR_PARSE, "expected %s (a finite number), got '%.*s'", what, KT__SHOW(n), tok);
    return KT_OK;
}

static kt_status kt__float(kt__line *l, const char *what, float lo, float hi, float *out)
{
    const char *tok;
    size_t n;
    char buf[64];
    if (!kt__tok(l, &tok, &n))
        return kt_text_fail(l->r, KT_ERR_PARSE, "expected %s (a number), got the end of the line", what);
    int ok = n > 0 && n < sizeof buf;
    float v = 0.0f;
    if (ok) {
        memcpy(buf, tok, n);
        buf[n] = '\0';
        char *end = NULL;
        errno = 0;
        v = strtof(buf, &end);
        ok = end == buf + n && errno != ERANGE && isfinite(v) && v >= lo && v <= hi;
    }
    if (!ok)
        return kt_text_fail(l->r, KT_ERR_PARSE, "expected %s (a number in [%g, %g]), got '%.*s'", what, (double)lo,
                            (double)hi, KT__SHOW(n), tok);
    *out = v;
    return KT_OK;
}

static kt_status kt__integer(kt__line *l, const char *what, long lo, long hi, long *out)
{
    const char *tok;
    size_t n;
    if (!kt__tok(l, &tok, &n))
        return kt_text_fail(l->r, KT_ERR_PARSE, "expected %s (an integer), got the end of the line", what);
    char buf[32];
    int ok = n > 0 && n < sizeof buf;
    long v = 0;
    if (ok) {
        memcpy(buf, tok, n);
        buf[n] = '\0';
        char *end = NULL;
        errno = 0;
        v = strtol(buf, &end, 10);
        ok = end == buf + n && errno != ERANGE && v >= lo && v <= hi;
    }
    if (!ok)
        return kt_text_fail(l->r, KT_ERR_PARSE, "expected %s (an integer in %ld..%ld), got '%.*s'", what, lo, hi,
                            KT__SHOW(n), tok);
    *out = v;
    return KT_OK;
}

static kt_status kt__line_end(kt__line *l)
{
    const char *tok;
    size_t n;
    if (kt__tok(l, &tok, &n))
        return kt_text_fail(l->r, KT_ERR_PARSE, "expected the end of the line, got '%.*s'", KT__SHOW(n), tok);
    return KT_OK;
}

static kt_status kt__keyword_line(kt_text_reader *r, kt__line *l, const char *key)
{
    const char *tok;
    size_t n;
    if (!kt__next_line(r, l))
        return kt_text_fail(r, KT_ERR_PARSE, "expected '%s', got the end of the file (truncated?)", key);
    if (!kt__tok(l, &tok, &n) || !kt_text_token_is(tok, n, key))
        return kt_text_fail(r, KT_ERR_PARSE, "expected '%s'", key);
    return KT_OK;
}

static kt_status kt__header_number(kt_text_reader *r, const char *key, double *out)
{
    kt__line l;
    kt_status st = kt__keyword_line(r, &l, key);
    if (st == KT_OK)
        st = kt__number(&l, key, out);
    return st == KT_OK ? kt__line_end(&l) : st;
}

static kt_status kt__header_count(kt_text_reader *r, const char *key, long max, long *out)
{
    kt__line l;
    kt_status st = kt__keyword_line(r, &l, key);
    if (st == KT_OK)
        st = kt__integer(&l, key, 0, max, out);
    return st == KT_OK ? kt__line_end(&l) : st;
}

static kt_status kt__read_sample(kt__line *l, kt_marker_sample *s)
{
    long flags = 0;
    kt_status st = kt__integer(l, "sample flags (0, 1, 3, 5 or 7)", 0, 7, &flags);
    if (st != KT_OK)
        return st;
    if (flags == 0)
        return KT_OK;
    if (!(flags & KT_SAMPLE_VALID))
        return kt_text_fail(l->r, KT_ERR_PARSE, "sample flags %ld without VALID (1); an invalid sample is '0'", flags);
    double v[7] = {0, 0, 0, 0, 0, 0, 1};
    static const char *const what[7] = {"position x", "position y", "position z", "orientation x",
                                        "orientation y", "orientation z", "orientation w"};
    size_t count = (flags & KT_SAMPLE_HAS_ORIENTATION) ? 7 : 3;
    for (size_t k = 0; k < count && st == KT_OK; ++k)
        st = kt__number(l, what[k], &v[k]);
    if (st == KT_OK)
        st = kt__float(l, "confidence", 0.0f, 1.0f, &s->confidence);
    if (st == KT_OK)
        st = kt__float(l, "std_dev", 0.0f, 3.0e38f, &s->std_dev);
    if (st != KT_OK)
        return st;
    s->position = kt_vec3_make(v[0], v[1], v[2]);
    s->orientation = kt_quat_make(v[3], v[4], v[5], v[6]);
    double n = kt_quat_norm(s->orientation);
    if (!(n >= 0.5 && n <= 2.0))
        return kt_text_fail(l->r, KT_ERR_PARSE, "orientation of norm %g, expected a unit quaternion", n);
    s->flags = (uint32_t)flags;
    return KT_OK;
}

static kt_status kt__read(kt_text_reader *r, kt_marker_tracks **out)
{
    kt__line l;
    const char *tok;
    size_t n;
    long version = 0;
    if (!kt__next_line(r, &l) || !kt__tok(&l, &tok, &n) || !kt_text_token_is(tok, n, KT_TRACKS_MAGIC))
        return kt_text_fail(r, KT_ERR_PARSE, "expected '%s %d' (a kinetag tracks file)", KT_TRACKS_MAGIC,
                            KT_TRACKS_VERSION);
    kt_status st = kt__integer(&l, "the version", 1, KT_TRACKS_VERSION, &version);
    if (st == KT_OK)
        st = kt__line_end(&l);
    double rate = 0.0, start = 0.0;
    long markers = 0, frames = 0;
    if (st == KT_OK)
        st = kt__header_number(r, "frame_rate", &rate);
    if (st == KT_OK && !(rate > 0.0))
        st = kt_text_fail(r, KT_ERR_PARSE, "frame_rate %g, expected a positive number", rate);
    if (st == KT_OK)
        st = kt__header_number(r, "start_time", &start);
    /* Every marker line holds at least "marker i t" and its newline (11 bytes); every frame
     * line at least the frame number and a one-byte field per marker, each with its
     * separator. So a count the text cannot hold is rejected before anything is allocated. */
    if (st == KT_OK)
        st = kt__header_count(r, "markers", (long)KT_TRACKS_MAX_MARKERS, &markers);
    if (st == KT_OK && (size_t)markers > (r->size - r->pos) / 11)
        st = kt_text_fail(r, KT_ERR_PARSE, "%ld markers do not fit in the %zu bytes left (truncated?)", markers,
                          r->size - r->pos);
    if (st == KT_OK)
        st = kt__header_count(r, "frames", (long)KT_TRACKS_MAX_FRAMES, &frames);
    size_t left = r->size - r->pos, nm = (size_t)markers, nf = (size_t)frames;
    if (st == KT_OK && nf && (nm + 1) > left / 2 / nf)
        st = kt_text_fail(r, KT_ERR_PARSE, "%zu frames of %zu markers do not fit in the %zu bytes left (truncated?)",
                          nf, nm, left);
    if (st != KT_OK)
        return st;
    kt_marker_tracks *t = NULL;
    st = kt_marker_tracks_create(nm, nf, rate, &t);
    if (st != KT_OK)
        return st;
    t->start_time = start;
    for (size_t m = 0; m < nm && st == KT_OK; ++m) {
        long index = 0, tag = 0;
        st = kt__keyword_line(r, &l, "marker");
        if (st == KT_OK)
            st = kt__integer(&l, "the marker index", (long)m, (long)m, &index);
        if (st == KT_OK)
            st = kt__integer(&l, "the tag id (-1: none)", -1, 2147483647L, &tag);
        if (st != KT_OK)
            break;
        t->tag_ids[m] = (int)tag;
        /* The name is the rest of the line after one separator, kept byte for byte. */
        if (l.pos < l.len) {
            const char *name = l.s + l.pos + 1;
            size_t len = l.len - l.pos - 1;
            r->column = l.col0 + (int)l.pos + 1;
            if (l.s[l.pos] != ' ')
                st = kt_text_fail(r, KT_ERR_PARSE, "expected a space before the marker name");
            else if (len >= KT_MARKER_NAME_MAX)
                st = kt_text_fail(r, KT_ERR_PARSE, "marker name of %zu bytes, at most %d", len, KT_MARKER_NAME_MAX - 1);
            else if (memchr(name, '\0', len))
                st = kt_text_fail(r, KT_ERR_PARSE, "marker name holds a NUL byte");
            else
                memcpy(t->names[m], name, len);
        }
    }
    if (st == KT_OK) {
        st = kt__keyword_line(r, &l, "data");
        if (st == KT_OK)
            st = kt__line_end(&l);
    }
    for (size_t f = 0; f < nf && st == KT_OK; ++f) {
        long index = 0;
        if (!kt__next_line(r, &l)) {
            st = kt_text_fail(r, KT_ERR_PARSE, "expected frame %zu of %zu, got the end of the file (truncated?)", f, nf);
            break;
        }
        st = kt__integer(&l, "the frame number", (long)f, (long)f, &index);
        for (size_t m = 0; m < nm && st == KT_OK; ++m)
            st = kt__read_sample(&l, kt_marker_tracks_at(t, f, m));
        if (st == KT_OK)
            st = kt__line_end(&l);
    }
    if (st == KT_OK) {
        st = kt__keyword_line(r, &l, "end");
        if (st == KT_OK)
            st = kt__line_end(&l);
        /* "end" must close the file with its newline, else the file was cut inside it. */
        if (st == KT_OK && (r->size == 0 || r->data[r->size - 1] != '\n' || !kt_text_at_end(r)))
            st = kt_text_fail(r, KT_ERR_PARSE, "expected the end of the file after 'end' and its newline");
    }
    if (st != KT_OK) {
        kt_marker_tracks_destroy(t);
        return st;
    }
    *out = t;
    return KT_OK;
}

kt_status kt_tracks_sidecar_read_string(const char *name, const char *text, size_t size, kt_marker_tracks **out)
{
    if (!out || (!text && size))
        return kt_fail(KT_ERR_INVALID_ARG, "kt_tracks_sidecar_read_string: NULL argument");
    kt_text_reader r;
    kt_text_reader_init(&r, name, text ? text : "", size);
    return kt__read(&r, out);
}

kt_status kt_tracks_sidecar_read(const char *path, kt_marker_tracks **out)
{
    if (!path || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_tracks_sidecar_read: NULL argument");
    kt_text_reader r;
    kt_status st = kt_text_reader_open(&r, path);
    if (st != KT_OK)
        return st;
    st = kt__read(&r, out);
    kt_text_reader_close(&r);
    return st;
}

/* "tag<digits>" -> the id, else -1. */
static int kt__tag_from_name(const char *name)
{
    if (strncmp(name, "tag", 3) != 0 || name[3] < '0' || name[3] > '9')
        return -1;
    char *end = NULL;
    errno = 0;
    long v = strtol(name + 3, &end, 10);
    return *end == '\0' && errno == 0 && v <= 2147483647L ? (int)v : -1;
}

kt_status kt_tracks_read(const char *path, kt_marker_tracks **out)
{
    if (!path || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_tracks_read: NULL argument");
    char *data = NULL;
    size_t size = 0;
    kt_status st = kt_file_read_all(path, &data, &size);
    if (st != KT_OK)
        return st;
    size_t magic = strlen(KT_TRACKS_MAGIC);
    kt_marker_tracks *t = NULL;
    if (size >= magic && memcmp(data, KT_TRACKS_MAGIC, magic) == 0) {
        st = kt_tracks_sidecar_read_string(path, data, size, &t);
    } else {
        kt_trc_info info;
        st = kt_trc_read_string(path, data, size, &t, &info);
        if (st == KT_OK) {
            t->start_time = info.frame_count ? info.times[0] : 0.0;
            kt_trc_info_release(&info);
            for (size_t m = 0; m < t->marker_count; ++m)
                t->tag_ids[m] = kt__tag_from_name(t->names[m]);
        }
    }
    free(data);
    if (st == KT_OK)
        *out = t;
    return st;
}

/* datasets/c3d_write.c: kt_marker_tracks as a C3D file (Intel processor type, float
 * point data), following the C3D User Guide layout the reader expects. */
#include <ctype.h>
#include <float.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/atomic_file.h"
#include "datasets/c3d.h"
#include "datasets/c3d_internal.h"

/* A growing byte buffer (the parameter section, or the whole file for write_memory). */
typedef struct bytes {
    uint8_t *p;
    size_t len, cap;
    size_t last_offset; /* where the last item's next-item offset word is */
    int oom;
} bytes;

static uint8_t *grow(bytes *b, size_t n)
{
    if (b->oom)
        return NULL;
    if (b->len + n > b->cap) {
        size_t cap = b->cap ? b->cap : 1024;
        while (cap < b->len + n)
            cap *= 2;
        uint8_t *p = realloc(b->p, cap);
        if (!p) {
            b->oom = 1;
            return NULL;
        }
        b->p = p;
        b->cap = cap;
    }
    uint8_t *at = b->p + b->len;
    memset(at, 0, n);
    b->len += n;
    return at;
}

static void put(bytes *b, const void *src, size_t n)
{
    uint8_t *at = grow(b, n);
    if (at && n)
        memcpy(at, src, n);
}

static void put_u8(bytes *b, unsigned v)
{
    uint8_t c = (uint8_t)v;
    put(b, &c, 1);
}

static void put_u16(bytes *b, unsigned v)
{
    uint8_t w[2];
    kt__c3d_put_u16(w, v);
    put(b, w, 2);
}

static void put_name(bytes *b, const char *name, int gid)
{
    size_t n = strlen(name);
    put_u8(b, (unsigned)n);
    put_u8(b, (unsigned)(uint8_t)(int8_t)gid);
    put(b, name, n);
}

static void add_group(bytes *b, int id, const char *name)
{
    put_name(b, name, -id);
    b->last_offset = b->len;
    put_u16(b, 3); /* offset word + empty description */
    put_u8(b, 0);
}

/* A parameter of group gid: type, dims, element data (already in Intel order). */
static void add_param(bytes *b, int gid, const char *name, int type, int nd, const unsigned *dims, const void *data,
                      size_t data_len)
{
    put_name(b, name, gid);
    b->last_offset = b->len;
    put_u16(b, (unsigned)(2 + 2 + (size_t)nd + data_len + 1));
    put_u8(b, (unsigned)(uint8_t)(int8_t)type);
    put_u8(b, (unsigned)nd);
    for (int k = 0; k < nd; ++k)
        put_u8(b, dims[k]);
    put(b, data, data_len);
    put_u8(b, 0);
}

static void add_i16(bytes *b, int gid, const char *name, unsigned v)
{
    uint8_t w[2];
    kt__c3d_put_u16(w, v);
    add_param(b, gid, name, 2, 0, NULL, w, 2);
}

static void add_float(bytes *b, int gid, const char *name, float v)
{
    uint8_t w[4];
    kt__c3d_put_f32(w, v);
    add_param(b, gid, name, 4, 0, NULL, w, 4);
}

static void add_frame_field(bytes *b, int gid, const char *name, uint32_t v)
{
    uint8_t w[4];
    kt__c3d_put_u16(w, v & 0xffffu);
    kt__c3d_put_u16(w + 2, v >> 16);
    unsigned dims[1] = {2};
    add_param(b, gid, name, 2, 1, dims, w, 4);
}

static void add_string(bytes *b, int gid, const char *name, const char *v)
{
    unsigned dims[1] = {(unsigned)strlen(v)};
    add_param(b, gid, name, -1, 1, dims, v, dims[0]);
}

typedef struct plan {
    double unit;      /* metres per stored unit */
    const char *units;
    float scale;      /* POINT:SCALE, negative: float data; |scale| is the residual step */
    uint32_t first, last;
    size_t label_len; /* longest label */
} plan;

static void label_of(const kt_marker_tracks *t, size_t m, char out[KT_MARKER_NAME_MAX])
{
    if (t->names[m][0])
        memcpy(out, t->names[m], KT_MARKER_NAME_MAX);
    else
        snprintf(out, KT_MARKER_NAME_MAX, "M%03zu", m + 1);
}

/* Whether `v` is finite and survives the cast to float (a larger value would be undefined behaviour). */
static bool fits_float(double v)
{
    return isfinite(v) && fabs(v) <= FLT_MAX;
}

static kt_status check(const kt_marker_tracks *t, const kt_c3d_write_options *opt, plan *P)
{
    const char *u = opt && opt->units ? opt->units : "mm";
    P->units = u;
    if (strcmp(u, "mm") == 0)
        P->unit = 1e-3;
    else if (strcmp(u, "cm") == 0)
        P->unit = 1e-2;
    else if (strcmp(u, "m") == 0)
        P->unit = 1.0;
    else
        return kt_fail(KT_ERR_INVALID_ARG, "C3D writer: units '%.16s', expected mm, cm or m", u);
    P->scale = (float)(-1e-5 / P->unit); /* residual steps of 0.01 mm */
    /* A file without points would carry nothing but a frame count, and the reader bounds
     * the frames of such a file by its size (c3d_read.c), which a written header is far
     * below: refuse rather than write a file that does not read back. */
    if (t->marker_count == 0)
        return kt_fail(KT_ERR_INVALID_ARG, "C3D writer: no markers to write (%zu empty frames); a C3D point file "
                                           "needs at least one marker", t->frame_count);
    if (t->marker_count > 0x7fff)
        return kt_fail(KT_ERR_INVALID_ARG, "C3D writer: %zu markers, at most 32767 fit POINT:USED", t->marker_count);
    if (!fits_float(t->frame_rate) || !(t->frame_rate > 0) || !isfinite(t->start_time) || t->start_time < 0)
        return kt_fail(KT_ERR_INVALID_ARG, "C3D writer: rate %g and start time %g, expected a positive rate and a "
                                           "start time >= 0", t->frame_rate, t->start_time);
    double first = floor(t->start_time * t->frame_rate + 0.5) + 1.0;
    if (first + (double)t->frame_count > 4294967295.0)
        return kt_fail(KT_ERR_INVALID_ARG, "C3D writer: frames %.0f..%.0f do not fit 32-bit frame numbers", first,
                       first + (double)t->frame_count);
    P->first = (uint32_t)first;
    P->last = (uint32_t)(first + (double)t->frame_count - 1.0);
    P->label_len = 1;
    for (size_t m = 0; m < t->marker_count; ++m) {
        char l[KT_MARKER_NAME_MAX];
        label_of(t, m, l);
        const char *nul = memchr(l, '\0', KT_MARKER_NAME_MAX);
        size_t n = nul ? (size_t)(nul - l) : KT_MARKER_NAME_MAX;
        if (n >= KT_MARKER_NAME_MAX || isspace((unsigned char)l[0]) || isspace((unsigned char)l[n - 1]))
            return kt_fail(KT_ERR_INVALID_ARG, "C3D writer: marker %zu name '%.63s' has spaces at its ends or no "
                                               "terminator; C3D labels are trimmed", m, l);
        if (n > P->label_len)
            P->label_len = n;
        for (size_t f = 0; f < t->frame_count; ++f) {
            const kt_marker_sample *s = kt_marker_tracks_at_const(t, f, m);
            if (!(s->flags & KT_SAMPLE_VALID))
                continue;
            if (!(isfinite(s->position.x) && isfinite(s->position.y) && isfinite(s->position.z)))
                return kt_fail(KT_ERR_INVALID_ARG, "C3D writer: frame %zu marker %zu is valid but not finite", f, m);
            if (!fits_float(s->position.x / P->unit) || !fits_float(s->position.y / P->unit) ||
                !fits_float(s->position.z / P->unit))
                return kt_fail(KT_ERR_INVALID_ARG, "C3D writer: frame %zu marker %zu at (%g %g %g) m does not fit a "
                                                   "32-bit float in %s", f, m, s->position.x, s->position.y,
                               s->position.z, P->units);
        }
    }
    return KT_OK;
}

static void build_params(const kt_marker_tracks *t, const plan *P, bytes *b, unsigned *blocks)
{
    enum { POINT = 1, ANALOG = 2, TRIAL = 3 };
    put_u8(b, 1);
    put_u8(b, KT__C3D_KEY);
    put_u8(b, 0); /* block count, patched below */
    put_u8(b, KT_C3D_INTEL);
    add_group(b, POINT, "POINT");
    add_i16(b, POINT, "USED", (unsigned)t->marker_count);
    add_float(b, POINT, "SCALE", P->scale);
    add_float(b, POINT, "RATE", (float)t->frame_rate);
    size_t data_start_at = b->len;
    add_i16(b, POINT, "DATA_START", 0); /* patched below */
    add_i16(b, POINT, "FRAMES", t->frame_count > 0xffff ? 0xffffu : (unsigned)t->frame_count);
    add_string(b, POINT, "UNITS", P->units);
    for (size_t first = 0, k = 1; first < t->marker_count || first == 0; first += 255, ++k) {
        size_t n = t->marker_count - first < 255 ? t->marker_count - first : 255;
        char *text = calloc(n * P->label_len + 1, 1);
        if (!text) {
            b->oom = 1;
            return;
        }
        for (size_t i = 0; i < n; ++i) {
            char l[KT_MARKER_NAME_MAX];
            label_of(t, first + i, l);
            size_t ln = strlen(l);
            memcpy(text + i * P->label_len, l, ln);
            memset(text + i * P->label_len + ln, ' ', P->label_len - ln);
        }
        char pname[24];
        if (k == 1)
            memcpy(pname, "LABELS", 7);
        else
            snprintf(pname, sizeof pname, "LABELS%zu", k);
        unsigned dims[2] = {(unsigned)P->label_len, (unsigned)n};
        add_param(b, POINT, pname, -1, 2, dims, text, n * P->label_len);
        free(text);
        if (n == 0)
            break;
    }
    add_group(b, ANALOG, "ANALOG");
    add_i16(b, ANALOG, "USED", 0);
    add_float(b, ANALOG, "RATE", (float)t->frame_rate);
    add_group(b, TRIAL, "TRIAL");
    add_frame_field(b, TRIAL, "ACTUAL_START_FIELD", P->first);
    add_frame_field(b, TRIAL, "ACTUAL_END_FIELD", P->last);
    /* The end of the section, marked both ways readers look for it: the last item's
     * offset 0 and an item with an empty name after it. */
    put_u8(b, 0);
    put_u8(b, 0);
    size_t len = b->len;
    grow(b, (KT__C3D_BLOCK - len % KT__C3D_BLOCK) % KT__C3D_BLOCK);
    if (b->oom)
        return;
    kt__c3d_put_u16(b->p + b->last_offset, 0);
    *blocks = (unsigned)(b->len / KT__C3D_BLOCK);
    b->p[2] = (uint8_t)*blocks;
    /* value of DATA_START: the block after header (1) and parameters (2..). */
    kt__c3d_put_u16(b->p + data_start_at + 2 + strlen("DATA_START") + 2 + 2, 2 + *blocks);
}

static void build_header(const kt_marker_tracks *t, const plan *P, unsigned blocks, uint8_t h[KT__C3D_BLOCK])
{
    memset(h, 0, KT__C3D_BLOCK);
    h[0] = 2;
    h[1] = KT__C3D_KEY;
    kt__c3d_put_u16(h + 2, (unsigned)t->marker_count);
    kt__c3d_put_u16(h + 4, 0);
    kt__c3d_put_u16(h + 6, P->first > 0xffff ? 0xffffu : P->first);
    kt__c3d_put_u16(h + 8, P->last > 0xffff ? 0xffffu : P->last);
    kt__c3d_put_u16(h + 10, 0);
    kt__c3d_put_f32(h + 12, P->scale);
    kt__c3d_put_u16(h + 16, 2 + blocks);
    kt__c3d_put_u16(h + 18, 0);
    kt__c3d_put_f32(h + 20, (float)t->frame_rate);
}

/* One frame's point records: x y z residual as Intel floats. */
static void encode_frame(const kt_marker_tracks *t, const plan *P, size_t f, uint8_t *out)
{
    double step = fabs((double)P->scale) * P->unit;
    for (size_t m = 0; m < t->marker_count; ++m) {
        const kt_marker_sample *s = kt_marker_tracks_at_const(t, f, m);
        uint8_t *r = out + 16 * m;
        if (!(s->flags & KT_SAMPLE_VALID)) {
            for (int c = 0; c < 3; ++c)
                kt__c3d_put_f32(r + 4 * c, 0.0f);
            kt__c3d_put_f32(r + 12, -1.0f);
            continue;
        }
        double res = s->std_dev > 0 && isfinite(s->std_dev) ? floor(s->std_dev / step + 0.5) : 0.0;
        kt__c3d_put_f32(r, (float)(s->position.x / P->unit));
        kt__c3d_put_f32(r + 4, (float)(s->position.y / P->unit));
        kt__c3d_put_f32(r + 8, (float)(s->position.z / P->unit));
        kt__c3d_put_f32(r + 12, (float)(res > 255 ? 255 : res));
    }
}

/* Writes the whole file to `f` (a stream) or appends it to `mem`. */
static kt_status emit(const kt_marker_tracks *t, const kt_c3d_write_options *opt, FILE *f, bytes *mem,
                      const char *what)
{
    plan P = {0};
    kt_status s = check(t, opt, &P);
    if (s != KT_OK)
        return s;
    bytes params = {0};
    unsigned blocks = 0;
    build_params(t, &P, &params, &blocks);
    uint8_t *frame = malloc(t->marker_count ? 16 * t->marker_count : 1);
    if (params.oom || !frame || blocks > 255) {
        free(params.p);
        free(frame);
        return blocks > 255 ? kt_fail(KT_ERR_INVALID_ARG, "%s: %u parameter blocks, at most 255 fit", what, blocks)
                            : kt_fail(KT_ERR_OUT_OF_MEMORY, "%s: out of memory", what);
    }
    uint8_t header[KT__C3D_BLOCK];
    build_header(t, &P, blocks, header);
    size_t frame_bytes = 16 * t->marker_count;
    int bad = 0;
    if (f) {
        bad |= fwrite(header, 1, sizeof header, f) != sizeof header;
        bad |= fwrite(params.p, 1, params.len, f) != params.len;
    } else {
        put(mem, header, sizeof header);
        put(mem, params.p, params.len);
    }
    for (size_t k = 0; k < t->frame_count && !bad; ++k) {
        encode_frame(t, &P, k, frame);
        if (f)
            bad |= fwrite(frame, 1, frame_bytes, f) != frame_bytes;
        else
            put(mem, frame, frame_bytes);
    }
    /* Pad the data to whole blocks, as the standard's readers expect. */
    size_t total = KT__C3D_BLOCK + params.len + frame_bytes * t->frame_count;
    size_t pad = (KT__C3D_BLOCK - total % KT__C3D_BLOCK) % KT__C3D_BLOCK;
    uint8_t zeros[KT__C3D_BLOCK] = {0};
    if (f && !bad)
        bad |= fwrite(zeros, 1, pad, f) != pad;
    else if (!f)
        put(mem, zeros, pad);
    free(params.p);
    free(frame);
    if (bad)
        return kt_fail(KT_ERR_IO, "%s: write failed", what);
    if (mem && mem->oom)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "%s: out of memory", what);
    return KT_OK;
}

kt_status kt_c3d_write(const char *path, const kt_marker_tracks *t, const kt_c3d_write_options *opt)
{
    if (!path || !t)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_c3d_write: path and tracks must be given");
    kt_atomic_file *af;
    kt_status s = kt_atomic_file_open(path, &af);
    if (s != KT_OK)
        return s;
    s = emit(t, opt, kt_atomic_file_stream(af), NULL, path);
    if (s != KT_OK) {
        kt_atomic_file_abort(af);
        return s;
    }
    return kt_atomic_file_commit(af);
}

kt_status kt_c3d_write_memory(const kt_marker_tracks *t, const kt_c3d_write_options *opt, void **data, size_t *size)
{
    if (!t || !data || !size)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_c3d_write_memory: tracks, data and size must be given");
    bytes mem = {0};
    kt_status s = emit(t, opt, NULL, &mem, "C3D writer");
    if (s != KT_OK) {
        free(mem.p);
        return s;
    }
    *data = mem.p;
    *size = mem.len;
    return KT_OK;
}

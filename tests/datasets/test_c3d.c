/* tests/datasets/test_c3d.c: the C3D reader and writer.
 *
 * Real data: OpenSim's example gait capture walking2.c3d (44 markers, 250 Hz, mm) and
 * std_walking2_markers.trc, the same marker table written as TRC by OpenSim (rows 0,
 * every 10th and the last); see ../shared/data/README.md (opensim/, Apache-2.0).
 * Synthetic files are built here byte by byte with this file's own encoders (C3D User
 * Guide layout; the VAX F-float encoder below works from frexp, independently of the
 * reader's ldexp decoder, and two constants are checked against hand-derived bytes).
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "core/atomic_file.h"
#include "datasets/c3d.h"
#include "datasets/trc.h"
#include "tests/kt_test.h"

#define WALK_C3D KT_SHARED_DATA "/opensim/walking2.c3d"
#define WALK_TRC KT_SHARED_DATA "/opensim/std_walking2_markers.trc"

static uint64_t rng_state = 0x9e3779b97f4a7c15ull;
static uint64_t splitmix(void)
{
    uint64_t z = (rng_state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}
static double uniform(double lo, double hi) { return lo + (hi - lo) * (double)(splitmix() >> 11) * 0x1p-53; }

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ---- a byte-level C3D builder ---- */

enum { INTEL = 84, DEC = 85, MIPS = 86 };

static void enc16(uint8_t *p, int proc, int v)
{
    unsigned u = (unsigned)v & 0xffffu;
    if (proc == MIPS) {
        p[0] = (uint8_t)(u >> 8);
        p[1] = (uint8_t)u;
    } else {
        p[0] = (uint8_t)u;
        p[1] = (uint8_t)(u >> 8);
    }
}

/* v must be representable as a float (or 0 / NaN). */
static void encf(uint8_t *p, int proc, double v)
{
    if (proc == DEC) {
        unsigned w0 = 0, w1 = 0;
        if (isnan(v)) {
            w0 = 0x8000u; /* reserved operand */
        } else if (v != 0.0) {
            int ex;
            double m = frexp(fabs(v), &ex); /* m in [0.5, 1): VAX's 0.1f... */
            uint32_t mant = (uint32_t)ldexp(m, 24);
            uint32_t frac = mant - 0x800000u;
            w0 = (v < 0 ? 0x8000u : 0u) | (unsigned)(ex + 128) << 7 | (unsigned)(frac >> 16);
            w1 = frac & 0xffffu;
        }
        p[0] = (uint8_t)w0;
        p[1] = (uint8_t)(w0 >> 8);
        p[2] = (uint8_t)w1;
        p[3] = (uint8_t)(w1 >> 8);
        return;
    }
    float f = (float)v;
    uint32_t u;
    memcpy(&u, &f, 4);
    for (int i = 0; i < 4; ++i)
        p[proc == MIPS ? 3 - i : i] = (uint8_t)(u >> (8 * i));
}

typedef struct build {
    uint8_t *b;
    size_t size, cap;
    int proc;
    size_t offsets[64]; /* positions of the items' next-item offset words */
    size_t item_count;
} build;

static uint8_t *room(build *B, size_t n)
{
    if (B->size + n > B->cap) {
        B->cap = (B->size + n) * 2 + 4096;
        B->b = realloc(B->b, B->cap);
    }
    uint8_t *p = B->b + B->size;
    memset(p, 0, n);
    B->size += n;
    return p;
}

static void item_head(build *B, const char *name, int gid)
{
    size_t n = strlen(name);
    uint8_t *p = room(B, 2 + n);
    p[0] = (uint8_t)n;
    p[1] = (uint8_t)(int8_t)gid;
    memcpy(p + 2, name, n);
    B->offsets[B->item_count++] = B->size;
}

static void group(build *B, int id, const char *name)
{
    item_head(B, name, -id);
    enc16(room(B, 2), B->proc, 3);
    room(B, 1);
}

/* A parameter whose data (count elements of |type| bytes) the caller fills through the
 * returned pointer. */
static uint8_t *param(build *B, int gid, const char *name, int type, int nd, const int *dims)
{
    size_t count = 1;
    for (int k = 0; k < nd; ++k)
        count *= (size_t)dims[k];
    size_t data = count * (size_t)abs(type);
    item_head(B, name, gid);
    enc16(room(B, 2), B->proc, (int)(2 + 2 + (size_t)nd + data + 1));
    uint8_t *p = room(B, 2 + (size_t)nd);
    p[0] = (uint8_t)(int8_t)type;
    p[1] = (uint8_t)nd;
    for (int k = 0; k < nd; ++k)
        p[2 + k] = (uint8_t)dims[k];
    size_t at = B->size;
    room(B, data + 1);
    return B->b + at;
}

static void p16(build *B, int gid, const char *name, int v) { enc16(param(B, gid, name, 2, 0, NULL), B->proc, v); }
static void pf(build *B, int gid, const char *name, double v) { encf(param(B, gid, name, 4, 0, NULL), B->proc, v); }
static void pstr(build *B, int gid, const char *name, const char *v)
{
    int d[1] = {(int)strlen(v)};
    memcpy(param(B, gid, name, -1, 1, d), v, strlen(v));
}

typedef struct spec {
    int proc, is_float;
    double scale; /* |scale|; the sign is set from is_float */
    int points, channels, per_frame, frames, first;
    double rate;
    const char *units;   /* NULL: no POINT:UNITS */
    int header_rate_dec_bytes; /* DEC: write the header rate as the hand-derived bytes of 250.0 */
    int label_len;       /* 0: no labels */
} spec;

/* Stored words: point word (f, m, c) and analog sample (f, k), as the file holds them
 * (raw int16 or float). */
static double point_word(const spec *S, int f, int m, int c)
{
    if (c == 3)
        return (f + m) % 5 == 0 ? -1.0 : (double)((m % 4) << 8 | (f + 3 * m) % 200); /* mask, residual */
    int v = (f * 37 + m * 101 + c * 17) % 4000 - 2000;
    return S->is_float ? v * 0.25 : v;
}
static double analog_word(int f, int k) { return 30000.0 - (f * 7 + k) % 1000; }

static build build_file(const spec *S)
{
    build B = {NULL, 0, 0, S->proc, {0}, 0};
    room(&B, 512); /* header, filled at the end */
    uint8_t *ph = room(&B, 4);
    ph[0] = 1;
    ph[1] = 0x50;
    ph[3] = (uint8_t)S->proc;
    group(&B, 1, "POINT");
    p16(&B, 1, "USED", S->points);
    pf(&B, 1, "SCALE", S->is_float ? -S->scale : S->scale);
    if (!S->header_rate_dec_bytes)
        pf(&B, 1, "RATE", S->rate);
    if (S->units)
        pstr(&B, 1, "UNITS", S->units);
    for (int first = 0, k = 1; S->label_len && first < S->points; first += 255, ++k) {
        int n = S->points - first < 255 ? S->points - first : 255;
        int d[2] = {S->label_len, n};
        char pname[16];
        if (k == 1)
            snprintf(pname, sizeof pname, "LABELS");
        else
            snprintf(pname, sizeof pname, "LABELS%d", k);
        uint8_t *p = param(&B, 1, pname, -1, 2, d);
        memset(p, ' ', (size_t)(S->label_len * n));
        for (int i = 0; i < n; ++i) {
            char l[32];
            int len = snprintf(l, sizeof l, " P%d", first + i + 1); /* a leading space to trim */
            memcpy(p + i * S->label_len, l, (size_t)len);
        }
    }
    group(&B, 2, "ANALOG");
    p16(&B, 2, "USED", S->channels);
    pf(&B, 2, "RATE", S->rate * S->per_frame);
    room(&B, 2); /* the empty-name item ending the section */
    size_t plen = B.size - 512;
    int blocks = (int)((plen + 511) / 512);
    room(&B, (size_t)blocks * 512 - plen);
    B.b[512 + 2] = (uint8_t)blocks;
    int analog_total = S->channels * S->per_frame;
    size_t w = S->is_float ? 4 : 2;
    for (int f = 0; f < S->frames; ++f) {
        uint8_t *p = room(&B, ((size_t)S->points * 4 + (size_t)analog_total) * w);
        for (int m = 0; m < S->points; ++m)
            for (int c = 0; c < 4; ++c, p += w) {
                if (S->is_float)
                    encf(p, S->proc, point_word(S, f, m, c));
                else
                    enc16(p, S->proc, (int)point_word(S, f, m, c));
            }
        for (int k = 0; k < analog_total; ++k, p += w) {
            if (S->is_float)
                encf(p, S->proc, analog_word(f, k));
            else
                enc16(p, S->proc, (int)analog_word(f, k));
        }
    }
    uint8_t *h = B.b;
    h[0] = 2;
    h[1] = 0x50;
    enc16(h + 2, S->proc, S->points);
    enc16(h + 4, S->proc, analog_total);
    enc16(h + 6, S->proc, S->first);
    enc16(h + 8, S->proc, S->first + S->frames - 1);
    encf(h + 12, S->proc, S->is_float ? -S->scale : S->scale);
    enc16(h + 16, S->proc, 2 + blocks);
    enc16(h + 18, S->proc, S->per_frame);
    if (S->header_rate_dec_bytes) {
        /* 250 = 0.9765625 * 2^8: exponent 136, fraction 0x7a0000 -> words 0x447a 0x0000. */
        static const uint8_t vax250[4] = {0x7a, 0x44, 0x00, 0x00};
        memcpy(h + 20, vax250, 4);
    } else {
        encf(h + 20, S->proc, S->rate);
    }
    return B;
}

static spec base_spec(int proc, int is_float)
{
    spec S = {proc, is_float, is_float ? 0.01 : 0.125, 7, 0, 0, 23, 1, 100.0, "mm", 0, 8};
    return S;
}

/* Every point of the file read back as the builder stored it. */
static int check_points(const spec *S, const kt_marker_tracks *t, double unit)
{
    if (t->marker_count != (size_t)S->points || t->frame_count != (size_t)S->frames)
        return 0;
    for (int f = 0; f < S->frames; ++f)
        for (int m = 0; m < S->points; ++m) {
            const kt_marker_sample *s = kt_marker_tracks_at_const(t, (size_t)f, (size_t)m);
            double r = point_word(S, f, m, 3);
            if (r < 0) {
                if (s->flags != 0)
                    return 0;
                continue;
            }
            double k = S->is_float ? 1.0 : S->scale;
            if (s->flags != KT_SAMPLE_VALID || s->confidence != 1.0f)
                return 0;
            if (fabs(s->position.x - point_word(S, f, m, 0) * k * unit) > 1e-15 ||
                fabs(s->position.y - point_word(S, f, m, 1) * k * unit) > 1e-15 ||
                fabs(s->position.z - point_word(S, f, m, 2) * k * unit) > 1e-15)
                return 0;
            double res = (double)((int)r & 0xff) * S->scale * unit;
            if (fabs(s->std_dev - res) > 1e-6 * res + 1e-12)
                return 0;
        }
    return 1;
}

static kt_status read_spec(const spec *S, kt_marker_tracks **t, kt_c3d_info *info)
{
    build B = build_file(S);
    kt_status s = kt_c3d_read_memory(B.b, B.size, "synthetic.c3d", NULL, t, info);
    free(B.b);
    return s;
}

/* ---- the real capture against its TRC ---- */

KT_TEST(walking2_matches_opensim_trc)
{
    kt_marker_tracks *c = NULL, *r = NULL;
    kt_c3d_info ci;
    kt_trc_info ri;
    double t0 = now_s();
    KT_ASSERT_OK(kt_c3d_read(WALK_C3D, NULL, &c, &ci));
    double t1 = now_s();
    KT_ASSERT_OK(kt_trc_read(WALK_TRC, &r, &ri));
    KT_ASSERT(c->marker_count == 44 && ci.point_count == 44);
    KT_ASSERT_NEAR(c->frame_rate, 250.0, 0);
    KT_ASSERT(c->frame_count == 1249 && ci.first_frame == 1 && ci.last_frame == 1249);
    KT_ASSERT_NEAR(c->start_time, 0.0, 0);
    KT_ASSERT(ci.processor == KT_C3D_INTEL && ci.float_data == 1 && strcmp(ci.units, "mm") == 0);
    KT_ASSERT(ci.analog_channels * ci.analog_per_frame == 96); /* skipped in every frame */
    KT_ASSERT(r->marker_count == 44 && r->frame_count == 126);
    KT_ASSERT(ri.source_frames[125] == 1248); /* the last row is the last C3D frame */
    for (size_t m = 0; m < 44; ++m)
        KT_ASSERT_MSG(strcmp(c->names[m], r->names[m]) == 0, "marker %zu: '%s' vs '%s'", m, c->names[m],
                      r->names[m]);
    double max_abs = 0, max_rel = 0;
    size_t valid = 0, invalid = 0;
    for (size_t i = 0; i < r->frame_count; ++i) {
        size_t f = ri.source_frames[i];
        KT_ASSERT(f < c->frame_count);
        KT_ASSERT_NEAR(kt_marker_tracks_time(c, f), ri.times[i], 1e-9);
        for (size_t m = 0; m < 44; ++m) {
            const kt_marker_sample *a = kt_marker_tracks_at_const(c, f, m), *b = kt_marker_tracks_at_const(r, i, m);
            KT_ASSERT_MSG((a->flags & KT_SAMPLE_VALID) == (b->flags & KT_SAMPLE_VALID), "row %zu marker %s", i,
                          c->names[m]);
            if (!(a->flags & KT_SAMPLE_VALID)) {
                ++invalid;
                continue;
            }
            ++valid;
            const double pa[3] = {a->position.x, a->position.y, a->position.z};
            const double pb[3] = {b->position.x, b->position.y, b->position.z};
            for (int k = 0; k < 3; ++k) {
                /* The bound, 1e-4, in kinetag's unit (metres); and the TRC's own
                 * precision: it prints 5 significant digits, so the C3D value must round
                 * to what it prints: half a unit of the 5th digit, in mm, plus two float32
                 * ulps (the C3D stores floats; -885.745 is stored as -885.744995 and was
                 * printed from its decimal form as -885.75). */
                KT_ASSERT_MSG(fabs(pa[k] - pb[k]) <= 1e-4, "row %zu marker %s: %.9g vs %.9g m", i, c->names[m],
                              pa[k], pb[k]);
                double x = pa[k] * 1e3, y = pb[k] * 1e3; /* in the TRC's mm */
                double digit = y != 0.0 ? pow(10.0, floor(log10(fabs(y))) - 4.0) : 1e-9;
                KT_ASSERT_MSG(fabs(x - y) <= 0.5 * digit + 2.4e-7 * fabs(y), "row %zu marker %s: %.9g vs %.9g mm",
                              i, c->names[m], x, y);
                double e = fabs(x - y);
                max_abs = e > max_abs ? e : max_abs;
                e /= fabs(y) > 1 ? fabs(y) : 1;
                max_rel = e > max_rel ? e : max_rel;
            }
        }
    }
    KT_ASSERT(valid > 2000 && invalid > 2000); /* both kinds are compared */
    printf("walking2: %zu valid / %zu missing samples compared; max |C3D - TRC| = %.3g mm, max rel %.3g; read "
           "%.2f ms\n", valid, invalid, max_abs, max_rel, 1e3 * (t1 - t0));
    kt_trc_info_release(&ri);
    kt_marker_tracks_destroy(c);
    kt_marker_tracks_destroy(r);
}

KT_TEST(walking2_memory_read_equals_file_read_and_speed)
{
    char *data;
    size_t size;
    KT_ASSERT_OK(kt_file_read_all(WALK_C3D, &data, &size));
    kt_marker_tracks *a = NULL, *b = NULL;
    KT_ASSERT_OK(kt_c3d_read(WALK_C3D, NULL, &a, NULL));
    int reps = 20;
    double t0 = now_s();
    for (int k = 0; k < reps; ++k) {
        kt_marker_tracks_destroy(b);
        b = NULL;
        KT_ASSERT_OK(kt_c3d_read_memory(data, size, "walking2", NULL, &b, NULL));
    }
    double dt = (now_s() - t0) / reps;
    KT_ASSERT(a->frame_count == b->frame_count && a->marker_count == b->marker_count);
    KT_ASSERT(memcmp(a->samples, b->samples, a->frame_count * a->marker_count * sizeof *a->samples) == 0);
    printf("walking2 from memory: %.3f ms per read, %.1f MB/s, %.1f M samples/s\n", dt * 1e3, size / dt / 1e6,
           a->frame_count * a->marker_count / dt / 1e6);
    free(data);
    kt_marker_tracks_destroy(a);
    kt_marker_tracks_destroy(b);
}

KT_TEST(walking2_write_and_read_back_is_bit_exact)
{
    kt_marker_tracks *a = NULL, *b = NULL;
    kt_c3d_info ia, ib;
    KT_ASSERT_OK(kt_c3d_read(WALK_C3D, NULL, &a, &ia));
    const char *path = KT_TEST_TMP "/walking2_rt.c3d";
    KT_ASSERT_OK(kt_c3d_write(path, a, NULL));
    KT_ASSERT_OK(kt_c3d_read(path, NULL, &b, &ib));
    KT_ASSERT(b->frame_count == a->frame_count && b->marker_count == a->marker_count);
    KT_ASSERT(ib.first_frame == ia.first_frame && ib.analog_channels == 0 && ib.processor == KT_C3D_INTEL);
    KT_ASSERT_NEAR(b->frame_rate, a->frame_rate, 0);
    for (size_t m = 0; m < a->marker_count; ++m)
        KT_ASSERT(strcmp(a->names[m], b->names[m]) == 0);
    for (size_t i = 0; i < a->frame_count * a->marker_count; ++i) {
        KT_ASSERT(a->samples[i].flags == b->samples[i].flags);
        KT_ASSERT(a->samples[i].position.x == b->samples[i].position.x);
        KT_ASSERT(a->samples[i].position.y == b->samples[i].position.y);
        KT_ASSERT(a->samples[i].position.z == b->samples[i].position.z);
    }
    kt_marker_tracks_destroy(a);
    kt_marker_tracks_destroy(b);
}

/* ---- writer ---- */

static kt_marker_tracks *random_tracks(size_t markers, size_t frames, double rate, double start)
{
    kt_marker_tracks *t = NULL;
    if (kt_marker_tracks_create(markers, frames, rate, &t) != KT_OK)
        return NULL;
    t->start_time = start;
    for (size_t m = 0; m < markers; ++m) {
        char n[32];
        snprintf(n, sizeof n, "mk_%zu", m * 7);
        if (m % 5 != 3) /* some unnamed */
            kt_marker_tracks_set_name(t, m, n);
    }
    for (size_t i = 0; i < markers * frames; ++i) {
        kt_marker_sample *s = &t->samples[i];
        if (splitmix() % 7 == 0)
            continue;
        s->position = (kt_vec3){uniform(-3, 3), uniform(-3, 3), uniform(0, 2)};
        s->flags = KT_SAMPLE_VALID;
        s->confidence = 1.0f;
        s->std_dev = (float)(1e-5 * (double)(splitmix() % 300)); /* 0..2.99 mm; above 2.55 mm clamps */
    }
    return t;
}

static int same_tracks_to_float(const kt_marker_tracks *a, const kt_marker_tracks *b, double unit)
{
    if (a->frame_count != b->frame_count || a->marker_count != b->marker_count)
        return 0;
    for (size_t m = 0; m < a->marker_count; ++m) {
        char want[32];
        snprintf(want, sizeof want, "M%03zu", m + 1);
        if (strcmp(b->names[m], a->names[m][0] ? a->names[m] : want) != 0)
            return 0;
    }
    for (size_t i = 0; i < a->frame_count * a->marker_count; ++i) {
        const kt_marker_sample *x = &a->samples[i], *y = &b->samples[i];
        if (x->flags != y->flags)
            return 0;
        if (!(x->flags & KT_SAMPLE_VALID))
            continue;
        /* float storage: half an ulp of the stored number, in metres */
        double tol = 6e-8 * 3.0 + 1e-12 * unit;
        if (fabs(x->position.x - y->position.x) > tol || fabs(x->position.y - y->position.y) > tol ||
            fabs(x->position.z - y->position.z) > tol)
            return 0;
        double res = x->std_dev > 2.55e-3 ? 2.55e-3 : x->std_dev; /* 255 steps of 0.01 mm */
        if (fabs(y->std_dev - res) > 1e-9 + 1e-6 * res)
            return 0;
    }
    return 1;
}

KT_TEST(writer_round_trip_in_mm_cm_m_through_file_and_memory)
{
    rng_state = 11;
    kt_marker_tracks *t = random_tracks(13, 57, 120.0, 0.5);
    KT_ASSERT(t);
    const char *units[3] = {"mm", "cm", "m"};
    for (int u = 0; u < 3; ++u) {
        kt_c3d_write_options o = {units[u]};
        void *mem;
        size_t size;
        KT_ASSERT_OK(kt_c3d_write_memory(t, &o, &mem, &size));
        KT_ASSERT(size % 512 == 0);
        kt_marker_tracks *b = NULL;
        kt_c3d_info info;
        KT_ASSERT_OK(kt_c3d_read_memory(mem, size, "rt", NULL, &b, &info));
        KT_ASSERT(strcmp(info.units, units[u]) == 0 && info.first_frame == 61); /* 0.5 s * 120 Hz + 1 */
        KT_ASSERT_NEAR(b->start_time, t->start_time, 1e-12);
        KT_ASSERT_NEAR(b->frame_rate, 120.0, 0);
        KT_ASSERT(same_tracks_to_float(t, b, 1.0));
        kt_marker_tracks_destroy(b);
        b = NULL;
        const char *path = KT_TEST_TMP "/rt_units.c3d";
        KT_ASSERT_OK(kt_c3d_write(path, t, &o));
        char *disk;
        size_t dsize;
        KT_ASSERT_OK(kt_file_read_all(path, &disk, &dsize));
        KT_ASSERT(dsize == size && memcmp(disk, mem, size) == 0);
        free(disk);
        free(mem);
    }
    kt_marker_tracks_destroy(t);
}

KT_TEST(writer_many_markers_use_labels2_and_big_frame_numbers_use_trial)
{
    rng_state = 12;
    /* 300 markers: LABELS holds 255, LABELS2 the rest; start at frame 70001 > 65535. */
    kt_marker_tracks *t = random_tracks(300, 4, 100.0, 700.0);
    KT_ASSERT(t);
    void *mem;
    size_t size;
    KT_ASSERT_OK(kt_c3d_write_memory(t, NULL, &mem, &size));
    kt_marker_tracks *b = NULL;
    kt_c3d_info info;
    KT_ASSERT_OK(kt_c3d_read_memory(mem, size, "big", NULL, &b, &info));
    KT_ASSERT(info.first_frame == 70001 && info.last_frame == 70004 && b->frame_count == 4);
    KT_ASSERT_NEAR(b->start_time, 700.0, 1e-9);
    KT_ASSERT(same_tracks_to_float(t, b, 1.0));
    KT_ASSERT(strcmp(b->names[299], t->names[299][0] ? t->names[299] : "M300") == 0);
    free(mem);
    kt_marker_tracks_destroy(b);
    kt_marker_tracks_destroy(t);
}

KT_TEST(writer_rejects_bad_tracks_and_keeps_the_old_file)
{
    rng_state = 13;
    kt_marker_tracks *t = random_tracks(3, 5, 60.0, 0.0);
    KT_ASSERT(t);
    const char *path = KT_TEST_TMP "/keep.c3d";
    KT_ASSERT_OK(kt_c3d_write(path, t, NULL));
    char *before;
    size_t bsize;
    KT_ASSERT_OK(kt_file_read_all(path, &before, &bsize));
    kt_marker_sample *s = kt_marker_tracks_at(t, 2, 1);
    s->flags = KT_SAMPLE_VALID;
    s->position.y = NAN;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_c3d_write(path, t, NULL));
    KT_ASSERT(strstr(kt_status_detail(), "frame 2 marker 1") != NULL);
    /* 1e36 m is a finite double and a finite float, but 1e39 mm is beyond any float (the cast
     * would be undefined; the fuzzer found a file read in metres that wrote back as inf). */
    s->position.y = 1e36;
    kt_c3d_write_options in_m = {"m"};
    void *mem = NULL;
    size_t mem_size = 0;
    KT_ASSERT_OK(kt_c3d_write_memory(t, &in_m, &mem, &mem_size));
    free(mem);
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_c3d_write(path, t, NULL));
    KT_ASSERT(strstr(kt_status_detail(), "frame 2 marker 1") != NULL);
    KT_ASSERT(strstr(kt_status_detail(), "32-bit float in mm") != NULL);
    s->position.y = 0;
    t->frame_rate = 1e300;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_c3d_write(path, t, NULL));
    t->frame_rate = 60.0;
    /* No markers: nothing to write (the fuzzer's case: 6879 empty frames read from a 16 kB
     * file, written as 1.5 kB that the reader's frames-within-the-file bound refuses). */
    kt_marker_tracks *none = NULL;
    KT_ASSERT_OK(kt_marker_tracks_create(0, 6879, 250.0, &none));
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_c3d_write(path, none, NULL));
    KT_ASSERT(strstr(kt_status_detail(), "no markers") != NULL);
    kt_marker_tracks_destroy(none);
    kt_c3d_write_options o = {"furlong"};
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_c3d_write(path, t, &o));
    t->start_time = -1.0;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_c3d_write(path, t, NULL));
    t->start_time = 0.0;
    KT_ASSERT_STATUS(KT_ERR_IO, kt_c3d_write(KT_TEST_TMP "/no/such/dir/x.c3d", t, NULL));
    char *after;
    size_t asize;
    KT_ASSERT_OK(kt_file_read_all(path, &after, &asize));
    KT_ASSERT(asize == bsize && memcmp(before, after, bsize) == 0);
    free(before);
    free(after);
    kt_marker_tracks_destroy(t);
}

/* ---- processor types, integer data, analog, residuals ---- */

KT_TEST(all_processor_types_float_and_int_read_exactly)
{
    const int procs[3] = {INTEL, DEC, MIPS};
    for (int p = 0; p < 3; ++p)
        for (int fl = 0; fl < 2; ++fl) {
            spec S = base_spec(procs[p], fl);
            kt_marker_tracks *t = NULL;
            kt_c3d_info info;
            KT_ASSERT_OK(read_spec(&S, &t, &info));
            KT_ASSERT((int)info.processor == procs[p] && info.float_data == fl);
            KT_ASSERT_NEAR(info.point_scale, (double)(float)(fl ? -S.scale : S.scale), 0);
            KT_ASSERT_NEAR(t->frame_rate, 100.0, 0);
            KT_ASSERT_MSG(check_points(&S, t, 1e-3), "processor %d float %d", procs[p], fl);
            KT_ASSERT(strcmp(t->names[0], "P1") == 0 && strcmp(t->names[6], "P7") == 0);
            kt_marker_tracks_destroy(t);
        }
}

KT_TEST(int16_data_with_a_non_binary_scale)
{
    const int procs[3] = {INTEL, DEC, MIPS};
    for (int p = 0; p < 3; ++p) {
        spec S = base_spec(procs[p], 0);
        S.scale = (double)(float)0.1; /* as the float parameter holds it */
        S.units = "cm";
        kt_marker_tracks *t = NULL;
        KT_ASSERT_OK(read_spec(&S, &t, NULL));
        KT_ASSERT_MSG(check_points(&S, t, 1e-2), "processor %d", procs[p]);
        /* one value worked by hand: frame 1, marker 2, x: (37 + 202) - 2000 = -1761 -> -176.1 cm */
        KT_ASSERT_NEAR(kt_marker_tracks_at(t, 1, 2)->position.x, -1.761, 1e-7);
        kt_marker_tracks_destroy(t);
    }
}

KT_TEST(dec_header_floats_decode_from_hand_derived_vax_bytes)
{
    spec S = base_spec(DEC, 1);
    S.header_rate_dec_bytes = 1; /* no POINT:RATE: the header's VAX bytes give the rate */
    kt_marker_tracks *t = NULL;
    KT_ASSERT_OK(read_spec(&S, &t, NULL));
    KT_ASSERT_NEAR(t->frame_rate, 250.0, 0);
    kt_marker_tracks_destroy(t);
    /* VAX 1.0 is the longword 0x00004080 (bytes 80 40 00 00); as a DEC point word it
     * must read 1.0, where an Intel reader would see 2.3e-41. */
    build B = build_file(&S);
    uint8_t one[4] = {0x80, 0x40, 0x00, 0x00};
    size_t first = 512 + (size_t)B.b[514] * 512;
    memcpy(B.b + first, one, 4); /* frame 0, marker 0, x (residual of (0,0) is -1: make it valid) */
    uint8_t zero[4] = {0, 0, 0, 0};
    memcpy(B.b + first + 12, zero, 4);
    KT_ASSERT_OK(kt_c3d_read_memory(B.b, B.size, "dec", NULL, &t, NULL));
    KT_ASSERT_NEAR(kt_marker_tracks_at(t, 0, 0)->position.x, 1e-3, 0);
    KT_ASSERT(kt_marker_tracks_at(t, 0, 0)->flags == KT_SAMPLE_VALID);
    kt_marker_tracks_destroy(t);
    free(B.b);
}

KT_TEST(analog_samples_are_skipped_by_their_exact_size)
{
    const int procs[3] = {INTEL, DEC, MIPS};
    for (int p = 0; p < 3; ++p)
        for (int fl = 0; fl < 2; ++fl) {
            spec S = base_spec(procs[p], fl);
            S.channels = 3;
            S.per_frame = 5;
            kt_marker_tracks *t = NULL;
            kt_c3d_info info;
            KT_ASSERT_OK(read_spec(&S, &t, &info));
            KT_ASSERT(info.analog_channels == 3 && info.analog_per_frame == 5);
            KT_ASSERT_NEAR(info.analog_rate, 500.0, 0);
            KT_ASSERT_MSG(check_points(&S, t, 1e-3), "processor %d float %d", procs[p], fl);
            kt_marker_tracks_destroy(t);
            /* the same file claiming one analog sample fewer per frame is rejected, not misread */
            build B = build_file(&S);
            enc16(B.b + 4, procs[p], 14);
            KT_ASSERT_STATUS(KT_ERR_PARSE, kt_c3d_read_memory(B.b, B.size, "an", NULL, &t, NULL));
            KT_ASSERT(strstr(kt_status_detail(), "analog") != NULL);
            free(B.b);
        }
}

KT_TEST(negative_residual_marks_invalid_and_residual_goes_to_std_dev)
{
    spec S = base_spec(INTEL, 1);
    build B = build_file(&S);
    size_t data = 512 + (size_t)B.b[514] * 512;
    /* frame 0 marker 1 (valid by the pattern): NaN coordinates with residual -0.5 stay
     * invalid, no error; marker 2: residual word 0x3f07 -> 7 steps, camera mask ignored. */
    uint8_t *r1 = B.b + data + 16;
    encf(r1, INTEL, NAN);
    encf(r1 + 12, INTEL, -0.5);
    encf(B.b + data + 32 + 12, INTEL, (double)0x3f07);
    kt_marker_tracks *t = NULL;
    KT_ASSERT_OK(kt_c3d_read_memory(B.b, B.size, "res", NULL, &t, NULL));
    KT_ASSERT(kt_marker_tracks_at(t, 0, 1)->flags == 0);
    KT_ASSERT(kt_marker_tracks_at(t, 0, 0)->flags == 0); /* the pattern's -1 */
    KT_ASSERT(kt_marker_tracks_at(t, 0, 2)->flags == KT_SAMPLE_VALID);
    KT_ASSERT_NEAR(kt_marker_tracks_at(t, 0, 2)->std_dev, 7 * 0.01 * 1e-3, 1e-7);
    kt_marker_tracks_destroy(t);
    /* a NaN coordinate with a non-negative residual is malformed */
    encf(r1 + 12, INTEL, 3.0);
    KT_ASSERT_STATUS(KT_ERR_PARSE, kt_c3d_read_memory(B.b, B.size, "res", NULL, &t, NULL));
    KT_ASSERT(strstr(kt_status_detail(), "frame 1 marker 2") != NULL);
    free(B.b);
    /* int16: the fourth word -1 (0xffff) */
    spec I = base_spec(MIPS, 0);
    KT_ASSERT_OK(read_spec(&I, &t, NULL));
    KT_ASSERT(kt_marker_tracks_at(t, 0, 0)->flags == 0 && kt_marker_tracks_at(t, 0, 1)->flags == KT_SAMPLE_VALID);
    kt_marker_tracks_destroy(t);
}

KT_TEST(labels_trimmed_units_and_first_frame_kept)
{
    spec S = base_spec(INTEL, 1);
    S.points = 260; /* LABELS + LABELS2 */
    S.frames = 3;
    S.first = 41;
    S.units = "m";
    S.label_len = 6;
    kt_marker_tracks *t = NULL;
    kt_c3d_info info;
    KT_ASSERT_OK(read_spec(&S, &t, &info));
    KT_ASSERT(strcmp(t->names[0], "P1") == 0 && strcmp(t->names[254], "P255") == 0);
    KT_ASSERT(strcmp(t->names[255], "P256") == 0 && strcmp(t->names[259], "P260") == 0);
    KT_ASSERT(info.first_frame == 41 && info.last_frame == 43);
    KT_ASSERT_NEAR(t->start_time, 40.0 / 100.0, 1e-15);
    KT_ASSERT(check_points(&S, t, 1.0));
    kt_marker_tracks_destroy(t);
    /* the unit_scale option overrides POINT:UNITS; missing units mean mm */
    kt_c3d_read_options o = {0.5};
    build B = build_file(&S);
    KT_ASSERT_OK(kt_c3d_read_memory(B.b, B.size, "u", &o, &t, NULL));
    KT_ASSERT(check_points(&S, t, 0.5));
    kt_marker_tracks_destroy(t);
    free(B.b);
    S.units = NULL;
    KT_ASSERT_OK(read_spec(&S, &t, &info));
    KT_ASSERT(strcmp(info.units, "mm") == 0 && check_points(&S, t, 1e-3));
    kt_marker_tracks_destroy(t);
    S.units = "parsec";
    KT_ASSERT_STATUS(KT_ERR_UNSUPPORTED, read_spec(&S, &t, NULL));
}

/* ---- bad input ---- */

static int detail_has(const char *a, const char *b)
{
    const char *d = kt_status_detail();
    return strstr(d, a) != NULL && (!b || strstr(d, b) != NULL);
}

KT_TEST(empty_and_truncated_files_are_parse_errors)
{
    kt_marker_tracks *t = (kt_marker_tracks *)&t; /* must stay untouched */
    kt_marker_tracks *keep = t;
    uint8_t none = 0;
    KT_ASSERT_STATUS(KT_ERR_PARSE, kt_c3d_read_memory(&none, 0, "empty.c3d", NULL, &t, NULL));
    KT_ASSERT(detail_has("empty.c3d: byte 0", "header"));
    char *data;
    size_t size;
    KT_ASSERT_OK(kt_file_read_all(WALK_C3D, &data, &size));
    /* every cut inside the header and parameters, then a few inside the frames */
    for (size_t cut = 1; cut < size; cut += cut < 8192 ? 1 : 9973) {
        uint8_t *copy = malloc(cut); /* exactly cut bytes, so ASan sees any overread */
        memcpy(copy, data, cut);
        kt_status s = kt_c3d_read_memory(copy, cut, "cut.c3d", NULL, &t, NULL);
        free(copy);
        KT_ASSERT_MSG(s == KT_ERR_PARSE, "cut at %zu: %s", cut, kt_status_name(s));
        KT_ASSERT_MSG(detail_has("cut.c3d: byte ", "expected"), "cut at %zu: %s", cut, kt_status_detail());
    }
    KT_ASSERT(t == keep);
    KT_ASSERT_STATUS(KT_ERR_IO, kt_c3d_read(KT_TEST_TMP "/no-such.c3d", NULL, &t, NULL));
    free(data);
}

KT_TEST(wrong_key_and_processor_bytes)
{
    spec S = base_spec(INTEL, 1);
    build B = build_file(&S);
    kt_marker_tracks *t = NULL;
    const uint8_t bad_proc[4] = {0, 83, 87, 0x54 + 0x80};
    for (int k = 0; k < 4; ++k) {
        B.b[512 + 3] = bad_proc[k];
        KT_ASSERT_STATUS(KT_ERR_PARSE, kt_c3d_read_memory(B.b, B.size, "p.c3d", NULL, &t, NULL));
        KT_ASSERT(detail_has("p.c3d: byte 515", "processor type"));
    }
    B.b[512 + 3] = INTEL;
    B.b[1] = 0x51;
    KT_ASSERT_STATUS(KT_ERR_PARSE, kt_c3d_read_memory(B.b, B.size, "p.c3d", NULL, &t, NULL));
    KT_ASSERT(detail_has("byte 1", "0x50"));
    B.b[1] = 0x50;
    B.b[0] = 200; /* parameter block beyond the file */
    KT_ASSERT_STATUS(KT_ERR_PARSE, kt_c3d_read_memory(B.b, B.size, "p.c3d", NULL, &t, NULL));
    B.b[0] = 2;
    B.b[514] = 100; /* more parameter blocks than the file holds */
    KT_ASSERT_STATUS(KT_ERR_PARSE, kt_c3d_read_memory(B.b, B.size, "p.c3d", NULL, &t, NULL));
    KT_ASSERT(detail_has("byte 514", "parameter blocks"));
    B.b[514] = 1;
    KT_ASSERT_OK(kt_c3d_read_memory(B.b, B.size, "p.c3d", NULL, &t, NULL));
    kt_marker_tracks_destroy(t);
    free(B.b);
}

KT_TEST(parameter_offsets_outside_backwards_or_looping)
{
    spec S = base_spec(MIPS, 0);
    kt_marker_tracks *t = NULL;
    for (size_t i = 0; i < 4; ++i) {
        build B = build_file(&S);
        size_t at = B.offsets[i];
        /* outside the section */
        enc16(B.b + at, MIPS, 0x7000);
        KT_ASSERT_STATUS(KT_ERR_PARSE, kt_c3d_read_memory(B.b, B.size, "o.c3d", NULL, &t, NULL));
        KT_ASSERT_MSG(detail_has("outside the parameter section", NULL), "%s", kt_status_detail());
        /* back to the first item: a loop */
        enc16(B.b + at, MIPS, (int)(516 - at));
        KT_ASSERT_STATUS(KT_ERR_PARSE, kt_c3d_read_memory(B.b, B.size, "o.c3d", NULL, &t, NULL));
        KT_ASSERT_MSG(detail_has("loop", NULL), "%s", kt_status_detail());
        /* onto itself */
        enc16(B.b + at, MIPS, 1);
        KT_ASSERT_STATUS(KT_ERR_PARSE, kt_c3d_read_memory(B.b, B.size, "o.c3d", NULL, &t, NULL));
        free(B.b);
    }
    /* a parameter whose data runs past the section, a bad type, too many dimensions */
    build B = build_file(&S);
    size_t type_at = B.offsets[1] + 2; /* POINT:USED */
    B.b[type_at] = 3;
    KT_ASSERT_STATUS(KT_ERR_PARSE, kt_c3d_read_memory(B.b, B.size, "o.c3d", NULL, &t, NULL));
    KT_ASSERT(detail_has("type 3", "expected -1, 1, 2 or 4"));
    B.b[type_at] = 2;
    B.b[type_at + 1] = 9;
    KT_ASSERT_STATUS(KT_ERR_PARSE, kt_c3d_read_memory(B.b, B.size, "o.c3d", NULL, &t, NULL));
    free(B.b);
    B = build_file(&S);
    size_t labels = B.offsets[5]; /* POINT:LABELS: claim 255 x 255 chars */
    B.b[labels + 4] = 255;
    B.b[labels + 5] = 255;
    KT_ASSERT_STATUS(KT_ERR_PARSE, kt_c3d_read_memory(B.b, B.size, "o.c3d", NULL, &t, NULL));
    KT_ASSERT(detail_has("past the section", NULL));
    free(B.b);
}

KT_TEST(absurd_counts_fail_before_allocating)
{
    spec S = base_spec(INTEL, 1);
    kt_marker_tracks *t = NULL;
    build B = build_file(&S);
    enc16(B.b + 8, INTEL, 65535); /* last frame: 65535 frames in a 15 KB file */
    KT_ASSERT_STATUS(KT_ERR_PARSE, kt_c3d_read_memory(B.b, B.size, "a.c3d", NULL, &t, NULL));
    KT_ASSERT(detail_has("frames of", "truncated"));
    enc16(B.b + 8, INTEL, 0); /* last before first */
    enc16(B.b + 6, INTEL, 5);
    KT_ASSERT_STATUS(KT_ERR_PARSE, kt_c3d_read_memory(B.b, B.size, "a.c3d", NULL, &t, NULL));
    free(B.b);
    /* 65535 points: header and POINT:USED agree, the frames do not fit */
    B = build_file(&S);
    enc16(B.b + 2, INTEL, 65535);
    enc16(B.b + B.offsets[1] + 4, INTEL, 65535);
    KT_ASSERT_STATUS(KT_ERR_PARSE, kt_c3d_read_memory(B.b, B.size, "a.c3d", NULL, &t, NULL));
    enc16(B.b + B.offsets[1] + 4, INTEL, 6); /* disagreeing counts */
    KT_ASSERT_STATUS(KT_ERR_PARSE, kt_c3d_read_memory(B.b, B.size, "a.c3d", NULL, &t, NULL));
    KT_ASSERT(detail_has("POINT:USED", "agree"));
    free(B.b);
    /* a 2^31-frame range in TRIAL on a saturated header, written by the writer */
    kt_marker_tracks *w = NULL;
    KT_ASSERT_OK(kt_marker_tracks_create(2, 3, 10.0, &w));
    w->start_time = 10000.0;
    void *mem;
    size_t size;
    KT_ASSERT_OK(kt_c3d_write_memory(w, NULL, &mem, &size));
    kt_marker_tracks_destroy(w);
    uint8_t *m = mem;
    enc16(m + 8, INTEL, 65535);
    for (size_t i = 512; i + 18 < size; ++i)
        if (memcmp(m + i, "ACTUAL_END_FIELD", 16) == 0) {
            enc16(m + i + 16 + 7, INTEL, 0x7fff); /* high word of the end frame */
            break;
        }
    KT_ASSERT_STATUS(KT_ERR_PARSE, kt_c3d_read_memory(mem, size, "a.c3d", NULL, &t, NULL));
    KT_ASSERT(detail_has("frames of", NULL));
    free(mem);
    /* data start inside the parameter section; rate zero; scale zero */
    B = build_file(&S);
    enc16(B.b + 16, INTEL, 2);
    KT_ASSERT_STATUS(KT_ERR_PARSE, kt_c3d_read_memory(B.b, B.size, "a.c3d", NULL, &t, NULL));
    KT_ASSERT(detail_has("data start block", NULL));
    free(B.b);
}

/* Random byte damage to a small file: every result is a clean status, never a crash or an
 * out-of-bounds read (ASan builds), and a success has consistent sizes. */
KT_TEST(random_damage_never_crashes)
{
    rng_state = 99;
    const int procs[3] = {INTEL, DEC, MIPS};
    size_t ok = 0, parse = 0;
    for (int round = 0; round < 3000; ++round) {
        spec S = base_spec(procs[round % 3], round % 2);
        S.frames = 4;
        S.channels = round % 4 == 0 ? 2 : 0;
        S.per_frame = S.channels ? 3 : 0;
        build B = build_file(&S);
        int hits = 1 + (int)(splitmix() % 4);
        for (int h = 0; h < hits; ++h) {
            size_t at = splitmix() % 4 == 0 ? splitmix() % 32 : 512 + splitmix() % (B.size - 512 < 600 ? B.size - 512 : 600);
            B.b[at] = (uint8_t)splitmix();
        }
        size_t len = splitmix() % 8 == 0 ? (size_t)(splitmix() % B.size) : B.size;
        uint8_t *copy = malloc(len ? len : 1);
        memcpy(copy, B.b, len);
        kt_marker_tracks *t = NULL;
        kt_status s = kt_c3d_read_memory(copy, len, "fuzz", NULL, &t, NULL);
        KT_ASSERT_MSG(s == KT_OK || s == KT_ERR_PARSE || s == KT_ERR_UNSUPPORTED, "round %d: %s", round,
                      kt_status_name(s));
        if (s == KT_OK) {
            ++ok;
            KT_ASSERT(t->frame_count * t->marker_count * 8 <= len);
            kt_marker_tracks_destroy(t);
        } else {
            ++parse;
            KT_ASSERT(kt_status_detail()[0] != '\0');
        }
        free(copy);
        free(B.b);
    }
    KT_ASSERT(ok > 100 && parse > 100);
}

KT_TEST_MAIN(walking2_matches_opensim_trc, walking2_memory_read_equals_file_read_and_speed,
             walking2_write_and_read_back_is_bit_exact, writer_round_trip_in_mm_cm_m_through_file_and_memory,
             writer_many_markers_use_labels2_and_big_frame_numbers_use_trial,
             writer_rejects_bad_tracks_and_keeps_the_old_file, all_processor_types_float_and_int_read_exactly,
             int16_data_with_a_non_binary_scale, dec_header_floats_decode_from_hand_derived_vax_bytes,
             analog_samples_are_skipped_by_their_exact_size,
             negative_residual_marks_invalid_and_residual_goes_to_std_dev, labels_trimmed_units_and_first_frame_kept,
             empty_and_truncated_files_are_parse_errors, wrong_key_and_processor_bytes,
             parameter_offsets_outside_backwards_or_looping, absurd_counts_fail_before_allocating,
             random_damage_never_crashes)

/* datasets/tracks_file.h: the kinetag tracks sidecar and the TRC written next to it. */
#include "datasets/tracks_file.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/atomic_file.h"
#include "datasets/trc.h"
#include "solver/random.h"
#include "tests/kt_test.h"

#define TMP(name) KT_TEST_TMP "/tracks_file_" name

/* Tracks with awkward values: random doubles over many magnitudes, random floats, every
 * flag combination, tags with and without names. */
static kt_marker_tracks *make_tracks(size_t markers, size_t frames, uint64_t seed)
{
    kt_marker_tracks *t = NULL;
    if (kt_marker_tracks_create(markers, frames, 59.94005994005994, &t) != KT_OK)
        return NULL;
    t->start_time = 1.0 / 3.0;
    kt_rng rng = kt_rng_make(seed);
    for (size_t m = 0; m < markers; ++m) {
        t->tag_ids[m] = m % 3 == 2 ? -1 : (int)(m * 7 + 3);
        if (m % 3 != 0) {
            char name[32];
            snprintf(name, sizeof name, m % 3 == 1 ? "R wrist %zu" : "LASI%zu", m);
            if (kt_marker_tracks_set_name(t, m, name) != KT_OK)
                return NULL;
        }
    }
    const uint32_t kinds[] = {0, KT_SAMPLE_VALID, KT_SAMPLE_VALID | KT_SAMPLE_HAS_ORIENTATION,
                              KT_SAMPLE_VALID | KT_SAMPLE_FILLED,
                              KT_SAMPLE_VALID | KT_SAMPLE_HAS_ORIENTATION | KT_SAMPLE_FILLED};
    for (size_t i = 0; i < markers * frames; ++i) {
        kt_marker_sample *s = &t->samples[i];
        s->flags = kinds[kt_rng_next(&rng) % 5];
        if (!s->flags)
            continue;
        double scale = pow(10.0, kt_rng_range(&rng, -8.0, 3.0));
        s->position = kt_vec3_make(scale * kt_rng_gaussian(&rng), kt_rng_gaussian(&rng), 1.0 / 7.0);
        if (s->flags & KT_SAMPLE_HAS_ORIENTATION)
            s->orientation = kt_rng_quat(&rng);
        s->confidence = (float)kt_rng_uniform(&rng);
        s->std_dev = (float)(kt_rng_uniform(&rng) * 0.01);
    }
    return t;
}

static int same_tracks(const kt_marker_tracks *a, const kt_marker_tracks *b)
{
    if (a->marker_count != b->marker_count || a->frame_count != b->frame_count || a->frame_rate != b->frame_rate ||
        a->start_time != b->start_time)
        return 0;
    for (size_t m = 0; m < a->marker_count; ++m)
        if (a->tag_ids[m] != b->tag_ids[m] || strcmp(a->names[m], b->names[m]) != 0)
            return 0;
    for (size_t i = 0; i < a->marker_count * a->frame_count; ++i) {
        const kt_marker_sample *x = &a->samples[i], *y = &b->samples[i];
        if (x->flags != y->flags)
            return 0;
        if (!(x->flags & KT_SAMPLE_VALID))
            continue;
        if (x->position.x != y->position.x || x->position.y != y->position.y || x->position.z != y->position.z ||
            x->confidence != y->confidence || x->std_dev != y->std_dev)
            return 0;
        if ((x->flags & KT_SAMPLE_HAS_ORIENTATION) &&
            (x->orientation.x != y->orientation.x || x->orientation.y != y->orientation.y ||
             x->orientation.z != y->orientation.z || x->orientation.w != y->orientation.w))
            return 0;
    }
    return 1;
}

KT_TEST(round_trip_exact)
{
    kt_marker_tracks *t = make_tracks(7, 300, 1), *back = NULL;
    KT_ASSERT(t);
    KT_ASSERT_OK(kt_marker_tracks_set_name(t, 1, " spaces\tand a tab "));
    kt_status w = kt_tracks_sidecar_write(TMP("rt.tracks"), t);
    kt_status r = w == KT_OK ? kt_tracks_sidecar_read(TMP("rt.tracks"), &back) : w;
    int same = back && same_tracks(t, back);
    kt_marker_tracks_destroy(t);
    kt_marker_tracks_destroy(back);
    KT_ASSERT_OK(w);
    KT_ASSERT_OK(r);
    KT_ASSERT(same);
}

KT_TEST(round_trip_empty_and_through_kt_tracks_read)
{
    kt_marker_tracks *t = NULL, *back = NULL, *back2 = NULL;
    KT_ASSERT_OK(kt_marker_tracks_create(0, 0, 30.0, &t));
    kt_status w = kt_tracks_sidecar_write(TMP("empty.tracks"), t);
    kt_status r = kt_tracks_read(TMP("empty.tracks"), &back);
    kt_marker_tracks *u = make_tracks(3, 5, 2);
    kt_status w2 = kt_tracks_write(u, NULL, TMP("only.tracks"));
    kt_status r2 = kt_tracks_read(TMP("only.tracks"), &back2);
    int same = back && same_tracks(t, back) && back2 && same_tracks(u, back2);
    kt_marker_tracks_destroy(t);
    kt_marker_tracks_destroy(u);
    kt_marker_tracks_destroy(back);
    kt_marker_tracks_destroy(back2);
    KT_ASSERT_OK(w);
    KT_ASSERT_OK(r);
    KT_ASSERT_OK(w2);
    KT_ASSERT_OK(r2);
    KT_ASSERT(same);
}

KT_TEST(trc_written_reads_back)
{
    kt_marker_tracks *t = make_tracks(6, 40, 3), *trc = NULL, *alone = NULL, *side = NULL;
    KT_ASSERT(t);
    /* TRC needs unique names; positions in metres at 1e-9 m. */
    kt_status w = kt_tracks_write(t, TMP("pair.trc"), TMP("pair.tracks"));
    kt_trc_info info;
    kt_status r1 = w == KT_OK ? kt_trc_read(TMP("pair.trc"), &trc, &info) : w;
    kt_status r2 = w == KT_OK ? kt_tracks_read(TMP("pair.trc"), &alone) : w;
    kt_status r3 = w == KT_OK ? kt_tracks_read(TMP("pair.tracks"), &side) : w;
    int names_ok = 1, pos_ok = 1, valid_ok = 1, tags_ok = 1;
    double max_err = 0.0;
    if (r1 == KT_OK && r2 == KT_OK) {
        for (size_t m = 0; m < t->marker_count; ++m) {
            char want[KT_MARKER_NAME_MAX];
            if (t->names[m][0])
                snprintf(want, sizeof want, "%s", t->names[m]);
            else
                snprintf(want, sizeof want, "tag%d", t->tag_ids[m]);
            names_ok &= strcmp(trc->names[m], want) == 0;
            tags_ok &= alone->tag_ids[m] == (t->names[m][0] ? -1 : t->tag_ids[m]);
        }
        for (size_t f = 0; f < t->frame_count; ++f)
            for (size_t m = 0; m < t->marker_count; ++m) {
                const kt_marker_sample *a = kt_marker_tracks_at_const(t, f, m),
                                       *b = kt_marker_tracks_at_const(alone, f, m);
                valid_ok &= (a->flags & KT_SAMPLE_VALID) == (b->flags & KT_SAMPLE_VALID);
                valid_ok &= !(b->flags & KT_SAMPLE_HAS_ORIENTATION);
                if (a->flags & KT_SAMPLE_VALID) {
                    double e = kt_vec3_norm(kt_vec3_sub(a->position, b->position));
                    max_err = e > max_err ? e : max_err;
                    pos_ok &= e < 2e-9 * (1.0 + kt_vec3_norm(a->position));
                }
            }
    }
    int same = side && same_tracks(t, side);
    size_t rows = r1 == KT_OK ? info.frame_count : 0;
    double rate = r1 == KT_OK ? info.data_rate : 0.0;
    if (r1 == KT_OK)
        kt_trc_info_release(&info);
    kt_marker_tracks_destroy(t);
    kt_marker_tracks_destroy(trc);
    kt_marker_tracks_destroy(alone);
    kt_marker_tracks_destroy(side);
    KT_ASSERT_OK(w);
    KT_ASSERT_OK(r1);
    KT_ASSERT_OK(r2);
    KT_ASSERT_OK(r3);
    printf("TRC positions max error %.3g m\n", max_err);
    KT_ASSERT(rows == 40);
    KT_ASSERT_NEAR(rate, 59.94005994005994, 1e-9);
    KT_ASSERT(names_ok && tags_ok && valid_ok && pos_ok && same);
}

static const char good[] = "kinetag-tracks 1\n"
                           "frame_rate 60\n"
                           "start_time 0.5\n"
                           "markers 2\n"
                           "frames 2\n"
                           "marker 0 12 \n"
                           "marker 1 -1 LASI\n"
                           "data\n"
                           "0 1 0.1 0.2 0.3 1 0 3 0 0 0 0 0 0 1 0.5 0.001\n"
                           "1 0 5 1 2 3 0.25 0\n"
                           "end\n";

/* Replaces the first occurrence of `from` in `good` by `to` and reads the result. */
static kt_status read_edited(const char *from, const char *to, char *detail, size_t cap)
{
    char buf[1024];
    const char *at = strstr(good, from);
    if (!at)
        return KT_ERR_INTERNAL;
    size_t head = (size_t)(at - good);
    snprintf(buf, sizeof buf, "%.*s%s%s", (int)head, good, to, at + strlen(from));
    kt_marker_tracks *t = NULL;
    kt_status st = kt_tracks_sidecar_read_string("edited.tracks", buf, strlen(buf), &t);
    snprintf(detail, cap, "%s", kt_status_detail());
    kt_marker_tracks_destroy(t);
    return st;
}

KT_TEST(reads_handwritten_file)
{
    kt_marker_tracks *t = NULL;
    KT_ASSERT_OK(kt_tracks_sidecar_read_string("good.tracks", good, strlen(good), &t));
    int ok = t->marker_count == 2 && t->frame_count == 2 && t->start_time == 0.5 && t->tag_ids[0] == 12 &&
             t->names[0][0] == '\0' && strcmp(t->names[1], "LASI") == 0 &&
             kt_marker_tracks_at(t, 0, 1)->flags == 3 && kt_marker_tracks_at(t, 1, 0)->flags == 0 &&
             kt_marker_tracks_at(t, 1, 1)->flags == 5 && kt_marker_tracks_at(t, 0, 1)->std_dev == 0.001f &&
             kt_marker_tracks_at(t, 0, 1)->orientation.w == 1.0 && kt_marker_tracks_at(t, 1, 1)->position.z == 3.0;
    kt_marker_tracks_destroy(t);
    KT_ASSERT(ok);
}

KT_TEST(bad_inputs_name_the_line)
{
    static const struct {
        const char *from, *to, *where;
    } cases[] = {
        {"kinetag-tracks 1", "kinetag-trax 1", "edited.tracks:1:"},
        {"kinetag-tracks 1", "kinetag-tracks 2", "edited.tracks:1:16"},
        {"frame_rate 60", "frame_rate nan", "edited.tracks:2:12"},
        {"frame_rate 60", "frame_rate -60", "edited.tracks:2:"},
        {"markers 2", "markers 3", "edited.tracks:8:"},        /* 'data' where marker 2 belongs */
        {"frames 2", "frames 3", "edited.tracks:11:"},         /* 'end' where frame 2 belongs */
        {"frames 2", "frames 1", "edited.tracks:10:"},         /* frame 1 where 'end' belongs */
        {"0.1 0.2 0.3", "0.1 NaN 0.3", "edited.tracks:9:9"},
        {"0.1 0.2 0.3", "0.1 inf 0.3", "edited.tracks:9:9"},
        {"0.25 0\n", "0.25\n", "edited.tracks:10:"},          /* missing std_dev */
        {"0.25 0\n", "0.25 0 9\n", "edited.tracks:10:20"},    /* extra field */
        {"1 0 5", "2 0 5", "edited.tracks:10:1"},             /* frame numbering */
        {"0.5 0.001", "1.5 0.001", "edited.tracks:9:"},       /* confidence > 1 */
        {"1 0 5", "1 2 5", "edited.tracks:10:3"},             /* flags without VALID */
        {"marker 1 -1", "marker 0 -1", "edited.tracks:7:8"},
        {"markers 2", "markers 99999", "edited.tracks:4:"},   /* more than the text holds */
        {"frames 2", "frames 999999999", "edited.tracks:5:"}, /* more than the text holds */
        {"frames 2", "frames 99999999999", "edited.tracks:5:8"}, /* over the limit */
        {"end\n", "end", "edited.tracks:11:"},                /* cut inside the trailer */
        {"end\n", "end\nmore\n", "edited.tracks:"},
        {"0 0 0 0 1 0.5", "0 0 0 0 0 0.5", "edited.tracks:9:"}, /* zero quaternion */
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
        char detail[KT_STATUS_DETAIL_MAX];
        kt_status st = read_edited(cases[i].from, cases[i].to, detail, sizeof detail);
        KT_ASSERT_MSG(st == KT_ERR_PARSE, "case %zu (%s -> %s): %s", i, cases[i].from, cases[i].to,
                      kt_status_name(st));
        KT_ASSERT_MSG(strstr(detail, cases[i].where) != NULL, "case %zu: detail '%s', expected '%s'", i, detail,
                      cases[i].where);
    }
}

KT_TEST(truncated_everywhere_is_parse_error)
{
    size_t n = strlen(good);
    for (size_t cut = 0; cut < n; ++cut) {
        kt_marker_tracks *t = NULL;
        kt_status st = kt_tracks_sidecar_read_string("cut.tracks", good, cut, &t);
        kt_marker_tracks_destroy(t);
        KT_ASSERT_MSG(st == KT_ERR_PARSE, "cut at %zu: %s", cut, kt_status_name(st));
        KT_ASSERT(strstr(kt_status_detail(), "cut.tracks:") != NULL);
    }
}

/* A fixed-seed mutation pass (the libFuzzer harness is tests/datasets/fuzz_tracks_file.c):
 * every mutant reads or fails with KT_ERR_PARSE, never anything else. */
KT_TEST(mutations_parse_or_fail_cleanly)
{
    kt_rng rng = kt_rng_make(99);
    const char alphabet[] = "0123456789 .-+eE\nnaif\t";
    size_t n = strlen(good), ok = 0;
    for (int iter = 0; iter < 20000; ++iter) {
        char buf[sizeof good];
        memcpy(buf, good, n);
        int edits = 1 + (int)(kt_rng_next(&rng) % 3);
        for (int e = 0; e < edits; ++e)
            buf[kt_rng_next(&rng) % n] = alphabet[kt_rng_next(&rng) % (sizeof alphabet - 1)];
        kt_marker_tracks *t = NULL;
        kt_status st = kt_tracks_sidecar_read_string("mut.tracks", buf, n, &t);
        KT_ASSERT_MSG(st == KT_OK || st == KT_ERR_PARSE, "iteration %d: %s", iter, kt_status_name(st));
        ok += st == KT_OK;
        kt_marker_tracks_destroy(t);
    }
    printf("mutations: %zu of 20000 still read\n", ok);
    KT_ASSERT(ok < 20000);
}

KT_TEST(failed_write_leaves_file_intact)
{
    kt_marker_tracks *t = make_tracks(3, 10, 4);
    KT_ASSERT(t);
    remove(TMP("keep.trc"));
    KT_ASSERT_OK(kt_tracks_sidecar_write(TMP("keep.tracks"), t));
    char *before = NULL, *after = NULL;
    size_t nb = 0, na = 0;
    KT_ASSERT_OK(kt_file_read_all(TMP("keep.tracks"), &before, &nb));
    kt_marker_tracks_at(t, 4, 1)->flags = KT_SAMPLE_VALID;
    kt_marker_tracks_at(t, 4, 1)->position.y = NAN;
    kt_status bad = kt_tracks_sidecar_write(TMP("keep.tracks"), t);
    kt_status bad_pair = kt_tracks_write(t, TMP("keep.trc"), TMP("keep.tracks"));
    kt_marker_tracks_at(t, 4, 1)->position.y = 0.0;
    kt_status no_dir = kt_tracks_sidecar_write(KT_TEST_TMP "/no/such/dir/x.tracks", t);
    kt_status rd = kt_file_read_all(TMP("keep.tracks"), &after, &na);
    FILE *trc = fopen(TMP("keep.trc"), "r");
    int same = rd == KT_OK && na == nb && memcmp(before, after, nb) == 0;
    if (trc)
        fclose(trc);
    free(before);
    free(after);
    kt_marker_tracks_destroy(t);
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, bad);
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, bad_pair);
    KT_ASSERT_STATUS(KT_ERR_IO, no_dir);
    KT_ASSERT(same);
    KT_ASSERT(trc == NULL); /* validated before either file was written */
}

KT_TEST(io_errors)
{
    kt_marker_tracks *t = NULL;
    KT_ASSERT_STATUS(KT_ERR_IO, kt_tracks_sidecar_read(TMP("missing.tracks"), &t));
    KT_ASSERT_STATUS(KT_ERR_IO, kt_tracks_read(TMP("missing.tracks"), &t));
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_tracks_write(NULL, TMP("x.trc"), NULL));
    KT_ASSERT(t == NULL);
}

KT_TEST_MAIN(round_trip_exact, round_trip_empty_and_through_kt_tracks_read, trc_written_reads_back,
             reads_handwritten_file, bad_inputs_name_the_line, truncated_everywhere_is_parse_error, mutations_parse_or_fail_cleanly,
             failed_write_leaves_file_intact, io_errors)

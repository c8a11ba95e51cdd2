/* tests/cli/test_synth_track.c: `kinetag synth` and `kinetag track` end to end through the
 * real binary: a short synthetic take is rendered, tracked back, and the tracks are compared
 * with the renderer's ground truth by reading both; then the error paths. */
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "capture/tracks.h"
#include "core/atomic_file.h"
#include "datasets/tracks_file.h"
#include "datasets/trc.h"
#include "tests/cli/kt_cli_run.h"
#include "tests/kt_test.h"

static char take[600];

/* Renders the take once: the built-in walk, 2 cameras, 0.5 s. */
static int render_take(void)
{
    static int done = 0, rc = 0;
    if (done)
        return rc;
    done = 1;
    snprintf(take, sizeof take, "%s/take", kt_run_scratch("synth_track"));
    char args[1024];
    snprintf(args, sizeof args, "synth builtin:walk --cameras 2 --size 960x540 --seconds 0.5 --noise 2 -o '%s'",
             take);
    rc = kt_run(args);
    if (rc != 0)
        fprintf(stderr, "%s", kt_run_out);
    return rc;
}

KT_TEST(synth_writes_a_complete_take)
{
    KT_ASSERT(render_take() == 0);
    static const char *const files[] = {"cam0.avi", "cam0.json", "cam1.avi", "cam1.json", "rig.json",
                                        "markerset.json", "truth.json", "actor.bvh"};
    for (size_t i = 0; i < sizeof files / sizeof files[0]; ++i) {
        char path[800];
        snprintf(path, sizeof path, "%s/%s", take, files[i]);
        KT_ASSERT_MSG(kt_run_exists(path), "%s written", files[i]);
    }
    /* The same seed renders the same take, byte for byte. */
    char again[700], args[1600];
    snprintf(again, sizeof again, "%s/again", kt_run_scratch("synth_track"));
    snprintf(args, sizeof args, "synth builtin:walk --cameras 2 --size 960x540 --seconds 0.5 --noise 2 -o '%s'",
             again);
    KT_ASSERT(kt_run(args) == 0);
    char a[800], b[800];
    snprintf(a, sizeof a, "%s/cam1.avi", take);
    snprintf(b, sizeof b, "%s/cam1.avi", again);
    char *da = NULL, *db = NULL;
    size_t na = 0, nb = 0;
    KT_ASSERT_STATUS(kt_file_read_all(a, &da, &na), KT_OK);
    KT_ASSERT_STATUS(kt_file_read_all(b, &db, &nb), KT_OK);
    KT_ASSERT(na == nb && memcmp(da, db, na) == 0);
    free(da);
    free(db);
}

/* World position of tag `id` at `frame` from truth.json (its "tags" list gives each tag's
 * index in the per-frame "world" array); 0 when absent. */
static int truth_position(json_t *truth, size_t frame, int id, kt_vec3 *p)
{
    json_t *tags = json_object_get(truth, "tags");
    size_t index = 0, i;
    json_t *t;
    int found = 0;
    json_array_foreach(tags, i, t)
    {
        if (json_integer_value(json_object_get(t, "id")) == id) {
            index = i;
            found = 1;
        }
    }
    json_t *world = json_object_get(json_array_get(json_object_get(truth, "frames"), frame), "world");
    json_t *pose = json_array_get(world, index);
    if (!found || !json_is_array(pose) || json_array_size(pose) != 7)
        return 0;
    *p = kt_vec3_make(json_number_value(json_array_get(pose, 0)), json_number_value(json_array_get(pose, 1)),
                      json_number_value(json_array_get(pose, 2)));
    return 1;
}

KT_TEST(track_recovers_the_rendered_tags)
{
    KT_ASSERT(render_take() == 0);
    char args[4096], tracks[700], truth_path[700];
    snprintf(tracks, sizeof tracks, "%s/tracks", take);
    snprintf(args, sizeof args,
             "track --camera '%s/cam0.json' '%s/cam0.avi' --camera '%s/cam1.json' '%s/cam1.avi' "
             "--markerset '%s/markerset.json' -o '%s' --threads 2",
             take, take, take, take, take, tracks);
    KT_ASSERT(kt_run(args) == 0);
    kt_marker_tracks *t = NULL;
    KT_ASSERT_STATUS(kt_tracks_read(tracks, &t), KT_OK);
    char trc[800];
    snprintf(trc, sizeof trc, "%s.trc", tracks);
    kt_marker_tracks *t2 = NULL;
    KT_ASSERT_STATUS(kt_trc_read(trc, &t2, NULL), KT_OK);
    KT_ASSERT(t2->frame_count == t->frame_count && t2->marker_count == t->marker_count);
    kt_marker_tracks_destroy(t2);

    snprintf(truth_path, sizeof truth_path, "%s/truth.json", take);
    json_error_t err;
    json_t *truth = json_load_file(truth_path, 0, &err);
    KT_ASSERT_MSG(truth != NULL, "truth.json: %s", err.text);
    size_t n = 0, valid = 0;
    double sum = 0.0, worst = 0.0;
    for (size_t f = 0; f < t->frame_count; ++f)
        for (size_t m = 0; m < t->marker_count; ++m) {
            const kt_marker_sample *s = kt_marker_tracks_at_const(t, f, m);
            kt_vec3 p;
            if (!(s->flags & KT_SAMPLE_VALID))
                continue;
            ++valid;
            if (!truth_position(truth, f, t->tag_ids[m], &p))
                continue;
            double e = kt_vec3_norm(kt_vec3_sub(s->position, p));
            sum += e;
            worst = fmax(worst, e);
            ++n;
        }
    json_decref(truth);
    printf("track: %zu valid tag samples, %zu compared with the truth: mean error %.1f mm, max %.1f mm\n", valid, n,
           n ? 1e3 * sum / (double)n : 0.0, 1e3 * worst);
    KT_ASSERT(n > 0 && n == valid);
    /* The pipeline test bounds the same measure on a longer take (tests/cli/test_pipeline.c);
     * here a short one with two cameras: a centimetre-level mean says the chain is sound. */
    KT_ASSERT(sum / (double)n < 0.03);
    kt_marker_tracks_destroy(t);
}

KT_TEST(error_paths)
{
    KT_ASSERT(render_take() == 0);
    char args[4096], out[700];
    const char *dir = kt_run_scratch("synth_track");
    snprintf(out, sizeof out, "%s/never", dir);
    /* synth: a missing motion (exit 1, named), a bad rig file (exit 3), usage errors (2). */
    snprintf(args, sizeof args, "synth '%s/none.bvh' -o '%s'", dir, out);
    KT_ASSERT(kt_run(args) == 1);
    KT_ASSERT(strstr(kt_run_out, "none.bvh"));
    char bad_rig[700];
    snprintf(bad_rig, sizeof bad_rig, "%s/bad_rig.json", dir);
    static const char rig[] = "{\"cameras\": [\"missing.json\"], \"extra\": 1}\n";
    KT_ASSERT_STATUS(kt_file_write_atomic(bad_rig, rig, sizeof rig - 1), KT_OK);
    snprintf(args, sizeof args, "synth builtin:walk --rig '%s' -o '%s'", bad_rig, out);
    int rc = kt_run(args);
    KT_ASSERT(rc == 3 || rc == 1);
    KT_ASSERT(strstr(kt_run_out, "bad_rig.json"));
    KT_ASSERT(kt_run("synth builtin:walk") == 2);
    KT_ASSERT(kt_run("synth builtin:walk --cameras 99 -o x") == 2);
    KT_ASSERT(!kt_run_exists(out));
    /* track: a camera file for another resolution (exit 3, both named), a missing video
     * (exit 1), a markerset that is not one (exit 3), usage errors (2). */
    char small_cam[700];
    snprintf(small_cam, sizeof small_cam, "%s/small.json", dir);
    static const char cam[] = "{\"image_size\": [320, 240], \"intrinsics\": {\"fx\": 300, \"fy\": 300, \"cx\": 160, "
                              "\"cy\": 120}, \"pose\": {\"position\": [0, 1, 3], \"rotation\": [0, 0, 0, 1]}}\n";
    KT_ASSERT_STATUS(kt_file_write_atomic(small_cam, cam, sizeof cam - 1), KT_OK);
    snprintf(args, sizeof args, "track --camera '%s' '%s/cam0.avi' --markerset '%s/markerset.json' -o '%s'", small_cam,
             take, take, out);
    KT_ASSERT(kt_run(args) == 3);
    KT_ASSERT(strstr(kt_run_out, "cam0.avi") && strstr(kt_run_out, "small.json"));
    snprintf(args, sizeof args, "track --camera '%s/cam0.json' '%s/none.avi' --markerset '%s/markerset.json' -o '%s'",
             take, dir, take, out);
    KT_ASSERT(kt_run(args) == 1);
    KT_ASSERT(strstr(kt_run_out, "none.avi"));
    snprintf(args, sizeof args, "track --camera '%s/cam0.json' '%s/cam0.avi' --markerset '%s/cam0.json' -o '%s'", take,
             take, take, out);
    KT_ASSERT(kt_run(args) == 3);
    KT_ASSERT(kt_run("track --markerset m.json -o x") == 2);
    KT_ASSERT(!kt_run_exists(out));
}

KT_TEST_MAIN(synth_writes_a_complete_take, track_recovers_the_rendered_tags, error_paths)

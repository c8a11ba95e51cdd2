/* tests/cli/test_convert_inspect.c: `kinetag convert` and `kinetag inspect` through the real
 * binary, on the shared data (../shared/data/README.md: CMU 01_01 as ASF/AMC and BVH, OpenSim's
 * walking2.c3d and subject01_walk1.trc): conversions agree with the libraries' own reading,
 * errors give the documented exit codes and leave existing outputs untouched. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "capture/image.h"
#include "capture/video.h"
#include "core/atomic_file.h"
#include "datasets/asf_amc.h"
#include "datasets/bvh.h"
#include "datasets/c3d.h"
#include "datasets/tracks_file.h"
#include "datasets/trc.h"
#include "solver/fk.h"
#include "tests/kt_test.h"

#define DATA KT_SHARED_DATA
static char buf[1 << 16];
static char dir[512];

static int run(const char *args)
{
    char cmd[4096];
    snprintf(cmd, sizeof cmd, "'%s' %s 2>&1", KT_KINETAG_BIN, args);
    FILE *p = popen(cmd, "r");
    if (!p)
        return -1;
    size_t n = fread(buf, 1, sizeof buf - 1, p);
    buf[n] = '\0';
    int st = pclose(p);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static void setup_dir(void)
{
    if (dir[0])
        return;
    mkdir(KT_TEST_TMP, 0777);
    snprintf(dir, sizeof dir, "%s/convert-%ld", KT_TEST_TMP, (long)getpid());
    mkdir(dir, 0777);
}

KT_TEST(c3d_to_trc_keeps_every_sample)
{
    setup_dir();
    char args[2048], out[600];
    snprintf(out, sizeof out, "%s/walking2.trc", dir);
    snprintf(args, sizeof args, "convert '%s/opensim/walking2.c3d' '%s'", DATA, out);
    KT_ASSERT(run(args) == 0);
    kt_marker_tracks *a = NULL, *b = NULL;
    KT_ASSERT_STATUS(kt_c3d_read(DATA "/opensim/walking2.c3d", NULL, &a, NULL), KT_OK);
    KT_ASSERT_STATUS(kt_trc_read(out, &b, NULL), KT_OK);
    KT_ASSERT(a->marker_count == b->marker_count && a->frame_count == b->frame_count);
    double worst = 0.0;
    size_t mismatched_validity = 0;
    for (size_t i = 0; i < a->marker_count * a->frame_count; ++i) {
        const kt_marker_sample *x = &a->samples[i], *y = &b->samples[i];
        if ((x->flags & KT_SAMPLE_VALID) != (y->flags & KT_SAMPLE_VALID)) {
            ++mismatched_validity;
            continue;
        }
        if (x->flags & KT_SAMPLE_VALID)
            worst = fmax(worst, kt_vec3_norm(kt_vec3_sub(x->position, y->position)));
    }
    printf("c3d -> trc: worst difference %.3g m\n", worst);
    KT_ASSERT(mismatched_validity == 0);
    KT_ASSERT(worst < 1e-9); /* TRC in metres prints 9 decimals */
    for (size_t k = 0; k < a->marker_count; ++k)
        KT_ASSERT(strcmp(a->names[k], b->names[k]) == 0);
    kt_marker_tracks_destroy(a);
    kt_marker_tracks_destroy(b);
}

KT_TEST(asf_amc_to_bvh_keeps_joint_positions)
{
    setup_dir();
    char args[2048], out[600];
    snprintf(out, sizeof out, "%s/01_01.bvh", dir);
    snprintf(args, sizeof args, "convert '%s/bvh/01.asf' '%s/bvh/01_01.amc' '%s'", DATA, DATA, out);
    KT_ASSERT(run(args) == 0);
    kt_motion *a = NULL, *b = NULL;
    KT_ASSERT_STATUS(kt_asf_amc_read(DATA "/bvh/01.asf", DATA "/bvh/01_01.amc", NULL, &a), KT_OK);
    KT_ASSERT_STATUS(kt_bvh_read(out, NULL, &b), KT_OK);
    KT_ASSERT(a->frame_count == b->frame_count && a->skel->joint_count == b->skel->joint_count);
    kt_xform *wa = malloc(a->skel->joint_count * sizeof *wa), *wb = malloc(b->skel->joint_count * sizeof *wb);
    KT_ASSERT(wa && wb);
    double worst = 0.0;
    for (size_t f = 0; f < a->frame_count; f += 7) {
        kt_fk_run(a->skel, kt_motion_pose_const(a, f), wa);
        kt_fk_run(b->skel, kt_motion_pose_const(b, f), wb);
        for (size_t j = 0; j < a->skel->joint_count; ++j)
            worst = fmax(worst, kt_vec3_norm(kt_vec3_sub(wa[j].t, wb[j].t)));
    }
    printf("asf/amc -> bvh: worst joint difference %.3g m\n", worst);
    KT_ASSERT(worst < 1e-5); /* BVH prints 6 decimals of centimetres and degrees */
    free(wa);
    free(wb);
    kt_motion_destroy(a);
    kt_motion_destroy(b);
}

KT_TEST(errors_have_exit_codes_and_keep_outputs)
{
    setup_dir();
    char args[2048], good[600], bad[600];
    snprintf(good, sizeof good, "%s/keep.trc", dir);
    static const char keep[] = "an existing output\n";
    KT_ASSERT_STATUS(kt_file_write_atomic(good, keep, sizeof keep - 1), KT_OK);
    /* A truncated BVH: malformed data, exit 3, the existing output untouched. */
    snprintf(bad, sizeof bad, "%s/truncated.bvh", dir);
    static const char truncated[] = "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition";
    KT_ASSERT_STATUS(kt_file_write_atomic(bad, truncated, sizeof truncated - 1), KT_OK);
    snprintf(args, sizeof args, "convert '%s' '%s'", bad, good);
    KT_ASSERT(run(args) == 3);
    KT_ASSERT(strstr(buf, "truncated.bvh"));
    char *text = NULL;
    size_t size = 0;
    KT_ASSERT_STATUS(kt_file_read_all(good, &text, &size), KT_OK);
    KT_ASSERT(size == sizeof keep - 1 && memcmp(text, keep, size) == 0);
    free(text);
    /* A missing input: exit 1 naming it. */
    snprintf(args, sizeof args, "convert '%s/none.c3d' '%s'", dir, good);
    KT_ASSERT(run(args) == 1);
    KT_ASSERT(strstr(buf, "none.c3d"));
    /* Usage errors: exit 2. */
    KT_ASSERT(run("convert") == 2);
    KT_ASSERT(run("convert a.xyz b.bvh") == 2);
    KT_ASSERT(strstr(buf, "unknown input type"));
    KT_ASSERT(run("convert a.trc b.bvh") == 2);
    KT_ASSERT(strstr(buf, "kinetag solve"));
    KT_ASSERT(run("convert --order QQQ a.bvh b.bvh") == 2);
    KT_ASSERT(run("convert --scale nan a.bvh b.bvh") == 2);
    KT_ASSERT(run("convert a.amc b.bvh") == 2);
    snprintf(args, sizeof args, "convert '%s' '%s'", good, good);
    KT_ASSERT(run(args) == 2);
    KT_ASSERT(strstr(buf, "overwrite an input"));
    /* An unwritable output folder: exit 1, nothing written. */
    snprintf(args, sizeof args, "convert '%s/opensim/walking2.c3d' '%s/no/such/dir/out.trc'", DATA, dir);
    KT_ASSERT(run(args) == 1);
}

KT_TEST(inspect_summarises_each_kind)
{
    char args[2048];
    snprintf(args, sizeof args, "inspect '%s/opensim/walking2.c3d' '%s/opensim/subject01_walk1.trc' '%s/bvh/131_01.bvh'",
             DATA, DATA, DATA);
    KT_ASSERT(run(args) == 0);
    KT_ASSERT(strstr(buf, "markers: 44; frames: 1249 at 250 Hz"));
    KT_ASSERT(strstr(buf, "processor Intel, float points, units mm"));
    KT_ASSERT(strstr(buf, "subject01_walk1.trc: TRC"));
    KT_ASSERT(strstr(buf, "units: mm"));
    KT_ASSERT(strstr(buf, "131_01.bvh: BVH"));
    snprintf(args, sizeof args, "inspect --asf '%s/bvh/01.asf' '%s/bvh/01_01.amc'", DATA, DATA);
    KT_ASSERT(run(args) == 0);
    KT_ASSERT(strstr(buf, "frames: 2751 at 120 Hz"));
    KT_ASSERT(strstr(buf, "skeleton: 38 joints"));
    /* A broken file among good ones: the good ones are still summarised, exit 3. */
    setup_dir();
    char bad[600];
    snprintf(bad, sizeof bad, "%s/bad.json", dir);
    static const char json[] = "{\"intrinsics\": {\"fx\": 1}\n";
    KT_ASSERT_STATUS(kt_file_write_atomic(bad, json, sizeof json - 1), KT_OK);
    snprintf(args, sizeof args, "inspect '%s' '%s/bvh/131_01.bvh'", bad, DATA);
    KT_ASSERT(run(args) == 3);
    KT_ASSERT(strstr(buf, "bad.json:"));
    KT_ASSERT(strstr(buf, "131_01.bvh: BVH") && strstr(buf, "frames:"));
    KT_ASSERT(run("inspect") == 2);
    KT_ASSERT(run("inspect --help") == 0);
    KT_ASSERT(strstr(buf, "usage: kinetag inspect") && strstr(buf, "example"));
}

KT_TEST(inspect_characters_videos_and_tracks)
{
    setup_dir();
    char args[4096], video[600], tracks[600];
    /* A 12-frame video and a small tracks sidecar, written through the libraries. */
    snprintf(video, sizeof video, "%s/clip.avi", dir);
    kt_video_writer_options vo = {64, 48, 25.0, NULL, 0, 0};
    kt_video_writer *w = NULL;
    KT_ASSERT_STATUS(kt_video_writer_open(video, &vo, &w), KT_OK);
    kt_image *img = NULL;
    KT_ASSERT_STATUS(kt_image_create(64, 48, &img), KT_OK);
    for (int f = 0; f < 12; ++f) {
        memset(img->buf, 10 * f, img->stride * 48);
        KT_ASSERT_STATUS(kt_video_writer_write_gray(w, img), KT_OK);
    }
    kt_image_destroy(img);
    KT_ASSERT_STATUS(kt_video_writer_commit(w), KT_OK);
    snprintf(tracks, sizeof tracks, "%s/take.tracks", dir);
    kt_marker_tracks *t = NULL;
    KT_ASSERT_STATUS(kt_marker_tracks_create(2, 3, 30.0, &t), KT_OK);
    t->tag_ids[0] = 4;
    kt_marker_sample *s = kt_marker_tracks_at(t, 1, 0);
    s->flags = KT_SAMPLE_VALID | KT_SAMPLE_HAS_ORIENTATION;
    s->orientation = kt_quat_identity();
    s->confidence = 1.0f;
    KT_ASSERT_STATUS(kt_tracks_sidecar_write(tracks, t), KT_OK);
    kt_marker_tracks_destroy(t);
    snprintf(args, sizeof args, "inspect '%s/gltf/CesiumMan.glb' '%s' '%s'", DATA, video, tracks);
    KT_ASSERT(run(args) == 0);
    KT_ASSERT(strstr(buf, "CesiumMan.glb: glTF") && strstr(buf, "19 joints"));
    KT_ASSERT(strstr(buf, "clip.avi: video") && strstr(buf, "64x48 px, 25 frames/s, 12 frames"));
    KT_ASSERT(strstr(buf, "take.tracks: kinetag tracks") && strstr(buf, "samples with an orientation: 1"));
    KT_ASSERT(strstr(buf, "markers: 2; frames: 3 at 30 Hz"));
}

KT_TEST_MAIN(c3d_to_trc_keeps_every_sample, inspect_characters_videos_and_tracks, asf_amc_to_bvh_keeps_joint_positions, errors_have_exit_codes_and_keep_outputs,
             inspect_summarises_each_kind)

/* tests/retarget/test_key_reduce.c: Douglas-Peucker key reduction (retarget/key_reduce.h):
 * the bound checked by resampling between keys, on synthetic curves and on a real clip
 * retargeted into a glTF file (per-channel key times written and validated). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "datasets/gltf_read.h"
#include "retarget/key_reduce.h"
#include "retarget/retarget_files.h"
#include "solver/math.h"
#include "solver/random.h"
#include "tests/kt_gltf_validator.h"
#include "tests/kt_test.h"

#define N 400
#define PI 3.14159265358979323846

static double curve_error(const double *a, const double *b, kt_gltf_path path)
{
    if (path == KT_GLTF_ROTATION) {
        double d = fabs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]);
        return 2.0 * acos(d > 1.0 ? 1.0 : d);
    }
    return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

/* Largest error between the original and reduced curves, 16 samples per original interval. */
static double worst_between(const kt_gltf_animation *orig, size_t c, const kt_gltf_channel *red)
{
    double worst = 0.0;
    for (size_t k = 0; k + 1 < orig->key_count; ++k)
        for (int s = 0; s <= 16; ++s) {
            const double t = orig->times[k] + (orig->times[k + 1] - orig->times[k]) * s / 16.0;
            double a[4], b[4];
            kt_key_channel_sample(orig->times, orig->channels[c].values, orig->key_count, orig->channels[c].path, t, a);
            kt_key_channel_sample(red->times, red->values, red->key_count, red->path, t, b);
            worst = fmax(worst, curve_error(a, b, red->path));
        }
    return worst;
}

/* A mocap-like joint: smooth swing plus 0.05 degree jitter, and a hip path with 0.2 mm jitter. */
KT_TEST(bound_holds_between_keys)
{
    static float times[N], rot[N * 4], tr[N * 3];
    kt_rng rng = kt_rng_make(42);
    for (size_t k = 0; k < N; ++k) {
        const double t = (double)k / 60.0;
        times[k] = (float)t;
        kt_vec3 rv = kt_vec3_make(0.6 * sin(2.0 * t) + 0.001 * kt_rng_gaussian(&rng), 0.3 * cos(3.1 * t),
                                  0.2 * sin(0.7 * t) + 0.001 * kt_rng_gaussian(&rng));
        kt_quat q = kt_quat_from_rotvec(rv);
        if (k > 0 && rot[(k - 1) * 4] * q.x + rot[(k - 1) * 4 + 1] * q.y + rot[(k - 1) * 4 + 2] * q.z +
                             rot[(k - 1) * 4 + 3] * q.w < 0)
            q = kt_quat_neg(q);
        rot[k * 4] = (float)q.x;
        rot[k * 4 + 1] = (float)q.y;
        rot[k * 4 + 2] = (float)q.z;
        rot[k * 4 + 3] = (float)q.w;
        tr[k * 3] = (float)(0.05 * sin(4.0 * t) + 2e-4 * kt_rng_gaussian(&rng));
        tr[k * 3 + 1] = (float)(0.9 + 0.03 * cos(8.0 * t));
        tr[k * 3 + 2] = (float)(1.2 * t);
    }
    kt_gltf_channel ch[2];
    memset(ch, 0, sizeof ch);
    ch[0].node = 0;
    ch[0].path = KT_GLTF_ROTATION;
    ch[0].values = rot;
    ch[1].node = 0;
    ch[1].path = KT_GLTF_TRANSLATION;
    ch[1].values = tr;
    kt_gltf_animation an = {"synthetic", times, N, ch, 2};
    const double tols[][2] = {{0.1, 0.5}, {0.5, 1.0}, {2.0, 5.0}};
    size_t prev_after = 2 * N + 1;
    for (size_t i = 0; i < 3; ++i) {
        const double scale[2] = {1.0, 1.0};
        kt_key_reduce_options o = {tols[i][0] * PI / 180.0, tols[i][1] * 1e-3, scale};
        kt_key_reduced *r = NULL;
        KT_ASSERT_OK(kt_key_reduce(&an, &o, &r));
        if (!r)
            return;
        const double er = worst_between(&an, 0, &r->channels[0]), et = worst_between(&an, 1, &r->channels[1]);
        printf("tolerance %.1f deg %.1f mm: keys %zu -> %zu (%.1f %%), worst between keys %.4f deg, %.4f mm\n",
               tols[i][0], tols[i][1], r->keys_before, r->keys_after, 100.0 * r->keys_after / r->keys_before,
               er * 180.0 / PI, et * 1e3);
        /* float storage of the keys: 1e-6 relative slack */
        KT_ASSERT(er <= o.rotation_tolerance * (1.0 + 1e-3) + 1e-6);
        KT_ASSERT(et <= o.translation_tolerance * (1.0 + 1e-3) + 1e-6);
        KT_ASSERT(r->keys_after < r->keys_before && r->keys_after < prev_after);
        KT_ASSERT(r->channels[0].times[0] == times[0] && r->channels[0].times[r->channels[0].key_count - 1] ==
                                                             times[N - 1]);
        KT_ASSERT_OK(kt_gltf_animation_check(&r->anim, 1));
        prev_after = r->keys_after;
        kt_key_reduced_destroy(r);
    }
}

/* Straight lines reduce to their ends; a sharp corner is kept; bad tolerances fail. */
KT_TEST(lines_and_corners)
{
    float times[11], tr[33];
    for (int k = 0; k < 11; ++k) {
        times[k] = (float)k * 0.1f;
        tr[k * 3] = (float)k * 0.01f;
        tr[k * 3 + 1] = (float)(k <= 5 ? k : 10 - k) * 0.01f;
        tr[k * 3 + 2] = 0.0f;
    }
    kt_gltf_channel ch;
    memset(&ch, 0, sizeof ch);
    ch.path = KT_GLTF_TRANSLATION;
    ch.values = tr;
    kt_gltf_animation an = {"corner", times, 11, &ch, 1};
    kt_key_reduce_options o = {0.0, 1e-4, NULL};
    kt_key_reduced *r = NULL;
    KT_ASSERT_OK(kt_key_reduce(&an, &o, &r));
    KT_ASSERT(r && r->keys_after == 3);
    if (r)
        KT_ASSERT(r->channels[0].times[1] == times[5]);
    kt_key_reduced_destroy(r);
    o.translation_tolerance = -1.0;
    r = NULL;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_key_reduce(&an, &o, &r));
    KT_ASSERT(r == NULL);
    o.translation_tolerance = NAN;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_key_reduce(&an, &o, &r));
}

/* A CMU walk on CesiumMan with --reduce 0.5,1: every node's local rotation and translation
 * (times its parent's scale) within the bound of the full file at 4 times per frame. */
KT_TEST(real_clip_through_file)
{
    const char *full = KT_TEST_TMP "/reduce_full.glb", *red = KT_TEST_TMP "/reduce_0.5_1.glb";
    const char *character = KT_SHARED_DATA "/gltf/CesiumMan.glb";
    kt_retarget_source src = {KT_SHARED_DATA "/bvh/131_01.bvh", NULL, NULL};
    kt_retarget_files_options o;
    memset(&o, 0, sizeof o);
    o.max_seconds = 2.0;
    o.replace_animations = 1;
    kt_retarget_clip_report rf, rr;
    KT_ASSERT_OK(kt_retarget_files(&src, 1, character, &o, full, &rf));
    o.reduce_deg = 0.5;
    o.reduce_mm = 1.0;
    KT_ASSERT_OK(kt_retarget_files(&src, 1, character, &o, red, &rr));
    printf("131_01 on CesiumMan, 0.5 deg / 1 mm: keys %zu -> %zu (%.1f %% kept)\n", rr.keys_before, rr.keys_after,
           100.0 * rr.keys_after / rr.keys_before);
    KT_ASSERT(rr.keys_after < rr.keys_before / 2 && rf.keys_after == rf.keys_before);
    KT_ASSERT(kt_test_gltf_validate(red) == 0);
    kt_gltf_character *ch = NULL;
    KT_ASSERT_OK(kt_gltf_read(character, NULL, &ch));
    if (!ch)
        return;
    kt_gltf_trs *a = calloc(ch->node_count, sizeof *a), *b = calloc(ch->node_count, sizeof *b);
    double wr = 0.0, wt = 0.0;
    for (size_t k = 0; k + 1 < rf.frames; k += 3)
        for (int s = 0; s < 4; ++s) {
            const double t = ((double)k + s / 4.0) / rf.frame_rate;
            KT_ASSERT_OK(kt_gltf_sample_nodes(full, "131_01", t, a, ch->node_count));
            KT_ASSERT_OK(kt_gltf_sample_nodes(red, "131_01", t, b, ch->node_count));
            for (size_t j = 0; j < ch->joint_count; ++j) {
                const int n = ch->joint_node[j];
                const double d = fabs(a[n].q.x * b[n].q.x + a[n].q.y * b[n].q.y + a[n].q.z * b[n].q.z +
                                      a[n].q.w * b[n].q.w);
                wr = fmax(wr, 2.0 * acos(d > 1.0 ? 1.0 : d));
                wt = fmax(wt, ch->parent_scale[j] * kt_vec3_norm(kt_vec3_sub(a[n].t, b[n].t)));
            }
        }
    printf("worst node difference: %.4f deg, %.4f mm\n", wr * 180.0 / PI, wt * 1e3);
    KT_ASSERT(wr <= 0.5 * PI / 180.0 * 1.001 + 1e-5);
    KT_ASSERT(wt <= 1e-3 * 1.001 + 1e-6);
    free(a);
    free(b);
    kt_gltf_character_destroy(ch);
}

KT_TEST_MAIN(bound_holds_between_keys, lines_and_corners, real_clip_through_file)

/* bench/retarget.c: frames per second of the two per-frame solves of the pipeline.
 *
 *   - actor solve (retarget/actor_solve.h): synthetic tag tracks of the built-in walk
 *     (datasets/sample_motion.h) seen through the default 36-tag markerset
 *     (datasets/sample_markerset.h), exact samples, the solver's defaults (Cauchy IRLS);
 *   - retargeting (retarget/retarget.h): the first `--frames` frames (default 1000) of
 *     CMU 01_01 (forward jumps, 120 Hz) onto CesiumMan (19 joints), transfer plus foot
 *     contacts as hard KKT constraints, against the peer measured in the same run: the
 *     plain transfer without constraints (the ratio is what the constraints cost).
 * Each figure is the best of three runs (wall time). Usage: bench_retarget [--frames N]
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench/bench_stats.h"
#include "datasets/bvh.h"
#include "datasets/gltf_read.h"
#include "datasets/sample_markerset.h"
#include "datasets/sample_motion.h"
#include "retarget/actor.h"
#include "retarget/actor_solve.h"
#include "retarget/bonemap.h"
#include "retarget/retarget.h"
#include "solver/humanoid.h"
#include "tests/retarget/actor_synth.h"

#define RUNS 3

static int fail(const char *what, kt_status s)
{
    fprintf(stderr, "bench_retarget: %s: %s (%s)\n", what, kt_status_str(s), kt_status_detail());
    return 1;
}

int main(int argc, char **argv)
{
    size_t frames = 1000;
    if (kt_bench_arg_size(argc, argv, "--frames", &frames) != 0)
        return 2;
    kt_status s;
    /* Actor solve. */
    kt_skeleton *human = NULL;
    kt_markerset *ms = NULL;
    kt_motion *walk = NULL, *solved = NULL;
    kt_marker_tracks *tracks = NULL;
    kt_actor_binding *bind = NULL;
    if ((s = kt_humanoid_create(&human)) != KT_OK || (s = kt_sample_markerset_create(human, &ms)) != KT_OK ||
        (s = kt_sample_motion_create(KT_SAMPLE_WALK, human, 60.0, (double)frames / 60.0, &walk)) != KT_OK ||
        (s = synth_tracks(walk, ms, NULL, &tracks, NULL)) != KT_OK ||
        (s = kt_actor_bind(tracks, ms, human, &bind)) != KT_OK)
        return fail("actor setup", s);
    double best_actor = 1e30;
    kt_actor_solve_summary sum;
    for (int r = 0; r < RUNS; ++r) {
        kt_motion_destroy(solved);
        solved = NULL;
        const double t0 = kt_bench_now();
        if ((s = kt_actor_solve_clip(human, bind, tracks, NULL, &solved, NULL, &sum)) != KT_OK)
            return fail("actor solve", s);
        const double t = kt_bench_now() - t0;
        best_actor = t < best_actor ? t : best_actor;
    }
    const size_t nf_actor = walk->frame_count;
    printf("actor solve: %zu frames, %zu tags on %zu joints: %.3f ms/frame, %.0f fps (marker RMS mean %.2g m)\n",
           nf_actor, bind->count, human->joint_count, 1e3 * best_actor / (double)nf_actor,
           (double)nf_actor / best_actor, sum.rms_mean);

    /* Retargeting. */
    kt_bvh_options bo;
    memset(&bo, 0, sizeof bo);
    bo.scale = KT_BVH_SCALE_CMU;
    kt_motion *clip = NULL, *src = NULL;
    kt_gltf_character *ch = NULL;
    if ((s = kt_bvh_read(KT_SHARED_DATA "/bvh/01_01.bvh", &bo, &clip)) != KT_OK ||
        (s = kt_gltf_read(KT_SHARED_DATA "/gltf/CesiumMan.glb", NULL, &ch)) != KT_OK)
        return fail("retarget setup", s);
    if (frames > clip->frame_count)
        frames = clip->frame_count;
    if ((s = kt_motion_create(clip->skel, clip->frame_rate, frames, &src)) != KT_OK)
        return fail("clip", s);
    memcpy(src->poses, clip->poses, frames * clip->skel->param_count * sizeof *src->poses);
    kt_bonemap sm, tm;
    if ((s = kt_bonemap_auto(src->skel, &sm, NULL)) != KT_OK || (s = kt_bonemap_auto(ch->skeleton, &tm, NULL)) != KT_OK)
        return fail("bone maps", s);
    double best[2] = {1e30, 1e30};
    size_t unreachable = 0;
    for (int r = 0; r < RUNS; ++r)
        for (int c = 0; c < 2; ++c) {
            kt_retarget_options o;
            memset(&o, 0, sizeof o);
            o.contacts = c;
            kt_motion *out = NULL;
            kt_retarget_report rep;
            const double t0 = kt_bench_now();
            if ((s = kt_retarget_run(src, &sm, ch->skeleton, &tm, &o, &out, &rep)) != KT_OK)
                return fail("retarget", s);
            const double t = kt_bench_now() - t0;
            best[c] = t < best[c] ? t : best[c];
            if (c)
                unreachable = rep.unreachable_frames;
            kt_retarget_report_free(&rep);
            kt_motion_destroy(out);
        }
    printf("transfer only (peer): %zu frames onto CesiumMan (%zu joints): %.3f ms/frame, %.0f fps\n", frames,
           ch->joint_count, 1e3 * best[0] / (double)frames, (double)frames / best[0]);
    printf("transfer + contacts:  %.3f ms/frame, %.0f fps (%zu unreachable frames)\n", 1e3 * best[1] / (double)frames,
           (double)frames / best[1], unreachable);
    printf("retarget: actor %.0f fps, retarget %.0f fps, constraints cost %.1fx the transfer\n",
           (double)nf_actor / best_actor, (double)frames / best[1], best[1] / best[0]);
    kt_motion_destroy(src);
    kt_motion_destroy(clip);
    kt_gltf_character_destroy(ch);
    kt_motion_destroy(solved);
    kt_motion_destroy(walk);
    kt_marker_tracks_destroy(tracks);
    kt_actor_binding_destroy(bind);
    kt_markerset_destroy(ms);
    kt_skeleton_destroy(human);
    return 0;
}

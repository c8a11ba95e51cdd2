/* cli/pipeline_capture.c: the synth and track stages (cli/pipeline.h): render a synthetic
 * take (datasets/render.h) and track tagged videos into marker tracks (capture/tracker.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <jansson.h>

#include "capture/tracker.h"
#include "capture/video.h"
#include "cli/pipeline.h"
#include "cli/pipeline_internal.h"
#include "core/atomic_file.h"
#include "core/log.h"
#include "datasets/bvh.h"
#include "datasets/render.h"
#include "datasets/sample_markerset.h"
#include "datasets/sample_motion.h"
#include "datasets/tracks_file.h"
#include "solver/fk.h"
#include "solver/humanoid.h"

/* The first floor(seconds * rate) + 1 frames of m (all of them when seconds is 0 or longer). */
static kt_status kt__cut(kt_motion *m, double seconds, kt_motion **out)
{
    size_t n = m->frame_count;
    if (seconds > 0.0) {
        size_t k = (size_t)floor(seconds * m->frame_rate + 1e-9) + 1;
        if (k < n)
            n = k;
    }
    kt_motion *c = NULL;
    kt_status s = kt_motion_create(m->skel, m->frame_rate, n, &c);
    if (s != KT_OK)
        return s;
    memcpy(c->poses, m->poses, n * m->skel->param_count * sizeof *c->poses);
    *out = c;
    return KT_OK;
}

kt_status kt_pipeline__synth_motion(const kt_project *p, kt_motion **out)
{
    kt_status s;
    kt_motion *m = NULL;
    if (strncmp(p->synth_motion, "builtin:", 8) == 0) {
        kt_sample_motion_kind kind;
        if ((s = kt_sample_motion_find(p->synth_motion + 8, &kind)) != KT_OK)
            return s;
        kt_skeleton *h = NULL;
        if ((s = kt_humanoid_create(&h)) != KT_OK)
            return s;
        s = kt_sample_motion_create(kind, h, p->synth_fps > 0 ? p->synth_fps : 30.0,
                                    p->synth_seconds > 0 ? p->synth_seconds : 2.0, &m);
        kt_skeleton_destroy(h);
        if (s != KT_OK)
            return s;
        *out = m;
        return KT_OK;
    }
    kt_bvh_options bo = {p->synth_bvh_scale, 0, KT_EULER_ZXY};
    if ((s = kt_bvh_read(p->synth_motion, &bo, &m)) != KT_OK)
        return s;
    s = kt__cut(m, p->synth_seconds, out);
    kt_motion_destroy(m);
    return s;
}

#define KT__PI 3.14159265358979323846
#define KT__RIG_VFOV_DEG 38.0

/* The hips' mean world position over m: the rig looks at the middle of the path. */
static kt_vec3 kt__mean_root(const kt_motion *m)
{
    kt_vec3 c = kt_vec3_make(0.0, 0.95, 0.0);
    kt_xform *w = malloc(m->skel->joint_count * sizeof *w);
    if (w && m->frame_count) {
        kt_vec3 sum = kt_vec3_make(0.0, 0.0, 0.0);
        for (size_t k = 0; k < m->frame_count; ++k) {
            kt_fk_run(m->skel, kt_motion_pose_const(m, k), w);
            sum = kt_vec3_add(sum, w[0].t);
        }
        c = kt_vec3_scale(sum, 1.0 / (double)m->frame_count);
    }
    free(w);
    return c;
}

kt_status kt_pipeline__synth_cameras(const kt_project *p, const kt_motion *m, kt_camera *cams, size_t *count)
{
    if (p->synth_rig)
        return kt_render_rig_read(p->synth_rig, cams, KT_PROJECT_MAX_CAMERAS, count);
    kt_render_rig_options ro;
    memset(&ro, 0, sizeof ro);
    ro.width = p->synth_width;
    ro.height = p->synth_height;
    /* A capture volume for a short walk (docs/pipeline.md, "The demo's capture"): a 38 deg
     * vertical field at 3.2 m covers the whole body from every camera while the hips travel
     * +-1 m about the aim point (2.6 m from the nearest camera at the ends); a low camera
     * (1.05 m, about hip height) keeps feet and head inside the same field. The horizontal
     * field follows the aspect ratio: 63 deg at 16:9, 49 deg at 4:3, where the same pixels
     * give tags a third larger. */
    int w = ro.width ? ro.width : 1280, h = ro.height ? ro.height : 720;
    ro.hfov_deg = 2.0 * atan(tan(0.5 * KT__RIG_VFOV_DEG * KT__PI / 180.0) * (double)w / (double)h) * 180.0 / KT__PI;
    if (ro.hfov_deg > 120.0) /* very wide images: the rig's field stays a plausible lens */
        ro.hfov_deg = 120.0;
    ro.radius = 3.2;
    ro.camera_height = 1.05;
    ro.target = kt__mean_root(m);
    size_t n = p->synth_cameras ? p->synth_cameras : 2;
    if (n > 8)
        return kt_fail(KT_ERR_INVALID_ARG, "synth: %zu cameras, expected 1..8", n);
    /* Cameras on the diagonals, never in facing pairs: two stand 90 deg apart (front left
     * and front right), so that every tag facing forward is seen by both; more are spread
     * evenly from 45 deg. Opposite cameras see disjoint tags and add no second view. */
    for (size_t i = 0; i < n; ++i) {
        ro.start_deg = n == 2 ? (i == 0 ? 45.0 : -45.0) : 45.0 + 360.0 * (double)i / (double)n;
        kt_status s = kt_render_rig_default(1, &ro, &cams[i]);
        if (s != KT_OK)
            return s;
    }
    *count = n;
    return KT_OK;
}

/* Tag sizes (metres, black square) of the built-in markerset for a room-sized capture
 * (the project's synth "large_tags"), by tag id (sample_markerset.c's table): as large
 * as each segment carries flat, a printed tag being 10/8 of its black square: 9-10 cm on
 * the trunk and thighs, 8 cm on the upper arms, 7 cm on the head, shanks and the backs of
 * the hands, 6.5 cm on the forearms (two cuffs share the segment), 6 cm on the instep,
 * 5 cm on the heel: 25-40 px at 3.2 m in the demo's 1280x960 cameras (49 deg). */
static const double kt__large_sizes[KT_SAMPLE_MARKERSET_TAG_COUNT] = {
    0.09, 0.09, 0.09, 0.09, 0.10, 0.10, 0.09, 0.09,  /* pelvis, spine, chest, upper chest */
    0.07, 0.07, 0.07, 0.07,                          /* head */
    0.08, 0.08, 0.08, 0.08,                          /* upper arms */
    0.065, 0.065, 0.065, 0.065,                      /* forearms */
    0.07, 0.07,                                      /* hands */
    0.09, 0.09, 0.09, 0.09, 0.09, 0.09,              /* thighs */
    0.07, 0.07, 0.07, 0.07,                          /* shanks */
    0.06, 0.06, 0.05, 0.05,                          /* instep, heel */
};

/* The built-in markerset on skel, with the large sizes when asked. */
static kt_status kt__synth_markerset(const kt_project *p, const kt_skeleton *skel, kt_markerset **out)
{
    kt_markerset *ms = NULL, *big = NULL;
    kt_status s = kt_sample_markerset_create(skel, &ms);
    if (s != KT_OK || !p->synth_large_tags) {
        if (s == KT_OK)
            *out = ms;
        return s;
    }
    s = kt_markerset_create(ms->family, ms->tag_size, &big);
    for (size_t i = 0; s == KT_OK && i < ms->tag_count; ++i) {
        const kt_markerset_tag *t = &ms->tags[i];
        kt_markerset_tag_desc d;
        memset(&d, 0, sizeof d);
        d.id = t->id;
        d.bone = t->bone;
        d.size = t->id >= 0 && t->id < KT_SAMPLE_MARKERSET_TAG_COUNT ? kt__large_sizes[t->id] : t->size;
        d.pose = t->pose;
        d.calibrate = t->calibrate;
        s = kt_markerset_add_tag(big, &d);
    }
    if (s == KT_OK)
        s = kt_markerset_validate(big, skel);
    kt_markerset_destroy(ms);
    if (s != KT_OK) {
        kt_markerset_destroy(big);
        return s;
    }
    *out = big;
    return KT_OK;
}

kt_status kt_pipeline_synth(const kt_project *p, const char *dir)
{
    kt_status s = KT_OK;
    struct stat before;
    const int existed = stat(dir, &before) == 0;
    kt_motion *m = NULL;
    kt_markerset *ms = NULL;
    kt_camera cams[KT_PROJECT_MAX_CAMERAS];
    size_t n = 0;
    char path[KT_PATH_MAX];
    if ((s = kt_pipeline__synth_motion(p, &m)) != KT_OK)
        return s;
    if (p->markerset)
        s = kt_markerset_read(p->markerset, &ms);
    else
        s = kt__synth_markerset(p, m->skel, &ms);
    if (s == KT_OK)
        s = kt_pipeline__synth_cameras(p, m, cams, &n);
    kt_render_options ro;
    memset(&ro, 0, sizeof ro);
    ro.seed = p->synth_seed;
    ro.noise_sigma = p->synth_noise;
    ro.blur_samples = p->synth_blur;
    ro.threads = p->synth_threads;
    if (ro.blur_samples > 1)
        ro.exposure = 0.2;
    /* The folder is made only once every input has been read, and removed again (when this
     * call made it and it is still empty) on failure, so a bad input leaves nothing. */
    if (s == KT_OK)
        s = kt_pipeline_mkdirs(dir);
    if (s == KT_OK) {
        KT_LOG_INFO("synth: rendering %zu camera%s x %zu frames at %dx%d into %s", n, n == 1 ? "" : "s",
                    m->frame_count, cams[0].width, cams[0].height, dir);
        s = kt_render_capture(m, ms, cams, n, &ro, dir);
    }
    if (s == KT_OK && kt_pipeline__join(path, dir, "markerset.json"))
        s = kt_markerset_write(ms, path);
    if (s == KT_OK && kt_pipeline__join(path, dir, "rig.json"))
        s = kt_render_rig_write(path, cams, n);
    if (s != KT_OK && !existed)
        rmdir(dir); /* fails, as it should, when anything was written into it */
    kt_markerset_destroy(ms);
    kt_motion_destroy(m);
    return s;
}

/* ---- track --------------------------------------------------------------------------- */

typedef struct kt__vis {
    uint8_t *counts; /* [tag_count * frames] */
    size_t frames, tag_count;
    const kt_markerset *ms;
} kt__vis;

static void kt__on_detections(void *user, size_t camera, int64_t frame, const kt_tag_detection *d, size_t count)
{
    (void)camera;
    kt__vis *v = user;
    if (!v->counts || frame < 0 || (size_t)frame >= v->frames)
        return;
    for (size_t i = 0; i < count; ++i)
        for (size_t t = 0; t < v->tag_count; ++t)
            if (v->ms->tags[t].id == d[i].id && v->counts[t * v->frames + (size_t)frame] < 255)
                v->counts[t * v->frames + (size_t)frame]++;
}

static kt_status kt__track_figures(const char *path, const kt_track_report *rep, const kt__vis *v)
{
    json_t *root = json_object(), *tags = json_array(), *vis = json_array();
    if (!root || !tags || !vis) {
        json_decref(root);
        json_decref(tags);
        json_decref(vis);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "%s: out of memory", path);
    }
    json_object_set_new(root, "frames", json_integer((json_int_t)rep->frame_count));
    json_object_set_new(root, "frame_rate", json_real(rep->frame_rate));
    json_object_set_new(root, "cameras", json_integer((json_int_t)rep->camera_count));
    double frac = 0.0;
    for (size_t t = 0; t < rep->tag_count; ++t) {
        frac += rep->tags[t].fraction_tracked;
        json_array_append_new(tags, json_pack("{s:i, s:f, s:i, s:f}", "id", rep->tags[t].id, "tracked",
                                              rep->tags[t].fraction_tracked, "multiview",
                                              (json_int_t)rep->tags[t].frames_multiview, "reprojection_px",
                                              rep->tags[t].mean_reprojection_px));
    }
    json_object_set_new(root, "tracked_fraction", json_real(rep->tag_count ? frac / (double)rep->tag_count : 0.0));
    json_object_set_new(root, "tags", tags);
    size_t frames = v->frames < rep->frame_count ? v->frames : rep->frame_count;
    for (size_t t = 0; v->counts && t < v->tag_count; ++t) {
        json_t *row = json_array();
        for (size_t k = 0; row && k < frames; ++k)
            json_array_append_new(row, json_integer(v->counts[t * v->frames + k]));
        json_array_append_new(vis, row);
    }
    json_object_set_new(root, "visibility", vis);
    return kt_pipeline__write_json(path, root);
}

kt_status kt_pipeline_track(const kt_track_job *job, double *tracked_fraction)
{
    if (!job || job->camera_count == 0 || job->camera_count > KT_PROJECT_MAX_CAMERAS || !job->markerset ||
        !job->sidecar_path)
        return kt_fail(KT_ERR_INVALID_ARG, "track: expected 1 to %d cameras, a markerset and an output",
                       KT_PROJECT_MAX_CAMERAS);
    kt_track_camera tc[KT_PROJECT_MAX_CAMERAS];
    memset(tc, 0, sizeof tc);
    kt_status s = KT_OK;
    for (size_t i = 0; i < job->camera_count && s == KT_OK; ++i) {
        tc[i].video_path = job->videos[i];
        tc[i].name = job->camera_files[i];
        s = kt_camera_read(job->camera_files[i], &tc[i].camera);
    }
    kt_markerset *ms = NULL;
    if (s == KT_OK)
        s = kt_markerset_read(job->markerset, &ms);
    if (s != KT_OK)
        return s;
    size_t frames = 0;
    {
        kt_video_reader *rd = NULL;
        if (kt_video_open(job->videos[0], &rd) == KT_OK) {
            frames = kt_video_reader_info(rd).frame_count;
            kt_video_close(rd);
        }
    }
    kt__vis vis = {NULL, frames, ms->tag_count, ms};
    if (frames)
        vis.counts = calloc(frames * ms->tag_count, 1);
    kt_tracker_options o;
    memset(&o, 0, sizeof o);
    o.threads = job->threads;
    o.detector.quad_decimate = job->quad_decimate;
    o.force_frame_rate = job->fps;
    o.filter.cutoff_hz = job->smooth_hz;
    o.overlay_dir = job->overlay_dir;
    o.on_detections = kt__on_detections;
    o.on_detections_user = &vis;
    if (job->overlay_dir)
        s = kt_pipeline_mkdirs(job->overlay_dir);
    kt_track_input in = {tc, job->camera_count, ms};
    kt_marker_tracks *tracks = NULL;
    kt_track_report rep;
    memset(&rep, 0, sizeof rep);
    kt_progress bar;
    kt_progress_begin(&bar, "tracking", frames);
    if (s == KT_OK)
        s = kt_track_videos(&in, &o, &bar, &tracks, &rep);
    kt_progress_end(&bar);
    if (s == KT_OK) {
        if (kt_log_get_level() >= KT_LOG_DEBUG)
            kt_track_report_print(&rep, kt_log_get_stream());
        s = kt_tracks_write(tracks, job->trc_path, job->sidecar_path);
    }
    if (s == KT_OK && job->figures_path)
        s = kt__track_figures(job->figures_path, &rep, &vis);
    if (s == KT_OK) {
        double frac = 0.0;
        for (size_t t = 0; t < rep.tag_count; ++t)
            frac += rep.tags[t].fraction_tracked;
        frac = rep.tag_count ? frac / (double)rep.tag_count : 0.0;
        if (tracked_fraction)
            *tracked_fraction = frac;
        KT_LOG_INFO("track: %zu frames, %zu tags, %.1f %% of tag-frames tracked, %.1f s", rep.frame_count,
                    rep.tag_count, 100.0 * frac, rep.seconds_total);
    }
    kt_track_report_free(&rep);
    kt_marker_tracks_destroy(tracks);
    kt_markerset_destroy(ms);
    free(vis.counts);
    return s;
}

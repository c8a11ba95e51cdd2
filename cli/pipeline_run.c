/* cli/pipeline_run.c: kt_pipeline_run (cli/pipeline.h): the stages in order, each skipped
 * when its stamp says its inputs and options are those of its last run; the run's state and
 * stage helpers and the JSON/path helpers of cli/pipeline_internal.h; the synth, track, actor
 * and retarget stages. The outputs after them (figures, summary.json, report) are in
 * cli/pipeline_outputs.c. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include "cli/pipeline.h"
#include "cli/pipeline_internal.h"
#include "core/atomic_file.h"
#include "core/clock.h"
#include "core/log.h"
#include "datasets/bvh.h"
#include "datasets/character.h"
#include "datasets/render.h"
#include "retarget/actor_run.h"
#include "retarget/retarget_files.h"

int kt_pipeline__join(char *buf, const char *dir, const char *name)
{
    int n = snprintf(buf, KT_PATH_MAX, "%s/%s", dir, name);
    if (n < 0 || n >= KT_PATH_MAX) {
        buf[0] = '\0';
        return 0;
    }
    return 1;
}

kt_status kt_pipeline__write_json(const char *path, json_t *root)
{
    char *text = json_dumps(root, JSON_INDENT(1) | JSON_REAL_PRECISION(10));
    json_decref(root);
    if (!text)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "%s: out of memory", path);
    size_t n = strlen(text);
    text[n] = '\n';
    kt_status s = kt_file_write_atomic(path, text, n + 1);
    free(text);
    return s;
}

kt_status kt_pipeline__read_json(const char *path, json_t **out)
{
    json_error_t e;
    json_t *root = json_load_file(path, 0, &e);
    if (!root)
        return kt_fail(KT_ERR_PARSE, "%s:%d:%d: %s", path, e.line, e.column, e.text);
    *out = root;
    return KT_OK;
}

json_t *kt_pipeline__real(double v) { return isfinite(v) ? json_real(v) : json_null(); }

/* ---- the stage helpers (cli/pipeline_internal.h) ------------------------------------ */

char *kt_pipeline__path(kt_pipeline__run *r, char *buf, const char *name)
{
    kt_pipeline__join(buf, r->dir, name);
    return buf;
}

kt_pipeline_stage_result *kt_pipeline__stage(kt_pipeline__run *r, const char *name)
{
    kt_pipeline_stage_result *sr = &r->res->stages[r->res->stage_count++];
    memset(sr, 0, sizeof *sr);
    snprintf(sr->name, sizeof sr->name, "%s", name);
    r->t0 = kt_clock_seconds();
    return sr;
}

int kt_pipeline__up_to_date(kt_pipeline__run *r, kt_pipeline_stage_result *sr, const kt_stamp *st,
                            const char *stamp_path, const char *const *outs, size_t n)
{
    if (r->force || !kt_stamp_matches(st, stamp_path, outs, n))
        return 0;
    sr->state = KT_STAGE_SKIPPED;
    r->res->skipped++;
    KT_LOG_INFO("%s: up to date, skipped", sr->name);
    return 1;
}

kt_status kt_pipeline__done(kt_pipeline__run *r, kt_pipeline_stage_result *sr, const kt_stamp *st,
                            const char *stamp_path)
{
    kt_status s = kt_stamp_commit(st, stamp_path);
    sr->state = KT_STAGE_RAN;
    sr->seconds = kt_clock_seconds() - r->t0;
    r->res->ran++;
    KT_LOG_INFO("%s: done in %.1f s", sr->name, sr->seconds);
    return s;
}

/* ---- synth -------------------------------------------------------------------------- */

static kt_status kt__stage_synth(kt_pipeline__run *r)
{
    const kt_project *p = r->p;
    char sdir[KT_PATH_MAX], stamp_path[KT_PATH_MAX], buf[KT_PATH_MAX];
    kt_pipeline__path(r, sdir, "synth");
    kt_pipeline__path(r, stamp_path, "stamps/synth.stamp");
    kt_pipeline_stage_result *sr = kt_pipeline__stage(r, "synth");
    /* The camera count decides the outputs: a rig file says it, else the project does. */
    size_t n = p->synth_cameras ? p->synth_cameras : 2;
    kt_status s = KT_OK;
    if (p->synth_rig) {
        kt_camera cams[KT_PROJECT_MAX_CAMERAS];
        if ((s = kt_render_rig_read(p->synth_rig, cams, KT_PROJECT_MAX_CAMERAS, &n)) != KT_OK)
            return s;
    }
    kt_stamp st;
    kt_stamp_init(&st, "synth");
    if (strncmp(p->synth_motion, "builtin:", 8) != 0)
        s = kt_stamp_add_file(&st, "motion", p->synth_motion);
    if (s == KT_OK && p->synth_rig)
        s = kt_stamp_add_file(&st, "rig", p->synth_rig);
    if (s == KT_OK && p->markerset)
        s = kt_stamp_add_file(&st, "markerset", p->markerset);
    kt_stamp_add_option(&st, "motion", "%s", strncmp(p->synth_motion, "builtin:", 8) == 0 ? p->synth_motion : "file");
    kt_stamp_add_option(&st, "render", "scale %.17g seconds %.17g fps %.17g cameras %zu size %dx%d seed %llu "
                        "noise %.17g blur %d large_tags %d rig diagonal-3.2m-v38deg", p->synth_bvh_scale, p->synth_seconds,
                        p->synth_fps, n, p->synth_width, p->synth_height, (unsigned long long)p->synth_seed,
                        p->synth_noise, p->synth_blur, p->synth_large_tags && !p->markerset);
    char outs[2 * KT_PROJECT_MAX_CAMERAS + 3][KT_PATH_MAX];
    const char *outp[2 * KT_PROJECT_MAX_CAMERAS + 3];
    size_t no = 0;
    for (size_t i = 0; i < n; ++i) {
        snprintf(buf, sizeof buf, "cam%zu.avi", i);
        kt_pipeline__join(outs[no++], sdir, buf);
        snprintf(buf, sizeof buf, "cam%zu.json", i);
        kt_pipeline__join(outs[no++], sdir, buf);
    }
    kt_pipeline__join(outs[no++], sdir, "truth.json");
    kt_pipeline__join(outs[no++], sdir, "actor.bvh");
    kt_pipeline__join(outs[no++], sdir, "markerset.json");
    for (size_t i = 0; i < no; ++i)
        outp[i] = outs[i];
    if (s == KT_OK && !kt_pipeline__up_to_date(r, sr, &st, stamp_path, outp, no)) {
        s = kt_pipeline_synth(p, sdir);
        if (s == KT_OK)
            s = kt_pipeline__done(r, sr, &st, stamp_path);
    }
    kt_stamp_free(&st);
    if (s == KT_OK) {
        r->camera_count = n;
        for (size_t i = 0; i < n; ++i) {
            memcpy(r->videos[i], outs[2 * i], KT_PATH_MAX);
            memcpy(r->camera_files[i], outs[2 * i + 1], KT_PATH_MAX);
        }
        memcpy(r->markerset, outs[no - 1], KT_PATH_MAX);
    }
    return s;
}

/* ---- track -------------------------------------------------------------------------- */

static kt_status kt__stage_track(kt_pipeline__run *r)
{
    const kt_project *p = r->p;
    char stamp_path[KT_PATH_MAX], side[KT_PATH_MAX], trc[KT_PATH_MAX], fig[KT_PATH_MAX], ov[KT_PATH_MAX];
    kt_pipeline__path(r, stamp_path, "stamps/track.stamp");
    kt_pipeline__path(r, side, "tracks");
    kt_pipeline__path(r, trc, "tracks.trc");
    kt_pipeline__path(r, fig, "track.json");
    kt_pipeline__path(r, ov, "overlay");
    kt_pipeline_stage_result *sr = kt_pipeline__stage(r, "track");
    kt_stamp st;
    kt_stamp_init(&st, "track");
    kt_status s = KT_OK;
    char role[32];
    for (size_t i = 0; i < r->camera_count && s == KT_OK; ++i) {
        snprintf(role, sizeof role, "video%zu", i);
        s = kt_stamp_add_file(&st, role, r->videos[i]);
        snprintf(role, sizeof role, "camera%zu", i);
        if (s == KT_OK)
            s = kt_stamp_add_file(&st, role, r->camera_files[i]);
    }
    if (s == KT_OK)
        s = kt_stamp_add_file(&st, "markerset", r->markerset);
    /* threads are not an option of the result: the tracker is bit-identical for any count. */
    kt_stamp_add_option(&st, "smooth_hz", "%.17g", p->smooth_hz);
    kt_stamp_add_option(&st, "overlay", "%d", p->overlay);
    if (p->quad_decimate != 0.0)
        kt_stamp_add_option(&st, "quad_decimate", "%.17g", p->quad_decimate);
    if (p->track_fps != 0.0)
        kt_stamp_add_option(&st, "fps", "%.17g", p->track_fps);
    const char *outs[] = {side, trc, fig};
    if (s == KT_OK && !kt_pipeline__up_to_date(r, sr, &st, stamp_path, outs, 3)) {
        kt_track_job job;
        memset(&job, 0, sizeof job);
        job.camera_count = r->camera_count;
        for (size_t i = 0; i < r->camera_count; ++i) {
            job.videos[i] = r->videos[i];
            job.camera_files[i] = r->camera_files[i];
        }
        job.markerset = r->markerset;
        job.smooth_hz = p->smooth_hz;
        job.threads = p->threads;
        job.quad_decimate = p->quad_decimate;
        job.fps = p->track_fps;
        job.overlay_dir = p->overlay ? ov : NULL;
        job.sidecar_path = side;
        job.trc_path = trc;
        job.figures_path = fig;
        s = kt_pipeline_track(&job, NULL);
        if (s == KT_OK)
            s = kt_pipeline__done(r, sr, &st, stamp_path);
    }
    kt_stamp_free(&st);
    return s;
}

/* ---- actor -------------------------------------------------------------------------- */

static kt_status kt__actor_figures(const char *path, const kt_actor_result *a)
{
    json_t *root = json_object(), *rms = json_array(), *mx = json_array();
    if (!root || !rms || !mx) {
        json_decref(root);
        json_decref(rms);
        json_decref(mx);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "%s: out of memory", path);
    }
    for (size_t f = 0; f < a->frame_count; ++f) {
        int solved = a->reports[f].used >= 3;
        json_array_append_new(rms, solved ? json_real(1e3 * a->reports[f].marker_rms) : json_null());
        json_array_append_new(mx, solved ? json_real(1e3 * a->reports[f].marker_max) : json_null());
    }
    json_object_set_new(root, "frames", json_integer((json_int_t)a->summary.frames));
    json_object_set_new(root, "solved", json_integer((json_int_t)a->summary.solved));
    json_object_set_new(root, "converged", json_integer((json_int_t)a->summary.converged));
    json_object_set_new(root, "frame_rate", json_real(a->motion->frame_rate));
    json_object_set_new(root, "marker_rms_mm", kt_pipeline__real(1e3 * a->summary.rms_mean));
    json_object_set_new(root, "marker_max_mm", kt_pipeline__real(1e3 * a->summary.marker_max));
    json_object_set_new(root, "calibrated", json_boolean(a->calibrated));
    if (a->calibrated)
        json_object_set_new(root, "calibration",
                            json_pack("{s:o, s:o, s:i, s:i, s:f, s:b}", "rms_before_mm",
                                      kt_pipeline__real(1e3 * a->calibration.rms_before), "rms_after_mm",
                                      kt_pipeline__real(1e3 * a->calibration.rms_after), "frames",
                                      (json_int_t)a->calibration.frames, "iterations", a->calibration.iterations,
                                      "height", a->calibration.height, "converged", a->calibration.converged));
    json_object_set_new(root, "residual_rms_mm", rms);
    json_object_set_new(root, "residual_max_mm", mx);
    return kt_pipeline__write_json(path, root);
}

static kt_status kt__stage_actor(kt_pipeline__run *r)
{
    const kt_project *p = r->p;
    char stamp_path[KT_PATH_MAX], side[KT_PATH_MAX], bvh[KT_PATH_MAX], msp[KT_PATH_MAX], fig[KT_PATH_MAX];
    kt_pipeline__path(r, stamp_path, "stamps/actor.stamp");
    kt_pipeline__path(r, side, "tracks");
    kt_pipeline__path(r, bvh, "actor.bvh");
    kt_pipeline__path(r, msp, "actor_markerset.json");
    kt_pipeline__path(r, fig, "actor.json");
    kt_pipeline_stage_result *sr = kt_pipeline__stage(r, "actor");
    kt_stamp st;
    kt_stamp_init(&st, "actor");
    kt_status s = kt_stamp_add_file(&st, "tracks", side);
    if (s == KT_OK)
        s = kt_stamp_add_file(&st, "markerset", r->markerset);
    kt_stamp_add_option(&st, "calibrate", "%d window %.17g %.17g frames %zu height %.17g axes %s", p->calibrate,
                        p->window_start, p->window_end, p->window_frames, p->actor_height,
                        p->axes ? p->axes : "kinetag");
    const char *outs[] = {bvh, msp, fig};
    if (s != KT_OK || kt_pipeline__up_to_date(r, sr, &st, stamp_path, outs, 3)) {
        kt_stamp_free(&st);
        return s;
    }
    kt_marker_tracks *t = NULL;
    kt_markerset *ms = NULL;
    size_t *frames = NULL;
    kt_actor_result a;
    memset(&a, 0, sizeof a);
    int have = 0;
    s = kt_actor_tracks_load(side, &t);
    if (s == KT_OK)
        s = kt_markerset_read(r->markerset, &ms);
    kt_actor_run_options ao;
    memset(&ao, 0, sizeof ao);
    if (s == KT_OK)
        s = kt_actor_axes_parse(p->axes ? p->axes : "kinetag", &ao.axes);
    ao.no_calibration = !p->calibrate;
    ao.calibrate.height = p->actor_height;
    ao.calibrate.max_frames = p->window_frames;
    if (s == KT_OK && p->calibrate && p->window_end > 0.0) {
        /* The window's frames, evenly spread over [start, end] up to window_frames of them. */
        size_t f0 = (size_t)floor(p->window_start * t->frame_rate + 0.5);
        size_t f1 = (size_t)floor(p->window_end * t->frame_rate + 0.5);
        if (f1 >= t->frame_count)
            f1 = t->frame_count - 1;
        if (f0 > f1)
            s = kt_fail(KT_ERR_INVALID_ARG, "actor: calibration window [%g, %g] s lies after the take's %zu frames",
                        p->window_start, p->window_end, t->frame_count);
        size_t want = p->window_frames ? p->window_frames : 40, span = f1 - f0 + 1;
        if (want > span)
            want = span;
        if (s == KT_OK && !(frames = malloc(want * sizeof *frames)))
            s = kt_fail(KT_ERR_OUT_OF_MEMORY, "actor: out of memory");
        for (size_t i = 0; s == KT_OK && i < want; ++i)
            frames[i] = f0 + (want > 1 ? i * (span - 1) / (want - 1) : 0);
        ao.calibrate.frames = frames;
        ao.calibrate.frame_count = want;
    }
    if (s == KT_OK) {
        KT_LOG_INFO("actor: %s and solving %zu frames", p->calibrate ? "calibrating" : "not calibrating",
                    t->frame_count);
        s = kt_actor_run(t, ms, &ao, &a);
        have = s == KT_OK;
    }
    if (s == KT_OK && a.calibrated)
        KT_LOG_INFO("actor: calibration over %zu frames: marker RMS %.1f -> %.1f mm", a.calibration.frames,
                    1e3 * a.calibration.rms_before, 1e3 * a.calibration.rms_after);
    if (s == KT_OK)
        KT_LOG_INFO("actor: solved %zu of %zu frames, marker RMS mean %.1f mm, max %.1f mm", a.summary.solved,
                    a.summary.frames, 1e3 * a.summary.rms_mean, 1e3 * a.summary.marker_max);
    if (s == KT_OK)
        s = kt_bvh_write(bvh, a.motion, NULL);
    if (s == KT_OK)
        s = kt_markerset_write(a.markerset, msp);
    if (s == KT_OK)
        s = kt__actor_figures(fig, &a);
    if (s == KT_OK)
        s = kt_pipeline__done(r, sr, &st, stamp_path);
    if (have)
        kt_actor_result_release(&a);
    free(frames);
    kt_markerset_destroy(ms);
    kt_marker_tracks_destroy(t);
    kt_stamp_free(&st);
    return s;
}

/* ---- retarget ---------------------------------------------------------------------- */

/* Retargets actor.bvh onto character k (retarget/retarget_files.h: transfer, foot contacts
 * held, per-clip figures) and writes <name>.glb, bvh/<name>/<take>.bvh, retarget_<name>.json. */
static kt_status kt__retarget_one(kt_pipeline__run *r, size_t k, const char *glb, const char *fig)
{
    char bvh[KT_PATH_MAX], bdir[KT_PATH_MAX], rel[KT_PATH_MAX];
    kt_pipeline__path(r, bvh, "actor.bvh");
    snprintf(rel, sizeof rel, "bvh/%s", r->names[k]);
    kt_status s = kt_pipeline_mkdirs(kt_pipeline__path(r, bdir, rel));
    kt_retarget_source src = {bvh, NULL, r->p->name};
    kt_retarget_files_options o;
    memset(&o, 0, sizeof o);
    o.no_contacts = !r->p->contacts;
    o.replace_animations = 1;
    o.bvh_scale = KT_BVH_SCALE_DEFAULT; /* actor.bvh is written in centimetres */
    o.bvh_dir = bdir;
    kt_retarget_clip_report rep;
    memset(&rep, 0, sizeof rep);
    if (s == KT_OK)
        s = kt_retarget_files(&src, 1, r->sources[k], &o, glb, &rep);
    if (s != KT_OK)
        return s;
    KT_LOG_INFO("retarget:%s: %zu contacts, foot sliding %.1f -> %.1f mm (largest per contact), %.1f -> %.1f cm/s "
                "(mean in contact), wrote %s",
                r->names[k], rep.contacts, rep.sliding_before_mm, rep.sliding_after_mm, rep.sliding_speed_before,
                rep.sliding_speed_after, glb);
    json_t *root = json_pack("{s:s, s:s, s:i, s:f, s:i, s:i, s:{s:f, s:f, s:f}, s:{s:f, s:f, s:f}, s:{s:f, s:f, "
                             "s:f}, s:i}",
                             "character", r->names[k], "clip", rep.name, "frames", (json_int_t)rep.frames,
                             "frame_rate", rep.frame_rate, "bones_mapped", (json_int_t)rep.bones_mapped, "contacts",
                             (json_int_t)rep.contacts, "before", "sliding_max_mm", rep.sliding_before_mm,
                             "sliding_speed_cm_s", rep.sliding_speed_before, "penetration_mm",
                             rep.penetration_before_mm, "after", "sliding_max_mm", rep.sliding_after_mm,
                             "sliding_speed_cm_s", rep.sliding_speed_after, "penetration_mm",
                             rep.penetration_after_mm, "direction_deg", "mean", rep.direction_mean_deg, "p95",
                             rep.direction_p95_deg, "max", rep.direction_max_deg, "unreachable_frames",
                             (json_int_t)rep.unreachable_frames);
    /* No times in files: the same inputs give the same bytes (times go to the console). */
    return root ? kt_pipeline__write_json(fig, root) : kt_fail(KT_ERR_OUT_OF_MEMORY, "%s: out of memory", fig);
}

static kt_status kt__characters(kt_pipeline__run *r)
{
    for (size_t k = 0; k < r->p->character_count; ++k) {
        const char *c = r->p->characters[k];
        if (strncmp(c, "builtin:", 8) == 0) {
            snprintf(r->names[k], KT_PROJECT_NAME_MAX, "%s", c + 8);
            char rel[KT_PATH_MAX];
            snprintf(rel, sizeof rel, "characters/%s.glb", c + 8);
            kt_pipeline__path(r, r->sources[k], rel);
            struct stat sb;
            if (stat(r->sources[k], &sb) != 0) {
                char d[KT_PATH_MAX];
                kt_status s = kt_pipeline_mkdirs(kt_pipeline__path(r, d, "characters"));
                kt_character *ch = NULL;
                if (s == KT_OK)
                    s = kt_character_create(strcmp(c + 8, "tall") == 0 ? KT_CHARACTER_TALL : KT_CHARACTER_STOCKY,
                                            &ch);
                if (s == KT_OK)
                    s = kt_character_write_glb(ch, r->sources[k]);
                kt_character_destroy(ch);
                if (s != KT_OK)
                    return s;
            }
        } else {
            const char *base = strrchr(c, '/');
            base = base ? base + 1 : c;
            const char *dot = strrchr(base, '.');
            size_t n = dot ? (size_t)(dot - base) : strlen(base);
            if (n >= KT_PROJECT_NAME_MAX)
                n = KT_PROJECT_NAME_MAX - 1;
            snprintf(r->names[k], KT_PROJECT_NAME_MAX, "%.*s", (int)n, base);
            snprintf(r->sources[k], KT_PATH_MAX, "%s", c);
        }
        for (size_t j = 0; j < k; ++j)
            if (strcmp(r->names[j], r->names[k]) == 0)
                return kt_fail(KT_ERR_INVALID_ARG, "characters %zu and %zu are both called '%s' (their outputs "
                               "would collide)", j, k, r->names[k]);
        if (strcmp(r->names[k], "actor") == 0)
            return kt_fail(KT_ERR_INVALID_ARG, "a character may not be called 'actor' (actor.bvh is the solve)");
    }
    return KT_OK;
}

static kt_status kt__stage_retarget(kt_pipeline__run *r, size_t k)
{
    char stamp_path[KT_PATH_MAX], bvh[KT_PATH_MAX], glb[KT_PATH_MAX], out_bvh[KT_PATH_MAX], fig[KT_PATH_MAX],
        rel[KT_PATH_MAX];
    char label[48];
    snprintf(label, sizeof label, "retarget:%s", r->names[k]);
    snprintf(rel, sizeof rel, "stamps/retarget_%s.stamp", r->names[k]);
    kt_pipeline__path(r, stamp_path, rel);
    kt_pipeline__path(r, bvh, "actor.bvh");
    snprintf(rel, sizeof rel, "%s.glb", r->names[k]);
    kt_pipeline__path(r, glb, rel);
    snprintf(rel, sizeof rel, "bvh/%s/%s.bvh", r->names[k], r->p->name);
    kt_pipeline__path(r, out_bvh, rel);
    snprintf(rel, sizeof rel, "retarget_%s.json", r->names[k]);
    kt_pipeline__path(r, fig, rel);
    kt_pipeline_stage_result *sr = kt_pipeline__stage(r, label);
    kt_stamp st;
    kt_stamp_init(&st, label);
    kt_status s = kt_stamp_add_file(&st, "actor", bvh);
    if (s == KT_OK)
        s = kt_stamp_add_file(&st, "character", r->sources[k]);
    kt_stamp_add_option(&st, "contacts", "%d", r->p->contacts);
    kt_stamp_add_option(&st, "clip", "%s", r->p->name);
    const char *outs[] = {glb, out_bvh, fig};
    if (s == KT_OK && !kt_pipeline__up_to_date(r, sr, &st, stamp_path, outs, 3)) {
        s = kt__retarget_one(r, k, glb, fig);
        if (s == KT_OK)
            s = kt_pipeline__done(r, sr, &st, stamp_path);
    }
    kt_stamp_free(&st);
    return s;
}

/* ---- the run ------------------------------------------------------------------------ */

kt_status kt_pipeline_run(const kt_project *p, const char *out_dir, const kt_pipeline_options *o,
                          kt_pipeline_result *result)
{
    if (!p || !out_dir)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_pipeline_run: NULL argument");
    kt_pipeline_result local;
    kt_pipeline_result *res = result ? result : &local;
    memset(res, 0, sizeof *res);
    kt_pipeline__run *r = calloc(1, sizeof *r);
    if (!r)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "run: out of memory");
    r->p = p;
    r->dir = out_dir;
    r->force = o && o->force;
    r->res = res;
    double t0 = kt_clock_seconds();
    char buf[KT_PATH_MAX];
    kt_status s = kt_pipeline_mkdirs(out_dir);
    if (s == KT_OK)
        s = kt_pipeline_mkdirs(kt_pipeline__path(r, buf, "stamps"));
    const char *failed = "characters";
    if (s == KT_OK)
        s = kt__characters(r);
    if (s == KT_OK && p->has_synth && (failed = "synth", 1)) {
        s = kt__stage_synth(r);
    } else if (s == KT_OK) {
        r->camera_count = p->camera_count;
        for (size_t i = 0; i < p->camera_count; ++i) {
            snprintf(r->videos[i], KT_PATH_MAX, "%s", p->videos[i]);
            snprintf(r->camera_files[i], KT_PATH_MAX, "%s", p->camera_files[i]);
        }
        snprintf(r->markerset, KT_PATH_MAX, "%s", p->markerset);
    }
    if (s == KT_OK && (failed = "track", 1))
        s = kt__stage_track(r);
    if (s == KT_OK && (failed = "actor", 1))
        s = kt__stage_actor(r);
    for (size_t k = 0; s == KT_OK && k < p->character_count; ++k) {
        failed = "retarget";
        s = kt__stage_retarget(r, k);
    }
    kt_pipeline_figures fg;
    memset(&fg, 0, sizeof fg);
    if (s == KT_OK && (failed = "summary", 1))
        s = kt_pipeline__read_figures(r, &fg);
    if (s == KT_OK && p->report && !(o && o->no_report) && (failed = "report", 1))
        s = kt_pipeline__stage_report(r, &fg);
    if (s == KT_OK)
        s = kt_pipeline__summary(r, &fg);
    if (s != KT_OK) {
        char detail[1024];
        snprintf(detail, sizeof detail, "%s", kt_status_detail());
        kt_fail(s, "%s: %s", failed, detail);
    }
    res->figures = fg;
    res->seconds = kt_clock_seconds() - t0;
    free(r);
    return s;
}

/* cli/pipeline_run.c: kt_pipeline_run (cli/pipeline.h): the stages in order, each skipped
 * when its stamp says its inputs and options are those of its last run. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include "cli/pipeline.h"
#include "cli/pipeline_internal.h"
#include "cli/pipeline_report.h"
#include "cli/report.h"
#include "core/atomic_file.h"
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

static double kt__now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double kt__num(const json_t *o, const char *key)
{
    const json_t *v = json_object_get(o, key);
    return json_is_number(v) ? json_number_value(v) : NAN;
}

static json_t *kt__real(double v) { return isfinite(v) ? json_real(v) : json_null(); }

/* ---- the run's state -------------------------------------------------------------- */

typedef struct kt__run {
    const kt_project *p;
    const char *dir;
    int force;
    kt_pipeline_result *res;
    double t0;
    /* resolved inputs */
    size_t camera_count;
    char videos[KT_PROJECT_MAX_CAMERAS][KT_PATH_MAX];
    char camera_files[KT_PROJECT_MAX_CAMERAS][KT_PATH_MAX];
    char markerset[KT_PATH_MAX];
    char names[KT_PROJECT_MAX_CHARACTERS][KT_PROJECT_NAME_MAX];
    char sources[KT_PROJECT_MAX_CHARACTERS][KT_PATH_MAX];
} kt__run;

static char *kt__path(kt__run *r, char *buf, const char *name)
{
    kt_pipeline__join(buf, r->dir, name);
    return buf;
}

static kt_pipeline_stage_result *kt__stage(kt__run *r, const char *name)
{
    kt_pipeline_stage_result *sr = &r->res->stages[r->res->stage_count++];
    memset(sr, 0, sizeof *sr);
    snprintf(sr->name, sizeof sr->name, "%s", name);
    r->t0 = kt__now();
    return sr;
}

/* 1 when the stage is up to date (and is recorded as skipped). */
static int kt__up_to_date(kt__run *r, kt_pipeline_stage_result *sr, const kt_stamp *st, const char *stamp_path,
                          const char *const *outs, size_t n)
{
    if (r->force || !kt_stamp_matches(st, stamp_path, outs, n))
        return 0;
    sr->state = KT_STAGE_SKIPPED;
    r->res->skipped++;
    KT_LOG_INFO("%s: up to date, skipped", sr->name);
    return 1;
}

static kt_status kt__done(kt__run *r, kt_pipeline_stage_result *sr, const kt_stamp *st, const char *stamp_path)
{
    kt_status s = kt_stamp_commit(st, stamp_path);
    sr->state = KT_STAGE_RAN;
    sr->seconds = kt__now() - r->t0;
    r->res->ran++;
    KT_LOG_INFO("%s: done in %.1f s", sr->name, sr->seconds);
    return s;
}

/* ---- synth -------------------------------------------------------------------------- */

static kt_status kt__stage_synth(kt__run *r)
{
    const kt_project *p = r->p;
    char sdir[KT_PATH_MAX], stamp_path[KT_PATH_MAX], buf[KT_PATH_MAX];
    kt__path(r, sdir, "synth");
    kt__path(r, stamp_path, "stamps/synth.stamp");
    kt_pipeline_stage_result *sr = kt__stage(r, "synth");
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
    if (s == KT_OK && !kt__up_to_date(r, sr, &st, stamp_path, outp, no)) {
        s = kt_pipeline_synth(p, sdir);
        if (s == KT_OK)
            s = kt__done(r, sr, &st, stamp_path);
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

static kt_status kt__stage_track(kt__run *r)
{
    const kt_project *p = r->p;
    char stamp_path[KT_PATH_MAX], side[KT_PATH_MAX], trc[KT_PATH_MAX], fig[KT_PATH_MAX], ov[KT_PATH_MAX];
    kt__path(r, stamp_path, "stamps/track.stamp");
    kt__path(r, side, "tracks");
    kt__path(r, trc, "tracks.trc");
    kt__path(r, fig, "track.json");
    kt__path(r, ov, "overlay");
    kt_pipeline_stage_result *sr = kt__stage(r, "track");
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
    const char *outs[] = {side, trc, fig};
    if (s == KT_OK && !kt__up_to_date(r, sr, &st, stamp_path, outs, 3)) {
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
        job.overlay_dir = p->overlay ? ov : NULL;
        job.sidecar_path = side;
        job.trc_path = trc;
        job.figures_path = fig;
        s = kt_pipeline_track(&job, NULL);
        if (s == KT_OK)
            s = kt__done(r, sr, &st, stamp_path);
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
    json_object_set_new(root, "marker_rms_mm", kt__real(1e3 * a->summary.rms_mean));
    json_object_set_new(root, "marker_max_mm", kt__real(1e3 * a->summary.marker_max));
    json_object_set_new(root, "calibrated", json_boolean(a->calibrated));
    if (a->calibrated)
        json_object_set_new(root, "calibration",
                            json_pack("{s:o, s:o, s:i, s:i, s:f, s:b}", "rms_before_mm",
                                      kt__real(1e3 * a->calibration.rms_before), "rms_after_mm",
                                      kt__real(1e3 * a->calibration.rms_after), "frames",
                                      (json_int_t)a->calibration.frames, "iterations", a->calibration.iterations,
                                      "height", a->calibration.height, "converged", a->calibration.converged));
    json_object_set_new(root, "residual_rms_mm", rms);
    json_object_set_new(root, "residual_max_mm", mx);
    return kt_pipeline__write_json(path, root);
}

static kt_status kt__stage_actor(kt__run *r)
{
    const kt_project *p = r->p;
    char stamp_path[KT_PATH_MAX], side[KT_PATH_MAX], bvh[KT_PATH_MAX], msp[KT_PATH_MAX], fig[KT_PATH_MAX];
    kt__path(r, stamp_path, "stamps/actor.stamp");
    kt__path(r, side, "tracks");
    kt__path(r, bvh, "actor.bvh");
    kt__path(r, msp, "actor_markerset.json");
    kt__path(r, fig, "actor.json");
    kt_pipeline_stage_result *sr = kt__stage(r, "actor");
    kt_stamp st;
    kt_stamp_init(&st, "actor");
    kt_status s = kt_stamp_add_file(&st, "tracks", side);
    if (s == KT_OK)
        s = kt_stamp_add_file(&st, "markerset", r->markerset);
    kt_stamp_add_option(&st, "calibrate", "%d window %.17g %.17g frames %zu height %.17g axes %s", p->calibrate,
                        p->window_start, p->window_end, p->window_frames, p->actor_height,
                        p->axes ? p->axes : "kinetag");
    const char *outs[] = {bvh, msp, fig};
    if (s != KT_OK || kt__up_to_date(r, sr, &st, stamp_path, outs, 3)) {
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
        s = kt__done(r, sr, &st, stamp_path);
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
static kt_status kt__retarget_one(kt__run *r, size_t k, const char *glb, const char *fig)
{
    char bvh[KT_PATH_MAX], bdir[KT_PATH_MAX], rel[KT_PATH_MAX];
    kt__path(r, bvh, "actor.bvh");
    snprintf(rel, sizeof rel, "bvh/%s", r->names[k]);
    kt_status s = kt_pipeline_mkdirs(kt__path(r, bdir, rel));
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

static kt_status kt__characters(kt__run *r)
{
    for (size_t k = 0; k < r->p->character_count; ++k) {
        const char *c = r->p->characters[k];
        if (strncmp(c, "builtin:", 8) == 0) {
            snprintf(r->names[k], KT_PROJECT_NAME_MAX, "%s", c + 8);
            char rel[KT_PATH_MAX];
            snprintf(rel, sizeof rel, "characters/%s.glb", c + 8);
            kt__path(r, r->sources[k], rel);
            struct stat sb;
            if (stat(r->sources[k], &sb) != 0) {
                char d[KT_PATH_MAX];
                kt_status s = kt_pipeline_mkdirs(kt__path(r, d, "characters"));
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

static kt_status kt__stage_retarget(kt__run *r, size_t k)
{
    char stamp_path[KT_PATH_MAX], bvh[KT_PATH_MAX], glb[KT_PATH_MAX], out_bvh[KT_PATH_MAX], fig[KT_PATH_MAX],
        rel[KT_PATH_MAX];
    char label[48];
    snprintf(label, sizeof label, "retarget:%s", r->names[k]);
    snprintf(rel, sizeof rel, "stamps/retarget_%s.stamp", r->names[k]);
    kt__path(r, stamp_path, rel);
    kt__path(r, bvh, "actor.bvh");
    snprintf(rel, sizeof rel, "%s.glb", r->names[k]);
    kt__path(r, glb, rel);
    snprintf(rel, sizeof rel, "bvh/%s/%s.bvh", r->names[k], r->p->name);
    kt__path(r, out_bvh, rel);
    snprintf(rel, sizeof rel, "retarget_%s.json", r->names[k]);
    kt__path(r, fig, rel);
    kt_pipeline_stage_result *sr = kt__stage(r, label);
    kt_stamp st;
    kt_stamp_init(&st, label);
    kt_status s = kt_stamp_add_file(&st, "actor", bvh);
    if (s == KT_OK)
        s = kt_stamp_add_file(&st, "character", r->sources[k]);
    kt_stamp_add_option(&st, "contacts", "%d", r->p->contacts);
    kt_stamp_add_option(&st, "clip", "%s", r->p->name);
    const char *outs[] = {glb, out_bvh, fig};
    if (s == KT_OK && !kt__up_to_date(r, sr, &st, stamp_path, outs, 3)) {
        s = kt__retarget_one(r, k, glb, fig);
        if (s == KT_OK)
            s = kt__done(r, sr, &st, stamp_path);
    }
    kt_stamp_free(&st);
    return s;
}

/* ---- figures, summary and report -------------------------------------------------- */

static kt_status kt__figures(kt__run *r, kt_pipeline_figures *fg)
{
    char path[KT_PATH_MAX], rel[KT_PATH_MAX];
    memset(fg, 0, sizeof *fg);
    json_t *t = NULL, *a = NULL;
    kt_status s = kt_pipeline__read_json(kt__path(r, path, "track.json"), &t);
    if (s == KT_OK)
        s = kt_pipeline__read_json(kt__path(r, path, "actor.json"), &a);
    if (s == KT_OK) {
        fg->frames = (size_t)json_integer_value(json_object_get(a, "frames"));
        fg->frame_rate = kt__num(a, "frame_rate");
        fg->tracked_fraction = kt__num(t, "tracked_fraction");
        fg->marker_rms_mm = kt__num(a, "marker_rms_mm");
        fg->calibration_rms_mm = kt__num(json_object_get(a, "calibration"), "rms_after_mm");
    }
    json_decref(t);
    json_decref(a);
    fg->character_count = r->p->character_count;
    for (size_t k = 0; s == KT_OK && k < r->p->character_count; ++k) {
        snprintf(fg->character_names[k], KT_PROJECT_NAME_MAX, "%s", r->names[k]);
        snprintf(rel, sizeof rel, "retarget_%s.json", r->names[k]);
        json_t *rt = NULL;
        if ((s = kt_pipeline__read_json(kt__path(r, path, rel), &rt)) != KT_OK)
            break;
        fg->sliding_before_mm[k] = kt__num(json_object_get(rt, "before"), "sliding_max_mm");
        fg->sliding_after_mm[k] = kt__num(json_object_get(rt, "after"), "sliding_max_mm");
        fg->contacts[k] = (size_t)json_integer_value(json_object_get(rt, "contacts"));
        json_decref(rt);
    }
    return s;
}

static kt_status kt__summary(kt__run *r, const kt_pipeline_figures *fg)
{
    char path[KT_PATH_MAX];
    json_t *root = json_object(), *chars = json_array(), *stages = json_array();
    if (!root || !chars || !stages) {
        json_decref(root);
        json_decref(chars);
        json_decref(stages);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "summary: out of memory");
    }
    json_object_set_new(root, "take", json_string(r->p->name));
    json_object_set_new(root, "frames", json_integer((json_int_t)fg->frames));
    json_object_set_new(root, "frame_rate", kt__real(fg->frame_rate));
    json_object_set_new(root, "tracked_fraction", kt__real(fg->tracked_fraction));
    json_object_set_new(root, "marker_rms_mm", kt__real(fg->marker_rms_mm));
    json_object_set_new(root, "calibration_rms_mm", kt__real(fg->calibration_rms_mm));
    for (size_t k = 0; k < fg->character_count; ++k)
        json_array_append_new(chars, json_pack("{s:s, s:s, s:i, s:o, s:o}", "name", fg->character_names[k], "glb",
                                               "", "contacts", (json_int_t)fg->contacts[k], "sliding_before_mm",
                                               kt__real(fg->sliding_before_mm[k]), "sliding_after_mm",
                                               kt__real(fg->sliding_after_mm[k])));
    for (size_t k = 0; k < fg->character_count; ++k) {
        char g[KT_PATH_MAX];
        snprintf(g, sizeof g, "%s.glb", fg->character_names[k]);
        json_object_set_new(json_array_get(chars, k), "glb", json_string(g));
    }
    json_object_set_new(root, "characters", chars);
    for (size_t i = 0; i < r->res->stage_count; ++i)
        json_array_append_new(stages, json_pack("{s:s, s:s}", "stage", r->res->stages[i].name, "state",
                                                r->res->stages[i].state == KT_STAGE_RAN ? "ran" : "skipped"));
    json_object_set_new(root, "stages", stages);
    return kt_pipeline__write_json(kt__path(r, path, "summary.json"), root);
}

/* Per-frame array of numbers (null -> NaN) from key of o; NULL when absent. */
static double *kt__array(const json_t *o, const char *key, size_t n)
{
    const json_t *a = json_object_get(o, key);
    if (!json_is_array(a) || json_array_size(a) < n || n == 0)
        return NULL;
    double *v = malloc(n * sizeof *v);
    for (size_t i = 0; v && i < n; ++i) {
        const json_t *e = json_array_get(a, i);
        v[i] = json_is_number(e) ? json_number_value(e) : NAN;
    }
    return v;
}

static kt_status kt__stage_report(kt__run *r, const kt_pipeline_figures *fg)
{
    char stamp_path[KT_PATH_MAX], html[KT_PATH_MAX], path[KT_PATH_MAX], rel[KT_PATH_MAX];
    kt__path(r, stamp_path, "stamps/report.stamp");
    kt__path(r, html, "report.html");
    kt_pipeline_stage_result *sr = kt__stage(r, "report");
    kt_stamp st;
    kt_stamp_init(&st, "report");
    kt_status s = kt_stamp_add_file(&st, "track", kt__path(r, path, "track.json"));
    if (s == KT_OK)
        s = kt_stamp_add_file(&st, "actor", kt__path(r, path, "actor.json"));
    if (s == KT_OK)
        s = kt_stamp_add_file(&st, "actor_bvh", kt__path(r, path, "actor.bvh"));
    for (size_t k = 0; s == KT_OK && k < r->p->character_count; ++k) {
        snprintf(rel, sizeof rel, "%s.glb", r->names[k]);
        s = kt_stamp_add_file(&st, "glb", kt__path(r, path, rel));
        snprintf(rel, sizeof rel, "retarget_%s.json", r->names[k]);
        if (s == KT_OK)
            s = kt_stamp_add_file(&st, "retarget", kt__path(r, path, rel));
    }
    kt_stamp_add_option(&st, "assets", "%s", kt_report_assets_dir());
    kt_stamp_add_option(&st, "overlay", "%d synth %d", r->p->overlay, r->p->has_synth);
    const char *outs[] = {html};
    if (s != KT_OK || kt__up_to_date(r, sr, &st, stamp_path, outs, 1)) {
        kt_stamp_free(&st);
        return s;
    }
    json_t *tj = NULL, *aj = NULL;
    kt_motion *actor = NULL;
    kt_motion *targets[KT_PROJECT_MAX_CHARACTERS] = {0};
    kt_report_motion tm[KT_PROJECT_MAX_CHARACTERS];
    double *rms = NULL, *mx = NULL;
    uint8_t *vis = NULL;
    int *ids = NULL;
    char lines[24][160];
    kt_report_line summary[24];
    kt_pipeline__feet feet;
    memset(&feet, 0, sizeof feet);
    char thumb_paths[8][KT_PATH_MAX], thumb_caps[8][64];
    kt_report_thumbnail thumbs[8];
    size_t nthumb = 0;
    size_t nl = 0, nt = 0, tags = 0;
    s = kt_pipeline__read_json(kt__path(r, path, "track.json"), &tj);
    if (s == KT_OK)
        s = kt_pipeline__read_json(kt__path(r, path, "actor.json"), &aj);
    if (s == KT_OK)
        s = kt_bvh_read(kt__path(r, path, "actor.bvh"), NULL, &actor);
    if (s == KT_OK) {
        size_t F = actor->frame_count;
        rms = kt__array(aj, "residual_rms_mm", F);
        mx = kt__array(aj, "residual_max_mm", F);
        const json_t *va = json_object_get(tj, "visibility"), *ta = json_object_get(tj, "tags");
        tags = json_array_size(va);
        if (tags && tags == json_array_size(ta) && (vis = calloc(tags * F, 1)) && (ids = calloc(tags, sizeof *ids))) {
            for (size_t t = 0; t < tags; ++t) {
                const json_t *row = json_array_get(va, t);
                ids[t] = (int)json_integer_value(json_object_get(json_array_get(ta, t), "id"));
                for (size_t k = 0; k < F && k < json_array_size(row); ++k)
                    vis[t * F + k] = (uint8_t)json_integer_value(json_array_get(row, k));
            }
        } else {
            tags = 0;
        }
        for (size_t k = 0; k < r->p->character_count; ++k) {
            snprintf(rel, sizeof rel, "bvh/%s/%s.bvh", r->names[k], r->p->name);
            if (kt_bvh_read(kt__path(r, path, rel), NULL, &targets[k]) == KT_OK) {
                tm[nt].name = r->names[k];
                tm[nt].motion = targets[k];
                tm[nt].map = NULL;
                ++nt;
            }
        }
#define KT__LINE(K, ...)                                                 \
    do {                                                                   \
        snprintf(lines[nl], sizeof lines[nl], __VA_ARGS__);                \
        summary[nl].key = K;                                               \
        summary[nl].value = lines[nl];                                     \
        ++nl;                                                              \
    } while (0)
        KT__LINE("take", "%s", r->p->name);
        KT__LINE("frames", "%zu at %g Hz", fg->frames, fg->frame_rate);
        KT__LINE("cameras", "%zu", r->camera_count);
        KT__LINE("tag-frames tracked", "%.1f %%", 100.0 * fg->tracked_fraction);
        KT__LINE("actor marker RMS", "%.1f mm", fg->marker_rms_mm);
        if (isfinite(fg->calibration_rms_mm))
            KT__LINE("calibration RMS", "%.1f mm", fg->calibration_rms_mm);
        for (size_t k = 0; k < fg->character_count && nl < 20; ++k)
            KT__LINE(fg->character_names[k], "foot sliding %.1f -> %.1f mm, %zu contacts", fg->sliding_before_mm[k],
                     fg->sliding_after_mm[k], fg->contacts[k]);
        kt_pipeline_accuracy acc;
        if (r->p->has_synth && kt_pipeline_accuracy_measure(r->dir, &acc) == KT_OK) {
            KT__LINE("vs truth: tag position error", "%.1f mm mean, %.1f mm p95", acc.tag_error_mm,
                     acc.tag_error_p95_mm);
            KT__LINE("vs truth: joint angles RMS", "%.2f deg tagged bones (%.2f deg without twist; %.2f deg all "
                     "joints; worst %s %.1f deg)", acc.joint_rms_deg, acc.joint_swing_rms_deg, acc.joint_all_rms_deg,
                     acc.worst_joint, acc.worst_joint_rms_deg);
            KT__LINE("vs truth: hands and feet", "%.2f cm mean, %.2f cm max", acc.effector_mean_cm,
                     acc.effector_max_cm);
        }
        /* Foot traces of the first character; a failure leaves the section out. */
        char abvh[KT_PATH_MAX], tbvh[KT_PATH_MAX];
        snprintf(rel, sizeof rel, "bvh/%s/%s.bvh", r->names[0], r->p->name);
        if (kt_pipeline__report_feet(kt__path(r, abvh, "actor.bvh"), r->sources[0], kt__path(r, tbvh, rel),
                                     &feet) != KT_OK)
            KT_LOG_WARN("report: no foot traces: %s", kt_status_detail());
        /* Thumbnails: two frames of each of the first four overlay videos. */
        for (size_t c = 0; r->p->overlay && c < r->camera_count && c < 4; ++c) {
            char vid[KT_PATH_MAX], prefix[KT_PATH_MAX], d[KT_PATH_MAX];
            snprintf(rel, sizeof rel, "overlay/cam%zu_overlay.avi", c);
            kt__path(r, vid, rel);
            snprintf(rel, sizeof rel, "thumbnails/cam%zu_", c);
            kt__path(r, prefix, rel);
            size_t got = 0;
            if (kt_pipeline_mkdirs(kt__path(r, d, "thumbnails")) != KT_OK ||
                kt_pipeline__grab_thumbnails(vid, prefix, 2, &got) != KT_OK)
                KT_LOG_WARN("report: no thumbnails of camera %zu: %s", c, kt_status_detail());
            for (size_t i = 0; i < got && nthumb < 8; ++i, ++nthumb) {
                if (snprintf(thumb_paths[nthumb], KT_PATH_MAX, "%s%zu.png", prefix, i) >= KT_PATH_MAX) {
                    KT_LOG_WARN("report: thumbnail path of camera %zu is too long", c);
                    break;
                }
                snprintf(thumb_caps[nthumb], sizeof thumb_caps[nthumb], "camera %zu, overlay frame %zu of 2", c, i + 1);
                thumbs[nthumb].path = thumb_paths[nthumb];
                thumbs[nthumb].caption = thumb_caps[nthumb];
            }
        }
#undef KT__LINE
        char glb[KT_PATH_MAX];
        snprintf(rel, sizeof rel, "%s.glb", r->names[0]);
        kt__path(r, glb, rel);
        kt_report rp;
        memset(&rp, 0, sizeof rp);
        rp.title = "kinetag run";
        rp.subtitle = r->p->name;
        rp.frame_rate = actor->frame_rate;
        rp.frame_count = F;
        rp.residual_rms_mm = rms;
        rp.residual_max_mm = mx;
        rp.visibility = tags ? vis : NULL;
        rp.tag_count = tags;
        rp.tag_ids = tags ? ids : NULL;
        rp.camera_count = r->camera_count;
        rp.source.name = "actor";
        rp.source.motion = actor;
        rp.targets = tm;
        rp.target_count = nt;
        rp.summary = summary;
        rp.summary_count = nl;
        rp.feet = feet.count ? feet.feet : NULL;
        rp.foot_count = feet.count;
        rp.thumbnails = nthumb ? thumbs : NULL;
        rp.thumbnail_count = nthumb;
        rp.glb_path = glb;
        rp.clip_name = r->p->name;
        s = kt_report_write(&rp, html);
        if (s == KT_ERR_NOT_FOUND) {
            /* three.js is not installed (scripts/setup.sh): the page without the 3D viewer. */
            KT_LOG_WARN("report: %s; writing the report without the 3D viewer", kt_status_detail());
            rp.glb_path = NULL;
            rp.source.motion = NULL;
            s = kt_report_write(&rp, html);
        }
    }
    if (s == KT_OK)
        s = kt__done(r, sr, &st, stamp_path);
    kt_pipeline__feet_release(&feet);
    for (size_t k = 0; k < KT_PROJECT_MAX_CHARACTERS; ++k)
        kt_motion_destroy(targets[k]);
    kt_motion_destroy(actor);
    free(rms);
    free(mx);
    free(vis);
    free(ids);
    json_decref(tj);
    json_decref(aj);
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
    kt__run *r = calloc(1, sizeof *r);
    if (!r)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "run: out of memory");
    r->p = p;
    r->dir = out_dir;
    r->force = o && o->force;
    r->res = res;
    double t0 = kt__now();
    char buf[KT_PATH_MAX];
    kt_status s = kt_pipeline_mkdirs(out_dir);
    if (s == KT_OK)
        s = kt_pipeline_mkdirs(kt__path(r, buf, "stamps"));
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
        s = kt__figures(r, &fg);
    if (s == KT_OK && p->report && !(o && o->no_report) && (failed = "report", 1))
        s = kt__stage_report(r, &fg);
    if (s == KT_OK)
        s = kt__summary(r, &fg);
    if (s != KT_OK) {
        char detail[1024];
        snprintf(detail, sizeof detail, "%s", kt_status_detail());
        kt_fail(s, "%s: %s", failed, detail);
    }
    res->figures = fg;
    res->seconds = kt__now() - t0;
    free(r);
    return s;
}

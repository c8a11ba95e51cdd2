/* cli/pipeline_outputs.c: the run's outputs after its stages (cli/pipeline_internal.h): the
 * figures gathered from the stages' JSON into kt_pipeline_figures, summary.json, and the report
 * stage (report.html through cli/report.h). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/pipeline.h"
#include "cli/pipeline_internal.h"
#include "cli/pipeline_report.h"
#include "cli/report.h"
#include "core/log.h"
#include "datasets/bvh.h"

static double kt__num(const json_t *o, const char *key)
{
    const json_t *v = json_object_get(o, key);
    return json_is_number(v) ? json_number_value(v) : NAN;
}

kt_status kt_pipeline__read_figures(kt_pipeline__run *r, kt_pipeline_figures *fg)
{
    char path[KT_PATH_MAX], rel[KT_PATH_MAX];
    memset(fg, 0, sizeof *fg);
    json_t *t = NULL, *a = NULL;
    kt_status s = kt_pipeline__read_json(kt_pipeline__path(r, path, "track.json"), &t);
    if (s == KT_OK)
        s = kt_pipeline__read_json(kt_pipeline__path(r, path, "actor.json"), &a);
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
        if ((s = kt_pipeline__read_json(kt_pipeline__path(r, path, rel), &rt)) != KT_OK)
            break;
        fg->sliding_before_mm[k] = kt__num(json_object_get(rt, "before"), "sliding_max_mm");
        fg->sliding_after_mm[k] = kt__num(json_object_get(rt, "after"), "sliding_max_mm");
        fg->contacts[k] = (size_t)json_integer_value(json_object_get(rt, "contacts"));
        json_decref(rt);
    }
    return s;
}

kt_status kt_pipeline__summary(kt_pipeline__run *r, const kt_pipeline_figures *fg)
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
    json_object_set_new(root, "frame_rate", kt_pipeline__real(fg->frame_rate));
    json_object_set_new(root, "tracked_fraction", kt_pipeline__real(fg->tracked_fraction));
    json_object_set_new(root, "marker_rms_mm", kt_pipeline__real(fg->marker_rms_mm));
    json_object_set_new(root, "calibration_rms_mm", kt_pipeline__real(fg->calibration_rms_mm));
    for (size_t k = 0; k < fg->character_count; ++k)
        json_array_append_new(chars, json_pack("{s:s, s:s, s:i, s:o, s:o}", "name", fg->character_names[k], "glb",
                                               "", "contacts", (json_int_t)fg->contacts[k], "sliding_before_mm",
                                               kt_pipeline__real(fg->sliding_before_mm[k]), "sliding_after_mm",
                                               kt_pipeline__real(fg->sliding_after_mm[k])));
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
    return kt_pipeline__write_json(kt_pipeline__path(r, path, "summary.json"), root);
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

kt_status kt_pipeline__stage_report(kt_pipeline__run *r, const kt_pipeline_figures *fg)
{
    char stamp_path[KT_PATH_MAX], html[KT_PATH_MAX], path[KT_PATH_MAX], rel[KT_PATH_MAX];
    kt_pipeline__path(r, stamp_path, "stamps/report.stamp");
    kt_pipeline__path(r, html, "report.html");
    kt_pipeline_stage_result *sr = kt_pipeline__stage(r, "report");
    kt_stamp st;
    kt_stamp_init(&st, "report");
    kt_status s = kt_stamp_add_file(&st, "track", kt_pipeline__path(r, path, "track.json"));
    if (s == KT_OK)
        s = kt_stamp_add_file(&st, "actor", kt_pipeline__path(r, path, "actor.json"));
    if (s == KT_OK)
        s = kt_stamp_add_file(&st, "actor_bvh", kt_pipeline__path(r, path, "actor.bvh"));
    for (size_t k = 0; s == KT_OK && k < r->p->character_count; ++k) {
        snprintf(rel, sizeof rel, "%s.glb", r->names[k]);
        s = kt_stamp_add_file(&st, "glb", kt_pipeline__path(r, path, rel));
        snprintf(rel, sizeof rel, "retarget_%s.json", r->names[k]);
        if (s == KT_OK)
            s = kt_stamp_add_file(&st, "retarget", kt_pipeline__path(r, path, rel));
    }
    kt_stamp_add_option(&st, "assets", "%s", kt_report_assets_dir());
    kt_stamp_add_option(&st, "overlay", "%d synth %d", r->p->overlay, r->p->has_synth);
    const char *outs[] = {html};
    if (s != KT_OK || kt_pipeline__up_to_date(r, sr, &st, stamp_path, outs, 1)) {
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
    s = kt_pipeline__read_json(kt_pipeline__path(r, path, "track.json"), &tj);
    if (s == KT_OK)
        s = kt_pipeline__read_json(kt_pipeline__path(r, path, "actor.json"), &aj);
    if (s == KT_OK)
        s = kt_bvh_read(kt_pipeline__path(r, path, "actor.bvh"), NULL, &actor);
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
            if (kt_bvh_read(kt_pipeline__path(r, path, rel), NULL, &targets[k]) == KT_OK) {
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
        if (kt_pipeline__report_feet(kt_pipeline__path(r, abvh, "actor.bvh"), r->sources[0],
                                     kt_pipeline__path(r, tbvh, rel), &feet) != KT_OK)
            KT_LOG_WARN("report: no foot traces: %s", kt_status_detail());
        /* Thumbnails: two frames of each of the first four overlay videos. */
        for (size_t c = 0; r->p->overlay && c < r->camera_count && c < 4; ++c) {
            char vid[KT_PATH_MAX], prefix[KT_PATH_MAX], d[KT_PATH_MAX];
            snprintf(rel, sizeof rel, "overlay/cam%zu_overlay.avi", c);
            kt_pipeline__path(r, vid, rel);
            snprintf(rel, sizeof rel, "thumbnails/cam%zu_", c);
            kt_pipeline__path(r, prefix, rel);
            size_t got = 0;
            if (kt_pipeline_mkdirs(kt_pipeline__path(r, d, "thumbnails")) != KT_OK ||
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
        kt_pipeline__path(r, glb, rel);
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
        s = kt_pipeline__done(r, sr, &st, stamp_path);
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

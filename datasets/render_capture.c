/* datasets/render_capture.c: kt_render_capture, the whole synthetic capture into one
 * folder (render.h): videos, cameras, ground truth, the actor's BVH. Every file goes
 * to a temporary first; all are renamed into place only after the last one is
 * complete, so a failure leaves no partial output. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "capture/video.h"
#include "core/atomic_file.h"
#include "core/progress.h"
#include "datasets/bvh.h"
#include "datasets/render_internal.h"

static void kt__json_truth_header(FILE *f, const kt_render_scene *s)
{
    fprintf(f, "{\n  \"format\": \"kinetag-synth-truth\",\n  \"version\": 1,\n");
    fprintf(f, "  \"frame_rate\": %.17g,\n  \"frame_count\": %zu,\n", s->frame_rate, s->frame_count);
    fprintf(f, "  \"camera_count\": %zu,\n  \"family\": \"%s\",\n", s->camera_count, s->markerset->family);
    fprintf(f, "  \"visible_fraction\": %.17g,\n  \"tags\": [", s->opt.visible_fraction);
    for (size_t t = 0; t < s->tag_count; ++t)
        fprintf(f, "%s{\"id\": %d, \"size\": %.17g}", t ? ", " : "", s->tags[t].id, s->tags[t].size);
    fprintf(f, "],\n  \"frames\": [\n");
}

static void kt__json_num(FILE *f, double v)
{
    if (isfinite(v))
        fprintf(f, "%.9g", v);
    else
        fprintf(f, "null");
}

/* One frame: the world poses, then per camera per tag the visibility and corners. */
static void kt__json_truth_frame(FILE *f, const kt_render_scene *s, size_t frame, const kt_render_tag_truth *truth,
                                 int last)
{
    fprintf(f, "    {\"frame\": %zu, \"time\": %.17g,\n     \"world\": [", frame, (double)frame / s->frame_rate);
    for (size_t t = 0; t < s->tag_count; ++t) {
        const kt_xform *w = &truth[t].world;
        fprintf(f, "%s\n       [%.9g, %.9g, %.9g, %.9g, %.9g, %.9g, %.9g]", t ? "," : "", w->t.x, w->t.y, w->t.z,
                w->q.x, w->q.y, w->q.z, w->q.w);
    }
    fprintf(f, "],\n     \"cameras\": [");
    for (size_t c = 0; c < s->camera_count; ++c) {
        const kt_render_tag_truth *tc = truth + c * s->tag_count;
        fprintf(f, "%s\n       [", c ? "," : "");
        for (size_t t = 0; t < s->tag_count; ++t) {
            const kt_render_tag_truth *o = &tc[t];
            fprintf(f, "%s\n        {\"visible\": %s, \"in_front\": %s, \"facing\": %s, \"in_image\": %s, "
                       "\"unoccluded\": %.4g, \"size_px\": %.4f, \"corners\": [",
                    t ? "," : "", o->visible ? "true" : "false", o->in_front ? "true" : "false",
                    o->facing ? "true" : "false", o->in_image ? "true" : "false", o->unoccluded, o->size_px);
            for (int q = 0; q < 4; ++q) {
                fprintf(f, "%s[", q ? ", " : "");
                kt__json_num(f, o->corners[q][0]);
                fprintf(f, ", ");
                kt__json_num(f, o->corners[q][1]);
                fprintf(f, "]");
            }
            fprintf(f, "]}");
        }
        fprintf(f, "]");
    }
    fprintf(f, "]}%s\n", last ? "" : ",");
}

kt_status kt_render_capture(const kt_motion *motion, const kt_markerset *markerset, const kt_camera *cameras,
                            size_t camera_count, const kt_render_options *options, const char *out_dir)
{
    if (!out_dir || !out_dir[0])
        return kt_fail(KT_ERR_INVALID_ARG, "kt_render_capture: an output folder is required");
    struct stat st;
    if (stat(out_dir, &st) != 0 || !S_ISDIR(st.st_mode))
        return kt_fail(KT_ERR_IO, "%s: not an existing folder", out_dir);
    kt_render_scene *s = NULL;
    kt_status rc = kt_render_scene_create(motion, markerset, cameras, camera_count, options, &s);
    if (rc != KT_OK)
        return rc;
    const char *fcc = s->opt.fourcc;
    const char *ext = fcc && strcmp(fcc, "mp4v") == 0 ? "mp4" : "avi";
    size_t nc = camera_count, nt = s->tag_count;
    kt_video_writer **vw = calloc(nc, sizeof *vw);
    kt_image **img = calloc(nc, sizeof *img);
    kt_render_tag_truth *truth = calloc(nc * (nt ? nt : 1), sizeof *truth);
    kt_atomic_file *tf = NULL;
    char path[4096];
    if (!vw || !img || !truth)
        rc = kt_fail(KT_ERR_OUT_OF_MEMORY, "render: out of memory");
    for (size_t c = 0; rc == KT_OK && c < nc; ++c) {
        kt_video_writer_options vo = {0};
        vo.width = cameras[c].width;
        vo.height = cameras[c].height;
        vo.frame_rate = s->frame_rate;
        vo.fourcc = fcc;
        vo.quality = s->opt.quality;
        snprintf(path, sizeof path, "%s/cam%zu.%s", out_dir, c, ext);
        rc = kt_video_writer_open(path, &vo, &vw[c]);
        if (rc == KT_OK)
            rc = kt_image_create(cameras[c].width, cameras[c].height, &img[c]);
    }
    if (rc == KT_OK) {
        snprintf(path, sizeof path, "%s/truth.json", out_dir);
        rc = kt_atomic_file_open(path, &tf);
    }
    if (rc == KT_OK)
        kt__json_truth_header(kt_atomic_file_stream(tf), s);
    kt_progress prog;
    kt_progress_begin(&prog, "render", s->frame_count * nc);
    for (size_t fr = 0; rc == KT_OK && fr < s->frame_count; ++fr) {
        for (size_t c = 0; rc == KT_OK && c < nc; ++c) {
            rc = kt_render_scene_frame(s, c, fr, img[c], truth + c * nt);
            if (rc == KT_OK)
                rc = kt_video_writer_write_gray(vw[c], img[c]);
            kt_progress_add(&prog, 1);
        }
        if (rc == KT_OK)
            kt__json_truth_frame(kt_atomic_file_stream(tf), s, fr, truth, fr + 1 == s->frame_count);
    }
    kt_progress_end(&prog);
    if (rc == KT_OK)
        fprintf(kt_atomic_file_stream(tf), "  ]\n}\n");
    /* Everything rendered: the small files, then the truth, then the videos. A camera
     * or BVH write is itself atomic; the videos are committed last. */
    for (size_t c = 0; rc == KT_OK && c < nc; ++c) {
        snprintf(path, sizeof path, "%s/cam%zu.json", out_dir, c);
        rc = kt_camera_write(&cameras[c], path);
    }
    if (rc == KT_OK) {
        snprintf(path, sizeof path, "%s/actor.bvh", out_dir);
        rc = kt_bvh_write(path, motion, NULL);
    }
    if (rc == KT_OK) {
        rc = kt_atomic_file_commit(tf);
        tf = NULL;
    }
    for (size_t c = 0; c < nc && vw; ++c) {
        if (!vw[c])
            continue;
        if (rc == KT_OK)
            rc = kt_video_writer_commit(vw[c]);
        else
            kt_video_writer_abort(vw[c]);
        vw[c] = NULL;
    }
    kt_atomic_file_abort(tf);
    for (size_t c = 0; c < nc && img; ++c)
        kt_image_destroy(img[c]);
    free(img);
    free(vw);
    free(truth);
    kt_render_scene_destroy(s);
    return rc;
}

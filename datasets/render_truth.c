/* datasets/render_truth.c: per camera and frame, each tag's projected corners and its
 * visibility (render.h, kt_render_tag_truth).
 *
 * Occlusion is measured on a KT__OCC_GRID x KT__OCC_GRID grid of points over the black
 * square: a point is hidden when the ray to it meets a capsule or another front-facing
 * tag more than KT_RENDER_TAG_DEPTH_BIAS in front of it, the same rule the image uses.
 */
#include <math.h>

#include "datasets/render_internal.h"
#include "solver/fk.h"

#define KT__OCC_GRID 8

void kt__render_truth(const kt_render_scene *s, kt__render_scratch *w, size_t camera, const kt_xform *world,
                      kt_render_tag_truth *truth)
{
    const kt_camera *cam = &s->cameras[camera];
    kt__prim *prims = w->prims; /* reuse sub-frame 0's slot: the frame time's geometry */
    kt__render_prims(s, cam, world, prims);
    for (size_t t = 0; t < s->tag_count; ++t) {
        const kt__tag_def *def = &s->tags[t];
        kt_render_tag_truth *o = &truth[t];
        const kt__prim *p = &prims[s->capsule_count + t];
        o->id = def->id;
        o->world = kt_xform_mul(world[def->joint], def->pose);
        kt_vec3 corners[4];
        kt_markerset_tag_corners(def->size, corners);
        o->in_front = 1;
        o->in_image = 1;
        for (int c = 0; c < 4; ++c) {
            kt_vec3 w = kt_xform_point(o->world, corners[c]);
            double px[2];
            if (!kt_camera_project(cam, w, px, NULL)) {
                o->in_front = 0;
                o->in_image = 0;
                o->corners[c][0] = o->corners[c][1] = NAN;
                continue;
            }
            o->corners[c][0] = px[0];
            o->corners[c][1] = px[1];
            if (!(px[0] >= -0.5 && px[0] <= cam->width - 0.5 && px[1] >= -0.5 && px[1] <= cam->height - 0.5))
                o->in_image = 0;
        }
        o->facing = p->facing;
        o->size_px = 0.0;
        if (o->in_front) {
            double area = 0.0;
            for (int c = 0; c < 4; ++c) {
                int n = (c + 1) % 4;
                area += o->corners[c][0] * o->corners[n][1] - o->corners[n][0] * o->corners[c][1];
            }
            o->size_px = sqrt(fabs(area) * 0.5);
        }
        /* Unoccluded fraction over the black square. */
        int clear = 0;
        double h = def->size * 0.5;
        for (int gy = 0; gy < KT__OCC_GRID; ++gy)
            for (int gx = 0; gx < KT__OCC_GRID; ++gx) {
                double u = -h + (gx + 0.5) * def->size / KT__OCC_GRID, v = -h + (gy + 0.5) * def->size / KT__OCC_GRID;
                kt_vec3 q = kt_vec3_add(p->a, kt_vec3_add(kt_vec3_scale(p->x, u), kt_vec3_scale(p->y, v)));
                if (!(q.z > 1e-6))
                    continue;
                kt_vec3 d = kt_vec3_scale(q, 1.0 / q.z); /* ray parameter t = depth z */
                double limit = q.z - KT_RENDER_TAG_DEPTH_BIAS;
                int hidden = 0;
                for (size_t c = 0; c < s->capsule_count && !hidden; ++c) {
                    double tc = kt__ray_capsule(d, prims[c].a, prims[c].b, prims[c].r);
                    hidden = tc > 0.0 && tc < limit;
                }
                for (size_t k = 0; k < s->tag_count && !hidden; ++k) {
                    const kt__prim *pk = &prims[s->capsule_count + k];
                    double al = 0.0, tk;
                    if (k == t || !pk->facing)
                        continue;
                    tk = kt__ray_tag(&s->tags[k], pk, d, &al);
                    hidden = tk > 0.0 && tk < q.z - 1e-4;
                }
                clear += !hidden;
            }
        o->unoccluded = o->in_front ? (double)clear / (KT__OCC_GRID * KT__OCC_GRID) : 0.0;
        o->visible = o->in_front && o->facing && o->in_image && o->unoccluded >= s->opt.visible_fraction;
    }
}

kt_status kt_render_scene_truth(kt_render_scene *s, size_t camera, size_t frame, kt_render_tag_truth *truth)
{
    if (!s || !truth || camera >= s->camera_count || frame >= s->frame_count)
        return kt_fail(KT_ERR_INVALID_ARG, "render truth: camera %zu / frame %zu out of range", camera, frame);
    kt__render_scratch *w = &s->scratch;
    kt_motion_sample(s->motion, (double)frame / s->frame_rate, w->pose);
    kt_fk_run(s->motion->skel, w->pose, w->world_truth);
    kt__render_truth(s, w, camera, w->world_truth, truth);
    return KT_OK;
}

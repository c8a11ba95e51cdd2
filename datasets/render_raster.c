/* datasets/render_raster.c: ray casting one camera's frame (render.h, "Method"). */
#include <math.h>
#include <string.h>

#include "datasets/render_internal.h"
#include "solver/fk.h"
#include "solver/motion.h"
#include "solver/random.h"

/* Capsule = swept sphere; the infinite cylinder about the axis first, then the end
 * spheres when the cylinder hit falls outside the segment. With P(t) = -a + t d
 * relative to a and s = P.ba, |P|^2 - s^2/|ba|^2 = r^2 is the quadratic
 * A t^2 + 2 B t + C = 0 below. */
double kt__ray_capsule(kt_vec3 d, kt_vec3 a, kt_vec3 b, double r)
{
    kt_vec3 ba = kt_vec3_sub(b, a), oa = kt_vec3_neg(a);
    double baba = kt_vec3_dot(ba, ba), bard = kt_vec3_dot(ba, d), baoa = kt_vec3_dot(ba, oa);
    double rdoa = kt_vec3_dot(d, oa), oaoa = kt_vec3_dot(oa, oa), dd = kt_vec3_dot(d, d);
    double A = baba * dd - bard * bard, B = baba * rdoa - baoa * bard, C = baba * oaoa - baoa * baoa - r * r * baba;
    double h = B * B - A * C;
    if (h < 0.0)
        return -1.0;
    /* A ~ 0: the ray runs along the axis; only the end spheres can be hit first. */
    double y = -1.0;
    if (A > 1e-300) {
        double t = (-B - sqrt(h)) / A;
        y = baoa + t * bard;
        if (y > 0.0 && y < baba)
            return t > 0.0 ? t : -1.0;
    } else {
        y = bard > 0.0 ? -1.0 : baba + 1.0;
    }
    kt_vec3 oc = y <= 0.0 ? oa : kt_vec3_neg(b);
    double b2 = kt_vec3_dot(d, oc), c2 = kt_vec3_dot(oc, oc) - r * r, h2 = b2 * b2 - dd * c2;
    if (h2 <= 0.0)
        return -1.0;
    double t = (-b2 - sqrt(h2)) / dd;
    return t > 0.0 ? t : -1.0;
}

double kt__ray_tag(const kt__tag_def *def, const kt__prim *p, kt_vec3 d, double *albedo)
{
    double nd = kt_vec3_dot(p->n, d);
    if (!(nd < 0.0))
        return -1.0; /* back side or edge-on */
    double t = kt_vec3_dot(p->n, p->a) / nd;
    if (!(t > 0.0))
        return -1.0;
    kt_vec3 q = kt_vec3_sub(kt_vec3_scale(d, t), p->a);
    double u = kt_vec3_dot(q, p->x) + def->half, v = def->half - kt_vec3_dot(q, p->y);
    if (!(u >= 0.0 && v >= 0.0 && u < 2.0 * def->half && v < 2.0 * def->half))
        return -1.0;
    int col = (int)(u / def->cell), row = (int)(v / def->cell);
    if (col >= def->width)
        col = def->width - 1;
    if (row >= def->width)
        row = def->width - 1;
    *albedo = def->cells[row * def->width + col] ? KT__TAG_WHITE : KT__TAG_BLACK;
    return t;
}

void kt__render_prims(const kt_render_scene *s, const kt_camera *cam, const kt_xform *world, kt__prim *prims)
{
    const kt_skeleton *skel = s->motion->skel;
    for (size_t c = 0; c < s->capsule_count; ++c) {
        kt_vec3 a, b;
        kt__render_capsule_ends(skel, &s->capsules[c], world, &a, &b);
        prims[c].a = kt_camera_to_camera(cam, a);
        prims[c].b = kt_camera_to_camera(cam, b);
        prims[c].r = s->capsules[c].radius;
    }
    kt_quat qc = kt_quat_conj(cam->world_from_camera.q);
    for (size_t t = 0; t < s->tag_count; ++t) {
        const kt__tag_def *def = &s->tags[t];
        kt_xform w = kt_xform_mul(world[def->joint], def->pose);
        kt__prim *p = &prims[s->capsule_count + t];
        p->a = kt_camera_to_camera(cam, w.t);
        kt_quat q = kt_quat_mul(qc, w.q);
        p->x = kt_quat_rotate(q, kt_vec3_make(1, 0, 0));
        p->y = kt_quat_rotate(q, kt_vec3_make(0, 1, 0));
        p->n = kt_quat_rotate(q, kt_vec3_make(0, 0, 1));
        p->facing = kt_vec3_dot(p->n, p->a) < 0.0;
        p->r = def->half;
    }
}

/* Bounding box in normalised coordinates of the camera-frame box lo..hi: x/z and y/z
 * are monotonic in each coordinate for z > 0, so the corners bound them. Boxes reaching
 * behind the camera cover everything. */
static kt__box kt__box_of(kt_vec3 lo, kt_vec3 hi)
{
    kt__box b = {INFINITY, INFINITY, -INFINITY, -INFINITY};
    if (hi.z <= 1e-6)
        return b; /* wholly behind: empty */
    if (lo.z <= 1e-6)
        return (kt__box){-INFINITY, -INFINITY, INFINITY, INFINITY};
    for (int i = 0; i < 8; ++i) {
        double x = (i & 1) ? hi.x : lo.x, y = (i & 2) ? hi.y : lo.y, z = (i & 4) ? hi.z : lo.z;
        b.x0 = fmin(b.x0, x / z);
        b.x1 = fmax(b.x1, x / z);
        b.y0 = fmin(b.y0, y / z);
        b.y1 = fmax(b.y1, y / z);
    }
    return b;
}

static kt_vec3 kt__vmin(kt_vec3 a, kt_vec3 b) { return kt_vec3_make(fmin(a.x, b.x), fmin(a.y, b.y), fmin(a.z, b.z)); }
static kt_vec3 kt__vmax(kt_vec3 a, kt_vec3 b) { return kt_vec3_make(fmax(a.x, b.x), fmax(a.y, b.y), fmax(a.z, b.z)); }

static kt__box kt__prim_box(const kt_render_scene *s, size_t i, const kt__prim *p)
{
    kt_vec3 lo, hi;
    if (i < s->capsule_count) {
        kt_vec3 r = kt_vec3_make(p->r, p->r, p->r);
        lo = kt_vec3_sub(kt__vmin(p->a, p->b), r);
        hi = kt_vec3_add(kt__vmax(p->a, p->b), r);
    } else {
        if (!p->facing)
            return (kt__box){INFINITY, INFINITY, -INFINITY, -INFINITY};
        kt_vec3 ex = kt_vec3_scale(p->x, p->r), ey = kt_vec3_scale(p->y, p->r);
        lo = hi = kt_vec3_add(p->a, kt_vec3_add(ex, ey));
        for (int k = 1; k < 4; ++k) {
            kt_vec3 c = kt_vec3_add(p->a, kt_vec3_add(kt_vec3_scale(ex, (k & 1) ? -1 : 1),
                                                      kt_vec3_scale(ey, (k & 2) ? -1 : 1)));
            lo = kt__vmin(lo, c);
            hi = kt__vmax(hi, c);
        }
    }
    return kt__box_of(lo, hi);
}

static void kt__box_union(kt__box *a, kt__box b)
{
    a->x0 = fmin(a->x0, b.x0);
    a->y0 = fmin(a->y0, b.y0);
    a->x1 = fmax(a->x1, b.x1);
    a->y1 = fmax(a->y1, b.y1);
}

/* The gray value (0..255, before noise) of one sample ray d at sub-frame k. */
static double kt__shade(const kt_render_scene *s, const kt__prim *prims, const uint32_t *list, uint32_t count,
                        kt_vec3 d, kt_vec3 light_cam, double background, int *hit)
{
    double tb = INFINITY, tt = INFINITY, tag_albedo = 0.0;
    int body = -1, tag = -1;
    for (uint32_t k = 0; k < count; ++k) {
        uint32_t i = list[k];
        const kt__prim *p = &prims[i];
        if (i < s->capsule_count) {
            double t = kt__ray_capsule(d, p->a, p->b, p->r);
            if (t > 0.0 && t < tb) {
                tb = t;
                body = (int)i;
            }
        } else if (p->facing) {
            double al = 0.0, t = kt__ray_tag(&s->tags[i - s->capsule_count], p, d, &al);
            if (t > 0.0 && t < tt) {
                tt = t;
                tag = (int)i;
                tag_albedo = al;
            }
        }
    }
    *hit = body >= 0 || tag >= 0;
    if (tag >= 0 && tt <= tb + KT_RENDER_TAG_DEPTH_BIAS) {
        double l = kt_vec3_dot(prims[tag].n, light_cam);
        return 255.0 * tag_albedo * (s->opt.ambient + s->opt.light * (l > 0 ? l : 0));
    }
    if (body >= 0) {
        const kt__prim *p = &prims[body];
        kt_vec3 x = kt_vec3_scale(d, tb), ba = kt_vec3_sub(p->b, p->a);
        double l2 = kt_vec3_norm2(ba), u = l2 > 0 ? kt_vec3_dot(kt_vec3_sub(x, p->a), ba) / l2 : 0.0;
        u = u < 0 ? 0 : (u > 1 ? 1 : u);
        kt_vec3 n = kt_vec3_scale(kt_vec3_sub(x, kt_vec3_madd(p->a, ba, u)), 1.0 / p->r);
        double l = kt_vec3_dot(n, light_cam);
        return 255.0 * s->opt.body_albedo * (s->opt.ambient + s->opt.light * (l > 0 ? l : 0));
    }
    return background;
}

/* A seed mixing the scene seed with the camera and frame, so each frame's noise is
 * independent of render order. */
uint64_t kt__render_frame_seed(uint64_t seed, uint64_t camera, uint64_t frame)
{
    kt_rng r = kt_rng_make(seed ^ 0x6b74616721ull);
    uint64_t a = kt_rng_next(&r) ^ (camera * 0x9E3779B97F4A7C15ull);
    r = kt_rng_make(a);
    return kt_rng_next(&r) ^ (frame * 0xD1B54A32D192ED03ull);
}

kt_status kt_render_scene_frame(kt_render_scene *s, size_t camera, size_t frame, kt_image *img,
                                kt_render_tag_truth *truth)
{
    if (!s || camera >= s->camera_count || frame >= s->frame_count)
        return kt_fail(KT_ERR_INVALID_ARG, "render: camera %zu / frame %zu out of range (%zu cameras, %zu frames)",
                       camera, frame, s ? s->camera_count : 0, s ? s->frame_count : 0);
    const kt_camera *cam = &s->cameras[camera];
    kt_status st = kt_image_validate(img);
    if (st != KT_OK)
        return st;
    if (img->width != cam->width || img->height != cam->height)
        return kt_fail(KT_ERR_INVALID_ARG, "render: image %dx%d, camera %zu is %dx%d", img->width, img->height,
                       camera, cam->width, cam->height);
    kt__render_frame(s, &s->scratch, camera, frame, img, truth);
    return KT_OK;
}

void kt__render_frame(const kt_render_scene *s, kt__render_scratch *w, size_t camera, size_t frame, kt_image *img,
                      kt_render_tag_truth *truth)
{
    const kt_camera *cam = &s->cameras[camera];
    const kt_skeleton *skel = s->motion->skel;
    size_t nj = skel->joint_count, np = s->prim_count;
    int blur = s->opt.blur_samples, S = s->opt.supersample;
    double t0 = (double)frame / s->frame_rate;
    /* The exposure is centred on the frame time, so the ground truth (at the frame time)
     * is the blur's centre; near the clip's ends it is narrowed symmetrically rather than
     * clamped (a clamped window would pile samples on the end pose and shift the image). */
    double half = 0.5 * s->opt.exposure / s->frame_rate, dur = kt_motion_duration(s->motion);
    half = fmin(half, fmin(t0, fmax(dur - t0, 0.0)));
    for (int k = 0; k < blur; ++k) {
        double dt = blur > 1 ? ((k + 0.5) / blur - 0.5) * 2.0 * half : 0.0;
        kt_motion_sample(s->motion, t0 + dt, w->pose);
        kt_fk_run(skel, w->pose, w->world + (size_t)k * nj);
        kt__render_prims(s, cam, w->world + (size_t)k * nj, w->prims + (size_t)k * np);
    }
    for (size_t i = 0; i < np; ++i) {
        w->prim_box[i] = kt__prim_box(s, i, &w->prims[i]);
        for (int k = 1; k < blur; ++k)
            kt__box_union(&w->prim_box[i], kt__prim_box(s, i, &w->prims[(size_t)k * np + i]));
    }
    const kt__camera_data *cd = &s->cam[camera];
    size_t tiles = (size_t)cd->tiles_x * (size_t)cd->tiles_y;
    for (size_t t = 0; t < tiles; ++t) {
        const kt__box *tb = &cd->tile_box[t];
        uint32_t n = 0;
        for (size_t i = 0; i < np; ++i) {
            const kt__box *b = &w->prim_box[i];
            if (b->x0 <= tb->x1 && b->x1 >= tb->x0 && b->y0 <= tb->y1 && b->y1 >= tb->y0)
                w->tile_list[t * np + n++] = (uint32_t)i;
        }
        w->tile_count[t] = n;
    }
    kt_vec3 light_cam[KT_RENDER_MAX_BLUR];
    kt_vec3 lc = kt_quat_rotate(kt_quat_conj(cam->world_from_camera.q), s->light_dir);
    for (int k = 0; k < blur; ++k)
        light_cam[k] = lc;
    int W = cam->width, H = cam->height;
    const float *map = cd->map;
    size_t mstride = (size_t)W + 1;
    double inv = 1.0 / (S * S), sigma = s->opt.noise_sigma;
    /* Sensor noise from the seed, camera and frame only, drawn in a fixed pixel order. */
    kt_rng rng = kt_rng_make(kt__render_frame_seed(s->opt.seed, camera, frame));
    for (int ty = 0; ty < cd->tiles_y; ++ty)
        for (int tx = 0; tx < cd->tiles_x; ++tx) {
            size_t t = (size_t)ty * (size_t)cd->tiles_x + (size_t)tx;
            uint32_t count = w->tile_count[t];
            const uint32_t *list = w->tile_list + t * np;
            int y1 = (ty + 1) * KT__TILE < H ? (ty + 1) * KT__TILE : H;
            int x1 = (tx + 1) * KT__TILE < W ? (tx + 1) * KT__TILE : W;
            for (int y = ty * KT__TILE; y < y1; ++y) {
                uint8_t *row = img->buf + (size_t)y * img->stride;
                const uint8_t *bg = cd->background + (size_t)y * (size_t)W;
                for (int x = tx * KT__TILE; x < x1; ++x) {
                    if (count == 0) {
                        double v = bg[x] + (sigma > 0.0 ? sigma * kt_rng_gaussian(&rng) : 0.0);
                        row[x] = (uint8_t)(v <= 0 ? 0 : (v >= 255 ? 255 : v + 0.5));
                        continue;
                    }
                    const float *m00 = map + ((size_t)y * mstride + (size_t)x) * 2, *m10 = m00 + 2,
                                *m01 = m00 + 2 * mstride, *m11 = m01 + 2;
                    double sum = 0.0;
                    for (int sy = 0; sy < S; ++sy) {
                        double fy = (sy + 0.5) / S;
                        for (int sx = 0; sx < S; ++sx) {
                            double fx = (sx + 0.5) / S;
                            double w00 = (1 - fx) * (1 - fy), w10 = fx * (1 - fy), w01 = (1 - fx) * fy, w11 = fx * fy;
                            kt_vec3 d = kt_vec3_make(w00 * m00[0] + w10 * m10[0] + w01 * m01[0] + w11 * m11[0],
                                                     w00 * m00[1] + w10 * m10[1] + w01 * m01[1] + w11 * m11[1], 1.0);
                            /* Time strata spread over the pixel and shifted pixel to pixel. */
                            int k = (sx + sy * S + x + 3 * y) % blur;
                            int hit = 0;
                            sum += kt__shade(s, w->prims + (size_t)k * np, list, count, d, light_cam[k], bg[x], &hit);
                        }
                    }
                    double v = sum * inv + (sigma > 0.0 ? sigma * kt_rng_gaussian(&rng) : 0.0);
                    row[x] = (uint8_t)(v <= 0 ? 0 : (v >= 255 ? 255 : v + 0.5));
                }
            }
        }
    if (!truth)
        return;
    kt_motion_sample(s->motion, t0, w->pose);
    kt_fk_run(skel, w->pose, w->world_truth);
    kt__render_truth(s, w, camera, w->world_truth, truth);
}

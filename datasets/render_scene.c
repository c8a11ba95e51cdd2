/* datasets/render_scene.c: building a scene (render.h): options, the actor's capsules,
 * the tags' printed patterns, and per camera the undistortion map, the tile boxes and
 * the background. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "datasets/render_internal.h"
#include "solver/random.h"

/* Prefixes the current detail (copied first: kt_fail writes the same buffer). */
static kt_status kt__wrap(kt_status st, const char *prefix)
{
    char inner[KT_STATUS_DETAIL_MAX];
    snprintf(inner, sizeof inner, "%s", kt_status_detail());
    return kt_fail(st, "%s: %s", prefix, inner);
}

static kt_status kt__resolve_options(const kt_render_options *in, kt_render_options *o)
{
    kt_render_options z;
    memset(&z, 0, sizeof z);
    *o = in ? *in : z;
    if (!(o->noise_sigma >= 0.0) || !isfinite(o->noise_sigma) || o->noise_sigma > 100.0)
        return kt_fail(KT_ERR_INVALID_ARG, "render options: noise_sigma %g, expected 0..100 gray levels",
                       o->noise_sigma);
    if (o->blur_samples < 0 || o->blur_samples > KT_RENDER_MAX_BLUR)
        return kt_fail(KT_ERR_INVALID_ARG, "render options: blur_samples %d, expected 0..%d", o->blur_samples,
                       KT_RENDER_MAX_BLUR);
    if (o->blur_samples == 0)
        o->blur_samples = 1;
    if (o->exposure == 0.0)
        o->exposure = 0.5;
    if (!(o->exposure > 0.0 && o->exposure <= 1.0))
        return kt_fail(KT_ERR_INVALID_ARG, "render options: exposure %g, expected (0, 1]", o->exposure);
    if (o->supersample == 0)
        o->supersample = 3;
    if (o->supersample < 1 || o->supersample > KT_RENDER_MAX_SUPERSAMPLE)
        return kt_fail(KT_ERR_INVALID_ARG, "render options: supersample %d, expected 1..%d", o->supersample,
                       KT_RENDER_MAX_SUPERSAMPLE);
    if (o->light == 0.0)
        o->light = 0.55;
    if (o->ambient == 0.0)
        o->ambient = 0.45;
    if (o->body_albedo == 0.0)
        o->body_albedo = 0.55;
    if (o->background_level == 0)
        o->background_level = 110;
    if (o->visible_fraction == 0.0)
        o->visible_fraction = KT_RENDER_VISIBLE_FRACTION;
    if (!(o->light >= 0.0 && o->light <= 4.0) || !(o->ambient >= 0.0 && o->ambient <= 4.0) ||
        !(o->body_albedo > 0.0 && o->body_albedo <= 1.0) || o->background_level < 0 || o->background_level > 255 ||
        !(o->visible_fraction > 0.0 && o->visible_fraction <= 1.0) || !isfinite(o->frame_rate) ||
        o->frame_rate < 0.0 || o->quality < 0 || o->quality > 100 || o->threads < 0 || o->threads > 256 ||
        (o->background != KT_RENDER_BACKGROUND_TEXTURE && o->background != KT_RENDER_BACKGROUND_FLAT))
        return kt_fail(KT_ERR_INVALID_ARG,
                       "render options: light, ambient 0..4, body_albedo (0, 1], background_level 0..255, "
                       "visible_fraction (0, 1], frame_rate >= 0, quality 0..100, threads 0..256, a known background "
                       "expected");
    return KT_OK;
}

/* Smooth value noise (bilinear between random lattice values, two octaves), the
 * background's texture: deterministic from the seed and camera. */
static void kt__background(uint8_t *bg, int w, int h, const kt_render_options *o, uint64_t seed)
{
    if (o->background == KT_RENDER_BACKGROUND_FLAT) {
        memset(bg, o->background_level, (size_t)w * (size_t)h);
        return;
    }
    enum { L = 64 };
    double lat[2][L][L];
    kt_rng r = kt_rng_make(seed);
    for (int k = 0; k < 2; ++k)
        for (int i = 0; i < L; ++i)
            for (int j = 0; j < L; ++j)
                lat[k][i][j] = kt_rng_range(&r, -1.0, 1.0);
    const double period[2] = {97.0, 23.0}, amp[2] = {45.0, 15.0};
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            double v = o->background_level;
            for (int k = 0; k < 2; ++k) {
                double fx = x / period[k], fy = y / period[k];
                int ix = (int)fx, iy = (int)fy;
                double ax = fx - ix, ay = fy - iy;
                ax = ax * ax * (3 - 2 * ax);
                ay = ay * ay * (3 - 2 * ay);
                int x0 = ix % L, x1 = (ix + 1) % L, y0 = iy % L, y1 = (iy + 1) % L;
                double a = lat[k][y0][x0] + ax * (lat[k][y0][x1] - lat[k][y0][x0]);
                double b = lat[k][y1][x0] + ax * (lat[k][y1][x1] - lat[k][y1][x0]);
                v += amp[k] * (a + ay * (b - a));
            }
            bg[(size_t)y * (size_t)w + (size_t)x] = (uint8_t)(v <= 0 ? 0 : (v >= 255 ? 255 : v + 0.5));
        }
}

kt_status kt__render_camera_setup(const kt_camera *cam, size_t index, const kt_render_options *o, uint64_t seed,
                                  kt__camera_data *cd)
{
    int W = cam->width, H = cam->height;
    size_t mstride = (size_t)W + 1;
    cd->tiles_x = (W + KT__TILE - 1) / KT__TILE;
    cd->tiles_y = (H + KT__TILE - 1) / KT__TILE;
    cd->map = malloc(mstride * ((size_t)H + 1) * 2 * sizeof *cd->map);
    cd->background = malloc((size_t)W * (size_t)H);
    cd->tile_box = malloc((size_t)cd->tiles_x * (size_t)cd->tiles_y * sizeof *cd->tile_box);
    if (!cd->map || !cd->background || !cd->tile_box)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "render: out of memory for camera %zu", index);
    for (int j = 0; j <= H; ++j)
        for (int i = 0; i <= W; ++i) {
            double px[2] = {i - 0.5, j - 0.5}, xd[2] = {(px[0] - cam->cx) / cam->fx, (px[1] - cam->cy) / cam->fy},
                   xu[2];
            if (!kt_camera_undistort_normalized(cam, xd, xu))
                return kt_fail(KT_ERR_DEGENERATE,
                               "render: camera %zu: pixel corner (%.1f, %.1f) has no undistorted ray (the lens "
                               "model folds inside the image)",
                               index, px[0], px[1]);
            float *m = cd->map + ((size_t)j * mstride + (size_t)i) * 2;
            m[0] = (float)xu[0];
            m[1] = (float)xu[1];
        }
    for (int ty = 0; ty < cd->tiles_y; ++ty)
        for (int tx = 0; tx < cd->tiles_x; ++tx) {
            kt__box b = {INFINITY, INFINITY, -INFINITY, -INFINITY};
            int x1 = (tx + 1) * KT__TILE < W ? (tx + 1) * KT__TILE : W;
            int y1 = (ty + 1) * KT__TILE < H ? (ty + 1) * KT__TILE : H;
            for (int j = ty * KT__TILE; j <= y1; ++j)
                for (int i = tx * KT__TILE; i <= x1; ++i) {
                    const float *m = cd->map + ((size_t)j * mstride + (size_t)i) * 2;
                    b.x0 = fmin(b.x0, m[0]);
                    b.x1 = fmax(b.x1, m[0]);
                    b.y0 = fmin(b.y0, m[1]);
                    b.y1 = fmax(b.y1, m[1]);
                }
            cd->tile_box[(size_t)ty * (size_t)cd->tiles_x + (size_t)tx] = b;
        }
    kt_rng r = kt_rng_make(seed ^ 0x626b67726f756e64ull);
    uint64_t s = kt_rng_next(&r) + index * 0x9E3779B97F4A7C15ull;
    kt__background(cd->background, W, H, o, s);
    return KT_OK;
}

static kt_status kt__tags_build(kt_render_scene *s)
{
    const kt_markerset *ms = s->markerset;
    s->tags = calloc(ms->tag_count ? ms->tag_count : 1, sizeof *s->tags);
    if (!s->tags)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "render: out of memory for tags");
    s->tag_count = ms->tag_count;
    for (size_t t = 0; t < ms->tag_count; ++t) {
        kt__tag_def *d = &s->tags[t];
        kt_tag_pattern p;
        kt_status st = kt_tag_pattern_get(ms->family, ms->tags[t].id, &p);
        if (st != KT_OK) {
            char prefix[128];
            snprintf(prefix, sizeof prefix, "render: tag %d (index %zu)", ms->tags[t].id, t);
            return kt__wrap(st, prefix);
        }
        d->id = ms->tags[t].id;
        d->joint = kt_skeleton_find(s->motion->skel, ms->tags[t].bone);
        d->pose = ms->tags[t].pose;
        d->size = kt_markerset_tag_size(ms, t);
        d->cell = d->size / p.width_at_border;
        d->width = p.total_width;
        d->half = 0.5 * d->cell * p.total_width;
        /* The printed square is centred on the black square for the classic families. */
        memcpy(d->cells, p.cells, sizeof d->cells);
        if (p.total_width - p.width_at_border != 2 * p.border_start)
            return kt_fail(KT_ERR_UNSUPPORTED, "render: family '%s': the black square is not centred", ms->family);
    }
    return KT_OK;
}

void kt_render_scene_destroy(kt_render_scene *s)
{
    if (!s)
        return;
    if (s->cam)
        for (size_t i = 0; i < s->camera_count; ++i) {
            free(s->cam[i].map);
            free(s->cam[i].background);
            free(s->cam[i].tile_box);
        }
    free(s->cam);
    free(s->capsules);
    free(s->tags);
    kt__render_scratch_free(&s->scratch);
    free(s);
}

void kt__render_scratch_free(kt__render_scratch *w)
{
    free(w->pose);
    free(w->world);
    free(w->world_truth);
    free(w->prims);
    free(w->prim_box);
    free(w->tile_list);
    free(w->tile_count);
    memset(w, 0, sizeof *w);
}

kt_status kt__render_scratch_init(const kt_render_scene *s, kt__render_scratch *w)
{
    memset(w, 0, sizeof *w);
    const kt_skeleton *skel = s->motion->skel;
    size_t tiles = 0;
    for (size_t i = 0; i < s->camera_count; ++i) {
        size_t t = (size_t)s->cam[i].tiles_x * (size_t)s->cam[i].tiles_y;
        tiles = t > tiles ? t : tiles;
    }
    size_t nb = (size_t)s->opt.blur_samples, nj = skel->joint_count;
    size_t np = s->prim_count ? s->prim_count : 1;
    w->pose = malloc((skel->param_count ? skel->param_count : 1) * sizeof *w->pose);
    w->world = malloc(nb * nj * sizeof *w->world);
    w->world_truth = malloc(nj * sizeof *w->world_truth);
    w->prims = malloc(nb * np * sizeof *w->prims);
    w->prim_box = malloc(np * sizeof *w->prim_box);
    w->tile_list = malloc((tiles ? tiles : 1) * np * sizeof *w->tile_list);
    w->tile_count = malloc((tiles ? tiles : 1) * sizeof *w->tile_count);
    if (!w->pose || !w->world || !w->world_truth || !w->prims || !w->prim_box || !w->tile_list || !w->tile_count) {
        kt__render_scratch_free(w);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "render: out of memory for the frame buffers");
    }
    return KT_OK;
}

kt_status kt_render_scene_create(const kt_motion *motion, const kt_markerset *markerset, const kt_camera *cameras,
                                 size_t camera_count, const kt_render_options *options, kt_render_scene **out)
{
    if (!motion || !markerset || !cameras || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_render_scene_create: NULL argument");
    if (camera_count == 0 || camera_count > KT_RENDER_MAX_CAMERAS)
        return kt_fail(KT_ERR_INVALID_ARG, "render: %zu cameras, expected 1..%d", camera_count,
                       KT_RENDER_MAX_CAMERAS);
    kt_render_options o;
    kt_status st = kt__resolve_options(options, &o);
    if (st != KT_OK)
        return st;
    for (size_t i = 0; i < camera_count; ++i)
        if ((st = kt_camera_validate(&cameras[i])) != KT_OK) {
            char prefix[64];
            snprintf(prefix, sizeof prefix, "render: camera %zu", i);
            return kt__wrap(st, prefix);
        }
    if ((st = kt_motion_validate(motion)) != KT_OK)
        return st;
    if ((st = kt_markerset_validate(markerset, motion->skel)) != KT_OK)
        return kt__wrap(st, "render: the markerset does not fit the motion's skeleton");
    kt_render_scene *s = calloc(1, sizeof *s);
    if (!s)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "render: out of memory");
    s->motion = motion;
    s->markerset = markerset;
    s->cameras = cameras;
    s->camera_count = camera_count;
    s->opt = o;
    s->frame_rate = o.frame_rate > 0.0 ? o.frame_rate : motion->frame_rate;
    s->frame_count = (size_t)floor(kt_motion_duration(motion) * s->frame_rate + 1e-9) + 1;
    kt_vec3 l = o.light_dir;
    if (kt_vec3_norm(l) < 1e-12)
        l = kt_vec3_make(0.3, 1.0, 0.6);
    s->light_dir = kt_vec3_normalize(l);
    const kt_skeleton *skel = motion->skel;
    st = kt__render_body_build(skel, markerset, &s->capsules, &s->capsule_count);
    if (st == KT_OK)
        st = kt__tags_build(s);
    if (st == KT_OK) {
        s->prim_count = s->capsule_count + s->tag_count;
        if (!(s->cam = calloc(camera_count, sizeof *s->cam)))
            st = kt_fail(KT_ERR_OUT_OF_MEMORY, "render: out of memory for the cameras");
    }
    for (size_t i = 0; st == KT_OK && i < camera_count; ++i)
        st = kt__render_camera_setup(&cameras[i], i, &o, o.seed, &s->cam[i]);
    if (st == KT_OK)
        st = kt__render_scratch_init(s, &s->scratch);
    if (st != KT_OK) {
        kt_render_scene_destroy(s);
        return st;
    }
    *out = s;
    return KT_OK;
}

size_t kt_render_scene_frame_count(const kt_render_scene *s) { return s ? s->frame_count : 0; }
double kt_render_scene_frame_rate(const kt_render_scene *s) { return s ? s->frame_rate : 0.0; }
size_t kt_render_scene_tag_count(const kt_render_scene *s) { return s ? s->tag_count : 0; }

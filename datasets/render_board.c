/* datasets/render_board.c: a flat printed board in front of one camera, for calibration
 * videos (render.h, kt_render_board_video), through the same distortion map,
 * supersampling, noise and codec as the actor. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "capture/video.h"
#include "datasets/render_internal.h"
#include "solver/random.h"

typedef struct kt__board_job {
    const kt_camera *cam;
    const kt_render_board *board;
    kt_render_options opt;
    kt__camera_data cd;
} kt__board_job;

static kt_status kt__board_check(const kt_camera *cam, const kt_render_board *b, const kt_render_options *o,
                                 kt__board_job *job)
{
    memset(job, 0, sizeof *job);
    if (!cam || !b || !b->texture)
        return kt_fail(KT_ERR_INVALID_ARG, "render board: camera, board and texture are required");
    kt_status st = kt_camera_validate(cam);
    if (st == KT_OK)
        st = kt_image_validate(b->texture);
    if (st != KT_OK)
        return st;
    if (!(b->width > 0.0 && b->height > 0.0 && isfinite(b->width) && isfinite(b->height)))
        return kt_fail(KT_ERR_INVALID_ARG, "render board: size %g x %g m, expected positive", b->width, b->height);
    job->cam = cam;
    job->board = b;
    /* The scene's option rules, through a throwaway resolution of the same struct. */
    kt_render_options z;
    memset(&z, 0, sizeof z);
    job->opt = o ? *o : z;
    kt_render_options *p = &job->opt;
    if (!(p->noise_sigma >= 0.0 && p->noise_sigma <= 100.0) || p->blur_samples < 0 ||
        p->blur_samples > KT_RENDER_MAX_BLUR || p->supersample < 0 || p->supersample > KT_RENDER_MAX_SUPERSAMPLE ||
        !(p->exposure >= 0.0 && p->exposure <= 1.0) || p->quality < 0 || p->quality > 100)
        return kt_fail(KT_ERR_INVALID_ARG, "render board: options out of range (render.h)");
    if (!p->blur_samples)
        p->blur_samples = 1;
    if (!p->supersample)
        p->supersample = p->blur_samples > 1 ? 4 : 3;
    if (p->exposure == 0.0)
        p->exposure = 0.5;
    if (p->light == 0.0)
        p->light = 0.55;
    if (p->ambient == 0.0)
        p->ambient = 0.45;
    if (!p->background_level)
        p->background_level = 110;
    return kt__render_camera_setup(cam, 0, p, p->seed, &job->cd);
}

static void kt__board_free(kt__board_job *job)
{
    free(job->cd.map);
    free(job->cd.background);
    free(job->cd.tile_box);
}

static kt_xform kt__pose_blend(kt_xform a, kt_xform b, double u)
{
    return kt_xform_make(kt_vec3_lerp(a.t, b.t, u), kt_quat_slerp(a.q, b.q, u));
}

/* One sub-frame pose as the per-ray arithmetic wants it: the board's axes in the camera
 * (columns of the rotation; ez is its normal) and the origin's offsets along them. */
typedef struct kt__board_plane {
    kt_vec3 ex, ey, ez;
    double ox, oy, oz; /* ex.t, ey.t, ez.t */
} kt__board_plane;

static kt__board_plane kt__board_plane_of(kt_xform p)
{
    kt__board_plane b;
    b.ex = kt_quat_rotate(p.q, kt_vec3_make(1, 0, 0));
    b.ey = kt_quat_rotate(p.q, kt_vec3_make(0, 1, 0));
    b.ez = kt_quat_rotate(p.q, kt_vec3_make(0, 0, 1));
    b.ox = kt_vec3_dot(b.ex, p.t);
    b.oy = kt_vec3_dot(b.ey, p.t);
    b.oz = kt_vec3_dot(b.ez, p.t);
    return b;
}

static void kt__board_draw(const kt__board_job *job, const kt_xform *poses, int blur, uint64_t frame, kt_image *img)
{
    const kt_camera *cam = job->cam;
    const kt_image *tex = job->board->texture;
    int W = cam->width, H = cam->height, S = job->opt.supersample;
    size_t mstride = (size_t)W + 1;
    double gain = job->opt.ambient + job->opt.light, sigma = job->opt.noise_sigma;
    double su = tex->width / job->board->width, sw = tex->height / job->board->height;
    kt__board_plane planes[KT_RENDER_MAX_BLUR];
    for (int i = 0; i < blur; ++i)
        planes[i] = kt__board_plane_of(poses[i]);
    kt_rng rng = kt_rng_make(kt__render_frame_seed(job->opt.seed, 0, frame));
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const float *m00 = job->cd.map + ((size_t)y * mstride + (size_t)x) * 2, *m10 = m00 + 2,
                        *m01 = m00 + 2 * mstride, *m11 = m01 + 2;
            double bg = job->cd.background[(size_t)y * (size_t)W + (size_t)x], sum = 0.0;
            for (int sy = 0; sy < S; ++sy)
                for (int sx = 0; sx < S; ++sx) {
                    double fx = (sx + 0.5) / S, fy = (sy + 0.5) / S;
                    double w00 = (1 - fx) * (1 - fy), w10 = fx * (1 - fy), w01 = (1 - fx) * fy, w11 = fx * fy;
                    /* The ray through the sub-pixel (z = 1) meets the board's plane at depth t. */
                    kt_vec3 d = kt_vec3_make(w00 * m00[0] + w10 * m10[0] + w01 * m01[0] + w11 * m11[0],
                                             w00 * m00[1] + w10 * m10[1] + w01 * m01[1] + w11 * m11[1], 1.0);
                    const kt__board_plane *b = &planes[(sx + sy * S + x + 3 * y) % blur];
                    double nd = kt_vec3_dot(b->ez, d), v = bg;
                    if (nd > 1e-12) {
                        double t = b->oz / nd;
                        double u = (t * kt_vec3_dot(b->ex, d) - b->ox) * su;
                        double w = (t * kt_vec3_dot(b->ey, d) - b->oy) * sw;
                        if (t > 0.0 && u >= 0.0 && w >= 0.0 && u < tex->width && w < tex->height)
                            v = gain * tex->buf[(size_t)w * tex->stride + (size_t)u];
                    }
                    sum += v;
                }
            double v = sum / (S * S) + (sigma > 0.0 ? sigma * kt_rng_gaussian(&rng) : 0.0);
            img->buf[(size_t)y * img->stride + (size_t)x] = (uint8_t)(v <= 0 ? 0 : (v >= 255 ? 255 : v + 0.5));
        }
}

/* The sub-frame poses of frame k: blended towards the neighbours over the exposure. */
static int kt__board_poses(const kt__board_job *job, const kt_xform *poses, size_t count, size_t k, kt_xform *out)
{
    int blur = job->opt.blur_samples;
    for (int i = 0; i < blur; ++i) {
        double u = blur > 1 ? ((i + 0.5) / blur - 0.5) * job->opt.exposure : 0.0;
        if (u >= 0.0)
            out[i] = k + 1 < count ? kt__pose_blend(poses[k], poses[k + 1], u) : poses[k];
        else
            out[i] = k > 0 ? kt__pose_blend(poses[k], poses[k - 1], -u) : poses[k];
    }
    return blur;
}

kt_status kt_render_board_frame(const kt_camera *camera, const kt_render_board *board, kt_xform camera_from_board,
                                const kt_render_options *options, uint64_t frame_index, kt_image *img)
{
    kt_status st = kt_image_validate(img);
    if (st != KT_OK)
        return st;
    kt__board_job job;
    if ((st = kt__board_check(camera, board, options, &job)) != KT_OK) {
        kt__board_free(&job);
        return st;
    }
    if (img->width != camera->width || img->height != camera->height) {
        kt__board_free(&job);
        return kt_fail(KT_ERR_INVALID_ARG, "render board: image %dx%d, camera %dx%d", img->width, img->height,
                       camera->width, camera->height);
    }
    kt_xform sub[KT_RENDER_MAX_BLUR];
    int blur = kt__board_poses(&job, &camera_from_board, 1, 0, sub);
    kt__board_draw(&job, sub, blur, frame_index, img);
    kt__board_free(&job);
    return KT_OK;
}

kt_status kt_render_board_video(const kt_camera *camera, const kt_render_board *board, const kt_xform *poses,
                                size_t pose_count, double frame_rate, const kt_render_options *options,
                                const char *path)
{
    if (!poses || pose_count == 0 || !path || !(frame_rate > 0.0) || !isfinite(frame_rate))
        return kt_fail(KT_ERR_INVALID_ARG, "render board: poses, a positive frame rate and a path are required");
    kt__board_job job;
    kt_status st = kt__board_check(camera, board, options, &job);
    kt_image *img = NULL;
    kt_video_writer *w = NULL;
    if (st == KT_OK)
        st = kt_image_create(camera->width, camera->height, &img);
    if (st == KT_OK) {
        kt_video_writer_options vo = {0};
        vo.width = camera->width;
        vo.height = camera->height;
        vo.frame_rate = frame_rate;
        vo.fourcc = job.opt.fourcc;
        vo.quality = job.opt.quality;
        st = kt_video_writer_open(path, &vo, &w);
    }
    for (size_t k = 0; st == KT_OK && k < pose_count; ++k) {
        kt_xform sub[KT_RENDER_MAX_BLUR];
        int blur = kt__board_poses(&job, poses, pose_count, k, sub);
        kt__board_draw(&job, sub, blur, k, img);
        st = kt_video_writer_write_gray(w, img);
    }
    if (w) {
        if (st == KT_OK)
            st = kt_video_writer_commit(w);
        else
            kt_video_writer_abort(w);
    }
    kt_image_destroy(img);
    kt__board_free(&job);
    return st;
}

/* datasets/render.h: the synthetic tagged-video renderer with exact ground truth.
 *
 * A motion (any skeleton) is rendered as an actor made of shaded capsules around its
 * bones, wearing the AprilTags of a markerset, seen by a rig of kt_cameras with their
 * lens distortion, with motion blur, Gaussian sensor noise and the video codec's loss.
 * The ground truth (every tag's world pose, per camera its visibility and projected
 * corners) comes from the same geometry, so the tracker, the calibration and the actor
 * solve can be measured against it (docs/synth.md).
 *
 * Method: a ray caster, one ray per sample (docs/synth.md):
 *   - every output pixel corner is undistorted once per camera
 *     (kt_camera_undistort_normalized) into a map of normalised rays; samples inside a
 *     pixel interpolate it bilinearly, so each pixel shows what the distorted camera model
 *     sees there (the map's error is far below 0.01 px for the mild lenses of real rigs);
 *   - the image is cut into 16 x 16 pixel tiles; each tile lists the primitives whose
 *     bounding boxes in normalised coordinates overlap it, so background tiles cost one
 *     sample a pixel and body tiles supersample x supersample samples;
 *   - motion blur is distributed ray tracing in time (R. L. Cook, T. Porter, L. Carpenter,
 *     "Distributed ray tracing", SIGGRAPH 1984): the supersamples of a pixel are spread
 *     over blur_samples sub-frame poses (kt_motion_sample) across the exposure, centred
 *     on the frame time;
 *   - a sample takes the nearest hit: capsule (Lambert shading: ambient + directional),
 *     or tag (the printed cells of kt_tag_pattern_get, black square of the tag's size,
 *     white quiet ring, flat on its tag frame, front side only). A tag wins against its
 *     body within KT_RENDER_TAG_DEPTH_BIAS, as a tag glued on cloth would;
 *   - then noise (sigma gray levels, from the seed, the camera and the frame only),
 *     rounding, clamping, and the codec.
 * Deterministic: no clocks, every random draw from the seed, camera and frame, so two
 * renders with one seed give byte-identical frames and files, whatever the thread count
 * (kt_render_capture renders cameras in parallel; a scene itself is single-threaded).
 *
 * Actor shape: for skeletons with the humanoid's VRM bone names (solver/humanoid.h) the
 * capsules have radii of an adult as fractions of the standing height (render_body.c),
 * the head, hands and toes continue their parent's direction for a nominal length;
 * other skeletons get capsules of radius 0.12 x bone length (>= 1 cm) along every
 * bone. Capsules are then shrunk, at the rest pose, where a tag of the markerset would
 * lie inside one (so every tag sits on the surface), never below 40 % of their radius.
 *
 * Conventions: world Y up, metres; camera frame and pixels as capture/camera.h (pixel
 * centres on integers). Ground-truth corners are in kt_camera pixels (subtract 0.5 from
 * AprilTag detections, capture/detect.h) and in the detector's corner order
 * (capture/markerset.h: bottom-left, bottom-right, top-right, top-left of the upright tag).
 */
#ifndef KT_DATASETS_RENDER_H
#define KT_DATASETS_RENDER_H

#include <stddef.h>
#include <stdint.h>

#include "capture/camera.h"
#include "capture/image.h"
#include "capture/markerset.h"
#include "core/status.h"
#include "solver/motion.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A tag hit beats a body hit up to this far behind it (metres). */
#define KT_RENDER_TAG_DEPTH_BIAS 0.004
/* Default threshold on the unoccluded fraction of a tag's black square for "visible". */
#define KT_RENDER_VISIBLE_FRACTION 0.9
#define KT_RENDER_MAX_CAMERAS 64
#define KT_RENDER_MAX_BLUR 16
#define KT_RENDER_MAX_SUPERSAMPLE 8

typedef enum kt_render_background {
    KT_RENDER_BACKGROUND_TEXTURE = 0, /* smooth value noise from the seed (default) */
    KT_RENDER_BACKGROUND_FLAT         /* background_level everywhere */
} kt_render_background;

/* A zeroed struct means the defaults given. */
typedef struct kt_render_options {
    double frame_rate;     /* frames per second of the video; 0: the motion's */
    double noise_sigma;    /* Gaussian sensor noise, gray levels; 0: none; < 0 invalid */
    int blur_samples;      /* sub-frame poses per frame, 0 or 1: no motion blur; <= KT_RENDER_MAX_BLUR */
    double exposure;       /* shutter open, fraction of the frame interval, (0, 1]; 0: 0.5 */
    int supersample;       /* samples per pixel side where geometry is; 0: 3; <= KT_RENDER_MAX_SUPERSAMPLE */
    kt_vec3 light_dir;     /* towards the light, world; zero: (0.3, 1, 0.6) */
    double light;          /* directional intensity; 0: 0.55 */
    double ambient;        /* ambient intensity; 0: 0.45 */
    kt_render_background background;
    int background_level;  /* gray level of the flat background, or the texture's mean; 0: 110 */
    double body_albedo;    /* 0: 0.55; the tags print black 0.06 and white 0.92 */
    const char *fourcc;    /* borrowed; NULL: MJPG in .avi (capture/video.h) */
    int quality;           /* MJPG quality, 0: 95 */
    uint64_t seed;         /* noise and background texture */
    double visible_fraction; /* unoccluded fraction for "visible", 0: KT_RENDER_VISIBLE_FRACTION */
    int threads;           /* kt_render_capture's threads, 0..256 (each renders whole cameras);
                            * 0: one per camera up to the processors online. Files are
                            * byte-identical for any count. */
} kt_render_options;

/* One tag's ground truth for one camera and frame. */
typedef struct kt_render_tag_truth {
    int id;               /* the markerset tag id */
    kt_xform world;       /* world from tag frame (capture/markerset.h) */
    int in_front;         /* every corner in front of the camera (Z > 0) */
    int facing;           /* the printed side faces the camera */
    int in_image;         /* every corner projects inside the image */
    double unoccluded;    /* fraction of the black square not hidden by the body or other tags */
    int visible;          /* in_front && facing && in_image && unoccluded >= threshold */
    double corners[4][2]; /* kt_camera_project of the black square's corners, detector order;
                           * NaN when !in_front */
    double size_px;       /* sqrt of the projected black square's area (pixels); 0 when !in_front */
} kt_render_tag_truth;

/* The scene: borrowed inputs resolved once, buffers for one frame. Single-threaded. */
typedef struct kt_render_scene kt_render_scene;

/* Builds a scene. motion, markerset and cameras are borrowed and must outlive it.
 * Errors (KT_ERR_INVALID_ARG naming what is wrong, *out untouched): NULL arguments, no
 * or too many cameras, an invalid camera (kt_camera_validate: size 0, ...), an invalid
 * motion, a markerset bone missing from the motion's skeleton, an unknown tag family or
 * id, options out of range; KT_ERR_DEGENERATE when a camera's map cannot be undistorted
 * (a lens whose model folds inside the image); KT_ERR_OUT_OF_MEMORY. */
kt_status kt_render_scene_create(const kt_motion *motion, const kt_markerset *markerset, const kt_camera *cameras,
                                 size_t camera_count, const kt_render_options *options, kt_render_scene **out);
void kt_render_scene_destroy(kt_render_scene *scene);

/* Frames of the video: the motion's duration at the video's frame rate, floor(d * rate) + 1. */
size_t kt_render_scene_frame_count(const kt_render_scene *scene);
/* The video's frame rate. */
double kt_render_scene_frame_rate(const kt_render_scene *scene);
/* Tags in the markerset (the truth arrays' length), in markerset order. */
size_t kt_render_scene_tag_count(const kt_render_scene *scene);

/* Renders frame `frame` (time frame / rate) of camera `camera` into img (borrowed; the
 * camera's size, else KT_ERR_INVALID_ARG) before the codec: 8-bit gray with noise. truth
 * (optional) receives [tag_count] entries for that camera and frame, at the frame time.
 * Does not allocate. */
kt_status kt_render_scene_frame(kt_render_scene *scene, size_t camera, size_t frame, kt_image *img,
                                kt_render_tag_truth *truth);

/* Ground truth only (no image): as kt_render_scene_frame's truth. */
kt_status kt_render_scene_truth(kt_render_scene *scene, size_t camera, size_t frame, kt_render_tag_truth *truth);

/* Renders everything into out_dir (an existing folder):
 *     cam<i>.avi       the video of camera i (capture/video.h; the extension follows the
 *                      fourcc: .mp4 for mp4v, else .avi)
 *     cam<i>.json      camera i (kt_camera_write)
 *     truth.json       the ground truth (docs/formats.md, "Synthetic ground truth")
 *     actor.bvh        the motion as rendered (datasets/bvh.h)
 * with a progress bar (core/progress.h) over camera frames. Every file goes through a
 * temporary and is renamed into place only when all of them are complete, so a failure
 * leaves no partial output and keeps older files. Errors as kt_render_scene_create, plus
 * KT_ERR_IO naming the folder or file. */
kt_status kt_render_capture(const kt_motion *motion, const kt_markerset *markerset, const kt_camera *cameras,
                            size_t camera_count, const kt_render_options *options, const char *out_dir);

/* ---- rigs ------------------------------------------------------------------------------ */

/* A zeroed struct means the defaults given. */
typedef struct kt_render_rig_options {
    int width, height;     /* 0: 1280 x 720 */
    double hfov_deg;       /* horizontal field of view; 0: 60 (fx = width / 2 / tan(30 deg)) */
    double radius;         /* circle radius around the target, metres; 0: 3.5 */
    double camera_height;  /* metres above the floor; 0: 1.4 */
    kt_vec3 target;        /* the point looked at; zero: (0, 0.95, 0) */
    double k1, k2;         /* radial distortion; both 0: k1 = -0.08, k2 = 0.02 (mild barrel) */
    double start_deg;      /* azimuth of camera 0 about Y from +Z (in front of an actor facing +Z) */
} kt_render_rig_options;

/* count (1..8) cameras evenly on a circle about the vertical through the target, all
 * looking at it, image up = world up. KT_ERR_INVALID_ARG for bad counts or options. */
kt_status kt_render_rig_default(size_t count, const kt_render_rig_options *options, kt_camera *out);

/* Rig file (docs/formats.md, "Rig"): {"cameras": ["cam0.json", "cam1.json"]}, camera.json
 * paths relative to the rig file's folder (absolute paths as given). Reads up to
 * capacity cameras into out, *count their number. Errors: KT_ERR_IO (the rig file),
 * KT_ERR_PARSE with rig.json:line:column (bad JSON, an empty list, more than capacity)
 * or the camera file's own error prefixed by the rig's position. */
kt_status kt_render_rig_read(const char *path, kt_camera *out, size_t capacity, size_t *count);

/* Writes cam<i>.json next to `path` and the rig file listing them, atomically each. */
kt_status kt_render_rig_write(const char *path, const kt_camera *cameras, size_t count);

/* ---- planar targets (calibration videos) ------------------------------------------------ */

/* A flat board: its printed image (borrowed, gray) covers width x height metres of the
 * board's plane z = 0, board frame x right along the image's columns, y down along its
 * rows, origin at the image's top-left corner, z into the board (so the printed side is
 * seen by cameras on its -z side, as OpenCV's calibration boards are). */
typedef struct kt_render_board {
    const kt_image *texture;
    double width, height; /* metres */
} kt_render_board;

/* Renders the board at camera_from_board poses[k] (the camera frame from the board frame,
 * as OpenCV's rvec/tvec) into frame k of a video at `path`, with the options' lens
 * pipeline (supersampling, noise, codec; blur_samples blend the pose towards the next one
 * over the exposure, as a hand-held board moves). The board is lit flat (ambient + light).
 * Returns the frames written; the poses are the ground truth. Errors: invalid camera,
 * board or options (KT_ERR_INVALID_ARG), KT_ERR_IO; no partial video on failure. */
kt_status kt_render_board_video(const kt_camera *camera, const kt_render_board *board, const kt_xform *poses,
                                size_t pose_count, double frame_rate, const kt_render_options *options,
                                const char *path);

/* One frame of the same into img (the camera's size): for tests. */
kt_status kt_render_board_frame(const kt_camera *camera, const kt_render_board *board, kt_xform camera_from_board,
                                const kt_render_options *options, uint64_t frame_index, kt_image *img);

#ifdef __cplusplus
}
#endif

#endif

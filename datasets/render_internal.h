/* datasets/render_internal.h: the renderer's scene layout, shared by render_*.c. */
#ifndef KT_DATASETS_RENDER_INTERNAL_H
#define KT_DATASETS_RENDER_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "capture/detect.h"
#include "datasets/render.h"
#include "solver/skeleton.h"

#define KT__TILE 16
#define KT__TAG_BLACK 0.06
#define KT__TAG_WHITE 0.92

/* A capsule around a bone: from joint's origin to end_joint's, or, for a leaf
 * (end_joint -1), leaf_len along the direction from the parent's origin to joint's. */
typedef struct kt__capsule_def {
    int joint, end_joint;
    double leaf_len, radius;
} kt__capsule_def;

typedef struct kt__tag_def {
    int id, joint;
    kt_xform pose; /* tag frame -> bone frame */
    double size;   /* black square edge */
    double cell;   /* metres per printed cell */
    double half;   /* half the printed (quiet ring included) width */
    int width;     /* cells per side */
    uint8_t cells[KT_TAG_PATTERN_MAX * KT_TAG_PATTERN_MAX];
} kt__tag_def;

/* A primitive in one camera's frame at one sub-frame time. */
typedef struct kt__prim {
    kt_vec3 a, b; /* capsule ends; tag: centre (a) */
    double r;     /* capsule radius */
    kt_vec3 n, x, y; /* tag normal (out of the face), right, up */
    int facing;   /* tag: front side towards the camera */
} kt__prim;

typedef struct kt__box {
    double x0, y0, x1, y1; /* normalised image coordinates */
} kt__box;

typedef struct kt__camera_data {
    float *map;        /* [(w + 1) * (h + 1) * 2] normalised (x', y') at pixel corners */
    uint8_t *background; /* [w * h] */
    kt__box *tile_box; /* [tiles] */
    int tiles_x, tiles_y;
} kt__camera_data;

/* Per-frame buffers, sized once per scene: everything a frame writes besides its image
 * and truth, so threads with a scratch each render frames of one scene at once. */
typedef struct kt__render_scratch {
    double *pose;          /* [param_count] */
    kt_xform *world;       /* [blur * joint_count] */
    kt_xform *world_truth; /* [joint_count] */
    kt__prim *prims;       /* [blur * prim_count] */
    kt__box *prim_box;     /* [prim_count] */
    uint32_t *tile_list;   /* [tiles * prim_count] of the largest camera */
    uint32_t *tile_count;  /* [tiles] */
} kt__render_scratch;

struct kt_render_scene {
    const kt_motion *motion;
    const kt_markerset *markerset;
    const kt_camera *cameras;
    size_t camera_count;
    kt_render_options opt; /* defaults resolved */
    kt_vec3 light_dir;     /* unit, world */
    double frame_rate;
    size_t frame_count;

    kt__capsule_def *capsules;
    size_t capsule_count;
    kt__tag_def *tags;
    size_t tag_count;
    size_t prim_count; /* capsules then tags */

    kt__camera_data *cam;
    kt__render_scratch scratch; /* kt_render_scene_frame's and kt_render_scene_truth's */
};

/* render_scene.c: scratch for one thread's frames of `s`; zeroed on failure too, so
 * kt__render_scratch_free is always safe. */
kt_status kt__render_scratch_init(const kt_render_scene *s, kt__render_scratch *w);
void kt__render_scratch_free(kt__render_scratch *w);

/* render_body.c: the actor's capsules for the skeleton, shrunk so no tag of the
 * markerset lies inside one at the rest pose. */
kt_status kt__render_body_build(const kt_skeleton *skel, const kt_markerset *ms, kt__capsule_def **out,
                                size_t *count);
/* The capsule's ends in the world for FK frames `world`. */
void kt__render_capsule_ends(const kt_skeleton *skel, const kt__capsule_def *c, const kt_xform *world, kt_vec3 *a,
                             kt_vec3 *b);

/* render_raster.c */
/* kt_render_scene_frame with the caller's scratch (arguments checked there): the scene
 * is only read, so threads may call this at once with a scratch each. */
void kt__render_frame(const kt_render_scene *s, kt__render_scratch *w, size_t camera, size_t frame, kt_image *img,
                      kt_render_tag_truth *truth);
/* Nearest positive ray parameter t of origin-0 ray dir d with the capsule, or -1. */
double kt__ray_capsule(kt_vec3 d, kt_vec3 a, kt_vec3 b, double r);
/* Ray with a tag primitive: t and the printed albedo, or -1 (missed, back side). */
double kt__ray_tag(const kt__tag_def *def, const kt__prim *p, kt_vec3 d, double *albedo);
/* Camera-frame primitives for the FK frames `world`. */
void kt__render_prims(const kt_render_scene *s, const kt_camera *cam, const kt_xform *world, kt__prim *prims);

/* render_scene.c: one camera's map, tile boxes and background. */
kt_status kt__render_camera_setup(const kt_camera *cam, size_t index, const kt_render_options *o, uint64_t seed,
                                  kt__camera_data *cd);
uint64_t kt__render_frame_seed(uint64_t seed, uint64_t camera, uint64_t frame);

/* render_truth.c */
/* The truth of `camera` for the FK frames `world`; uses w->prims' first slot. */
void kt__render_truth(const kt_render_scene *s, kt__render_scratch *w, size_t camera, const kt_xform *world,
                      kt_render_tag_truth *truth);

#endif

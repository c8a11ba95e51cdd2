/* datasets/render_body.c: the actor's shape, capsules around the bones (render.h).
 *
 * Humanoid radii are our own estimates of an adult's girths as fractions of the
 * standing height H (the same body the sample markerset's surface offsets assume,
 * datasets/sample_markerset.c): trunk 0.060 H to 0.068 H about the spine axis, neck
 * 0.030 H, head 0.055 H, upper arm 0.030 H, forearm 0.024 H, hand 0.020 H, thigh
 * 0.050 H, shank 0.033 H, foot 0.026 H, toes 0.016 H.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "datasets/render_internal.h"
#include "solver/fk.h"

typedef struct kt__girth {
    const char *name;
    double radius;   /* in H */
    double leaf_len; /* in H, for leaves: length continuing the parent segment */
} kt__girth;

static const kt__girth kt__girths[] = {
    {"hips", 0.065, 0},         {"spine", 0.060, 0},         {"chest", 0.068, 0},
    {"upperChest", 0.066, 0},   {"neck", 0.030, 0},          {"head", 0.055, 0.065},
    {"leftShoulder", 0.030, 0}, {"leftUpperArm", 0.030, 0},  {"leftLowerArm", 0.024, 0},
    {"leftHand", 0.020, 0.088}, {"rightShoulder", 0.030, 0}, {"rightUpperArm", 0.030, 0},
    {"rightLowerArm", 0.024, 0}, {"rightHand", 0.020, 0.088}, {"leftUpperLeg", 0.050, 0},
    {"leftLowerLeg", 0.033, 0}, {"leftFoot", 0.026, 0},      {"leftToes", 0.016, 0.030},
    {"rightUpperLeg", 0.050, 0}, {"rightLowerLeg", 0.033, 0}, {"rightFoot", 0.026, 0},
    {"rightToes", 0.016, 0.030},
};
#define KT__GIRTHS (sizeof kt__girths / sizeof kt__girths[0])

/* Generic skeletons: radius as a fraction of the bone's length, and its floor. */
#define KT__GENERIC_RADIUS 0.12
#define KT__GENERIC_RADIUS_MIN 0.01
/* Tags keep this clearance from every capsule at rest; radii never shrink below this
 * fraction of their own. */
#define KT__TAG_CLEARANCE 0.002
#define KT__SHRINK_FLOOR 0.4

static const kt__girth *kt__girth_find(const char *name)
{
    for (size_t i = 0; i < KT__GIRTHS; ++i)
        if (strcmp(kt__girths[i].name, name) == 0)
            return &kt__girths[i];
    return NULL;
}

void kt__render_capsule_ends(const kt_skeleton *skel, const kt__capsule_def *c, const kt_xform *world, kt_vec3 *a,
                             kt_vec3 *b)
{
    *a = world[c->joint].t;
    if (c->end_joint >= 0) {
        *b = world[c->end_joint].t;
        return;
    }
    int p = skel->joints[c->joint].parent;
    kt_vec3 dir = p >= 0 ? kt_vec3_sub(*a, world[p].t) : kt_vec3_make(0, 1, 0);
    double n = kt_vec3_norm(dir);
    dir = n > 1e-12 ? kt_vec3_scale(dir, 1.0 / n) : kt_vec3_make(0, 1, 0);
    *b = kt_vec3_madd(*a, dir, c->leaf_len);
}

static double kt__segment_distance(kt_vec3 p, kt_vec3 a, kt_vec3 b)
{
    kt_vec3 ba = kt_vec3_sub(b, a);
    double l2 = kt_vec3_norm2(ba);
    double s = l2 > 0 ? kt_vec3_dot(kt_vec3_sub(p, a), ba) / l2 : 0.0;
    s = s < 0 ? 0 : (s > 1 ? 1 : s);
    return kt_vec3_norm(kt_vec3_sub(p, kt_vec3_madd(a, ba, s)));
}

kt_status kt__render_body_build(const kt_skeleton *skel, const kt_markerset *ms, kt__capsule_def **out,
                                size_t *count)
{
    size_t n = skel->joint_count;
    kt_xform *world = malloc(n * sizeof *world);
    double *rest = malloc((skel->param_count ? skel->param_count : 1) * sizeof *rest);
    kt__capsule_def *caps = malloc(2 * n * sizeof *caps + sizeof *caps);
    if (!world || !rest || !caps) {
        free(world);
        free(rest);
        free(caps);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "render: out of memory for the body");
    }
    kt_skeleton_rest_pose(skel, rest);
    kt_fk_run(skel, rest, world);
    /* Humanoid: height from the head and toes joints as the sample markerset does. */
    int head = kt_skeleton_find(skel, "head"), lt = kt_skeleton_find(skel, "leftToes"),
        rt = kt_skeleton_find(skel, "rightToes");
    double height = 0.0;
    if (head >= 0 && lt >= 0 && rt >= 0)
        height = (world[head].t.y - fmin(world[lt].t.y, world[rt].t.y)) / 0.868;
    int humanoid = height > 0.1 && isfinite(height);
    size_t k = 0;
    for (size_t j = 0; j < n; ++j) {
        const kt__girth *g = humanoid ? kt__girth_find(skel->joints[j].name) : NULL;
        int children = 0;
        for (size_t c = j + 1; c < n; ++c) {
            if (skel->joints[c].parent != (int)j)
                continue;
            ++children;
            double len = kt_vec3_norm(kt_vec3_sub(world[c].t, world[j].t));
            if (len < 1e-4)
                continue;
            double r = g ? g->radius * height : fmax(KT__GENERIC_RADIUS * len, KT__GENERIC_RADIUS_MIN);
            if (humanoid && !g)
                continue; /* extra bones of a mapped rig carry no flesh of their own */
            caps[k++] = (kt__capsule_def){(int)j, (int)c, 0.0, r};
        }
        if (!children && g && g->leaf_len > 0)
            caps[k++] = (kt__capsule_def){(int)j, -1, g->leaf_len * height, g->radius * height};
    }
    /* Every tag on the surface: shrink capsules that would swallow any point of a
     * tag's printed square (quiet ring included, a 5 x 5 grid), so neither its own
     * bone's capsule nor a neighbour's bulge covers part of it at rest. */
    double *floor_r = malloc((k ? k : 1) * sizeof *floor_r);
    if (!floor_r) {
        free(world);
        free(rest);
        free(caps);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "render: out of memory for the body");
    }
    for (size_t c = 0; c < k; ++c)
        floor_r[c] = KT__SHRINK_FLOOR * caps[c].radius;
    for (size_t t = 0; t < ms->tag_count; ++t) {
        int j = kt_skeleton_find(skel, ms->tags[t].bone);
        if (j < 0)
            continue;
        /* Printed half-width: 1.25 x the black square covers the classic families' ring. */
        double h = 0.625 * kt_markerset_tag_size(ms, t);
        kt_xform tw = kt_xform_mul(world[j], ms->tags[t].pose);
        for (int gy = 0; gy < 5; ++gy)
            for (int gx = 0; gx < 5; ++gx) {
                kt_vec3 p = kt_xform_point(tw, kt_vec3_make(h * (gx - 2) / 2.0, h * (gy - 2) / 2.0, 0.0));
                for (size_t c = 0; c < k; ++c) {
                    kt_vec3 a, b;
                    kt__render_capsule_ends(skel, &caps[c], world, &a, &b);
                    double d = kt__segment_distance(p, a, b);
                    if (d < caps[c].radius + KT__TAG_CLEARANCE)
                        caps[c].radius = fmax(d - KT__TAG_CLEARANCE, floor_r[c]);
                }
            }
    }
    free(floor_r);
    free(world);
    free(rest);
    *out = caps;
    *count = k;
    return KT_OK;
}

/* datasets/bvh_write.c: kt_motion -> BVH (bvh.h lists how each joint type maps). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/atomic_file.h"
#include "datasets/bvh.h"
#include "datasets/bvh_internal.h"
#include "solver/fk.h"

typedef enum kt__bvh_plan {
    KT__BVH_PLAN_NONE = 0, /* CHANNELS 0 */
    KT__BVH_PLAN_ROT,      /* 3 rotation channels */
    KT__BVH_PLAN_POS_ROT,  /* 3 position, 3 rotation channels */
    KT__BVH_PLAN_END       /* End Site */
} kt__bvh_plan;

/* The name is written after ROOT/JOINT and read back as the rest of that line,
 * trimmed; braces would read as structure. */
static int kt__bvh_name_writable(const char *name)
{
    size_t n = strlen(name);
    if (n == 0 || name[0] == ' ' || name[n - 1] == ' ')
        return 0;
    for (size_t i = 0; i < n; ++i) {
        unsigned char c = (unsigned char)name[i];
        if (c < 0x20 || c == 0x7f || c == '{' || c == '}')
            return 0;
    }
    return 1;
}

static kt__bvh_plan kt__bvh_joint_plan(const kt_skeleton *skel, size_t j)
{
    const kt_joint *jt = &skel->joints[j];
    switch (jt->type) {
    case KT_JOINT_FREE:
    case KT_JOINT_PRISMATIC:
        return KT__BVH_PLAN_POS_ROT;
    case KT_JOINT_BALL:
    case KT_JOINT_HINGE:
        return KT__BVH_PLAN_ROT;
    default:
        break;
    }
    if (jt->parent >= 0 && skel->subtree_end[j] == j + 1)
        return KT__BVH_PLAN_END; /* a leaf's rest rotation moves nothing BVH can hold */
    return kt_quat_angle_between(jt->rest.q, kt_quat_identity()) > 0.0 ? KT__BVH_PLAN_ROT : KT__BVH_PLAN_NONE;
}

static void kt__bvh_indent(FILE *f, size_t depth)
{
    for (size_t i = 0; i < depth; ++i)
        fputc('\t', f);
}

static void kt__bvh_write_offset(FILE *f, size_t depth, kt_vec3 t, double scale)
{
    kt__bvh_indent(f, depth);
    fprintf(f, "OFFSET %.6f %.6f %.6f\n", t.x / scale, t.y / scale, t.z / scale);
}

static void kt__bvh_write_hierarchy(FILE *f, const kt_skeleton *skel, const unsigned char *plan, const int axes[3],
                                    double scale, size_t *open)
{
    size_t depth = 0; /* open[0 .. depth) are the joints whose braces are open */
    fputs("HIERARCHY\n", f);
    for (size_t j = 0; j < skel->joint_count; ++j) {
        const kt_joint *jt = &skel->joints[j];
        while (depth > 0 && (int)open[depth - 1] != jt->parent) {
            --depth;
            kt__bvh_indent(f, depth);
            fputs("}\n", f);
        }
        kt__bvh_indent(f, depth);
        if (plan[j] == KT__BVH_PLAN_END) {
            fputs("End Site\n", f);
            kt__bvh_indent(f, depth);
            fputs("{\n", f);
            kt__bvh_write_offset(f, depth + 1, jt->rest.t, scale);
            kt__bvh_indent(f, depth);
            fputs("}\n", f);
            continue;
        }
        fprintf(f, "%s %s\n", jt->parent < 0 ? "ROOT" : "JOINT", jt->name);
        kt__bvh_indent(f, depth);
        fputs("{\n", f);
        kt__bvh_write_offset(f, depth + 1, jt->rest.t, scale);
        kt__bvh_indent(f, depth + 1);
        if (plan[j] == KT__BVH_PLAN_NONE) {
            fputs("CHANNELS 0\n", f);
        } else {
            int pos = plan[j] == KT__BVH_PLAN_POS_ROT;
            fprintf(f, "CHANNELS %d", pos ? 6 : 3);
            if (pos)
                fputs(" Xposition Yposition Zposition", f);
            for (int i = 0; i < 3; ++i)
                fprintf(f, " %s", kt__bvh_channel_name(3 + axes[i]));
            fputc('\n', f);
        }
        open[depth++] = j;
    }
    while (depth > 0) {
        --depth;
        kt__bvh_indent(f, depth);
        fputs("}\n", f);
    }
}

static void kt__bvh_write_frame(FILE *f, const kt_skeleton *skel, const unsigned char *plan, const kt_bvh_options *o,
                                const double *pose)
{
    const double rad = 180.0 / KT_PI;
    int first = 1;
    for (size_t j = 0; j < skel->joint_count; ++j) {
        if (plan[j] != KT__BVH_PLAN_ROT && plan[j] != KT__BVH_PLAN_POS_ROT)
            continue;
        kt_xform local = kt_fk_local(skel, j, pose);
        if (plan[j] == KT__BVH_PLAN_POS_ROT) {
            /* bvh.h: absolute channels are the local position, relative ones what the
             * pose adds to the OFFSET. */
            kt_vec3 p = o->position_relative ? kt_vec3_sub(local.t, skel->joints[j].rest.t) : local.t;
            fprintf(f, "%s%.6f %.6f %.6f", first ? "" : " ", p.x / o->scale, p.y / o->scale, p.z / o->scale);
            first = 0;
        }
        double a[3];
        kt_euler_from_quat(o->rotation_order, local.q, a);
        fprintf(f, "%s%.6f %.6f %.6f", first ? "" : " ", a[0] * rad, a[1] * rad, a[2] * rad);
        first = 0;
    }
    fputc('\n', f);
}

kt_status kt_bvh_write_stream(FILE *f, const kt_motion *motion, const kt_bvh_options *options)
{
    if (!f || !motion || !motion->skel)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_bvh_write: NULL argument");
    kt_bvh_options o;
    kt_status st = kt__bvh_options_resolve(options, &o);
    if (st != KT_OK || (st = kt_motion_validate(motion)) != KT_OK)
        return st;
    const kt_skeleton *skel = motion->skel;
    for (size_t j = 0; j < skel->joint_count; ++j)
        if (!kt__bvh_name_writable(skel->joints[j].name))
            return kt_fail(KT_ERR_INVALID_ARG,
                           "bvh: joint %zu's name '%s' cannot be written (empty, blanks at an end, control characters "
                           "or braces)",
                           j, skel->joints[j].name);
    int axes[3];
    kt_euler_order_axes(o.rotation_order, axes);
    unsigned char *plan = malloc(skel->joint_count);
    size_t *open = malloc(skel->joint_count * sizeof *open);
    if (!plan || !open) {
        free(plan);
        free(open);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "bvh: out of memory for %zu joints", skel->joint_count);
    }
    for (size_t j = 0; j < skel->joint_count; ++j)
        plan[j] = (unsigned char)kt__bvh_joint_plan(skel, j);
    kt__bvh_write_hierarchy(f, skel, plan, axes, o.scale, open);
    /* the shortest frame time that reads back as the same double, so the rate survives */
    double dt = 1.0 / motion->frame_rate;
    int digits = 6;
    char buf[64];
    for (; digits < 17; ++digits) {
        snprintf(buf, sizeof buf, "%.*g", digits, dt);
        if (strtod(buf, NULL) == dt)
            break;
    }
    fprintf(f, "MOTION\nFrames: %zu\nFrame Time: %.*g\n", motion->frame_count, digits, dt);
    for (size_t k = 0; k < motion->frame_count; ++k)
        kt__bvh_write_frame(f, skel, plan, &o, kt_motion_pose_const(motion, k));
    free(plan);
    free(open);
    if (ferror(f))
        return kt_fail(KT_ERR_IO, "bvh: write error");
    return KT_OK;
}

kt_status kt_bvh_write(const char *path, const kt_motion *motion, const kt_bvh_options *options)
{
    if (!path)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_bvh_write: NULL path");
    kt_atomic_file *af = NULL;
    kt_status st = kt_atomic_file_open(path, &af);
    if (st != KT_OK)
        return st;
    st = kt_bvh_write_stream(kt_atomic_file_stream(af), motion, options);
    if (st == KT_ERR_IO)
        return kt_atomic_file_fail_write(af);
    if (st != KT_OK) {
        kt_atomic_file_abort(af);
        return st;
    }
    return kt_atomic_file_commit(af);
}

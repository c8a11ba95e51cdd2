/* retarget/transfer.c: carries each frame's world rotation changes of the mapped source
 * bones through the rest-pose alignment onto the target (transfer.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "retarget/transfer.h"
#include "retarget/transfer_internal.h"
#include "solver/fk.h"

/* Twist of q about the unit axis (swing-twist decomposition q = swing * twist), as an
 * angle in (-pi, pi]. */
static double kt__twist_angle(kt_quat q, kt_vec3 axis)
{
    double s = q.x * axis.x + q.y * axis.y + q.z * axis.z;
    double a = 2.0 * atan2(s, q.w);
    if (a > KT_PI)
        a -= 2.0 * KT_PI;
    if (a <= -KT_PI)
        a += 2.0 * KT_PI;
    return a;
}

static double kt__clampd(double v, double lo, double hi, size_t *clamped)
{
    if (v < lo) {
        ++*clamped;
        return lo;
    }
    if (v > hi) {
        ++*clamped;
        return hi;
    }
    return v;
}

/* Projects one rotation onto a joint's limit box in rotation-vector coordinates
 * (skeleton.h). */
static kt_quat kt__clamp_rotation(const kt_joint *jt, kt_quat q, size_t *clamped)
{
    if (!jt->has_limits)
        return q;
    kt_vec3 v = kt_quat_to_rotvec(q);
    size_t before = *clamped;
    v.x = kt__clampd(v.x, jt->lower[0], jt->upper[0], clamped);
    v.y = kt__clampd(v.y, jt->lower[1], jt->upper[1], clamped);
    v.z = kt__clampd(v.z, jt->lower[2], jt->upper[2], clamped);
    return *clamped == before ? q : kt_quat_from_rotvec(v);
}

static void kt__set_quat(double *p, kt_quat q)
{
    p[0] = q.x;
    p[1] = q.y;
    p[2] = q.z;
    p[3] = q.w;
}

typedef struct kt__transfer {
    const kt_skeleton *src, *tgt;
    const kt_bonemap *sm, *tm;
    int *bone_of;           /* [target joints]: canonical bone or -1 */
    kt_quat pre[KT_HUMANOID_BONE_COUNT];  /* A_b Wt_b^rest */
    kt_quat ref_inv[KT_HUMANOID_BONE_COUNT]; /* Ws_b^ref^-1 */
    kt_xform *sw, *tw;      /* scratch world frames */
    size_t free_joint;
    double scale, ground;
    int clamp;
} kt__transfer;

/* One frame: src_pose -> tgt_pose (the whole state vector). */
static void kt__transfer_frame(kt__transfer *T, const double *src_pose, double *tgt_pose, size_t *clamped)
{
    const kt_skeleton *tg = T->tgt;
    kt_fk_run(T->src, src_pose, T->sw);
    kt_skeleton_rest_pose(tg, tgt_pose);
    for (size_t j = 0; j < tg->joint_count; ++j) {
        const kt_joint *jt = &tg->joints[j];
        int b = T->bone_of[j];
        kt_xform parent = jt->parent >= 0 ? T->tw[jt->parent] : kt_xform_identity();
        if (b >= 0) {
            kt_quat ws = T->sw[T->sm->joint[b]].q;
            kt_quat want = kt_quat_mul(kt_quat_mul(ws, T->ref_inv[b]), T->pre[b]);
            kt_quat local = kt_quat_normalize(kt_quat_mul(kt_quat_conj(kt_quat_mul(parent.q, jt->rest.q)), want));
            double *p = tgt_pose + jt->param_offset;
            switch (jt->type) {
            case KT_JOINT_BALL:
                kt__set_quat(p, T->clamp ? kt__clamp_rotation(jt, local, clamped) : local);
                break;
            case KT_JOINT_FREE:
                kt__set_quat(p + 3, T->clamp ? kt__clamp_rotation(jt, local, clamped) : local);
                break;
            case KT_JOINT_HINGE: {
                double a = kt__twist_angle(local, jt->axis);
                p[0] = T->clamp && jt->has_limits ? kt__clampd(a, jt->lower[0], jt->upper[0], clamped) : a;
                break;
            }
            default:
                break; /* fixed and prismatic joints keep their rest value */
            }
        }
        T->tw[j] = kt_xform_mul(parent, kt_fk_local(tg, j, tgt_pose));
    }
    /* Root: the scaled hips position about the ground (transfer.h), reached by the free
     * joint's translation, expressed in its parent's frame. */
    kt_vec3 ps = T->sw[T->sm->joint[KT_HUMANOID_HIPS]].t;
    kt_vec3 want = kt_vec3_make(T->scale * ps.x, T->ground + T->scale * (ps.y - T->ground), T->scale * ps.z);
    kt_vec3 delta = kt_vec3_sub(want, T->tw[T->tm->joint[KT_HUMANOID_HIPS]].t);
    const kt_joint *fj = &tg->joints[T->free_joint];
    kt_quat pq = fj->parent >= 0 ? T->tw[fj->parent].q : kt_quat_identity();
    kt_vec3 dl = kt_quat_rotate(kt_quat_conj(pq), delta);
    double *t = tgt_pose + fj->param_offset;
    t[0] += dl.x;
    t[1] += dl.y;
    t[2] += dl.z;
}

kt_status kt_transfer_run(const kt_motion *source, const kt_bonemap *source_map, const kt_skeleton *target,
                          const kt_bonemap *target_map, const kt_transfer_options *options, kt_motion **out,
                          kt_transfer_report *report)
{
    if (!source || !source_map || !target || !target_map || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_transfer_run: NULL argument");
    kt_transfer_options opt;
    memset(&opt, 0, sizeof opt);
    if (options)
        opt = *options;
    if (opt.align != KT_TRANSFER_ALIGN_BONES && opt.align != KT_TRANSFER_ALIGN_NONE)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_transfer_run: unknown align mode %d", (int)opt.align);
    const kt_skeleton *src = source->skel;
    kt_status s = kt__bonemap_check(src, source_map, "kt_transfer_run: source map");
    if (s == KT_OK)
        s = kt__bonemap_check(target, target_map, "kt_transfer_run: target map");
    if (s == KT_OK && opt.source_reference)
        s = kt_pose_validate(src, opt.source_reference);
    if (s != KT_OK)
        return s;
    if (opt.has_ground && !isfinite(opt.ground_height))
        return kt_fail(KT_ERR_INVALID_ARG, "kt_transfer_run: ground height %g is not finite", opt.ground_height);

    /* the free joint that carries the target's hips */
    int fj = target_map->joint[KT_HUMANOID_HIPS];
    while (fj >= 0 && target->joints[fj].type != KT_JOINT_FREE)
        fj = target->joints[fj].parent;
    if (fj < 0)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_transfer_run: the target has no free joint at or above its hips '%s'",
                       target->joints[target_map->joint[KT_HUMANOID_HIPS]].name);

    kt__transfer T;
    memset(&T, 0, sizeof T);
    T.src = src;
    T.tgt = target;
    T.sm = source_map;
    T.tm = target_map;
    T.free_joint = (size_t)fj;
    T.clamp = !opt.ignore_limits;
    T.bone_of = malloc(target->joint_count * sizeof *T.bone_of);
    T.sw = malloc(src->joint_count * sizeof *T.sw);
    T.tw = malloc(target->joint_count * sizeof *T.tw);
    double *ref = opt.source_reference ? NULL : malloc(src->param_count * sizeof *ref);
    kt_xform *src_ref = malloc(src->joint_count * sizeof *src_ref);
    double *tgt_ref = NULL;
    kt_motion *m = NULL;
    if (!T.bone_of || !T.sw || !T.tw || !src_ref || (!opt.source_reference && !ref)) {
        s = kt_fail(KT_ERR_OUT_OF_MEMORY, "kt_transfer_run: scratch for %zu + %zu joints", src->joint_count,
                    target->joint_count);
        goto done;
    }
    if (ref)
        kt_skeleton_rest_pose(src, ref);
    const double *refp = opt.source_reference ? opt.source_reference : ref;
    kt_fk_run(src, refp, src_ref);
    {
        double *rest = malloc(target->param_count * sizeof *rest);
        if (!rest) {
            s = kt_fail(KT_ERR_OUT_OF_MEMORY, "kt_transfer_run: rest pose");
            goto done;
        }
        kt_skeleton_rest_pose(target, rest);
        kt_fk_run(target, rest, T.tw);
        free(rest);
    }

    kt_quat align[KT_HUMANOID_BONE_COUNT];
    if (opt.align == KT_TRANSFER_ALIGN_BONES)
        kt__align_bones(src_ref, source_map, T.tw, target_map, align);
    else
        for (int b = 0; b < KT_HUMANOID_BONE_COUNT; ++b)
            align[b] = kt_quat_identity();
    for (size_t j = 0; j < target->joint_count; ++j)
        T.bone_of[j] = -1;
    size_t mapped = 0;
    for (int b = 0; b < KT_HUMANOID_BONE_COUNT; ++b) {
        T.pre[b] = kt_quat_identity();
        T.ref_inv[b] = kt_quat_identity();
        if (source_map->joint[b] < 0 || target_map->joint[b] < 0)
            continue;
        T.bone_of[target_map->joint[b]] = b;
        T.pre[b] = kt_quat_mul(align[b], T.tw[target_map->joint[b]].q);
        T.ref_inv[b] = kt_quat_conj(src_ref[source_map->joint[b]].q);
        ++mapped;
    }

    /* The target's reference pose: the source's reference transferred (transfer.h). Its
     * rest pose need not stand like the source's reference (a glTF rig whose node pose has
     * the feet pointed down), so the leg length and the foot points' clearances are
     * measured on both rigs in the same stance. */
    double c_s[KT_HUMANOID_BONE_COUNT], c_t[KT_HUMANOID_BONE_COUNT], leg_s = 0.0, leg_t = 0.0;
    tgt_ref = malloc(target->param_count * sizeof *tgt_ref);
    if (!tgt_ref) {
        s = kt_fail(KT_ERR_OUT_OF_MEMORY, "kt_transfer_run: target reference pose");
        goto done;
    }
    {
        /* a measuring pose: not clamped, or limits set about another rest would bend it */
        size_t unused = 0;
        T.scale = 1.0;
        T.clamp = 0;
        kt__transfer_frame(&T, refp, tgt_ref, &unused);
        T.clamp = !opt.ignore_limits;
    }
    kt_transfer_clearance(src, source_map, refp, c_s, &leg_s);
    kt_transfer_clearance(target, target_map, tgt_ref, c_t, &leg_t);
    if (!(leg_s > 1e-6) || !(leg_t > 1e-6)) {
        s = kt_fail(KT_ERR_INVALID_ARG,
                    "kt_transfer_run: hip height above the lowest foot joint is %g m (source) and %g m (target), "
                    "expected > 0 (are the feet mapped?)", leg_s, leg_t);
        goto done;
    }
    T.scale = leg_t / leg_s;
    if (opt.has_ground)
        T.ground = opt.ground_height;
    else if ((s = kt_transfer_ground(source, source_map, refp, &T.ground)) != KT_OK)
        goto done;

    if ((s = kt_motion_create(target, source->frame_rate, source->frame_count, &m)) != KT_OK)
        goto done;
    size_t clamped = 0;
    for (size_t f = 0; f < source->frame_count; ++f)
        kt__transfer_frame(&T, kt_motion_pose_const(source, f), kt_motion_pose(m, f), &clamped);
    kt_motion_make_continuous(m);

    if (report) {
        memset(report, 0, sizeof *report);
        report->source_kind = kt_rest_pose_classify(src, source_map, refp, &report->source_arm_angle);
        report->target_kind = kt_rest_pose_classify(target, target_map, NULL, &report->target_arm_angle);
        report->scale = T.scale;
        report->source_leg = leg_s;
        report->target_leg = leg_t;
        report->ground = T.ground;
        report->mapped_bones = mapped;
        report->clamped = clamped;
        memcpy(report->target_clearance, c_t, sizeof c_t);
    }
    *out = m;
    m = NULL;
done:
    kt_motion_destroy(m);
    free(T.bone_of);
    free(T.sw);
    free(T.tw);
    free(ref);
    free(src_ref);
    free(tgt_ref);
    return s;
}

/* retarget/export.c: kt_motion clips -> glTF node-local channels (export.h). */
#include "retarget/export.h"

#include <stdlib.h>
#include <string.h>

#include "datasets/gltf_animate.h"
#include "solver/fk.h"

static int translates(kt_joint_type t) { return t == KT_JOINT_FREE || t == KT_JOINT_PRISMATIC; }

kt_status kt_export_animation(const kt_gltf_character *ch, const kt_motion *motion, const char *name,
                              kt_export_anim **out)
{
    if (!ch || !motion || !name || !name[0] || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "export: NULL character, clip, name or out");
    const size_t nj = ch->joint_count, nk = motion->frame_count;
    const kt_skeleton *ms = motion->skel;
    int *src = malloc(nj * sizeof *src);
    if (!src)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "export: out of memory");
    size_t nch = 0, nval = 0;
    for (size_t j = 0; j < nj; ++j) {
        src[j] = kt_skeleton_find(ms, ch->skeleton->joints[j].name);
        if (src[j] < 0) {
            free(src);
            return kt_fail(KT_ERR_INVALID_ARG, "export: clip '%s' has no joint '%s' of the character", name,
                           ch->skeleton->joints[j].name);
        }
        nch += 1;
        nval += nk * 4;
        if (ch->skeleton->joints[j].parent < 0 || translates(ms->joints[src[j]].type)) {
            nch += 1;
            nval += nk * 3;
        }
    }
    kt_export_anim *a = calloc(1, sizeof *a);
    if (a) {
        a->name = malloc(strlen(name) + 1);
        a->times = malloc(nk * sizeof(float));
        a->channels = calloc(nch, sizeof(kt_gltf_channel));
        a->values = malloc(nval * sizeof(float));
    }
    if (!a || !a->name || !a->times || !a->channels || !a->values) {
        kt_export_anim_destroy(a);
        free(src);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "export: out of memory for clip '%s'", name);
    }
    strcpy(a->name, name);
    for (size_t k = 0; k < nk; ++k)
        a->times[k] = (float)((double)k / motion->frame_rate);
    size_t c = 0;
    float *v = a->values;
    for (size_t j = 0; j < nj; ++j) {
        const kt_xform off_inv = kt_xform_inverse(ch->parent_offset[j]);
        const double ps = ch->parent_scale[j];
        const int with_t = ch->skeleton->joints[j].parent < 0 || translates(ms->joints[src[j]].type);
        kt_gltf_channel *rc = &a->channels[c++];
        rc->node = (size_t)ch->joint_node[j];
        rc->path = KT_GLTF_ROTATION;
        rc->values = v;
        float *rv = v;
        v += nk * 4;
        float *tv = NULL;
        if (with_t) {
            kt_gltf_channel *tc = &a->channels[c++];
            tc->node = (size_t)ch->joint_node[j];
            tc->path = KT_GLTF_TRANSLATION;
            tc->values = v;
            tv = v;
            v += nk * 3;
        }
        for (size_t k = 0; k < nk; ++k) {
            const kt_xform local = kt_fk_local(ms, (size_t)src[j], kt_motion_pose_const(motion, k));
            const kt_xform node = kt_xform_mul(off_inv, local);
            kt_quat q = kt_quat_normalize(node.q);
            /* One hemisphere frame to frame, so LINEAR slerp between keys takes the short arc. */
            if (k > 0) {
                const float *p = rv + (k - 1) * 4;
                if (p[0] * q.x + p[1] * q.y + p[2] * q.z + p[3] * q.w < 0.0)
                    q = kt_quat_neg(q);
            }
            rv[k * 4 + 0] = (float)q.x;
            rv[k * 4 + 1] = (float)q.y;
            rv[k * 4 + 2] = (float)q.z;
            rv[k * 4 + 3] = (float)q.w;
            if (tv) {
                tv[k * 3 + 0] = (float)(node.t.x / ps);
                tv[k * 3 + 1] = (float)(node.t.y / ps);
                tv[k * 3 + 2] = (float)(node.t.z / ps);
            }
        }
    }
    free(src);
    a->anim.name = a->name;
    a->anim.times = a->times;
    a->anim.key_count = nk;
    a->anim.channels = a->channels;
    a->anim.channel_count = nch;
    *out = a;
    return KT_OK;
}

void kt_export_anim_destroy(kt_export_anim *a)
{
    if (!a)
        return;
    free(a->name);
    free(a->times);
    free(a->channels);
    free(a->values);
    free(a);
}

kt_export_options kt_export_options_default(void)
{
    kt_export_options o;
    o.keep_existing = 0;
    o.format = KT_GLTF_AUTO;
    return o;
}

kt_status kt_export_gltf(const char *src, const kt_gltf_character *ch, const kt_export_clip *clips,
                         size_t clip_count, const kt_export_options *opt, const char *dst)
{
    if (!src || !ch || !dst || (clip_count && !clips))
        return kt_fail(KT_ERR_INVALID_ARG, "export: NULL source, character, clips or destination");
    const kt_export_options o = opt ? *opt : kt_export_options_default();
    kt_export_anim **owned = calloc(clip_count + 1, sizeof *owned);
    kt_gltf_animation *anims = calloc(clip_count + 1, sizeof *anims);
    kt_status st = KT_OK;
    if (!owned || !anims)
        st = kt_fail(KT_ERR_OUT_OF_MEMORY, "export: out of memory");
    for (size_t i = 0; st == KT_OK && i < clip_count; ++i) {
        st = kt_export_animation(ch, clips[i].motion, clips[i].name, &owned[i]);
        if (st == KT_OK)
            anims[i] = owned[i]->anim;
    }
    if (st == KT_OK) {
        kt_gltf_animate_options go = kt_gltf_animate_options_default();
        go.keep_existing = o.keep_existing;
        go.format = o.format;
        st = kt_gltf_animate(src, anims, clip_count, &go, dst);
    }
    for (size_t i = 0; owned && i < clip_count; ++i)
        kt_export_anim_destroy(owned[i]);
    free(owned);
    free(anims);
    return st;
}

/* retarget/actor_axes.c: input frames of marker files (actor_axes.h). */
#include "retarget/actor_axes.h"

#include <math.h>
#include <string.h>
#include <strings.h>

#include "retarget/actor.h"

/* Rotation with rows = the file-frame directions of kinetag's x (left), y (up), z (forward). */
static kt_xform kt__from_rows(kt_vec3 left, kt_vec3 up, kt_vec3 fwd)
{
    kt_mat3 m;
    const kt_vec3 r[3] = {left, up, fwd};
    for (int i = 0; i < 3; ++i) {
        m.m[0 * 3 + i] = r[i].x; /* column-major: m[c * 3 + r] */
        m.m[1 * 3 + i] = r[i].y;
        m.m[2 * 3 + i] = r[i].z;
    }
    return kt_xform_make(kt_vec3_zero(), kt_quat_normalize(kt_quat_from_mat3(&m)));
}

kt_status kt_actor_axes_xform(kt_actor_axes axes, kt_xform *out)
{
    if (!out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_actor_axes_xform: out is required");
    switch (axes) {
    case KT_ACTOR_AXES_KINETAG:
        *out = kt_xform_identity();
        return KT_OK;
    case KT_ACTOR_AXES_OPENSIM:
        *out = kt__from_rows(kt_vec3_make(0, 0, -1), kt_vec3_make(0, 1, 0), kt_vec3_make(1, 0, 0));
        return KT_OK;
    case KT_ACTOR_AXES_Z_UP:
        *out = kt__from_rows(kt_vec3_make(0, 1, 0), kt_vec3_make(0, 0, 1), kt_vec3_make(1, 0, 0));
        return KT_OK;
    default:
        return kt_fail(KT_ERR_INVALID_ARG, "kt_actor_axes_xform: axes %d is not a named frame", (int)axes);
    }
}

enum { KT__UP, KT__DOWN, KT__LEFT, KT__RIGHT, KT__GROUPS };

/* Which groups a bone counts in (a bit mask). */
static unsigned kt__groups(const char *bone)
{
    unsigned g = 0;
    if (strcmp(bone, "head") == 0 || strcmp(bone, "neck") == 0)
        g |= 1u << KT__UP;
    if (strstr(bone, "Foot") || strstr(bone, "Toes") || strstr(bone, "LowerLeg"))
        g |= 1u << KT__DOWN;
    if (strncmp(bone, "left", 4) == 0)
        g |= 1u << KT__LEFT;
    if (strncmp(bone, "right", 5) == 0)
        g |= 1u << KT__RIGHT;
    return g;
}

/* The signed file axis nearest d (|d| > 0): 0..2 for x..z, the sign in *sign. */
static int kt__snap(kt_vec3 d, double *sign)
{
    const double a[3] = {d.x, d.y, d.z};
    int k = 0;
    for (int i = 1; i < 3; ++i)
        if (fabs(a[i]) > fabs(a[k]))
            k = i;
    *sign = a[k] < 0 ? -1.0 : 1.0;
    return k;
}

static kt_vec3 kt__axis(int k, double sign)
{
    return kt_vec3_make(k == 0 ? sign : 0.0, k == 1 ? sign : 0.0, k == 2 ? sign : 0.0);
}

kt_status kt_actor_axes_detect(const kt_marker_tracks *tracks, const kt_markerset *ms, kt_xform *out,
                               kt_actor_axes *detected)
{
    if (!tracks || !ms || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_actor_axes_detect: tracks, markerset and out are required");
    kt_vec3 sum[KT__GROUPS];
    double n[KT__GROUPS] = {0};
    for (int g = 0; g < KT__GROUPS; ++g)
        sum[g] = kt_vec3_zero();
    const size_t items = ms->tag_count + ms->marker_count;
    for (size_t i = 0; i < items; ++i) {
        const int is_tag = i < ms->tag_count;
        const char *bone = is_tag ? ms->tags[i].bone : ms->markers[i - ms->tag_count].bone;
        const unsigned g = kt__groups(bone);
        if (!g)
            continue;
        int tr = is_tag ? kt_marker_tracks_find_tag(tracks, ms->tags[i].id) : -1;
        if (!is_tag)
            for (size_t k = 0; k < tracks->marker_count && tr < 0; ++k)
                if (strcasecmp(tracks->names[k], ms->markers[i - ms->tag_count].name) == 0)
                    tr = (int)k;
        if (tr < 0)
            continue;
        for (size_t f = 0; f < tracks->frame_count; ++f) {
            const kt_marker_sample *s = kt_marker_tracks_at_const(tracks, f, (size_t)tr);
            if (!(s->flags & KT_SAMPLE_VALID))
                continue;
            for (int k = 0; k < KT__GROUPS; ++k)
                if (g & (1u << k))
                    sum[k] = kt_vec3_add(sum[k], s->position), n[k] += 1.0;
        }
    }
    static const char *names[KT__GROUPS] = {"head/neck", "feet/shanks", "left side", "right side"};
    for (int k = 0; k < KT__GROUPS; ++k)
        if (n[k] == 0.0)
            return kt_fail(KT_ERR_NOT_FOUND,
                           "kt_actor_axes_detect: no samples on the %s bones of the markerset; give the input "
                           "frame explicitly",
                           names[k]);
    const kt_vec3 up = kt_vec3_sub(kt_vec3_scale(sum[KT__UP], 1.0 / n[KT__UP]), kt_vec3_scale(sum[KT__DOWN], 1.0 / n[KT__DOWN]));
    const kt_vec3 left =
        kt_vec3_sub(kt_vec3_scale(sum[KT__LEFT], 1.0 / n[KT__LEFT]), kt_vec3_scale(sum[KT__RIGHT], 1.0 / n[KT__RIGHT]));
    double su, sl;
    const int ku = kt__snap(up, &su), kl = kt__snap(left, &sl);
    if (ku == kl || kt_vec3_norm(up) == 0.0 || kt_vec3_norm(left) == 0.0)
        return kt_fail(KT_ERR_NOT_FOUND,
                       "kt_actor_axes_detect: up (%.3f %.3f %.3f) and left (%.3f %.3f %.3f) share a file axis; give "
                       "the input frame explicitly",
                       up.x, up.y, up.z, left.x, left.y, left.z);
    const kt_vec3 u = kt__axis(ku, su), l = kt__axis(kl, sl);
    const kt_xform x = kt__from_rows(l, u, kt_vec3_cross(l, u));
    if (detected) {
        *detected = KT_ACTOR_AXES_AUTO;
        for (int a = KT_ACTOR_AXES_KINETAG; a <= KT_ACTOR_AXES_Z_UP; ++a) {
            kt_xform named;
            kt_actor_axes_xform((kt_actor_axes)a, &named);
            if (kt_quat_angle_between(named.q, x.q) < 1e-6)
                *detected = (kt_actor_axes)a;
        }
    }
    *out = x;
    return KT_OK;
}

kt_status kt_actor_axes_parse(const char *text, kt_actor_axes *out)
{
    static const struct {
        const char *word;
        kt_actor_axes axes;
    } words[] = {{"auto", KT_ACTOR_AXES_AUTO},
                 {"kinetag", KT_ACTOR_AXES_KINETAG},
                 {"opensim", KT_ACTOR_AXES_OPENSIM},
                 {"z-up", KT_ACTOR_AXES_Z_UP}};
    if (!text || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_actor_axes_parse: text and out are required");
    for (size_t i = 0; i < sizeof words / sizeof words[0]; ++i)
        if (strcasecmp(text, words[i].word) == 0) {
            *out = words[i].axes;
            return KT_OK;
        }
    return kt_fail(KT_ERR_INVALID_ARG, "input frame '%s': expected auto, kinetag, opensim or z-up", text);
}

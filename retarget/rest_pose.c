/* retarget/rest_pose.c: rest poses of mapped skeletons: T/A classification, foot
 * clearances and the ground, and the bone-by-bone alignment of transfer.h. */
#include <math.h>
#include <stdlib.h>

#include "retarget/transfer.h"
#include "retarget/transfer_internal.h"
#include "solver/fk.h"

enum {
    H_HIPS = KT_HUMANOID_HIPS, H_SPINE = KT_HUMANOID_SPINE, H_CHEST = KT_HUMANOID_CHEST,
    H_UCHEST = KT_HUMANOID_UPPER_CHEST, H_NECK = KT_HUMANOID_NECK, H_HEAD = KT_HUMANOID_HEAD,
    H_LSH = KT_HUMANOID_LEFT_SHOULDER, H_LUA = KT_HUMANOID_LEFT_UPPER_ARM, H_LLA = KT_HUMANOID_LEFT_LOWER_ARM,
    H_LH = KT_HUMANOID_LEFT_HAND, H_RSH = KT_HUMANOID_RIGHT_SHOULDER, H_RUA = KT_HUMANOID_RIGHT_UPPER_ARM,
    H_RLA = KT_HUMANOID_RIGHT_LOWER_ARM, H_RH = KT_HUMANOID_RIGHT_HAND, H_LUL = KT_HUMANOID_LEFT_UPPER_LEG,
    H_LLL = KT_HUMANOID_LEFT_LOWER_LEG, H_LF = KT_HUMANOID_LEFT_FOOT, H_LT = KT_HUMANOID_LEFT_TOES,
    H_RUL = KT_HUMANOID_RIGHT_UPPER_LEG, H_RLL = KT_HUMANOID_RIGHT_LOWER_LEG, H_RF = KT_HUMANOID_RIGHT_FOOT,
    H_RT = KT_HUMANOID_RIGHT_TOES, H_N = KT_HUMANOID_BONE_COUNT
};

static const int kt__parent[H_N] = {-1,     H_HIPS, H_SPINE, H_CHEST, H_UCHEST, H_NECK, H_UCHEST, H_LSH,
                                    H_LUA,  H_LLA,  H_UCHEST, H_RSH,  H_RUA,    H_RLA,  H_HIPS,   H_LUL,
                                    H_LLL,  H_LF,   H_HIPS,  H_RUL,   H_RLL,    H_RF};

/* Where each bone points: the first of these mapped on both rigs at a distance. */
static const int kt__aim[H_N][4] = {
    {H_SPINE, H_CHEST, H_UCHEST, H_NECK}, {H_CHEST, H_UCHEST, H_NECK, H_HEAD}, {H_UCHEST, H_NECK, H_HEAD, -1},
    {H_NECK, H_HEAD, -1, -1},             {H_HEAD, -1, -1, -1},                {-1, -1, -1, -1},
    {H_LUA, H_LLA, H_LH, -1},             {H_LLA, H_LH, -1, -1},               {H_LH, -1, -1, -1},
    {-1, -1, -1, -1},                     {H_RUA, H_RLA, H_RH, -1},            {H_RLA, H_RH, -1, -1},
    {H_RH, -1, -1, -1},                   {-1, -1, -1, -1},                    {H_LLL, H_LF, H_LT, -1},
    {H_LF, H_LT, -1, -1},                 {H_LT, -1, -1, -1},                  {-1, -1, -1, -1},
    {H_RLL, H_RF, H_RT, -1},              {H_RF, H_RT, -1, -1},                {H_RT, -1, -1, -1},
    {-1, -1, -1, -1}};

const int kt__foot_bones[KT__FOOT_POINTS] = {H_LF, H_LT, H_RF, H_RT};

int kt__foot_partner(int bone)
{
    switch (bone) {
    case H_LF: return H_LT;
    case H_LT: return H_LF;
    case H_RF: return H_RT;
    case H_RT: return H_RF;
    default: return -1;
    }
}

int kt__canonical_parent(int bone) { return bone >= 0 && bone < H_N ? kt__parent[bone] : -1; }

kt_status kt__bonemap_check(const kt_skeleton *skel, const kt_bonemap *map, const char *what)
{
    for (int b = 0; b < H_N; ++b) {
        int j = map->joint[b];
        if (j < -1 || j >= (int)skel->joint_count)
            return kt_fail(KT_ERR_INVALID_ARG, "%s: bone '%s' maps to joint %d, the skeleton has %zu joints", what,
                           kt_humanoid_bone_name((size_t)b), j, skel->joint_count);
        for (int c = 0; c < b && j >= 0; ++c)
            if (map->joint[c] == j)
                return kt_fail(KT_ERR_INVALID_ARG, "%s: joint '%s' plays both '%s' and '%s'", what,
                               skel->joints[j].name, kt_humanoid_bone_name((size_t)c),
                               kt_humanoid_bone_name((size_t)b));
    }
    if (map->joint[H_HIPS] < 0)
        return kt_fail(KT_ERR_INVALID_ARG, "%s: 'hips' is not mapped", what);
    return KT_OK;
}

const char *kt_rest_pose_kind_name(kt_rest_pose_kind kind)
{
    switch (kind) {
    case KT_REST_POSE_T: return "T-pose";
    case KT_REST_POSE_A: return "A-pose";
    default: return "unknown";
    }
}

/* Runs FK for params (NULL: rest) into a fresh array; NULL when out of memory. */
static kt_xform *kt__world_of(const kt_skeleton *skel, const double *params)
{
    kt_xform *w = malloc(skel->joint_count * sizeof *w);
    double *p = params ? NULL : malloc(skel->param_count * sizeof *p);
    if (!w || (!params && !p)) {
        free(w);
        free(p);
        return NULL;
    }
    if (!params)
        kt_skeleton_rest_pose(skel, p);
    kt_fk_run(skel, params ? params : p, w);
    free(p);
    return w;
}

kt_rest_pose_kind kt_rest_pose_classify(const kt_skeleton *skel, const kt_bonemap *map, const double *params,
                                        double *arm_angle)
{
    if (arm_angle)
        *arm_angle = NAN;
    if (!skel || !map || kt__bonemap_check(skel, map, "map") != KT_OK)
        return KT_REST_POSE_UNKNOWN;
    kt_xform *w = kt__world_of(skel, params);
    if (!w)
        return KT_REST_POSE_UNKNOWN;
    static const int arms[2][3] = {{H_LUA, H_LLA, H_LH}, {H_RUA, H_RLA, H_RH}};
    double sum = 0.0;
    int n = 0;
    for (int a = 0; a < 2; ++a) {
        int j0 = map->joint[arms[a][0]];
        int j1 = map->joint[arms[a][1]] >= 0 ? map->joint[arms[a][1]] : map->joint[arms[a][2]];
        if (j0 < 0 || j1 < 0)
            continue;
        kt_vec3 d = kt_vec3_sub(w[j1].t, w[j0].t);
        double horiz = sqrt(d.x * d.x + d.z * d.z);
        if (!(kt_vec3_norm(d) > 1e-9))
            continue;
        sum += atan2(-d.y, horiz);
        ++n;
    }
    free(w);
    if (n == 0)
        return KT_REST_POSE_UNKNOWN;
    double angle = sum / n;
    if (arm_angle)
        *arm_angle = angle;
    const double deg = KT_PI / 180.0;
    if (fabs(angle) <= 20.0 * deg)
        return KT_REST_POSE_T;
    if (angle > 20.0 * deg && angle <= 70.0 * deg)
        return KT_REST_POSE_A;
    return KT_REST_POSE_UNKNOWN;
}

static void kt__clearance_world(const kt_xform *w, const kt_bonemap *map, double clearance[H_N], double *leg)
{
    double low = INFINITY;
    for (int i = 0; i < H_N; ++i)
        clearance[i] = 0.0;
    for (int i = 0; i < KT__FOOT_POINTS; ++i) {
        int j = map->joint[kt__foot_bones[i]];
        if (j >= 0 && w[j].t.y < low)
            low = w[j].t.y;
    }
    for (int i = 0; i < KT__FOOT_POINTS && isfinite(low); ++i) {
        int j = map->joint[kt__foot_bones[i]];
        if (j >= 0)
            clearance[kt__foot_bones[i]] = w[j].t.y - low;
    }
    if (leg)
        *leg = isfinite(low) ? w[map->joint[H_HIPS]].t.y - low : 0.0;
}

void kt_transfer_clearance(const kt_skeleton *skel, const kt_bonemap *map, const double *params,
                           double clearance[KT_HUMANOID_BONE_COUNT], double *leg)
{
    for (int i = 0; i < H_N; ++i)
        clearance[i] = 0.0;
    if (leg)
        *leg = 0.0;
    if (!skel || !map || kt__bonemap_check(skel, map, "map") != KT_OK)
        return;
    kt_xform *w = kt__world_of(skel, params);
    if (!w)
        return;
    kt__clearance_world(w, map, clearance, leg);
    free(w);
}

static int kt__cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : (x > y);
}

kt_status kt_transfer_ground(const kt_motion *source, const kt_bonemap *map, const double *reference, double *out)
{
    if (!source || !map || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_transfer_ground: NULL argument");
    const kt_skeleton *skel = source->skel;
    kt_status s = kt__bonemap_check(skel, map, "kt_transfer_ground: map");
    if (s != KT_OK)
        return s;
    int any = 0;
    for (int i = 0; i < KT__FOOT_POINTS; ++i)
        any |= map->joint[kt__foot_bones[i]] >= 0;
    if (!any)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_transfer_ground: no foot or toe bone is mapped");
    double clearance[H_N];
    kt_transfer_clearance(skel, map, reference, clearance, NULL);
    kt_xform *w = malloc(skel->joint_count * sizeof *w);
    double *low = malloc(source->frame_count * sizeof *low);
    if (!w || !low) {
        free(w);
        free(low);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "kt_transfer_ground: %zu joints, %zu frames", skel->joint_count,
                       source->frame_count);
    }
    for (size_t f = 0; f < source->frame_count; ++f) {
        kt_fk_run(skel, kt_motion_pose_const(source, f), w);
        low[f] = INFINITY;
        for (int i = 0; i < KT__FOOT_POINTS; ++i) {
            int j = map->joint[kt__foot_bones[i]];
            if (j >= 0 && w[j].t.y - clearance[kt__foot_bones[i]] < low[f])
                low[f] = w[j].t.y - clearance[kt__foot_bones[i]];
        }
    }
    /* The 5th percentile of the per-frame lowest foot point: a clip standing on a flat
     * floor gives its floor, while a few frames of a foot dipping through it (capture
     * noise, uneven floors in the CMU clips) do not lower the ground under all others. */
    qsort(low, source->frame_count, sizeof *low, kt__cmp_double);
    *out = low[(size_t)floor(0.05 * (double)(source->frame_count - 1))];
    free(w);
    free(low);
    return KT_OK;
}

kt_quat kt__quat_arc(kt_vec3 u, kt_vec3 v)
{
    double d = kt_vec3_dot(u, v);
    if (d < -1.0 + 1e-12) {
        /* opposite: half a turn about any axis perpendicular to u */
        kt_vec3 a = kt_vec3_cross(u, fabs(u.x) < 0.9 ? kt_vec3_make(1, 0, 0) : kt_vec3_make(0, 1, 0));
        return kt_quat_from_axis_angle(kt_vec3_normalize(a), KT_PI);
    }
    kt_vec3 c = kt_vec3_cross(u, v);
    return kt_quat_normalize(kt_quat_make(c.x, c.y, c.z, 1.0 + d));
}

/* Orientation of the frame with y along `aim` and x along `side` made orthogonal to it;
 * zero w when side is (nearly) parallel to aim. */
static kt_quat kt__frame(kt_vec3 aim, kt_vec3 side)
{
    kt_vec3 y = kt_vec3_normalize(aim);
    kt_vec3 x = kt_vec3_madd(side, y, -kt_vec3_dot(side, y));
    if (!(kt_vec3_norm(x) > 1e-6 * kt_vec3_norm(side)) || !(kt_vec3_norm(side) > 1e-9))
        return kt_quat_make(0, 0, 0, 0);
    x = kt_vec3_normalize(x);
    kt_vec3 z = kt_vec3_cross(x, y);
    kt_mat3 m = {{x.x, x.y, x.z, y.x, y.y, y.z, z.x, z.y, z.z}};
    return kt_quat_from_mat3(&m);
}

/* The left-right vector across a bone's level, the same on both rigs, or 0. */
static int kt__side_pair(int b, int pair[2])
{
    if (b == H_HIPS) {
        pair[0] = H_LUL;
        pair[1] = H_RUL;
        return 1;
    }
    if (b == H_SPINE || b == H_CHEST || b == H_UCHEST || b == H_NECK) {
        pair[0] = H_LUA;
        pair[1] = H_RUA;
        return 1;
    }
    return 0;
}

static int kt__both(const kt_bonemap *a, const kt_bonemap *b, int bone)
{
    return bone >= 0 && a->joint[bone] >= 0 && b->joint[bone] >= 0;
}

void kt__align_bones(const kt_xform *sw, const kt_bonemap *sm, const kt_xform *tw, const kt_bonemap *tm,
                     kt_quat align[KT_HUMANOID_BONE_COUNT])
{
    for (int b = 0; b < H_N; ++b) {
        align[b] = kt_quat_identity();
        if (!kt__both(sm, tm, b))
            continue;
        int p = kt__parent[b];
        while (p >= 0 && !kt__both(sm, tm, p))
            p = kt__parent[p];
        kt_quat base = p >= 0 ? align[p] : kt_quat_identity();
        align[b] = base;
        kt_vec3 ds = kt_vec3_zero(), dt = kt_vec3_zero();
        int found = 0;
        for (int k = 0; k < 4 && kt__aim[b][k] >= 0 && !found; ++k) {
            int c = kt__aim[b][k];
            if (!kt__both(sm, tm, c))
                continue;
            ds = kt_vec3_sub(sw[sm->joint[c]].t, sw[sm->joint[b]].t);
            dt = kt_vec3_sub(tw[tm->joint[c]].t, tw[tm->joint[b]].t);
            found = kt_vec3_norm(ds) > 1e-6 && kt_vec3_norm(dt) > 1e-6;
        }
        if (!found)
            continue;
        int pair[2];
        if (kt__side_pair(b, pair) && kt__both(sm, tm, pair[0]) && kt__both(sm, tm, pair[1])) {
            kt_vec3 ss = kt_vec3_sub(sw[sm->joint[pair[0]]].t, sw[sm->joint[pair[1]]].t);
            kt_vec3 st = kt_vec3_sub(tw[tm->joint[pair[0]]].t, tw[tm->joint[pair[1]]].t);
            kt_quat fs = kt__frame(ds, ss), ft = kt__frame(dt, st);
            if (fs.w != 0.0 || fs.x != 0.0 || fs.y != 0.0 || fs.z != 0.0) {
                if (ft.w != 0.0 || ft.x != 0.0 || ft.y != 0.0 || ft.z != 0.0) {
                    align[b] = kt_quat_normalize(kt_quat_mul(fs, kt_quat_conj(ft)));
                    continue;
                }
            }
        }
        kt_vec3 u = kt_vec3_normalize(kt_quat_rotate(base, dt));
        align[b] = kt_quat_normalize(kt_quat_mul(kt__quat_arc(u, kt_vec3_normalize(ds)), base));
    }
}

/* retarget/retarget_measure.c: direction error, sliding speed and BVH unit detection
 * (retarget_measure.h). */
#include "retarget/retarget_measure.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "solver/fk.h"

/* Limb segments, canonical (from, to). */
static const int kt__segments[][2] = {
    {KT_HUMANOID_LEFT_UPPER_ARM, KT_HUMANOID_LEFT_LOWER_ARM},   {KT_HUMANOID_LEFT_LOWER_ARM, KT_HUMANOID_LEFT_HAND},
    {KT_HUMANOID_RIGHT_UPPER_ARM, KT_HUMANOID_RIGHT_LOWER_ARM}, {KT_HUMANOID_RIGHT_LOWER_ARM, KT_HUMANOID_RIGHT_HAND},
    {KT_HUMANOID_LEFT_UPPER_LEG, KT_HUMANOID_LEFT_LOWER_LEG},   {KT_HUMANOID_LEFT_LOWER_LEG, KT_HUMANOID_LEFT_FOOT},
    {KT_HUMANOID_LEFT_FOOT, KT_HUMANOID_LEFT_TOES},             {KT_HUMANOID_RIGHT_UPPER_LEG, KT_HUMANOID_RIGHT_LOWER_LEG},
    {KT_HUMANOID_RIGHT_LOWER_LEG, KT_HUMANOID_RIGHT_FOOT},      {KT_HUMANOID_RIGHT_FOOT, KT_HUMANOID_RIGHT_TOES},
    {KT_HUMANOID_NECK, KT_HUMANOID_HEAD},
};
#define KT__SEGMENTS (sizeof kt__segments / sizeof kt__segments[0])

static int kt__cmp(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

kt_status kt_measure_directions(const kt_motion *source, const kt_bonemap *sm, const kt_motion *target,
                                const kt_bonemap *tm, kt_direction_error *out)
{
    if (!source || !sm || !target || !tm || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "direction error: NULL argument");
    if (source->frame_count != target->frame_count)
        return kt_fail(KT_ERR_INVALID_ARG, "direction error: %zu source frames, %zu target frames",
                       source->frame_count, target->frame_count);
    int use[KT__SEGMENTS];
    size_t ns = 0;
    for (size_t s = 0; s < KT__SEGMENTS; ++s) {
        const int a = kt__segments[s][0], b = kt__segments[s][1];
        use[s] = sm->joint[a] >= 0 && sm->joint[b] >= 0 && tm->joint[a] >= 0 && tm->joint[b] >= 0;
        ns += (size_t)use[s];
    }
    const size_t nf = source->frame_count;
    kt_xform *ws = malloc(source->skel->joint_count * sizeof *ws), *wt = malloc(target->skel->joint_count * sizeof *wt);
    double *angles = malloc((nf * ns + 1) * sizeof *angles);
    if (!ws || !wt || !angles) {
        free(ws);
        free(wt);
        free(angles);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "direction error: out of memory for %zu frames", nf);
    }
    size_t n = 0;
    double sum = 0.0;
    for (size_t f = 0; f < nf; ++f) {
        kt_fk_run(source->skel, kt_motion_pose_const(source, f), ws);
        kt_fk_run(target->skel, kt_motion_pose_const(target, f), wt);
        for (size_t s = 0; s < KT__SEGMENTS; ++s) {
            if (!use[s])
                continue;
            const int a = kt__segments[s][0], b = kt__segments[s][1];
            const kt_vec3 ds = kt_vec3_sub(ws[sm->joint[b]].t, ws[sm->joint[a]].t);
            const kt_vec3 dt = kt_vec3_sub(wt[tm->joint[b]].t, wt[tm->joint[a]].t);
            const double ls = kt_vec3_norm(ds), lt = kt_vec3_norm(dt);
            double ang = 0.0;
            if (ls > 1e-9 && lt > 1e-9)
                ang = atan2(kt_vec3_norm(kt_vec3_cross(ds, dt)), kt_vec3_dot(ds, dt));
            angles[n++] = ang;
            sum += ang;
        }
    }
    qsort(angles, n, sizeof *angles, kt__cmp);
    kt_direction_error e;
    e.segments = ns;
    e.mean = n ? sum / (double)n : 0.0;
    e.p95 = n ? angles[(size_t)ceil(0.95 * (double)n) - 1] : 0.0;
    e.max = n ? angles[n - 1] : 0.0;
    free(ws);
    free(wt);
    free(angles);
    *out = e;
    return KT_OK;
}

kt_status kt_measure_sliding_speed(const kt_motion *motion, const kt_bonemap *map, const kt_contact *contacts,
                                   size_t count, double *out)
{
    if (!motion || !map || (count && !contacts) || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "sliding speed: NULL argument");
    kt_xform *w = malloc(motion->skel->joint_count * sizeof *w);
    if (!w)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "sliding speed: out of memory");
    double path = 0.0, time = 0.0;
    for (size_t c = 0; c < count; ++c) {
        const kt_contact *k = &contacts[c];
        const int j = map->joint[k->bone];
        if (j < 0 || k->end >= motion->frame_count || k->end <= k->start)
            continue;
        kt_vec3 prev = kt_vec3_make(0, 0, 0);
        for (size_t f = k->start; f <= k->end; ++f) {
            kt_fk_run(motion->skel, kt_motion_pose_const(motion, f), w);
            const kt_vec3 p = w[j].t;
            if (f > k->start)
                path += hypot(p.x - prev.x, p.z - prev.z);
            prev = p;
        }
        time += (double)(k->end - k->start) / motion->frame_rate;
    }
    free(w);
    *out = time > 0.0 ? path / time : 0.0;
    return KT_OK;
}

double kt_measure_rest_extent(const kt_skeleton *sk)
{
    kt_xform *w = malloc((sk->joint_count + 1) * sizeof *w);
    double *rest = malloc((sk->param_count + 1) * sizeof *rest);
    double extent = 0.0;
    if (w && rest && sk->joint_count > 0) {
        kt_skeleton_rest_pose(sk, rest);
        kt_fk_run(sk, rest, w);
        kt_vec3 lo = w[0].t, hi = w[0].t;
        for (size_t j = 1; j < sk->joint_count; ++j) {
            lo = kt_vec3_make(fmin(lo.x, w[j].t.x), fmin(lo.y, w[j].t.y), fmin(lo.z, w[j].t.z));
            hi = kt_vec3_make(fmax(hi.x, w[j].t.x), fmax(hi.y, w[j].t.y), fmax(hi.z, w[j].t.z));
        }
        extent = fmax(hi.x - lo.x, fmax(hi.y - lo.y, hi.z - lo.z));
    }
    free(w);
    free(rest);
    return extent;
}

double kt_bvh_detect_scale(const kt_skeleton *sk, double *height)
{
    static const double candidates[] = {1.0, 0.01, 0.001, 0.0254, 0.0254 / 0.45};
    const double extent = kt_measure_rest_extent(sk);
    double best = KT_BVH_DETECT_DEFAULT, score = INFINITY;
    for (size_t i = 0; extent > 0.0 && i < sizeof candidates / sizeof candidates[0]; ++i) {
        const double d = fabs(log(extent * candidates[i] / 1.75));
        if (d < score) {
            score = d;
            best = candidates[i];
        }
    }
    if (height)
        *height = extent * best;
    return best;
}

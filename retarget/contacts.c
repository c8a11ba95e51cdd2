/* retarget/contacts.c: foot-plant detection with hysteresis, planting on the target's
 * ground, and the sliding / penetration figures (contacts.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "retarget/contacts.h"
#include "retarget/transfer.h"
#include "retarget/transfer_internal.h"
#include "solver/fk.h"

static double kt__def(double v, double d) { return v == 0.0 ? d : v; }

/* The foot points' world positions for every frame: pos[f * 4 + i]. */
static kt_status kt__foot_tracks(const kt_motion *m, const kt_bonemap *map, kt_vec3 **out)
{
    const kt_skeleton *skel = m->skel;
    kt_vec3 *pos = malloc(m->frame_count * KT__FOOT_POINTS * sizeof *pos);
    kt_xform *w = malloc(skel->joint_count * sizeof *w);
    if (!pos || !w) {
        free(pos);
        free(w);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "contacts: foot tracks of %zu frames", m->frame_count);
    }
    for (size_t f = 0; f < m->frame_count; ++f) {
        kt_fk_run(skel, kt_motion_pose_const(m, f), w);
        for (int i = 0; i < KT__FOOT_POINTS; ++i) {
            int j = map->joint[kt__foot_bones[i]];
            pos[f * KT__FOOT_POINTS + i] = j >= 0 ? w[j].t : kt_vec3_zero();
        }
    }
    free(w);
    *out = pos;
    return KT_OK;
}

/* The given standing clearances, or the rest pose's. */
static void kt__standing_clearance(const kt_skeleton *skel, const kt_bonemap *map, const double *standing,
                                   double clearance[KT_HUMANOID_BONE_COUNT])
{
    if (standing)
        memcpy(clearance, standing, KT_HUMANOID_BONE_COUNT * sizeof *clearance);
    else
        kt_transfer_clearance(skel, map, NULL, clearance, NULL);
}

static int kt__cmp_contact(const void *a, const void *b)
{
    const kt_contact *x = a, *y = b;
    if (x->start != y->start)
        return x->start < y->start ? -1 : 1;
    return x->bone < y->bone ? -1 : (x->bone > y->bone);
}

kt_status kt_contacts_detect(const kt_motion *source, const kt_bonemap *map, const double *reference, double ground,
                             const kt_contact_options *options, kt_contact **out, size_t *count)
{
    if (!source || !map || !out || !count)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_contacts_detect: NULL argument");
    kt_contact_options o;
    memset(&o, 0, sizeof o);
    if (options)
        o = *options;
    double he = kt__def(o.height_enter, 0.02), hx = kt__def(o.height_exit, 0.04);
    double se = kt__def(o.speed_enter, 0.25), sx = kt__def(o.speed_exit, 0.5);
    double md = kt__def(o.min_duration, 0.1);
    double v[5] = {he, hx, se, sx, md};
    for (int i = 0; i < 5; ++i)
        if (!isfinite(v[i]) || v[i] < 0.0)
            return kt_fail(KT_ERR_INVALID_ARG, "kt_contacts_detect: threshold %d is %g, expected finite and >= 0", i,
                           v[i]);
    if (hx < he || sx < se)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_contacts_detect: an exit threshold is below its enter threshold");
    if (!isfinite(ground))
        return kt_fail(KT_ERR_INVALID_ARG, "kt_contacts_detect: ground %g is not finite", ground);
    kt_status s = kt__bonemap_check(source->skel, map, "kt_contacts_detect: map");
    if (s != KT_OK)
        return s;
    double clearance[KT_HUMANOID_BONE_COUNT], leg = 0.0;
    kt_transfer_clearance(source->skel, map, reference, clearance, &leg);
    if (!(leg > 0.0))
        return kt_fail(KT_ERR_INVALID_ARG, "kt_contacts_detect: no foot mapped below the hips (leg length %g)", leg);

    kt_vec3 *pos = NULL;
    if ((s = kt__foot_tracks(source, map, &pos)) != KT_OK)
        return s;
    size_t n = source->frame_count, cap = 16, k = 0;
    kt_contact *list = malloc(cap * sizeof *list);
    if (!list) {
        free(pos);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "kt_contacts_detect: contact list");
    }
    double fps = source->frame_rate;
    size_t min_frames = (size_t)ceil(md * fps - 1e-9);
    for (int i = 0; i < KT__FOOT_POINTS; ++i) {
        int bone = kt__foot_bones[i];
        if (map->joint[bone] < 0)
            continue;
        int in = 0;
        size_t start = 0;
        for (size_t f = 0; f <= n; ++f) {
            int stop = f == n;
            if (!stop) {
                kt_vec3 p = pos[f * KT__FOOT_POINTS + i];
                size_t a = f > 0 ? f - 1 : f, b = f + 1 < n ? f + 1 : f;
                double speed = 0.0;
                if (b > a) {
                    kt_vec3 d = kt_vec3_sub(pos[b * KT__FOOT_POINTS + i], pos[a * KT__FOOT_POINTS + i]);
                    speed = sqrt(d.x * d.x + d.z * d.z) * fps / (double)(b - a);
                }
                double h = p.y - ground - clearance[bone];
                if (!in && h <= he * leg && speed <= se * leg) {
                    in = 1;
                    start = f;
                } else if (in && (h > hx * leg || speed > sx * leg)) {
                    stop = 1;
                }
            }
            if (stop && in) {
                size_t end = f - 1;
                in = 0;
                if (end + 1 - start < min_frames || end + 1 - start < 2)
                    continue;
                if (k == cap) {
                    kt_contact *g = realloc(list, 2 * cap * sizeof *list);
                    if (!g) {
                        free(list);
                        free(pos);
                        return kt_fail(KT_ERR_OUT_OF_MEMORY, "kt_contacts_detect: contact list");
                    }
                    list = g;
                    cap *= 2;
                }
                list[k].bone = bone;
                list[k].start = start;
                list[k].end = end;
                list[k].spot = kt_vec3_zero();
                ++k;
            }
        }
    }
    free(pos);
    qsort(list, k, sizeof *list, kt__cmp_contact);
    if (k == 0) {
        free(list);
        list = NULL;
    }
    *out = list;
    *count = k;
    return KT_OK;
}

static int kt__point_index(int bone)
{
    for (int i = 0; i < KT__FOOT_POINTS; ++i)
        if (kt__foot_bones[i] == bone)
            return i;
    return -1;
}

kt_status kt_contacts_plant(const kt_motion *target, const kt_bonemap *map, double ground, const double *standing,
                            kt_contact *contacts, size_t count)
{
    if (!target || !map || (count && !contacts))
        return kt_fail(KT_ERR_INVALID_ARG, "kt_contacts_plant: NULL argument");
    kt_status s = kt__bonemap_check(target->skel, map, "kt_contacts_plant: map");
    if (s != KT_OK)
        return s;
    for (size_t c = 0; c < count; ++c)
        if (kt__point_index(contacts[c].bone) < 0 || map->joint[contacts[c].bone] < 0 ||
            contacts[c].start > contacts[c].end || contacts[c].end >= target->frame_count)
            return kt_fail(KT_ERR_INVALID_ARG,
                           "kt_contacts_plant: contact %zu (bone %d, frames %zu..%zu) is not a mapped foot point "
                           "within the %zu frames", c, contacts[c].bone, contacts[c].start, contacts[c].end,
                           target->frame_count);
    double clearance[KT_HUMANOID_BONE_COUNT];
    kt__standing_clearance(target->skel, map, standing, clearance);
    /* the foot length between the two points, from the rest pose */
    kt_xform *w = malloc(target->skel->joint_count * sizeof *w);
    double *rest = malloc(target->skel->param_count * sizeof *rest);
    if (!w || !rest) {
        free(w);
        free(rest);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "kt_contacts_plant: scratch");
    }
    kt_skeleton_rest_pose(target->skel, rest);
    kt_fk_run(target->skel, rest, w);
    double length[KT_HUMANOID_BONE_COUNT] = {0};
    for (int i = 0; i < KT__FOOT_POINTS; ++i) {
        int b = kt__foot_bones[i], p = kt__foot_partner(b);
        if (map->joint[b] >= 0 && map->joint[p] >= 0)
            length[b] = kt_vec3_norm(kt_vec3_sub(w[map->joint[b]].t, w[map->joint[p]].t));
    }
    for (size_t c = 0; c < count; ++c) {
        kt_contact *ct = &contacts[c];
        kt_fk_run(target->skel, kt_motion_pose_const(target, ct->start), w);
        kt_vec3 p = w[map->joint[ct->bone]].t;
        p.y = ground + clearance[ct->bone];
        /* the partner planted at this frame (contacts are sorted by start) */
        int partner = kt__foot_partner(ct->bone);
        const kt_contact *other = NULL;
        for (size_t d = 0; d < c; ++d)
            if (contacts[d].bone == partner && contacts[d].start <= ct->start && contacts[d].end >= ct->start)
                other = &contacts[d];
        if (other && length[ct->bone] > 0.0 && map->joint[partner] >= 0) {
            kt_vec3 q = w[map->joint[partner]].t;
            kt_vec3 h = kt_vec3_make(p.x - q.x, 0.0, p.z - q.z);
            double dy = p.y - other->spot.y, L = length[ct->bone];
            double r = L * L - dy * dy;
            if (r > 0.0 && kt_vec3_norm(h) > 1e-9) {
                h = kt_vec3_scale(kt_vec3_normalize(h), sqrt(r));
                p.x = other->spot.x + h.x;
                p.z = other->spot.z + h.z;
            }
        }
        ct->spot = p;
    }
    free(w);
    free(rest);
    return KT_OK;
}

kt_status kt_contacts_measure(const kt_motion *motion, const kt_bonemap *map, double ground, const double *standing,
                              const kt_contact *contacts, size_t count, kt_contact_metrics *out)
{
    if (!motion || !map || !out || (count && !contacts))
        return kt_fail(KT_ERR_INVALID_ARG, "kt_contacts_measure: NULL argument");
    kt_status s = kt__bonemap_check(motion->skel, map, "kt_contacts_measure: map");
    if (s != KT_OK)
        return s;
    for (size_t c = 0; c < count; ++c)
        if (kt__point_index(contacts[c].bone) < 0 || contacts[c].end >= motion->frame_count ||
            contacts[c].start > contacts[c].end)
            return kt_fail(KT_ERR_INVALID_ARG, "kt_contacts_measure: contact %zu is out of the clip", c);
    double clearance[KT_HUMANOID_BONE_COUNT];
    kt__standing_clearance(motion->skel, map, standing, clearance);
    kt_vec3 *pos = NULL;
    if ((s = kt__foot_tracks(motion, map, &pos)) != KT_OK)
        return s;
    kt_contact_metrics m = {0, 0, 0, count};
    for (size_t c = 0; c < count; ++c) {
        int i = kt__point_index(contacts[c].bone);
        double path = 0.0;
        for (size_t f = contacts[c].start + 1; f <= contacts[c].end; ++f) {
            kt_vec3 d = kt_vec3_sub(pos[f * KT__FOOT_POINTS + i], pos[(f - 1) * KT__FOOT_POINTS + i]);
            path += sqrt(d.x * d.x + d.z * d.z);
        }
        m.sliding_max = fmax(m.sliding_max, path);
        m.sliding_mean += path / (double)count;
    }
    for (size_t f = 0; f < motion->frame_count; ++f)
        for (int i = 0; i < KT__FOOT_POINTS; ++i)
            if (map->joint[kt__foot_bones[i]] >= 0)
                m.penetration =
                    fmax(m.penetration, ground + clearance[kt__foot_bones[i]] - pos[f * KT__FOOT_POINTS + i].y);
    free(pos);
    *out = m;
    return KT_OK;
}

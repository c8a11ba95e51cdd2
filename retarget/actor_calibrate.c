/* retarget/actor_calibrate.c: actor calibration set-up and outputs (actor_calibrate.h):
 * the window, the initial per-frame solve, the observations, the figures before and
 * after; the problem itself is solved in actor_calibrate_ceres.cc. */
#include "retarget/actor_calibrate.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "core/clock.h"
#include "retarget/actor.h"
#include "retarget/actor_calibrate_internal.h"
#include "solver/fk.h"

/* actor_solve.h's default natural_weight. */
#define KT__NATURAL_WEIGHT_DEFAULT 0.01
/* The joint-limit penalty (actor_calibrate_ceres.cc): its slope, 1 / this per rad (m for
 * prismatic DoFs) beyond a limit, and the width of its quadratic zone (pseudo-Huber,
 * linear beyond): 1 deg beyond a limit costs as much as a sample one position sigma off. */
#define KT__LIMIT_SIGMA 1e-2

static kt_status kt__resolve(const kt_actor_calibrate_options *in, kt_actor_calibrate_options *o)
{
    static const kt_actor_calibrate_options zero;
    *o = in ? *in : zero;
    const double v[] = {o->height, o->position_sigma, o->orientation_sigma, o->scale_sigma,
                        o->offset_sigma, o->rotation_sigma, o->loss_scale};
    const char *names[] = {"height", "position_sigma", "orientation_sigma", "scale_sigma",
                           "offset_sigma", "rotation_sigma", "loss_scale"};
    for (size_t i = 0; i < sizeof v / sizeof v[0]; ++i)
        if (!isfinite(v[i]) || v[i] < 0.0)
            return kt_fail(KT_ERR_INVALID_ARG, "actor_calibrate: options.%s = %g, expected finite and >= 0 (0: default)",
                           names[i], v[i]);
    if (o->max_iterations < 0)
        return kt_fail(KT_ERR_INVALID_ARG, "actor_calibrate: options.max_iterations = %d, expected >= 0",
                       o->max_iterations);
    if ((int)o->loss < KT_CERES_LOSS_NONE || (int)o->loss > KT_CERES_LOSS_CAUCHY)
        return kt_fail(KT_ERR_INVALID_ARG, "actor_calibrate: options.loss = %d, expected a kt_ceres_loss", (int)o->loss);
    if (o->frames == NULL && o->frame_count != 0)
        return kt_fail(KT_ERR_INVALID_ARG, "actor_calibrate: options.frame_count %zu without frames", o->frame_count);
    if (o->max_frames == 0) o->max_frames = 40;
    if (o->height == 0.0) o->height = KT_HUMANOID_DEFAULT_HEIGHT;
    if (o->position_sigma == 0.0) o->position_sigma = 0.01;
    if (o->orientation_sigma == 0.0) o->orientation_sigma = 0.05;
    if (o->scale_sigma == 0.0) o->scale_sigma = 0.2;
    if (o->offset_sigma == 0.0) o->offset_sigma = 0.05;
    if (o->rotation_sigma == 0.0) o->rotation_sigma = 0.5;
    if (o->loss == KT_CERES_LOSS_NONE) o->loss = KT_CERES_LOSS_HUBER;
    if (o->no_loss) o->loss = KT_CERES_LOSS_NONE;
    if (o->loss_scale == 0.0) o->loss_scale = 2.0;
    if (o->max_iterations == 0) o->max_iterations = 100;
    return KT_OK;
}

/* Position RMS / max and orientation RMS of the observations at `poses` on `skel`. */
static void kt__figures(const kt_skeleton *skel, const double *poses, const kt__calib_item *items,
                        const kt__calib_obs *obs, size_t nobs, kt_xform *world, double *rms, double *max,
                        double *orms)
{
    double sp = 0.0, so = 0.0, mx = 0.0;
    size_t no = 0, last = (size_t)-1;
    for (size_t i = 0; i < nobs; ++i) {
        const kt__calib_obs *o = &obs[i];
        const kt__calib_item *it = &items[o->item];
        if (o->frame != last) {
            kt_fk_run(skel, poses + o->frame * skel->param_count, world);
            last = o->frame;
        }
        kt_xform local = kt_xform_make(kt_vec3_make(it->t[0], it->t[1], it->t[2]),
                                       kt_quat_normalize(kt_quat_make(it->q[0], it->q[1], it->q[2], it->q[3])));
        kt_xform w = kt_fk_attached(world, it->joint, local);
        double d = kt_vec3_norm(kt_vec3_sub(w.t, kt_vec3_make(o->p[0], o->p[1], o->p[2])));
        sp += d * d;
        if (d > mx)
            mx = d;
        if (it->is_tag && o->has_orientation) {
            double a = kt_quat_angle_between(w.q, kt_quat_make(o->q[0], o->q[1], o->q[2], o->q[3]));
            so += a * a;
            no++;
        }
    }
    *rms = nobs ? sqrt(sp / (double)nobs) : 0.0;
    *max = mx;
    *orms = no ? sqrt(so / (double)no) : 0.0;
}

kt_status kt_actor_calibrate(const kt_marker_tracks *tracks, const kt_markerset *ms,
                             const kt_actor_calibrate_options *options, kt_markerset **out_ms,
                             kt_skeleton **out_skel, kt_actor_calibration *report)
{
    if (!tracks || !ms || (!out_ms && !out_skel && !report))
        return kt_fail(KT_ERR_INVALID_ARG, "kt_actor_calibrate: tracks, markerset and an output are required");
    const double t0 = kt_clock_seconds();
    kt_actor_calibrate_options o;
    kt_status st = kt__resolve(options, &o);
    if (st != KT_OK)
        return st;
    if (tracks->frame_count < 2)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_actor_calibrate: %zu frames, expected at least 2", tracks->frame_count);
    for (size_t i = 0; i < o.frame_count; ++i)
        if (o.frames[i] >= tracks->frame_count)
            return kt_fail(KT_ERR_INVALID_ARG, "kt_actor_calibrate: window frame %zu (entry %zu) of %zu", o.frames[i], i,
                           tracks->frame_count);

    kt_skeleton *skel = NULL, *scaled = NULL;
    kt_actor_binding *b = NULL;
    kt_motion *init = NULL;
    kt_markerset *cal = NULL;
    size_t *window = NULL;
    int *group = NULL;
    double *scales = NULL, *poses = NULL;
    kt__calib_item *items = NULL;
    kt__calib_obs *obs = NULL;
    kt_xform *world = NULL;
    size_t nwin = 0, nobs = 0;
    kt_actor_calibration rep;
    memset(&rep, 0, sizeof rep);
    rep.height = o.height;

    if ((st = kt_humanoid_create_scaled(o.height, NULL, &skel)) != KT_OK)
        goto done;
    if ((st = kt_actor_bind(tracks, ms, skel, &b)) != KT_OK)
        goto done;
    if ((st = kt_actor_solve_clip(skel, b, tracks, &o.solve, &init, NULL, NULL)) != KT_OK)
        goto done;

    /* The window. */
    window = malloc((o.frame_count ? o.frame_count : tracks->frame_count) * sizeof *window);
    group = malloc(skel->joint_count * sizeof *group);
    scales = malloc(skel->joint_count * sizeof *scales);
    items = calloc(b->count, sizeof *items);
    world = malloc(skel->joint_count * sizeof *world);
    if (!window || !group || !scales || !items || !world) {
        st = kt_fail(KT_ERR_OUT_OF_MEMORY, "kt_actor_calibrate: out of memory");
        goto done;
    }
    if (o.frames) {
        memcpy(window, o.frames, o.frame_count * sizeof *window);
        nwin = o.frame_count;
    } else {
        size_t stride = (tracks->frame_count + o.max_frames - 1) / o.max_frames;
        for (size_t f = 0; f < tracks->frame_count; f += stride)
            window[nwin++] = f;
    }
    poses = malloc(nwin * skel->param_count * sizeof *poses);
    obs = malloc(nwin * b->count * sizeof *obs);
    if (!poses || !obs) {
        st = kt_fail(KT_ERR_OUT_OF_MEMORY, "kt_actor_calibrate: out of memory");
        goto done;
    }
    for (size_t k = 0; k < nwin; ++k)
        memcpy(poses + k * skel->param_count, kt_motion_pose_const(init, window[k]),
               skel->param_count * sizeof *poses);

    /* Scale unknowns: one per joint that carries a segment (has children); mirrored
     * bones share the left one's when symmetric. */
    size_t ngroups = 0;
    for (size_t j = 0; j < skel->joint_count; ++j)
        group[j] = -1;
    for (size_t j = 0; j < skel->joint_count; ++j) {
        int has_child = skel->subtree_end[j] > j + 1;
        if (!has_child)
            continue;
        int m = kt_humanoid_bone_mirror(j);
        if (o.symmetric && m >= 0 && (size_t)m < j && group[m] >= 0)
            group[j] = group[m];
        else {
            group[j] = (int)ngroups;
            scales[ngroups++] = 1.0;
        }
    }

    /* Items and observations. */
    for (size_t i = 0; i < b->count; ++i) {
        const kt_actor_bound *e = &b->items[i];
        kt__calib_item *it = &items[i];
        it->joint = e->joint;
        it->is_tag = e->is_tag;
        it->t[0] = e->local.t.x, it->t[1] = e->local.t.y, it->t[2] = e->local.t.z;
        kt_quat q = kt_quat_normalize(e->local.q);
        it->q[0] = q.x, it->q[1] = q.y, it->q[2] = q.z, it->q[3] = q.w;
        it->fixed = o.fix_given && (e->is_tag ? !ms->tags[e->item].calibrate : e->has_offset);
        it->sw_offset = 1.0 / o.offset_sigma;
        it->sw_rotation = 1.0 / o.rotation_sigma;
    }
    for (size_t k = 0; k < nwin; ++k) {
        int counted = 0;
        kt_fk_run(skel, poses + k * skel->param_count, world);
        for (size_t i = 0; i < b->count; ++i) {
            const kt_marker_sample *sm = kt_marker_tracks_at_const(tracks, window[k], b->items[i].track);
            if (!(sm->flags & KT_SAMPLE_VALID) || !(sm->confidence > 0.0f))
                continue;
            kt__calib_obs *ob = &obs[nobs++];
            const double conf = sm->confidence > 1.0f ? 1.0 : (double)sm->confidence;
            const double sigma = sm->std_dev > 0.0f ? (double)sm->std_dev : o.position_sigma;
            ob->frame = k;
            ob->item = i;
            ob->p[0] = sm->position.x, ob->p[1] = sm->position.y, ob->p[2] = sm->position.z;
            ob->has_orientation = b->items[i].is_tag && (sm->flags & KT_SAMPLE_HAS_ORIENTATION);
            ob->q[0] = sm->orientation.x, ob->q[1] = sm->orientation.y, ob->q[2] = sm->orientation.z;
            ob->q[3] = sm->orientation.w;
            ob->sw_position = sqrt(conf) / sigma;
            ob->sw_orientation = sqrt(conf) / o.orientation_sigma;
            counted = 1;
            /* A marker without an offset starts at the mean of its samples in the bone frame. */
            if (!b->items[i].is_tag && !b->items[i].has_offset) {
                kt_vec3 l = kt_quat_rotate(kt_quat_conj(world[b->items[i].joint].q),
                                           kt_vec3_sub(sm->position, world[b->items[i].joint].t));
                items[i].t0[0] += l.x, items[i].t0[1] += l.y, items[i].t0[2] += l.z;
                items[i].q0[3] += 1.0; /* count, replaced below */
            }
        }
        (void)counted;
    }
    for (size_t i = 0; i < b->count; ++i) {
        kt__calib_item *it = &items[i];
        if (!b->items[i].is_tag && !b->items[i].has_offset && it->q0[3] > 0.0) {
            for (int k = 0; k < 3; ++k)
                it->t[k] = it->t0[k] / it->q0[3];
            it->sw_offset = 1.0 / (4.0 * o.offset_sigma); /* a looser prior: the centre is only an estimate */
        }
        memcpy(it->t0, it->t, sizeof it->t);
        memcpy(it->q0, it->q, sizeof it->q);
    }
    {
        size_t frames_with = 0, last = (size_t)-1;
        for (size_t i = 0; i < nobs; ++i)
            if (obs[i].frame != last)
                frames_with++, last = obs[i].frame;
        if (frames_with < 2) {
            st = kt_fail(KT_ERR_INVALID_ARG, "kt_actor_calibrate: %zu window frames with samples, expected >= 2",
                         frames_with);
            goto done;
        }
    }
    kt__figures(skel, poses, items, obs, nobs, world, &rep.rms_before, &rep.max_before, &rep.orientation_rms_before);

    kt__calib_problem p;
    memset(&p, 0, sizeof p);
    p.skel = skel;
    p.scale_group = group;
    p.group_count = ngroups;
    p.scales = scales;
    p.sw_scale = 1.0 / o.scale_sigma;
    /* The per-frame solve's natural-pose term and joint limits (actor_solve.h), so the
     * window poses are ones the solve can reach on the calibrated actor. */
    {
        double nat = o.solve.natural_weight == 0.0 ? KT__NATURAL_WEIGHT_DEFAULT : o.solve.natural_weight;
        p.sw_natural = nat > 0.0 ? sqrt(nat) : 0.0;
        p.sw_limit = o.solve.ik.ignore_limits ? 0.0 : 1.0 / KT__LIMIT_SIGMA;
        p.limit_eps = KT__LIMIT_SIGMA;
    }
    p.fix_scales = o.fix_scales;
    p.frame_count = nwin;
    p.poses = poses;
    p.item_count = b->count;
    p.items = items;
    p.obs_count = nobs;
    p.obs = obs;
    p.loss = o.loss;
    p.loss_scale = o.loss_scale;
    p.max_iterations = o.max_iterations;
    if ((st = kt__actor_calibrate_ceres(&p)) != KT_OK)
        goto done;
    for (size_t j = 0; j < KT_HUMANOID_BONE_COUNT; ++j)
        rep.segment_scale[j] = group[j] >= 0 ? scales[group[j]] : 1.0;
    if ((st = kt_humanoid_create_scaled(o.height, rep.segment_scale, &scaled)) != KT_OK)
        goto done;
    for (size_t k = 0; k < nwin; ++k)
        kt_pose_normalize(scaled, poses + k * scaled->param_count);
    for (size_t i = 0; i < b->count; ++i) {
        kt_quat q = kt_quat_normalize(kt_quat_make(items[i].q[0], items[i].q[1], items[i].q[2], items[i].q[3]));
        items[i].q[0] = q.x, items[i].q[1] = q.y, items[i].q[2] = q.z, items[i].q[3] = q.w;
    }
    kt__figures(scaled, poses, items, obs, nobs, world, &rep.rms_after, &rep.max_after, &rep.orientation_rms_after);
    rep.frames = nwin;
    rep.observations = nobs;
    rep.iterations = p.iterations;
    rep.converged = p.converged;
    rep.initial_cost = p.initial_cost;
    rep.final_cost = p.final_cost;
    rep.solve_seconds = p.seconds;
    memcpy(rep.message, p.message, sizeof rep.message);
    rep.message[sizeof rep.message - 1] = '\0';

    if (out_ms) {
        if ((st = kt_markerset_clone(ms, &cal)) != KT_OK)
            goto done;
        for (size_t i = 0; i < b->count; ++i) {
            const kt_actor_bound *e = &b->items[i];
            kt_vec3 t = kt_vec3_make(items[i].t[0], items[i].t[1], items[i].t[2]);
            if (e->is_tag) {
                cal->tags[e->item].pose =
                    kt_xform_make(t, kt_quat_make(items[i].q[0], items[i].q[1], items[i].q[2], items[i].q[3]));
            } else {
                cal->markers[e->item].offset = t;
                cal->markers[e->item].has_offset = 1;
            }
        }
    }
    rep.seconds = kt_clock_seconds() - t0;
    if (out_ms)
        *out_ms = cal, cal = NULL;
    if (out_skel)
        *out_skel = scaled, scaled = NULL;
    if (report)
        *report = rep;
done:
    kt_markerset_destroy(cal);
    kt_skeleton_destroy(scaled);
    kt_skeleton_destroy(skel);
    kt_actor_binding_destroy(b);
    kt_motion_destroy(init);
    free(window);
    free(group);
    free(scales);
    free(poses);
    free(items);
    free(obs);
    free(world);
    return st;
}

/* retarget/retarget.c: transfer, then contacts and effector keys as hard targets of one
 * KKT IK job per frame (retarget.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "retarget/retarget.h"
#include "retarget/transfer_internal.h"
#include "solver/fk.h"

/* Soft weight of blending and lifting targets, relative to the pose weight: stiff
 * enough to follow their path to well under a millimetre, soft enough to give way where
 * they conflict with a hard target on the same foot. */
#define KT__BLEND_STIFFNESS 1e4
/* Natural-pose weight of the root translation relative to the joint angles'. */
#define KT__ROOT_WEIGHT 100.0

void kt_retarget_report_free(kt_retarget_report *r)
{
    if (!r)
        return;
    free(r->frames);
    free(r->contacts);
    r->frames = NULL;
    r->contacts = NULL;
}

static double kt__smooth(double u) { return u <= 0.0 ? 0.0 : (u >= 1.0 ? 1.0 : u * u * (3.0 - 2.0 * u)); }

typedef struct kt__solve {
    const kt_skeleton *skel;
    const kt_bonemap *map;
    const kt_motion *plain;         /* the transferred clip */
    const kt_contact *contacts;
    size_t contact_count;
    const kt_effector_keys *keys;
    double pose_weight, effector_weight, prior_weight, blend_frames, blend_weight, reach;
    double ground, clearance[KT_HUMANOID_BONE_COUNT];
    double foot_length[KT_HUMANOID_BONE_COUNT]; /* rest distance of a foot point to its partner */
    int prev_solved;                /* the previous frame was solved */
    int hold_ground;                /* contacts on: foot points are kept above the ground */
    int demote_keys;                /* nonzero: held keys go in as stiff soft targets */
    kt_ik_options ik;
    kt_ik_workspace *ws;
    kt_ik_target *targets;          /* [capacity] */
    size_t capacity;
    kt_xform *world;                /* [joint_count] */
    double *natural_weights;        /* [dof_count] */
} kt__solve;

static void kt__push(kt__solve *S, size_t *n, kt_ik_target t)
{
    if (*n < S->capacity)
        S->targets[(*n)++] = t;
}

static kt_ik_target kt__position(size_t joint, kt_vec3 p, double weight, int hard)
{
    kt_ik_target t;
    memset(&t, 0, sizeof t);
    t.joint = joint;
    t.flags = KT_IK_POSITION;
    t.local = kt_xform_identity();
    t.position = p;
    t.orientation = kt_quat_identity();
    t.position_weight = weight;
    t.hard = hard;
    return t;
}

/* Builds frame f's targets from the transferred pose's world frames S->world; returns
 * how many (hard ones counted in *hard). Blending targets move from the free
 * (transferred) trajectory to the held one by the smoothstep share s, with a stiff soft
 * weight, so a blend never pulls a swinging limb toward a far-away spot. */
static size_t kt__frame_targets(kt__solve *S, size_t f, size_t *hard)
{
    size_t n = 0;
    *hard = 0;
    enum { NONE, HELD, BLEND, LIFT } kind[KT__FOOT_POINTS];
    kt_vec3 want[KT__FOOT_POINTS], shift[KT__FOOT_POINTS];
    for (int i = 0; i < KT__FOOT_POINTS; ++i) {
        int bone = kt__foot_bones[i];
        kind[i] = NONE;
        shift[i] = kt_vec3_zero();
        if (S->map->joint[bone] < 0)
            continue;
        kt_vec3 free_p = S->world[S->map->joint[bone]].t;
        double floor_y = S->ground + S->clearance[bone];
        double best = INFINITY;
        const kt_contact *near = NULL;
        for (size_t c = 0; c < S->contact_count; ++c) {
            const kt_contact *ct = &S->contacts[c];
            if (ct->bone != bone)
                continue;
            double d = f < ct->start ? (double)(ct->start - f) : (f > ct->end ? (double)(f - ct->end) : 0.0);
            if (d < best) {
                best = d;
                near = ct;
            }
        }
        if (near && best == 0.0) {
            kind[i] = HELD;
            want[i] = near->spot;
        } else if (near && best < S->blend_frames) {
            kind[i] = BLEND;
            want[i] = kt_vec3_lerp(free_p, near->spot, kt__smooth(1.0 - best / S->blend_frames));
            want[i].y = fmax(want[i].y, floor_y);
        } else if (S->hold_ground && free_p.y < floor_y) {
            kind[i] = LIFT; /* a free foot point below the ground is lifted onto it */
            want[i] = kt_vec3_make(free_p.x, floor_y, free_p.z);
        }
        if (kind[i] == HELD || kind[i] == BLEND)
            shift[i] = kt_vec3_make(want[i].x - free_p.x, 0.0, want[i].z - free_p.z);
    }
    for (int i = 0; i < KT__FOOT_POINTS; ++i) {
        if (kind[i] == NONE)
            continue;
        int partner = kt__foot_partner(kt__foot_bones[i]);
        for (int k = 0; kind[i] == LIFT && k < KT__FOOT_POINTS; ++k)
            if (kt__foot_bones[k] == partner) {
                /* a lifted point moves along with its foot's held or blending point, or the
                 * two targets would ask for another foot length (and turn the foot) */
                want[i].x += shift[k].x;
                want[i].z += shift[k].z;
            }
        int h = kind[i] == HELD;
        kt__push(S, &n, kt__position((size_t)S->map->joint[kt__foot_bones[i]], want[i], h ? 1.0 : S->blend_weight, h));
        *hard += (size_t)h;
    }
    double t = (double)f / S->plain->frame_rate, dt = 1.0 / S->plain->frame_rate;
    for (size_t e = 0; e < kt_effector_keys_count(S->keys); ++e) {
        kt_effector_sample smp;
        kt_effector_keys_eval(S->keys, e, t, dt, &smp);
        if (!(smp.weight > 0.0))
            continue;
        size_t joint = (size_t)S->map->joint[kt_effector_keys_bone(S->keys, e)];
        int h = smp.weight >= 1.0 && !S->demote_keys;
        kt_vec3 p = smp.weight >= 1.0 ? smp.position : kt_vec3_lerp(S->world[joint].t, smp.position, smp.weight);
        kt_ik_target tg = kt__position(joint, p, h ? 1.0 : S->blend_weight, h);
        if (smp.has_orientation) {
            tg.flags |= KT_IK_ORIENTATION;
            tg.orientation = smp.weight >= 1.0 ? smp.orientation : kt_quat_slerp(S->world[joint].q, smp.orientation, smp.weight);
            tg.orientation_weight = tg.position_weight;
        }
        kt__push(S, &n, tg);
        *hard += (size_t)h;
    }
    return n;
}

/* Solves frame f into params (starting from the transferred pose). */
static void kt__solve_frame_once(kt__solve *S, size_t f, const double *prev, double *params, kt_retarget_frame *fr,
                                 int retry)
{
    const double *plain = kt_motion_pose_const(S->plain, f);
    size_t hard = 0;
    kt_fk_run(S->skel, plain, S->world);
    size_t n = kt__frame_targets(S, f, &hard);
    memset(fr, 0, sizeof *fr);
    memcpy(params, plain, S->skel->param_count * sizeof *params);
    if (n == 0)
        return;
    /* Warm start from the previous frame's solution when it was solved: a held hand stays
     * near its key from frame to frame, while the transferred pose may be far away in
     * another branch of the arm (kt_ik still takes its own seed when that is better). */
    if (prev && S->prev_solved)
        memcpy(params, prev, S->skel->param_count * sizeof *params);
    /* the transferred hands and head, softly, unless keyed */
    static const int soft_bones[3] = {KT_HUMANOID_LEFT_HAND, KT_HUMANOID_RIGHT_HAND, KT_HUMANOID_HEAD};
    for (int i = 0; i < 3; ++i) {
        int j = S->map->joint[soft_bones[i]], keyed = 0;
        for (size_t e = 0; e < kt_effector_keys_count(S->keys); ++e)
            keyed |= kt_effector_keys_bone(S->keys, e) == soft_bones[i];
        if (j >= 0 && !keyed)
            kt__push(S, &n, kt__position((size_t)j, S->world[j].t, S->effector_weight, 0));
    }
    kt_ik_report rep;
    kt_ik_job job;
    memset(&job, 0, sizeof job);
    job.skel = S->skel;
    job.targets = S->targets;
    job.target_count = n;
    job.natural_pose = plain;
    job.natural_weights = S->natural_weights;
    job.natural_weight = S->pose_weight;
    job.prior_pose = prev && S->prior_weight > 0.0 ? prev : NULL;
    job.prior_weight = job.prior_pose ? S->prior_weight : 0.0;
    job.options = S->ik;
    job.ws = S->ws;
    job.params = params;
    job.report = &rep;
    if (kt_ik_job_run(&job) != KT_OK) {
        /* a job rejected here (e.g. more hard rows than DoFs) keeps the transferred pose */
        memcpy(params, plain, S->skel->param_count * sizeof *params);
        fr->unreachable = 1;
        fr->hard_residual = INFINITY;
        return;
    }
    /* A foot point the solve pushed below the ground is held on it, hard, where it is
     * (one more solve; a frame rarely needs it). When the other point of the same foot is
     * held hard, the foot is rigid between them: the lifted point goes where the sphere
     * of the foot's length about the held point meets the ground plane, toward where it
     * was, or it would ask for a longer foot and leave the frame unreachable. */
    kt_fk_run(S->skel, params, S->world);
    size_t lifted = 0;
    for (int i = 0; i < KT__FOOT_POINTS && S->hold_ground; ++i) {
        int bone = kt__foot_bones[i], j = S->map->joint[bone];
        if (j < 0)
            continue;
        double floor_y = S->ground + S->clearance[bone];
        int pj = kt__foot_partner(bone) >= 0 ? S->map->joint[kt__foot_partner(bone)] : -1;
        const kt_ik_target *other = NULL;
        int held = 0;
        for (size_t k = 0; k < n; ++k) {
            if (!S->targets[k].hard)
                continue;
            held |= S->targets[k].joint == (size_t)j;
            if (pj >= 0 && S->targets[k].joint == (size_t)pj)
                other = &S->targets[k];
        }
        if (held || !(S->world[j].t.y < floor_y - 1e-9))
            continue;
        kt_vec3 p = S->world[j].t;
        p.y = floor_y;
        if (other) {
            double L = S->foot_length[bone], dy = floor_y - other->position.y, r = L * L - dy * dy;
            kt_vec3 h = kt_vec3_make(p.x - other->position.x, 0.0, p.z - other->position.z);
            if ((other->flags & KT_IK_ORIENTATION) || !(r > 0.0) || !(kt_vec3_norm(h) > 1e-9))
                continue; /* the held partner fixes this point, or leaves no spot on the ground */
            h = kt_vec3_scale(kt_vec3_normalize(h), sqrt(r));
            p.x = other->position.x + h.x;
            p.z = other->position.z + h.z;
        }
        kt__push(S, &n, kt__position((size_t)j, p, 1.0, 1));
        ++hard;
        ++lifted;
    }
    if (lifted) {
        int first = rep.iterations;
        job.target_count = n;
        kt_ik_job_run(&job);
        rep.iterations += first;
    }
    fr->solved = 1;
    fr->iterations = rep.iterations;
    fr->hard_targets = hard;
    kt_fk_run(S->skel, params, S->world);
    double sum = 0.0;
    size_t soft = 0;
    for (size_t i = 0; i < n; ++i) {
        const kt_ik_target *t = &S->targets[i];
        double e = kt_vec3_norm(kt_vec3_sub(S->world[t->joint].t, t->position));
        if (t->hard) {
            fr->hard_residual = fmax(fr->hard_residual, e);
            if (t->flags & KT_IK_ORIENTATION)
                fr->hard_residual = fmax(fr->hard_residual, kt_quat_angle_between(S->world[t->joint].q, t->orientation));
        } else {
            sum += e * e;
            ++soft;
        }
    }
    fr->soft_rms = soft ? sqrt(sum / (double)soft) : 0.0;
    fr->unreachable = fr->hard_residual > S->reach;
    if (fr->unreachable && !retry) {
        /* An unreachable key must not drag the planted feet with it: the keys become stiff
         * soft targets (reached as closely as the body allows) and the frame is solved
         * again; the frame stays flagged with the keys' residual. */
        kt_retarget_frame again;
        double residual = fr->hard_residual;
        S->demote_keys = 1;
        kt__solve_frame_once(S, f, prev, params, &again, 1);
        S->demote_keys = 0;
        again.unreachable = 1;
        again.hard_residual = residual;
        again.iterations += fr->iterations;
        *fr = again;
    }
}

static void kt__solve_frame(kt__solve *S, size_t f, const double *prev, double *params, kt_retarget_frame *fr)
{
    kt__solve_frame_once(S, f, prev, params, fr, 0);
}

static double kt__def(double v, double d) { return v == 0.0 ? d : v; }

kt_status kt_retarget_run(const kt_motion *source, const kt_bonemap *source_map, const kt_skeleton *target,
                          const kt_bonemap *target_map, const kt_retarget_options *options, kt_motion **out,
                          kt_retarget_report *report)
{
    if (!source || !source_map || !target || !target_map || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_retarget_run: NULL argument");
    kt_retarget_options o;
    memset(&o, 0, sizeof o);
    if (options)
        o = *options;
    double pw = kt__def(o.pose_weight, 1.0), ew = kt__def(o.effector_weight, 10.0), bt = kt__def(o.blend_time, 0.1);
    double reach = kt__def(o.reach_tolerance, 1e-6);
    if (!(pw > 0.0) || !isfinite(pw) || !(ew >= 0.0) || !isfinite(ew) || !(o.prior_weight >= 0.0) ||
        !isfinite(o.prior_weight) || !isfinite(bt) || !(reach > 0.0))
        return kt_fail(KT_ERR_INVALID_ARG,
                       "kt_retarget_run: weights must be finite, pose > 0, effector and prior >= 0, reach tolerance "
                       "> 0 (got pose %g, effector %g, prior %g, blend %g, reach %g)", pw, ew, o.prior_weight, bt,
                       reach);

    kt_effector_keys *owned_keys = NULL;
    const kt_effector_keys *keys = o.keys;
    kt_status s = KT_OK;
    if (!keys && o.keys_path) {
        if ((s = kt_effector_keys_read(o.keys_path, &owned_keys)) != KT_OK)
            return s;
        keys = owned_keys;
    }
    for (size_t e = 0; e < kt_effector_keys_count(keys); ++e) {
        int b = kt_effector_keys_bone(keys, e);
        if (target_map->joint[b] < 0) {
            kt_effector_keys_destroy(owned_keys);
            return kt_fail(KT_ERR_INVALID_ARG, "kt_retarget_run: effector keys on '%s', which the target map leaves "
                           "unmapped", kt_humanoid_bone_name((size_t)b));
        }
    }

    kt_transfer_report trep;
    kt_motion *plain = NULL, *m = NULL;
    kt_contact *contacts = NULL;
    size_t contact_count = 0;
    kt_retarget_frame *frames = NULL;
    kt__solve S;
    memset(&S, 0, sizeof S);
    if ((s = kt_transfer_run(source, source_map, target, target_map, &o.transfer, &plain, &trep)) != KT_OK)
        goto done;
    if (o.contacts) {
        if ((s = kt_contacts_detect(source, source_map, o.transfer.source_reference, trep.ground, &o.contact,
                                    &contacts, &contact_count)) != KT_OK ||
            (s = kt_contacts_plant(plain, target_map, trep.ground, trep.target_clearance, contacts, contact_count)) !=
                KT_OK)
            goto done;
    }
    if ((s = kt_motion_create(plain->skel, plain->frame_rate, plain->frame_count, &m)) != KT_OK ||
        (s = kt_ik_workspace_create(m->skel, &S.ws)) != KT_OK)
        goto done;
    S.capacity = 2 * KT__FOOT_POINTS + kt_effector_keys_count(keys) + 3;
    S.targets = malloc(S.capacity * sizeof *S.targets);
    S.world = malloc(m->skel->joint_count * sizeof *S.world);
    S.natural_weights = malloc(m->skel->dof_count * sizeof *S.natural_weights);
    frames = calloc(m->frame_count, sizeof *frames);
    if (!S.targets || !S.world || !S.natural_weights || !frames) {
        s = kt_fail(KT_ERR_OUT_OF_MEMORY, "kt_retarget_run: per-run scratch for %zu frames", m->frame_count);
        goto done;
    }
    S.skel = m->skel;
    S.map = target_map;
    S.plain = plain;
    S.contacts = contacts;
    S.contact_count = contact_count;
    S.keys = keys;
    S.pose_weight = pw;
    S.effector_weight = ew;
    S.prior_weight = o.prior_weight;
    S.blend_frames = bt > 0.0 ? bt * plain->frame_rate + 1.0 : 0.0;
    S.reach = reach;
    S.blend_weight = KT__BLEND_STIFFNESS * pw;
    /* The free joints' translations (the hips' path) weigh more than joint angles, so a
     * held foot bends the leg rather than dragging the body behind the transferred path. */
    for (size_t d = 0; d < m->skel->dof_count; ++d) {
        const kt_joint *jt = &m->skel->joints[m->skel->dof_joint[d]];
        S.natural_weights[d] = jt->type == KT_JOINT_FREE && d < jt->dof_offset + 3 ? KT__ROOT_WEIGHT * pw : pw;
    }
    S.ground = trep.ground;
    S.hold_ground = o.contacts;
    kt_skeleton_rest_pose(m->skel, kt_motion_pose(m, 0)); /* frame 0 is solved below */
    kt_fk_run(m->skel, kt_motion_pose_const(m, 0), S.world);
    for (int i = 0; i < KT__FOOT_POINTS; ++i) {
        int b = kt__foot_bones[i], p = kt__foot_partner(b);
        if (target_map->joint[b] >= 0 && target_map->joint[p] >= 0)
            S.foot_length[b] = kt_vec3_norm(kt_vec3_sub(S.world[target_map->joint[b]].t, S.world[target_map->joint[p]].t));
    }
    memcpy(S.clearance, trep.target_clearance, sizeof S.clearance);
    S.ik = o.ik;

    size_t unreachable = 0;
    double hard_max = 0.0;
    int it_max = 0;
    for (size_t f = 0; f < m->frame_count; ++f) {
        kt__solve_frame(&S, f, f > 0 ? kt_motion_pose_const(m, f - 1) : NULL, kt_motion_pose(m, f), &frames[f]);
        S.prev_solved = frames[f].solved;
        unreachable += (size_t)frames[f].unreachable;
        hard_max = fmax(hard_max, frames[f].hard_residual);
        it_max = frames[f].iterations > it_max ? frames[f].iterations : it_max;
    }
    kt_motion_make_continuous(m);

    if (report) {
        kt_retarget_report r;
        memset(&r, 0, sizeof r);
        r.transfer = trep;
        if ((s = kt_contacts_measure(plain, target_map, trep.ground, trep.target_clearance, contacts, contact_count,
                                        &r.before)) != KT_OK ||
            (s = kt_contacts_measure(m, target_map, trep.ground, trep.target_clearance, contacts, contact_count,
                                        &r.after)) != KT_OK)
            goto done;
        r.frames = frames;
        r.frame_count = m->frame_count;
        r.contacts = contacts;
        r.contact_count = contact_count;
        r.unreachable_frames = unreachable;
        r.hard_residual_max = hard_max;
        r.iterations_max = it_max;
        *report = r;
        frames = NULL;
        contacts = NULL;
    }
    *out = m;
    m = NULL;
done:
    kt_motion_destroy(m);
    kt_motion_destroy(plain);
    kt_ik_workspace_destroy(S.ws);
    free(S.targets);
    free(S.world);
    free(S.natural_weights);
    free(frames);
    free(contacts);
    kt_effector_keys_destroy(owned_keys);
    return s;
}

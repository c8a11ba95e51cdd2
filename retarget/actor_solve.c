/* retarget/actor_solve.c: the per-frame actor solve (actor_solve.h): targets from the
 * bound samples, IRLS passes over kt_ik_job_run, the OpenSim-style report. */
#include "retarget/actor_solve.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "core/clock.h"
#include "solver/fk.h"

struct kt_actor_solver {
    const kt_skeleton *skel;
    const kt_actor_binding *binding;
    kt_actor_solve_options opt; /* resolved defaults */
    kt_ik_workspace *ws;
    kt_ik_target *targets;  /* [binding->count] */
    size_t *target_item;    /* [binding->count]: the binding item of each target */
    double *base_pw, *base_ow; /* [binding->count]: weights before robust reweighting */
    double *robust_pw, *robust_ow; /* [binding->count]: the final robust factors */
    kt_xform *world;        /* [joint_count] */
};

static kt_status kt__resolve(const kt_actor_solve_options *in, kt_actor_solve_options *o)
{
    static const kt_actor_solve_options zero;
    *o = in ? *in : zero;
    const double v[] = {o->position_sigma, o->orientation_sigma, o->robust_scale, o->robust_orientation_scale};
    const char *names[] = {"position_sigma", "orientation_sigma", "robust_scale", "robust_orientation_scale"};
    for (size_t i = 0; i < 4; ++i)
        if (!isfinite(v[i]) || v[i] < 0.0)
            return kt_fail(KT_ERR_INVALID_ARG, "actor_solve: options.%s = %g, expected finite and >= 0 (0: default)",
                           names[i], v[i]);
    if (!isfinite(o->prior_weight) || !isfinite(o->natural_weight))
        return kt_fail(KT_ERR_INVALID_ARG, "actor_solve: options.prior_weight / natural_weight must be finite");
    if (o->robust_passes < 0)
        return kt_fail(KT_ERR_INVALID_ARG, "actor_solve: options.robust_passes = %d, expected >= 0", o->robust_passes);
    if ((int)o->robust < KT_ACTOR_ROBUST_DEFAULT || (int)o->robust > KT_ACTOR_ROBUST_CAUCHY)
        return kt_fail(KT_ERR_INVALID_ARG, "actor_solve: options.robust = %d, expected a kt_actor_robust",
                       (int)o->robust);
    if (o->position_sigma == 0.0) o->position_sigma = 0.01;
    if (o->orientation_sigma == 0.0) o->orientation_sigma = 0.05;
    if (o->prior_weight == 0.0) o->prior_weight = 10.0;
    if (o->prior_weight < 0.0) o->prior_weight = 0.0;
    if (o->natural_weight == 0.0) o->natural_weight = 0.01;
    if (o->natural_weight < 0.0) o->natural_weight = 0.0;
    if (o->robust == KT_ACTOR_ROBUST_DEFAULT) o->robust = KT_ACTOR_ROBUST_CAUCHY;
    if (o->robust_scale == 0.0) o->robust_scale = 0.02;
    if (o->robust_orientation_scale == 0.0) o->robust_orientation_scale = 0.15;
    if (o->robust_passes == 0) o->robust_passes = 3;
    if (o->robust == KT_ACTOR_ROBUST_NONE) o->robust_passes = 0;
    if (o->min_markers == 0) o->min_markers = 3;
    return KT_OK;
}

void kt_actor_solver_destroy(kt_actor_solver *s)
{
    if (!s)
        return;
    kt_ik_workspace_destroy(s->ws);
    free(s->targets);
    free(s->target_item);
    free(s->base_pw);
    free(s->base_ow);
    free(s->robust_pw);
    free(s->robust_ow);
    free(s->world);
    free(s);
}

kt_status kt_actor_solver_create(const kt_skeleton *skel, const kt_actor_binding *binding,
                                 const kt_actor_solve_options *options, kt_actor_solver **out)
{
    if (!skel || !binding || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_actor_solver_create: skeleton, binding and out are required");
    for (size_t i = 0; i < binding->count; ++i)
        if (binding->items[i].joint >= skel->joint_count)
            return kt_fail(KT_ERR_INVALID_ARG, "kt_actor_solver_create: binding item %zu ('%s') joint %zu of %zu", i,
                           binding->items[i].name, binding->items[i].joint, skel->joint_count);
    kt_actor_solver *s = calloc(1, sizeof *s);
    if (!s)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "kt_actor_solver_create: out of memory");
    kt_status st = kt__resolve(options, &s->opt);
    if (st != KT_OK) {
        free(s);
        return st;
    }
    s->skel = skel;
    s->binding = binding;
    size_t n = binding->count ? binding->count : 1;
    s->targets = calloc(n, sizeof *s->targets);
    s->target_item = calloc(n, sizeof *s->target_item);
    s->base_pw = calloc(n, sizeof(double));
    s->base_ow = calloc(n, sizeof(double));
    s->robust_pw = calloc(n, sizeof(double));
    s->robust_ow = calloc(n, sizeof(double));
    s->world = calloc(skel->joint_count, sizeof *s->world);
    if (!s->targets || !s->target_item || !s->base_pw || !s->base_ow || !s->robust_pw || !s->robust_ow || !s->world) {
        kt_actor_solver_destroy(s);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "kt_actor_solver_create: out of memory");
    }
    if ((st = kt_ik_workspace_create(skel, &s->ws)) != KT_OK) {
        kt_actor_solver_destroy(s);
        return st;
    }
    *out = s;
    return KT_OK;
}

static double kt__robust_weight(kt_actor_robust kind, double r, double c)
{
    if (kind == KT_ACTOR_ROBUST_HUBER)
        return r <= c ? 1.0 : c / r;
    const double u = r / c;
    return 1.0 / (1.0 + u * u);
}

/* Unweighted residuals of target k at the current world frames. */
static void kt__residual(const kt_actor_solver *s, size_t k, double *rp, double *ro)
{
    const kt_ik_target *t = &s->targets[k];
    const kt_xform f = kt_fk_attached(s->world, t->joint, t->local);
    *rp = kt_vec3_norm(kt_vec3_sub(f.t, t->position));
    *ro = (t->flags & KT_IK_ORIENTATION) ? kt_quat_angle_between(f.q, t->orientation) : 0.0;
}

kt_status kt_actor_solver_frame(kt_actor_solver *s, const kt_marker_tracks *tracks, size_t frame, double *params,
                                const double *prior, kt_actor_frame_report *report)
{
    if (!s || !tracks || !params)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_actor_solver_frame: solver, tracks and params are required");
    if (frame >= tracks->frame_count)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_actor_solver_frame: frame %zu of %zu", frame, tracks->frame_count);
    const kt_actor_binding *b = s->binding;
    const kt_actor_solve_options *o = &s->opt;
    size_t n = 0, orient = 0;
    for (size_t i = 0; i < b->count; ++i) {
        const kt_actor_bound *e = &b->items[i];
        if (e->track >= tracks->marker_count)
            return kt_fail(KT_ERR_INVALID_ARG, "kt_actor_solver_frame: binding item %zu ('%s') track %zu of %zu", i,
                           e->name, e->track, tracks->marker_count);
        const kt_marker_sample *sm = kt_marker_tracks_at_const(tracks, frame, e->track);
        if (!(sm->flags & KT_SAMPLE_VALID) || !(sm->confidence > 0.0f))
            continue;
        kt_ik_target *t = &s->targets[n];
        memset(t, 0, sizeof *t);
        t->joint = e->joint;
        t->flags = KT_IK_POSITION;
        t->local = e->local;
        t->position = sm->position;
        t->orientation = kt_quat_identity();
        const double conf = sm->confidence > 1.0f ? 1.0 : (double)sm->confidence;
        const double sigma = sm->std_dev > 0.0f ? (double)sm->std_dev : o->position_sigma;
        s->base_pw[n] = conf / (sigma * sigma);
        s->base_ow[n] = 0.0;
        if (e->is_tag && (sm->flags & KT_SAMPLE_HAS_ORIENTATION)) {
            t->flags |= KT_IK_ORIENTATION;
            t->orientation = sm->orientation;
            s->base_ow[n] = conf / (o->orientation_sigma * o->orientation_sigma);
            orient++;
        }
        t->position_weight = s->base_pw[n];
        t->orientation_weight = s->base_ow[n];
        s->robust_pw[n] = s->robust_ow[n] = 1.0;
        s->target_item[n] = i;
        n++;
    }
    kt_actor_frame_report rep;
    memset(&rep, 0, sizeof rep);
    rep.used = n;
    rep.orientations = orient;
    rep.worst = (size_t)-1;
    rep.worst_name = "";
    if (n < o->min_markers) {
        if (report)
            *report = rep;
        return KT_OK;
    }
    kt_ik_report ik;
    kt_ik_job job;
    memset(&job, 0, sizeof job);
    job.skel = s->skel;
    job.targets = s->targets;
    job.target_count = n;
    job.natural_weight = o->natural_weight;
    job.prior_pose = (prior && o->prior_weight > 0.0) ? prior : NULL;
    job.prior_weight = job.prior_pose ? o->prior_weight : 0.0;
    job.options = o->ik;
    job.ws = s->ws;
    job.params = params;
    job.report = &ik;
    for (int pass = 0; pass <= o->robust_passes; ++pass) {
        if (pass > 0) {
            kt_fk_run(s->skel, params, s->world);
            for (size_t k = 0; k < n; ++k) {
                double rp, ro;
                kt__residual(s, k, &rp, &ro);
                s->robust_pw[k] = kt__robust_weight(o->robust, rp, o->robust_scale);
                s->targets[k].position_weight = s->base_pw[k] * s->robust_pw[k];
                if (s->targets[k].flags & KT_IK_ORIENTATION) {
                    s->robust_ow[k] = kt__robust_weight(o->robust, ro, o->robust_orientation_scale);
                    s->targets[k].orientation_weight = s->base_ow[k] * s->robust_ow[k];
                }
            }
        }
        kt_status st = kt_ik_job_run(&job);
        if (st != KT_OK)
            return st;
        rep.iterations += ik.iterations;
    }
    rep.converged = ik.converged;
    kt_fk_run(s->skel, params, s->world);
    double sp = 0.0, so = 0.0;
    for (size_t k = 0; k < n; ++k) {
        double rp, ro;
        kt__residual(s, k, &rp, &ro);
        sp += rp * rp;
        so += ro * ro;
        if (rp > rep.marker_max || rep.worst == (size_t)-1) {
            rep.marker_max = rp;
            rep.worst = s->target_item[k];
        }
        if (s->robust_pw[k] < 0.5 || ((s->targets[k].flags & KT_IK_ORIENTATION) && s->robust_ow[k] < 0.5))
            rep.downweighted++;
    }
    rep.marker_rms = sqrt(sp / (double)n);
    rep.orientation_rms = orient ? sqrt(so / (double)orient) : 0.0;
    rep.worst_name = b->items[rep.worst].name;
    if (report)
        *report = rep;
    return KT_OK;
}

kt_status kt_actor_solve_clip(const kt_skeleton *skel, const kt_actor_binding *binding,
                              const kt_marker_tracks *tracks, const kt_actor_solve_options *options,
                              kt_motion **out, kt_actor_frame_report *reports, kt_actor_solve_summary *summary)
{
    if (!skel || !binding || !tracks || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_actor_solve_clip: skeleton, binding, tracks and out are required");
    if (tracks->frame_count == 0)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_actor_solve_clip: the tracks have no frames");
    const double t0 = kt_clock_seconds();
    kt_actor_solver *s = NULL;
    kt_motion *m = NULL;
    double *prev = NULL;
    kt_status st = kt_actor_solver_create(skel, binding, options, &s);
    if (st == KT_OK)
        st = kt_motion_create(skel, tracks->frame_rate, tracks->frame_count, &m);
    if (st == KT_OK && !(prev = malloc(skel->param_count * sizeof *prev)))
        st = kt_fail(KT_ERR_OUT_OF_MEMORY, "kt_actor_solve_clip: out of memory");
    kt_actor_solve_summary sum;
    memset(&sum, 0, sizeof sum);
    sum.frames = tracks->frame_count;
    sum.worst_name = "";
    int have_prev = 0;
    for (size_t f = 0; st == KT_OK && f < tracks->frame_count; ++f) {
        double *pose = kt_motion_pose(m, f);
        if (have_prev)
            memcpy(pose, prev, skel->param_count * sizeof *pose);
        kt_actor_frame_report rep;
        st = kt_actor_solver_frame(s, tracks, f, pose, have_prev ? prev : NULL, &rep);
        if (st != KT_OK) {
            st = kt_fail(st, "kt_actor_solve_clip: frame %zu: %s", f, kt_status_detail());
            break;
        }
        if (reports)
            reports[f] = rep;
        if (rep.used >= s->opt.min_markers) {
            sum.solved++;
            sum.converged += rep.converged ? 1u : 0u;
            sum.rms_mean += rep.marker_rms;
            if (rep.marker_rms > sum.rms_max)
                sum.rms_max = rep.marker_rms;
            if (rep.marker_max > sum.marker_max) {
                sum.marker_max = rep.marker_max;
                sum.worst_frame = f;
                sum.worst_name = rep.worst_name;
            }
            memcpy(prev, pose, skel->param_count * sizeof *prev);
            have_prev = 1;
        }
        if (s->opt.progress)
            s->opt.progress(s->opt.progress_user, f + 1, tracks->frame_count);
    }
    if (sum.solved)
        sum.rms_mean /= (double)sum.solved;
    sum.seconds = kt_clock_seconds() - t0;
    free(prev);
    kt_actor_solver_destroy(s);
    if (st != KT_OK) {
        kt_motion_destroy(m);
        return st;
    }
    kt_motion_make_continuous(m);
    *out = m;
    if (summary)
        *summary = sum;
    return KT_OK;
}

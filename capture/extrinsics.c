/* capture/extrinsics.c: multi-camera extrinsics from shared board views (extrinsics.h):
 * the setup (input and option checks, the views and their board poses), the initial
 * estimate, the world frame and the report. The camera graph (times, relative poses, the
 * spanning tree) is extrinsics_tree.c, the frame-offset search extrinsics_offsets.c, the
 * bundle adjustment bundle_ceres.cc. */
#include "capture/extrinsics_internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "core/clock.h"

#define DEFAULT_LOSS_SCALE 1.0
#define DEFAULT_MAX_ITERATIONS 100
#define DEFAULT_MIN_VIEW_POINTS 6
#define DEFAULT_MIN_SHARED 3
#define DEFAULT_MAX_OFFSET 10

/* Observations are sorted through keys that carry their index (qsort has no context
 * argument in C11, and a file-level pointer would make concurrent solves unsafe). */
typedef struct obs_key {
    size_t camera;
    int64_t frame;
    size_t point, index;
} obs_key;

static int cmp_obs_fields(const obs_key *x, const obs_key *y)
{
    if (x->camera != y->camera)
        return x->camera < y->camera ? -1 : 1;
    if (x->frame != y->frame)
        return x->frame < y->frame ? -1 : 1;
    if (x->point != y->point)
        return x->point < y->point ? -1 : 1;
    return 0;
}

static int cmp_obs(const void *a, const void *b) { return cmp_obs_fields(a, b); }

static obs_key obs_key_of(const kt_extrinsics_input *in, size_t i)
{
    const kt_board_observation *o = &in->observations[i];
    obs_key k = {o->camera, o->frame, o->point, i};
    return k;
}

static kt_status check_input(const kt_extrinsics_input *in, const kt_extrinsics_options *o, kt__ext_settings *s)
{
    if (in == NULL || in->cameras == NULL || in->board_points == NULL || in->observations == NULL)
        return kt_fail(KT_ERR_INVALID_ARG, "extrinsics: cameras, board points and observations are required");
    if (in->camera_count < 2)
        return kt_fail(KT_ERR_INVALID_ARG, "extrinsics: %zu cameras, expected at least 2", in->camera_count);
    double min_period = INFINITY;
    for (size_t c = 0; c < in->camera_count; ++c) {
        if (kt_camera_validate(&in->cameras[c]) != KT_OK)
            return kt_fail(KT_ERR_INVALID_ARG, "extrinsics: camera %zu: %s", c, kt_status_detail());
        double r = kt__ext_rate(in, c);
        if (!isfinite(r) || r <= 0.0)
            return kt_fail(KT_ERR_INVALID_ARG, "extrinsics: rates[%zu] = %g, expected finite and > 0", c, r);
        if (in->time_offsets && !isfinite(in->time_offsets[c]))
            return kt_fail(KT_ERR_INVALID_ARG, "extrinsics: time_offsets[%zu] is not finite", c);
        min_period = fmin(min_period, 1.0 / r);
    }
    for (size_t i = 0; i < in->board_point_count; ++i) {
        kt_vec3 p = in->board_points[i];
        if (!isfinite(p.x) || !isfinite(p.y) || !isfinite(p.z))
            return kt_fail(KT_ERR_INVALID_ARG, "extrinsics: board point %zu is not finite", i);
        if (p.z != 0.0)
            return kt_fail(KT_ERR_INVALID_ARG, "extrinsics: board point %zu has z = %g, expected a planar board (z = 0)",
                           i, p.z);
    }
    for (size_t i = 0; i < in->observation_count; ++i) {
        const kt_board_observation *b = &in->observations[i];
        if (b->camera >= in->camera_count || b->point >= in->board_point_count)
            return kt_fail(KT_ERR_INVALID_ARG, "extrinsics: observation %zu: camera %zu, point %zu, expected < %zu, < %zu",
                           i, b->camera, b->point, in->camera_count, in->board_point_count);
        if (!isfinite(b->px[0]) || !isfinite(b->px[1]))
            return kt_fail(KT_ERR_INVALID_ARG, "extrinsics: observation %zu: pixel not finite", i);
    }
    static const kt_extrinsics_options zero;
    if (o == NULL)
        o = &zero;
    const double reals[] = {o->loss_scale, o->outlier_px, o->time_tolerance};
    const char *names[] = {"loss_scale", "outlier_px", "time_tolerance"};
    for (size_t i = 0; i < 3; ++i)
        if (!isfinite(reals[i]) || reals[i] < 0.0)
            return kt_fail(KT_ERR_INVALID_ARG, "extrinsics: options.%s = %g, expected finite and >= 0 (0: default)",
                           names[i], reals[i]);
    if (o->max_iterations < 0 || o->threads < 0 || o->max_offset_search < 0)
        return kt_fail(KT_ERR_INVALID_ARG, "extrinsics: options.max_iterations, threads, max_offset_search must be >= 0");
    if (o->world_from_board && !isfinite(o->world_board_time))
        return kt_fail(KT_ERR_INVALID_ARG, "extrinsics: options.world_board_time is not finite");
    s->loss_scale = o->loss_scale > 0.0 ? o->loss_scale : DEFAULT_LOSS_SCALE;
    s->outlier_px = o->outlier_px > 0.0 ? o->outlier_px : 5.0 * s->loss_scale;
    s->tolerance = o->time_tolerance > 0.0 ? o->time_tolerance : 0.25 * min_period;
    s->min_view_points = o->min_view_points > 0 ? (o->min_view_points < 4 ? 4 : o->min_view_points)
                                                : DEFAULT_MIN_VIEW_POINTS;
    s->min_shared = o->min_shared > 0 ? o->min_shared : DEFAULT_MIN_SHARED;
    s->max_iterations = o->max_iterations > 0 ? o->max_iterations : DEFAULT_MAX_ITERATIONS;
    s->threads = o->threads > 0 ? o->threads : 1;
    s->refine = o->refine_intrinsics != 0;
    s->estimate = o->estimate_offsets != 0;
    s->max_offset = o->max_offset_search > 0 ? o->max_offset_search : DEFAULT_MAX_OFFSET;
    return KT_OK;
}

/* Sorts the observations into views and solves each view's board pose. */
static kt_status build_views(kt__ext_ctx *x)
{
    const kt_extrinsics_input *in = x->in;
    size_t n = in->observation_count;
    x->order = malloc(sizeof(size_t) * (n ? n : 1));
    if (x->order == NULL)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "extrinsics: out of memory");
    obs_key *keys = malloc(sizeof *keys * (n ? n : 1));
    if (keys == NULL)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "extrinsics: out of memory");
    for (size_t i = 0; i < n; ++i)
        keys[i] = obs_key_of(in, i);
    qsort(keys, n, sizeof *keys, cmp_obs);
    for (size_t i = 0; i < n; ++i)
        x->order[i] = keys[i].index;
    free(keys);
    size_t count = 0, largest = 0;
    for (size_t i = 0; i < n; ++i) {
        obs_key ka = i > 0 ? obs_key_of(in, x->order[i - 1]) : obs_key_of(in, 0), kb = obs_key_of(in, x->order[i]);
        if (i > 0 && cmp_obs_fields(&ka, &kb) == 0)
            return kt_fail(KT_ERR_INVALID_ARG, "extrinsics: observations %zu and %zu: camera %zu sees point %zu twice in frame %lld",
                           x->order[i - 1], x->order[i], in->observations[x->order[i]].camera,
                           in->observations[x->order[i]].point, (long long)in->observations[x->order[i]].frame);
        if (i == 0 || in->observations[x->order[i - 1]].camera != in->observations[x->order[i]].camera ||
            in->observations[x->order[i - 1]].frame != in->observations[x->order[i]].frame)
            ++count;
    }
    x->views = calloc(count ? count : 1, sizeof(kt__ext_view));
    if (x->views == NULL)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "extrinsics: out of memory");
    for (size_t i = 0, v = 0; i < n; ++v) {
        const kt_board_observation *b = &in->observations[x->order[i]];
        kt__ext_view *w = &x->views[v];
        w->camera = b->camera, w->frame = b->frame, w->first = i;
        while (i < n && in->observations[x->order[i]].camera == b->camera && in->observations[x->order[i]].frame == b->frame)
            ++i;
        w->count = i - w->first;
        if (w->count > largest)
            largest = w->count;
    }
    x->view_count = count;
    kt_vec3 *pts = malloc(sizeof(kt_vec3) * (largest ? largest : 1));
    double *px = malloc(sizeof(double) * 2 * (largest ? largest : 1));
    if (pts == NULL || px == NULL) {
        free(pts), free(px);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "extrinsics: out of memory");
    }
    for (size_t v = 0; v < count; ++v) {
        kt__ext_view *w = &x->views[v];
        if (w->count < x->s.min_view_points)
            continue;
        for (size_t k = 0; k < w->count; ++k) {
            const kt_board_observation *b = &in->observations[x->order[w->first + k]];
            pts[k] = in->board_points[b->point];
            px[2 * k] = b->px[0], px[2 * k + 1] = b->px[1];
        }
        w->ok = kt_board_pnp(&in->cameras[w->camera], pts, px, w->count, x->s.loss_scale, &w->cam_from_board);
    }
    free(pts), free(px);
    return KT_OK;
}

/* RMS of camera c's observations at the problem's poses; a point that does not project
 * is an outlier, left out of both RMS figures. */
static void camera_rms(const kt__ext_ctx *x, const kt__bundle_problem *p, size_t c, double outlier_px, size_t *count,
                       double *rms, double *inlier_rms, size_t *outliers)
{
    double sum = 0.0, sum_in = 0.0;
    size_t all = 0, n = 0, n_in = 0;
    for (size_t i = 0; i < p->obs_count; ++i) {
        const kt__bundle_obs *o = &p->obs[i];
        if (o->camera != c)
            continue;
        ++all;
        kt_vec3 pw = kt_xform_point(p->world_from_board[o->time], x->in->board_points[o->point]);
        double uv[2];
        if (!kt_camera_project_camera(&p->cameras[c], kt_xform_point(p->camera_from_world[c], pw), uv, NULL))
            continue;
        double e2 = (uv[0] - o->px[0]) * (uv[0] - o->px[0]) + (uv[1] - o->px[1]) * (uv[1] - o->px[1]);
        sum += e2, ++n;
        if (e2 <= outlier_px * outlier_px)
            sum_in += e2, ++n_in;
    }
    *count = all;
    *rms = n ? sqrt(sum / (double)n) : 0.0;
    if (inlier_rms)
        *inlier_rms = n_in ? sqrt(sum_in / (double)n_in) : 0.0;
    if (outliers)
        *outliers = all - n_in;
}

static void total_rms(const kt__ext_ctx *x, const kt__bundle_problem *p, double *rms)
{
    double sum = 0.0;
    size_t n = 0;
    for (size_t c = 0; c < p->camera_count; ++c) {
        size_t k;
        double r;
        camera_rms(x, p, c, INFINITY, &k, &r, NULL, NULL);
        sum += r * r * (double)k, n += k;
    }
    *rms = n ? sqrt(sum / (double)n) : 0.0;
}

void kt_extrinsics_result_free(kt_extrinsics_result *r)
{
    if (r == NULL)
        return;
    free(r->cameras), free(r->report), free(r->board_times), free(r->board_poses);
    memset(r, 0, sizeof *r);
}

/* Everything the solve allocates, freed together. */
typedef struct owned {
    kt__ext_ctx x;
    kt__ext_scratch sc;
    double *times;
    size_t *shared;
    kt_xform *rel, *cam_from_world, *world_from_board;
    int *parent;
    kt__bundle_obs *obs;
    kt_camera *cameras;
    kt_extrinsics_camera_report *rep;
} owned;

static void owned_free(owned *o)
{
    free(o->x.order), free(o->x.views), free(o->x.shift);
    free(o->sc.samples), free(o->sc.pairs), free(o->sc.d), free(o->sc.errs);
    free(o->times), free(o->shared), free(o->rel), free(o->cam_from_world), free(o->world_from_board);
    free(o->parent), free(o->obs), free(o->cameras), free(o->rep);
}

/* Names the cameras flagged in bad[] in buf. */
static const char *camera_list(const bool *bad, size_t n, char *buf, size_t size)
{
    size_t len = 0;
    buf[0] = '\0';
    for (size_t c = 0; c < n && len + 1 < size; ++c)
        if (bad[c]) {
            int w = snprintf(buf + len, size - len, "%s%zu", len ? ", " : "", c);
            if (w < 0)
                break;
            len += (size_t)w;
        }
    return buf;
}

static kt_status solve(owned *o, const kt_extrinsics_input *in, const kt_extrinsics_options *options,
                       kt_extrinsics_result *out, double t0)
{
    kt__ext_ctx *x = &o->x;
    x->in = in;
    kt_status st = check_input(in, options, &x->s);
    if (st != KT_OK)
        return st;
    const size_t nc = in->camera_count;
    x->shift = calloc(nc, sizeof(int64_t));
    o->rep = calloc(nc, sizeof *o->rep);
    o->cameras = malloc(nc * sizeof(kt_camera));
    o->shared = calloc(nc * nc, sizeof(size_t));
    o->rel = malloc(nc * nc * sizeof(kt_xform));
    o->cam_from_world = malloc(nc * sizeof(kt_xform));
    o->parent = malloc(nc * sizeof(int));
    if (!x->shift || !o->rep || !o->cameras || !o->shared || !o->rel || !o->cam_from_world || !o->parent)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "extrinsics: out of memory");
    memcpy(o->cameras, in->cameras, nc * sizeof(kt_camera));
    if ((st = build_views(x)) != KT_OK)
        return st;

    size_t cap = x->view_count ? x->view_count : 1;
    o->sc.cap = cap;
    o->sc.samples = malloc(cap * sizeof(kt_xform));
    o->sc.pairs = malloc(cap * sizeof *o->sc.pairs);
    o->sc.d = malloc(cap * sizeof(double));
    o->sc.errs = malloc(cap * nc * sizeof(double));
    o->times = malloc(cap * sizeof(double));
    if (!o->sc.samples || !o->sc.pairs || !o->sc.d || !o->sc.errs || !o->times)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "extrinsics: out of memory");

    bool *bad = calloc(nc, sizeof(bool));
    char names[512];
    if (bad == NULL)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "extrinsics: out of memory");
    bool any = false;
    for (size_t c = 0; c < nc; ++c)
        bad[c] = true;
    for (size_t v = 0; v < x->view_count; ++v)
        if (x->views[v].ok)
            bad[x->views[v].camera] = false;
    for (size_t c = 0; c < nc; ++c)
        any = any || bad[c];
    if (any) {
        camera_list(bad, nc, names, sizeof names);
        free(bad);
        return kt_fail(KT_ERR_DEGENERATE, "extrinsics: camera(s) %s have no view with at least %zu board points and a pose",
                       names, x->s.min_view_points);
    }

    if (x->s.estimate && (st = kt__ext_search_offsets(x, &o->sc, o->rep)) != KT_OK) {
        free(bad);
        return st;
    }
    size_t nt = kt__ext_cluster_times(x, o->times);

    kt__ext_camera_tree(x, &o->sc, o->shared, o->rel, o->parent, o->cam_from_world, o->rep, bad);
    any = false;
    for (size_t c = 0; c < nc; ++c)
        any = any || bad[c];
    if (any) {
        camera_list(bad, nc, names, sizeof names);
        free(bad);
        return kt_fail(KT_ERR_DEGENERATE,
                       "extrinsics: camera(s) %s not connected to camera 0: no chain of camera pairs sharing at least %zu "
                       "board views at the same time",
                       names, x->s.min_shared);
    }
    free(bad);

    /* Each time's board pose from its view with the most points. */
    o->world_from_board = malloc((nt ? nt : 1) * sizeof(kt_xform));
    size_t *best_count = calloc(nt ? nt : 1, sizeof(size_t));
    size_t nobs = 0;
    for (size_t v = 0; v < x->view_count; ++v)
        if (x->views[v].ok)
            nobs += x->views[v].count;
    o->obs = malloc((nobs ? nobs : 1) * sizeof(kt__bundle_obs));
    if (!o->world_from_board || !best_count || !o->obs) {
        free(best_count);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "extrinsics: out of memory");
    }
    for (size_t v = 0, k = 0; v < x->view_count; ++v) {
        const kt__ext_view *w = &x->views[v];
        if (!w->ok)
            continue;
        if (w->count > best_count[w->time]) {
            best_count[w->time] = w->count;
            o->world_from_board[w->time] = kt_xform_mul(kt_xform_inverse(o->cam_from_world[w->camera]), w->cam_from_board);
        }
        o->rep[w->camera].views++;
        for (size_t i = 0; i < w->count; ++i, ++k) {
            const kt_board_observation *b = &in->observations[x->order[w->first + i]];
            o->obs[k].camera = b->camera, o->obs[k].time = w->time, o->obs[k].point = b->point;
            o->obs[k].px[0] = b->px[0], o->obs[k].px[1] = b->px[1];
        }
    }
    free(best_count);

    kt__bundle_problem p = {o->cameras, nc, o->cam_from_world, o->world_from_board, nt, in->board_points,
                            o->obs, nobs, x->s.loss_scale, x->s.refine, x->s.max_iterations, x->s.threads};
    for (size_t c = 0; c < nc; ++c)
        camera_rms(x, &p, c, INFINITY, &o->rep[c].observations, &o->rep[c].rms_before, NULL, NULL);
    double rms_before, rms_after;
    total_rms(x, &p, &rms_before);

    kt__bundle_summary bs;
    memset(&bs, 0, sizeof bs);
    if ((st = kt__bundle_adjust(&p, &bs)) != KT_OK)
        return st;
    if (!bs.usable)
        return kt_fail(KT_ERR_DEPENDENCY, "extrinsics: Ceres gave no usable solution: %s", bs.message);
    for (size_t c = 0; c < nc; ++c)
        camera_rms(x, &p, c, x->s.outlier_px, &o->rep[c].observations, &o->rep[c].rms_after,
                   &o->rep[c].inlier_rms_after, &o->rep[c].outliers);
    total_rms(x, &p, &rms_after);

    /* The world: camera 0, or the board at world_board_time. */
    kt_xform new_from_old = kt_xform_identity();
    if (options && options->world_from_board) {
        size_t t = nt;
        for (size_t i = 0; i < nt; ++i)
            if (fabs(o->times[i] - options->world_board_time) <= x->s.tolerance)
                t = i;
        if (t == nt)
            return kt_fail(KT_ERR_DEGENERATE, "extrinsics: no board pose at world_board_time %g (tolerance %g)",
                           options->world_board_time, x->s.tolerance);
        new_from_old = kt_xform_inverse(o->world_from_board[t]);
    }
    for (size_t c = 0; c < nc; ++c) {
        kt_camera *cam = &o->cameras[c];
        cam->world_from_camera = kt_xform_mul(new_from_old, kt_xform_inverse(o->cam_from_world[c]));
        cam->world_from_camera.q = kt_quat_normalize(cam->world_from_camera.q);
        cam->frame_offset = in->cameras[c].frame_offset + x->shift[c];
        cam->rms = o->rep[c].rms_after;
    }
    for (size_t t = 0; t < nt; ++t)
        o->world_from_board[t] = kt_xform_mul(new_from_old, o->world_from_board[t]);

    kt_extrinsics_result r;
    memset(&r, 0, sizeof r);
    r.cameras = o->cameras, o->cameras = NULL;
    r.report = o->rep, o->rep = NULL;
    r.camera_count = nc;
    r.board_times = o->times, o->times = NULL;
    r.board_poses = o->world_from_board, o->world_from_board = NULL;
    r.board_pose_count = nt;
    r.rms_before = rms_before, r.rms_after = rms_after;
    r.iterations = bs.iterations, r.solve_time = bs.solve_time, r.converged = bs.converged;
    memcpy(r.message, bs.message, sizeof r.message);
    r.total_time = kt_clock_seconds() - t0;
    *out = r;
    return KT_OK;
}

kt_status kt_extrinsics_solve(const kt_extrinsics_input *input, const kt_extrinsics_options *options,
                              kt_extrinsics_result *out)
{
    double t0 = kt_clock_seconds();
    if (out == NULL)
        return kt_fail(KT_ERR_INVALID_ARG, "extrinsics: out is required");
    owned o;
    memset(&o, 0, sizeof o);
    kt_status st = solve(&o, input, options, out, t0);
    owned_free(&o);
    return st;
}

/* capture/triangulate.c: linear + nonlinear point triangulation with outlier views, and the
 * multi-view tag pose (capture/triangulate.h). Fusion is in capture/pose_fuse.c. */
#include "capture/triangulate.h"

#include <math.h>
#include <string.h>

#include "capture/tag_pose_internal.h"

static bool kt__solve3(const double a[9], const double b[3], double x[3])
{
    double inv[9];
    if (!kt__spd_inverse(a, 3, inv))
        return false;
    for (int r = 0; r < 3; ++r)
        x[r] = inv[r * 3] * b[0] + inv[r * 3 + 1] * b[1] + inv[r * 3 + 2] * b[2];
    return true;
}

/* Hartley & Zisserman 12.2 in the undistorted normalised rays, each row scaled to unit norm
 * so that every view weighs alike. */
static bool kt__linear(const kt_camera *const *cams, const kt_vec3 *rays, const bool *used, size_t n, kt_vec3 *x)
{
    double a[9] = {0}, b[3] = {0};
    for (size_t k = 0; k < n; ++k) {
        if (!used[k])
            continue;
        kt_mat3 rcw = kt_mat3_from_quat(kt_quat_conj(cams[k]->world_from_camera.q));
        kt_vec3 c = cams[k]->world_from_camera.t;
        double ray[2] = {rays[k].x, rays[k].y};
        for (int i = 0; i < 2; ++i) {
            /* row = ray_i * (third row of Rcw) - (row i of Rcw) */
            kt_vec3 row = kt_vec3_make(ray[i] * rcw.m[2] - rcw.m[i], ray[i] * rcw.m[5] - rcw.m[3 + i],
                                       ray[i] * rcw.m[8] - rcw.m[6 + i]);
            row = kt_vec3_normalize(row);
            double rhs = kt_vec3_dot(row, c);
            double rr[3] = {row.x, row.y, row.z};
            for (int p = 0; p < 3; ++p) {
                b[p] += rr[p] * rhs;
                for (int q = 0; q < 3; ++q)
                    a[p * 3 + q] += rr[p] * rr[q];
            }
        }
    }
    /* Parallel rays leave the normal matrix rank 2: its smallest pivot vanishes relative to
     * the largest (kt__spd_inverse's relative pivot test). */
    double s[3];
    if (!kt__solve3(a, b, s))
        return false;
    *x = kt_vec3_make(s[0], s[1], s[2]);
    return isfinite(s[0]) && isfinite(s[1]) && isfinite(s[2]);
}

/* Residuals of the used views; h = J^T J, g = J^T r (when non-NULL). Returns the sum of
 * squares, -1 when the point is behind a used camera. */
static double kt__point_cost(const kt_camera *const *cams, const double *px, const bool *used, size_t n, kt_vec3 x,
                             double *h, double *g, double *resnorm)
{
    double ss = 0.0;
    if (h)
        memset(h, 0, 9 * sizeof(double));
    if (g)
        memset(g, 0, 3 * sizeof(double));
    for (size_t k = 0; k < n; ++k) {
        double p[2], jp[6];
        kt_vec3 pc = kt_camera_to_camera(cams[k], x);
        bool ok = kt_camera_project_camera(cams[k], pc, p, jp);
        if (!ok) {
            if (used[k])
                return -1.0;
            if (resnorm)
                resnorm[k] = INFINITY;
            continue;
        }
        double r[2] = {p[0] - px[2 * k], p[1] - px[2 * k + 1]};
        if (resnorm)
            resnorm[k] = hypot(r[0], r[1]);
        if (!used[k])
            continue;
        ss += r[0] * r[0] + r[1] * r[1];
        if (!h)
            continue;
        kt_mat3 rcw = kt_mat3_from_quat(kt_quat_conj(cams[k]->world_from_camera.q));
        double j[6];
        for (int i = 0; i < 2; ++i)
            for (int c = 0; c < 3; ++c)
                j[i * 3 + c] = jp[i * 3] * rcw.m[c * 3] + jp[i * 3 + 1] * rcw.m[c * 3 + 1] + jp[i * 3 + 2] * rcw.m[c * 3 + 2];
        for (int a = 0; a < 3; ++a) {
            g[a] += j[a] * r[0] + j[3 + a] * r[1];
            for (int b = 0; b < 3; ++b)
                h[a * 3 + b] += j[a] * j[b] + j[3 + a] * j[3 + b];
        }
    }
    return ss;
}

static bool kt__refine_point(const kt_camera *const *cams, const double *px, const bool *used, size_t n,
                             int max_iterations, kt_vec3 *x, double h_out[9], int *iterations)
{
    double h[9], g[3];
    double cost = kt__point_cost(cams, px, used, n, *x, h, g, NULL);
    if (cost < 0.0)
        return false;
    double lambda = 1e-6;
    int it = 0;
    for (; it < max_iterations; ++it) {
        bool accepted = false, done = false;
        for (int tries = 0; tries < 20 && !accepted; ++tries) {
            double a[9], d[3], mg[3] = {-g[0], -g[1], -g[2]};
            memcpy(a, h, sizeof a);
            for (int i = 0; i < 3; ++i)
                a[i * 4] += lambda * fmax(h[i * 4], 1e-12);
            if (!kt__solve3(a, mg, d)) {
                lambda *= 10.0;
                continue;
            }
            kt_vec3 trial = kt_vec3_add(*x, kt_vec3_make(d[0], d[1], d[2]));
            double th[9], tg[3];
            double tcost = kt__point_cost(cams, px, used, n, trial, th, tg, NULL);
            double step = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            if (tcost >= 0.0 && tcost <= cost) {
                done = step < 1e-13 * (1.0 + kt_vec3_norm(*x)) || cost - tcost <= 1e-15 * cost;
                *x = trial;
                cost = tcost;
                memcpy(h, th, sizeof h);
                memcpy(g, tg, sizeof g);
                lambda = fmax(0.1 * lambda, 1e-12);
                accepted = true;
            } else {
                lambda *= 10.0;
                if (step < 1e-15 * (1.0 + kt_vec3_norm(*x))) {
                    done = true;
                    break;
                }
            }
        }
        if (!accepted || done) {
            ++it;
            break;
        }
    }
    memcpy(h_out, h, 9 * sizeof(double));
    *iterations = it;
    return true;
}

static kt_status kt__check_cams(const char *fn, const kt_camera *const *cams, size_t n)
{
    for (size_t k = 0; k < n; ++k) {
        if (!cams[k])
            return kt_fail(KT_ERR_INVALID_ARG, "%s: camera %zu is NULL", fn, k);
        kt_status s = kt_camera_validate(cams[k]);
        if (s != KT_OK)
            return s;
    }
    return KT_OK;
}

kt_status kt_triangulate_point(const kt_camera *const *cams, const double *pixels, size_t view_count,
                               const kt_triangulate_options *opts, kt_triangulated_point *out)
{
    if (!cams || !pixels || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_triangulate_point: NULL argument");
    if (view_count < 2 || view_count > KT_TRIANGULATE_VIEWS_MAX)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_triangulate_point: %zu views, expected 2..%d", view_count,
                       KT_TRIANGULATE_VIEWS_MAX);
    kt_triangulate_options o = {0};
    if (opts)
        o = *opts;
    if (o.pixel_sigma == 0.0)
        o.pixel_sigma = KT_TAG_POSE_PIXEL_SIGMA_DEFAULT;
    if (o.max_iterations == 0)
        o.max_iterations = 20;
    if (o.outlier_sigmas == 0.0)
        o.outlier_sigmas = KT_TRIANGULATE_OUTLIER_SIGMAS_DEFAULT;
    if (!(o.pixel_sigma > 0.0) || !isfinite(o.pixel_sigma) || o.max_iterations < 0 || isnan(o.outlier_sigmas))
        return kt_fail(KT_ERR_INVALID_ARG, "kt_triangulate_point: options out of range");
    kt_status st = kt__check_cams("kt_triangulate_point", cams, view_count);
    if (st != KT_OK)
        return st;
    kt_vec3 rays[KT_TRIANGULATE_VIEWS_MAX];
    bool used[KT_TRIANGULATE_VIEWS_MAX];
    for (size_t k = 0; k < view_count; ++k) {
        if (!isfinite(pixels[2 * k]) || !isfinite(pixels[2 * k + 1]))
            return kt_fail(KT_ERR_INVALID_ARG, "kt_triangulate_point: pixel of view %zu is not finite", k);
        if (!kt_camera_unproject(cams[k], pixels + 2 * k, &rays[k]))
            return kt_fail(KT_ERR_DEGENERATE, "kt_triangulate_point: pixel (%g, %g) of view %zu does not unproject",
                           pixels[2 * k], pixels[2 * k + 1], k);
        used[k] = true;
    }
    size_t nused = view_count;
    kt_vec3 x;
    double h[9];
    int iterations = 0;
    for (;;) {
        if (!kt__linear(cams, rays, used, view_count, &x))
            return kt_fail(KT_ERR_DEGENERATE, "kt_triangulate_point: rays of the %zu views are (nearly) parallel", nused);
        for (size_t k = 0; k < view_count; ++k)
            if (used[k] && !(kt_camera_to_camera(cams[k], x).z > 0.0))
                return kt_fail(KT_ERR_DEGENERATE, "kt_triangulate_point: the point is behind camera %zu", k);
        if (!kt__refine_point(cams, pixels, used, view_count, o.max_iterations, &x, h, &iterations))
            return kt_fail(KT_ERR_DEGENERATE, "kt_triangulate_point: refinement left the cameras' fields of view");
        if (nused < 3 || o.outlier_sigmas < 0.0)
            break;
        double rn[KT_TRIANGULATE_VIEWS_MAX];
        kt__point_cost(cams, pixels, used, view_count, x, NULL, NULL, rn);
        size_t worst = view_count;
        for (size_t k = 0; k < view_count; ++k)
            if (used[k] && (worst == view_count || rn[k] > rn[worst]))
                worst = k;
        if (!(rn[worst] > o.outlier_sigmas * o.pixel_sigma))
            break;
        /* A gross error pulls the least-squares point towards its view, so the largest
         * residual need not be the bad view's: drop the view whose removal leaves the
         * lowest cost instead (leave-one-out over the used views). */
        size_t drop = view_count;
        double drop_cost = INFINITY;
        for (size_t k = 0; k < view_count; ++k) {
            if (!used[k])
                continue;
            used[k] = false;
            kt_vec3 y;
            double hy[9];
            int iy;
            bool ok = kt__linear(cams, rays, used, view_count, &y);
            for (size_t j = 0; j < view_count && ok; ++j)
                ok = !used[j] || kt_camera_to_camera(cams[j], y).z > 0.0;
            if (ok && kt__refine_point(cams, pixels, used, view_count, o.max_iterations, &y, hy, &iy)) {
                double c = kt__point_cost(cams, pixels, used, view_count, y, NULL, NULL, NULL);
                if (c >= 0.0 && c < drop_cost) {
                    drop_cost = c;
                    drop = k;
                }
            }
            used[k] = true;
        }
        if (drop == view_count)
            break;
        used[drop] = false;
        --nused;
    }
    double inv[9];
    if (!kt__spd_inverse(h, 3, inv) || !isfinite(x.x) || !isfinite(x.y) || !isfinite(x.z))
        return kt_fail(KT_ERR_DEGENERATE, "kt_triangulate_point: singular normal matrix at the solution");
    kt_triangulated_point r;
    memset(&r, 0, sizeof r);
    r.position = x;
    double s2 = o.pixel_sigma * o.pixel_sigma;
    for (int i = 0; i < 9; ++i)
        r.covariance[i] = s2 * inv[i];
    r.sigma = sqrt(r.covariance[0] + r.covariance[4] + r.covariance[8]);
    double ss = kt__point_cost(cams, pixels, used, view_count, x, NULL, NULL, r.residual_px);
    r.rms_px = sqrt(ss / (double)(2 * nused));
    memcpy(r.used, used, view_count * sizeof(bool));
    r.used_count = nused;
    r.iterations = iterations;
    *out = r;
    return KT_OK;
}

kt_status kt_triangulate_tag(const kt_camera *const *cams, const double *corners, size_t view_count, double size,
                             const kt_tag_pose_options *opts, kt_multiview_tag_pose *out)
{
    if (!cams || !corners || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_triangulate_tag: NULL argument");
    if (view_count < 1 || view_count > KT_TRIANGULATE_VIEWS_MAX)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_triangulate_tag: %zu views, expected 1..%d", view_count,
                       KT_TRIANGULATE_VIEWS_MAX);
    kt_status st = kt__check_cams("kt_triangulate_tag", cams, view_count);
    if (st != KT_OK)
        return st;
    kt_tag_pose_options o = {0};
    if (opts)
        o = *opts;
    double sigma = o.pixel_sigma == 0.0 ? KT_TAG_POSE_PIXEL_SIGMA_DEFAULT : o.pixel_sigma;
    int iters = o.max_iterations == 0 ? KT_TAG_POSE_ITERATIONS_DEFAULT : o.max_iterations;
    /* Every branch of every view is a candidate start; the one that explains all views best
     * wins, which settles each view's planar ambiguity with the others. */
    kt_xform best = kt_xform_identity();
    double best_rms = INFINITY;
    size_t best_view = 0;
    kt_status last = KT_OK;
    for (size_t k = 0; k < view_count; ++k) {
        kt_tag_pose_result r;
        kt_status s = kt_tag_pose_estimate(cams[k], corners + 8 * k, size, -1.0, NULL, opts, &r);
        if (s == KT_ERR_INVALID_ARG)
            return s;
        if (s != KT_OK) {
            last = s;
            continue;
        }
        for (size_t i = 0; i < r.count; ++i) {
            double rms;
            if (kt__tag_pose_rms(cams, corners, view_count, size, r.solutions[i].world_from_tag, &rms) &&
                rms < best_rms) {
                best_rms = rms;
                best = r.solutions[i].world_from_tag;
                best_view = k;
            }
        }
    }
    if (!isfinite(best_rms))
        return kt_fail(KT_ERR_DEGENERATE, "kt_triangulate_tag: no view gives a pose with every corner in front of "
                       "every camera (last view error: %s)", kt_status_name(last));
    kt_multiview_tag_pose p;
    memset(&p, 0, sizeof p);
    if (!kt__tag_pose_refine(cams, corners, view_count, size, sigma, iters, &best, &p.rms_px, p.covariance,
                             &p.iterations))
        return kt_fail(KT_ERR_DEGENERATE, "kt_triangulate_tag: the joint fit over %zu views broke down", view_count);
    p.world_from_tag = best;
    p.start_view = best_view;
    p.rotation_sigma = sqrt(fmax(p.covariance[0] + p.covariance[7] + p.covariance[14], 0.0));
    p.position_sigma = sqrt(fmax(p.covariance[21] + p.covariance[28] + p.covariance[35], 0.0));
    for (size_t k = 0; k < view_count; ++k) {
        const kt_camera *one[1] = {cams[k]};
        if (!kt__tag_pose_rms(one, corners + 8 * k, 1, size, best, &p.view_rms_px[k]))
            p.view_rms_px[k] = INFINITY;
    }
    *out = p;
    return KT_OK;
}

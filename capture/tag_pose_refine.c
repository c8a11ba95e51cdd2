/* capture/tag_pose_refine.c: Levenberg-Marquardt on a tag pose over the pixel residuals of
 * its corners in one or more cameras (capture/tag_pose_internal.h). */
#include "capture/tag_pose_internal.h"

#include <math.h>
#include <string.h>

#include "capture/markerset.h"
#include "solver/linalg.h"

bool kt__spd_inverse(const double *a, size_t n, double *inv)
{
    double l[36];
    memcpy(l, a, n * n * sizeof(double));
    double dmax = 0.0;
    for (size_t i = 0; i < n; ++i)
        dmax = fmax(dmax, a[i * n + i]);
    if (!(dmax > 0.0) || !kt_chol_factor(l, n, 1e-14 * dmax))
        return false;
    for (size_t c = 0; c < n; ++c) {
        double col[6] = {0};
        col[c] = 1.0;
        kt_chol_solve(l, n, col);
        for (size_t r = 0; r < n; ++r)
            inv[r * n + c] = col[r];
    }
    /* Symmetrise: the two triangles differ by rounding only. */
    for (size_t r = 0; r < n; ++r)
        for (size_t c = r + 1; c < n; ++c)
            inv[r * n + c] = inv[c * n + r] = 0.5 * (inv[r * n + c] + inv[c * n + r]);
    return true;
}

/* Residuals (projected - observed) and, with jt non-NULL, the 6 Jacobian columns per
 * residual row (jt[row * 6 + k]) of the pose. Returns the sum of squares, or -1 when a
 * corner does not project. */
static double kt__residuals(const kt_camera *const *cams, const double *corners, size_t view_count,
                            const kt_vec3 model[4], kt_xform pose, double *res, double *jt)
{
    kt_mat3 r = kt_mat3_from_quat(pose.q);
    double ss = 0.0;
    for (size_t v = 0; v < view_count; ++v) {
        const kt_camera *cam = cams[v];
        kt_quat qcw = kt_quat_conj(cam->world_from_camera.q);
        kt_mat3 rcw = kt_mat3_from_quat(qcw);
        for (int k = 0; k < 4; ++k) {
            kt_vec3 rp = kt_mat3_mul_vec(&r, model[k]);
            kt_vec3 pw = kt_vec3_add(rp, pose.t);
            kt_vec3 pc = kt_camera_to_camera(cam, pw);
            double px[2], jp[6];
            if (!kt_camera_project_camera(cam, pc, px, jt ? jp : NULL))
                return -1.0;
            size_t row = v * 8 + (size_t)k * 2;
            res[row] = px[0] - corners[row];
            res[row + 1] = px[1] - corners[row + 1];
            ss += res[row] * res[row] + res[row + 1] * res[row + 1];
            if (!jt)
                continue;
            /* d pc / d w = Rcw (-[R p]x), d pc / d t = Rcw; first d px / d pw = jp Rcw. */
            double jw[6];
            for (int i = 0; i < 2; ++i)
                for (int c = 0; c < 3; ++c)
                    jw[i * 3 + c] = jp[i * 3 + 0] * rcw.m[c * 3 + 0] + jp[i * 3 + 1] * rcw.m[c * 3 + 1] +
                                    jp[i * 3 + 2] * rcw.m[c * 3 + 2];
            for (int i = 0; i < 2; ++i) {
                const double *g = jw + i * 3;
                double *out = jt + (row + (size_t)i) * 6;
                /* g . (w x rp) = w . (rp x g) */
                kt_vec3 gv = kt_vec3_make(g[0], g[1], g[2]);
                kt_vec3 rw = kt_vec3_cross(rp, gv);
                out[0] = rw.x;
                out[1] = rw.y;
                out[2] = rw.z;
                out[3] = g[0];
                out[4] = g[1];
                out[5] = g[2];
            }
        }
    }
    return ss;
}

static kt_xform kt__apply(kt_xform pose, const double d[6])
{
    kt_xform p;
    p.q = kt_quat_normalize(kt_quat_mul(kt_quat_from_rotvec(kt_vec3_make(d[0], d[1], d[2])), pose.q));
    p.t = kt_vec3_add(pose.t, kt_vec3_make(d[3], d[4], d[5]));
    return p;
}

/* Largest view count the stack buffers hold; callers check it. */
#define KT__TAG_REFINE_VIEWS_MAX 64

bool kt__tag_pose_rms(const kt_camera *const *cams, const double *corners, size_t view_count, double size,
                      kt_xform world_from_tag, double *rms)
{
    double res[8 * KT__TAG_REFINE_VIEWS_MAX];
    kt_vec3 model[4];
    if (view_count == 0 || view_count > KT__TAG_REFINE_VIEWS_MAX)
        return false;
    kt_markerset_tag_corners(size, model);
    double ss = kt__residuals(cams, corners, view_count, model, world_from_tag, res, NULL);
    if (ss < 0.0)
        return false;
    *rms = sqrt(ss / (double)(8 * view_count));
    return true;
}

bool kt__tag_pose_refine(const kt_camera *const *cams, const double *corners, size_t view_count, double size,
                         double pixel_sigma, int max_iterations, kt_xform *pose, double *rms,
                         double covariance[36], int *iterations)
{
    double res[8 * KT__TAG_REFINE_VIEWS_MAX], jt[8 * KT__TAG_REFINE_VIEWS_MAX * 6];
    kt_vec3 model[4];
    if (view_count == 0 || view_count > KT__TAG_REFINE_VIEWS_MAX)
        return false;
    kt_markerset_tag_corners(size, model);
    size_t m = 8 * view_count;
    kt_xform x = *pose;
    double cost = kt__residuals(cams, corners, view_count, model, x, res, jt);
    if (cost < 0.0)
        return false;
    double lambda = 1e-3;
    int it = 0;
    for (; it < max_iterations; ++it) {
        double h[36] = {0}, g[6] = {0};
        for (size_t r = 0; r < m; ++r) {
            const double *j = jt + r * 6;
            for (int a = 0; a < 6; ++a) {
                g[a] += j[a] * res[r];
                for (int b = 0; b <= a; ++b)
                    h[a * 6 + b] += j[a] * j[b];
            }
        }
        bool accepted = false, converged = false;
        /* Marquardt's scaling: damp by lambda times the diagonal, so rotation (radians) and
         * translation (metres) are damped in proportion to their own curvature. */
        for (int tries = 0; tries < 12 && !accepted; ++tries) {
            double a[36], d[6];
            for (int i = 0; i < 6; ++i)
                for (int j = 0; j <= i; ++j)
                    a[i * 6 + j] = h[i * 6 + j] + (i == j ? lambda * fmax(h[i * 6 + i], 1e-12) : 0.0);
            for (int i = 0; i < 6; ++i)
                d[i] = -g[i];
            if (!kt_chol_factor(a, 6, 1e-300)) {
                lambda *= 10.0;
                continue;
            }
            kt_chol_solve(a, 6, d);
            kt_xform trial = kt__apply(x, d);
            double tres[8 * KT__TAG_REFINE_VIEWS_MAX], tjt[8 * KT__TAG_REFINE_VIEWS_MAX * 6];
            double tcost = kt__residuals(cams, corners, view_count, model, trial, tres, tjt);
            double step = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) +
                          sqrt(d[3] * d[3] + d[4] * d[4] + d[5] * d[5]) / (1.0 + kt_vec3_norm(x.t));
            if (tcost >= 0.0 && tcost <= cost) {
                converged = step < 1e-14 || cost - tcost <= 1e-15 * cost;
                x = trial;
                cost = tcost;
                memcpy(res, tres, m * sizeof(double));
                memcpy(jt, tjt, m * 6 * sizeof(double));
                lambda = fmax(lambda * 0.1, 1e-12);
                accepted = true;
            } else {
                if (step < 1e-15)
                    converged = true;
                lambda *= 10.0;
                if (converged)
                    break;
            }
        }
        if (!accepted || converged) {
            ++it;
            break;
        }
    }
    double h[36] = {0};
    for (size_t r = 0; r < m; ++r) {
        const double *j = jt + r * 6;
        for (int a = 0; a < 6; ++a)
            for (int b = 0; b < 6; ++b)
                h[a * 6 + b] += j[a] * j[b];
    }
    double inv[36];
    if (!kt__spd_inverse(h, 6, inv))
        return false;
    if (covariance)
        for (int i = 0; i < 36; ++i)
            covariance[i] = pixel_sigma * pixel_sigma * inv[i];
    *pose = x;
    *rms = sqrt(cost / (double)m);
    if (iterations)
        *iterations = it;
    return true;
}

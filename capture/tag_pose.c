/* capture/tag_pose.c: IPPE (Collins & Bartoli 2014) for a square tag, LM refinement through
 * the lens model, the continuity choice between the two solutions, and the quality figures. */
#include "capture/tag_pose.h"

#include <math.h>
#include <string.h>

#include "capture/markerset.h"
#include "capture/tag_pose_internal.h"

static kt_tag_pose_options kt__options(const kt_tag_pose_options *opts)
{
    kt_tag_pose_options o = {0};
    if (opts)
        o = *opts;
    if (o.pixel_sigma == 0.0)
        o.pixel_sigma = KT_TAG_POSE_PIXEL_SIGMA_DEFAULT;
    if (o.max_iterations == 0)
        o.max_iterations = KT_TAG_POSE_ITERATIONS_DEFAULT;
    if (o.continuity_ratio == 0.0)
        o.continuity_ratio = KT_TAG_POSE_CONTINUITY_RATIO_DEFAULT;
    if (o.noise_floor == 0.0)
        o.noise_floor = KT_TAG_POSE_NOISE_FLOOR_DEFAULT;
    return o;
}

/* Solves the n x n (n <= 8) system a x = b in place by Gaussian elimination with partial
 * pivoting; false when a pivot is below tol times the largest entry of its column. */
static bool kt__gauss_solve(double *a, double *b, int n, double tol)
{
    for (int c = 0; c < n; ++c) {
        int p = c;
        for (int r = c + 1; r < n; ++r)
            if (fabs(a[r * n + c]) > fabs(a[p * n + c]))
                p = r;
        double scale = 0.0;
        for (int r = 0; r < n; ++r)
            scale = fmax(scale, fabs(a[r * n + c]));
        if (!(fabs(a[p * n + c]) > tol * scale))
            return false;
        if (p != c) {
            for (int k = 0; k < n; ++k) {
                double t = a[c * n + k];
                a[c * n + k] = a[p * n + k];
                a[p * n + k] = t;
            }
            double t = b[c];
            b[c] = b[p];
            b[p] = t;
        }
        for (int r = c + 1; r < n; ++r) {
            double f = a[r * n + c] / a[c * n + c];
            for (int k = c; k < n; ++k)
                a[r * n + k] -= f * a[c * n + k];
            b[r] -= f * b[c];
        }
    }
    for (int r = n - 1; r >= 0; --r) {
        double s = b[r];
        for (int k = r + 1; k < n; ++k)
            s -= a[r * n + k] * b[k];
        b[r] = s / a[r * n + r];
    }
    return true;
}

/* Homography (h33 = 1, row-major) from the unit square (-1,-1), (1,-1), (1,1), (-1,1) to the
 * four normalised image points, by the 8 x 8 DLT system. */
static bool kt__square_homography(const double xy[8], double h[9])
{
    static const double sq[8] = {-1, -1, 1, -1, 1, 1, -1, 1};
    double a[64] = {0}, b[8];
    for (int k = 0; k < 4; ++k) {
        double X = sq[2 * k], Y = sq[2 * k + 1], u = xy[2 * k], v = xy[2 * k + 1];
        double *r0 = a + (2 * k) * 8, *r1 = a + (2 * k + 1) * 8;
        r0[0] = X, r0[1] = Y, r0[2] = 1, r0[6] = -u * X, r0[7] = -u * Y;
        r1[3] = X, r1[4] = Y, r1[5] = 1, r1[6] = -v * X, r1[7] = -v * Y;
        b[2 * k] = u;
        b[2 * k + 1] = v;
    }
    if (!kt__gauss_solve(a, b, 8, 1e-12))
        return false;
    memcpy(h, b, 8 * sizeof(double));
    h[8] = 1.0;
    for (int i = 0; i < 9; ++i)
        if (!isfinite(h[i]))
            return false;
    return true;
}

/* Translation minimising the algebraic (normalised-image) error with the rotation fixed:
 * (u_i, v_i) ~ R p_i + t is linear in t (IPPE paper, section 5). */
static bool kt__translation(const kt_mat3 *r, const kt_vec3 model[4], const double xy[8], kt_vec3 *t)
{
    double a[9] = {0}, b[3] = {0};
    for (int k = 0; k < 4; ++k) {
        kt_vec3 rp = kt_mat3_mul_vec(r, model[k]);
        double u = xy[2 * k], v = xy[2 * k + 1];
        double rows[2][3] = {{1, 0, -u}, {0, 1, -v}};
        double rhs[2] = {u * rp.z - rp.x, v * rp.z - rp.y};
        for (int i = 0; i < 2; ++i)
            for (int p = 0; p < 3; ++p) {
                b[p] += rows[i][p] * rhs[i];
                for (int q = 0; q < 3; ++q)
                    a[p * 3 + q] += rows[i][p] * rows[i][q];
            }
    }
    if (!kt__gauss_solve(a, b, 3, 1e-12))
        return false;
    *t = kt_vec3_make(b[0], b[1], b[2]);
    return true;
}

/* The two IPPE rotations for the homography h of the unit square scaled by half = size / 2. */
static bool kt__ippe_rotations(const double h[9], double half, kt_mat3 rot[2])
{
    /* Image of the centre and the homography's Jacobian there, per metre of the tag plane. */
    double v[2] = {h[2] / h[8], h[5] / h[8]};
    double j[4];
    for (int i = 0; i < 2; ++i)
        for (int c = 0; c < 2; ++c)
            j[i * 2 + c] = (h[i * 3 + c] - v[i] * h[6 + c]) / h[8] / half;
    /* Rv: the rotation taking the optical axis onto the centre's ray s = (v, 1) / |(v, 1)|
     * (Rodrigues with k = e3 x s, |k| = sin, s_z = cos > 0). */
    double n = sqrt(v[0] * v[0] + v[1] * v[1] + 1.0);
    double s[3] = {v[0] / n, v[1] / n, 1.0 / n};
    double kx = -s[1], ky = s[0], f = 1.0 / (1.0 + s[2]);
    double rv[9] = {/* row-major */
                    1.0 - f * ky * ky, f * kx * ky, ky,
                    f * kx * ky, 1.0 - f * kx * kx, -kx,
                    -ky, kx, s[2]};
    /* A = first two columns of [I | -v] Rv: the projection's derivative in Rv's frame. */
    double a[4];
    for (int i = 0; i < 2; ++i)
        for (int c = 0; c < 2; ++c)
            a[i * 2 + c] = rv[i * 3 + c] - v[i] * rv[6 + c];
    double det_a = a[0] * a[3] - a[1] * a[2];
    if (!(fabs(det_a) > 1e-12))
        return false;
    double ai[4] = {a[3] / det_a, -a[1] / det_a, -a[2] / det_a, a[0] / det_a};
    double b[4] = {ai[0] * j[0] + ai[1] * j[2], ai[0] * j[1] + ai[1] * j[3],
                   ai[2] * j[0] + ai[3] * j[2], ai[2] * j[1] + ai[3] * j[3]};
    /* B is the 2x2 block of Rv^T R scaled by 1 / depth: its largest singular value is
     * 1 / depth (the block of a rotation has singular values 1 and |cos(tilt)|). */
    double fro = b[0] * b[0] + b[1] * b[1] + b[2] * b[2] + b[3] * b[3];
    double det_b = b[0] * b[3] - b[1] * b[2];
    double smax = sqrt(0.5 * (fro + sqrt(fmax(fro * fro - 4.0 * det_b * det_b, 0.0))));
    if (!(smax > 0.0) || !isfinite(smax))
        return false;
    double m[4] = {b[0] / smax, b[1] / smax, b[2] / smax, b[3] / smax};
    /* I - M^T M = (e, f)^T (e, f) is rank one: the third row of the rotation's first two
     * columns, up to the sign that makes the two solutions. */
    double k00 = 1.0 - (m[0] * m[0] + m[2] * m[2]);
    double k11 = 1.0 - (m[1] * m[1] + m[3] * m[3]);
    double k01 = -(m[0] * m[1] + m[2] * m[3]);
    double e = sqrt(fmax(k00, 0.0)), ff = sqrt(fmax(k11, 0.0));
    if (k01 < 0.0)
        ff = -ff;
    for (int sol = 0; sol < 2; ++sol) {
        double sg = sol == 0 ? 1.0 : -1.0;
        kt_vec3 c1 = kt_vec3_make(m[0], m[2], sg * e), c2 = kt_vec3_make(m[1], m[3], sg * ff);
        /* Orthonormalise (Gram-Schmidt) against rounding in the block. */
        c1 = kt_vec3_normalize(c1);
        c2 = kt_vec3_normalize(kt_vec3_madd(c2, c1, -kt_vec3_dot(c1, c2)));
        kt_vec3 c3 = kt_vec3_cross(c1, c2);
        double rp[9] = {c1.x, c2.x, c3.x, c1.y, c2.y, c3.y, c1.z, c2.z, c3.z}; /* row-major */
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c)
                rot[sol].m[c * 3 + r] = rv[r * 3 + 0] * rp[0 * 3 + c] + rv[r * 3 + 1] * rp[1 * 3 + c] +
                                        rv[r * 3 + 2] * rp[2 * 3 + c];
    }
    return true;
}

static double kt__tri_area(const double *a, const double *b, const double *c)
{
    return 0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]));
}

/* Strictly convex with no three corners nearly collinear (relative to the edge length). */
static bool kt__quad_ok(const double xy[8])
{
    double emax = 0.0;
    for (int k = 0; k < 4; ++k) {
        const double *p = xy + 2 * k, *q = xy + 2 * ((k + 1) % 4);
        emax = fmax(emax, hypot(q[0] - p[0], q[1] - p[1]));
    }
    if (!(emax > 0.0))
        return false;
    double sign = 0.0;
    for (int k = 0; k < 4; ++k) {
        double ar = kt__tri_area(xy + 2 * k, xy + 2 * ((k + 1) % 4), xy + 2 * ((k + 2) % 4));
        if (!(fabs(ar) > 1e-6 * emax * emax))
            return false;
        if (sign != 0.0 && (ar > 0.0) != (sign > 0.0))
            return false;
        sign = ar;
    }
    return true;
}

static void kt__quality(kt_tag_pose_result *res, const kt_tag_pose_options *o)
{
    const kt_tag_pose_solution *s = &res->solutions[res->chosen];
    kt_tag_pose_quality *q = &res->quality;
    q->rms_px = s->rms_px;
    q->position_sigma = s->position_sigma;
    q->rotation_sigma = s->rotation_sigma;
    if (res->count < 2)
        q->ambiguity = 0.0;
    else if (res->solutions[1].rms_px > 0.0)
        q->ambiguity = res->solutions[0].rms_px / res->solutions[1].rms_px;
    else
        q->ambiguity = 1.0;
    double rr = s->rms_px / (2.0 * o->pixel_sigma);
    double fit = 1.0 / (1.0 + rr * rr);
    double margin = q->decision_margin < 0.0 ? 1.0 : q->decision_margin / (q->decision_margin + 30.0);
    double size = q->size_px * q->size_px / (q->size_px * q->size_px + 400.0);
    double choice = 1.0 - 0.5 * q->ambiguity;
    q->confidence = fit * margin * size * choice;
}

void kt_tag_pose_choose(kt_tag_pose_result *res, const kt_quat *previous_world_q, const kt_tag_pose_options *opts)
{
    kt_tag_pose_options o = kt__options(opts);
    res->chosen = 0;
    res->used_previous = false;
    if (previous_world_q && res->count == 2) {
        /* Continuity (documented in the header): keep the solution nearer the previous
         * orientation unless its error is clearly above the noise and much larger than the
         * other's; a flip of the lower-error solution within the noise is then ignored. */
        double a0 = kt_quat_angle_between(*previous_world_q, res->solutions[0].world_from_tag.q);
        double a1 = kt_quat_angle_between(*previous_world_q, res->solutions[1].world_from_tag.q);
        size_t near = a1 < a0 ? 1 : 0;
        double rn = res->solutions[near].rms_px, ro = res->solutions[1 - near].rms_px;
        bool override = rn > o.noise_floor * o.pixel_sigma && rn > o.continuity_ratio * ro;
        res->chosen = override ? 1 - near : near;
        res->used_previous = !override;
    }
    kt__quality(res, &o);
}

/* The refinement works in world axes already; only the sigmas are derived here. */
static void kt__sigmas(kt_tag_pose_solution *s)
{
    s->rotation_sigma = sqrt(fmax(s->covariance[0] + s->covariance[7] + s->covariance[14], 0.0));
    s->position_sigma = sqrt(fmax(s->covariance[21] + s->covariance[28] + s->covariance[35], 0.0));
}

kt_status kt_tag_pose_estimate(const kt_camera *cam, const double corners[8], double size,
                               double decision_margin, const kt_quat *previous_world_q,
                               const kt_tag_pose_options *opts, kt_tag_pose_result *out)
{
    if (!cam || !corners || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_tag_pose_estimate: NULL argument");
    if (!(size > 0.0) || !isfinite(size))
        return kt_fail(KT_ERR_INVALID_ARG, "kt_tag_pose_estimate: tag size %g, expected finite and > 0", size);
    kt_tag_pose_options o = kt__options(opts);
    if (!(o.pixel_sigma > 0.0) || !isfinite(o.pixel_sigma) || o.max_iterations < 0 ||
        !(o.continuity_ratio >= 1.0) || !(o.noise_floor >= 0.0) || !isfinite(o.continuity_ratio) ||
        !isfinite(o.noise_floor))
        return kt_fail(KT_ERR_INVALID_ARG, "kt_tag_pose_estimate: options out of range (pixel_sigma %g, "
                       "max_iterations %d, continuity_ratio %g, noise_floor %g)", o.pixel_sigma,
                       o.max_iterations, o.continuity_ratio, o.noise_floor);
    kt_status st = kt_camera_validate(cam);
    if (st != KT_OK)
        return st;
    for (int i = 0; i < 8; ++i)
        if (!isfinite(corners[i]))
            return kt_fail(KT_ERR_INVALID_ARG, "kt_tag_pose_estimate: corner %d coordinate %d is not finite", i / 2, i % 2);
    if (previous_world_q && !(fabs(kt_quat_norm(*previous_world_q) - 1.0) < 1e-3))
        return kt_fail(KT_ERR_INVALID_ARG, "kt_tag_pose_estimate: previous orientation is not a unit quaternion");

    double xy[8];
    for (int k = 0; k < 4; ++k) {
        double d[2] = {(corners[2 * k] - cam->cx) / cam->fx, (corners[2 * k + 1] - cam->cy) / cam->fy};
        if (!kt_camera_undistort_normalized(cam, d, xy + 2 * k))
            return kt_fail(KT_ERR_DEGENERATE, "kt_tag_pose_estimate: corner %d (%g, %g) does not undistort", k,
                           corners[2 * k], corners[2 * k + 1]);
    }
    if (!kt__quad_ok(xy) || !kt__quad_ok(corners))
        return kt_fail(KT_ERR_DEGENERATE, "kt_tag_pose_estimate: corners are not a convex quadrilateral "
                       "(three nearly collinear, or crossing)");
    double h[9];
    kt_mat3 rot[2];
    if (!kt__square_homography(xy, h) || !kt__ippe_rotations(h, 0.5 * size, rot))
        return kt_fail(KT_ERR_DEGENERATE, "kt_tag_pose_estimate: singular homography");

    kt_vec3 model[4];
    kt_markerset_tag_corners(size, model);
    kt_tag_pose_result r;
    memset(&r, 0, sizeof r);
    const kt_camera *cams[1] = {cam};
    for (int sol = 0; sol < 2; ++sol) {
        kt_vec3 t;
        if (!kt__translation(&rot[sol], model, xy, &t))
            continue;
        kt_xform ct = kt_xform_make(t, kt_quat_from_mat3(&rot[sol]));
        /* Seen from the front: every corner in front of the camera and the face normal
         * pointing back at it (capture/markerset.h: cameras look at the +z side). */
        bool ok = kt_vec3_dot(kt_quat_rotate(ct.q, kt_vec3_make(0, 0, 1)), t) < 0.0;
        for (int k = 0; k < 4 && ok; ++k)
            ok = kt_xform_point(ct, model[k]).z > 0.0;
        if (!ok)
            continue;
        kt_tag_pose_solution s;
        memset(&s, 0, sizeof s);
        s.ippe_camera_from_tag = ct;
        kt_xform wt = kt_xform_mul(cam->world_from_camera, ct);
        if (!kt__tag_pose_refine(cams, corners, 1, size, o.pixel_sigma, o.max_iterations, &wt, &s.rms_px,
                                 s.covariance, &s.iterations))
            continue;
        ct = kt_xform_mul(kt_xform_inverse(cam->world_from_camera), wt);
        ok = kt_vec3_dot(kt_quat_rotate(ct.q, kt_vec3_make(0, 0, 1)), ct.t) < 0.0;
        if (!ok || !isfinite(s.rms_px))
            continue;
        s.world_from_tag = wt;
        s.camera_from_tag = ct;
        kt__sigmas(&s);
        /* Both starts may descend to the same minimum (a near, large tag): keep one. */
        if (r.count == 1 && kt_quat_angle_between(r.solutions[0].world_from_tag.q, wt.q) < 1e-6 &&
            kt_vec3_norm(kt_vec3_sub(r.solutions[0].world_from_tag.t, wt.t)) < 1e-9 * (1.0 + kt_vec3_norm(ct.t)))
            continue;
        r.solutions[r.count++] = s;
    }
    if (r.count == 0)
        return kt_fail(KT_ERR_DEGENERATE, "kt_tag_pose_estimate: no pose has the tag's face in front of the "
                       "camera (tag behind the camera or seen from its back)");
    if (r.count == 2 && r.solutions[1].rms_px < r.solutions[0].rms_px) {
        kt_tag_pose_solution t = r.solutions[0];
        r.solutions[0] = r.solutions[1];
        r.solutions[1] = t;
    }
    double area = fabs(kt__tri_area(corners, corners + 2, corners + 4) + kt__tri_area(corners, corners + 4, corners + 6));
    r.quality.size_px = sqrt(area);
    r.quality.decision_margin = decision_margin;
    kt_tag_pose_choose(&r, previous_world_q, &o);
    *out = r;
    return KT_OK;
}

kt_status kt_tag_pose_from_detection(const kt_camera *cam, const kt_tag_detection *det, double size,
                                     const kt_quat *previous_world_q, const kt_tag_pose_options *opts,
                                     kt_tag_pose_result *out)
{
    if (!det)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_tag_pose_from_detection: NULL detection");
    double c[8];
    for (int k = 0; k < 4; ++k) {
        c[2 * k] = det->corners[k][0] - 0.5;
        c[2 * k + 1] = det->corners[k][1] - 0.5;
    }
    return kt_tag_pose_estimate(cam, c, size, det->decision_margin, previous_world_q, opts, out);
}

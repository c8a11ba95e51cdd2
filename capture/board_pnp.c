/* capture/board_pnp.c: camera_from_board of one view of a planar board (extrinsics.h,
 * kt_board_pnp): homography, Zhang's decomposition, then robust Gauss-Newton. */
#include <math.h>
#include <stdlib.h>

#include "capture/extrinsics.h"
#include "solver/linalg.h"

#define PNP_ITERATIONS 30

/* Homography H (row-major, h33 = 1) with (x, y, 1) ~ H (X, Y, 1) from the undistorted
 * normalised points xy[2 n]: the linear least-squares form of the DLT (Hartley and
 * Zisserman, 4.1, with h33 fixed; sound unless the board origin lies in the camera's
 * z = 0 plane). Board coordinates are centred and scaled first for conditioning. */
static bool homography(const kt_vec3 *pts, const double *xy, size_t n, double h[9])
{
    double mx = 0.0, my = 0.0, s = 0.0;
    for (size_t i = 0; i < n; ++i)
        mx += pts[i].x, my += pts[i].y;
    mx /= (double)n, my /= (double)n;
    for (size_t i = 0; i < n; ++i)
        s += hypot(pts[i].x - mx, pts[i].y - my);
    s /= (double)n;
    if (!(s > 0.0))
        return false;
    double *a = malloc(sizeof(double) * 2 * n * 8), *b = malloc(sizeof(double) * 2 * n);
    if (a == NULL || b == NULL) {
        free(a), free(b);
        return false;
    }
    for (size_t i = 0; i < n; ++i) {
        double X = (pts[i].x - mx) / s, Y = (pts[i].y - my) / s, x = xy[2 * i], y = xy[2 * i + 1];
        double *r0 = a + 16 * i, *r1 = r0 + 8;
        r0[0] = X, r0[1] = Y, r0[2] = 1, r0[3] = 0, r0[4] = 0, r0[5] = 0, r0[6] = -x * X, r0[7] = -x * Y;
        r1[0] = 0, r1[1] = 0, r1[2] = 0, r1[3] = X, r1[4] = Y, r1[5] = 1, r1[6] = -y * X, r1[7] = -y * Y;
        b[2 * i] = x, b[2 * i + 1] = y;
    }
    double g[8];
    int ok = kt_qr_lsq_solve(a, 2 * n, 8, b, g);
    free(a), free(b);
    if (!ok)
        return false;
    /* Undo the normalisation: H = G T with T (X, Y, 1) = ((X - mx) / s, (Y - my) / s, 1). */
    const double G[9] = {g[0], g[1], g[2], g[3], g[4], g[5], g[6], g[7], 1.0};
    for (int r = 0; r < 3; ++r) {
        h[3 * r + 0] = G[3 * r + 0] / s;
        h[3 * r + 1] = G[3 * r + 1] / s;
        h[3 * r + 2] = G[3 * r + 2] - (G[3 * r + 0] * mx + G[3 * r + 1] * my) / s;
    }
    return true;
}

/* H ~ [r1 r2 t] (Zhang 2000, 3.1): the scale from the mean of the first two columns'
 * norms, the sign that puts the board in front, r3 = r1 x r2; the matrix is not
 * exactly orthonormal, kt_quat_from_mat3 gives a nearby rotation for the refinement. */
static bool decompose(const double h[9], kt_xform *out)
{
    kt_vec3 c1 = kt_vec3_make(h[0], h[3], h[6]), c2 = kt_vec3_make(h[1], h[4], h[7]);
    kt_vec3 c3 = kt_vec3_make(h[2], h[5], h[8]);
    double n = 0.5 * (kt_vec3_norm(c1) + kt_vec3_norm(c2));
    if (!(n > 0.0) || !isfinite(n))
        return false;
    double l = (c3.z < 0.0 ? -1.0 : 1.0) / n;
    kt_vec3 r1 = kt_vec3_normalize(kt_vec3_scale(c1, l)), r2 = kt_vec3_scale(c2, l);
    r2 = kt_vec3_normalize(kt_vec3_sub(r2, kt_vec3_scale(r1, kt_vec3_dot(r1, r2))));
    kt_vec3 r3 = kt_vec3_cross(r1, r2);
    kt_mat3 m = {{r1.x, r1.y, r1.z, r2.x, r2.y, r2.z, r3.x, r3.y, r3.z}};
    out->q = kt_quat_from_mat3(&m);
    out->t = kt_vec3_scale(c3, l);
    return true;
}

/* Gauss-Newton with Levenberg damping on camera_from_board, the increment
 * R <- exp(dtheta) R, t <- t + dt, so d p_cam / d dtheta = -[R p]x. Each residual gets
 * the Huber IRLS weight min(1, k / |r|). Returns false when no pose keeps every point in
 * front of the camera. */
static bool refine(const kt_camera *cam, const kt_vec3 *pts, const double *px, size_t n, double k, kt_xform *x)
{
    double lambda = 1e-3;
    double cost = INFINITY;
    for (int it = 0; it < PNP_ITERATIONS; ++it) {
        double H[36] = {0}, g[6] = {0}, c = 0.0;
        bool ok = true;
        for (size_t i = 0; i < n && ok; ++i) {
            kt_vec3 rp = kt_quat_rotate(x->q, pts[i]);
            kt_vec3 pc = kt_vec3_add(rp, x->t);
            double uv[2], J[6];
            if (!kt_camera_project_camera(cam, pc, uv, J)) {
                ok = false;
                break;
            }
            double r[2] = {uv[0] - px[2 * i], uv[1] - px[2 * i + 1]};
            double e = hypot(r[0], r[1]);
            double w = e > k ? k / e : 1.0;
            c += e > k ? k * (2.0 * e - k) : e * e;
            /* A = J [-[rp]x | I], 2 x 6. */
            double A[12];
            for (int row = 0; row < 2; ++row) {
                const double *j = J + 3 * row;
                /* Row j of the projection Jacobian times -[rp]x is (rp x j)^T. */
                kt_vec3 jv = kt_vec3_make(j[0], j[1], j[2]);
                kt_vec3 cr = kt_vec3_cross(rp, jv);
                A[6 * row + 0] = cr.x, A[6 * row + 1] = cr.y, A[6 * row + 2] = cr.z;
                A[6 * row + 3] = j[0], A[6 * row + 4] = j[1], A[6 * row + 5] = j[2];
            }
            for (int a = 0; a < 6; ++a) {
                g[a] += w * (A[a] * r[0] + A[6 + a] * r[1]);
                for (int b = 0; b <= a; ++b)
                    H[6 * a + b] += w * (A[a] * A[b] + A[6 + a] * A[6 + b]);
            }
        }
        if (!ok)
            return false;
        if (c > cost)
            return true; /* the accepted point's cost, recomputed, never rises: a guard */
        cost = c;
        /* Try damped steps until one lowers the cost. */
        bool stepped = false;
        for (int tries = 0; tries < 10 && !stepped; ++tries) {
            double L[36], d[6];
            for (int a = 0; a < 36; ++a)
                L[a] = H[a];
            for (int a = 0; a < 6; ++a) {
                L[7 * a] *= 1.0 + lambda;
                d[a] = -g[a];
            }
            if (!kt_chol_factor(L, 6, 1e-300)) {
                lambda *= 10.0;
                continue;
            }
            kt_chol_solve(L, 6, d);
            kt_xform y;
            y.q = kt_quat_normalize(kt_quat_mul(kt_quat_from_rotvec(kt_vec3_make(d[0], d[1], d[2])), x->q));
            y.t = kt_vec3_add(x->t, kt_vec3_make(d[3], d[4], d[5]));
            double cy = 0.0;
            bool front = true;
            for (size_t i = 0; i < n; ++i) {
                double uv[2];
                if (!kt_camera_project_camera(cam, kt_xform_point(y, pts[i]), uv, NULL)) {
                    front = false;
                    break;
                }
                double e = hypot(uv[0] - px[2 * i], uv[1] - px[2 * i + 1]);
                cy += e > k ? k * (2.0 * e - k) : e * e;
            }
            if (front && cy <= c) {
                *x = y;
                stepped = true;
                lambda = fmax(lambda * 0.1, 1e-9);
                double step = 0.0;
                for (int a = 0; a < 6; ++a)
                    step += d[a] * d[a];
                if (c - cy <= 1e-12 * c || step < 1e-20)
                    return true;
            } else {
                lambda *= 10.0;
            }
        }
        if (!stepped)
            return true;
    }
    return true;
}

bool kt_board_pnp(const kt_camera *cam, const kt_vec3 *pts, const double *px, size_t n, double huber_px,
                  kt_xform *out)
{
    if (cam == NULL || pts == NULL || px == NULL || out == NULL || n < 4)
        return false;
    double *xy = malloc(sizeof(double) * 2 * n);
    if (xy == NULL)
        return false;
    for (size_t i = 0; i < n; ++i) {
        kt_vec3 ray;
        if (!kt_camera_unproject(cam, px + 2 * i, &ray)) {
            free(xy);
            return false;
        }
        xy[2 * i] = ray.x, xy[2 * i + 1] = ray.y;
    }
    double h[9];
    kt_xform x;
    bool ok = homography(pts, xy, n, h) && decompose(h, &x);
    free(xy);
    if (!ok || !refine(cam, pts, px, n, huber_px > 0.0 ? huber_px : 1.0, &x))
        return false;
    if (!isfinite(x.t.x) || !isfinite(x.t.y) || !isfinite(x.t.z) || !isfinite(x.q.w))
        return false;
    *out = x;
    return true;
}

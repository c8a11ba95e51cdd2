/* capture/pose_fuse.c: fusion of pose estimates of one tag in one frame (capture/triangulate.h). */
#include "capture/triangulate.h"

#include <math.h>
#include <string.h>

#include "capture/tag_pose_internal.h"

kt_pose_estimate kt_pose_estimate_from_single(const kt_tag_pose_result *r)
{
    kt_pose_estimate e;
    const kt_tag_pose_solution *s = &r->solutions[r->chosen];
    e.world_from_tag = s->world_from_tag;
    memcpy(e.covariance, s->covariance, sizeof e.covariance);
    e.confidence = r->quality.confidence;
    return e;
}

kt_pose_estimate kt_pose_estimate_from_multiview(const kt_multiview_tag_pose *p, double pixel_sigma)
{
    kt_pose_estimate e;
    if (!(pixel_sigma > 0.0))
        pixel_sigma = KT_TAG_POSE_PIXEL_SIGMA_DEFAULT;
    e.world_from_tag = p->world_from_tag;
    memcpy(e.covariance, p->covariance, sizeof e.covariance);
    double rr = p->rms_px / (2.0 * pixel_sigma);
    e.confidence = 1.0 / (1.0 + rr * rr);
    return e;
}

static void kt__block(const double c[36], int off, double b[9])
{
    for (int r = 0; r < 3; ++r)
        for (int k = 0; k < 3; ++k)
            b[r * 3 + k] = c[(off + r) * 6 + off + k];
}

kt_status kt_pose_fuse(const kt_pose_estimate *estimates, size_t count, kt_pose_estimate *out)
{
    if (!estimates || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_pose_fuse: NULL argument");
    if (count < 1 || count > KT_TRIANGULATE_VIEWS_MAX)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_pose_fuse: %zu estimates, expected 1..%d", count,
                       KT_TRIANGULATE_VIEWS_MAX);
    double pinfo[KT_TRIANGULATE_VIEWS_MAX][9], rinfo[KT_TRIANGULATE_VIEWS_MAX][9];
    size_t first = count;
    for (size_t i = 0; i < count; ++i) {
        const kt_pose_estimate *e = &estimates[i];
        bool finite = isfinite(e->world_from_tag.t.x) && isfinite(e->world_from_tag.t.y) &&
                      isfinite(e->world_from_tag.t.z) && isfinite(kt_quat_norm(e->world_from_tag.q));
        for (int k = 0; k < 36; ++k)
            finite = finite && isfinite(e->covariance[k]);
        if (!finite || !(e->confidence >= 0.0 && e->confidence <= 1.0))
            return kt_fail(KT_ERR_INVALID_ARG, "kt_pose_fuse: estimate %zu has non-finite values or a confidence "
                           "outside [0, 1]", i);
        if (e->confidence == 0.0)
            continue;
        double b[9];
        kt__block(e->covariance, 3, b);
        if (!kt__spd_inverse(b, 3, pinfo[i]))
            return kt_fail(KT_ERR_DEGENERATE, "kt_pose_fuse: position covariance of estimate %zu is not positive definite", i);
        kt__block(e->covariance, 0, b);
        if (!kt__spd_inverse(b, 3, rinfo[i]))
            return kt_fail(KT_ERR_DEGENERATE, "kt_pose_fuse: rotation covariance of estimate %zu is not positive definite", i);
        for (int k = 0; k < 9; ++k) {
            pinfo[i][k] *= e->confidence;
            rinfo[i][k] *= e->confidence;
        }
        if (first == count || e->confidence > estimates[first].confidence)
            first = i;
    }
    if (first == count)
        return kt_fail(KT_ERR_DEGENERATE, "kt_pose_fuse: no estimate has a positive confidence");

    /* Position: information-weighted mean. */
    double ps[9] = {0}, pb[3] = {0};
    double rs[9] = {0};
    for (size_t i = 0; i < count; ++i) {
        if (estimates[i].confidence == 0.0)
            continue;
        kt_vec3 t = estimates[i].world_from_tag.t;
        double tv[3] = {t.x, t.y, t.z};
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c) {
                ps[r * 3 + c] += pinfo[i][r * 3 + c];
                rs[r * 3 + c] += rinfo[i][r * 3 + c];
                pb[r] += pinfo[i][r * 3 + c] * tv[c];
            }
    }
    double pcov[9], rcov[9];
    if (!kt__spd_inverse(ps, 3, pcov) || !kt__spd_inverse(rs, 3, rcov))
        return kt_fail(KT_ERR_DEGENERATE, "kt_pose_fuse: summed information is singular");
    kt_vec3 x = kt_vec3_make(pcov[0] * pb[0] + pcov[1] * pb[1] + pcov[2] * pb[2],
                             pcov[3] * pb[0] + pcov[4] * pb[1] + pcov[5] * pb[2],
                             pcov[6] * pb[0] + pcov[7] * pb[1] + pcov[8] * pb[2]);

    /* Orientation: weighted mean in the tangent space at the current mean (perturbations
     * q = exp(w) q_mean, world axes, as the covariances). */
    kt_quat q = estimates[first].world_from_tag.q;
    for (int it = 0; it < 10; ++it) {
        double b[3] = {0};
        for (size_t i = 0; i < count; ++i) {
            if (estimates[i].confidence == 0.0)
                continue;
            kt_vec3 e = kt_quat_to_rotvec(kt_quat_mul(estimates[i].world_from_tag.q, kt_quat_conj(q)));
            double ev[3] = {e.x, e.y, e.z};
            for (int r = 0; r < 3; ++r)
                for (int c = 0; c < 3; ++c)
                    b[r] += rinfo[i][r * 3 + c] * ev[c];
        }
        kt_vec3 d = kt_vec3_make(rcov[0] * b[0] + rcov[1] * b[1] + rcov[2] * b[2],
                                 rcov[3] * b[0] + rcov[4] * b[1] + rcov[5] * b[2],
                                 rcov[6] * b[0] + rcov[7] * b[1] + rcov[8] * b[2]);
        q = kt_quat_normalize(kt_quat_mul(kt_quat_from_rotvec(d), q));
        if (kt_vec3_norm(d) < 1e-14)
            break;
    }

    /* Consistency: summed squared Mahalanobis distances of the inputs from the result. */
    double d2 = 0.0, miss = 1.0;
    size_t used = 0;
    for (size_t i = 0; i < count; ++i) {
        if (estimates[i].confidence == 0.0)
            continue;
        ++used;
        miss *= 1.0 - estimates[i].confidence;
        kt_vec3 dp = kt_vec3_sub(estimates[i].world_from_tag.t, x);
        kt_vec3 dr = kt_quat_to_rotvec(kt_quat_mul(estimates[i].world_from_tag.q, kt_quat_conj(q)));
        double pv[3] = {dp.x, dp.y, dp.z}, rv[3] = {dr.x, dr.y, dr.z};
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c)
                d2 += (pv[r] * pinfo[i][r * 3 + c] * pv[c] + rv[r] * rinfo[i][r * 3 + c] * rv[c]) /
                      estimates[i].confidence;
    }
    kt_pose_estimate f;
    memset(&f, 0, sizeof f);
    f.world_from_tag = kt_xform_make(x, q);
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
            f.covariance[r * 6 + c] = rcov[r * 3 + c];
            f.covariance[(r + 3) * 6 + c + 3] = pcov[r * 3 + c];
        }
    f.confidence = (1.0 - miss) * exp(-d2 / (2.0 * 6.0 * (double)used));
    *out = f;
    return KT_OK;
}

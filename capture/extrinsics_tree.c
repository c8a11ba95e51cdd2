/* capture/extrinsics_tree.c: the camera graph of the extrinsics solve (extrinsics.h steps
 * 1, 3 and 4): capture times of the views and their clustering into board poses, the
 * relative-pose samples of camera pairs and their robust average, and the maximum spanning
 * tree that chains every camera to camera 0. */
#include "capture/extrinsics_internal.h"

#include <math.h>
#include <stdlib.h>

/* Samples within this angle of the rotation medoid enter the mean (step 3). */
#define INLIER_ANGLE (2.0 * KT_PI / 180.0)

int kt__ext_cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : (x > y ? 1 : 0);
}

double kt__ext_view_time(const kt__ext_ctx *x, const kt__ext_view *v)
{
    const kt_extrinsics_input *in = x->in;
    double off = in->time_offsets ? in->time_offsets[v->camera] : 0.0;
    return (double)(v->frame + in->cameras[v->camera].frame_offset + x->shift[v->camera]) / kt__ext_rate(in, v->camera) +
           off;
}

kt_xform kt__ext_robust_average(const kt_xform *s, size_t n, double *scratch)
{
    size_t best = 0;
    double best_sum = INFINITY;
    for (size_t i = 0; i < n; ++i) {
        double sum = 0.0;
        for (size_t j = 0; j < n; ++j)
            sum += kt_quat_angle_between(s[i].q, s[j].q);
        if (sum < best_sum)
            best_sum = sum, best = i;
    }
    kt_quat m = s[best].q, acc = {0, 0, 0, 0};
    for (size_t i = 0; i < n; ++i)
        if (kt_quat_angle_between(m, s[i].q) <= INLIER_ANGLE)
            acc = kt_quat_add(acc, kt_quat_dot(m, s[i].q) < 0.0 ? kt_quat_neg(s[i].q) : s[i].q);
    kt_xform out;
    out.q = kt_quat_normalize(acc);
    double t[3];
    for (int c = 0; c < 3; ++c) {
        size_t j = 0;
        for (size_t i = 0; i < n; ++i)
            if (kt_quat_angle_between(m, s[i].q) <= INLIER_ANGLE)
                scratch[j++] = c == 0 ? s[i].t.x : (c == 1 ? s[i].t.y : s[i].t.z);
        qsort(scratch, j, sizeof(double), kt__ext_cmp_double);
        t[c] = j % 2 ? scratch[j / 2] : 0.5 * (scratch[j / 2 - 1] + scratch[j / 2]);
    }
    out.t = kt_vec3_make(t[0], t[1], t[2]);
    return out;
}

size_t kt__ext_pair_samples(const kt__ext_ctx *x, size_t a, size_t b, kt_xform *samples, size_t (*pairs)[2], size_t cap)
{
    size_t n = 0;
    for (size_t i = 0; i < x->view_count; ++i) {
        const kt__ext_view *va = &x->views[i];
        if (va->camera != a || !va->ok)
            continue;
        double ta = kt__ext_view_time(x, va);
        for (size_t j = 0; j < x->view_count && n < cap; ++j) {
            const kt__ext_view *vb = &x->views[j];
            if (vb->camera != b || !vb->ok || fabs(kt__ext_view_time(x, vb) - ta) > x->s.tolerance)
                continue;
            samples[n] = kt_xform_mul(va->cam_from_board, kt_xform_inverse(vb->cam_from_board));
            pairs[n][0] = i, pairs[n][1] = j;
            ++n;
            break;
        }
    }
    return n;
}

size_t kt__ext_cluster_times(kt__ext_ctx *x, double *times)
{
    size_t n = 0;
    for (size_t i = 0; i < x->view_count; ++i)
        if (x->views[i].ok)
            times[n++] = kt__ext_view_time(x, &x->views[i]);
    qsort(times, n, sizeof(double), kt__ext_cmp_double);
    size_t m = 0;
    for (size_t i = 0; i < n; ++i)
        if (m == 0 || times[i] - times[m - 1] > x->s.tolerance)
            times[m++] = times[i];
    for (size_t i = 0; i < x->view_count; ++i) {
        kt__ext_view *w = &x->views[i];
        if (!w->ok)
            continue;
        double t = kt__ext_view_time(x, w);
        size_t lo = 0, hi = m; /* the last cluster start <= t */
        while (hi - lo > 1) {
            size_t mid = (lo + hi) / 2;
            if (times[mid] <= t)
                lo = mid;
            else
                hi = mid;
        }
        w->time = lo;
    }
    return m;
}

void kt__ext_camera_tree(const kt__ext_ctx *x, kt__ext_scratch *sc, size_t *shared, kt_xform *rel, int *parent,
                         kt_xform *cam_from_world, kt_extrinsics_camera_report *rep, bool *unreached)
{
    const size_t nc = x->in->camera_count;
    /* Relative poses of every pair with enough shared times (step 3). */
    for (size_t a = 0; a < nc; ++a)
        for (size_t b = a + 1; b < nc; ++b) {
            size_t n = kt__ext_pair_samples(x, a, b, sc->samples, sc->pairs, sc->cap);
            shared[a * nc + b] = shared[b * nc + a] = n;
            if (n < x->s.min_shared)
                continue;
            rel[a * nc + b] = kt__ext_robust_average(sc->samples, n, sc->d);
            rel[b * nc + a] = kt_xform_inverse(rel[a * nc + b]);
        }
    /* Prim's maximum spanning tree from camera 0 (step 4). */
    for (size_t c = 0; c < nc; ++c)
        unreached[c] = c != 0, parent[c] = -1;
    cam_from_world[0] = kt_xform_identity();
    for (size_t round = 1; round < nc; ++round) {
        size_t best = 0, ba = 0, bb = 0;
        for (size_t a = 0; a < nc; ++a)
            for (size_t b = 0; b < nc; ++b)
                if (!unreached[a] && unreached[b] && shared[a * nc + b] >= x->s.min_shared && shared[a * nc + b] > best)
                    best = shared[a * nc + b], ba = a, bb = b;
        if (best == 0)
            break;
        unreached[bb] = false;
        parent[bb] = (int)ba;
        cam_from_world[bb] = kt_xform_mul(rel[bb * nc + ba], cam_from_world[ba]);
        rep[bb].parent = (int)ba;
        rep[bb].shared_with_parent = best;
    }
    rep[0].parent = -1;
}

/* Gap filling for marker tracks (capture/track_filter.h).
 *
 * Positions use the Lagrange cubic through the two valid samples on either side of the
 * gap (exact for cubic motion, so a marker on a smooth limb keeps its curvature across
 * the gap); with only one valid sample on a side the line through the two ends, since a
 * one-sided cubic would extrapolate a noise-driven slope. Orientations use slerp
 * (Shoemake 1985): constant angular velocity between the two ends.
 */
#include "capture/track_filter.h"

#include <math.h>

static int kt__valid(const kt_marker_tracks *t, size_t f, size_t m)
{
    return (kt_marker_tracks_at_const(t, f, m)->flags & KT_SAMPLE_VALID) != 0;
}

/* Lagrange basis weights at x for nodes xs[4]. */
static void kt__lagrange4(const double xs[4], double x, double w[4])
{
    for (int i = 0; i < 4; ++i) {
        double num = 1.0, den = 1.0;
        for (int j = 0; j < 4; ++j) {
            if (j == i)
                continue;
            num *= x - xs[j];
            den *= xs[i] - xs[j];
        }
        w[i] = num / den;
    }
}

static size_t kt__fill_one(kt_marker_tracks *t, size_t m, size_t a, size_t b, double tau)
{
    const kt_marker_sample sa = *kt_marker_tracks_at_const(t, a, m), sb = *kt_marker_tracks_at_const(t, b, m);
    int cubic = a >= 1 && kt__valid(t, a - 1, m) && b + 1 < t->frame_count && kt__valid(t, b + 1, m);
    kt_vec3 p0 = sa.position, p3 = sb.position;
    if (cubic) {
        p0 = kt_marker_tracks_at_const(t, a - 1, m)->position;
        p3 = kt_marker_tracks_at_const(t, b + 1, m)->position;
    }
    const double xs[4] = {(double)a - 1.0, (double)a, (double)b, (double)b + 1.0};
    int orient = (sa.flags & KT_SAMPLE_HAS_ORIENTATION) && (sb.flags & KT_SAMPLE_HAS_ORIENTATION);
    kt_quat qa = kt_quat_normalize(sa.orientation), qb = kt_quat_normalize(sb.orientation);
    double base = sa.confidence < sb.confidence ? sa.confidence : sb.confidence;
    double sd = sa.std_dev > sb.std_dev ? sa.std_dev : sb.std_dev;
    for (size_t f = a + 1; f < b; ++f) {
        kt_marker_sample *s = kt_marker_tracks_at(t, f, m);
        double u = (double)(f - a) / (double)(b - a);
        if (cubic) {
            double w[4];
            kt__lagrange4(xs, (double)f, w);
            s->position = kt_vec3_scale(p0, w[0]);
            s->position = kt_vec3_madd(s->position, sa.position, w[1]);
            s->position = kt_vec3_madd(s->position, sb.position, w[2]);
            s->position = kt_vec3_madd(s->position, p3, w[3]);
        } else {
            s->position = kt_vec3_lerp(sa.position, sb.position, u);
        }
        size_t d = f - a < b - f ? f - a : b - f;
        s->confidence = (float)(base * exp(-((double)d / t->frame_rate) / tau));
        s->std_dev = (float)sd;
        s->flags = KT_SAMPLE_VALID | KT_SAMPLE_FILLED;
        if (orient) {
            s->orientation = kt_quat_slerp(qa, qb, u);
            s->flags |= KT_SAMPLE_HAS_ORIENTATION;
        } else {
            s->orientation = kt_quat_identity();
        }
    }
    return b - a - 1;
}

kt_status kt_track_fill_gaps(kt_marker_tracks *tracks, const kt_track_filter_options *options,
                             size_t *filled_per_marker)
{
    if (!tracks)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_track_fill_gaps: tracks is NULL");
    kt_status st = kt_track_filter_options_validate(options, tracks->frame_rate);
    if (st != KT_OK)
        return st;
    kt_track_filter_options o = kt_track_filter_options_resolve(options);
    size_t max_gap = o.max_gap_frames;
    if (max_gap == 0) {
        double frames = floor(o.max_gap_seconds * tracks->frame_rate + 1e-9);
        max_gap = frames >= (double)tracks->frame_count ? tracks->frame_count : (size_t)frames;
    }
    for (size_t m = 0; m < tracks->marker_count; ++m) {
        size_t filled = 0, last = (size_t)-1;
        for (size_t f = 0; f < tracks->frame_count; ++f) {
            if (!kt__valid(tracks, f, m))
                continue;
            if (last != (size_t)-1 && f - last > 1 && f - last - 1 <= max_gap)
                filled += kt__fill_one(tracks, m, last, f, o.fill_confidence_time);
            last = f;
        }
        if (filled_per_marker)
            filled_per_marker[m] = filled;
    }
    return KT_OK;
}

/* Outlier rejection for marker tracks (capture/track_filter.h).
 *
 * The speed and orientation tests are a consensus over segments rather than a per-pair
 * threshold: a jump between samples i and i+1 says one of them is wrong but not which.
 * Cutting the track at every implausible jump and trusting the longest piece resolves it
 * the way a human editor does (the trajectory that persists is the marker), and it removes
 * a swapped run in one piece because its samples agree with each other. The acceleration
 * test is a leave-one-out residual (the linear-interpolation error bound
 * |f(t) - L(t)| <= max|f''| (t - ta)(tb - t) / 2) with non-maximum suppression, so a spike
 * that also disturbs its neighbours' residuals (by half) removes only itself.
 */
#include "capture/track_filter.h"

#include <math.h>
#include <stdlib.h>

#define KT__MAX_ACCEL_PASSES 64

typedef struct kt__outlier_ctx {
    const kt_marker_tracks *t;
    size_t marker;
    kt_track_filter_options o;
    size_t *idx;          /* [frame_count] frames of the samples under test */
    size_t *seg;          /* [frame_count + 1] segment starts into idx */
    unsigned char *keep;  /* [frame_count] */
    double *excess;       /* [frame_count] */
} kt__outlier_ctx;

static const kt_marker_sample *kt__s(const kt__outlier_ctx *c, size_t frame)
{
    return kt_marker_tracks_at_const(c->t, frame, c->marker);
}

static int kt__sample_finite(const kt_marker_sample *s)
{
    if (!isfinite(s->position.x) || !isfinite(s->position.y) || !isfinite(s->position.z))
        return 0;
    if (!isfinite(s->confidence) || !isfinite(s->std_dev))
        return 0;
    if (s->flags & KT_SAMPLE_HAS_ORIENTATION) {
        const kt_quat q = s->orientation;
        if (!isfinite(q.x) || !isfinite(q.y) || !isfinite(q.z) || !isfinite(q.w) || kt_quat_norm(q) < 1e-6)
            return 0;
    }
    return 1;
}

static double kt__slack(const kt__outlier_ctx *c, const kt_marker_sample *a, const kt_marker_sample *b)
{
    double sa = a->std_dev > 0.0f ? (double)a->std_dev : 0.0, sb = b->std_dev > 0.0f ? (double)b->std_dev : 0.0;
    return c->o.position_tolerance + 3.0 * (sa + sb);
}

/* Whether the samples at frames fa < fb are consistent (mode 0: speed, 1: orientation). */
static int kt__consistent(const kt__outlier_ctx *c, int mode, size_t fa, size_t fb)
{
    const kt_marker_sample *a = kt__s(c, fa), *b = kt__s(c, fb);
    double frames = (double)(fb - fa);
    if (mode == 0) {
        double dt = frames / c->t->frame_rate;
        return kt_vec3_norm(kt_vec3_sub(b->position, a->position)) <= c->o.max_speed * dt + kt__slack(c, a, b);
    }
    return kt_quat_angle_between(kt_quat_normalize(a->orientation), kt_quat_normalize(b->orientation)) <=
           c->o.max_orientation_jump * frames;
}

/* Segment chaining over the valid samples (with an orientation, for mode 1); returns the
 * number of samples made invalid. */
static size_t kt__chain(kt__outlier_ctx *c, int mode, kt_marker_tracks *t)
{
    size_t n = 0;
    uint32_t need = KT_SAMPLE_VALID | (mode == 1 ? KT_SAMPLE_HAS_ORIENTATION : 0u);
    for (size_t f = 0; f < t->frame_count; ++f)
        if ((kt__s(c, f)->flags & need) == need)
            c->idx[n++] = f;
    if (n < 2)
        return 0;
    size_t segs = 0;
    c->seg[segs++] = 0;
    for (size_t k = 1; k < n; ++k)
        if (!kt__consistent(c, mode, c->idx[k - 1], c->idx[k]))
            c->seg[segs++] = k;
    c->seg[segs] = n;
    if (segs == 1)
        return 0;
    size_t anchor = 0;
    for (size_t s = 1; s < segs; ++s)
        if (c->seg[s + 1] - c->seg[s] > c->seg[anchor + 1] - c->seg[anchor])
            anchor = s;
    for (size_t k = 0; k < n; ++k)
        c->keep[k] = 0;
    for (size_t k = c->seg[anchor]; k < c->seg[anchor + 1]; ++k)
        c->keep[k] = 1;
    size_t last = c->seg[anchor + 1] - 1;
    for (size_t s = anchor + 1; s < segs; ++s) {
        if (!kt__consistent(c, mode, c->idx[last], c->idx[c->seg[s]]))
            continue;
        for (size_t k = c->seg[s]; k < c->seg[s + 1]; ++k)
            c->keep[k] = 1;
        last = c->seg[s + 1] - 1;
    }
    size_t first = c->seg[anchor];
    for (size_t s = anchor; s-- > 0;) {
        if (!kt__consistent(c, mode, c->idx[c->seg[s + 1] - 1], c->idx[first]))
            continue;
        for (size_t k = c->seg[s]; k < c->seg[s + 1]; ++k)
            c->keep[k] = 1;
        first = c->seg[s];
    }
    size_t removed = 0;
    for (size_t k = 0; k < n; ++k) {
        if (c->keep[k])
            continue;
        kt_marker_sample *s = kt_marker_tracks_at(t, c->idx[k], c->marker);
        s->flags = 0;
        s->confidence = 0.0f;
        ++removed;
    }
    return removed;
}

/* Acceleration spikes by leave-one-out residuals with non-maximum suppression. */
static size_t kt__accel(kt__outlier_ctx *c, kt_marker_tracks *t)
{
    size_t n = 0;
    for (size_t f = 0; f < t->frame_count; ++f)
        if (kt__s(c, f)->flags & KT_SAMPLE_VALID)
            c->idx[n++] = f;
    size_t removed = 0;
    const double rate = t->frame_rate;
    for (int pass = 0; pass < KT__MAX_ACCEL_PASSES && n >= 3; ++pass) {
        c->excess[0] = c->excess[n - 1] = 0.0;
        for (size_t k = 1; k + 1 < n; ++k) {
            const kt_marker_sample *a = kt__s(c, c->idx[k - 1]), *s = kt__s(c, c->idx[k]),
                                   *b = kt__s(c, c->idx[k + 1]);
            double ta = (double)(c->idx[k] - c->idx[k - 1]) / rate, tb = (double)(c->idx[k + 1] - c->idx[k]) / rate;
            kt_vec3 pred = kt_vec3_lerp(a->position, b->position, ta / (ta + tb));
            double r = kt_vec3_norm(kt_vec3_sub(s->position, pred));
            const kt_marker_sample *wide = a->std_dev > b->std_dev ? a : b;
            double allowed = 0.5 * c->o.max_acceleration * ta * tb + kt__slack(c, s, wide);
            c->excess[k] = r / allowed;
        }
        size_t kept = 0, flagged = 0;
        for (size_t k = 0; k < n; ++k) {
            double e = c->excess[k];
            int is_max = e > 1.0;
            for (size_t j = k >= 2 ? k - 2 : 0; is_max && j < k; ++j)
                is_max = e > c->excess[j];
            for (size_t j = k + 1; is_max && j <= k + 2 && j < n; ++j)
                is_max = e >= c->excess[j];
            if (is_max) {
                kt_marker_sample *s = kt_marker_tracks_at(t, c->idx[k], c->marker);
                s->flags = 0;
                s->confidence = 0.0f;
                ++flagged;
            } else {
                c->idx[kept++] = c->idx[k];
            }
        }
        n = kept;
        removed += flagged;
        if (!flagged)
            break;
    }
    return removed;
}

kt_status kt_track_reject_outliers(kt_marker_tracks *tracks, const kt_track_filter_options *options,
                                   kt_track_outlier_counts *per_marker)
{
    if (!tracks)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_track_reject_outliers: tracks is NULL");
    kt_status st = kt_track_filter_options_validate(options, tracks->frame_rate);
    if (st != KT_OK)
        return st;
    kt__outlier_ctx c = {0};
    c.t = tracks;
    c.o = kt_track_filter_options_resolve(options);
    size_t nf = tracks->frame_count ? tracks->frame_count : 1;
    c.idx = malloc(nf * sizeof *c.idx);
    c.seg = malloc((nf + 1) * sizeof *c.seg);
    c.keep = malloc(nf);
    c.excess = malloc(nf * sizeof *c.excess);
    if (!c.idx || !c.seg || !c.keep || !c.excess) {
        free(c.idx);
        free(c.seg);
        free(c.keep);
        free(c.excess);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "track filter: out of memory for %zu frames of scratch",
                       tracks->frame_count);
    }
    for (size_t m = 0; m < tracks->marker_count; ++m) {
        kt_track_outlier_counts n = {0};
        c.marker = m;
        for (size_t f = 0; f < tracks->frame_count; ++f) {
            kt_marker_sample *s = kt_marker_tracks_at(tracks, f, m);
            if ((s->flags & KT_SAMPLE_VALID) && !kt__sample_finite(s)) {
                s->flags = 0;
                s->confidence = 0.0f;
                ++n.nonfinite;
            }
        }
        if (c.o.max_speed > 0.0)
            n.jumps = kt__chain(&c, 0, tracks);
        if (c.o.max_orientation_jump > 0.0)
            n.flips = kt__chain(&c, 1, tracks);
        if (c.o.max_acceleration > 0.0)
            n.accelerations = kt__accel(&c, tracks);
        if (per_marker)
            per_marker[m] = n;
    }
    free(c.idx);
    free(c.seg);
    free(c.keep);
    free(c.excess);
    return KT_OK;
}

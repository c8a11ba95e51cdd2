/* Zero-phase Butterworth smoothing for marker tracks (capture/track_filter.h).
 *
 * The 2nd-order analog Butterworth low-pass H(s) = 1 / (s^2 + sqrt2 s + 1) (s over the
 * cut-off) is mapped to digital with the bilinear transform, its cut-off pre-warped to
 * K = tan(pi fc / fs) so the digital -3 dB point lands exactly on fc (Oppenheim & Schafer,
 * "Discrete-Time Signal Processing", 7.1.2). Running it forward and backward gives
 * |H|^2 with zero phase (Gustafsson, "Determining the initial states in forward-backward
 * filtering", IEEE TSP 1996, the method behind filtfilt): -6 dB at fc. This is the
 * marker smoothing of biomechanics (Winter, "Biomechanics and Motor Control of Human
 * Movement", 2.2.4.4), except that Winter scales the cut-off of each pass by 1 / 0.802 so
 * the pair is -3 dB at fc; here cutoff_hz is the -3 dB point of one pass, as in filtfilt.
 */
#include "capture/track_filter.h"

#include <math.h>
#include <stdlib.h>

#define KT__PAD_MAX 100000

typedef struct kt__biquad {
    double b0, b1, b2, a1, a2;
} kt__biquad;

static kt__biquad kt__butter2(double cutoff, double rate)
{
    double k = tan(KT_PI * cutoff / rate), k2 = k * k, r2 = sqrt(2.0);
    double norm = 1.0 / (1.0 + r2 * k + k2);
    kt__biquad q;
    q.b0 = k2 * norm;
    q.b1 = 2.0 * q.b0;
    q.b2 = q.b0;
    q.a1 = 2.0 * (k2 - 1.0) * norm;
    q.a2 = (1.0 - r2 * k + k2) * norm;
    return q;
}

/* One pass (transposed direct form II), started in the steady state of a constant x[0]
 * so the output does not ring from a zero state. step is +1 or -1. */
static void kt__pass(const kt__biquad *q, double *x, size_t n, int reverse)
{
    size_t i0 = reverse ? n - 1 : 0;
    double x0 = x[i0];
    double z1 = (1.0 - q->b0) * x0, z2 = (q->b2 - q->a2) * x0;
    for (size_t k = 0; k < n; ++k) {
        size_t i = reverse ? n - 1 - k : k;
        double in = x[i];
        double y = q->b0 * in + z1;
        z1 = q->b1 * in - q->a1 * y + z2;
        z2 = q->b2 * in - q->a2 * y;
        x[i] = y;
    }
}

/* buf holds pad + n + pad values with the data at buf[pad .. pad + n). Pads with the odd
 * reflection about each end (2 x0 - x_k: keeps value and slope, the filtfilt default);
 * a run shorter than the pad continues the reflection along its mean slope, so a short run
 * is not pulled toward a few reflected samples and a line stays a line. */
static void kt__filtfilt(const kt__biquad *q, double *buf, size_t n, size_t pad)
{
    double first = buf[pad], last = buf[pad + n - 1];
    double slope = n > 1 ? (last - first) / (double)(n - 1) : 0.0;
    for (size_t k = 1; k <= pad; ++k) {
        if (k < n) {
            buf[pad - k] = 2.0 * first - buf[pad + k];
            buf[pad + n - 1 + k] = 2.0 * last - buf[pad + n - 1 - k];
        } else {
            buf[pad - k] = first - (double)k * slope;
            buf[pad + n - 1 + k] = last + (double)k * slope;
        }
    }
    kt__pass(q, buf, n + 2 * pad, 0);
    kt__pass(q, buf, n + 2 * pad, 1);
}

static void kt__smooth_positions(kt_marker_tracks *t, size_t m, size_t f0, size_t n, const kt__biquad *q,
                                 size_t pad_max, double *buf)
{
    size_t pad = pad_max;
    for (int axis = 0; axis < 3; ++axis) {
        for (size_t k = 0; k < n; ++k)
            buf[pad + k] = kt_vec3_get(kt_marker_tracks_at(t, f0 + k, m)->position, axis);
        kt__filtfilt(q, buf, n, pad);
        for (size_t k = 0; k < n; ++k) {
            kt_vec3 *p = &kt_marker_tracks_at(t, f0 + k, m)->position;
            double v = buf[pad + k];
            if (axis == 0)
                p->x = v;
            else if (axis == 1)
                p->y = v;
            else
                p->z = v;
        }
    }
}

static void kt__smooth_orientations(kt_marker_tracks *t, size_t m, size_t f0, size_t n, const kt__biquad *q,
                                    size_t pad_max, double *buf)
{
    /* One hemisphere along the run, so the components are continuous. */
    kt_quat prev = kt_quat_normalize(kt_marker_tracks_at(t, f0, m)->orientation);
    for (size_t k = 0; k < n; ++k) {
        kt_quat *o = &kt_marker_tracks_at(t, f0 + k, m)->orientation;
        kt_quat u = kt_quat_normalize(*o);
        if (kt_quat_dot(u, prev) < 0.0)
            u = kt_quat_neg(u);
        *o = u;
        prev = u;
    }
    size_t pad = pad_max;
    for (int c = 0; c < 4; ++c) {
        for (size_t k = 0; k < n; ++k) {
            const kt_quat *o = &kt_marker_tracks_at(t, f0 + k, m)->orientation;
            buf[pad + k] = c == 0 ? o->x : c == 1 ? o->y : c == 2 ? o->z : o->w;
        }
        kt__filtfilt(q, buf, n, pad);
        for (size_t k = 0; k < n; ++k) {
            kt_quat *o = &kt_marker_tracks_at(t, f0 + k, m)->orientation;
            double v = buf[pad + k];
            if (c == 0)
                o->x = v;
            else if (c == 1)
                o->y = v;
            else if (c == 2)
                o->z = v;
            else
                o->w = v;
        }
    }
    for (size_t k = 0; k < n; ++k) {
        kt_quat *o = &kt_marker_tracks_at(t, f0 + k, m)->orientation;
        *o = kt_quat_normalize(*o);
    }
}

kt_status kt_track_smooth(kt_marker_tracks *tracks, const kt_track_filter_options *options)
{
    if (!tracks)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_track_smooth: tracks is NULL");
    kt_status st = kt_track_filter_options_validate(options, tracks->frame_rate);
    if (st != KT_OK)
        return st;
    double cutoff = options ? options->cutoff_hz : 0.0;
    if (!(cutoff > 0.0))
        return kt_fail(KT_ERR_INVALID_ARG, "kt_track_smooth: cutoff_hz is %g, expected a positive frequency",
                       cutoff);
    kt__biquad q = kt__butter2(cutoff, tracks->frame_rate);
    /* Three cut-off periods of padding: the filter's transient (time constant about
     * 1 / (sqrt2 pi fc)) has died out to well below the noise by then. */
    double pad_d = ceil(3.0 * tracks->frame_rate / cutoff);
    size_t pad_max = pad_d > KT__PAD_MAX ? KT__PAD_MAX : (size_t)pad_d;
    size_t len = tracks->frame_count + 2 * pad_max;
    double *buf = malloc((len ? len : 1) * sizeof *buf);
    if (!buf)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "track filter: out of memory for %zu samples of scratch", len);
    for (size_t m = 0; m < tracks->marker_count; ++m) {
        for (int pass = 0; pass < 2; ++pass) {
            uint32_t need = KT_SAMPLE_VALID | (pass == 1 ? KT_SAMPLE_HAS_ORIENTATION : 0u);
            size_t f = 0;
            while (f < tracks->frame_count) {
                if ((kt_marker_tracks_at(tracks, f, m)->flags & need) != need) {
                    ++f;
                    continue;
                }
                size_t f0 = f;
                while (f < tracks->frame_count && (kt_marker_tracks_at(tracks, f, m)->flags & need) == need)
                    ++f;
                if (pass == 0)
                    kt__smooth_positions(tracks, m, f0, f - f0, &q, pad_max, buf);
                else
                    kt__smooth_orientations(tracks, m, f0, f - f0, &q, pad_max, buf);
            }
        }
    }
    free(buf);
    return KT_OK;
}

/* capture/track_filter.h: outliers, gap filling and zero-phase smoothing on synthetic
 * tracks with known motion, noise, injected outliers and gaps. */
#include "capture/track_filter.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "tests/kt_test.h"
#include "solver/random.h"

#define RATE 60.0

/* Known motion of marker m at time t: sinusoids of 0.5..1.2 Hz, 0.1..0.3 m. */
static kt_vec3 truth_pos(size_t m, double t)
{
    double w = 2.0 * KT_PI, s = (double)m;
    return kt_vec3_make(0.3 * sin(w * (1.0 + 0.1 * s) * t) + s, 1.0 + 0.2 * sin(w * 0.5 * t + 1.0 + s),
                        0.1 * cos(w * (0.7 + 0.05 * s) * t));
}

/* A tag turning at 2 rad/s about a tilted axis. */
static kt_quat truth_ori(double t)
{
    return kt_quat_from_axis_angle(kt_vec3_make(0.3, 1.0, 0.2), 2.0 * t + 0.4);
}

static kt_marker_tracks *make_tracks(size_t markers, size_t frames, double noise, double ori_noise, uint64_t seed)
{
    kt_marker_tracks *t = NULL;
    if (kt_marker_tracks_create(markers, frames, RATE, &t) != KT_OK)
        return NULL;
    kt_rng rng = kt_rng_make(seed);
    for (size_t f = 0; f < frames; ++f) {
        for (size_t m = 0; m < markers; ++m) {
            kt_marker_sample *s = kt_marker_tracks_at(t, f, m);
            double time = (double)f / RATE;
            kt_vec3 p = truth_pos(m, time);
            s->position = kt_vec3_make(p.x + noise * kt_rng_gaussian(&rng), p.y + noise * kt_rng_gaussian(&rng),
                                       p.z + noise * kt_rng_gaussian(&rng));
            kt_quat q = truth_ori(time);
            if (ori_noise > 0.0) {
                kt_vec3 v = kt_vec3_make(kt_rng_gaussian(&rng), kt_rng_gaussian(&rng), kt_rng_gaussian(&rng));
                q = kt_quat_mul(kt_quat_from_rotvec(kt_vec3_scale(v, ori_noise)), q);
            }
            s->orientation = q;
            s->confidence = 0.9f;
            s->std_dev = 0.0f;
            s->flags = KT_SAMPLE_VALID | KT_SAMPLE_HAS_ORIENTATION;
        }
    }
    return t;
}

static int all_finite(const kt_marker_tracks *t)
{
    for (size_t i = 0; i < t->frame_count * t->marker_count; ++i) {
        const kt_marker_sample *s = &t->samples[i];
        if (!(s->flags & KT_SAMPLE_VALID))
            continue;
        const double v[] = {s->position.x, s->position.y, s->position.z, s->orientation.x,
                            s->orientation.y, s->orientation.z, s->orientation.w, s->confidence, s->std_dev};
        for (size_t k = 0; k < sizeof v / sizeof v[0]; ++k)
            if (!isfinite(v[k]))
                return 0;
    }
    return 1;
}

/* ---- options ------------------------------------------------------------------------ */

KT_TEST(options_defaults_and_validation)
{
    kt_track_filter_options o = kt_track_filter_options_resolve(NULL);
    KT_ASSERT_NEAR(o.max_speed, KT_TRACK_DEFAULT_MAX_SPEED, 0.0);
    KT_ASSERT_NEAR(o.max_gap_seconds, KT_TRACK_DEFAULT_MAX_GAP_SECONDS, 0.0);
    KT_ASSERT_NEAR(o.cutoff_hz, 0.0, 0.0);
    KT_ASSERT_OK(kt_track_filter_options_validate(NULL, RATE));
    kt_track_filter_options bad = {0};
    bad.position_tolerance = -1.0;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_track_filter_options_validate(&bad, RATE));
    KT_ASSERT(strstr(kt_status_detail(), "position_tolerance") != NULL);
    bad = (kt_track_filter_options){0};
    bad.max_speed = NAN;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_track_filter_options_validate(&bad, RATE));
    bad = (kt_track_filter_options){0};
    bad.max_speed = -1.0; /* off, allowed */
    KT_ASSERT_OK(kt_track_filter_options_validate(&bad, RATE));
    bad.cutoff_hz = 30.0; /* Nyquist at 60 Hz */
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_track_filter_options_validate(&bad, RATE));
    KT_ASSERT(strstr(kt_status_detail(), "Nyquist") != NULL);
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_track_filter_options_validate(NULL, 0.0));
}

KT_TEST(smooth_rejects_bad_cutoff)
{
    kt_marker_tracks *t = make_tracks(1, 50, 0.0, 0.0, 1);
    KT_ASSERT(t);
    kt_track_filter_options o = {0};
    kt_status a = kt_track_smooth(t, &o); /* no cut-off */
    o.cutoff_hz = 31.0;
    kt_status b = kt_track_smooth(t, &o);
    kt_status c = kt_track_smooth(NULL, &o);
    kt_marker_tracks_destroy(t);
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, a);
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, b);
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, c);
}

/* ---- outliers ----------------------------------------------------------------------- */

#define N_FRAMES 900
#define N_MARKERS 4

KT_TEST(outliers_precision_recall)
{
    kt_marker_tracks *t = make_tracks(N_MARKERS, N_FRAMES, 0.002, 0.005, 42);
    KT_ASSERT(t);
    static unsigned char bad[N_FRAMES * N_MARKERS];
    memset(bad, 0, sizeof bad);
    kt_rng rng = kt_rng_make(7);
    size_t injected = 0, big = 0, small = 0, run = 0, flips = 0;
    for (size_t m = 0; m < N_MARKERS; ++m) {
        /* Isolated spikes every ~40 frames, away from the ends, alternating big (speed) and
         * small (acceleration only: 6..15 cm, under the 25 cm a frame at 15 m/s). */
        for (size_t f = 30 + 7 * m; f + 30 < N_FRAMES; f += 40) {
            if (f >= 400 && f < 460)
                continue; /* the swap run below */
            int is_big = ((f / 40) % 2) == 0;
            double size = is_big ? kt_rng_range(&rng, 0.4, 1.5) : kt_rng_range(&rng, 0.06, 0.15);
            kt_marker_sample *s = kt_marker_tracks_at(t, f, m);
            s->position = kt_vec3_madd(s->position, kt_rng_unit_vec3(&rng), size);
            bad[f * N_MARKERS + m] = 1;
            ++injected;
            if (is_big)
                ++big;
            else
                ++small;
        }
        /* A track swap: 8 frames of the neighbouring marker's position. */
        for (size_t f = 420; f < 428; ++f) {
            kt_marker_tracks_at(t, f, m)->position = truth_pos((m + 1) % N_MARKERS, (double)f / RATE);
            bad[f * N_MARKERS + m] = 1;
            ++injected;
            ++run;
        }
        /* Planar-ambiguity flips on the tag orientation: 1..3 frames turned by ~1.2 rad. */
        for (size_t f = 55 + 3 * m; f + 30 < N_FRAMES; f += 160) {
            if (bad[f * N_MARKERS + m] || bad[(f + 1) * N_MARKERS + m] || bad[(f + 2) * N_MARKERS + m])
                continue;
            size_t len = 1 + (f / 160) % 3;
            for (size_t k = 0; k < len; ++k) {
                kt_marker_sample *s = kt_marker_tracks_at(t, f + k, m);
                s->orientation = kt_quat_mul(s->orientation, kt_quat_from_axis_angle(kt_vec3_make(1, 0, 0), 1.2));
                bad[(f + k) * N_MARKERS + m] = 1;
                ++injected;
                ++flips;
            }
        }
    }
    kt_track_outlier_counts counts[N_MARKERS];
    KT_ASSERT_OK(kt_track_reject_outliers(t, NULL, counts));
    size_t tp = 0, fp = 0, fn = 0, reported = 0;
    for (size_t f = 0; f < N_FRAMES; ++f)
        for (size_t m = 0; m < N_MARKERS; ++m) {
            int removed = !(kt_marker_tracks_at(t, f, m)->flags & KT_SAMPLE_VALID);
            int b = bad[f * N_MARKERS + m];
            tp += removed && b;
            fp += removed && !b;
            fn += !removed && b;
        }
    for (size_t m = 0; m < N_MARKERS; ++m)
        reported += counts[m].nonfinite + counts[m].jumps + counts[m].accelerations + counts[m].flips;
    double precision = (double)tp / (double)(tp + fp), recall = (double)tp / (double)(tp + fn);
    printf("outliers: %zu injected (%zu big, %zu small, %zu swapped, %zu flipped), %zu removed: "
           "precision %.3f recall %.3f\n",
           injected, big, small, run, flips, tp + fp, precision, recall);
    for (size_t m = 0; m < N_MARKERS; ++m)
        printf("  marker %zu: %zu jumps, %zu accelerations, %zu flips\n", m, counts[m].jumps,
               counts[m].accelerations, counts[m].flips);
    KT_ASSERT(all_finite(t));
    kt_marker_tracks_destroy(t);
    KT_ASSERT(reported == tp + fp);
    KT_ASSERT_MSG(precision >= 0.97, "precision %.3f", precision);
    KT_ASSERT_MSG(recall >= 0.97, "recall %.3f", recall);
}

KT_TEST(outliers_single_spike_keeps_neighbours)
{
    kt_marker_tracks *t = make_tracks(1, 100, 0.0, 0.0, 3);
    KT_ASSERT(t);
    kt_marker_tracks_at(t, 50, 0)->position.y += 0.08; /* acceleration only */
    kt_marker_tracks_at(t, 20, 0)->position.x += 2.0;  /* speed */
    kt_marker_tracks_at(t, 0, 0)->position.x += 2.0;   /* the first sample */
    kt_track_outlier_counts c;
    KT_ASSERT_OK(kt_track_reject_outliers(t, NULL, &c));
    size_t invalid = 0;
    for (size_t f = 0; f < 100; ++f)
        invalid += !(kt_marker_tracks_at(t, f, 0)->flags & KT_SAMPLE_VALID);
    int ok50 = !(kt_marker_tracks_at(t, 50, 0)->flags & KT_SAMPLE_VALID);
    int ok20 = !(kt_marker_tracks_at(t, 20, 0)->flags & KT_SAMPLE_VALID);
    int ok0 = !(kt_marker_tracks_at(t, 0, 0)->flags & KT_SAMPLE_VALID);
    kt_marker_tracks_destroy(t);
    KT_ASSERT(ok50 && ok20 && ok0);
    KT_ASSERT(invalid == 3);
    KT_ASSERT(c.jumps == 2 && c.accelerations == 1 && c.flips == 0);
}

KT_TEST(outliers_nonfinite_and_checks_off)
{
    kt_marker_tracks *t = make_tracks(2, 60, 0.001, 0.0, 5);
    KT_ASSERT(t);
    kt_marker_tracks_at(t, 10, 0)->position.z = NAN;
    kt_marker_tracks_at(t, 11, 1)->orientation.w = INFINITY;
    kt_marker_tracks_at(t, 30, 1)->position.x += 3.0;
    kt_track_filter_options o = {0};
    o.max_speed = -1.0;
    o.max_acceleration = -1.0;
    o.max_orientation_jump = -1.0;
    kt_track_outlier_counts c[2];
    KT_ASSERT_OK(kt_track_reject_outliers(t, &o, c));
    int still30 = (kt_marker_tracks_at(t, 30, 1)->flags & KT_SAMPLE_VALID) != 0;
    int finite = all_finite(t);
    kt_marker_tracks_destroy(t);
    KT_ASSERT(c[0].nonfinite == 1 && c[1].nonfinite == 1);
    KT_ASSERT(c[1].jumps == 0 && c[1].accelerations == 0);
    KT_ASSERT(still30); /* every check off */
    KT_ASSERT(finite);
}

/* ---- gaps --------------------------------------------------------------------------- */

KT_TEST(gaps_filled_within_bound)
{
    kt_marker_tracks *t = make_tracks(2, 400, 0.0, 0.0, 9);
    KT_ASSERT(t);
    /* Gaps of 1..12 frames (0.2 s at 60 Hz fills up to 12), one of 13 and one of 20 that
     * stay, one at the start, one at the end; marker 1 gets single-sample islands so that
     * only linear fills are possible. */
    size_t starts[] = {20, 40, 60, 80, 100, 120, 140, 160, 180, 200, 220, 240};
    for (size_t g = 0; g < 12; ++g)
        for (size_t k = 0; k < g + 1; ++k)
            kt_marker_tracks_at(t, starts[g] + k, 0)->flags = 0;
    for (size_t f = 270; f < 283; ++f)
        kt_marker_tracks_at(t, f, 0)->flags = 0;
    for (size_t f = 300; f < 320; ++f)
        kt_marker_tracks_at(t, f, 0)->flags = 0;
    for (size_t f = 0; f < 5; ++f)
        kt_marker_tracks_at(t, f, 0)->flags = 0;
    for (size_t f = 395; f < 400; ++f)
        kt_marker_tracks_at(t, f, 0)->flags = 0;
    for (size_t f = 0; f < 400; ++f)
        if (f % 5 != 0)
            kt_marker_tracks_at(t, f, 1)->flags = 0;
    size_t filled[2];
    KT_ASSERT_OK(kt_track_fill_gaps(t, NULL, filled));
    double max_err = 0.0, max_ang = 0.0, max_lin = 0.0;
    int conf_ok = 1, flags_ok = 1;
    for (size_t g = 0; g < 12; ++g) {
        size_t len = g + 1;
        for (size_t k = 0; k < len; ++k) {
            size_t f = starts[g] + k;
            const kt_marker_sample *s = kt_marker_tracks_at(t, f, 0);
            flags_ok &= s->flags == (KT_SAMPLE_VALID | KT_SAMPLE_FILLED | KT_SAMPLE_HAS_ORIENTATION);
            double e = kt_vec3_norm(kt_vec3_sub(s->position, truth_pos(0, (double)f / RATE)));
            max_err = e > max_err ? e : max_err;
            double a = kt_quat_angle_between(s->orientation, truth_ori((double)f / RATE));
            max_ang = a > max_ang ? a : max_ang;
            conf_ok &= s->confidence > 0.0f && s->confidence < 0.9f;
            /* decreasing toward the middle */
            if (k + 1 < (len + 1) / 2)
                conf_ok &= kt_marker_tracks_at(t, f + 1, 0)->confidence <= s->confidence;
        }
    }
    for (size_t f = 5; f < 395; ++f) {
        const kt_marker_sample *s = kt_marker_tracks_at(t, f, 1);
        double e = kt_vec3_norm(kt_vec3_sub(s->position, truth_pos(1, (double)f / RATE)));
        max_lin = e > max_lin ? e : max_lin;
    }
    int long_stays = !(kt_marker_tracks_at(t, 276, 0)->flags & KT_SAMPLE_VALID) &&
                     !(kt_marker_tracks_at(t, 310, 0)->flags & KT_SAMPLE_VALID);
    int ends_stay = !(kt_marker_tracks_at(t, 0, 0)->flags & KT_SAMPLE_VALID) &&
                    !(kt_marker_tracks_at(t, 399, 0)->flags & KT_SAMPLE_VALID);
    int finite = all_finite(t);
    kt_marker_tracks_destroy(t);
    printf("gaps: %zu filled; cubic max error %.3g m (gaps up to 12 frames), slerp max %.3g rad, "
           "linear (4-frame gaps) max %.3g m\n",
           filled[0], max_err, max_ang, max_lin);
    KT_ASSERT(filled[0] == 78);
    KT_ASSERT(filled[1] == 79 * 4);
    KT_ASSERT(flags_ok && conf_ok && long_stays && ends_stay && finite);
    /* Lagrange error bound max|f''''| / 24 prod|t - t_i|: 3.6 mm at the middle of a 12-frame gap. */
    KT_ASSERT_MSG(max_err < 0.004, "cubic fill error %.4g m", max_err);
    KT_ASSERT(max_ang < 1e-9); /* constant angular velocity: slerp is exact */
    /* Linear bound max|f''| h^2 / 8 with h = 5 frames, |f''| <= |(0.3 w1^2, 0.2 w2^2, 0.1 w3^2)|
     * for marker 1's sinusoids (1.1, 0.5, 0.75 Hz): 12.7 mm. */
    double w1 = 2.0 * KT_PI * 1.1, w2 = 2.0 * KT_PI * 0.5, w3 = 2.0 * KT_PI * 0.75;
    double lin_bound = kt_vec3_norm(kt_vec3_make(0.3 * w1 * w1, 0.2 * w2 * w2, 0.1 * w3 * w3)) * (5.0 / RATE) *
                       (5.0 / RATE) / 8.0;
    KT_ASSERT_MSG(max_lin < lin_bound, "linear fill error %.4g m, bound %.4g", max_lin, lin_bound);
}

KT_TEST(gaps_frames_option_and_missing_orientation)
{
    kt_marker_tracks *t = make_tracks(1, 50, 0.0, 0.0, 2);
    KT_ASSERT(t);
    for (size_t f = 10; f < 13; ++f)
        kt_marker_tracks_at(t, f, 0)->flags = 0;
    for (size_t f = 20; f < 24; ++f)
        kt_marker_tracks_at(t, f, 0)->flags = 0;
    kt_marker_tracks_at(t, 9, 0)->flags = KT_SAMPLE_VALID; /* no orientation */
    kt_track_filter_options o = {0};
    o.max_gap_frames = 3;
    size_t filled = 0;
    KT_ASSERT_OK(kt_track_fill_gaps(t, &o, &filled));
    uint32_t f11 = kt_marker_tracks_at(t, 11, 0)->flags, f21 = kt_marker_tracks_at(t, 21, 0)->flags;
    kt_marker_tracks_destroy(t);
    KT_ASSERT(filled == 3);
    KT_ASSERT(f11 == (KT_SAMPLE_VALID | KT_SAMPLE_FILLED));
    KT_ASSERT(f21 == 0);
}

/* ---- smoothing ---------------------------------------------------------------------- */

/* Least-squares amplitude and phase of the sinusoid at frequency hz in x[from..to). */
static void fit_sine(const double *x, size_t from, size_t to, double hz, double *amp, double *phase)
{
    double ss = 0, sc = 0, cc = 0, xs = 0, xc = 0;
    for (size_t i = from; i < to; ++i) {
        double w = 2.0 * KT_PI * hz * (double)i / RATE, s = sin(w), c = cos(w);
        ss += s * s;
        sc += s * c;
        cc += c * c;
        xs += x[i] * s;
        xc += x[i] * c;
    }
    double det = ss * cc - sc * sc, a = (xs * cc - xc * sc) / det, b = (xc * ss - xs * sc) / det;
    *amp = sqrt(a * a + b * b);
    *phase = atan2(b, a);
}

static double gain_at(double hz, double cutoff, double *phase, int *kt__failed)
{
    const size_t n = 1200;
    kt_marker_tracks *t = NULL;
    if (kt_marker_tracks_create(1, n, RATE, &t) != KT_OK) {
        *kt__failed = 1;
        return 0.0;
    }
    for (size_t f = 0; f < n; ++f) {
        kt_marker_sample *s = kt_marker_tracks_at(t, f, 0);
        s->position = kt_vec3_make(sin(2.0 * KT_PI * hz * (double)f / RATE), 0.0, 0.0);
        s->flags = KT_SAMPLE_VALID;
    }
    kt_track_filter_options o = {0};
    o.cutoff_hz = cutoff;
    kt_status st = kt_track_smooth(t, &o);
    static double x[1200];
    for (size_t f = 0; f < n; ++f)
        x[f] = kt_marker_tracks_at(t, f, 0)->position.x;
    kt_marker_tracks_destroy(t);
    if (st != KT_OK) {
        *kt__failed = 1;
        return 0.0;
    }
    double amp;
    fit_sine(x, 200, 1000, hz, &amp, phase);
    return 20.0 * log10(amp);
}

KT_TEST(smooth_frequency_response)
{
    double ph_c = 0.0, ph_low = 0.0, ph_high = 0.0;
    double at_cut = gain_at(6.0, 6.0, &ph_c, kt__failed);
    double low = gain_at(1.5, 6.0, &ph_low, kt__failed);
    double high = gain_at(12.0, 6.0, &ph_high, kt__failed);
    KT_ASSERT(!*kt__failed);
    printf("smoothing at 60 Hz, cut-off 6 Hz: %.3f dB at 1.5 Hz, %.3f dB at 6 Hz, %.3f dB at 12 Hz; "
           "phase %.2g %.2g %.2g rad\n",
           low, at_cut, high, ph_low, ph_c, ph_high);
    KT_ASSERT_NEAR(at_cut, 20.0 * log10(0.5), 0.05);
    KT_ASSERT(low > -0.05 && low <= 0.001);
    KT_ASSERT(high < -20.0);
    KT_ASSERT(fabs(ph_c) < 1e-3 && fabs(ph_low) < 1e-3);
}

/* Times of the maxima of x (parabolic interpolation), in frames. */
static size_t peaks(const double *x, size_t n, double *out, size_t max)
{
    size_t k = 0;
    for (size_t i = 2; i + 2 < n && k < max; ++i)
        if (x[i] > x[i - 1] && x[i] >= x[i + 1] && x[i] > x[i - 2] && x[i] >= x[i + 2] && x[i] > 0.2) {
            double d = x[i - 1] - 2.0 * x[i] + x[i + 1];
            out[k++] = (double)i + (d != 0.0 ? 0.5 * (x[i - 1] - x[i + 1]) / d : 0.0);
        }
    return k;
}

KT_TEST(smooth_reduces_noise_without_lag)
{
    const size_t n = 600;
    kt_marker_tracks *t = make_tracks(1, n, 0.005, 0.02, 11);
    KT_ASSERT(t);
    double before = 0.0, after = 0.0, ang_before = 0.0, ang_after = 0.0;
    static double truth[600], smooth[600];
    for (size_t f = 0; f < n; ++f) {
        const kt_marker_sample *s = kt_marker_tracks_at(t, f, 0);
        before += kt_vec3_norm2(kt_vec3_sub(s->position, truth_pos(0, (double)f / RATE)));
        double a = kt_quat_angle_between(s->orientation, truth_ori((double)f / RATE));
        ang_before += a * a;
    }
    kt_track_filter_options o = {0};
    o.cutoff_hz = 5.0;
    kt_status st = kt_track_smooth(t, &o);
    double end_err = 0.0;
    for (size_t f = 0; f < n; ++f) {
        const kt_marker_sample *s = kt_marker_tracks_at(t, f, 0);
        kt_vec3 p = truth_pos(0, (double)f / RATE);
        double e = kt_vec3_norm(kt_vec3_sub(s->position, p));
        after += e * e;
        if (f < 3 || f + 3 >= n)
            end_err = e > end_err ? e : end_err;
        double a = kt_quat_angle_between(s->orientation, truth_ori((double)f / RATE));
        ang_after += a * a;
        truth[f] = p.x;
        smooth[f] = s->position.x;
    }
    int finite = all_finite(t);
    double qn = kt_quat_norm(kt_marker_tracks_at(t, 300, 0)->orientation);
    kt_marker_tracks_destroy(t);
    KT_ASSERT_OK(st);
    double rb = sqrt(before / (double)n), ra = sqrt(after / (double)n);
    double ab = sqrt(ang_before / (double)n), aa = sqrt(ang_after / (double)n);
    double pt[16], ps[16];
    size_t kt_n = peaks(truth, n, pt, 16), ks = peaks(smooth, n, ps, 16);
    double lag = 0.0;
    for (size_t k = 0; k < kt_n && k < ks; ++k)
        lag += (ps[k] - pt[k]) / (double)kt_n;
    printf("smoothing 5 Hz: position rms %.3g -> %.3g m (ends %.3g m), orientation rms %.3g -> %.3g rad, "
           "%zu peaks, mean peak shift %.3f frames\n",
           rb, ra, end_err, ab, aa, kt_n, lag);
    KT_ASSERT(finite);
    KT_ASSERT_NEAR(qn, 1.0, 1e-12);
    KT_ASSERT(ra < 0.5 * rb);
    KT_ASSERT(aa < 0.5 * ab);
    KT_ASSERT(kt_n == ks && kt_n >= 9);
    KT_ASSERT_MSG(fabs(lag) < 0.25, "peak shift %.3f frames", lag);
    KT_ASSERT_MSG(end_err < 3.0 * 0.005, "end error %.4g m", end_err); /* no droop at the ends */
}

KT_TEST(smooth_ramp_ends_exact_and_short_runs)
{
    kt_marker_tracks *t = NULL;
    KT_ASSERT_OK(kt_marker_tracks_create(2, 200, RATE, &t));
    /* Marker 0: a ramp (a zero-phase filter with odd reflection leaves it as it is).
     * Marker 1: runs of 1, 2 and 3 samples. */
    for (size_t f = 0; f < 200; ++f) {
        kt_marker_sample *s = kt_marker_tracks_at(t, f, 0);
        s->position = kt_vec3_make(0.5 + 0.01 * (double)f, -0.2 * (double)f / RATE, 1.0);
        s->flags = KT_SAMPLE_VALID;
    }
    const size_t on[] = {10, 20, 21, 30, 31, 32};
    for (size_t k = 0; k < 6; ++k) {
        kt_marker_sample *s = kt_marker_tracks_at(t, on[k], 1);
        s->position = kt_vec3_make((double)k, 1.0, 2.0);
        s->orientation = kt_quat_from_axis_angle(kt_vec3_make(0, 0, 1), 0.1 * (double)k);
        s->flags = KT_SAMPLE_VALID | KT_SAMPLE_HAS_ORIENTATION;
    }
    kt_track_filter_options o = {0};
    o.cutoff_hz = 2.0;
    kt_status st = kt_track_smooth(t, &o);
    double ramp_err = 0.0;
    for (size_t f = 0; f < 200; ++f) {
        kt_vec3 p = kt_marker_tracks_at(t, f, 0)->position;
        kt_vec3 want = kt_vec3_make(0.5 + 0.01 * (double)f, -0.2 * (double)f / RATE, 1.0);
        double e = kt_vec3_norm(kt_vec3_sub(p, want));
        ramp_err = e > ramp_err ? e : ramp_err;
    }
    kt_vec3 single = kt_marker_tracks_at(t, 10, 1)->position;
    double two_a = kt_marker_tracks_at(t, 20, 1)->position.x, two_b = kt_marker_tracks_at(t, 21, 1)->position.x;
    int finite = all_finite(t);
    kt_marker_tracks_destroy(t);
    KT_ASSERT_OK(st);
    printf("ramp max error after smoothing %.3g m\n", ramp_err);
    KT_ASSERT(ramp_err < 1e-6);
    KT_ASSERT_VEC3_NEAR(single, kt_vec3_make(0.0, 1.0, 2.0), 1e-12);
    KT_ASSERT(finite);
    /* Two samples stay on their line, up to what is left of the start-up transient (the
     * filter starts in a constant's steady state, the padded line slopes 1 m a frame). */
    KT_ASSERT_NEAR(two_a, 1.0, 1e-5);
    KT_ASSERT_NEAR(two_b, 2.0, 1e-5);
}

KT_TEST(filter_run_pipeline_nan_free)
{
    kt_marker_tracks *t = make_tracks(3, 300, 0.003, 0.01, 21);
    KT_ASSERT(t);
    kt_marker_tracks_at(t, 100, 0)->position.x = NAN;
    kt_marker_tracks_at(t, 150, 1)->position.y += 1.0;
    for (size_t f = 200; f < 206; ++f)
        kt_marker_tracks_at(t, f, 2)->flags = 0;
    kt_track_filter_options o = {0};
    o.cutoff_hz = 8.0;
    kt_track_outlier_counts c[3];
    size_t filled[3];
    KT_ASSERT_OK(kt_track_filter_run(t, &o, c, filled));
    size_t valid = 0;
    for (size_t i = 0; i < t->frame_count * t->marker_count; ++i)
        valid += (t->samples[i].flags & KT_SAMPLE_VALID) != 0;
    int finite = all_finite(t);
    kt_marker_tracks_destroy(t);
    KT_ASSERT(finite);
    KT_ASSERT(valid == 900);
    KT_ASSERT(c[0].nonfinite == 1 && c[1].jumps == 1);
    KT_ASSERT(filled[0] == 1 && filled[1] == 1 && filled[2] == 6);
}

KT_TEST_MAIN(options_defaults_and_validation, smooth_rejects_bad_cutoff, outliers_precision_recall,
             outliers_single_spike_keeps_neighbours, outliers_nonfinite_and_checks_off, gaps_filled_within_bound,
             gaps_frames_option_and_missing_orientation, smooth_frequency_response,
             smooth_reduces_noise_without_lag, smooth_ramp_ends_exact_and_short_runs, filter_run_pipeline_nan_free)

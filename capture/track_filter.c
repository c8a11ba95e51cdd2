#include "capture/track_filter.h"

#include <math.h>

kt_track_filter_options kt_track_filter_options_resolve(const kt_track_filter_options *options)
{
    kt_track_filter_options o = {0};
    if (options)
        o = *options;
    if (o.max_speed == 0.0)
        o.max_speed = KT_TRACK_DEFAULT_MAX_SPEED;
    if (o.max_acceleration == 0.0)
        o.max_acceleration = KT_TRACK_DEFAULT_MAX_ACCELERATION;
    if (o.max_orientation_jump == 0.0)
        o.max_orientation_jump = KT_TRACK_DEFAULT_MAX_ORIENTATION_JUMP;
    if (o.position_tolerance == 0.0)
        o.position_tolerance = KT_TRACK_DEFAULT_POSITION_TOLERANCE;
    if (o.max_gap_seconds == 0.0)
        o.max_gap_seconds = KT_TRACK_DEFAULT_MAX_GAP_SECONDS;
    if (o.fill_confidence_time == 0.0)
        o.fill_confidence_time = KT_TRACK_DEFAULT_FILL_CONFIDENCE_TIME;
    return o;
}

kt_status kt_track_filter_options_validate(const kt_track_filter_options *options, double frame_rate)
{
    if (!(frame_rate > 0.0) || !isfinite(frame_rate))
        return kt_fail(KT_ERR_INVALID_ARG, "track filter: frame rate %g, expected a finite positive number",
                       frame_rate);
    kt_track_filter_options o = kt_track_filter_options_resolve(options);
    const struct {
        const char *name;
        double v;
        int may_be_negative;
    } f[] = {{"max_speed", o.max_speed, 1},
             {"max_acceleration", o.max_acceleration, 1},
             {"max_orientation_jump", o.max_orientation_jump, 1},
             {"position_tolerance", o.position_tolerance, 0},
             {"max_gap_seconds", o.max_gap_seconds, 0},
             {"fill_confidence_time", o.fill_confidence_time, 0},
             {"cutoff_hz", o.cutoff_hz, 0}};
    for (size_t i = 0; i < sizeof f / sizeof f[0]; ++i) {
        if (!isfinite(f[i].v))
            return kt_fail(KT_ERR_INVALID_ARG, "track filter: %s is %g, expected a finite number", f[i].name,
                           f[i].v);
        if (!f[i].may_be_negative && f[i].v < 0.0)
            return kt_fail(KT_ERR_INVALID_ARG, "track filter: %s is %g, expected >= 0", f[i].name, f[i].v);
    }
    if (o.cutoff_hz >= 0.5 * frame_rate)
        return kt_fail(KT_ERR_INVALID_ARG,
                       "track filter: cutoff_hz %g is at or above the Nyquist frequency %g Hz (frame rate %g)",
                       o.cutoff_hz, 0.5 * frame_rate, frame_rate);
    return KT_OK;
}

kt_status kt_track_filter_run(kt_marker_tracks *tracks, const kt_track_filter_options *options,
                              kt_track_outlier_counts *per_marker, size_t *filled_per_marker)
{
    if (!tracks)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_track_filter_run: tracks is NULL");
    kt_status st = kt_track_filter_options_validate(options, tracks->frame_rate);
    if (st != KT_OK)
        return st;
    st = kt_track_reject_outliers(tracks, options, per_marker);
    if (st == KT_OK)
        st = kt_track_fill_gaps(tracks, options, filled_per_marker);
    if (st == KT_OK && options && options->cutoff_hz > 0.0)
        st = kt_track_smooth(tracks, options);
    return st;
}

/* capture/track_filter.h: cleaning marker tracks (capture/tracks.h) before IK.
 *
 * Three stages, each in place on a kt_marker_tracks, each allocating its scratch once
 * per call (never per sample):
 *   1. kt_track_reject_outliers: samples implying motion no body makes are made invalid.
 *   2. kt_track_fill_gaps: short gaps are interpolated and marked KT_SAMPLE_FILLED.
 *   3. kt_track_smooth: an optional zero-phase Butterworth low-pass per valid run.
 * kt_track_filter_run runs them in that order (smoothing only when cutoff_hz > 0).
 *
 * All three read one options struct. A zeroed struct (or NULL) means the defaults
 * written next to each field; for the outlier checks a negative limit disables that
 * check. Times are frame indices over the tracks' frame_rate.
 */
#ifndef KT_CAPTURE_TRACK_FILTER_H
#define KT_CAPTURE_TRACK_FILTER_H

#include <stddef.h>

#include "capture/tracks.h"
#include "core/status.h"

#ifdef __cplusplus
extern "C" {
#endif

#define KT_TRACK_DEFAULT_MAX_SPEED 15.0          /* m/s: faster than any limb (a pitched ball's hand ~ 10 m/s) */
#define KT_TRACK_DEFAULT_MAX_ACCELERATION 150.0  /* m/s^2: well above sprint and arm-swing peaks */
#define KT_TRACK_DEFAULT_MAX_ORIENTATION_JUMP 0.6 /* rad per frame (~34 deg) */
#define KT_TRACK_DEFAULT_POSITION_TOLERANCE 0.01 /* m of measurement noise allowed on top of the limits */
#define KT_TRACK_DEFAULT_MAX_GAP_SECONDS 0.2
#define KT_TRACK_DEFAULT_FILL_CONFIDENCE_TIME 0.1 /* s */

typedef struct kt_track_filter_options {
    /* ---- outliers ---- */
    /* Speed limit, m/s (0: KT_TRACK_DEFAULT_MAX_SPEED; < 0: no speed check). Two samples
     * dt apart are consistent when |dp| <= max_speed dt + tolerance. */
    double max_speed;
    /* Acceleration limit, m/s^2 (0: default; < 0: no check). A sample is tested against
     * the line through its nearest valid neighbours; a bounded acceleration keeps it within
     * max_acceleration (t - ta)(tb - t) / 2 + tolerance of that line. */
    double max_acceleration;
    /* Largest orientation change per frame, rad (0: default; < 0: no check), scaled by the
     * frame distance across gaps; catches the planar-pose ambiguity flips of a tag. */
    double max_orientation_jump;
    /* Noise allowance added to every position test, m (0: default). Each sample's
     * 3 std_dev is added on top. */
    double position_tolerance;
    /* ---- gaps ---- */
    /* Longest gap filled, in frames; 0: use max_gap_seconds. */
    size_t max_gap_frames;
    /* Longest gap filled, in seconds (0: KT_TRACK_DEFAULT_MAX_GAP_SECONDS); used when
     * max_gap_frames is 0; rounded down to frames. */
    double max_gap_seconds;
    /* Filled samples get confidence min(c_a, c_b) exp(-d / fill_confidence_time), d the time
     * to the nearest measured sample (0: default 0.1 s). */
    double fill_confidence_time;
    /* ---- smoothing ---- */
    /* Low-pass cut-off in Hz (the -6 dB point of the zero-phase pair); 0: kt_track_filter_run
     * does not smooth. Must be below the Nyquist frequency frame_rate / 2. */
    double cutoff_hz;
} kt_track_filter_options;

/* Per-marker outcome of kt_track_reject_outliers. */
typedef struct kt_track_outlier_counts {
    size_t nonfinite;     /* valid samples holding NaN or infinity */
    size_t jumps;         /* speed-limit violations (single samples or whole swapped runs) */
    size_t accelerations; /* isolated spikes under the speed limit */
    size_t flips;         /* orientation jumps */
} kt_track_outlier_counts;

/* The options with every default filled in (negative limits kept: they mean "off").
 * NULL gives the defaults. */
kt_track_filter_options kt_track_filter_options_resolve(const kt_track_filter_options *options);

/* KT_ERR_INVALID_ARG naming the field for a non-finite value, a negative tolerance, gap
 * length or confidence time, a negative cut-off or one at or above frame_rate / 2. */
kt_status kt_track_filter_options_validate(const kt_track_filter_options *options, double frame_rate);

/* Makes outliers invalid (flags 0, confidence 0; position and orientation kept but
 * meaningless). Per marker, in this order:
 *  - valid samples that are not finite;
 *  - speed: the valid samples are cut into segments wherever consecutive ones are
 *    inconsistent; the longest segment is trusted and the others are accepted walking
 *    outwards from it when their first sample (to the right; last to the left) is
 *    consistent with the nearest accepted one, else dropped whole. One wild sample is a
 *    one-sample segment and goes; its neighbours join across it. A swapped run is one
 *    segment and goes as a whole;
 *  - orientation: the same segment chaining on the angle between orientations;
 *  - acceleration: samples off the line through their neighbours by more than the bound
 *    are dropped, only where their excess is the largest among the two valid samples on
 *    each side (so the spike goes, not its neighbours), repeated until none is left.
 * per_marker: borrowed [marker_count] or NULL; receives the counts. Errors:
 * KT_ERR_INVALID_ARG (NULL tracks, bad options), KT_ERR_OUT_OF_MEMORY; the tracks are
 * untouched on failure. */
kt_status kt_track_reject_outliers(kt_marker_tracks *tracks, const kt_track_filter_options *options,
                                   kt_track_outlier_counts *per_marker);

/* Fills every gap of at most the configured length between two valid samples of a marker.
 * Positions: the cubic through the two valid samples either side (a-1, a, b, b+1), or the
 * line through a and b when a-1 or b+1 is not valid. Orientations: slerp between a and b
 * when both have one, else the filled samples have none. Filled samples get
 * VALID | FILLED, the confidence above and std_dev max(std_a, std_b). Gaps at the start
 * and end, and longer ones, stay invalid.
 * filled_per_marker: borrowed [marker_count] or NULL; receives the filled sample counts. */
kt_status kt_track_fill_gaps(kt_marker_tracks *tracks, const kt_track_filter_options *options,
                             size_t *filled_per_marker);

/* Zero-phase low-pass of every contiguous run of valid samples: a 2nd-order Butterworth
 * (bilinear transform with pre-warped cut-off) run forward then backward, so phase
 * cancels and the magnitude is squared: -6 dB at cutoff_hz, 4th-order roll-off (as
 * filtfilt). Each run is padded at both ends (3 cut-off periods) with its odd reflection
 * (2 x0 - x_k) so the ends keep their level and slope, continued along the run's mean slope
 * when the run is shorter than the pad; the filter starts in its steady state. A line is
 * kept as it is, a one-sample run unchanged. Positions per
 * axis. Orientations (runs where every sample has one) are put on one hemisphere, their
 * components filtered and normalised; for a smooth curve this is the projection of the
 * chordal (component) average, which differs from a tangent-space filter only at second
 * order in the noise angle. Confidence, std_dev and flags are kept.
 * KT_ERR_INVALID_ARG when cutoff_hz is not in (0, frame_rate / 2). */
kt_status kt_track_smooth(kt_marker_tracks *tracks, const kt_track_filter_options *options);

/* Outliers, gaps, then smoothing when cutoff_hz > 0. Outputs as in the calls above. */
kt_status kt_track_filter_run(kt_marker_tracks *tracks, const kt_track_filter_options *options,
                              kt_track_outlier_counts *per_marker, size_t *filled_per_marker);

#ifdef __cplusplus
}
#endif

#endif

/* retarget/effector_keys.h: user keys for hands and feet (the lecture's "hand on the
 * steering wheel"): positions and orientations at key times, interpolated over time and
 * held as hard constraints over intervals, on top of the transfer (retarget.h).
 *
 * File format (JSON, read through core/config.h; errors name file:line:column):
 *
 *   { "effectors": [
 *       { "bone": "rightHand",          canonical VRM name (solver/humanoid.h), once per file
 *         "blend": 0.2,                 optional, seconds of soft blending before and after
 *                                       each hold (default 0.2; 0 = none)
 *         "keys": [                     one or more, strictly increasing times
 *           { "time": 1.0,              seconds
 *             "position": [x, y, z],    world metres, on the target
 *             "orientation": [x, y, z, w],      optional unit quaternion of the bone's
 *             "orientation_deg": [rx, ry, rz],  world frame, or XYZ Euler degrees
 *                                               (R = Rx Ry Rz); not both; either every key
 *                                               of an effector has one or none does
 *             "hold": [t0, t1] }        optional interval (seconds, t0 <= t1) over which the
 *                                       curve is held as a hard target; absent: the frame
 *                                       nearest the key time only
 *         ] } ] }
 *
 * Curves: the position is the C1 cubic Hermite spline through the keys with Bessel
 * (three-point, time-weighted) tangents, one-sided at the ends (two keys: a straight
 * line at constant speed); the orientation is solver/quat_curve.h's C1 spline. Both are
 * clamped to the first / last key outside the key times. A frame at time t is held when
 * t lies in a hold interval widened by half a frame on each side; within `blend` seconds
 * of a held interval the curve pulls softly, with a weight rising smoothly toward the
 * hold (retarget.h), so the effector eases onto and off the curve.
 */
#ifndef KT_RETARGET_EFFECTOR_KEYS_H
#define KT_RETARGET_EFFECTOR_KEYS_H

#include <stddef.h>

#include "core/status.h"
#include "solver/math.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct kt_effector_keys kt_effector_keys;

/* Reads a keys file. KT_ERR_IO (cannot read), KT_ERR_PARSE (bad JSON or content: unknown
 * keys, unknown or repeated bone, no keys, non-increasing times, a zero quaternion, a
 * hold with t0 > t1, orientation on some keys only) with file:line:column;
 * KT_ERR_OUT_OF_MEMORY. *out untouched on failure. */
kt_status kt_effector_keys_read(const char *path, kt_effector_keys **out);
/* The same from a NUL-terminated string; name stands for the file in messages. */
kt_status kt_effector_keys_parse(const char *text, const char *name, kt_effector_keys **out);
void kt_effector_keys_destroy(kt_effector_keys *keys);

/* Number of effectors. */
size_t kt_effector_keys_count(const kt_effector_keys *keys);
/* Canonical bone of effector i (kt_humanoid_bone). */
int kt_effector_keys_bone(const kt_effector_keys *keys, size_t i);

/* One effector at one frame. */
typedef struct kt_effector_sample {
    double weight;        /* 1: held (hard); (0, 1): blending (soft, this fraction); 0: free */
    kt_vec3 position;     /* the position curve at t */
    int has_orientation;
    kt_quat orientation;  /* the orientation curve at t, when has_orientation */
} kt_effector_sample;

/* Effector i at time t for a clip of frame duration frame_time (> 0). Never allocates. */
void kt_effector_keys_eval(const kt_effector_keys *keys, size_t i, double t, double frame_time,
                           kt_effector_sample *out);

#ifdef __cplusplus
}
#endif

#endif

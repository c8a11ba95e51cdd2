/* retarget/key_reduce.h: key reduction of exported clips (optional; off by default).
 *
 * Every channel of a clip is reduced on its own: a key is dropped when the channel's
 * LINEAR interpolation between the keys kept (lerp for translations, slerp for
 * rotations, as glTF plays them) stays within the tolerance at every original key:
 * the rotation angle 2 acos |<q, q'>| <= rotation_tolerance, the translation distance
 * |t - t'| * translation_scale <= translation_tolerance. The kept set is chosen the
 * Douglas-Peucker way (Douglas and Peucker 1973, "Algorithms for the reduction of the
 * number of points required to represent a digitized line"): a span keeps its end keys,
 * the key farthest from the span's interpolation is kept when it exceeds the tolerance
 * and both halves are treated alike. For translations both curves are piecewise linear
 * with breaks at the original keys, so bounding the error there bounds it everywhere;
 * for slerp the same holds to first order in the angle (tests/retarget/test_key_reduce.c
 * checks it by resampling). The first and last key of every channel are always kept.
 */
#ifndef KT_RETARGET_KEY_REDUCE_H
#define KT_RETARGET_KEY_REDUCE_H

#include <stddef.h>

#include "core/status.h"
#include "datasets/gltf_write.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct kt_key_reduce_options {
    double rotation_tolerance;       /* radians, >= 0 */
    double translation_tolerance;    /* metres, >= 0 */
    const double *translation_scale; /* [channel_count] metres per value unit of each channel
                                        (a node's parent scale); NULL: 1 */
} kt_key_reduce_options;

/* A reduced clip: anim's channels each carry their own times (gltf_write.h). Owned. */
typedef struct kt_key_reduced {
    kt_gltf_animation anim;
    kt_gltf_channel *channels; /* [channel_count] */
    float *times;              /* all channels' kept times */
    float *values;             /* all channels' kept values */
    size_t keys_before;        /* sum over channels */
    size_t keys_after;
} kt_key_reduced;

/* Reduces `anim` (borrowed; its name and key times are copied by reference: they must
 * outlive *out's use). Channels with their own times are read with them. Errors:
 * KT_ERR_INVALID_ARG for NULLs or negative / non-finite tolerances, KT_ERR_OUT_OF_MEMORY;
 * *out untouched on failure. */
kt_status kt_key_reduce(const kt_gltf_animation *anim, const kt_key_reduce_options *options, kt_key_reduced **out);
void kt_key_reduced_destroy(kt_key_reduced *r);

/* A channel's LINEAR interpolation (times/values, n keys, 3 or 4 floats per key by path)
 * at time t into out[3 or 4], clamped to the end keys: what a glTF player shows. For
 * tests and reports. */
void kt_key_channel_sample(const float *times, const float *values, size_t n, kt_gltf_path path, double t,
                           double *out);

#ifdef __cplusplus
}
#endif

#endif

/* retarget/export.h: writes retargeted clips into the target character's own glTF file
 * (DESIGN.md, pipeline step 4): the file is loaded as it is (mesh, skin, materials,
 * textures kept) and one animation per clip is added (datasets/gltf_animate.h).
 *
 * A clip is a kt_motion whose skeleton has the character's joints by name (the skeleton
 * from datasets/gltf_read.h, or any skeleton with the same joint names, such as the
 * built-in humanoid for the generated characters). Per frame, each joint's local transform
 * comes from the clip's skeleton (kt_fk_local: rest frame times the joint's motion), and
 * is turned into the node's glTF-local TRS with what the loader kept:
 *     node rotation    = parent_offset.q^-1 * local.q
 *     node translation = (parent_offset^-1 * local).t / parent_scale
 *     node scale       = unchanged (no channel)
 * so the rigid world frames of the animated joints are the clip's, whatever scales and
 * conversion nodes the file has. Every joint gets a rotation channel; the root (root
 * motion) and joints whose clip joint translates (free, prismatic) also get translation;
 * other joints keep the character's own bone lengths. Samplers are LINEAR, keys at
 * k / frame_rate seconds, quaternions normalised and on one hemisphere frame to frame.
 */
#ifndef KT_RETARGET_EXPORT_H
#define KT_RETARGET_EXPORT_H

#include <stddef.h>

#include "core/status.h"
#include "datasets/gltf_read.h"
#include "datasets/gltf_write.h"
#include "solver/motion.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One clip's channel data, owned; anim points into it. */
typedef struct kt_export_anim {
    kt_gltf_animation anim;
    char *name;
    float *times;             /* [key_count] */
    kt_gltf_channel *channels; /* [channel_count] */
    float *values;            /* all channels' values */
} kt_export_anim;

/* Converts `motion` into channel data on `ch`'s nodes. Errors: KT_ERR_INVALID_ARG when a
 * character joint has no joint of the same name in the clip's skeleton (naming it), NULL
 * arguments or an empty name; KT_ERR_OUT_OF_MEMORY. *out untouched on failure. */
kt_status kt_export_animation(const kt_gltf_character *ch, const kt_motion *motion, const char *name,
                              kt_export_anim **out);
void kt_export_anim_destroy(kt_export_anim *a);

typedef struct kt_export_clip {
    const char *name;
    const kt_motion *motion;
} kt_export_clip;

typedef struct kt_export_options {
    int keep_existing;     /* nonzero: keep the file's own animations */
    kt_gltf_format format; /* KT_GLTF_AUTO: .gltf by extension, GLB otherwise */
} kt_export_options;

kt_export_options kt_export_options_default(void);

/* Loads `src`, adds one animation per clip and writes `dst` atomically (an existing dst
 * survives any failure). `ch` must be the character loaded from `src`. */
kt_status kt_export_gltf(const char *src, const kt_gltf_character *ch, const kt_export_clip *clips,
                         size_t clip_count, const kt_export_options *opt, const char *dst);

#ifdef __cplusplus
}
#endif

#endif

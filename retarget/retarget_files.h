/* retarget/retarget_files.h: retargeting files end to end (`kinetag retarget`): one or
 * more source clips (BVH files or clips in memory) onto a character's own glTF file,
 * written as one animation per clip into OUT (.glb or .gltf), optionally also each
 * retargeted clip as BVH for DCC tools.
 *
 * Per clip: the source is read (BVH units: options.bvh_scale, or detected from the
 * skeleton's size, kt_bvh_detect_scale), mapped (kt_bonemap_auto, then the source map
 * file on top), optionally cut to its first max_seconds, and retargeted with
 * kt_retarget_run onto the character's skeleton (mapped automatically, the target map
 * file on top): transfer, then foot contacts and effector keys as hard constraints. The
 * clip is named after its file's stem ("131_01.bvh" -> "131_01"), made unique with a
 * suffix "_2", "_3" ... against the other clips and the animations kept.
 *
 * Nothing is written until every clip has been read and retargeted; OUT is written
 * atomically (core/atomic_file.h through gltf_animate.h), so a failure leaves an
 * existing OUT byte for byte as it was. The BVH files (bvh_dir/<clip>.bvh, centimetres,
 * ZXY) are written after OUT, each atomically.
 *
 * Errors name the file: KT_ERR_IO for a clip or output that cannot be read or written;
 * KT_ERR_PARSE for bad content (a BVH with NaN, a bone map naming missing joints, a
 * character file tinygltf rejects); KT_ERR_INVALID_ARG for input that parses but cannot
 * be retargeted (a character without a skin, a clip whose skeleton has no hips or feet
 * to map, a motion with non-finite values) and for bad options.
 */
#ifndef KT_RETARGET_RETARGET_FILES_H
#define KT_RETARGET_RETARGET_FILES_H

#include <stddef.h>

#include "core/progress.h"
#include "core/status.h"
#include "solver/motion.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One source clip: a BVH file, or a clip in memory (then name is required). */
typedef struct kt_retarget_source {
    const char *path;         /* BVH file; NULL when motion is given */
    const kt_motion *motion;  /* borrowed; NULL: read path */
    const char *name;         /* clip name; NULL: the file's stem */
} kt_retarget_source;

/* A zeroed struct means the defaults. */
typedef struct kt_retarget_files_options {
    int no_contacts;              /* nonzero: plain transfer, no foot contacts held */
    const char *keys_path;        /* effector keys file (effector_keys.h) or NULL */
    int replace_animations;       /* nonzero: drop the character's own animations */
    double reduce_deg, reduce_mm; /* key reduction tolerances; both 0: no reduction */
    double bvh_scale;             /* metres per BVH unit; 0: detect per clip */
    const char *source_map_path;  /* bone map file applied on top of the automatic source map */
    const char *target_map_path;  /* the same for the character */
    const char *bvh_dir;          /* write <clip>.bvh here too; NULL: no */
    double max_seconds;           /* > 0: each clip is cut to its first max_seconds */
    kt_progress *progress;        /* borrowed, begun by the caller (total = clips); NULL: none */
} kt_retarget_files_options;

/* Figures of one clip. Sliding is measured over the foot contacts detected on the source
 * (contacts.h), also when contacts are not held, so both runs can be compared. */
typedef struct kt_retarget_clip_report {
    char name[KT_NAME_MAX];
    double bvh_scale;               /* scale used (0 for a clip in memory) */
    int scale_detected;             /* the scale was detected, not given */
    double source_height;           /* the source's rest height after scaling, m */
    size_t frames;
    double frame_rate;
    size_t bones_mapped;            /* canonical bones mapped on both sides */
    char source_convention[32], target_convention[32];
    size_t contacts;                /* contact intervals detected */
    double sliding_before_mm;       /* plain transfer: largest per-interval horizontal path, mm */
    double sliding_after_mm;        /* the output */
    double sliding_speed_before;    /* plain transfer: mean horizontal foot speed in contact, cm/s */
    double sliding_speed_after;     /* the output */
    double penetration_before_mm, penetration_after_mm;
    double direction_mean_deg;      /* mapped limb segments' world direction vs the source */
    double direction_p95_deg;
    double direction_max_deg;
    size_t unreachable_frames;
    size_t keys_before, keys_after; /* key count over channels; equal without reduction */
    double seconds;                 /* wall time of the retarget (read, solve, measure) */
} kt_retarget_clip_report;

/* Retargets clips[0..clip_count) onto `character` and writes `out`. reports: optional
 * [clip_count], filled on success. Errors: see above; nothing written on failure. */
kt_status kt_retarget_files(const kt_retarget_source *clips, size_t clip_count, const char *character,
                            const kt_retarget_files_options *options, const char *out,
                            kt_retarget_clip_report *reports);

/* Picks the BVH unit for `path` from its skeleton's rest size (see kt_bvh_detect_scale in
 * retarget_measure.h); *scale gets metres per unit, *height the rest height in metres. */
kt_status kt_retarget_detect_bvh_scale(const char *path, double *scale, double *height);

#ifdef __cplusplus
}
#endif

#endif

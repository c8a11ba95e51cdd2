/* cli/pipeline.h: the whole capture pipeline as stages over files, shared by `kinetag synth`,
 * `track`, `run`, `demo` and `batch` (docs/pipeline.md).
 *
 *   synth    motion + markerset + rig   -> synth/cam<i>.avi, cam<i>.json, truth.json, actor.bvh,
 *                                          markerset.json, rig.json   (only with a synth section)
 *   track    videos + cameras + markerset -> tracks (sidecar), tracks.trc, track.json
 *   actor    tracks + markerset         -> actor.bvh, actor_markerset.json, actor.json
 *   retarget actor.bvh + character file -> <name>.glb, <name>.bvh, retarget_<name>.json
 *   report   everything above           -> report.html
 * then summary.json (always rewritten: the key figures of the take).
 *
 * Every stage reads its inputs from files and writes its outputs atomically, one by one
 * (core/atomic_file.h), and its stamp (stamps/<stage>.stamp) last. A stamp is text: the
 * stage name, one line per input file with its size and FNV-1a 64-bit hash of its content,
 * and one line per option the stage used. A stage whose stamp file has exactly the text it
 * would write now and whose outputs all exist is skipped ("up to date"); since outputs are
 * the next stage's inputs, touching one input re-runs exactly the stages downstream whose
 * inputs' content changed. Hashing content (not mtime) means a `touch` alone re-runs nothing,
 * and a rewritten-but-identical output (a deterministic stage) stops the cascade.
 */
#ifndef KT_CLI_PIPELINE_H
#define KT_CLI_PIPELINE_H

#include <stddef.h>
#include <stdint.h>

#include "core/status.h"

#ifdef __cplusplus
extern "C" {
#endif

#define KT_PROJECT_MAX_CAMERAS 16
#define KT_PROJECT_MAX_CHARACTERS 16
#define KT_PROJECT_NAME_MAX 64

/* ---- stamps ------------------------------------------------------------------------- */

typedef struct kt_stamp {
    char *text;
    size_t len, cap;
    int failed; /* out of memory while building */
} kt_stamp;

void kt_stamp_init(kt_stamp *s, const char *stage);
/* Adds "input <role> <size> <hash>" for the file's content; KT_ERR_IO names a missing file. */
kt_status kt_stamp_add_file(kt_stamp *s, const char *role, const char *path);
/* Adds "option <key> <value>". */
void kt_stamp_add_option(kt_stamp *s, const char *key, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
/* 1 when stamp_path holds exactly s's text and every outputs[i] exists. */
int kt_stamp_matches(const kt_stamp *s, const char *stamp_path, const char *const *outputs, size_t output_count);
kt_status kt_stamp_commit(const kt_stamp *s, const char *stamp_path);
void kt_stamp_free(kt_stamp *s);
/* FNV-1a 64 of a file's bytes (streamed). */
kt_status kt_file_hash(const char *path, uint64_t *hash, uint64_t *size);

/* ---- the project ------------------------------------------------------------------ */

/* A take (docs/formats.md, "Project"). Paths are resolved against the project file's
 * folder; "builtin:..." names are kept as they are. All strings owned. */
typedef struct kt_project {
    char name[KT_PROJECT_NAME_MAX];
    /* synth section (has_synth): render the cameras first */
    int has_synth;
    char *synth_motion;     /* "builtin:walk", "builtin:wave" or a .bvh path */
    double synth_bvh_scale; /* metres per BVH unit; 0: datasets/bvh.h's default */
    double synth_seconds;   /* 0: the whole motion (built-in: 2 s) */
    double synth_fps;       /* built-in motions; 0: 30 */
    char *synth_rig;        /* rig.json, or NULL: kt_render_rig_default */
    size_t synth_cameras;   /* without a rig; 0: 2 */
    int synth_width, synth_height; /* default rig; 0: 640 x 360 */
    uint64_t synth_seed;
    double synth_noise;     /* gray levels; < 0 in the file: 0 */
    int synth_blur;         /* blur samples */
    int synth_large_tags;   /* built-in markerset with sizes for a 3 m rig (synth "large_tags") */
    int synth_threads;      /* render threads, 0: one per camera up to the processors (same files) */
    /* cameras (without synth) */
    size_t camera_count;
    char *videos[KT_PROJECT_MAX_CAMERAS];
    char *camera_files[KT_PROJECT_MAX_CAMERAS];
    char *markerset;        /* a markerset.json, NULL: the built-in one (synth) */
    /* track */
    double smooth_hz;       /* 0: no smoothing */
    int threads;            /* 0: tracker default */
    int overlay;            /* nonzero: overlay videos in overlay/ */
    double quad_decimate;   /* detector quad decimation (track "quad_decimate"); 0: 2 */
    double track_fps;       /* the capture's frame rate over the containers' (track "fps"); 0: theirs */
    /* actor */
    int calibrate;          /* default 1 */
    double window_start, window_end; /* seconds; end 0: the whole take */
    size_t window_frames;   /* calibration frames; 0: 40 */
    double actor_height;    /* template height; 0: the default */
    char *axes;             /* "kinetag" (default), "auto", "opensim", "z-up" */
    /* retarget */
    size_t character_count;
    char *characters[KT_PROJECT_MAX_CHARACTERS]; /* "builtin:tall", "builtin:stocky" or .glb/.gltf */
    int contacts;           /* default 1 */
    int report;             /* default 1 */
} kt_project;

/* Reads and checks a project file: KT_ERR_PARSE "file:line:column: ..." for bad JSON, unknown
 * keys, wrong types and values out of range; KT_ERR_IO for a missing file. *out untouched on
 * failure (release it with kt_project_release). */
kt_status kt_project_read(const char *path, kt_project *out);
/* The same from text; base_dir resolves relative paths (NULL: "."). */
kt_status kt_project_read_string(const char *text, const char *display_name, const char *base_dir, kt_project *out);
void kt_project_release(kt_project *p);
/* A project with defaults and no inputs (for synth/demo to fill). */
void kt_project_defaults(kt_project *p);

/* ---- running ------------------------------------------------------------------------- */

typedef enum kt_stage_state { KT_STAGE_NOT_RUN = 0, KT_STAGE_RAN, KT_STAGE_SKIPPED } kt_stage_state;

#define KT_PIPELINE_STAGE_MAX (4 + KT_PROJECT_MAX_CHARACTERS)

typedef struct kt_pipeline_stage_result {
    char name[48]; /* "synth", "track", "actor", "retarget:tall", "report" */
    kt_stage_state state;
    double seconds;
} kt_pipeline_stage_result;

/* Key figures of a take (also in summary.json). NaN when unknown. */
typedef struct kt_pipeline_figures {
    size_t frames;
    double frame_rate;
    double tracked_fraction;     /* mean over tags of frames tracked / frames */
    double marker_rms_mm;        /* actor solve: mean per-frame marker RMS */
    double calibration_rms_mm;   /* after calibration (NaN without) */
    size_t character_count;
    char character_names[KT_PROJECT_MAX_CHARACTERS][KT_PROJECT_NAME_MAX];
    double sliding_before_mm[KT_PROJECT_MAX_CHARACTERS]; /* largest per-contact slide */
    double sliding_after_mm[KT_PROJECT_MAX_CHARACTERS];
    size_t contacts[KT_PROJECT_MAX_CHARACTERS];
} kt_pipeline_figures;

typedef struct kt_pipeline_result {
    kt_pipeline_stage_result stages[KT_PIPELINE_STAGE_MAX];
    size_t stage_count;
    size_t ran, skipped;
    kt_pipeline_figures figures;
    double seconds;
} kt_pipeline_result;

typedef struct kt_pipeline_options {
    int force;      /* nonzero: ignore stamps, run every stage */
    int no_report;  /* nonzero: skip the report stage */
} kt_pipeline_options;

/* Runs the take into out_dir (created when missing). result optional. Errors name the stage
 * ("track: ..."); stages that finished keep their outputs and stamps. */
kt_status kt_pipeline_run(const kt_project *p, const char *out_dir, const kt_pipeline_options *o,
                          kt_pipeline_result *result);

/* ---- stages one by one (the synth and track commands) ---------------------------------- */

/* Renders p's synth section into dir (created): the files listed above. */
kt_status kt_pipeline_synth(const kt_project *p, const char *dir);

typedef struct kt_track_job {
    size_t camera_count;
    const char *videos[KT_PROJECT_MAX_CAMERAS];
    const char *camera_files[KT_PROJECT_MAX_CAMERAS];
    const char *markerset;  /* file */
    double smooth_hz;
    int threads;
    double quad_decimate;    /* detector's quad decimation; 0: its default (2) */
    double fps;              /* > 0: the capture's frame rate (kt_tracker_options.force_frame_rate) */
    const char *overlay_dir; /* NULL: none */
    const char *sidecar_path, *trc_path, *figures_path; /* figures_path may be NULL */
} kt_track_job;

/* Tracks the videos into the sidecar and TRC (and track.json figures). */
kt_status kt_pipeline_track(const kt_track_job *job, double *tracked_fraction);

/* ---- accuracy against a synthetic take's ground truth --------------------------------- */

typedef struct kt_pipeline_accuracy {
    double tag_error_mm;        /* mean distance of tracked tag centres from the truth */
    double tag_error_p95_mm;
    /* Joint angles: the angle of q_truth^-1 q_solved of each joint's local rotation (its
     * rotation in its parent's frame; both skeletons are the humanoid template with
     * identity rest rotations, the solve only rescales segments), RMS over frames. */
    double joint_rms_deg;       /* over the bones that carry a tag (the observed ones) */
    double joint_swing_rms_deg; /* the same without the twist about each bone's axis */
    double joint_all_rms_deg;   /* over every joint, also shoulders, neck, toes (no tag) */
    char worst_joint[KT_PROJECT_NAME_MAX]; /* observed joint with the largest RMS */
    double worst_joint_rms_deg;
    double effector_mean_cm;    /* hands and feet, mean world distance */
    double effector_max_cm;
    size_t frames;
} kt_pipeline_accuracy;

/* Compares dir/tracks and dir/actor.bvh with dir/synth (truth motion synth/actor.bvh and
 * its markerset synth/markerset.json). */
kt_status kt_pipeline_accuracy_measure(const char *dir, kt_pipeline_accuracy *out);

/* Makes every folder of path (mkdir -p). */
kt_status kt_pipeline_mkdirs(const char *path);

#ifdef __cplusplus
}
#endif

#endif

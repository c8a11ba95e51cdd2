/* cli/pipeline_internal.h: helpers shared by the pipeline's files (not for commands). */
#ifndef KT_CLI_PIPELINE_INTERNAL_H
#define KT_CLI_PIPELINE_INTERNAL_H

#include <jansson.h>

#include "capture/camera.h"
#include "cli/pipeline.h"
#include "solver/motion.h"

#define KT_PATH_MAX 4096

/* dir/name into buf[KT_PATH_MAX]; 0 (and an empty buf) when it does not fit. */
int kt_pipeline__join(char *buf, const char *dir, const char *name);
/* Dumps root (stolen) to path atomically, indented. */
kt_status kt_pipeline__write_json(const char *path, json_t *root);
/* Loads a JSON file the pipeline wrote (the caller json_decrefs *out). */
kt_status kt_pipeline__read_json(const char *path, json_t **out);
/* The synth section's motion (built-in or BVH, cut to its seconds) and cameras. */
kt_status kt_pipeline__synth_motion(const kt_project *p, kt_motion **out);
kt_status kt_pipeline__synth_cameras(const kt_project *p, const kt_motion *m, kt_camera *cams, size_t *count);

/* ---- the run (cli/pipeline_run.c) and its outputs (cli/pipeline_outputs.c) ---- */

/* One run's state: the project, its folder, the result being filled and the resolved inputs. */
typedef struct kt_pipeline__run {
    const kt_project *p;
    const char *dir;
    int force;
    kt_pipeline_result *res;
    double t0;
    /* resolved inputs */
    size_t camera_count;
    char videos[KT_PROJECT_MAX_CAMERAS][KT_PATH_MAX];
    char camera_files[KT_PROJECT_MAX_CAMERAS][KT_PATH_MAX];
    char markerset[KT_PATH_MAX];
    char names[KT_PROJECT_MAX_CHARACTERS][KT_PROJECT_NAME_MAX];
    char sources[KT_PROJECT_MAX_CHARACTERS][KT_PATH_MAX];
} kt_pipeline__run;

/* dir/name of the run's folder into buf[KT_PATH_MAX]; returns buf. */
char *kt_pipeline__path(kt_pipeline__run *r, char *buf, const char *name);
/* Appends a stage called name to the run's result and starts its clock. */
kt_pipeline_stage_result *kt_pipeline__stage(kt_pipeline__run *r, const char *name);
/* 1 when the stage is up to date (and is recorded as skipped); never with --force. */
int kt_pipeline__up_to_date(kt_pipeline__run *r, kt_pipeline_stage_result *sr, const kt_stamp *st,
                            const char *stamp_path, const char *const *outs, size_t n);
/* Commits the stage's stamp and records it as ran, with its time. */
kt_status kt_pipeline__done(kt_pipeline__run *r, kt_pipeline_stage_result *sr, const kt_stamp *st,
                            const char *stamp_path);
/* A JSON real, or null when v is not finite (NaN and inf are not JSON). */
json_t *kt_pipeline__real(double v);

/* The figures of track.json, actor.json and each retarget_<name>.json into *fg. */
kt_status kt_pipeline__read_figures(kt_pipeline__run *r, kt_pipeline_figures *fg);
/* Writes summary.json: fg and the state of each stage. */
kt_status kt_pipeline__summary(kt_pipeline__run *r, const kt_pipeline_figures *fg);
/* The report stage: report.html from the run's files, skipped when its stamp matches. */
kt_status kt_pipeline__stage_report(kt_pipeline__run *r, const kt_pipeline_figures *fg);

#endif

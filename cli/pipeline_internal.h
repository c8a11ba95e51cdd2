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

#endif

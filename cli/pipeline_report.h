/* cli/pipeline_report.h: what the pipeline's report stage gathers for cli/report.h
 * besides the run's JSON figures (internal to the pipeline). */
#ifndef KT_CLI_PIPELINE_REPORT_H
#define KT_CLI_PIPELINE_REPORT_H

#include <stddef.h>

#include "cli/report.h"
#include "core/status.h"

/* Both feet of one character: contacts detected on the actor (retarget/contacts.h with its
 * default thresholds, as the retarget stage holds them), sole height and horizontal speed
 * per frame of the plain transfer (before) and of the retargeted clip (after). */
typedef struct kt_pipeline__feet {
    kt_report_foot feet[2];
    size_t count;
    kt_report_interval *intervals; /* owned */
    double *data;                  /* owned traces */
} kt_pipeline__feet;

kt_status kt_pipeline__report_feet(const char *actor_bvh, const char *character, const char *target_bvh,
                                   kt_pipeline__feet *out);
void kt_pipeline__feet_release(kt_pipeline__feet *f);

/* Writes up to count evenly spread frames of video as <png_prefix><i>.png; *written how many. */
kt_status kt_pipeline__grab_thumbnails(const char *video, const char *png_prefix, size_t count, size_t *written);

#endif

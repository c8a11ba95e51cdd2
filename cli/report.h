/* cli/report.h: the self-contained HTML report of a kinetag run (`kinetag run`, `kinetag demo`).
 *
 * One file that works offline: every plot is inline SVG drawn here in C, thumbnails are PNG
 * data URIs, and the 3D viewer carries its own copy of three.js (npm `three`, pinned in
 * cli/report_assets/package-lock.json) as data: URLs in an import map, with the exported
 * .glb embedded as base64. Nothing on the page fetches from the network.
 *
 * The caller fills a kt_report (plain data, all borrowed for the call) and calls
 * kt_report_write. Everything except the title is optional: a section whose data is missing
 * is left out, and a report with only a summary table is a valid page.
 *
 * Sections, and the element ids the page gives them (tests and scripts find them by id):
 *   summary table        id="summary"            the key/value lines, in order
 *   marker residuals     id="plot-residuals"     RMS and max per frame, mm
 *   tag visibility       id="plot-visibility"    tags x frames, shaded by camera count
 *   joint angles         id="plot-angle-hip", "plot-angle-knee", "plot-angle-shoulder",
 *                        "plot-angle-elbow"      source and targets, left and right
 *   foot contacts        id="plot-contacts"      contact intervals per foot
 *   foot height          id="plot-foot-height"   before / after the contact solve, cm
 *   foot sliding         id="plot-foot-slide"    horizontal speed before / after, cm/s
 *   thumbnails           id="thumbnails"
 *   3D viewer            id="viewer" (canvas inside), status in id="viewer-status"
 *
 * Joint angles are the angle of each joint's rotation relative to its rest pose,
 * 2 acos |q.w| of q = rest.q^-1 * local.q (kt_fk_local), in degrees, 0..180: unsigned and
 * independent of how a rig orients its joint axes, so source and targets are comparable
 * whatever their conventions (a hinge's value is |theta|). A target whose rest pose is not
 * the source's (an A-pose rig) shows its angles relative to its own rest. Hip = upperLeg,
 * knee = lowerLeg, shoulder = upperArm, elbow = lowerArm (the VRM names of solver/humanoid.h).
 *
 * The viewer plays the clip `clip_name` of the embedded .glb with play/pause and a time
 * slider, next to the source skeleton (lines between joints and spheres at them) drawn from
 * joint positions computed here with FK for every source frame (embedded as JSON). When the
 * clip is loaded and frames have been drawn, the page sets
 *     document.title = "kinetag-report: viewer ready: <clip name>, <n> frames"
 * and the same text in #viewer-status (<n>: source frames, else the clip's keys at
 * frame_rate), and #viewer-status gets data-canvas="x,y,width,height", the canvas's page
 * rectangle in CSS pixels; on any failure both say "kinetag-report: viewer error: <message>".
 *
 * three.js is read at write time from the folder given by the environment variable
 * KINETAG_ASSETS, else the build-time KT_REPORT_ASSETS_DIR (the source tree's
 * cli/report_assets/node_modules, filled by scripts/setup.sh through npm ci). Only a report
 * with a viewer needs it.
 */
#ifndef KT_CLI_REPORT_H
#define KT_CLI_REPORT_H

#include <stddef.h>
#include <stdint.h>

#include "core/status.h"
#include "retarget/bonemap.h"
#include "solver/motion.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A motion shown in the angle plots (and, for the source, in the viewer). */
typedef struct kt_report_motion {
    const char *name;        /* legend label, e.g. "actor", "tall"; NULL: "source" / "target<i>" */
    const kt_motion *motion; /* borrowed; NULL: not shown */
    const kt_bonemap *map;   /* borrowed, or NULL: key joints found by their VRM names */
} kt_report_motion;

/* Frames [begin, end) of one contact. */
typedef struct kt_report_interval {
    size_t begin, end;
} kt_report_interval;

/* One foot: its contacts and per-frame traces before and after the contact solve. The
 * trace arrays have kt_report.frame_count entries, NaN where unknown; any may be NULL. */
typedef struct kt_report_foot {
    const char *name;                     /* "left", "right" */
    const kt_report_interval *contacts;   /* [contact_count] */
    size_t contact_count;
    const double *height_before, *height_after; /* sole height above the floor, m */
    const double *slide_before, *slide_after;   /* horizontal speed, m/s */
} kt_report_foot;

/* An overlay-video frame: any image file OpenCV reads (PNG from the pipeline); frames wider
 * or taller than kt_report.thumbnail_side are shrunk. */
typedef struct kt_report_thumbnail {
    const char *path;    /* required */
    const char *caption; /* NULL: the file name */
} kt_report_thumbnail;

/* One row of the summary table; value NULL makes the key a heading row. */
typedef struct kt_report_line {
    const char *key;
    const char *value;
} kt_report_line;

typedef struct kt_report {
    const char *title;    /* required: the page's heading and <title> prefix */
    const char *subtitle; /* NULL: none (e.g. the command line and date) */

    double frame_rate;  /* frames per second of the per-frame arrays; 0: the source motion's,
                           or plots in frames when there is none */
    size_t frame_count; /* entries in every per-frame array below */

    /* Actor solve residuals per frame, mm; NaN for frames not solved. Either may be NULL. */
    const double *residual_rms_mm;
    const double *residual_max_mm;

    /* Tag visibility: visibility[t * frame_count + k] cameras that saw tag t in frame k. */
    const uint8_t *visibility; /* [tag_count * frame_count] or NULL */
    size_t tag_count;
    const int *tag_ids;        /* [tag_count] labels, or NULL: 0, 1, ... */
    size_t camera_count;       /* full shade; 0: the largest value in visibility */

    kt_report_motion source;          /* the actor motion */
    const kt_report_motion *targets;  /* [target_count] retargeted motions */
    size_t target_count;

    const kt_report_foot *feet; /* [foot_count] */
    size_t foot_count;

    const kt_report_thumbnail *thumbnails; /* [thumbnail_count] */
    size_t thumbnail_count;
    int thumbnail_side; /* largest side of a thumbnail in pixels; 0: 480 */

    const kt_report_line *summary; /* [summary_count] */
    size_t summary_count;

    const char *glb_path;  /* the exported character; NULL: the viewer shows the source only */
    const char *clip_name; /* the glb animation to play; NULL: the first one */
} kt_report;

/* Writes the page to html_path atomically (core/atomic_file.h: an existing file survives any
 * failure). Errors: KT_ERR_INVALID_ARG (NULL report, path or title; a per-frame array given
 * with frame_count 0; visibility without tags; a motion whose key joints cannot be found is
 * NOT an error, its angle lines are left out), KT_ERR_IO (a thumbnail or the glb cannot be
 * read, naming the path; the page cannot be written), KT_ERR_NOT_FOUND (three.js missing:
 * the detail names the folder looked in and says to run scripts/setup.sh),
 * KT_ERR_PARSE (a thumbnail OpenCV cannot decode), KT_ERR_OUT_OF_MEMORY. */
kt_status kt_report_write(const kt_report *r, const char *html_path);

/* The folder three.js is read from: $KINETAG_ASSETS when set and not empty, else the
 * build-time default. Static storage or the environment's; never NULL. */
const char *kt_report_assets_dir(void);

#ifdef __cplusplus
}
#endif

#endif

/* retarget/actor_run.h: the actor stage in one call (DESIGN.md, "the actor"): marker
 * tracks (the tracker's tags with world orientation, confidence and std dev, or a TRC /
 * C3D file's named markers) + a markerset -> the input frame into kinetag's (actor_axes.h)
 * -> calibration (actor_calibrate.h; optional, on the tracks themselves or on a separate
 * calibration trial such as a static pose, over an optional window) -> the per-frame
 * solve on the calibrated skeleton and markerset (actor_solve.h). This is what
 * `kinetag solve (TRACKS | FILE.trc | FILE.c3d) --markerset M.json -o ACTOR.bvh` runs.
 */
#ifndef KT_RETARGET_ACTOR_RUN_H
#define KT_RETARGET_ACTOR_RUN_H

#include <stddef.h>

#include "capture/markerset.h"
#include "capture/tracks.h"
#include "core/status.h"
#include "retarget/actor.h"
#include "retarget/actor_axes.h"
#include "retarget/actor_calibrate.h"
#include "retarget/actor_solve.h"
#include "solver/motion.h"
#include "solver/skeleton.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A zeroed struct means: detect the frame, calibrate on the tracks (default window),
 * default solve. */
typedef struct kt_actor_run_options {
    kt_actor_axes axes;                     /* input frame of the tracks (and the calibration trial) */
    int no_calibration;                     /* nonzero: solve on the template at calibrate.height with ms as given */
    const kt_marker_tracks *calibration;    /* borrowed; NULL: calibrate on the tracks themselves */
    kt_actor_calibrate_options calibrate;   /* its frames index the calibration tracks; its
                                               `solve` is replaced by `solve` below */
    kt_actor_solve_options solve;           /* the per-frame solve, also the calibration's
                                               initial solve and pose terms; its progress
                                               hook sees the final solve's frames only */
} kt_actor_run_options;

/* Everything the stage made; owned, release with kt_actor_result_release. */
typedef struct kt_actor_result {
    kt_motion *motion;              /* on (a copy of) `skeleton`, the tracks' frame rate */
    kt_skeleton *skeleton;          /* the calibrated actor (or the template) */
    kt_markerset *markerset;        /* the calibrated markerset (or a copy of ms) */
    kt_actor_binding *binding;      /* the solve's binding (report names are borrowed from it) */
    kt_actor_frame_report *reports; /* [frame_count] */
    size_t frame_count;
    kt_actor_solve_summary summary;
    int calibrated;
    kt_actor_calibration calibration; /* when calibrated */
    kt_xform world_from_file;       /* applied to the tracks */
    kt_actor_axes axes;             /* the frame used (AUTO: detected, none of the named ones) */
} kt_actor_result;

/* Runs the stage. Inputs are borrowed (the tracks are copied before they are rotated).
 * Errors are those of the steps, prefixed with the step ("input frame: ...",
 * "calibration: ...", "solve: ..."); *out untouched on failure. */
kt_status kt_actor_run(const kt_marker_tracks *tracks, const kt_markerset *ms, const kt_actor_run_options *options,
                       kt_actor_result *out);
void kt_actor_result_release(kt_actor_result *r);

/* Reads marker tracks from a kinetag tracks sidecar, a TRC or a C3D file (told apart by
 * content: the sidecar magic, C3D's parameter-section byte 0x50 at offset 1, else TRC).
 * *out owned by the caller; untouched on failure. */
kt_status kt_actor_tracks_load(const char *path, kt_marker_tracks **out);

/* A deep copy of tracks; *out untouched on failure. */
kt_status kt_actor_tracks_clone(const kt_marker_tracks *t, kt_marker_tracks **out);

#ifdef __cplusplus
}
#endif

#endif
